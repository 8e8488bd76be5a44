r"""TSMCController: one object that turns a measured state and a reference into torques.

One control step, as data (see the README's architecture):

.. code-block:: text

    q, dq, qd, dqd, ddqd, dt
      → check       shapes, finiteness (cheap)
      → error       e = q ⊖ qd (pin.difference), ė = dq − dqd, restricted to the outputs
      → law         s = ė + λe, v = ddqd − λė − ρ(s) − D̂ sgn(s)   (tsmc.control.laws, .step)
      → actuation   τ = rnea(q, dq, v) + known friction − f(q, dq)   (tsmc.control.actuation)
      → commit      D̂, z, the barrier latch, once τ is finite  (tsmc.control.step)
      → saturate    at the effort limits, if asked (reported)
      → τ
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import (
    ActuationError,
    InvalidGainError,
    InvalidInputError,
    NumericalError,
    TsmcError,
    TsmcWarning,
    UnknownJointError,
    did_you_mean,
    warn,
)
from ..robots.robot import Robot, load_robot
from . import estimators, limits, step
from .actuation import FullyActuated, PartialFeedbackLinearization, known_terms
from .gains import show
from .laws import ComputedTorqueLaw, Gains, Law, StepSpec, make_gains, make_law

__all__ = [
    "BACKENDS",
    "DISCRETIZATIONS",
    "ESTIMATORS",
    "VELOCITY_FILTERS",
    "ControllerState",
    "TSMCController",
]

_F64 = np.dtype(np.float64)
_NDARRAY = np.ndarray
_INF = math.inf

FRICTION_DOMINATED = 0.5
r"""The ratio :math:`F_d\,T/M_{jj}` (the period over the damping's time constant) from which a
joint's viscous compensation takes q̇_d by default (``viscous_from="auto"``)."""


def friction_dominated(model: pin.Model, damping: np.ndarray, dt: float) -> np.ndarray:
    r"""Per DoF, whether :math:`F_d\,T/M_{jj}(q_0) \ge` :data:`FRICTION_DOMINATED` (neutral q_0).

    Such a joint's velocity relaxes within a period (time constant :math:`M_{jj}/F_d` below
    2T), so a compensation :math:`F_d\dot q_k` held over the period is not the damping the
    joint feels.
    """
    return _dominated(_neutral_inertia(model), damping, dt)


def _neutral_inertia(model: pin.Model) -> np.ndarray:
    """The diagonal of M at the neutral configuration, per DoF [kg m², or kg]."""
    return np.array(np.diag(pin.crba(model, model.createData(), pin.neutral(model))))


def _dominated(inertia: np.ndarray, damping: np.ndarray, dt: float) -> np.ndarray:
    """:func:`friction_dominated` of the joints of these inertias and dampings."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(inertia > 0, np.asarray(damping) * dt / inertia, 0.0)
    return ratio >= FRICTION_DOMINATED


DISCRETIZATIONS = ("explicit", "implicit")
"""``TSMCController(discretization=...)``: the law evaluated at the measured s (the paper as
written, forward Euler) or solved at the predicted next s (backward Euler, each piece's root)."""

ESTIMATORS = (None, "tde", "eso")
"""``TSMCController(estimator=...)``: none, time-delay estimation of the lumped disturbance, or
the extended-state observer of the error, its velocity and the disturbance
(:mod:`tsmc.control.estimators`)."""

VELOCITY_FILTERS = (None, "levant")
"""``TSMCController(velocity_filter=...)``: the measured velocity as it is, or Levant's robust
exact differentiator of the measured error (:mod:`tsmc.control.estimators`)."""

BACKENDS = ("auto", "python", "numba")
"""``TSMCController(backend=...)``: ``"numba"`` (the step compiled), ``"python"`` (the same
step uncompiled; ``"numpy"`` is accepted as its former name), or ``"auto"``: numba if it is
installed and the law is made of tsmc's own pieces, else python."""


@dataclass(frozen=True)
class ControllerState:
    r"""A snapshot of the controller's internal state (copies; safe to keep).

    Attributes:
        t: time integrated from the ``dt`` of every step since construction or reset [s].
        steps: number of :meth:`TSMCController.compute` calls since then.
        s: the sliding variable of the last step, per output (eq. 4) [rad/s].
        e: the tracking error :math:`q \ominus q_d` of the last step, per output [rad].
        v: the commanded output acceleration of the last step [rad/s²].
        dhat: per output, :math:`\hat D` after this step's update (the estimate the next
            command starts from) or, where this step's command used the barrier gain
            (switched before this step), that :math:`\hat D_{psd}`; None for laws without
            adaptation [rad/s²].
        dhat_adaptive: per output, the adaptive estimate :math:`\hat D_a` itself (frozen
            where the barrier has switched), or None [rad/s²].
        switched: per output, whether the barrier law has switched to the PSD barrier
            (eq. 31), or None.
        switch_time: :math:`\bar t` per output (NaN until the switch) [s], or None.
        guard_events: per output, samples with :math:`|s| \ge \varepsilon` after the switch
            (see :mod:`tsmc.control.pieces.barrier`), or None.
        z: the super-twisting integral state, or None.
        disturbance: per output, the estimate :math:`\hat d` of the lumped disturbance that
            the last command fed forward (TDE's, filtered, or the ESO's), or None [rad/s²].
        velocity: per output, the velocity the last step used: the measured q̇, or
            :math:`\dot q_d + \hat{\dot e}` where an estimator provides it
            (``estimator="eso"``, ``velocity_filter="levant"``) [rad/s].
        e_estimated: per output, the ESO's estimate :math:`\hat e` of the error, which the
            last step used in place of the measured ``e``; None without the ESO [rad].
        saturated: per actuated input, whether the last command computed was beyond its
            effort limit (and was clipped, with ``saturate=True``).
        rate_limited: per actuated input, whether the last command was held at the rate
            limit (the law asked for more than ``rate_limit · dt`` of change, and the band, not
            the effort limit, is what held it).
        singular: whether the last underactuated step was near-singular (always False for a
            fully actuated robot); ``singular_events`` counts such steps.
        singular_events: see ``singular``.
    """

    t: float
    steps: int
    s: np.ndarray
    e: np.ndarray
    v: np.ndarray
    dhat: np.ndarray | None
    dhat_adaptive: np.ndarray | None
    switched: np.ndarray | None
    switch_time: np.ndarray | None
    guard_events: np.ndarray | None
    z: np.ndarray | None
    disturbance: np.ndarray | None
    velocity: np.ndarray
    e_estimated: np.ndarray | None
    saturated: np.ndarray
    rate_limited: np.ndarray
    singular: bool
    singular_events: int


class TSMCController:
    r"""A terminal sliding mode controller (or a baseline) for any fixed-base robot.

    Args:
        robot: a :class:`tsmc.Robot`, a ``pin.Model``, or anything :func:`tsmc.load_robot`
            accepts (a URDF path or string, a robot name).
        law: the name of a law of :data:`tsmc.LAWS` (default ``"barrier"``, Remark 3 of the
            paper), or a :class:`tsmc.Law` object (e.g. a :class:`tsmc.SlidingModeLaw` with
            pieces of your own), whose gains are its own.
        known: what the controller compensates besides M(q): a subset of
            ``{"coriolis", "gravity", "friction"}`` (friction: the URDF's viscous and Coulomb
            terms). Default: all. The paper's Example 1 treats gravity as unknown:
            ``known={"coriolis", "friction"}``.
        actuated: names of the actuated joints, for an underactuated robot (with ``outputs``).
            Default: every joint, fully actuated.
        outputs: names of the joints whose motion is controlled, as many DoFs as ``actuated``.
        saturate: clip the output at the effort limits (``effort_limit``; inputs with a limit
            <= 0 or infinite are not clipped); clipped inputs are reported in
            ``state.saturated``, and the rest of the step knows what was applied (see
            :mod:`tsmc.control.limits`: TDE, conditional integration of D̂ and z).
        effort_limit: the effort limits ``saturate`` clips at, one value or one per actuated
            input, > 0 (inf: none) [N m, or N]; None: the URDF's.
        rate_limit: None, or the largest rate of change of each input, one value or one per
            actuated input, > 0 (inf: none) [N m/s]: the command returned never moves more
            than ``rate_limit · dt`` from the last one (a real drive's torque-rate limit, e.g.
            Franka's 1000 N m/s); held inputs are reported in ``state.rate_limited``. The first
            command after construction or :meth:`reset` counts from the holding torque
            (:meth:`holding_torque`: what held the arm before the controller started).
        delay: the control periods between a sample and the torque it produces that the
            controller compensates (an int >= 0; 0: none). With ``delay=d`` the command of a
            step is solved at the s it will meet, predicted on the nominal model over the d
            commands still in flight, and TDE compares the last period's motion with the
            command that was applied over it (see :mod:`tsmc.control.step`). Until the first
            command has arrived the drives are taken to apply the holding torque at the first
            sample (:meth:`holding_torque`), as ``Scenario.delay``'s drives do.
        dt: default control period, used to integrate the adaptation laws [s].
        printed_lambda: use :math:`-\lambda\dot q` as printed in eqs. (7), (17), (24), (34)
            instead of :math:`-\lambda\dot e` (an erratum; for literal reproduction only).
        singular_tol: threshold on the smallest singular value of the underactuated map H
            below which it is inverted by damped least squares (see
            :class:`tsmc.control.actuation.PartialFeedbackLinearization`).
        coulomb_from: the velocity whose sign the Coulomb compensation
            :math:`F_s \operatorname{sgn}(\cdot)` uses: ``"measured"`` q̇ (the model-based form,
            as in the paper's g(x, ẋ)) or ``"reference"`` q̇_d (friction feedforward). Sampled
            at a finite rate, sgn(q̇) flips back and forth whenever a joint crosses zero
            velocity and can hold it there (stick-slip chattering); the reference's sign does
            not. The two agree at zero tracking error.
        viscous_from: the velocity the viscous compensation :math:`F_d\,\cdot` multiplies:
            ``"measured"`` q̇ (default, the model-based form), ``"reference"`` q̇_d (a
            feedforward), or ``"auto"``: the reference on a friction-dominated joint, measured
            elsewhere. A joint is friction-dominated when its damping's time constant
            :math:`M_{jj}/F_d` at the neutral configuration is below two periods
            (:math:`F_d\,dt/M_{jj} \ge` :data:`FRICTION_DOMINATED` = 0.5): there a damping
            compensated from q̇ that the plant does not have diverges within a few periods,
            even with TDE (whose estimate lags it by a period); from q̇_d it does not, at 2.5×
            the error when the damping is right. docs/hardware.md has the measurements; the
            controller warns about such joints, naming them.
        known_forces: None, or a callable ``f(q, dq) -> (nv,)``: known generalized forces
            that act **on** the robot besides what the URDF describes (a spring is
            ``f = -K q``: :class:`tsmc.JointSpring`; a gravity balancer, a friction model
            identified on the robot). It is part of the paper's known term g(x, ẋ) of
            eq. (2): the controller commands τ = M v + n_k − f, or for underactuated outputs
            u = H⁻¹(v − g) with g = C M⁻¹(f − n_k) (see :mod:`tsmc.robots.forces`). Called at every
            step with the measured q (nq,) and q̇ (nv,), which it must not modify, and once at
            construction at the neutral configuration and zero velocity, to check it. Do not
            repeat what ``known`` already compensates (the URDF's friction).
        discretization: ``"explicit"`` (default: the paper as written, the law evaluated at
            the measured s) or ``"implicit"``: the robust part solved so that the *next*
            sample of s obeys the law on the nominal model (backward Euler, after Acary and
            Brogliato; each piece's root, :mod:`tsmc.control.pieces`), which removes the
            chattering that sampling adds to the sign and power terms and never crosses the
            barrier. Computed torque has no sliding term: there it changes nothing.
        estimator: None, ``"tde"``: time-delay estimation of the lumped disturbance,
            :math:`\hat d_k = (s_k - s_{k-1})/T + r_{k-1}` (:math:`r` the last period's whole
            robust command), fed forward; the sliding terms then only reject the estimation
            residual, of order :math:`T\dot d`. The first step has :math:`\hat d = 0`. Or
            ``"eso"``: an extended-state observer per output of :math:`\ddot e = a + d`
            from the measured error alone, with the commanded (and applied) error
            acceleration a known (:mod:`tsmc.control.estimators`): the law uses its
            :math:`\hat e` and :math:`\hat{\dot e}` in s and in its known terms, the
            actuation its velocity :math:`\dot q_d + \hat{\dot e}` (fully actuated), and
            :math:`\hat d` is fed forward as TDE's is. It needs no velocity: ``compute(q,
            None, ...)``; a ``dq`` given is used only to start from (else the arm is taken at
            rest at the first sample). TDE is exact to O(T²) on clean sensors and needs
            no tuning; the ESO survives encoder quantisation and a velocity by difference,
            where TDE's 1/T differentiation of s chatters (docs/sensing.md).
        eso_bandwidth: the ESO's bandwidth :math:`\omega_o` [rad/s], one or one per output,
            finite > 0: every pole of its estimation error at :math:`e^{-\omega_o T}`
            (stable for any :math:`\omega_o T`). Higher follows the disturbance faster and
            lets more of the encoder's noise through. None: 130 rad/s.
        eso_order: 4 (default: e, ė, d, ḋ, a ramp disturbance) or 3 (e, ė, d).
        velocity_filter: None, or ``"levant"``: the velocity in s is Levant's robust exact
            differentiator of the measured error (implicit, model-free), not dq (which may
            then be None). Not with the ESO, which provides its own.
        levant_lipschitz: the differentiator's L, a bound on :math:`|\ddot e|` [rad/s²], one
            or one per output, finite > 0; None: 200 rad/s² (it must hold in the reaching
            transient too; above :math:`\varepsilon/(1.1T^2)`, ε the noise, the differentiator
            is the backward difference itself on its sliding set).
        tde_tau: time constant τ of the estimate's low-pass filter, >= 0 [s] (0: none); it
            trades measurement noise, which reaches the estimate as 1/T, against accuracy.
            None (default): 0 without a delay, ``delay · dt`` with one
            (:func:`tsmc.control.limits.default_tau` says why).
        backend: how the control step (:mod:`tsmc.control.step`, the one implementation of every
            law) runs: ``"numba"`` compiled (needs ``pin-tsmc[fast]``), ``"python"`` as plain
            Python on floats (``"numpy"``, its former name, is accepted), or ``"auto"``
            (default): numba where it is installed and the law is made of tsmc's own pieces,
            else python. Both run the same source: same torques, same state.
        **gains: the named law's gains, named after the paper's symbols (``lam``, ``mu``,
            ``eta``, ``m``, ``n``, ``b``, ``psi``, ``eps``, ``dhat0``, ``delta``; baselines
            ``kp``, ``kd``, ``K``, ``phi``, ``k1``, ``k2``); scalars or one value per output.
            Unset gains take the defaults of the law's gains dataclass (:mod:`tsmc.control.laws`).

    Raises:
        UnknownLawError: ``law`` is neither a name of :data:`tsmc.LAWS` nor a law object.
        InvalidGainError: a gain is unknown to the law, out of range, or of the wrong length
            (or given besides a law object).
        UnknownJointError: a name in ``actuated`` or ``outputs`` is not a joint of the robot.
        ActuationError: ``actuated`` and ``outputs`` do not have the same number of DoFs.
        InvalidInputError: ``known``, ``dt``, ``coulomb_from``, ``discretization``,
            ``estimator``, ``tde_tau``, ``effort_limit``, ``rate_limit``, ``delay`` or
            ``backend`` is invalid, or ``known_forces`` is not
            a callable returning a finite vector of shape (nv,) (or raised when called).
        SingularInertiaError: an underactuated robot whose M is singular at the neutral
            configuration (the map H needs M⁻¹).
    """

    def __init__(
        self,
        robot: Robot | pin.Model | str,
        law: str | Law = "barrier",
        *,
        known: Iterable[str] | None = None,
        actuated: Sequence[str] | None = None,
        outputs: Sequence[str] | None = None,
        saturate: bool = False,
        effort_limit: float | Sequence[float] | np.ndarray | None = None,
        rate_limit: float | Sequence[float] | np.ndarray | None = None,
        delay: int = 0,
        dt: float = 1e-3,
        printed_lambda: bool = False,
        singular_tol: float | None = None,
        coulomb_from: str = "measured",
        viscous_from: str = "measured",
        known_forces: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        discretization: str = "explicit",
        estimator: str | None = None,
        tde_tau: float | None = None,
        eso_bandwidth: float | Sequence[float] | np.ndarray | None = None,
        eso_order: int = estimators.DEFAULT_ESO_ORDER,
        velocity_filter: str | None = None,
        levant_lipschitz: float | Sequence[float] | np.ndarray | None = None,
        backend: str = "auto",
        **gains: Any,
    ) -> None:
        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        model = self.robot.model
        self.gains: Gains | None = None if isinstance(law, Law) else make_gains(law, **gains)
        if isinstance(law, Law) and gains:
            name = next(iter(gains))
            raise InvalidGainError(
                name, "a law object carries its own gains: set them on the object, not here"
            )
        self.known = known_terms(known)
        self.dt = _check_dt(dt)
        self.printed_lambda = bool(printed_lambda)
        self.coulomb_from = choice("coulomb_from", coulomb_from, ("measured", "reference"))
        self.viscous_from = choice("viscous_from", viscous_from, ("auto", "measured", "reference"))
        self.known_forces = _check_known_forces(known_forces, model)
        self.discretization = choice("discretization", discretization, DISCRETIZATIONS)
        self.estimator = choice("estimator", estimator, ESTIMATORS)
        self.delay = limits.check_delay(delay)
        if tde_tau is None:
            tde_tau = limits.default_tau(self.delay, self.dt) if self.estimator else 0.0
        self.tde_tau = _check_tau(tde_tau, self.estimator)
        self.velocity_filter = choice("velocity_filter", velocity_filter, VELOCITY_FILTERS)
        self.actuation = self._actuation(actuated, outputs, singular_tol)
        self.outputs = self.actuation.outputs
        self.actuated = self.actuation.actuated
        self.n_outputs = len(self.outputs)
        self.n_inputs = len(self.actuated)
        self.fully_actuated = isinstance(self.actuation, FullyActuated)
        self._estimator_options(eso_bandwidth, eso_order, levant_lipschitz)
        self.law: Law = law if isinstance(law, Law) else make_law(law, self.gains, self.n_outputs)
        self.law_name = self.law.name
        _warn_sampled_barrier(self.law, self.discretization, self.dt, self.n_outputs)
        if self.printed_lambda and isinstance(self.law, ComputedTorqueLaw):
            raise InvalidInputError(
                "printed_lambda", "computed_torque has no λ term (it is a PD law on e)"
            )
        self.saturate = bool(saturate)
        if effort_limit is None:
            urdf = self.robot.effort_limit[self.actuated]
            effort_limit = np.where(np.isfinite(urdf) & (urdf > 0), urdf, np.inf)
        self._effort_limit = limits.check_limit("effort_limit", effort_limit, self.n_inputs, "N m")
        self._rate_limit = limits.check_limit("rate_limit", rate_limit, self.n_inputs, "N m/s")
        self._euclidean = self.robot.is_euclidean
        self._model = model
        self._nq, self._nv = model.nq, model.nv
        self._shape_q, self._shape_v = (model.nq,), (model.nv,)
        self._zeros = np.zeros(model.nv)
        self._t = 0.0
        self._steps = 0
        self.viscous_reference = self._viscous_reference()
        spec = self._step_spec()
        self.backend = _resolve_backend(backend, spec)
        self._step = (step.CompiledStep if self.backend == "numba" else step.PythonStep)(spec)
        self._friction = self.fully_actuated and self.actuation.friction
        self._limits: Any = None
        self._fresh = True  # no command yet (the first is rate-limited from the holding torque)
        self._reset_limits()
        # what a held command changes in the step: the r of TDE and of the commands in flight
        self._tracks_applied = self.estimator is not None or self.delay > 0

    def _actuation(
        self, actuated: Sequence[str] | None, outputs: Sequence[str] | None, tol: float | None
    ) -> FullyActuated | PartialFeedbackLinearization:
        """The map from the law's v to the inputs: every joint, or ``actuated`` for ``outputs``."""
        if (actuated is None) != (outputs is None):
            raise ActuationError(
                "actuated and outputs go together: give both (an underactuated robot) or "
                "neither (every joint actuated and controlled)"
            )
        model, damping, coulomb = self.robot.model, self.robot.damping, self.robot.friction
        if actuated is None:
            return FullyActuated(model, damping, coulomb, self.known)
        act = _velocity_indices(model, "actuated", actuated)
        out = _velocity_indices(model, "outputs", outputs)
        if len(act) != len(out):
            raise ActuationError(
                f"outputs have {len(out)} DoF(s) but actuated joints {len(act)}: the map "
                "H = C M^-1 S^T must be square"
            )
        return PartialFeedbackLinearization(model, damping, coulomb, self.known, act, out, tol=tol)

    def _estimator_options(self, bandwidth: object, order: object, lipschitz: object) -> None:
        """Check and keep the ESO's and the differentiator's options (errors name them)."""
        eso = self.estimator == "eso"
        self.eso_order, self.eso_bandwidth, self.levant_lipschitz = estimators.check_observers(
            eso, self.velocity_filter, bandwidth, order, lipschitz, self.n_outputs
        )
        self.estimates_velocity = eso or self.velocity_filter is not None
        """Whether the velocity the law uses is an estimate (dq may be None)."""
        self.estimates_state = eso
        """Whether the error the law uses is an estimate (the ESO's ê)."""

    def _viscous_reference(self) -> np.ndarray:
        """Per DoF, 1.0 where the viscous compensation takes q̇_d (``viscous_from``), else 0.0.

        Warns, naming them, about friction-dominated joints whose damping is compensated.
        """
        nv = self._model.nv
        if not (self.fully_actuated and self.actuation.friction and self.actuation.viscous):
            return np.zeros(nv)
        inertia = _neutral_inertia(self._model)
        dominated = _dominated(inertia, self.actuation.damping, self.dt)
        if self.viscous_from == "reference":
            return np.ones(nv)
        if dominated.any() and self.viscous_from == "measured":
            owner = {
                self._model.joints[j].idx_v + k: self._model.names[j]
                for j in range(1, self._model.njoints)
                for k in range(self._model.joints[j].nv)
            }
            damping = self.actuation.damping
            names = ", ".join(
                f"{owner[i]} (M/F_d {inertia[i] / damping[i] * 1e6:.0f} µs)"
                for i in np.flatnonzero(dominated)
            )
            warn(
                f"friction-dominated joints, whose damping's time constant is below two control "
                f"periods ({2e3 * self.dt:g} ms): {names}. A compensated damping that the arm "
                "does not have there diverges within a few periods (F_d q̇_k is a negative "
                "damping that TDE's estimate lags by a period); viscous_from='auto' feeds it "
                "forward from q̇_d instead, and known without 'friction' leaves it to the law "
                "(docs/hardware.md).",
                TsmcWarning,
            )
        return dominated.astype(float) if self.viscous_from == "auto" else np.zeros(nv)

    def _reset_limits(self) -> None:
        """A fresh limits block (no command before the next), for the limits set now."""
        clipped = self._effort_limit if self.saturate else np.full(self.n_inputs, np.inf)
        block = limits.limit_block(clipped, self._rate_limit)
        self._limits = block if self.backend == "numba" else block.tolist()
        self._limit_rows()

    def _limit_rows(self) -> None:
        """Write the limits into the block (keeping its last command) and finish()'s mode."""
        clipped = self._effort_limit if self.saturate else np.full(self.n_inputs, np.inf)
        for row, values in ((limits.EFFORT, clipped), (limits.RATE, self._rate_limit)):
            self._limits[row][:] = values if self.backend == "numba" else values.tolist()
        self._rate_limited_any = bool(np.any(np.isfinite(self._rate_limit)))
        limited = self.saturate or self._rate_limited_any
        # finish()'s mode: the friction it adds (unless known forces come after it), the limits
        self._finish_mode = (limits.LIMITED if limited else 0) | (
            limits.PER_OUTPUT if self.fully_actuated else 0
        )
        self._finish_friction = self._finish_mode | (
            limits.ADD_FRICTION if self._friction and self.known_forces is None else 0
        )

    @property
    def effort_limit(self) -> np.ndarray:
        """Per actuated input, the effort limit ``saturate`` clips at (inf: none) [N m, or N].

        Setting it (one value or one per input, > 0) applies from the next step on.
        """
        return self._effort_limit

    @effort_limit.setter
    def effort_limit(self, value: Any) -> None:
        self._effort_limit = limits.check_limit("effort_limit", value, self.n_inputs, "N m")
        self._limit_rows()

    @property
    def rate_limit(self) -> np.ndarray:
        """Per actuated input, the largest rate of the command (inf: none) [N m/s].

        Setting it (None, one value or one per input, > 0) applies from the next step on.
        """
        return self._rate_limit

    @rate_limit.setter
    def rate_limit(self, value: Any) -> None:
        self._rate_limit = limits.check_limit("rate_limit", value, self.n_inputs, "N m/s")
        self._limit_rows()

    def _step_spec(self) -> StepSpec:
        """The law's step with this controller's options (λ, discretization, TDE, friction)."""
        spec = self.law.step_spec(self.n_outputs)
        mode = spec.mode | (step.PRINTED_LAMBDA if self.printed_lambda else 0)
        P = spec.parameters.copy()
        if self.discretization == "implicit":
            self.law.check_implicit()
            mode |= step.IMPLICIT
        if self.estimator == "tde":
            mode |= step.TDE
            P[step.TAU] = self.tde_tau
        elif self.estimator == "eso":
            mode |= step.ESO
            P[step.ESO_BANDWIDTH] = self.eso_bandwidth
            P[step.ESO_ORDER] = self.eso_order
        if self.velocity_filter == "levant":
            mode |= step.LEVANT
            P[step.LEVANT_LIPSCHITZ] = self.levant_lipschitz
        # a row per command in flight; the ESO's applied a, one more
        rows = self.delay + (self.delay + 1 if self.estimator == "eso" else 0)
        if rows:
            extra = np.zeros((rows, spec.initial.shape[1]))
            spec = replace(spec, initial=np.vstack([spec.initial, extra]))
        actuation = self.actuation
        if not (self.fully_actuated and actuation.friction):
            return replace(spec, mode=mode, parameters=P)  # the PFL map adds friction itself
        if actuation.viscous:
            mode |= step.VISCOUS
            P[step.DAMPING] = actuation.damping
        if actuation.dry:
            mode |= step.DRY
            P[step.COULOMB] = actuation.coulomb
        mode |= step.COULOMB_MEASURED if self.coulomb_from == "measured" else 0
        P[step.VISCOUS_REFERENCE] = self.viscous_reference
        return replace(spec, mode=mode, parameters=P)

    # --- the hot path -----------------------------------------------------------------------

    def compute(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        qd: np.ndarray,
        dqd: np.ndarray | None = None,
        ddqd: np.ndarray | None = None,
        dt: float | None = None,
    ) -> np.ndarray:
        r"""One control step: the inputs for the measured state and the reference.

        Args:
            q: measured configuration (nq,) [rad].
            dq: measured velocity (nv,) [rad/s].
            qd: reference configuration (nq,) — a full configuration also for an
                underactuated robot, of which only the output joints are tracked.
            dqd: reference velocity (nv,); default zero.
            ddqd: reference acceleration (nv,); default zero.
            dt: the period since the previous step, used to integrate the adaptation;
                default: the controller's ``dt`` [s].

        Returns:
            The joint torques (nv,) of a fully actuated robot, or the inputs of the actuated
            joints (in ``actuated`` order) of an underactuated one [N m]. A new array.

        Raises:
            InvalidInputError: an argument has the wrong shape or type, or a NaN/inf; or
                ``known_forces`` returned one (named ``known_forces``).
            SingularInertiaError: an underactuated robot whose M is singular at ``q``.
        """
        # Inputs: float64 arrays of the right shape cost one type check each (`is` numpy's
        # float64 descriptor; an equal one that is not it takes _vector, which converts or raises).
        shape_q, shape_v = self._shape_q, self._shape_v
        if type(q) is not _NDARRAY or q.dtype is not _F64 or q.shape != shape_q:
            q = _vector("q", q, self._nq)
        if dq is None:
            dq = self._no_velocity()
        elif type(dq) is not _NDARRAY or dq.dtype is not _F64 or dq.shape != shape_v:
            dq = _vector("dq", dq, self._nv)
        if type(qd) is not _NDARRAY or qd.dtype is not _F64 or qd.shape != shape_q:
            qd = _vector("qd", qd, self._nq)
        if dqd is None:
            dqd = self._zeros
        elif type(dqd) is not _NDARRAY or dqd.dtype is not _F64 or dqd.shape != shape_v:
            dqd = _vector("dqd", dqd, self._nv)
        if ddqd is None:
            ddqd = self._zeros
        elif type(ddqd) is not _NDARRAY or ddqd.dtype is not _F64 or ddqd.shape != shape_v:
            ddqd = _vector("ddqd", ddqd, self._nv)
        if dt is None:
            dt = self.dt
        elif type(dt) is not float or not 0.0 < dt < _INF:  # NaN fails the comparison
            dt = _check_dt(dt)  # a numpy float quickly; anything else converts or raises

        # The error x − xd: q − qd on a vector space, else pin.difference's e and zero.
        if self._euclidean:
            x, xd = q, qd
        else:
            x, xd = pin.difference(self._model, qd, q), self._zeros
        law_step = self._step
        forces = None
        held = 0
        if self._fresh and self._rate_limited_any:
            self._first_command(q, dq)
        if self.fully_actuated:
            status, v = law_step.run(x, dq, xd, dqd, ddqd, dt)
            if not status & step.NON_FINITE:
                speed = law_step.velocity() if self.estimates_velocity else dq  # (an estimate)
                u = self.actuation.rnea(q, speed, v)
                if self.known_forces is None:
                    # + the known friction, the finiteness check and the limits: one call
                    held = law_step.finish(u, self._limits, self._finish_friction, dt)
                else:
                    if self._friction:
                        u += law_step.friction()
                    forces = self._known_forces(q, speed)
                    u -= forces
                    held = law_step.finish(u, self._limits, self._finish_mode, dt)
        else:
            out = self.outputs
            status, v = law_step.run(x[out], dq[out], xd[out], dqd[out], ddqd[out], dt)
            if not status & step.NON_FINITE:
                if self.known_forces is not None:
                    forces = self._known_forces(q, dq)
                direction = dq if self.coulomb_from == "measured" else dqd
                u = self.actuation(q, dq, v, direction, forces)
                held = law_step.finish(u, self._limits, self._finish_mode, dt)
        # A NaN or inf in any input reaches s, v or u: finish's check of u (-1) replaces five on
        # the inputs; the step checks s (sgn, sat, the barrier can make an infinite error finite).
        if status & step.NON_FINITE or held < 0:
            _raise_non_finite(forces, q=q, dq=dq, qd=qd, dqd=dqd, ddqd=ddqd)
        if held:
            self._held(q)
        law_step.commit(status, dt, self._t)
        if not self.fully_actuated:
            self.actuation.commit()
        self._fresh = False
        self._t += dt
        self._steps += 1
        return u

    def _no_velocity(self) -> np.ndarray:
        """The dq of ``compute(q, None, ...)``: zero (at rest, to start from), or an error."""
        if not self.estimates_velocity:
            raise InvalidInputError(
                "dq",
                "expected the measured velocity (nv,), got None: only an estimator that "
                "provides the velocity runs on q alone (estimator='eso' or "
                "velocity_filter='levant')",
            )
        if not self.fully_actuated:
            raise InvalidInputError(
                "dq",
                "expected the measured velocity (nv,), got None: the underactuated map needs "
                "the passive joints' velocity, which the estimator (on the outputs) does not give",
            )
        return self._zeros

    def holding_torque(self, q: Any, dq: Any) -> np.ndarray:
        r"""The command of v = 0 at (q, q̇) on the nominal model: what holds the outputs' motion.

        :math:`n_k(q, \dot q)` + the known friction (Coulomb's sign from q̇) − the known forces
        for a fully actuated robot, :math:`H^{-1}(0 - g)` for an underactuated one; clipped at
        the effort limits with ``saturate=True``. It is what the drives are taken to apply
        before the first command arrives: the first command's rate limit counts from it, and
        so do ``Scenario.delay``'s first periods (the arm was held before the controller
        started).

        Raises:
            InvalidInputError: ``q`` or ``dq`` of the wrong shape or not finite.
        """
        q, dq = _vector("q", q, self._nq), _vector("dq", dq, self._nv)
        for name, array in (("q", q), ("dq", dq)):
            if not np.isfinite(array).all():
                raise InvalidInputError(name, "contains NaN or inf")
        forces = None if self.known_forces is None else self._known_forces(q, dq)
        if self.fully_actuated:
            u = self.actuation.rnea(q, dq, self._zeros) + self._holding_friction(q, dq)
            if forces is not None:
                u = u - forces
        else:
            u = self.actuation(q, dq, np.zeros(self.n_outputs), dq, forces)
        if self.saturate:
            u = np.clip(u, -self._effort_limit, self._effort_limit)
        return np.asarray(u, dtype=float)

    def _holding_friction(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray | float:
        """The known friction in :meth:`holding_torque` (fully actuated): zero q̇_d's."""
        if not self._friction:
            return 0.0
        actuation = self.actuation
        measured = 1.0 - self.viscous_reference  # (q̇_d = 0 where it takes q̇_d)
        return (actuation.damping * measured * dq if actuation.viscous else 0.0) + (
            actuation.coulomb * np.sign(dq) if actuation.dry else 0.0
        )

    def _first_command(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Rate-limit the first command from the holding torque (a finite state only)."""
        try:
            hold = self.holding_torque(q, dq)
        except TsmcError:
            return  # the step names the bad input
        if not np.isfinite(hold).all():
            return
        L = self._limits
        L[limits.PREV][:] = hold if self.backend == "numba" else hold.tolist()
        L[limits.LAST][:] = np.ones(self.n_inputs) if self.backend == "numba" else [1.0] * len(hold)

    def _held(self, q: np.ndarray) -> None:
        r"""A command held at a limit: tell the step what was applied (see :mod:`.limits`).

        The robust command r that TDE and the commands in flight remember becomes the applied
        one, :math:`r - \Delta v` with :math:`\Delta v = M^{-1}\Delta u` (fully actuated) or
        :math:`H\Delta u` (underactuated, whose outputs are then all held: H couples them).
        """
        delta = np.array(self._limits[limits.DELTA])
        if not self.fully_actuated:
            self._step.hold_all()
        if not self._tracks_applied:
            return
        actuation = self.actuation
        dv = self._inertia_solve(q, delta) if self.fully_actuated else actuation._H(q) @ delta
        self._step.applied(dv)

    def _inertia_solve(self, q: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """M(q)⁻¹ Δu on the nominal model, by Pinocchio's sparse Cholesky of M: a few µs."""
        model, data = self.actuation.model, self.actuation.data
        pin.crba(model, data, q)
        pin.cholesky.decompose(model, data)
        return pin.cholesky.solve(model, data, delta)

    def _known_forces(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``known_forces(q, dq)`` as a float vector (nv,), or an error naming it.

        Its finiteness is checked with the torque's (a NaN in it reaches u).
        """
        f = self.known_forces(q, dq)
        if type(f) is np.ndarray and f.dtype == _F64 and f.shape == self._shape_v:
            return f
        return _force_vector(f, self._nv)

    # --- state ------------------------------------------------------------------------------

    @property
    def s(self) -> np.ndarray:
        """The sliding variable of the last step, per output (a new array) [rad/s]."""
        return self._step.row(step.S)

    @property
    def e(self) -> np.ndarray:
        r"""The tracking error :math:`q \ominus q_d` of the last step, per output [rad]."""
        return self._step.row(step.E)

    @property
    def v(self) -> np.ndarray:
        """The commanded output acceleration of the last step (a new array) [rad/s²]."""
        return self._step.row(step.V)

    @property
    def dhat(self) -> np.ndarray | None:
        """The gain the last command used per output (see :class:`ControllerState`), or None."""
        return None if self.law.adaptation is None else self._step.row(step.DHAT_USED)

    @property
    def switched(self) -> np.ndarray | None:
        """Per output, whether the barrier has switched (eq. 31), or None (a new array)."""
        return None if self.law.barrier is None else self._step.row(step.SWITCHED) != 0.0

    @property
    def guard_events(self) -> np.ndarray | None:
        """Per output, the barrier's guard events so far (a new array), or None."""
        if self.law.barrier is None:
            return None
        return self._step.row(step.GUARDS).astype(np.int64)

    @property
    def disturbance(self) -> np.ndarray | None:
        """The TDE estimate the last command fed forward, per output, or None (no estimator)."""
        return None if self.estimator is None else self._step.row(step.DIST)

    @property
    def velocity(self) -> np.ndarray:
        """The output velocity the last step used: measured, or estimated (a new array)."""
        return self._step.row(step.VELOCITY)

    @property
    def e_estimated(self) -> np.ndarray | None:
        """The ESO's estimate of the error the last step used (a new array), or None."""
        return self._step.row(step.X_E) if self.estimates_state else None

    @property
    def saturated(self) -> np.ndarray:
        """Per input, whether the last command was beyond its effort limit (a new array)."""
        return np.array(self._limits[limits.SATURATED]) != 0.0

    @property
    def rate_limited(self) -> np.ndarray:
        """Per input, whether the last command was held at its rate limit (a new array)."""
        return np.array(self._limits[limits.RATE_LIMITED]) != 0.0

    @property
    def state(self) -> ControllerState:
        """A snapshot (copies) of the internal state after the last step."""
        law, row = self.law, self._step.row
        adaptive, barrier = law.adaptation is not None, law.barrier is not None
        return ControllerState(
            t=self._t,
            steps=self._steps,
            s=self.s,
            e=self.e,
            v=self.v,
            dhat=self.dhat,
            dhat_adaptive=row(step.DHAT) if adaptive else None,
            switched=self.switched,
            switch_time=row(step.SWITCH_TIME) if barrier else None,
            guard_events=self.guard_events,
            z=row(step.Z) if self._step.spec.kernels.stateful else None,
            disturbance=self.disturbance,
            velocity=self.velocity,
            e_estimated=self.e_estimated,
            saturated=self.saturated,
            rate_limited=self.rate_limited,
            singular=self.actuation.singular,
            singular_events=self.actuation.singular_events,
        )

    def reset(self) -> None:
        """Return to the state of a freshly constructed controller (same gains)."""
        self._step.reset()
        self.actuation.reset()
        self._reset_limits()
        self._fresh = True
        self._t = 0.0
        self._steps = 0

    def generalized_force(self, u: np.ndarray) -> np.ndarray:
        r"""The generalized force :math:`S^\top u` (nv,) of an output of :meth:`compute`."""
        tau = np.zeros(self._nv)
        tau[self.actuated] = u
        return tau

    def __repr__(self) -> str:
        gains = self.law if self.gains is None else self.gains
        forces = "" if self.known_forces is None else f"known_forces={self.known_forces!r}, "
        return (
            f"TSMCController(robot={self.robot.name!r}, law={self.law_name!r}, "
            f"known={sorted(self.known)}, {forces}{gains})"
        )


def _check_known_forces(
    forces: Callable[[np.ndarray, np.ndarray], np.ndarray] | None, model: pin.Model
) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """``known_forces``, checked: None, or a callable returning a finite (nv,) vector.

    It is called once, at the neutral configuration and zero velocity; anything else is an
    :class:`InvalidInputError` naming ``known_forces``.
    """
    if forces is None:
        return None
    if not callable(forces):
        raise InvalidInputError(
            "known_forces", f"expected a callable f(q, dq) -> (nv,), got {forces!r}"
        )
    q, dq = pin.neutral(model), np.zeros(model.nv)
    try:
        f = forces(q, dq)
    except TsmcError:
        raise
    except Exception as exc:
        raise InvalidInputError(
            "known_forces",
            f"calling it at the neutral configuration and zero velocity raised "
            f"{type(exc).__name__}: {exc}",
        ) from exc
    f = _force_vector(f, model.nv)
    bad = np.flatnonzero(~np.isfinite(f))
    if bad.size:
        raise InvalidInputError(
            "known_forces",
            f"returned NaN or inf at index {int(bad[0])} ({f[bad[0]]}) at the neutral "
            "configuration and zero velocity",
        )
    return forces


def _force_vector(value: object, nv: int) -> np.ndarray:
    """What ``known_forces`` returned, as a float vector (nv,), or an error naming it."""
    if isinstance(value, str | bytes) or value is None:
        raise InvalidInputError(
            "known_forces", f"expected it to return a vector of {nv} numbers, got {value!r}"
        )
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            "known_forces", f"expected it to return a vector of {nv} numbers ({exc})"
        ) from None
    if raw.dtype.kind not in "iuf":
        raise InvalidInputError(
            "known_forces", f"expected it to return real numbers, got an array of {raw.dtype}"
        )
    if raw.shape != (nv,):
        raise InvalidInputError(
            "known_forces", f"expected it to return shape ({nv},) (nv), got {raw.shape}"
        )
    return raw.astype(np.float64)


def _check_tau(tau: object, estimator: str | None) -> float:
    """``tde_tau`` as a float >= 0 [s], or an error naming it."""
    if isinstance(tau, bool | np.bool_ | str | bytes):
        raise InvalidInputError("tde_tau", f"expected a time >= 0 in seconds, got {tau!r}")
    try:
        value = float(tau)
    except (TypeError, ValueError):
        raise InvalidInputError(
            "tde_tau", f"expected a time >= 0 in seconds, got {tau!r}"
        ) from None
    if not (math.isfinite(value) and value >= 0):
        raise InvalidInputError("tde_tau", f"expected a finite time >= 0 in seconds, got {tau!r}")
    if value and estimator is None:
        raise InvalidInputError("tde_tau", "filters the TDE estimate: give estimator='tde' too")
    return value


def choice(argument: str, value: Any, choices: tuple[str | None, ...]) -> str | None:
    """``value`` as one of ``choices``, whatever its case (``"TDE"`` is ``"tde"``), or an error.

    None among the choices (no estimator) is also given as ``"none"``, as the command line
    and study specs write it. A value that is none of them is an :class:`InvalidInputError`
    naming ``argument``, the choices and the nearest one.
    """
    if (value is None or isinstance(value, str)) and value in choices:
        return value  # (an array is no choice: `in` would ask numpy for its truth)
    if isinstance(value, str):
        folded = value.strip().casefold()
        for option in choices:
            if (option if option is not None else "none").casefold() == folded:
                return option
    hint = did_you_mean(value, [str(c) for c in choices])
    raise InvalidInputError(argument, f"expected one of {list(choices)}, got {value!r}{hint}")


def _resolve_backend(backend: str, spec: StepSpec) -> str:
    """``"python"`` or ``"numba"`` for a ``backend`` argument, or a clear error.

    ``"auto"`` is numba where it can be used: numba installed and every piece given by
    kernels that numba compiles; else python, with a warning that says why when numba is
    installed (a piece given by a method, or kernels outside the compiled subset).
    """
    if isinstance(backend, str) and backend.casefold() == "numpy":
        backend = "python"  # (its former name)
    backend = choice("backend", backend, BACKENDS)
    if backend == "python":
        return backend
    if not step.available():
        if backend == "auto":
            return "python"
        raise InvalidInputError("backend", "'numba' needs numba: pip install 'pin-tsmc[fast]'")
    why = spec.kernels.uncompiled
    if why is None:
        try:
            step.specialise(spec.kernels, "numba")
        except Exception as exc:  # whatever numba raises, the python step still works
            why = _compile_failure(spec.kernels, exc)
    if why is None:
        return "numba"
    if backend == "numba":
        raise InvalidInputError("backend", f"the step cannot run compiled: {why}; use 'python'")
    warn(f"the step runs uncompiled (backend='python'): {why}", TsmcWarning)
    return "python"


def _compile_failure(kernels: step.Kernels, exc: Exception) -> str:
    """What numba's failure to compile a law's kernels says, in one line."""
    first = next((line for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
    pieces = " and ".join(kernels.names) or "the law"
    return f"numba cannot compile the kernels of {pieces}: {first.strip()}"


def _vector(name: str, value: object, size: int) -> np.ndarray:
    """``value`` as a float vector of length ``size``, or a clear error (no copy if it is one)."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        array = value
    else:
        if isinstance(value, str | bytes) or value is None:
            raise InvalidInputError(name, f"expected a vector of {size} numbers, got {value!r}")
        try:
            raw = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(name, f"expected a vector of {size} numbers ({exc})") from None
        if raw.dtype.kind not in "iuf":
            raise InvalidInputError(
                name, f"expected real numbers, got an array of dtype {raw.dtype}"
            )
        array = raw.astype(np.float64)
    if array.shape != (size,):
        raise InvalidInputError(name, f"expected shape ({size},), got {array.shape}")
    return array


def _raise_non_finite(forces: np.ndarray | None, **arrays: np.ndarray) -> None:
    """Name the argument that holds a NaN or inf, or whose values are so large they overflow.

    ``forces``, what ``known_forces`` returned (or None), is blamed after the inputs: a NaN in
    q makes it NaN too.
    """
    for name, array in arrays.items():
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise InvalidInputError(
                name, f"contains NaN or inf at index {int(bad[0])} ({array[bad[0]]})"
            )
    if forces is not None:
        bad = np.flatnonzero(~np.isfinite(forces))
        if bad.size:
            raise InvalidInputError(
                "known_forces",
                f"returned NaN or inf at index {int(bad[0])} ({forces[bad[0]]}) for a finite state",
            )
    with np.errstate(over="ignore"):
        for name, array in arrays.items():
            if not math.isfinite(np.abs(array).sum() * len(arrays)):
                raise InvalidInputError(
                    name, "values are finite but too large to be a robot state (they overflow)"
                )
    raise NumericalError(
        "the controller produced a non-finite output from finite inputs (gains or model too large?)"
    )


def _warn_sampled_barrier(law: Law, discretization: str, dt: float, size: int) -> None:
    """Warn if the explicit barrier is unstable at period ``dt`` whatever the disturbance.

    Sampled, the barrier holds its equilibrium only if ε > T(1 + |d|)²/2
    (:mod:`tsmc.control.pieces.barrier`); with ε <= T/2 that fails even at d = 0. The
    disturbance is not known here: simulate's guard events report the rest.
    """
    barrier = law.barrier
    if barrier is None or discretization != "explicit":
        return
    unstable = barrier.stable_disturbance(dt, size) <= 0
    if not np.any(unstable):
        return
    values = sorted(set(np.broadcast_to(np.asarray(barrier.eps, float), (size,))[unstable]))
    eps = f"{values[0]:g}" if len(values) == 1 else show(values)
    warn(
        f"{law.name}: eps = {eps} <= dt/2 = {dt / 2:g} s: sampled at dt = {dt:g} s "
        "the barrier is unstable even without a disturbance (it holds |s| < eps only if "
        "eps > dt (1 + |d|)^2 / 2, see tsmc.control.pieces.barrier); raise eps or the rate, or use "
        "discretization='implicit'",
        TsmcWarning,
    )


def _check_dt(dt: object) -> float:
    """``dt`` as a float period > 0 [s], or an error naming it."""
    if type(dt) is np.float64 and 0.0 < dt < math.inf:  # a period from a numpy time array
        return float(dt)
    if isinstance(dt, bool | np.bool_ | str | bytes):
        raise InvalidInputError("dt", f"expected a period > 0 in seconds, got {dt!r}")
    try:
        value = float(dt)
    except (TypeError, ValueError):
        raise InvalidInputError("dt", f"expected a period > 0 in seconds, got {dt!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError("dt", f"expected a finite period > 0 in seconds, got {dt!r}")
    return value


def _velocity_indices(model: pin.Model, argument: str, names: Sequence[str]) -> np.ndarray:
    if isinstance(names, str):
        names = [names]
    try:
        names = list(names)
    except TypeError:
        raise ActuationError(f"{argument}: expected a list of joint names, got {names!r}") from None
    joints = list(model.names[1:])
    indices: list[int] = []
    for name in names:
        if name not in joints:
            raise UnknownJointError(argument, str(name), joints)
        joint = model.joints[model.getJointId(name)]
        indices.extend(range(joint.idx_v, joint.idx_v + joint.nv))
    if not indices:
        raise ActuationError(f"{argument}: expected at least one joint name")
    if len(set(indices)) != len(indices):
        raise ActuationError(f"{argument}: a joint is listed twice: {list(names)}")
    return np.array(indices)
