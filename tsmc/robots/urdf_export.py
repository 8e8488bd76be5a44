"""A URDF of a robot's Pinocchio model: an MJCF arm for the tools that read URDFs only.

:func:`urdf_of` writes what the model holds — each joint's placement, axis, range, effort
limit, damping and Coulomb friction, each moving body's inertia (the bodies an MJCF welds to
it included, as Pinocchio has merged them) — so that ``load_robot(urdf_of(robot), armature=
robot.armature)`` is the same model: M(q), gravity and nonlinear effects equal to rounding
(tests/test_third_party_mjcf.py). URDF has no armature tag (pass it back as above), no
geometry here (the links are bare inertias), and no tendons or equality constraints.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["urdf_of"]

_UNLIMITED = 1e6
"""What an unlimited range or effort becomes [rad, m or N m]: URDF's <limit> needs numbers."""


def urdf_of(robot: Robot | pin.Model, name: str | None = None) -> str:
    """The URDF text of ``robot``'s model (revolute and prismatic joints of one DoF).

    Args:
        robot: a :class:`tsmc.Robot` or a ``pin.Model``.
        name: the ``<robot name>``; default the model's name.

    Raises:
        InvalidInputError: (``robot``) a joint URDF cannot write as one revolute or prismatic
            joint (a continuous joint is written as such; a spherical or planar one is not).
    """
    model = robot if isinstance(robot, pin.Model) else robot.model
    root = ET.Element("robot", name=name or model.name or "robot")
    link_of = {0: "base_link"}
    ET.SubElement(root, "link", name="base_link")
    for j in range(1, model.njoints):
        joint, joint_name = model.joints[j], model.names[j]
        kind, axis = _kind_and_axis(joint, joint_name)
        link = f"{joint_name}_link"
        link_of[j] = link
        element = ET.SubElement(root, "joint", name=joint_name, type=kind)
        _origin(element, model.jointPlacements[j])
        ET.SubElement(element, "parent", link=link_of[model.parents[j]])
        ET.SubElement(element, "child", link=link)
        ET.SubElement(element, "axis", xyz=_numbers(axis))
        iv, iq = joint.idx_v, joint.idx_q
        effort = _finite(float(model.effortLimit[iv]))
        limit = {"effort": repr(effort), "velocity": repr(_finite(float(model.velocityLimit[iv])))}
        if kind != "continuous":
            limit["lower"] = repr(-_finite(-float(model.lowerPositionLimit[iq])))
            limit["upper"] = repr(_finite(float(model.upperPositionLimit[iq])))
        ET.SubElement(element, "limit", **limit)
        ET.SubElement(
            element,
            "dynamics",
            damping=repr(float(model.damping[iv])),
            friction=repr(float(model.friction[iv])),
        )
        _link(root, link, model.inertias[j])
    ET.indent(root, "  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _kind_and_axis(joint: pin.JointModel, name: str) -> tuple[str, np.ndarray]:
    short = joint.shortname().removeprefix("JointModel")
    axes = {"X": [1.0, 0.0, 0.0], "Y": [0.0, 1.0, 0.0], "Z": [0.0, 0.0, 1.0]}
    if short in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
        kind = "revolute" if short[0] == "R" else "prismatic"
        return kind, np.array(axes[short[1]])
    if short in ("RUBX", "RUBY", "RUBZ"):
        return "continuous", np.array(axes[short[-1]])
    if short in ("RevoluteUnaligned", "PrismaticUnaligned", "RevoluteUnboundedUnaligned"):
        kind = {"R": "revolute", "P": "prismatic"}[short[0]]
        if "Unbounded" in short:
            kind = "continuous"
        return kind, np.asarray(joint.extract().axis, dtype=float)
    raise InvalidInputError("robot", f"joint {name!r} is a {short} joint: a URDF joint has one DoF")


def _link(root: ET.Element, name: str, inertia: pin.Inertia) -> None:
    link = ET.SubElement(root, "link", name=name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_numbers(inertia.lever), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(inertia.mass)))
    I = inertia.inertia  # (about the centre of mass, in the joint's frame)
    ET.SubElement(
        inertial,
        "inertia",
        ixx=repr(float(I[0, 0])), ixy=repr(float(I[0, 1])), ixz=repr(float(I[0, 2])),
        iyy=repr(float(I[1, 1])), iyz=repr(float(I[1, 2])), izz=repr(float(I[2, 2])),
    )  # fmt: skip


def _origin(element: ET.Element, placement: pin.SE3) -> None:
    rpy = pin.rpy.matrixToRpy(placement.rotation)
    ET.SubElement(element, "origin", xyz=_numbers(placement.translation), rpy=_numbers(rpy))


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def _finite(value: float) -> float:
    return value if math.isfinite(value) and abs(value) < 1e300 else _UNLIMITED
