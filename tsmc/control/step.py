r"""The control step of every law, per output coordinate: the one implementation.

Every law of :mod:`tsmc.laws` commands, for each output coordinate i,

.. math:: s_i = \dot e_i + \lambda_i e_i \quad \text{(eq. 4)}, \qquad
          v_i = \ddot q_{d,i} - \lambda_i \dot e_i - w_i, \qquad
          w_i = \rho_i(s_i) + \hat D_i \sigma(s_i)

with ρ the law's reaching term (:mod:`tsmc.reaching`), :math:`\hat D` its adaptive gain
(:mod:`tsmc.adaptation`) or, once coordinate i has switched, the PSD barrier gain
(:mod:`tsmc.barrier`), and σ = sgn (or 1 for the printed eq. 24). On the nominal model this
makes :math:`\dot s_i = -w_i + d_i`: w is the law's robust part.

:func:`_step` computes all of that in one loop over the coordinates, on plain floats, with the
law's pieces selected by the bits of ``mode``; :func:`_commit` then advances the law's state
(:math:`\hat D`, the super-twisting integral, the barrier latch and its guard counts). The two
functions are the only implementation of the arithmetic of a control step. They run in one
of two ways, from the same source:

* **compiled** by numba (the optional extra ``pin-tsmc[fast]``), on numpy arrays;
* **uncompiled**, as plain Python on lists of floats (each numpy call on a 7-vector costs
  0.3–0.4 µs whatever its arithmetic, so plain floats are faster than numpy here).

The source therefore uses only what both understand: ``len``, indexing of rows (``P[LAM]``,
then ``row[i]``), float arithmetic, ``abs`` and :mod:`math`. Scalar helpers that the loop calls
(:func:`friction_torque`) are compiled along with it (see :func:`compiled`).

Layout: ``P`` holds the law's parameters, one row per name below (read only); ``B`` holds what
a step writes (v, e, s, the pending increments, the friction torque, the barrier gain) and
the law's state (:math:`\hat D`, z, the latch, its switch times and guard counts), one row
each. A step changes no state: :func:`_step` writes only the output rows and the pending
increments, and returns status bits; :func:`_commit` applies the increments once the
controller knows the torque is finite, so that a NaN input never corrupts :math:`\hat D`.
"""

from __future__ import annotations

import importlib.util
import math
import types

import numpy as np

from ..compiling import Once
from ..exceptions import InvalidInputError
from .implicit import (
    barrier_power_root,
    barrier_root,
    power_const_root,
    power_sign_root,
    saturation_root,
    sign_root,
    super_twisting_implicit,
)

__all__ = [
    "CompiledStep",
    "PythonStep",
    "available",
    "compiled",
    "friction_torque",
    "friction_torques",
]

# ``mode``: the reaching term ρ (or the whole law, for computed torque) in the low bits, then
# one bit per option.
NONE, POWER, SIGN, SATURATION, SUPER_TWISTING, COMPUTED_TORQUE, CUSTOM = range(7)
KIND = 7
(
    ADAPTIVE,  # a D̂ term (D̂ sgn(s), or D̂ with SIGN_ROBUST off)
    CUSTOM_RATE,  # D̂' from the adaptation law's own rate(s, i), else ψ|s|^p
    BARRIER,  # Remark 3: the PSD barrier gain once |s_i| <= ε_i
    SIGN_ROBUST,  # D̂ sgn(s), else D̂ (the printed eq. 24)
    KEEP_REACHING,  # keep ρ on a coordinate that has switched to the barrier (barrier_tsmc)
    PRINTED_LAMBDA,  # λ q̇ as printed, instead of λ ė
    VISCOUS,  # add the known viscous friction F_d q̇ to the FRICTION row
    DRY,  # add the known Coulomb friction F_s sgn(·) to the FRICTION row
    COULOMB_MEASURED,  # sgn(q̇) for the Coulomb term, else sgn(q̇_d)
    IMPLICIT,  # w solved at the predicted next s (tsmc.implicit), else w(s_k)
    TDE,  # feed forward the time-delay estimate of the lumped disturbance
) = (1 << i for i in range(3, 14))
# The status _step returns.
NON_FINITE, LATCH, GUARD = 1, 2, 4
# Rows of P: λ; the reaching term's two parameters (k, r | K | K, φ | k₁, k₂ | k_d); the
# adaptation's exponent p and rate ψ; the barrier's ε, knee (1 − δ)ε and floor δε; friction;
# the time constant τ of the estimate's low-pass filter (TDE).
LAM, RHO_A, RHO_B, P_EXP, PSI, EPS, KNEE, FLOOR, DAMPING, COULOMB, TAU = range(11)
N_PARAMETERS = 11
# Rows of B: outputs of a step, pending increments, then the law's state.
(
    V,  # commanded acceleration v
    E,  # error x − x_d
    S,  # sliding variable s (eq. 4)
    FRICTION,  # known friction torque (fully actuated)
    PSD,  # the barrier gain D̂_psd of this command (switched coordinates)
    PENDING_DHAT,  # dt D̂' of this step
    PENDING_Z,  # dt k₂ sgn(s) of this step (super-twisting)
    DHAT,  # D̂_a, the adaptive estimate (frozen once a coordinate has switched)
    DHAT_USED,  # the gain the last committed command used: D̂_a, or D̂_psd where switched
    Z,  # the super-twisting integral z
    SWITCHED,  # 1.0 once the coordinate has switched to the barrier (eq. 31), else 0.0
    SWITCH_TIME,  # t̄ (NaN until the switch)
    GUARDS,  # samples with |s| >= ε after the switch (counts, exact as floats)
    PENDING_DIST,  # the disturbance estimate d̂_f of this step (TDE)
    PENDING_R,  # the whole robust command d̂_f + w of this step (TDE)
    DIST,  # d̂_f of the last accepted step (TDE)
    S_PREV,  # s of the last accepted step (TDE)
    R_PREV,  # d̂_f + w of the last accepted step (TDE)
    PRIMED,  # 1.0 once a step has been accepted (TDE: the first step has d̂ = 0)
) = range(19)
N_ROWS = 19


def friction_torque(dq, direction, damping, coulomb, viscous, dry):
    r"""The known friction of one DoF: :math:`F_d \dot q + F_s \operatorname{sgn}(\cdot)`.

    ``direction`` is the velocity whose sign the Coulomb term takes (q̇, or q̇_d for
    ``coulomb_from="reference"``); sgn(0) = 0.
    """
    f = 0.0
    if viscous:
        f = damping * dq
    if dry:
        f += coulomb * (1.0 if direction > 0.0 else (-1.0 if direction < 0.0 else 0.0))
    return f


def friction_torques(dq, direction, damping, coulomb, viscous, dry, out):
    """:func:`friction_torque` of every DoF, written into ``out`` (the underactuated map's)."""
    for i in range(len(dq)):
        out[i] = friction_torque(dq[i], direction[i], damping[i], coulomb[i], viscous, dry)


def call_custom(function, s, i):
    """A law's own ρ or adaptation rate, ``function(s, i)``, as a float (the uncompiled step).

    Raises:
        InvalidInputError: ``function`` returned something that is not one real number.
    """
    return _number(function, "(s, i)", function(s, i))


def _number(function, arguments: str, value) -> float:
    """``value``, which ``function`` returned, as a float, or an error naming ``law``."""
    try:
        return float(value)
    except (TypeError, ValueError):
        name = getattr(function, "__qualname__", repr(function))
        raise InvalidInputError(
            "law", f"{name}{arguments} must return one number, got {value!r}"
        ) from None


def no_custom(function, s, i):
    """What :func:`call_custom` is in the compiled step, which runs tsmc's own pieces only."""
    return math.nan


def call_custom_implicit(function, st, T, D, i):
    """A reaching term of one's own, solved implicitly: ``function(s̃, T, D, i)``, the root x.

    Raises:
        InvalidInputError: ``function`` returned something that is not one real number.
    """
    return _number(function, "(s, T, D, i)", function(st, T, D, i))


def no_custom_implicit(function, st, T, D, i):
    """What :func:`call_custom_implicit` is in the compiled step (tsmc's own pieces only)."""
    return math.nan


def _step(x, dq, xd, dqd, ddqd, P, B, mode, dt, rho, rate, held, held_t):
    """One step's arithmetic for every coordinate (see the module docstring); status bits.

    ``held`` is the status of the last accepted step if its commit was held back, else −1:
    the compiled step commits it here, at the start of the next call, which saves a call
    across numba's boundary per step (see :class:`CompiledStep`); ``held_t`` its time.

    The error is ``x − xd``; ``dq``, ``dqd``, ``ddqd`` are the velocities and the reference
    acceleration of the coordinates; ``rho`` and ``rate`` are the law's own reaching term
    (``rho(s, i)``, or with IMPLICIT ``rho(s̃, T, D, i)``, its implicit root) and adaptation
    rate (``rate(s, i)``), for ``CUSTOM`` and ``CUSTOM_RATE`` only; anything, e.g. 0, where
    the law has none: the compiled step takes integers there.
    """
    if held >= 0:
        _commit(P, B, mode, held, held_t)
    kind = mode & KIND
    adaptive = (mode & ADAPTIVE) != 0
    custom_rate = (mode & CUSTOM_RATE) != 0
    barrier = (mode & BARRIER) != 0
    sign_robust = (mode & SIGN_ROBUST) != 0
    keep_reaching = (mode & KEEP_REACHING) != 0
    printed = (mode & PRINTED_LAMBDA) != 0
    viscous = (mode & VISCOUS) != 0
    dry = (mode & DRY) != 0
    friction = viscous or dry
    coulomb_measured = (mode & COULOMB_MEASURED) != 0
    implicit = (mode & IMPLICIT) != 0 and kind != COMPUTED_TORQUE
    tde = (mode & TDE) != 0
    lam_, rho_a, rho_b, p_, psi_ = P[LAM], P[RHO_A], P[RHO_B], P[P_EXP], P[PSI]
    eps_, knee_, floor_, damping_, coulomb_ = P[EPS], P[KNEE], P[FLOOR], P[DAMPING], P[COULOMB]
    v_, e_, s_, friction_, psd_ = B[V], B[E], B[S], B[FRICTION], B[PSD]
    pending_dhat, pending_z, dhat_, z_, switched_ = (
        B[PENDING_DHAT],
        B[PENDING_Z],
        B[DHAT],
        B[Z],
        B[SWITCHED],
    )
    a_f = 0.0
    pending_dist = pending_r = dist_ = s_prev = r_prev = primed_ = v_  # bound on every path
    if tde:
        pending_dist, pending_r, dist_ = B[PENDING_DIST], B[PENDING_R], B[DIST]
        s_prev, r_prev, primed_ = B[S_PREV], B[R_PREV], B[PRIMED]
        # The estimate's low-pass filter d̂_f ← a d̂_f + (1 − a) d̂_k, a = exp(−T/τ) (τ = 0: none)
        tau = P[TAU][0] if len(x) > 0 else 0.0
        if tau > 0.0:
            a_f = math.exp(-dt / tau)
    status = 0
    for i in range(len(x)):
        e = x[i] - xd[i]
        de = dq[i] - dqd[i]
        lam = lam_[i]
        si = lam * e + de
        e_[i] = e
        s_[i] = si
        a = abs(si)
        sg = 1.0 if si > 0.0 else (-1.0 if si < 0.0 else si * 0.0)  # sgn(0) = 0, sgn(NaN) NaN
        on_barrier = barrier and switched_[i] != 0.0
        # w: the robust part of the law, v = q̈_d − λė − w − d̂_f.
        if kind == COMPUTED_TORQUE:
            v = ddqd[i]
            w = rho_a[i] * si  # k_d ė + k_p e = k_d s with λ = k_p / k_d
        else:
            v = ddqd[i] - lam * (dq[i] if printed else de)
            if implicit:
                w = _implicit_w(
                    kind, on_barrier, adaptive, sign_robust, keep_reaching, si, dt, i,
                    rho_a[i], rho_b[i], dhat_[i], eps_[i], z_, pending_z, psd_, rho,
                )  # fmt: skip
            else:
                w = 0.0
                if on_barrier and not keep_reaching:
                    if kind == SUPER_TWISTING:
                        pending_z[i] = 0.0  # eq. 34 drops the reaching term after the switch
                elif kind == POWER:
                    w = rho_a[i] * a ** rho_b[i] * sg  # k sig(s)^r, eq. (7)
                elif kind == SIGN:
                    w = rho_a[i] * sg
                elif kind == SATURATION:
                    y = si / rho_b[i]
                    w = rho_a[i] * (1.0 if y > 1.0 else (-1.0 if y < -1.0 else y))
                elif kind == SUPER_TWISTING:
                    w = rho_a[i] * math.sqrt(a) * sg - z_[i]
                    pending_z[i] = sg * rho_b[i] * dt
                elif kind == CUSTOM:
                    w = call_custom(rho, si, i)
        if adaptive:
            if on_barrier:
                if not implicit:
                    # Eq. 33 with the guard of tsmc.barrier: min(|s|, knee) / max(ε − ·, floor),
                    # and at most |s|/T: one period of it never carries s past the surface.
                    c = a if a < knee_[i] else knee_[i]
                    den = eps_[i] - c
                    if den < floor_[i]:
                        den = floor_[i]
                    gain = c / den
                    limit = a / dt
                    if gain > limit:
                        gain = limit
                    psd_[i] = gain
                    w += gain * sg
                pending_dhat[i] = 0.0  # D̂_a is frozen after t̄
                if a >= eps_[i]:
                    status |= GUARD
            else:
                if not implicit:
                    w += dhat_[i] * sg if sign_robust else dhat_[i]
                if custom_rate:
                    pending_dhat[i] = dt * call_custom(rate, si, i)
                else:
                    pending_dhat[i] = psi_[i] * dt * a ** p_[i]  # dt ψ|s|^p, eqs. (16), (23)
                if barrier and a <= eps_[i]:
                    status |= LATCH
        v -= w
        if tde:
            # Time-delay estimation: d̂_k = (s_k − s_{k−1})/T + r_{k−1}, the lumped disturbance
            # that explains the last period (r_{k−1} its whole robust command), fed forward;
            # 0 on the first step.
            d_f = 0.0
            if primed_[i] != 0.0:
                d_f = a_f * dist_[i] + (1.0 - a_f) * ((si - s_prev[i]) / dt + r_prev[i])
            v -= d_f
            pending_dist[i] = d_f
            pending_r[i] = d_f + w
        v_[i] = v
        if friction:
            friction_[i] = friction_torque(
                dq[i], dq[i] if coulomb_measured else dqd[i], damping_[i], coulomb_[i], viscous, dry
            )
        finite = math.isfinite(si) and math.isfinite(v)
        if adaptive:
            finite = finite and math.isfinite(pending_dhat[i])  # ψ|s|^p can overflow alone
        if not finite:
            status |= NON_FINITE
    return status


def _implicit_w(
    kind, on_barrier, adaptive, sign_robust, keep_reaching, st, T, i, ka, kb, dhat, eps, z_,
    pending_z, psd_, rho
):  # fmt: skip
    r"""The robust part :math:`w = (\tilde s - x)/T` of an implicit step, x the law's root.

    x solves :math:`x = \tilde s - T w(x)` for the law's w (:mod:`tsmc.implicit`):
    :math:`\rho(x) + \hat D \operatorname{sgn}(x)` in phase 1 (:math:`\hat D` a constant
    without sgn for the printed eq. 24: ``power_const_root``, or for another term the root
    without it for the shifted :math:`\tilde s - T\hat D`), the barrier's
    :math:`x/(\varepsilon - |x|)` (plus the power term for ``barrier_tsmc``) once switched.
    Writes the super-twisting's pending z increment and the barrier gain of a switched
    coordinate, :math:`|x|/(\varepsilon - |x|)`.
    """
    D = dhat if adaptive else 0.0
    constant = adaptive and not sign_robust and not on_barrier  # D̂ without sgn (eq. 24 printed)
    if on_barrier:
        if keep_reaching and kind == POWER:
            x = barrier_power_root(st, T, ka, kb, eps)
        else:
            x = barrier_root(st, T, eps)
            if kind == SUPER_TWISTING:
                pending_z[i] = 0.0  # eq. 34 drops the reaching term after the switch
    elif kind == POWER:
        if constant:  # noqa: SIM108 (a function chosen as a value does not compile)
            x = power_const_root(st, T, ka, kb, D)
        else:
            x = power_sign_root(st, T, ka, kb, D)
    elif constant:
        # Any other term with a constant D̂: the same root as without it, for s̃ − T D̂.
        x = _implicit_x(kind, st - T * D, T, i, ka, kb, 0.0, z_, pending_z, rho)
    else:
        x = _implicit_x(kind, st, T, i, ka, kb, D, z_, pending_z, rho)
    w = (st - x) / T
    if on_barrier:
        # The barrier gain |x|/(ε − |x|), read off w (ε − |x| loses digits near ε; w does not).
        psd_[i] = abs(w) - (ka * abs(x) ** kb if keep_reaching and kind == POWER else 0.0)
    return w


def _implicit_x(kind, st, T, i, ka, kb, D, z_, pending_z, rho):
    """The root x of a phase-1 term other than the power rate, with D̂ sgn(x) (D ≥ 0)."""
    if kind == SIGN:
        return sign_root(st, T, ka + D)
    if kind == SATURATION:
        return saturation_root(st, T, ka, kb)  # no D̂ with a saturation (refused at build)
    if kind == SUPER_TWISTING:
        x, z_next = super_twisting_implicit(st, z_[i], T, ka, kb)
        pending_z[i] = z_[i] - z_next
        return x
    if kind == CUSTOM:
        return call_custom_implicit(rho, st, T, D, i)
    return sign_root(st, T, D)  # NONE: D̂ sgn(x) alone (theorem1), or nothing


def _commit(P, B, mode, status, t):
    r"""Advance the law's state by the step :func:`_step` computed (a finite one) at time t.

    :math:`\hat D_a` += its pending increment (not where switched), z −= its own, guard
    events are counted, and every coordinate with :math:`|s_i| \le \varepsilon_i` for the
    first time switches, at t (eq. 31: that sample's command was still phase 1, so the gain
    reported for it is its :math:`\hat D_a`; the barrier gain from the next sample on).
    """
    adaptive = (mode & ADAPTIVE) != 0
    barrier = (mode & BARRIER) != 0
    super_twisting = (mode & KIND) == SUPER_TWISTING
    tde = (mode & TDE) != 0
    eps_ = P[EPS]
    s_, psd_, pending_dhat, pending_z = B[S], B[PSD], B[PENDING_DHAT], B[PENDING_Z]
    dhat_, used_, z_ = B[DHAT], B[DHAT_USED], B[Z]
    switched_, time_, guards_ = B[SWITCHED], B[SWITCH_TIME], B[GUARDS]
    dist_, pending_dist, s_prev, r_prev, pending_r, primed_ = (
        B[DIST],
        B[PENDING_DIST],
        B[S_PREV],
        B[R_PREV],
        B[PENDING_R],
        B[PRIMED],
    )
    guard = (status & GUARD) != 0
    latch = (status & LATCH) != 0
    for i in range(len(s_)):
        if barrier and switched_[i] != 0.0:
            used_[i] = psd_[i]
            if guard and abs(s_[i]) >= eps_[i]:
                guards_[i] += 1.0
        else:
            if adaptive:
                dhat_[i] += pending_dhat[i]
                used_[i] = dhat_[i]
            if latch and abs(s_[i]) <= eps_[i]:
                switched_[i] = 1.0
                time_[i] = t
        if super_twisting:
            z_[i] -= pending_z[i]
        if tde:
            dist_[i] = pending_dist[i]
            s_prev[i] = s_[i]
            r_prev[i] = pending_r[i]
            primed_[i] = 1.0


def available() -> bool:
    """Whether numba is installed (the compiled step can be used)."""
    return importlib.util.find_spec("numba") is not None


def _compile():
    """Compile :func:`_step` and :func:`_commit` for their one signature each.

    The helpers they call are compiled first and put where the compiled functions look them
    up: a copy of this module's globals, so that the uncompiled functions keep calling the
    plain Python ones. There :func:`call_custom` is :func:`no_custom`: the compiled step runs
    tsmc's own pieces only.
    """
    import numba

    from . import implicit

    namespace = {**vars(implicit), **globals()}

    def jit(function, signature=None, name=None):
        copy = types.FunctionType(function.__code__, namespace, function.__name__)
        copy.__qualname__, copy.__module__ = function.__qualname__, function.__module__
        options = dict(cache=True, nogil=True)
        compiled = numba.njit(signature, **options) if signature else numba.njit(**options)
        namespace[name or function.__name__] = compiled(copy)
        return namespace[name or function.__name__]

    for value in list(vars(implicit).values()):  # every root and the helpers they call
        if isinstance(value, types.FunctionType) and value.__module__ == implicit.__name__:
            jit(value)
    jit(friction_torque)
    jit(no_custom_implicit, name="call_custom_implicit")
    jit(_implicit_x)
    jit(_implicit_w)
    jit(no_custom, name="call_custom")
    i64, f64, matrix = numba.int64, numba.float64, numba.float64[:, ::1]
    # The inputs are read, never written: typed read-only, they match writable and read-only
    # arrays alike (a read-only array did not match a writable type: numba's TypeError cost
    # about 250 µs a call before the copy).
    vector = numba.types.Array(numba.float64, 1, "A", readonly=True)
    commit = jit(_commit, numba.void(matrix, matrix, i64, i64, f64))
    step = jit(
        _step,
        i64(
            vector, vector, vector, vector, vector,  # x, dq, xd, dqd, ddqd (any layout)
            matrix, matrix, i64, f64,  # P, B, mode, dt
            i64, i64,  # rho, rate: no function of one's own
            i64, f64,  # held, held_t: the commit held back from the last step
        ),
    )  # fmt: skip
    return step, commit


compiled = Once(_compile)
"""``compiled()``: ``(step, commit)`` compiled by numba (or loaded from its cache), once; a
failure is remembered and raised again (compiling takes about a second)."""


def blank(size: int) -> np.ndarray:
    """A fresh B block for ``size`` coordinates: zeros, no switch time."""
    block = np.zeros((N_ROWS, size))
    block[SWITCH_TIME] = np.nan
    return block


class PythonStep:
    """A law's step run uncompiled: :func:`_step` and :func:`_commit` on lists of floats.

    Args:
        spec: the law's :class:`~tsmc.laws.StepSpec` (with the controller's bits added).
    """

    backend = "python"

    def __init__(self, spec) -> None:
        self.spec = spec
        self.mode = spec.mode
        self.P = spec.parameters.tolist()
        self.B = spec.initial.tolist()
        self.rho, self.rate = spec.rho, spec.rate
        self.stateful = bool(spec.mode & (ADAPTIVE | BARRIER | TDE)) or (
            (spec.mode & KIND) == SUPER_TWISTING
        )

    def run(self, x, dq, xd, dqd, ddqd, dt: float) -> tuple[int, np.ndarray]:
        """The status bits and the commanded acceleration v (a new array)."""
        B = self.B
        try:
            status = _step(
                x.tolist(),
                dq.tolist(),
                xd.tolist(),
                dqd.tolist(),
                ddqd.tolist(),
                self.P,
                B,
                self.mode,
                dt,
                self.rho,
                self.rate,
                -1,  # committed at once (see CompiledStep)
                0.0,
            )
        except OverflowError:  # float ** float raises where numba returns inf
            return NON_FINITE, np.full(len(B[V]), np.inf)
        return status, np.array(B[V])

    def friction(self) -> np.ndarray:
        """The known friction torque of the last step (fully actuated)."""
        return np.array(self.B[FRICTION])

    def commit(self, status: int, dt: float, t: float) -> None:
        """Advance the state by the last (finite) step, which started at time ``t``."""
        if self.stateful:
            _commit(self.P, self.B, self.mode, status, t)
        if self.spec.on_commit is not None:
            self.spec.on_commit(np.array(self.B[S]), dt)

    def row(self, index: int) -> np.ndarray:
        """Row ``index`` of the block, as a new array."""
        return np.array(self.B[index])

    def reset(self) -> None:
        """Back to the initial state."""
        self.B = self.spec.initial.tolist()
        if self.spec.on_reset is not None:
            self.spec.on_reset()


class CompiledStep(PythonStep):
    """A law's step compiled by numba: :func:`_step` and :func:`_commit` on numpy arrays.

    Each call across numba's boundary costs about 0.4 µs of dispatch, a third of the step, so
    the commit of an accepted step is held back and done by the compiled step of the next
    call, at its start; anything that reads the state (:meth:`row`) commits first. What is
    observed is the same as committing at once.

    Raises:
        Exception: whatever numba raises if it cannot compile (see :func:`compiled`).
    """

    backend = "numba"

    def __init__(self, spec) -> None:
        self._kernel, self._commit = compiled()  # compiles, or raises
        super().__init__(spec)
        self.P = spec.parameters.copy()
        self.B = spec.initial.copy()
        self.held, self.held_t = -1, 0.0
        self._views()

    def _views(self) -> None:
        # The rows run() and friction() return, made once: a view costs ~0.1 µs a call.
        self._v, self._friction = self.B[V], self.B[FRICTION]

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_v"], state["_friction"]  # a pickled view would be a copy, not a view
        del state["_kernel"], state["_commit"]  # (this process's compiled functions)
        return state

    def __setstate__(self, state: dict) -> None:
        # Unpickled in another process: the compiled functions are this module's, not the
        # object's; make sure they exist (numba's cache makes it quick).
        self._kernel, self._commit = compiled()
        self.__dict__.update(state)
        self._views()

    def run(self, x, dq, xd, dqd, ddqd, dt: float) -> tuple[int, np.ndarray]:
        """The status bits and the commanded acceleration v (a view of the block)."""
        kernel = self._kernel
        B, held = self.B, self.held
        try:
            status = kernel(x, dq, xd, dqd, ddqd, self.P, B, self.mode, dt, 0, 0, held, self.held_t)
        except TypeError:
            # Read-only inputs do not match the compiled signature: copy them.
            x, dq, xd, dqd, ddqd = (np.array(a, dtype=np.float64) for a in (x, dq, xd, dqd, ddqd))
            status = kernel(x, dq, xd, dqd, ddqd, self.P, B, self.mode, dt, 0, 0, held, self.held_t)
        self.held = -1
        return status, self._v

    def friction(self) -> np.ndarray:
        """The known friction torque of the last step (a view of the block)."""
        return self._friction

    def commit(self, status: int, dt: float, t: float) -> None:
        """Advance the state by the last (finite) step, which started at time ``t`` (held)."""
        if self.stateful:
            self.held, self.held_t = status, t

    def row(self, index: int) -> np.ndarray:
        """Row ``index`` of the block (the held commit done first), as a new array."""
        if self.held >= 0:
            self._commit(self.P, self.B, self.mode, self.held, self.held_t)
            self.held = -1
        return self.B[index].copy()

    def reset(self) -> None:
        """Back to the initial state."""
        self.B[:] = self.spec.initial
        self.held = -1
