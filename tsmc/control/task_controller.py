r"""The laws of the paper on a frame task: the tool follows a path (issue 27, part 2).

:class:`TaskSpaceController` runs the same per-coordinate step as :class:`tsmc.TSMCController`
— every law, explicit or implicit, with time-delay estimation — on the coordinates of a
:class:`tsmc.control.task.FrameTask` instead of the joints:

1. the task error :math:`e` and :math:`\dot e = J\dot q - \dot x_d` (``LOCAL_WORLD_ALIGNED``);
2. the step: :math:`s = \dot e + \lambda e` per coordinate and the task acceleration
   :math:`a_x = \ddot x_d - \lambda\dot e - \hat d - w` (the law's reaching term w, TDE's
   :math:`\hat d`);
3. :math:`\ddot q = J^{+}(a_x - \dot J\dot q) + N\ddot q_0`, :math:`J^{+}` the damped
   least-squares inverse (exact away from singularities), :math:`\ddot q_0` the posture's PD
   in the null space N (Khatib's operational space, resolved at the acceleration level);
4. one ``pin.rnea`` with the known terms, plus the known joint friction.

Effort and rate limits (``saturate``, ``effort_limit``, ``rate_limit``) act on the joint
torques as in the joint controller, and what a limit withholds, :math:`J M^{-1}\Delta u`, goes
back to the step (no windup); a computation ``delay`` is predicted over the task accelerations
in flight, as the joint controller predicts over its commands.

On encoders alone (``estimator="eso"`` or ``velocity_filter="levant"``) the velocity is
observed where it is measured, per joint (:class:`tsmc.control.estimators.JointObserver`): a
redundant arm's joint velocity is not given by its tool's, so the step on the task
coordinates could not estimate it. The observer's :math:`\hat{\dot q}` serves every term that
needs the velocity (:math:`\dot e = J\hat{\dot q} - \dot x_d`, the drift, the inverse
dynamics, the posture's damping, the friction), and the ESO's joint disturbance
:math:`\hat d_q` is cancelled in the joint acceleration, :math:`\ddot q \leftarrow \ddot q -
\hat d_q`: the task sees :math:`J\hat d_q` fed forward (``state.disturbance``), the posture
the rest. What the joint controller has and this one does not yet: an underactuated map,
``known_forces``, ``viscous_from`` other than measured: each is an error naming it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError
from ..robots.robot import Robot, load_robot
from . import estimators, limits, step
from .actuation import FullyActuated
from .controller import (
    VELOCITY_FILTERS,
    ControllerState,
    TSMCController,
    _check_dt,
    _vector,
    choice,
)
from .task import FrameTask, as_pose, as_position, compiled_resolve, damped_inverse, resolve

__all__ = ["TaskSpaceController", "TaskState"]

_UNSUPPORTED = {
    "actuated": None,
    "outputs": None,
    "known_forces": None,
    "viscous_from": "measured",
}
"""Joint-controller options a task controller does not take yet, with their only value."""


def _observer_options(options: dict[str, Any], nv: int) -> dict[str, Any]:
    """Take the joint observer's options out of ``options`` (the step does not see them).

    Returns:
        ``{"kind": "eso" | "levant" | None, "order", "bandwidth", "lipschitz"}``, checked
        (one value per joint; None where unused).

    Raises:
        InvalidInputError: an observer option without its observer, both observers, or a
            bad value (named).
    """
    eso = options.get("estimator") == "eso"
    if eso:
        del options["estimator"]
    velocity_filter = choice(
        "velocity_filter", options.pop("velocity_filter", None), VELOCITY_FILTERS
    )
    order, bandwidth, lipschitz = estimators.check_observers(
        eso, velocity_filter, options.pop("eso_bandwidth", None),
        options.pop("eso_order", estimators.DEFAULT_ESO_ORDER),
        options.pop("levant_lipschitz", None), nv, per="joint",
    )  # fmt: skip
    kind = "eso" if eso else ("levant" if velocity_filter is not None else None)
    return {"kind": kind, "order": order, "bandwidth": bandwidth, "lipschitz": lipschitz}


@dataclass(frozen=True)
class TaskState(ControllerState):
    r""":class:`tsmc.ControllerState` of the task coordinates, and the task's own.

    ``s``, ``e``, ``v`` (the task acceleration :math:`a_x`), ``dhat``, ``disturbance`` are per
    task coordinate [m or rad, /s, /s²].

    Attributes:
        sigma_min: the smallest singular value of J at the last step.
        damping: the damped least-squares λ of the last step (0 away from a singularity).
        posture_error: :math:`q_{rest} \ominus q` at the last step (nv,) [rad].
        joint_velocity: the joint velocity the last step used (nv,): the measured q̇, or the
            observer's :math:`\hat{\dot q}` [rad/s].
        joint_disturbance: the ESO's :math:`\hat d_q` (nv,) the last step cancelled, or None
            [rad/s²].
    """

    sigma_min: float = math.nan
    damping: float = 0.0
    posture_error: np.ndarray | None = None
    joint_velocity: np.ndarray | None = None
    joint_disturbance: np.ndarray | None = None


class _TaskActuation(FullyActuated):
    """Every joint actuated, the task's coordinates as the outputs; friction kept aside."""

    def __init__(self, robot: Robot, known: frozenset[str], dim: int) -> None:
        super().__init__(robot.model, robot.damping, robot.friction, known)
        self.outputs = np.arange(dim)
        # The step adds joint friction per output, and the outputs are task coordinates:
        # the controller adds it itself (TaskSpaceController._friction_torque).
        self.joint_viscous, self.joint_dry = self.viscous, self.dry
        self.viscous = self.dry = self.friction = False


class TaskSpaceController(TSMCController):
    r"""A sliding-mode law on the position or pose of one frame of the robot.

    Args:
        robot: a :class:`tsmc.Robot` or anything :func:`tsmc.load_robot` takes.
        task: a :class:`~tsmc.control.task.FrameTask` of this robot, or a frame's name (its
            position task).
        law: as for :class:`tsmc.TSMCController` (default ``"barrier"``); its gains per task
            coordinate (λ in 1/s, ...).
        posture: the rest configuration the null space is pulled to (nq,); default the
            configuration of the first :meth:`compute` (the arm keeps the posture it started
            in).
        posture_kp: the posture PD's stiffness [1/s²].
        posture_kd: its damping [1/s].
        singular_threshold: the singular value of J below which the damping starts (the
            panda's pose task has σ_min ≈ 0.22 about its ready configuration, 0.0038
            stretched out) [m or rad per rad].
        max_damping: the damping λ_max at a singularity. The defaults (0.2, 0.5) keep the
            panda's joints below 10 rad/s while its hand's position is pulled 0.75 m out,
            beyond its reach, and below 4 rad/s while its pose follows a circle moved past
            its reach (λ_max 0.2: 148 rad/s there); at (0.05, 0.05) or (0.1, 0.1) the
            first whips at 75–300 rad/s (tests/test_task_controller.py,
            docs/task_space.md). Damping withholds what the tool lags by: at 0.2 m out,
            1.4e-3 m with λ_max 0.5, 1.5e-4 with 0.2.
        **options: the joint controller's ``known``, ``dt``, ``discretization``,
            ``estimator`` (``"tde"`` on the task coordinates, or ``"eso"``: the joint observer),
            ``tde_tau``, ``velocity_filter="levant"`` (the joint observer, model-free),
            ``eso_bandwidth`` and ``levant_lipschitz`` (one, or one per joint: nv; L bounds
            :math:`|\ddot q|` here, not :math:`|\ddot e|`), ``eso_order``, ``saturate``,
            ``effort_limit``, ``rate_limit``, ``delay``, ``coulomb_from``, ``backend``,
            ``printed_lambda``, and the law's gains.

    Raises:
        InvalidInputError: a task of another robot, bad posture gains, or an option the task
            controller does not take yet (named).
    """

    def __init__(
        self,
        robot: Robot | str,
        task: FrameTask | str,
        law: Any = "barrier",
        *,
        posture: np.ndarray | None = None,
        posture_kp: float = 25.0,
        posture_kd: float = 10.0,
        singular_threshold: float = 0.2,
        max_damping: float = 0.5,
        **options: Any,
    ) -> None:
        robot = load_robot(robot)
        task = FrameTask(robot, task) if isinstance(task, str) else task
        if not isinstance(task, FrameTask):
            raise InvalidInputError("task", f"expected a FrameTask or a frame name, got {task!r}")
        if task.robot.model.nv != robot.model.nv or task.robot.name != robot.name:
            raise InvalidInputError(
                "task", f"the task is on {task.robot.name}, the controller on {robot.name}"
            )
        for name, only in _UNSUPPORTED.items():
            if name in options and options[name] != only:
                raise InvalidInputError(
                    name, "a task-space controller does not take it yet (issue 27's next part)"
                )
        observer = _observer_options(options, robot.model.nv)
        for name, value in (("posture_kp", posture_kp), ("posture_kd", posture_kd)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise InvalidInputError(name, f"expected a finite gain >= 0, got {value!r}")
        self.task = task
        super().__init__(robot, law, **options)
        self.posture_kp, self.posture_kd = float(posture_kp), float(posture_kd)
        self.singular_threshold, self.max_damping = singular_threshold, max_damping
        self._posture_given = posture is not None
        self.posture = None if posture is None else _vector("posture", posture, self._nq)
        self._dim = task.dim
        self._zeros_task = np.zeros(task.dim)
        self._sigma_min, self._damping = math.nan, 0.0
        self._posture_error = np.zeros(self._nv)
        self._qdd, self._shortfall = np.zeros(self._nv), np.zeros(task.dim)
        actuation = self.actuation
        self._joint_friction = actuation.joint_viscous or actuation.joint_dry
        self._resolve = resolve if self.backend != "numba" else compiled_resolve()
        self._observe(observer)

    def _observe(self, options: dict[str, Any]) -> None:
        """The joint observer of ``estimator="eso"`` / ``velocity_filter="levant"``, or none."""
        kind = options["kind"]
        if kind == "eso":
            self.estimator = "eso"
        self.velocity_filter = "levant" if kind == "levant" else None
        self.eso_order, self.eso_bandwidth = options["order"], options["bandwidth"]
        self.levant_lipschitz = options["lipschitz"]
        self.estimates_velocity = kind is not None
        self._observer = None
        if kind is not None:
            self._observer = estimators.JointObserver(
                self._model, kind, self.eso_bandwidth, self.eso_order, self.levant_lipschitz,
                self._euclidean,
            )  # fmt: skip
        self._reset_observer()

    def _reset_observer(self) -> None:
        self._joint_velocity = np.zeros(self._nv)
        self._joint_disturbance = np.zeros(self._nv)
        self._observed_jacobian = np.zeros((self._dim, self._nv))  # (J of the last d̂_q)
        # the joint accelerations in flight (a delay), and the one applied over the last period
        self._flight = [np.zeros(self._nv) for _ in range(self.delay)]
        self._applied_acceleration = np.zeros(self._nv)
        if self._observer is not None:
            self._observer.reset()

    def _actuation(self, actuated, outputs, tol) -> FullyActuated:  # (refused: see __init__)
        return _TaskActuation(self.robot, self.known, self.task.dim)

    # --- the hot path -----------------------------------------------------------------------

    def compute(  # type: ignore[override]
        self,
        q: np.ndarray,
        dq: np.ndarray,
        xd: np.ndarray | pin.SE3,
        dxd: np.ndarray | None = None,
        ddxd: np.ndarray | None = None,
        dt: float | None = None,
    ) -> np.ndarray:
        r"""One control step: the joint torques that move the frame along the target.

        Args:
            q: measured configuration (nq,) [rad].
            dq: measured velocity (nv,) [rad/s].
            xd: the target: a position (3,) [m], or a pose (``pin.SE3`` or a 4×4).
            dxd: its velocity, (3,) or spatial (6,: linear, then angular) in
                ``LOCAL_WORLD_ALIGNED`` [m/s, rad/s] (a task on chosen axes: those, or all
                three); default zero.
            ddxd: its acceleration, the same shape [m/s², rad/s²]; default zero.
            dt: the period since the previous step [s]; default the controller's ``dt``.

        Returns:
            The joint torques (nv,) [N m]. A new array.

        Raises:
            InvalidInputError: a wrong shape, a NaN/inf, a pose where a position is expected
                (or the reverse), a rotation that is not orthonormal: naming the argument.
        """
        task, observer = self.task, self._observer
        q = _vector("q", q, self._nq)
        if dq is not None or observer is None:
            dq = self._no_velocity() if dq is None else _vector("dq", dq, self._nv)
        dxd = self._zeros_task if dxd is None else self._rate("dxd", dxd)
        ddxd = self._zeros_task if ddxd is None else self._rate("ddxd", ddxd)
        dt = self.dt if dt is None else _check_dt(dt)
        target = as_position(xd) if task.kind == "position" else as_pose(xd)
        disturbance = None
        if observer is None:
            speed = dq
        else:  # the joint velocity (and disturbance) observed from q
            speed, disturbance = observer.update(q, dq, self._applied_acceleration, dt)
        R, p, J, drift = task.kinematics(q, speed)
        e = task.error_at(R, p, target)
        law_step = self._step
        if self._fresh and self._rate_limited_any:
            self._first_command(q, speed)
        status, a_x = law_step.run(e, J @ speed, self._zeros_task, dxd, ddxd, dt)
        held = 0
        if not status & step.NON_FINITE:
            if self.posture is None:
                self.posture = q.copy()
            if self._euclidean:
                self._posture_error = self.posture - q
            else:
                self._posture_error = pin.difference(self._model, q, self.posture)
            qdd0 = self.posture_kp * self._posture_error - self.posture_kd * speed
            qdd = self._resolved(J, np.subtract(a_x, drift), qdd0)
            if disturbance is not None and self.estimator == "eso":
                qdd = qdd - disturbance  # the ESO's d̂_q cancelled where it acts
            u = self.actuation.rnea(q, speed, qdd)
            if self._joint_friction:
                u += self._friction_torque(speed, J, dxd)
            # the limits alone (no PER_OUTPUT: inputs are joints, outputs task coordinates)
            held = law_step.finish(u, self._limits, self._finish_mode & limits.LIMITED, dt)
        if status & step.NON_FINITE or held < 0:
            names = {"q": q, "dq": speed, "dxd": dxd, "ddxd": ddxd}
            bad = [name for name, value in names.items() if not np.all(np.isfinite(value))]
            raise InvalidInputError(
                bad[0] if bad else "xd",
                "expected finite numbers" + ("" if bad else ": the target or the step is not"),
            )
        if held:
            self._held_in_task(q, J)
        if observer is not None:
            self._observed(q, J, speed, disturbance, qdd, held)
        else:
            self._joint_velocity = speed.copy()
        law_step.commit(status, dt, self._t)
        self._fresh = False
        self._t += dt
        self._steps += 1
        return u

    def _observed(
        self, q: np.ndarray, J: np.ndarray, speed: np.ndarray, disturbance: np.ndarray,
        qdd: np.ndarray, held: int,
    ) -> None:  # fmt: skip
        r"""Keep the observer's estimates, and the joint acceleration this command applies.

        What a limit withheld, :math:`M^{-1}\Delta u`, is part of it; with a ``delay`` the
        observer's next period applies the command of ``delay`` steps ago (the holding
        torque's zero acceleration before the first).
        """
        self._observer.commit()
        self._joint_velocity, self._joint_disturbance = speed, disturbance
        self._observed_jacobian = J
        applied = qdd.copy()
        if held:
            applied += self._inertia_solve(q, np.array(self._limits[limits.DELTA]))
        self._flight.append(applied)
        self._applied_acceleration = self._flight.pop(0)

    def _rate(self, name: str, value: Any) -> np.ndarray:
        """A target velocity or acceleration: (dim,), or (3,) of a task on chosen axes."""
        task = self.task
        if task.axes is not None and np.shape(value) == (3,):
            return _vector(name, value, 3)[task.rows]
        return _vector(name, value, self._dim)

    def _resolved(self, J: np.ndarray, wanted: np.ndarray, qdd0: np.ndarray) -> np.ndarray:
        r""":math:`\ddot q = J^{+} w + N\ddot q_0` (:func:`tsmc.control.task.resolve`)."""
        qdd, shortfall = self._qdd, self._shortfall
        JT = np.ascontiguousarray(J.T)
        sigma, damping = self._resolve(
            J, JT, wanted, qdd0, self.singular_threshold, self.max_damping, qdd, shortfall
        )
        if sigma < 0.0:  # J without full row rank: the SVD
            inverse = damped_inverse(J, self.singular_threshold, self.max_damping)
            sigma, damping = inverse.sigma_min, inverse.damping
            task = inverse.pinv @ wanted
            qdd[:] = task + inverse.null @ qdd0
            shortfall[:] = J @ task - wanted
        self._sigma_min, self._damping = sigma, damping
        if damping > 0.0:
            self._withheld(shortfall)
        return qdd

    def _held_in_task(self, q: np.ndarray, J: np.ndarray) -> None:
        r"""A torque held at a limit: the task acceleration it withholds, :math:`J M^{-1}\Delta u`.

        (Δu: applied − commanded, from the limits' block; :meth:`_withheld` tells the step.)
        """
        if self._tracks_applied:
            delta = np.array(self._limits[limits.DELTA])
            self._withheld(J @ self._inertia_solve(q, delta))
        else:
            self._step.hold_all()

    def _withheld(self, da: np.ndarray) -> None:
        r"""The task got :math:`a_x + \Delta a` only (a limit, or the damping near a singularity).

        Like a command held at a limit in joint space (:meth:`TSMCController._held`): the step
        is told what was applied (TDE's r and its estimate do not wind up on an acceleration
        the arm does not make) and every task coordinate counts as held (the adaptation's
        conditional integration stops: D̂ does not grow on an error the arm cannot reduce).
        """
        self._step.hold_all()
        if self._tracks_applied:
            self._step.applied(da)

    def _holding_friction(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray | float:
        """The known joint friction in :meth:`holding_torque`: no task velocity asked."""
        if not self._joint_friction:
            return 0.0
        return self._friction_torque(dq, self.task.jacobian(q), np.zeros(self._dim))

    def _friction_torque(self, dq: np.ndarray, J: np.ndarray, dxd: np.ndarray) -> np.ndarray:
        r"""The known joint friction: :math:`F_d\dot q + F_s\,\mathrm{sgn}(\cdot)`.

        The Coulomb term's sign is the measured q̇'s, or with ``coulomb_from="reference"`` the
        joint velocity the target asks for, :math:`J^{+}\dot x_d` (a joint at rest under a
        moving tool does not flip its Coulomb torque with the noise of q̇).
        """
        actuation = self.actuation
        out = actuation.damping * dq if actuation.joint_viscous else np.zeros(self._nv)
        if actuation.joint_dry:
            if self.coulomb_from == "reference":
                direction = J.T @ np.linalg.lstsq(J @ J.T, dxd, rcond=1e-12)[0]
                # a joint the target does not move (to rounding) has sgn 0, not rounding's sign
                direction[np.abs(direction) < 1e-9 * (np.abs(direction).max() + 1e-300)] = 0.0
            else:
                direction = dq
            out += actuation.coulomb * np.sign(direction)
        return out

    @property
    def state(self) -> TaskState:
        """A snapshot (copies) after the last step: the task's coordinates and J's conditioning."""
        base = super().state
        return TaskState(
            **{f: getattr(base, f) for f in ControllerState.__dataclass_fields__},
            sigma_min=self._sigma_min,
            damping=self._damping,
            posture_error=self._posture_error.copy(),
            joint_velocity=self._joint_velocity.copy(),
            joint_disturbance=(self._joint_disturbance.copy() if self.estimator == "eso" else None),
        )

    @property
    def disturbance(self) -> np.ndarray | None:
        r"""The estimate fed forward, per task coordinate: TDE's, or the ESO's :math:`J\hat d_q`."""
        if self.estimator == "eso":
            return self._observed_jacobian @ self._joint_disturbance
        return super().disturbance

    def reset(self) -> None:
        """Back to a fresh controller (same gains; the posture taken again if not given)."""
        super().reset()
        if not self._posture_given:
            self.posture = None
        self._sigma_min, self._damping = math.nan, 0.0
        self._reset_observer()

    def __repr__(self) -> str:
        return (
            f"TaskSpaceController(robot={self.robot.name!r}, task={self.task!r}, "
            f"law={self.law_name!r}, discretization={self.discretization!r}, "
            f"estimator={self.estimator!r})"
        )
