"""Locked joints: a robot with some joints held at fixed values, as a reduced model.

A gripper the user does not control, or a joint a task keeps still, is locked out of the
model (``load_robot(source, locked=[...])`` or ``locked={name: value}``):
``pin.buildReducedModel`` welds each locked joint at its value, so the controller's model
and tsmc's own plant have only the joints that move; M and the nonlinear effects of the
reduced model are the full model's sub-blocks with the locked joints at their values
(tests/test_mjcf.py). :attr:`tsmc.Robot.locked` keeps the names and values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

import pinocchio as pin

from ..exceptions import InvalidInputError, UnknownJointError

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["lock_joints"]


def lock_joints(robot: Robot, locked: Iterable[str] | Mapping[str, float | None] | str) -> Robot:
    """``robot`` with the joints ``locked`` held at their values (None: the neutral one).

    Args:
        robot: the robot.
        locked: joint names (each held at its neutral value: 0 rad or 0 m), or
            ``{name: value}`` [rad or m; a continuous joint's angle].

    Raises:
        UnknownJointError: (``locked``) a name the robot has no joint of, listing its joints.
        InvalidInputError: (``locked``) a joint of more than one DoF, a value that is not a
            finite number or lies outside the joint's range, or every joint locked.
    """
    model = robot.model
    names = list(model.names[1:])
    if isinstance(locked, str):
        locked = [locked]
    items = dict(locked) if isinstance(locked, Mapping) else dict.fromkeys(locked)
    for name in items:
        if name not in names:
            raise UnknownJointError("locked", str(name), names)
    if len(items) >= len(names):
        raise InvalidInputError("locked", "every joint would be locked: nothing left to control")
    q_ref = pin.neutral(model)
    values: dict[str, float] = {}
    for name, value in items.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1:
            raise InvalidInputError(
                "locked", f"joint {name!r} has {joint.nv} DoFs: tsmc locks 1-DoF joints"
            )
        values[name] = _value(name, value, joint, model)
        if joint.nq == 1:
            q_ref[joint.idx_q] = values[name]
        else:  # a continuous joint: (cos θ, sin θ)
            q_ref[joint.idx_q : joint.idx_q + 2] = math.cos(values[name]), math.sin(values[name])
    ids = sorted(model.getJointId(name) for name in items)
    reduced = pin.buildReducedModel(model, ids, q_ref)
    mimic = {k: v for k, v in robot.mimic_joints.items() if k not in values and v[0] not in values}
    return dataclasses.replace(
        robot, model=reduced, locked={**robot.locked, **values}, mimic_joints=mimic
    )


def _value(name: str, value: object, joint: pin.JointModel, model: pin.Model) -> float:
    """A locked joint's value, checked: finite, within the joint's range (0 if None)."""
    if value is None:
        return 0.0
    if isinstance(value, bool | str | bytes):
        raise InvalidInputError("locked", f"joint {name!r}: expected a number, got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(
            "locked", f"joint {name!r}: expected a number, got {value!r}"
        ) from None
    if not math.isfinite(number):
        raise InvalidInputError("locked", f"joint {name!r}: expected a finite value, got {value}")
    if joint.nq == 1:
        lower = float(model.lowerPositionLimit[joint.idx_q])
        upper = float(model.upperPositionLimit[joint.idx_q])
        if not lower <= number <= upper:
            raise InvalidInputError(
                "locked", f"joint {name!r}: {number:g} is outside its range [{lower:g}, {upper:g}]"
            )
    return number
