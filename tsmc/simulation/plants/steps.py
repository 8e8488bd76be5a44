r"""How finely a plant must be stepped, and the warnings before a run about its passive modes.

Small links with URDF damping are stiff: RK4 takes the steps their fastest passive mode needs
(:func:`stable_substeps`); a joint whose damping time constant I/c is shorter than the control
period cannot be tracked by a sampled-data torque controller (:func:`warn_stiff_joints`); and
a run of many RK4 steps per period is slow (:func:`warn_long_run`). Each reads the plant's
Pinocchio model at q0, its viscous damping and its springs (:class:`PassiveDynamics`).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
import pinocchio as pin

from ...exceptions import TsmcWarning, warn
from ...robots.robot import check_inertia
from ..dofs import dof_name

__all__ = [
    "LONG_RUN_SUBSTEPS",
    "NO_FORWARD_DYNAMICS",
    "PassiveDynamics",
    "damping_time_constants",
    "stable_substeps",
    "warn_long_run",
    "warn_stiff_joints",
]


class PassiveDynamics(Protocol):
    """What the checks read of a plant (tsmc's RK4 plant has it)."""

    model: pin.Model
    data: pin.Data
    damping: np.ndarray
    """Viscous friction per DoF, F_d [N m s/rad]."""
    stiffness: np.ndarray | None
    """Spring per DoF, K [N m/rad], or None."""


NO_FORWARD_DYNAMICS = (
    "simulate cannot integrate it: give the links an <inertial> or add rotor inertia "
    "(load_robot(..., armature=...))"
)
"""What a plant without forward dynamics at q0 is told to do (see ``check_inertia``)."""

# RK4's stability interval on the negative real axis is about [-2.785, 0] and on the imaginary
# axis about [-2.83i, 2.83i]; a margin keeps the integration accurate, not just bounded.
_RK4_SAFE_STEP = 2.0


def stable_substeps(plant: PassiveDynamics, q: np.ndarray, dt: float) -> int:
    r"""RK4 steps per control period so that the plant's fastest passive mode is integrated.

    Small links with URDF damping are stiff: a wrist of inertia 1e-4 kg m² with damping
    2 N m s/rad relaxes in 50 µs, and RK4 at 1 ms would blow up. The fastest rates are the
    eigenvalues of :math:`M^{-1}F_d` (viscous) and the square roots of those of
    :math:`M^{-1}K` (springs) at ``q``; the step h is chosen with :math:`h\,\lambda_{max} \le 2`.

    Raises:
        SingularInertiaError: M(q) is singular or nearly so (see :func:`tsmc.robot.check_inertia`):
            the plant has no forward dynamics there.
    """
    check_inertia(plant.model, q, source="the plant", where="q0", remedy=NO_FORWARD_DYNAMICS)
    M = pin.crba(plant.model, plant.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    Minv = np.linalg.inv(M)
    rate = 0.0
    if np.any(plant.damping):
        rate = max(rate, float(np.max(np.real(np.linalg.eigvals(Minv * plant.damping)))))
    if plant.stiffness is not None and np.any(plant.stiffness):
        omega2 = np.max(np.real(np.linalg.eigvals(Minv * plant.stiffness)))
        rate = max(rate, math.sqrt(max(float(omega2), 0.0)))
    return max(1, math.ceil(dt * rate / _RK4_SAFE_STEP))


def warn_stiff_joints(plant: PassiveDynamics, q: np.ndarray, dt: float) -> None:
    """Warn about joints whose viscous damping outruns a sampled-data torque controller.

    With zero-order hold, a joint of inertia I and damping c reaches its terminal speed in
    about I/c; when that is shorter than the control period, a torque command changes the
    speed by about (I/c)·v per period instead of dt·v, and no torque-level law can track it.
    This is nearly always a URDF without armature (reflected rotor inertia).

    Raises:
        SingularInertiaError: M(q) is singular or nearly so: the plant cannot be simulated
            (checked here too, since ``stable_substeps`` is skipped when substeps are given).
    """
    check_inertia(plant.model, q, source="the plant", where="q0", remedy=NO_FORWARD_DYNAMICS)
    if not np.any(plant.damping):
        return
    time_constant = damping_time_constants(plant, q)
    stiff = np.flatnonzero(time_constant < dt)
    if stiff.size:
        names = ", ".join(
            f"{dof_name(plant.model, i)} ({time_constant[i] * 1e6:.0f} µs)" for i in stiff
        )
        warn(
            f"joints whose damping time constant I/c is shorter than the control period "
            f"({dt * 1e3:g} ms): {names}; a sampled-data torque controller cannot track them "
            "well. The URDF probably lacks armature: load_robot(..., armature=...) adds it.",
            TsmcWarning,
        )


def damping_time_constants(plant: PassiveDynamics, q: np.ndarray) -> np.ndarray:
    """Per DoF, I/c: its inertia M_ii(q) over its viscous damping (inf where undamped) [s]."""
    M = pin.crba(plant.model, plant.data, q)
    with np.errstate(divide="ignore"):
        return np.where(plant.damping > 0, np.diag(M) / plant.damping, np.inf)


# More RK4 steps per control period than this is a run worth warning about before it starts.
LONG_RUN_SUBSTEPS = 20


def warn_long_run(plant: PassiveDynamics, q: np.ndarray, dt: float, substeps: int) -> None:
    """Warn, before it starts, about a run whose plant needs many RK4 steps per period.

    Each substep costs four forward-dynamics calls: 810 substeps (the Allegro hand's
    fingertips at 1 kHz) make a run some hundred times slower than one substep would. The
    message names the joint with the shortest damping time constant I/c and the ways out.
    """
    if substeps <= LONG_RUN_SUBSTEPS:
        return
    why = ""
    if np.any(plant.damping):
        time_constant = damping_time_constants(plant, q)
        i = int(np.argmin(time_constant))
        why = (
            f" (the fastest passive mode: joint {dof_name(plant.model, i)!r}, damping time "
            f"constant I/c = {time_constant[i] * 1e6:.3g} µs)"
        )
    warn(
        f"the plant needs {substeps} RK4 steps per control period of {dt * 1e3:g} ms{why}: "
        f"{4 * substeps} forward-dynamics calls per period, so this run will take long. Ways "
        "out: add the drives' reflected inertia (load_robot(..., armature=...), tsmc run "
        "--armature), which real arms have and URDFs omit; or pass substeps= yourself (RK4 "
        "may then be unstable on that joint).",
        TsmcWarning,
    )
