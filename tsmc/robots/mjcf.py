"""Loading an MJCF (MuJoCo's XML) as the controller's model.

Pinocchio's MJCF parser (``pin.buildModelFromMJCF``) builds the model: kinematics, inertias,
and per joint what the file says of its damping, ``frictionloss`` (Coulomb friction),
``armature`` and ``range``, defaults classes included (its M(q), gravity and nonlinear effects
equal MuJoCo's to rounding, armature included: tests/test_mjcf.py). What Pinocchio does not
take from an MJCF, tsmc reads itself:

* **effort limits** from the file's ``<motor>`` actuators: ``max|ctrlrange| × |gear|`` where
  the control is limited, capped by ``max|forcerange| × |gear|`` where the force is (MuJoCo
  clamps the actuator's force before the gear) and by the joint's ``actuatorfrcrange``; a
  joint without a limited motor has none (inf). With MuJoCo installed
  (``pin-tsmc[mujoco]``) they are read from MuJoCo's compiled model (defaults classes and
  includes resolved exactly); without it, from the XML's own attributes and its top-level
  ``<default>``.

* **a slide joint's range in meters**: with ``<compiler angle="degree">`` (MuJoCo's default)
  Pinocchio 4.1 converts it as if it were an angle; tsmc converts it back.

What tsmc cannot model is refused or named: a ball or free joint (a floating base) is an
error; tendons and equality constraints, which add forces or constraints Pinocchio's model
does not have, are a warning naming them. A robot loaded from an MJCF keeps the file's path
(:attr:`tsmc.Robot.mjcf`): it is its MuJoCo plant by default.
"""

from __future__ import annotations

import importlib.util
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import FloatingBaseError, MJCFError, MJCFWarning, warn

if TYPE_CHECKING:
    import mujoco as mj

    from .robot import Robot

__all__ = ["is_mjcf", "load_mjcf"]

_UNSUPPORTED_JOINTS = {"ball": "a ball joint (3 DoFs)"}


def is_mjcf(text: str) -> bool:
    """Whether ``text`` is an MJCF document (its root element is ``<mujoco>``).

    Only the root's start tag is read: the loader (URDF or MJCF) parses the document after.
    """
    parser = ET.XMLPullParser(events=("start",))
    try:
        for position in range(0, len(text), 4096):  # until the first element starts
            parser.feed(text[position : position + 4096])
            for _, element in parser.read_events():
                return element.tag == "mujoco"
    except ET.ParseError:
        pass
    return text.lstrip().lstrip("\ufeff").startswith("<mujoco")


def load_mjcf(path: Path, text: str) -> Robot:
    """The robot an MJCF file describes (see the module docstring).

    Raises:
        MJCFError: not well-formed XML, a joint tsmc cannot model, or rejected by Pinocchio
            (with its reason).
        FloatingBaseError: a free joint.
    """
    from .robot import Robot, _captured_c_stderr, _pinocchio_message

    source = str(path)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise MJCFError(source, f"not well-formed XML: {exc}") from None
    _check_supported(root, source)
    with _captured_c_stderr() as stderr:
        try:
            model = pin.buildModelFromMJCF(source)
        except (ValueError, RuntimeError) as exc:
            model, failure = None, str(exc)
    if model is None:
        reason = _pinocchio_message(stderr.text) or failure or "Pinocchio's parser rejected it"
        raise MJCFError(source, reason)
    if model.njoints < 2:
        raise MJCFError(source, "the model has no joint: nothing to control")
    _slide_ranges_in_meters(root, model)
    model.effortLimit = actuator_limits(path, root, model)
    return Robot(
        name=root.get("model") or model.name or path.stem,
        model=model,
        source=source,
        mjcf=str(path.resolve()),
    )


def _check_supported(root: ET.Element, source: str) -> None:
    """Refuse the joints tsmc cannot model; name the elements the model will not have."""
    if root.find(".//freejoint") is not None:
        raise FloatingBaseError(
            f"{source}: a <freejoint>, a floating base; tsmc controls fixed-base robots"
        )
    for joint in root.iter("joint"):
        kind = joint.get("type", "hinge")
        if kind == "free":
            raise FloatingBaseError(
                f"{source}: joint {joint.get('name', '?')!r} is a free joint, a floating base; "
                "tsmc controls fixed-base robots"
            )
        if kind in _UNSUPPORTED_JOINTS:
            raise MJCFError(
                source,
                f"joint {joint.get('name', '?')!r} is {_UNSUPPORTED_JOINTS[kind]}: tsmc models "
                "hinge and slide joints",
            )
    for tag, what in (("tendon", "tendons"), ("equality", "equality constraints")):
        section = root.find(tag)
        if section is not None and len(section):
            names = [child.get("name") or f"<{child.tag}>" for child in section]
            warn(
                f"{source}: the model does not have its {what} ({', '.join(names)}): Pinocchio's "
                "model is the kinematic tree alone; a MuJoCo plant of this file has them",
                MJCFWarning,
            )


def _slide_ranges_in_meters(root: ET.Element, model: pin.Model) -> None:
    """Undo Pinocchio's conversion of a slide joint's range from degrees (in place).

    With ``<compiler angle="degree">`` (MuJoCo's default) Pinocchio 4.1 converts *every*
    joint's range to radians, a slide's too, whose range MuJoCo reads in meters: the panda
    finger's [0, 0.04] m became [0, 0.000698]. A slide joint's limits are multiplied back.
    """
    angles = [c.get("angle") for c in root.iter("compiler") if c.get("angle") is not None]
    if angles and angles[-1] == "radian":
        return
    lower, upper = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == 1 and "P" in joint.shortname().removeprefix("JointModel")[:2]:
            i = joint.idx_q
            for limits in (lower, upper):
                if math.isfinite(limits[i]):
                    limits[i] = math.degrees(limits[i])
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def actuator_limits(path: Path, root: ET.Element, model: pin.Model) -> np.ndarray:
    """Per DoF, the effort limit the file's motor actuators give it (inf: none) [N m or N]."""
    limits = np.full(model.nv, math.inf)
    by_joint = _limits_from_mujoco(path) if importlib.util.find_spec("mujoco") else None
    if by_joint is None:
        by_joint = _limits_from_xml(root)
    for name, limit in by_joint.items():
        if model.existJointName(name):
            joint = model.joints[model.getJointId(name)]
            if joint.nv == 1:
                limits[joint.idx_v] = limit
    return limits


def _limits_from_mujoco(path: Path) -> dict[str, float] | None:
    """``{joint: limit}`` from MuJoCo's compiled model (None if MuJoCo cannot compile it)."""
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError:
        return None
    out: dict[str, float] = {}
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        if int(model.actuator_biastype[a]) != int(mujoco.mjtBias.mjBIAS_NONE):
            continue  # a position or velocity servo: not a torque (the plant says so)
        joint = int(model.actuator_trnid[a, 0])
        limit = max(abs(bound) for bound in motor_bounds(model, a))
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        out[name] = out.get(name, 0.0) + limit
    return out


def motor_bounds(model: mj.MjModel, a: int) -> tuple[float, float]:
    """The least and greatest generalized force of motor ``a`` on its joint [N m or N].

    MuJoCo's order: the control clamped at ``ctrlrange``, times the gain, is the actuator's
    force, clamped at ``forcerange`` (in the actuator's units, before the gear); times the
    gear it is the joint's, clamped at the joint's ``actuatorfrcrange``.
    """
    gain, gear = float(model.actuator_gainprm[a, 0]), float(model.actuator_gear[a, 0])
    lo, hi = -math.inf, math.inf
    if model.actuator_ctrllimited[a]:
        c0, c1 = (float(x) for x in model.actuator_ctrlrange[a])
        lo, hi = sorted((gain * c0, gain * c1))
    if model.actuator_forcelimited[a]:
        f0, f1 = (float(x) for x in model.actuator_forcerange[a])
        lo, hi = max(lo, f0), min(hi, f1)
    lo, hi = sorted((gear * lo, gear * hi)) if gear else (0.0, 0.0)
    joint = int(model.actuator_trnid[a, 0])
    if model.jnt_actfrclimited[joint]:
        j0, j1 = (float(x) for x in model.jnt_actfrcrange[joint])
        lo, hi = max(lo, j0), min(hi, j1)
    return lo, hi


def _limits_from_xml(root: ET.Element) -> dict[str, float]:
    """``{joint: limit}`` from the ``<motor>`` elements' own attributes and the top default."""
    default = root.find("default/motor")
    base = dict(default.attrib) if default is not None else {}
    out: dict[str, float] = {}
    for motor in root.iterfind("actuator/motor"):
        attributes = {**base, **motor.attrib}
        joint = attributes.get("joint")
        if joint is None:
            continue
        gear = abs(float(attributes.get("gear", "1").split()[0]))
        limit = math.inf
        for key, scale in (("ctrl", gear), ("force", gear)):  # (forcerange: before the gear)
            bounds = attributes.get(f"{key}range")
            limited = attributes.get(f"{key}limited", "auto")
            if bounds and limited in ("true", "auto"):
                limit = min(limit, scale * max(abs(float(x)) for x in bounds.split()))
        out[joint] = out.get(joint, 0.0) + limit
    return out
