r"""The simulated robot: forward dynamics plus what ``pin.aba`` leaves out, integrated by RK4.

The plant's equation (see :mod:`tsmc.simulation.loop`) is

.. math:: M_p(q)\ddot q + n_p(q, \dot q) = \tau - F_d \dot q - F_s \operatorname{sgn}(\dot q)
          - K q + \tau_{ext}(t, q, \dot q)

with τ the actuator torque, held over the control period (clipped at the effort limits if
asked). One RK4 step of length h evaluates it at four stages; between the four ``pin.aba``
calls there is only arithmetic on nv-vectors: the stage state, the passive torques, the
running sums of the step, the stiction test and, at the end of the period, the divergence
test. That arithmetic is :func:`_stage` (and :func:`_hold` for the held torque), the one
implementation, run in one of two ways from the same source:

* **compiled** by numba (the optional extra ``pin-tsmc[fast]``): one call between two ``aba``
  calls, about 0.5 µs, on a workspace matrix;
* **uncompiled**, as numpy operations on views of the workspace made once (each numpy call on
  a 7-vector costs about 0.3 µs whatever its arithmetic, so the source uses as few as it can:
  q and q̇ of a stage are two adjacent rows, updated by one call, and every call writes into
  a row instead of allocating).

The source therefore uses only what both understand: rows ``R[ROW]`` and blocks of rows
``R2[ROW]``, ``R3[ROW]`` (see :func:`blocks`; a tuple of views made once, or the arrays
themselves when compiled), ufuncs with their output given positionally, ``.any()``,
``.sum()``, ``.max()`` and :mod:`math`. The plant follows the controller's backend in
:func:`tsmc.simulate`; both give the same numbers (to the bit in practice: numba compiles
IEEE arithmetic without reassociation, and the order of every sum is the one written).

Rare events stay in Python on both backends: Karnopp stiction at a zero crossing of a Coulomb
joint's velocity (:meth:`RK4Plant._stick`, with a CRBA), and configuration spaces that are not
vector spaces (continuous joints), whose stage configurations are ``pin.integrate`` of the
tangent displacements the kernel computes.
"""

from __future__ import annotations

import functools
import math
import types
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.lib.stride_tricks import as_strided

from ...compiling import Once
from ...exceptions import InvalidInputError, TsmcWarning, warn
from .base import Plant as BasePlant
from .base import actuator_limits, link_scales, moving_bodies
from .steps import stable_substeps, warn_long_run, warn_stiff_joints

if TYPE_CHECKING:
    from collections.abc import Callable

    from ...robots.robot import Robot
    from ..scenario import Scenario

    Rows = tuple[np.ndarray, ...] | np.ndarray
    """The workspace's rows (or blocks of rows): views made once, or the array (compiled)."""

__all__ = [
    "Plant",
    "RK4Plant",
    "actuator_limits",
    "compiled",
    "link_scales",
    "moving_bodies",
    "net_torque",
]

# Rows of the workspace W (nv columns each). Stage i of an RK4 step (1 to 4) is at the
# configuration Q_i (or, without a vector space, at the tangent displacement Q_i from the
# step's start, Q1 = 0) and the velocity V_i, where the acceleration is A_i. The order makes
# the blocks the arithmetic works on contiguous, so that one numpy call does q and v
# together: [Q_i; V_i] (a state), [V_i; A_i] (its derivative), and V2, V3, V4, VN at a
# stride of three rows (the stiction test).
Q1, V1, A1, Q2, V2, A2, Q3, V3, A3, Q4, V4, A4 = range(12)
(
    QN,  # the configuration (or the displacement) at the end of the step
    VN,  # the velocity there
    SQ,  # dq + 2 v2 + 2 v3 + v4, then the same of the accelerations (SA): the step's sums
    SA,
    PK,  # K q, then F_d v (PD) at the current stage
    PD,
    STIFFNESS,  # K, then F_d (DAMPING): in the order of [q; v]
    DAMPING,
    COULOMB,  # F_s
    TAU,  # the actuator torque held over the period (after the limits)
    NET,  # τ less the passive torques at the current stage (the disturbance not included)
    FORCE,  # NET plus the disturbance: what aba is given
    LOWER,  # −limit (−inf without limits)
    UPPER,  # +limit
    THRESHOLD,  # 0 on Coulomb joints, −inf elsewhere: v_i dq <= it means a stop to decide
    TMP,  # scratch: one row, or two with TMP2 (R2[TMP])
    TMP2,
) = range(12, 29)
N_ROWS = 29

# ``mode`` bits: what the plant has, and what the call must do.
DRY = 1  # Coulomb friction somewhere: sgn(v) terms and the stiction test
SPRING = 2  # a spring: the K q term
LIMITED = 4  # clip the held torque at the effort limits
EUCLIDEAN = 8  # configurations are vectors: the end of a step becomes the next start
CHECK = 16  # (last step of a period) test the end state for divergence
MORE = 32  # (not the last step) compute the passive torques at the next step's start

# Status bits returned by the last stage.
CROSSED = 1  # a Coulomb joint's velocity crossed (or reached) zero: stiction to decide
SUSPECT = 2  # the end state may have diverged (not finite, or faster than max_speed)


def blocks(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(W2, W3)``: views of ``W`` whose item r is a block starting at row r.

    ``W2[r]`` is rows r, r + 1 (``W2[Q2]`` = [q2; v2], ``W2[V2]`` = [v2; a2]); ``W3[r]`` is
    rows r, r + 3, r + 6, r + 9 (``W3[V2]`` = v2, v3, v4 and the end velocity).
    """
    n, row, column = W.shape[1], W.strides[0], W.strides[1]
    W2 = as_strided(W, shape=(N_ROWS - 1, 2, n), strides=(row, row, column))
    W3 = as_strided(W, shape=(N_ROWS - 9, 4, n), strides=(row, 3 * row, column))
    return W2, W3


def net_torque(
    tau: np.ndarray,
    z: np.ndarray,
    v: np.ndarray,
    kd: np.ndarray,
    coulomb: np.ndarray,
    mode: int,
    out: np.ndarray,
    pp: np.ndarray,
    pk: np.ndarray,
    pd: np.ndarray,
    tmp: np.ndarray,
) -> None:
    r"""``out`` ← :math:`\tau - ((F_d v + F_s \operatorname{sgn}(v)) + K q)`, sgn(0) = 0.

    The actuator torque less the passive torques of friction and springs, with ``z`` = [q; v]
    and ``kd`` = [K; F_d] (``pp`` = [pk; pd] and ``tmp`` are scratch); the Coulomb term only
    with ``mode & DRY``, the spring only with ``mode & SPRING``.
    """
    np.multiply(kd, z, pp)  # [K q; F_d v]
    if mode & DRY:
        np.sign(v, tmp)
        np.multiply(coulomb, tmp, tmp)
        np.add(pd, tmp, pd)
    if mode & SPRING:
        np.add(pd, pk, pd)
    np.subtract(tau, pd, out)


def suspect(q: np.ndarray, v: np.ndarray, max_speed: float) -> bool:
    """Whether (q, v) may have diverged: a NaN, an inf, or a speed above ``max_speed``.

    One sum stands for the finiteness test of q (it can overflow where no coordinate is
    infinite: the caller's exact test then clears it).
    """
    # (`not <=` flags a NaN speed at once; with `>`, the q check would catch it a period later.)
    return not np.abs(v).max() <= max_speed or not math.isfinite(q.sum())


def _net(R: Rows, R2: Rows, q: int, v: int, mode: int) -> None:
    """NET at the stage whose state [q; v] starts at row ``q``."""
    net_torque(
        R[TAU], R2[q], R[v], R2[STIFFNESS], R[COULOMB], mode, R[NET], R2[PK], R[PK], R[PD], R[TMP]
    )


def _hold(R: Rows, R2: Rows, tau: np.ndarray, mode: int) -> int:
    """Hold the actuator torque ``tau`` (clipped with ``mode & LIMITED``), then NET at the start.

    ``R`` holds the rows of the workspace, ``R2`` its blocks of two rows (:func:`blocks`).
    """
    if mode & LIMITED:
        np.clip(tau, R[LOWER], R[UPPER], R[TAU])
    else:
        R[TAU][:] = tau
    _net(R, R2, Q1, V1, mode)
    return 0


def _stage(
    R: Rows,
    R2: Rows,
    R3: Rows,
    a: np.ndarray,
    i: int,
    h: float,
    mode: int,
    max_speed: float,
) -> int:
    r"""Stage ``i`` of an RK4 step of length ``h``, given the acceleration ``a`` of that stage.

    ``R`` holds the rows of the workspace, ``R2`` and ``R3`` its blocks (:func:`blocks`).
    ``i`` = 0: start a step (NET at its start; ``a`` unused). ``i`` = 1, 2, 3: store ``a``
    and set up stage i + 1, :math:`z_{i+1} = z_1 + c\,\dot z_i` (z = [q; v], c = h/2, h/2,
    h), and NET there. ``i`` = 4: the end of the step, :math:`z_+ = z_1 + \tfrac{h}{6}
    (((\dot z_1 + 2\dot z_2) + 2\dot z_3) + \dot z_4)` (q and q̇ at once), and the stiction
    test on every stage velocity: RK4 can straddle q̇ = 0 and come back with the same sign, so
    testing the end point alone misses the stop; a NaN stage counts as no crossing. Without a
    crossing the end state becomes the next start (NET there with ``mode & MORE``); with one
    it is left in QN, VN for the caller's stiction step.

    Returns:
        Status bits (``CROSSED``, ``SUSPECT``) for ``i`` = 4, else 0.
    """
    q, v = Q1, V1  # the stage whose NET to compute: the start (i = 0), or the next one
    if i == 1:
        R[A1][:] = a
        np.multiply(R2[V1], 0.5 * h, R2[Q2])
        np.add(R2[Q1], R2[Q2], R2[Q2])  # q2 = q + (h/2) dq, v2 = dq + (h/2) a1
        q, v = Q2, V2
    elif i == 2:
        R[A2][:] = a
        np.multiply(R2[V2], 0.5 * h, R2[Q3])
        np.add(R2[Q1], R2[Q3], R2[Q3])
        q, v = Q3, V3
    elif i == 3:
        R[A3][:] = a
        np.multiply(R2[V3], h, R2[Q4])
        np.add(R2[Q1], R2[Q4], R2[Q4])
        q, v = Q4, V4
    elif i == 4:
        R[A4][:] = a
        sums, end = R2[SQ], R2[QN]
        np.multiply(R2[V2], 2.0, sums)
        np.add(R2[V1], sums, sums)
        np.multiply(R2[V3], 2.0, R2[TMP])
        np.add(sums, R2[TMP], sums)
        np.add(sums, R2[V4], sums)
        np.multiply(sums, h / 6.0, end)
        np.add(R2[Q1], end, end)
        if mode & DRY and (R3[V2] * R[V1] <= R[THRESHOLD]).any():
            return CROSSED
        if mode & EUCLIDEAN:
            R2[Q1][:] = end
        else:
            R[V1][:] = R[VN]
        if not mode & MORE:
            return SUSPECT if mode & CHECK and suspect(R[QN], R[VN], max_speed) else 0
    _net(R, R2, q, v, mode)
    return 0


def _hold_w(W: np.ndarray, tau: np.ndarray, mode: int) -> int:
    """:func:`_hold` on the workspace ``W`` (compiled: its blocks made inside)."""
    return _hold(W, blocks(W)[0], tau, mode)


def _stage_w(W: np.ndarray, a: np.ndarray, i: int, h: float, mode: int, max_speed: float) -> int:
    """:func:`_stage` on the workspace ``W`` (compiled: its blocks made inside)."""
    W2, W3 = blocks(W)
    return _stage(W, W2, W3, a, i, h, mode, max_speed)


def _compile() -> tuple[Callable[..., int], Callable[..., int]]:
    """Compile :func:`_hold` and :func:`_stage` on the workspace, one signature each.

    As in :mod:`tsmc.step`, the helpers are compiled first into a copy of this module's
    globals, where the compiled functions look them up; the uncompiled ones keep calling the
    plain Python helpers.
    """
    import numba

    namespace = dict(globals())

    def jit(function: Callable[..., object], signature: object = None) -> Callable[..., int]:
        copy = types.FunctionType(function.__code__, namespace, function.__name__)
        copy.__qualname__, copy.__module__ = function.__qualname__, function.__module__
        if signature is None:  # a helper: inlined, so that its views cost nothing
            compiled = numba.njit(cache=True, nogil=True, inline="always")
        else:
            compiled = numba.njit(signature, cache=True, nogil=True)
        namespace[function.__name__] = compiled(copy)
        return namespace[function.__name__]

    for helper in (blocks, net_torque, suspect, _net, _hold, _stage):
        jit(helper)
    i64, f64, vector, matrix = numba.int64, numba.float64, numba.float64[::1], numba.float64[:, ::1]
    hold = jit(_hold_w, i64(matrix, vector, i64))
    stage = jit(_stage_w, i64(matrix, vector, i64, f64, i64, f64))
    return hold, stage


compiled = Once(_compile)
"""``compiled()``: ``(hold, stage)`` compiled by numba (or loaded from its cache), once; a
failure is remembered and raised again."""


def _mismatched(nominal: pin.Model, scenario: Scenario) -> pin.Model:
    """A copy of the nominal model with the scenario's mismatch: mass scales and payload.

    Raises:
        InvalidInputError: a ``mass_scale`` not > 0, a bad ``link_mass_scale`` (see
            :func:`link_scales`), or a ``payload`` on a joint the robot does not have.
    """
    model = nominal.copy()
    if scenario.mass_scale != 1.0:
        if not scenario.mass_scale > 0:
            raise InvalidInputError("mass_scale", f"must be > 0, got {scenario.mass_scale}")
        for j in range(1, model.njoints):
            inertia = model.inertias[j]
            model.inertias[j] = pin.Inertia(
                inertia.mass * scenario.mass_scale,
                inertia.lever,
                inertia.inertia * scenario.mass_scale,
            )
    for j, scale in link_scales(model, scenario.link_mass_scale).items():
        inertia = model.inertias[j]
        model.inertias[j] = pin.Inertia(
            inertia.mass * scale, inertia.lever, inertia.inertia * scale
        )
    if scenario.payload is not None:
        p = scenario.payload
        j = model.njoints - 1 if p.joint is None else model.getJointId(p.joint)
        if j >= model.njoints:
            raise InvalidInputError("payload", f"the robot has no joint {p.joint!r}")
        model.inertias[j] = model.inertias[j] + pin.Inertia(
            p.mass, np.array(p.position, dtype=float), np.zeros((3, 3))
        )
    return model


class RK4Plant(BasePlant):
    """The simulated robot: its own model, friction, springs, disturbance, actuators.

    Args:
        scenario: the plant's description (``friction``, ``stiffness``, ``mass_scale``,
            ``link_mass_scale``, ``payload``, ``disturbance``, ``torque_limit``, ``max_speed``).
        nominal: the controller's robot, of which the plant is a copy with the scenario's
            model mismatch.
        actuated: the velocity indices of the actuated joints.
        backend: ``"numba"`` (the arithmetic compiled; falls back to ``"python"`` with a
            warning if numba cannot compile it) or ``"python"``. Same results.

    The state lives in the plant: :meth:`start` sets it, :meth:`hold` the actuator torque of
    the period, :meth:`advance` integrates (with the torque last held); :meth:`rk4` does the
    three on given arrays.
    """

    engine = "pinocchio"  # the physics: Pinocchio's forward dynamics, integrated by RK4
    name = "pinocchio"

    def __init__(
        self, scenario: Scenario, nominal: Robot, actuated: np.ndarray, backend: str = "python"
    ) -> None:
        model = _mismatched(nominal.model, scenario)
        self.model = model
        self.data = model.createData()
        self.euclidean = nominal.is_euclidean  # the same joints as the nominal model
        nv = model.nv
        self.damping = nominal.damping if scenario.friction else np.zeros(nv)
        self.coulomb = nominal.friction if scenario.friction else np.zeros(nv)
        self.stiffness = None
        if scenario.stiffness is not None:
            if not self.euclidean:
                raise InvalidInputError(
                    "stiffness", "a joint spring needs a robot without continuous joints"
                )
            self.stiffness = np.broadcast_to(np.asarray(scenario.stiffness, float), (nv,))
        self.sticky_mask = self.coulomb > 0
        self.sticky = bool(self.sticky_mask.any())
        self.disturbance = scenario.disturbance
        self.actuated = actuated
        self.max_speed = scenario.max_speed
        self.limit = actuator_limits(nominal, actuated) if scenario.torque_limit else None
        self._make_workspace()
        self._choose_kernel(backend)

    @classmethod
    def check(cls, scenario: Scenario) -> None:
        """Refuse an MJCF: it is a MuJoCo plant.

        Raises:
            InvalidInputError: (``mjcf``) the scenario gives one.
        """
        if scenario.mjcf is not None:
            raise InvalidInputError("mjcf", "an MJCF is a MuJoCo plant: give plant='mujoco' too")

    @classmethod
    def for_run(
        cls,
        scenario: Scenario,
        robot: Robot,
        actuated: np.ndarray,
        *,
        q0: np.ndarray,
        dt: float,
        substeps: int | None,
        backend: str,
    ) -> tuple[RK4Plant, int]:
        """The plant of a run (on the controller's backend), and its RK4 steps per period.

        The plant runs compiled when the controller does (same results). Without
        ``substeps``, as many as its fastest passive mode needs (:func:`stable_substeps`),
        with a warning when that is many (:func:`warn_long_run`); a warning too for joints
        whose damping outruns the control period (:func:`warn_stiff_joints`).

        Raises:
            SingularInertiaError: M(q0) is singular or nearly so: no forward dynamics.
        """
        plant = cls(scenario, robot, actuated, backend=backend)
        if substeps is None:
            substeps = stable_substeps(plant, q0, dt)
            warn_long_run(plant, q0, dt, substeps)
        warn_stiff_joints(plant, q0, dt)
        return plant, substeps

    def _make_workspace(self) -> None:
        """The workspace W of the kernel (its constant rows set), its views, and the mode."""
        W = np.zeros((N_ROWS, self.model.nv))
        W[DAMPING] = self.damping
        W[COULOMB] = self.coulomb
        if self.stiffness is not None:
            W[STIFFNESS] = self.stiffness
        W[LOWER], W[UPPER] = -np.inf, np.inf
        if self.limit is not None:
            W[UPPER, self.actuated] = self.limit
            W[LOWER, self.actuated] = -self.limit
        W[THRESHOLD] = np.where(self.sticky_mask, 0.0, -np.inf)
        self._W = W
        self._rows = tuple(W)  # views of each row, made once
        self._mode = (
            (DRY if self.sticky else 0)
            | (SPRING if self.stiffness is not None else 0)
            | (LIMITED if self.limit is not None else 0)
            | (EUCLIDEAN if self.euclidean else 0)
        )
        self._states = tuple(W[row] for row in (Q1, V1, Q2, V2, Q3, V3, Q4, V4))
        readonly = []
        for row in (Q1, V1, Q2, V2, Q3, V3, Q4, V4):
            view = W[row]
            view.flags.writeable = False  # what the disturbance sees: it cannot move the plant
            readonly.append(view)
        self._readonly = tuple(readonly)
        self._q = pin.neutral(self.model)  # the configuration, without a vector space
        self._held = False  # NET is up to date with the state and the held torque

    def _choose_kernel(self, backend: str) -> None:
        """The kernel's functions on the workspace: compiled for ``"numba"`` if it can be."""
        W = self._W
        self.backend = "python"
        W2, W3 = blocks(W)
        R2, R3 = tuple(W2), tuple(W3)  # made once, for the uncompiled kernel
        self._kd, self._stage_velocities = R2[STIFFNESS], R3[V2]
        self._hold = functools.partial(_hold, self._rows, R2)
        self._stage = functools.partial(_stage, self._rows, R2, R3)
        if backend == "numba":
            try:
                hold, stage = compiled()
                self._hold = functools.partial(hold, W)
                self._stage = functools.partial(stage, W)
                self.backend = "numba"
            except Exception as exc:  # whatever numba raises, the python plant still works
                warn(f"numba cannot compile the plant, using python instead: {exc}", TsmcWarning)
        self._tau = self._rows[TAU]
        # What advance() reads, in one attribute: in a 1 kHz loop each lookup counts.
        self._loop = (
            self._stage,
            pin.aba,
            self.model,
            self.data,
            self._states,
            self._rows[NET],
            self._rows[FORCE],
            self._mode | CHECK,  # the last step of a period
            self._mode | MORE,
        )

    # --- state ------------------------------------------------------------------------------

    def start(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Set the state (copied)."""
        rows = self._rows
        if self.euclidean:
            rows[Q1][:] = q
        else:
            self._q = np.array(q, dtype=float)
            rows[Q1][:] = 0.0
        rows[V1][:] = dq
        self._held = False

    @property
    def q(self) -> np.ndarray:
        """The configuration (a new array)."""
        return self._rows[Q1].copy() if self.euclidean else self._q.copy()

    @property
    def dq(self) -> np.ndarray:
        """The velocity (a new array)."""
        return self._rows[V1].copy()

    def hold(self, tau_act: np.ndarray, clip: bool = True) -> np.ndarray:
        """Hold the actuator torques ``tau_act`` (nv,) over the next :meth:`advance`.

        Clipped at the effort limits if the plant has them (and ``clip``). Returns the torque
        held, a view valid until the next call.
        """
        mode = self._mode if clip else self._mode & ~LIMITED
        try:
            self._hold(tau_act, mode)
        except TypeError:  # not a float64 vector the compiled signature accepts: convert
            self._hold(np.ascontiguousarray(tau_act, dtype=np.float64), mode)
        self._held = True
        return self._tau

    def advance(self, t: float, dt: float, substeps: int) -> tuple[np.ndarray, np.ndarray, bool]:
        """Integrate from ``t`` over ``dt`` by ``substeps`` RK4 steps, the torques held.

        Returns:
            The new ``(q, dq)`` (new arrays), and whether the state may have diverged (then
            test it exactly: a sum that overflows raises the flag without an infinite q).
        """
        stage, aba, model, data, states, net, force, last_mode, more_mode = self._loop
        q1, v1, q2, v2, q3, v3, q4, v4 = states
        disturbance, speed, add = self.disturbance, self.max_speed, np.add
        h = dt / substeps
        status, start = 0, not self._held  # start: NET to compute at the step's start
        self._held = False
        for i in range(substeps):
            ti, last = t + i * h, i == substeps - 1
            mode = last_mode if last else more_mode
            if start:
                stage(net, 0, h, mode, speed)
            if not self.euclidean:
                status = self._curved_step(ti, h, mode)
            elif disturbance is None:
                stage(aba(model, data, q1, v1, net), 1, h, mode, speed)
                stage(aba(model, data, q2, v2, net), 2, h, mode, speed)
                stage(aba(model, data, q3, v3, net), 3, h, mode, speed)
                status = stage(aba(model, data, q4, v4, net), 4, h, mode, speed)
            else:  # the disturbance sees read-only views of the stage's state
                r1, s1, r2, s2, r3, s3, r4, s4 = self._readonly
                add(net, disturbance(ti, r1, s1), force)
                stage(aba(model, data, q1, v1, force), 1, h, mode, speed)
                add(net, disturbance(ti + 0.5 * h, r2, s2), force)
                stage(aba(model, data, q2, v2, force), 2, h, mode, speed)
                add(net, disturbance(ti + 0.5 * h, r3, s3), force)
                stage(aba(model, data, q3, v3, force), 3, h, mode, speed)
                add(net, disturbance(ti + h, r4, s4), force)
                status = stage(aba(model, data, q4, v4, force), 4, h, mode, speed)
            start = bool(status & CROSSED)  # else the last stage computed it (MORE)
            if start:
                self._cross(ti + h, h)
                if last:
                    status = SUSPECT if suspect(self._state_q(), v1, speed) else 0
        if self.euclidean:
            return q1.copy(), v1.copy(), bool(status & SUSPECT)
        return self._q.copy(), v1.copy(), bool(status & SUSPECT)

    def _curved_step(self, t: float, h: float, mode: int) -> int:
        """One RK4 step on a configuration space that is not a vector space.

        The kernel's configuration rows are tangent displacements from the step's start
        (Q1 = 0); the stage configurations are ``pin.integrate`` of them.
        """
        rows, stage, speed = self._rows, self._stage, self.max_speed
        model, q0, disturbance = self.model, self._q, self.disturbance
        status = 0
        stages = ((Q1, V1, 0.0), (Q2, V2, 0.5 * h), (Q3, V3, 0.5 * h), (Q4, V4, h))
        for s, (qi, vi, offset) in enumerate(stages, start=1):
            q = q0 if s == 1 else pin.integrate(model, q0, rows[qi])
            tau = rows[NET]
            if disturbance is not None:
                tau = rows[FORCE]
                np.add(rows[NET], disturbance(t + offset, q, self._readonly[2 * s - 1]), tau)
            status = stage(pin.aba(model, self.data, q, rows[vi], tau), s, h, mode, speed)
        if not status & CROSSED:
            self._q = pin.integrate(model, q0, rows[QN])
            if mode & CHECK and not status & SUSPECT:
                status = SUSPECT if suspect(self._q, rows[V1], speed) else 0
        return status

    def _state_q(self) -> np.ndarray:
        return self._rows[Q1] if self.euclidean else self._q

    def _cross(self, t_end: float, h: float) -> None:
        """End a step in which a Coulomb joint's velocity crossed zero (see :meth:`_stick`)."""
        rows = self._rows
        q_start = self._state_q().copy()
        dq = rows[V1].copy()
        q_end = rows[QN].copy() if self.euclidean else pin.integrate(self.model, q_start, rows[QN])
        crossed = (self._stage_velocities * dq <= 0.0).any(axis=0) & self.sticky_mask
        dq_new = self._stick(t_end, q_end, rows[VN].copy(), rows[TAU].copy(), crossed)
        # A joint held at rest through the whole step has not moved: its stage velocities
        # (the first stage sees sgn(0) = 0, so a load accelerates it) are not motion, and
        # would make a stuck joint creep.
        held = crossed & (dq == 0.0) & (dq_new == 0.0)
        if held.any():
            step = rows[SQ].copy()
            step[held] = 0.0
            q_end = self.integrate(q_start, step, h / 6.0)
        rows[V1][:] = dq_new
        if self.euclidean:
            rows[Q1][:] = q_end
        else:
            self._q = q_end

    def rk4(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        tau_act: np.ndarray,
        dt: float,
        substeps: int,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, dq) by ``dt`` with ``substeps`` RK4 steps, torques held (not clipped).

        Returns the new ``(q, dq)``, new arrays.
        """
        self.start(q, dq)
        self.hold(np.asarray(tau_act, dtype=float), clip=False)
        q, dq, _ = self.advance(t, dt, substeps)
        return q, dq

    # --- the dynamics, one evaluation -------------------------------------------------------

    def acceleration(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau_act: np.ndarray
    ) -> np.ndarray:
        """q̈ for the actuator torques ``tau_act`` (nv,) at (t, q, dq)."""
        nv = self.model.nv
        z = np.stack((q if self.euclidean else np.zeros(nv), dq))
        pp, tau, tmp = np.empty((2, nv)), np.empty(nv), np.empty(nv)
        kd, coulomb = self._kd, self._rows[COULOMB]
        net_torque(tau_act, z, dq, kd, coulomb, self._mode, tau, pp, pp[0], pp[1], tmp)
        if self.disturbance is not None:
            tau += self.disturbance(t, q, dq)
        return pin.aba(self.model, self.data, q, dq, tau)

    def integrate(self, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
        """The configuration q ⊕ h v (plain addition for vector-space joints)."""
        return q + h * v if self.euclidean else pin.integrate(self.model, q, h * v)

    def _stick(
        self, t: float, q: np.ndarray, dq: np.ndarray, tau_act: np.ndarray, crossed: np.ndarray
    ) -> np.ndarray:
        """Karnopp-style stiction at zero crossings of the velocity of Coulomb joints.

        sgn(q̇) alone makes a stopped joint chatter across q̇ = 0 and creep. A joint whose
        velocity crossed (or sits at) zero stays stuck, q̇ = 0, if its Coulomb friction can
        hold it: if the generalized force needed to keep it at rest, M_ii q̈_i with q̈ the
        acceleration without its friction, is at most F_s,i (diagonal approximation).
        """
        trial = dq.copy()
        trial[crossed] = 0.0
        acceleration = self.acceleration(t, q, trial, tau_act)  # sgn(0) = 0: no friction
        M = pin.crba(self.model, self.data, q)
        holding = np.abs(np.diag(M) * acceleration) <= self.coulomb
        stuck = crossed & holding
        trial[~stuck] = dq[~stuck]
        return trial


Plant = RK4Plant
"""tsmc 0.1's name of :class:`RK4Plant` (``tsmc.plant.Plant``)."""
