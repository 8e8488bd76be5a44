"""A model's degrees of freedom as results and messages name them: name, unit, configuration index.

Each takes a velocity index (a DoF) of a Pinocchio model and finds the joint it belongs to.
"""

from __future__ import annotations

import pinocchio as pin

__all__ = ["dof_name", "dof_unit", "q_index"]


def dof_name(model: pin.Model, index: int) -> str:
    """Name of the joint of velocity index ``index`` (suffixed for multi-DoF joints)."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= index < joint.idx_v + joint.nv:
            name = model.names[j]
            return name if joint.nv == 1 else f"{name}[{index - joint.idx_v}]"
    return f"dof{index}"


def dof_unit(model: pin.Model, v_index: int) -> str:
    """``"m"`` for a DoF of a prismatic joint, else ``"rad"``."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= v_index < joint.idx_v + joint.nv:
            kind = joint.shortname()  # JointModelPX, ..., JointModelPrismaticUnaligned
            return "m" if "Prismatic" in kind or kind[-2:-1] == "P" else "rad"
    return "rad"


def q_index(model: pin.Model, v_index: int) -> int | None:
    """The configuration index of a 1-DoF joint's velocity index (None for other joints)."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= v_index < joint.idx_v + joint.nv:
            return joint.idx_q if joint.nq == joint.nv == 1 else None
    return None
