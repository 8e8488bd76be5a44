r"""An MJCF's motor actuators as the way the MuJoCo plant applies the controller's torque.

A user's MJCF of an arm usually has a ``<motor>`` on each joint: the torque the model expects
is ``gear × ctrl`` (a motor's gain is 1), clamped by MuJoCo at ``ctrlrange`` (× gear), at
``forcerange`` and at the joint's ``actuatorfrcrange``. When the plant's MJCF has them, the
controller's torque on a joint goes through its motor (``ctrl = τ / (gear · gain)``, held over
the period like the torque) instead of ``qfrc_applied``, and :func:`route` reads the bounds
the motors put on the torque, so the plant reports the torque MuJoCo actually applied.

What :func:`route` decides, per actuator of the MuJoCo model:

* a **motor** (no dynamics, fixed gain, no bias) on the joint of a controlled DoF carries that
  DoF's torque; a DoF without one gets its torque as ``qfrc_applied`` (as for a URDF);
* a **position, velocity or other servo** (an affine bias, activation dynamics, an affine gain)
  acting on a controlled DoF is an error that names it: it would fight the controller, and
  switching it off silently would not be the user's model;
* two motors on one DoF are an error (which one carries the torque?);
* an actuator that acts on no controlled DoF (a gripper's, on a locked finger or through a
  tendon that only moves the fingers) is switched off (zero gain and bias), and named in
  :attr:`Motors.switched_off`.

Whether an actuator acts on a DoF is read from MuJoCo's actuator moments at the model's
reference configuration (``qpos0``), so a tendon or site transmission is judged by what it
moves, not by its kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...exceptions import InvalidInputError
from ...robots.mjcf import motor_bounds

if TYPE_CHECKING:
    import mujoco as mj

__all__ = ["Motors", "route"]


@dataclass(frozen=True)
class Motors:
    """Which controlled DoFs a motor drives, and the bounds the motors put on their torque.

    Attributes:
        dofs: the velocity indices (the controller's, Pinocchio order) driven by a motor.
        ids: the motor of each (MuJoCo actuator index), in the order of ``dofs``.
        names: their names (``"#k"`` for an unnamed actuator).
        per_ctrl: the generalized force of one unit of ``ctrl``, ``gear × gain`` [N m or N].
        lower, upper: per velocity index of the robot, the least and greatest generalized
            force the motors can give (``∓inf`` where no motor or no limit) [N m or N].
        switched_off: the actuators that act on no controlled DoF, switched off by the plant.
    """

    dofs: np.ndarray
    ids: np.ndarray
    names: tuple[str, ...]
    per_ctrl: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    switched_off: tuple[str, ...]

    @property
    def any(self) -> bool:
        """Whether any controlled DoF is driven through a motor."""
        return bool(self.dofs.size)

    @property
    def limited(self) -> bool:
        """Whether any motor bounds its torque."""
        return bool(np.isfinite(self.lower).any() or np.isfinite(self.upper).any())


def route(mujoco, model: mj.MjModel, dof: np.ndarray, joint_names: list[str]) -> Motors:
    """The motors that carry the controller's torque, and the actuators to switch off.

    Args:
        mujoco: the mujoco module.
        model: the plant's compiled ``MjModel`` (changed: the actuators that act on no
            controlled DoF get zero gain and bias).
        dof: per velocity index of the robot, its MuJoCo DoF address (``JointMap.dof``).
        joint_names: per velocity index, the robot's joint name (for messages).

    Raises:
        InvalidInputError: (``mjcf``) a servo or a second motor on a controlled DoF.
    """
    nv = len(dof)
    lower, upper = np.full(nv, -math.inf), np.full(nv, math.inf)
    index_of = {int(d): i for i, d in enumerate(dof)}
    moments = _moments(mujoco, model)
    driven: dict[int, int] = {}  # velocity index -> actuator
    switched_off = []
    for a in range(model.nu):
        name = _name(mujoco, model, a)
        acts_on = [index_of[int(d)] for d in np.flatnonzero(moments[a]) if int(d) in index_of]
        if not acts_on:
            model.actuator_gainprm[a] = 0.0
            model.actuator_biasprm[a] = 0.0
            switched_off.append(name)
            continue
        joints = ", ".join(repr(joint_names[i]) for i in acts_on)
        kind = _kind(mujoco, model, a)
        direct = int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
        if kind != "motor":
            raise InvalidInputError(
                "mjcf",
                f"actuator {name!r} is a {kind} on joint {joints}, which the controller drives: "
                "tsmc's torque goes through motor actuators (or qfrc_applied); remove the "
                "servo or make it a <motor>",
            )
        if not direct or len(acts_on) != 1:
            raise InvalidInputError(
                "mjcf",
                f"motor {name!r} drives {joints} through a "
                f"{'tendon or site' if not direct else 'coupling'}: tsmc routes each joint's "
                "torque through a motor on that joint alone",
            )
        i = acts_on[0]
        if i in driven:
            other = _name(mujoco, model, driven[i])
            raise InvalidInputError(
                "mjcf",
                f"joint {joints} has two motors ({other!r} and {name!r}): tsmc routes its "
                "torque through one",
            )
        driven[i] = a
        lower[i], upper[i] = motor_bounds(model, a)
    dofs = np.array(sorted(driven), dtype=int)
    ids = np.array([driven[i] for i in dofs], dtype=int)
    per_ctrl = np.array(
        [float(model.actuator_gear[a, 0]) * float(model.actuator_gainprm[a, 0]) for a in ids]
    )
    for i, a, k in zip(dofs, ids, per_ctrl, strict=True):
        if k == 0.0:
            raise InvalidInputError(
                "mjcf",
                f"motor {_name(mujoco, model, a)!r} on joint {joint_names[i]!r} has gear "
                "or gain 0: it cannot apply a torque",
            )
    return Motors(
        dofs=dofs,
        ids=ids,
        names=tuple(_name(mujoco, model, a) for a in ids),
        per_ctrl=per_ctrl,
        lower=lower,
        upper=upper,
        switched_off=tuple(switched_off),
    )


def _name(mujoco, model: mj.MjModel, a: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, int(a)) or f"#{a}"


def _moments(mujoco, model: mj.MjModel) -> np.ndarray:
    """The actuator moment matrix (nu, nv) at ``qpos0``, dense."""
    dense = np.zeros((model.nu, model.nv))
    if model.nu == 0:
        return dense
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mujoco.mju_sparse2dense(
        dense, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind
    )
    return dense


def _kind(mujoco, model: mj.MjModel, a: int) -> str:
    """``"motor"``, or what the actuator is instead, in MJCF's words."""
    dyn, gain, bias = (
        int(model.actuator_dyntype[a]),
        int(model.actuator_gaintype[a]),
        int(model.actuator_biastype[a]),
    )
    if bias == int(mujoco.mjtBias.mjBIAS_AFFINE):
        kp, kv = -float(model.actuator_biasprm[a, 1]), -float(model.actuator_biasprm[a, 2])
        if dyn == int(mujoco.mjtDyn.mjDYN_INTEGRATOR):
            return f"integrated-velocity servo (kp = {kp:g})"
        if kp:
            return f"position servo (kp = {kp:g}" + (f", kv = {kv:g})" if kv else ")")
        if kv:
            return f"velocity servo (kv = {kv:g})"
    plain = dyn == int(mujoco.mjtDyn.mjDYN_NONE) and gain == int(mujoco.mjtGain.mjGAIN_FIXED)
    if plain and not np.any(model.actuator_biasprm[a]):
        return "motor"
    if gain == int(mujoco.mjtGain.mjGAIN_AFFINE):
        return "damper or other affine-gain actuator"
    return "general actuator with its own dynamics or bias"
