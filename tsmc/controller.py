r"""TSMCController: one object that turns a measured state and a reference into torques.

One control step, as data (see the README's architecture):

.. code-block:: text

    q, dq, qd, dqd, ddqd, dt
      → check       shapes, finiteness (cheap)
      → error       e = q ⊖ qd (pin.difference), ė = dq − dqd, restricted to the outputs
      → law         v = ddqd − λė − ρ(s) − D̂ sgn(s)        (tsmc.laws)
      → actuation   τ = rnea(q, dq, v) + known friction      (tsmc.actuation)
      → saturate    at the effort limits, if asked (reported)
      → τ
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .actuation import FullyActuated, PartialFeedbackLinearization, known_terms
from .exceptions import ActuationError, InvalidInputError, NumericalError, UnknownJointError
from .kernel import CompiledStep, resolve_backend
from .laws import REGISTRY, make_gains
from .robot import Robot, load_robot

__all__ = ["ControllerState", "TSMCController"]

_F64 = np.dtype(np.float64)

# Joints whose configuration space is a vector space: q ⊖ qd is q - qd for them.
_EUCLIDEAN_JOINTS = frozenset(
    {
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
        "JointModelPX",
        "JointModelPY",
        "JointModelPZ",
        "JointModelPrismaticUnaligned",
        "JointModelTranslation",
    }
)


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
        switched: per output, whether the barrier law has switched to the PSD barrier
            (eq. 31), or None.
        switch_time: :math:`\bar t` per output (NaN until the switch) [s], or None.
        guard_events: per output, samples with :math:`|s| \ge \varepsilon` after the switch
            (see :mod:`tsmc.barrier`), or None.
        z: the super-twisting integral state, or None.
        saturated: per actuated input, whether the last output was clipped at its limit.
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
    switched: np.ndarray | None
    switch_time: np.ndarray | None
    guard_events: np.ndarray | None
    z: np.ndarray | None
    saturated: np.ndarray
    singular: bool
    singular_events: int


class TSMCController:
    r"""A terminal sliding mode controller (or a baseline) for any fixed-base robot.

    Args:
        robot: a :class:`tsmc.Robot`, a ``pin.Model``, or anything :func:`tsmc.load_robot`
            accepts (a URDF path or string, a robot name).
        law: one of :data:`tsmc.LAWS` (default ``"barrier"``, Remark 3 of the paper).
        known: what the controller compensates besides M(q): a subset of
            ``{"coriolis", "gravity", "friction"}`` (friction: the URDF's viscous and Coulomb
            terms). Default: all. The paper's Example 1 treats gravity as unknown:
            ``known={"coriolis", "friction"}``.
        actuated: names of the actuated joints, for an underactuated robot (with ``outputs``).
            Default: every joint, fully actuated.
        outputs: names of the joints whose motion is controlled, as many DoFs as ``actuated``.
        saturate: clip the output at the URDF effort limits (joints with a limit <= 0 or
            infinite are not clipped); clipped inputs are reported in ``state.saturated``.
        dt: default control period, used to integrate the adaptation laws [s].
        printed_lambda: use :math:`-\lambda\dot q` as printed in eqs. (7), (17), (24), (34)
            instead of :math:`-\lambda\dot e` (an erratum; for literal reproduction only).
        singular_tol: threshold on the smallest singular value of the underactuated map H
            below which it is inverted by damped least squares (see
            :class:`tsmc.actuation.PartialFeedbackLinearization`).
        coulomb_from: the velocity whose sign the Coulomb compensation
            :math:`F_s \operatorname{sgn}(\cdot)` uses: ``"measured"`` q̇ (the model-based form,
            as in the paper's g(x, ẋ)) or ``"reference"`` q̇_d (friction feedforward). Sampled
            at a finite rate, sgn(q̇) flips back and forth whenever a joint crosses zero
            velocity and can hold it there (stick-slip chattering); the reference's sign does
            not. The two agree at zero tracking error.
        backend: ``"numba"``: the compiled step of :mod:`tsmc.kernel` (one call for the law's
            element-wise work; needs ``pin-tsmc[fast]``; fully actuated robots);
            ``"numpy"``: the reference path; ``"auto"`` (default): numba where it is
            installed, the robot fully actuated and the law built of the pieces the kernel
            knows (every law of :data:`tsmc.LAWS`), else numpy. Both compute the same torques
            (to rounding) and keep the same state.
        **gains: the law's gains, named after the paper's symbols (``lam``, ``mu``, ``eta``,
            ``m``, ``n``, ``b``, ``psi``, ``eps``, ``dhat0``, ``delta``; baselines ``kp``, ``kd``,
            ``K``, ``phi``, ``k1``, ``k2``); scalars or one value per output. Unset gains take
            the defaults of the law's gains dataclass (:mod:`tsmc.laws`).

    Raises:
        UnknownLawError: ``law`` is not one of :data:`tsmc.LAWS`.
        InvalidGainError: a gain is unknown to the law, out of range, or of the wrong length.
        UnknownJointError: a name in ``actuated`` or ``outputs`` is not a joint of the robot.
        ActuationError: ``actuated`` and ``outputs`` do not have the same number of DoFs.
        InvalidInputError: ``known``, ``dt``, ``coulomb_from`` or ``backend`` is invalid.
    """

    def __init__(
        self,
        robot: Robot | pin.Model | str,
        law: str = "barrier",
        *,
        known: Iterable[str] | None = None,
        actuated: Sequence[str] | None = None,
        outputs: Sequence[str] | None = None,
        saturate: bool = False,
        dt: float = 1e-3,
        printed_lambda: bool = False,
        singular_tol: float | None = None,
        coulomb_from: str = "measured",
        backend: str = "auto",
        **gains: Any,
    ) -> None:
        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        model = self.robot.model
        self.law_name = law
        self.gains = make_gains(law, **gains)
        self.known = known_terms(known)
        self.dt = _check_dt(dt)
        self.printed_lambda = bool(printed_lambda)
        if coulomb_from not in ("measured", "reference"):
            raise InvalidInputError(
                "coulomb_from", f"expected 'measured' or 'reference', got {coulomb_from!r}"
            )
        self.coulomb_from = coulomb_from
        self._coulomb_measured = coulomb_from == "measured"
        if self.printed_lambda and law == "computed_torque":
            raise InvalidInputError(
                "printed_lambda", "computed_torque has no λ term (it is a PD law on e)"
            )
        if (actuated is None) != (outputs is None):
            raise ActuationError(
                "actuated and outputs go together: give both (an underactuated robot) or "
                "neither (every joint actuated and controlled)"
            )
        damping, coulomb = self.robot.damping, self.robot.friction
        if actuated is None:
            self.actuation = FullyActuated(model, damping, coulomb, self.known)
        else:
            act = _velocity_indices(model, "actuated", actuated)
            out = _velocity_indices(model, "outputs", outputs)
            if len(act) != len(out):
                raise ActuationError(
                    f"outputs have {len(out)} DoF(s) but actuated joints {len(act)}: the map "
                    "H = C M^-1 S^T must be square"
                )
            self.actuation = PartialFeedbackLinearization(
                model, damping, coulomb, self.known, act, out, tol=singular_tol
            )
        self.outputs = self.actuation.outputs
        self.actuated = self.actuation.actuated
        self.n_outputs = len(self.outputs)
        self.n_inputs = len(self.actuated)
        self._fully_actuated = isinstance(self.actuation, FullyActuated)
        self._commit_actuation = self.actuation.needs_commit
        self._law = REGISTRY[law].build(self.gains.arrays(self.n_outputs), self.printed_lambda)
        self.saturate = bool(saturate)
        limits = self.robot.effort_limit[self.actuated]
        self._limited = np.isfinite(limits) & (limits > 0)
        self.effort_limit = np.where(self._limited, limits, np.inf)
        self._euclidean = all(
            model.joints[j].shortname() in _EUCLIDEAN_JOINTS for j in range(1, model.njoints)
        )
        self._nq, self._nv = model.nq, model.nv
        self._shape_q, self._shape_v = (model.nq,), (model.nv,)
        self._zeros = np.zeros(model.nv)
        self._e = np.zeros(model.nv)
        self._de = np.zeros(model.nv)
        self._v = np.zeros(self.n_outputs)
        self._saturated = np.zeros(self.n_inputs, dtype=bool)
        self._t = 0.0
        self._steps = 0
        self.backend = resolve_backend(backend, self._fully_actuated, self._law)
        self._compiled = None
        if self.backend == "numba":
            self._compiled = CompiledStep(self._law, self.actuation, self._coulomb_measured)
            self._v, self._e = self._compiled.v, self._compiled.e  # written by the kernel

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
            InvalidInputError: an argument has the wrong shape or type, or a NaN/inf.
        """
        # Inputs: the common case (float64 arrays of the right shape) costs one type check
        # each; anything else goes through _vector, which converts or raises.
        ndarray, f64 = np.ndarray, _F64
        if not (type(q) is ndarray and q.dtype == f64 and q.shape == self._shape_q):
            q = _vector("q", q, self._nq)
        if not (type(dq) is ndarray and dq.dtype == f64 and dq.shape == self._shape_v):
            dq = _vector("dq", dq, self._nv)
        if not (type(qd) is ndarray and qd.dtype == f64 and qd.shape == self._shape_q):
            qd = _vector("qd", qd, self._nq)
        if dqd is None:
            dqd = self._zeros
        elif not (type(dqd) is ndarray and dqd.dtype == f64 and dqd.shape == self._shape_v):
            dqd = _vector("dqd", dqd, self._nv)
        if ddqd is None:
            ddqd = self._zeros
        elif not (type(ddqd) is ndarray and ddqd.dtype == f64 and ddqd.shape == self._shape_v):
            ddqd = _vector("ddqd", ddqd, self._nv)
        dt = self.dt if dt is None else _check_dt(dt)

        compiled = self._compiled
        if compiled is None:
            u = self._numpy_step(q, dq, qd, dqd, ddqd, dt)
        else:
            if self._euclidean:
                u = compiled.step(q, dq, q, qd, dqd, ddqd, dt, self._t)
            else:
                e = self._e
                e[:] = pin.difference(self.robot.model, qd, q)
                u = compiled.step(q, dq, e, self._zeros, dqd, ddqd, dt, self._t)
            if u is None:  # a NaN or inf in s, v or u; nothing was committed
                _raise_non_finite(q=q, dq=dq, qd=qd, dqd=dqd, ddqd=ddqd)
        if self.saturate:
            np.greater(np.abs(u), self.effort_limit, out=self._saturated)
            np.clip(u, -self.effort_limit, self.effort_limit, out=u)
        self._t += dt
        self._steps += 1
        return u

    def _numpy_step(self, q, dq, qd, dqd, ddqd, dt: float) -> np.ndarray:
        """The step on the numpy path: error, law, actuation, check, commit; returns u."""
        e, de, law = self._e, self._de, self._law
        if self._euclidean:
            np.subtract(q, qd, out=e)
        else:
            e[:] = pin.difference(self.robot.model, qd, q)
        np.subtract(dq, dqd, out=de)
        if self._fully_actuated:
            v = law.command(e, de, dq, ddqd, self._v)
        else:
            out = self.outputs
            v = law.command(e[out], de[out], dq[out], ddqd[out], self._v)
        u = self.actuation(q, dq, v, dq if self._coulomb_measured else dqd)
        # A NaN or inf in any input reaches u (every term is a sum, product or sign of them):
        # one check on the output replaces five on the inputs, and comes before any state
        # is advanced.
        # s too: a law whose terms are bounded in s (sgn, sat, the capped barrier) can turn an
        # infinite error into a finite torque.
        s = law.s
        if not (math.isfinite(u.dot(u)) and math.isfinite(s.dot(s))) and not (
            np.isfinite(u).all() and np.isfinite(s).all()  # only huge, not inf (dot overflow)
        ):
            _raise_non_finite(q=q, dq=dq, qd=qd, dqd=dqd, ddqd=ddqd)
        law.commit(dt, self._t)
        if self._commit_actuation:
            self.actuation.commit()
        return u

    def __setstate__(self, state: dict) -> None:
        # A copy (pickle, deepcopy): v and e are the compiled step's rows again.
        self.__dict__.update(state)
        if self._compiled is not None:
            self._v, self._e = self._compiled.v, self._compiled.e

    # --- state ------------------------------------------------------------------------------

    @property
    def state(self) -> ControllerState:
        """A snapshot (copies) of the internal state after the last step."""
        law = self._law
        barrier = law.barrier
        reaching = law.reaching
        e = self._e if self._fully_actuated else self._e[self.outputs]
        return ControllerState(
            t=self._t,
            steps=self._steps,
            s=law.s.copy(),
            e=e.copy(),
            v=self._v.copy(),
            dhat=law.dhat,
            switched=None if barrier is None else barrier.switched.copy(),
            switch_time=None if barrier is None else barrier.switch_time.copy(),
            guard_events=None if barrier is None else barrier.guard_events.copy(),
            z=reaching.z.copy() if hasattr(reaching, "z") else None,
            saturated=self._saturated.copy(),
            singular=self.actuation.singular,
            singular_events=self.actuation.singular_events,
        )

    def reset(self) -> None:
        """Return to the state of a freshly constructed controller (same gains)."""
        self._law.reset()
        self.actuation.reset()
        self._e[:] = 0.0
        self._v[:] = 0.0
        self._saturated[:] = False
        self._t = 0.0
        self._steps = 0

    def generalized_force(self, u: np.ndarray) -> np.ndarray:
        r"""The generalized force :math:`S^\top u` (nv,) of an output of :meth:`compute`."""
        tau = np.zeros(self._nv)
        tau[self.actuated] = u
        return tau

    def __repr__(self) -> str:
        return (
            f"TSMCController(robot={self.robot.name!r}, law={self.law_name!r}, "
            f"known={sorted(self.known)}, {self.gains})"
        )


def _vector(name: str, value, size: int) -> np.ndarray:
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


def _raise_non_finite(**arrays: np.ndarray) -> None:
    """Name the argument that holds a NaN or inf, or whose values are so large they overflow."""
    for name, array in arrays.items():
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise InvalidInputError(
                name, f"contains NaN or inf at index {int(bad[0])} ({array[bad[0]]})"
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


def _check_dt(dt) -> float:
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
