r"""The control step of every law, per output coordinate: one source, specialised per law.

Every law of :mod:`tsmc.control.laws` commands, for each output coordinate i,

.. math:: s_i = \dot e_i + \lambda_i e_i \quad \text{(eq. 4)}, \qquad
          v_i = \ddot q_{d,i} - \lambda_i \dot e_i - w_i, \qquad
          w_i = \rho_i(s_i) + \hat D_i \sigma(s_i)

with ρ the law's reaching term, :math:`\hat D` its adaptive gain or, once coordinate i has
switched, the PSD barrier gain, and σ = sgn (or 1 for the printed eq. 24). On the nominal model
this makes :math:`\dot s_i = -w_i + d_i`: w is the law's robust part.

:func:`_step` computes all of that in one loop over the coordinates, on plain floats;
:func:`_commit` then advances the law's state (:math:`\hat D`, a reaching term's state z, the
barrier latch and its guard counts). The arithmetic of each piece is not here: it is the
piece's own **kernels** (:mod:`tsmc.control.pieces`: a reaching term's ``rho``, ``root`` and
``barrier_root``, an adaptation law's ``increment``, the barrier's ``gain`` and ``root``),
which this source calls by the names ``reaching_rho``, ``reaching_root``, … A law's step is
this source **specialised** with its pieces' kernels bound to those names
(:class:`Kernels`, :func:`specialise`), in one of two ways:

* **compiled** by numba (the optional extra ``pin-tsmc[fast]``), on numpy arrays: a copy of
  the source per combination of piece types, compiled once and cached on disk under a name
  made of the kernels' code (:func:`tsmc.compiling.njit_tree`);
* **uncompiled**, as plain Python on lists of floats (each numpy call on a 7-vector costs
  0.3–0.4 µs whatever its arithmetic, so plain floats are faster than numpy here).

The source therefore uses only what both understand: ``len``, indexing of rows (``P[LAM]``,
then ``row[i]``), float arithmetic, ``abs`` and :mod:`math`. ``STATEFUL`` (whether the reaching
term carries a state z) is bound as a constant: it decides the kernels' signatures, and numba
removes the branch not taken.

Layout: ``P`` holds the law's parameters, one row per name below (read only); ``G`` the gains of
the reaching term (rows 0 to n − 1, one per coordinate: ``g = G[i]`` is what its kernels get)
and of the adaptation law (rows n to 2n − 1), each row as wide as the wider of the two (one
matrix, not two: each array argument costs numba's dispatch about 30 ns a call); ``B`` holds
what a step writes (v, e, s, the pending increments, the friction torque, the barrier gain) and
the law's state (:math:`\hat D`, z, the latch, its switch times and guard counts), one row each.
A step changes no state: :func:`_step` writes only the output rows and the pending values, and
returns status bits; :func:`_commit` applies them once the controller knows the torque is
finite, so that a NaN input never corrupts :math:`\hat D`.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..compiling import code_digest, njit_tree
from ..exceptions import InvalidInputError
from .estimators import eso_update, levant_update
from .pieces.barrier import PSDBarrier

__all__ = [
    "CompiledStep",
    "Kernels",
    "PythonStep",
    "available",
    "friction_torque",
    "friction_torques",
    "specialise",
]

# ``mode``: one bit per option of the law and the controller.
(
    ADAPTIVE,  # a D̂ term (D̂ sgn(s), or D̂ with SIGN_ROBUST off)
    BARRIER,  # Remark 3: the PSD barrier gain once |s_i| <= ε_i
    SIGN_ROBUST,  # D̂ sgn(s), else D̂ (the printed eq. 24)
    KEEP_REACHING,  # keep ρ on a coordinate that has switched to the barrier (barrier_tsmc)
    PRINTED_LAMBDA,  # λ q̇ as printed, instead of λ ė
    VISCOUS,  # add the known viscous friction F_d q̇ to the FRICTION row
    DRY,  # add the known Coulomb friction F_s sgn(·) to the FRICTION row
    COULOMB_MEASURED,  # sgn(q̇) for the Coulomb term, else sgn(q̇_d)
    IMPLICIT,  # w solved at the predicted next s (the kernels' roots), else w(s_k)
    TDE,  # feed forward the time-delay estimate of the lumped disturbance
    PD,  # computed torque: v = q̈_d − w, no λė term (w = k_d s)
    ESO,  # the extended-state observer: ê, ė̂ in s, d̂ fed forward (estimators.eso_update)
    LEVANT,  # ė̂ from Levant's differentiator of e (estimators.levant_update)
) = (1 << i for i in range(13))
# The status _step returns.
NON_FINITE, LATCH, GUARD = 1, 2, 4
# Rows of P: λ; the barrier's ε, knee (1 − δ)ε and floor δε; friction; the time constant τ of
# the estimate's low-pass filter (TDE); 1.0 where the viscous compensation takes q̇_d, not q̇;
# the ESO's bandwidth ω_o and order (3 or 4); the differentiator's Lipschitz constant L.
LAM, EPS, KNEE, FLOOR, DAMPING, COULOMB, TAU, VISCOUS_REFERENCE = range(8)
ESO_BANDWIDTH, ESO_ORDER, LEVANT_LIPSCHITZ = range(8, 11)
N_PARAMETERS = 11
# Rows of B: outputs of a step, pending values, then the law's state.
(
    V,  # commanded acceleration v
    E,  # error x − x_d
    S,  # sliding variable s (eq. 4)
    FRICTION,  # known friction torque (fully actuated)
    PSD,  # the barrier gain D̂_psd of this command (switched coordinates)
    PENDING_DHAT,  # dt D̂' of this step (phase 1: _commit skips it once switched)
    Z_NEXT,  # the reaching term's state after this step (a stateful term: super-twisting's z)
    DHAT,  # D̂_a, the adaptive estimate (frozen once a coordinate has switched)
    DHAT_USED,  # the gain the last committed command used: D̂_a, or D̂_psd where switched
    Z,  # the reaching term's state z
    SWITCHED,  # 1.0 once the coordinate has switched to the barrier (eq. 31), else 0.0
    SWITCH_TIME,  # t̄ (NaN until the switch)
    GUARDS,  # samples with |s| >= ε after the switch (counts, exact as floats)
    PENDING_DIST,  # the disturbance estimate d̂_f of this step (TDE)
    PENDING_R,  # the whole robust command r = d̂_f + w of this step (TDE, delay)
    DIST,  # d̂_f of the last accepted step (TDE)
    S_PREV,  # s of the last accepted step (TDE)
    PRIMED,  # 1.0 once a step has been accepted (TDE: the first step has d̂ = 0; delay)
    HELD,  # 1.0 where this step's command is held at a limit (set by the controller's limits)
    PENDING_HOLD,  # the r of v = 0 (the holding torque) at the first step (delay)
    X_E,  # the estimator's state: ê (ESO) or z₀ (the differentiator)
    X_DE,  # ė̂ (ESO) or z₁ (the differentiator)
    X_D,  # d̂ (ESO)
    X_DD,  # d̂' (the ESO of order 4)
    PENDING_X_E,  # the four, at this step (committed with it)
    PENDING_X_DE,
    PENDING_X_D,
    PENDING_X_DD,
    VELOCITY,  # the output velocity this step used: q̇, or q̇_d + ė̂ (an estimator's)
    PENDING_A,  # the error acceleration a = v − q̈_d this step commands (ESO)
    PENDING_HOLD_A,  # the a of v = 0 (the holding torque) at the first step (ESO, delay)
    R_PREV,  # r applied over the last period (TDE); then the d commands in flight (delay)
) = range(32)
N_ROWS = 32
"""The rows of ``B`` without a delay; with ``delay = d`` the block has ``N_ROWS + d`` rows: the
r of the last d + 1 accepted steps, oldest first, from ``R_PREV`` on (the oldest is the one
the drives applied over the last period, the others are in flight). The ESO adds d + 1 rows
after them: the error accelerations a of the same steps, oldest first (:func:`_depth`)."""


def _depth(B: Any, mode: int) -> int:
    """The commands in flight (the controller's delay d), read off the block's rows."""
    extra = len(B) - N_ROWS
    return (extra - 1) // 2 if (mode & ESO) != 0 else extra


def friction_torque(
    dq: float, direction: float, damping: float, coulomb: float, viscous: bool, dry: bool
) -> float:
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


def friction_torques(
    dq: Any, direction: Any, damping: Any, coulomb: Any, viscous: bool, dry: bool, out: Any
) -> None:
    """:func:`friction_torque` of every DoF, written into ``out`` (the underactuated map's)."""
    for i in range(len(dq)):
        out[i] = friction_torque(dq[i], direction[i], damping[i], coulomb[i], viscous, dry)


# --- the kernels' names in the source, bound by specialise() -------------------------------

STATEFUL = False


def reaching_rho(*args: Any) -> Any:
    """Bound per law: the reaching term's ``rho`` (see :mod:`tsmc.control.pieces.reaching`)."""
    raise NotImplementedError("the step runs specialised (tsmc.control.step.specialise)")


reaching_root = reaching_barrier_root = adaptation_increment = reaching_rho
barrier_gain, barrier_root = PSDBarrier.gain, PSDBarrier.root


def _step(
    x: Any, dq: Any, xd: Any, dqd: Any, ddqd: Any, P: Any, G: Any, B: Any,
    mode: int, dt: float, held: int, held_t: float,
) -> int:  # fmt: skip
    """One step's arithmetic for every coordinate (see the module docstring); status bits.

    The error is ``x − xd``; ``held`` is the status of the last accepted step if its commit
    was held back (committed here first: see :class:`CompiledStep`), else −1; ``held_t`` its
    time. The adaptive and TDE parts are written out here, not called: a call per coordinate
    made the compiled step of ``theorem2`` 1.8 times as long.
    """
    if held >= 0:
        _commit(P, B, mode, held, held_t)
    adaptive, barrier = (mode & ADAPTIVE) != 0, (mode & BARRIER) != 0
    keep_reaching, sign_robust = (mode & KEEP_REACHING) != 0, (mode & SIGN_ROBUST) != 0
    viscous, dry = (mode & VISCOUS) != 0, (mode & DRY) != 0
    pd, tde = (mode & PD) != 0, (mode & TDE) != 0
    implicit = (mode & IMPLICIT) != 0 and not pd
    lam_, eps_, knee_, floor_ = P[LAM], P[EPS], P[KNEE], P[FLOOR]
    v_, e_, s_, friction_, switched_ = B[V], B[E], B[S], B[FRICTION], B[SWITCHED]
    z_, z_next, dhat_, pending_dhat, psd_ = B[Z], B[Z_NEXT], B[DHAT], B[PENDING_DHAT], B[PSD]
    dist_, s_prev, r_prev, primed_ = B[DIST], B[S_PREV], B[R_PREV], B[PRIMED]
    # TDE's low-pass filter d̂_f ← a d̂_f + (1 − a) d̂_k, a = exp(−T/τ) (τ = 0: none)
    tau = P[TAU][0] if tde and len(x) > 0 else 0.0
    a_f = math.exp(-dt / tau) if tau > 0.0 else 0.0
    eso, levant = (mode & ESO) != 0, (mode & LEVANT) != 0
    estimated = eso or levant  # the velocity is an estimate, not dq
    depth = _depth(B, mode)  # the commands in flight (the controller's delay)
    status = 0
    n = len(x)
    for i in range(n):
        e, de, lam = x[i] - xd[i], dq[i] - dqd[i], lam_[i]
        e_[i] = e  # the measured error
        d_f = 0.0
        speed = dq[i]  # the output's velocity, measured or estimated
        if estimated:
            e, de, d_f = _estimate(e, de, i, mode, dt, P, B)
            speed = dqd[i] + de
        B[VELOCITY][i] = speed
        si = lam * e + de
        s_[i] = si
        if tde and primed_[i] != 0.0:
            # d̂_k = (s_k − s_{k−1})/T + r_{k−1}: the lumped disturbance that explains the last
            # period (r_{k−1} the robust command applied over it), filtered; 0 at first.
            d_f = a_f * dist_[i] + (1.0 - a_f) * ((si - s_prev[i]) / dt + r_prev[i])
        st = si  # the s the law is solved at: s_k, or with a delay the s its command meets
        if depth > 0:
            st = _predicted(si, d_f, de, lam, ddqd[i], speed, dqd[i], i, mode, dt, B)
        sg = 1.0 if st > 0.0 else (-1.0 if st < 0.0 else st * 0.0)  # sgn(0) = 0, sgn(NaN) NaN
        on_barrier = barrier and switched_[i] != 0.0
        g = G[i]
        # w: the robust part of the law, v = q̈_d − λė − w − d̂_f.
        if pd:
            v, w = ddqd[i], 0.0
            if not STATEFUL:  # (a constant: numba types only the branch taken)
                w = reaching_rho(st, g)  # k_d ė + k_p e = k_d s with λ = k_p / k_d
        else:
            v = ddqd[i] - lam * (speed if (mode & PRINTED_LAMBDA) != 0 else de)
            if implicit:
                w = _implicit_w(mode, on_barrier, st, dt, i, g, P, B)
            elif on_barrier and not keep_reaching:
                w = 0.0  # eq. 34 drops the reaching term after the switch
                if STATEFUL:
                    z_next[i] = z_[i]
            elif STATEFUL:
                w, z_next[i] = reaching_rho(st, dt, g, z_[i])
            else:
                w = reaching_rho(st, g)
        if adaptive and on_barrier:
            # (D̂_a is frozen after t̄: _commit skips a switched coordinate's increment.)
            if not implicit:  # the barrier gain of eq. 33, guarded (implicit: in its root)
                gain = barrier_gain(abs(st), dt, eps_[i], knee_[i], floor_[i])
                psd_[i] = gain
                w += gain * sg
            if abs(si) >= eps_[i]:
                status |= GUARD
        elif adaptive:
            if not implicit:  # D̂ sgn(s), or D̂ (eq. 24 printed)
                w += dhat_[i] * sg if sign_robust else dhat_[i]
            pending_dhat[i] = adaptation_increment(st, dt, G[n + i])  # T ψ|s|^p, eqs. 16, 23
            if barrier and abs(si) <= eps_[i]:
                status |= LATCH
        v -= w
        if tde or eso:
            v -= d_f  # the estimate fed forward
            B[PENDING_DIST][i] = d_f
        if tde or eso or depth > 0:
            B[PENDING_R][i] = d_f + w
        if eso:
            B[PENDING_A][i] = v - ddqd[i]
        v_[i] = v
        if viscous or dry:
            friction_[i] = _known_friction(speed, dqd[i], i, mode, P)
        finite = math.isfinite(si) and math.isfinite(v)
        if adaptive:
            finite = finite and math.isfinite(pending_dhat[i])  # ψ|s|^p can overflow alone
        if not finite:
            status |= NON_FINITE
    return status


def _known_friction(speed: float, dqd: float, i: int, mode: int, P: Any) -> float:
    """:func:`friction_torque` of output i as the law compensates it (``viscous_from``, …)."""
    direction = speed if (mode & COULOMB_MEASURED) != 0 else dqd
    return friction_torque(
        dqd if P[VISCOUS_REFERENCE][i] != 0.0 else speed,
        direction, P[DAMPING][i], P[COULOMB][i], (mode & VISCOUS) != 0, (mode & DRY) != 0,
    )  # fmt: skip


def _estimate(
    y: float, de: float, i: int, mode: int, dt: float, P: Any, B: Any
) -> tuple[float, float, float]:
    r"""The estimator's (e, ė, d̂) of coordinate i at this sample, its state written pending.

    ``y`` is the measured error, ``de`` the measured ė (used only at the first sample, to
    start from: the controller gives ė = −q̇_d there, the arm at rest, if it has no velocity).
    The ESO (:func:`tsmc.control.estimators.eso_update`) predicts over the error
    acceleration applied over the last period (the oldest of its rows) and corrects by y; the
    differentiator (:func:`~tsmc.control.estimators.levant_update`) gives ė̂ and leaves e
    measured (and d̂ = 0: it estimates no disturbance).
    """
    d = 0.0
    if B[PRIMED][i] == 0.0:
        e, dd = y, 0.0
    elif (mode & ESO) != 0:
        e, de, d, dd = eso_update(
            int(P[ESO_ORDER][i]), dt, P[ESO_BANDWIDTH][i], y, B[N_ROWS + _depth(B, mode)][i],
            B[X_E][i], B[X_DE][i], B[X_D][i], B[X_DD][i],
        )  # fmt: skip
    else:
        e, de = levant_update(dt, P[LEVANT_LIPSCHITZ][i], y, B[X_E][i], B[X_DE][i])
        dd = 0.0
    B[PENDING_X_E][i], B[PENDING_X_DE][i] = e, de
    B[PENDING_X_D][i], B[PENDING_X_DD][i] = d, dd
    if (mode & ESO) == 0:
        return y, de, 0.0
    return e, de, d


def _predicted(
    si: float, d_f: float, de: float, lam: float, ddqd: float, dq: float, dqd: float,
    i: int, mode: int, dt: float, B: Any,
) -> float:  # fmt: skip
    r"""The s that this step's command will meet: :math:`s_{k+d}`, d = the commands in flight.

    :math:`\tilde s = s_k + T\sum_j(\hat d - r_j)` over the d commands in flight (rows
    ``R_PREV + 1`` on) on the nominal model, where :math:`\dot s = -r + \hat d`; computed
    torque and the printed λ add what their v leaves of ṡ (:math:`\lambda\dot e`,
    :math:`-\lambda\dot q_d`). At the first step the drives apply the holding torque (v = 0,
    :math:`r = \ddot q_d - \lambda\dot e`) until this step's command arrives: its r is
    written to ``PENDING_HOLD`` for the commit.
    """
    depth = _depth(B, mode)
    pd = (mode & PD) != 0
    printed = (mode & PRINTED_LAMBDA) != 0
    if (mode & ESO) != 0 and B[PRIMED][i] == 0.0:
        B[PENDING_HOLD_A][i] = -ddqd  # v = 0 until the first command arrives
    if B[PRIMED][i] != 0.0:
        inflight = 0.0
        for j in range(1, depth + 1):
            inflight += B[R_PREV + j][i]
    else:
        hold = ddqd
        if not pd:
            hold -= lam * (dq if printed else de)
        B[PENDING_HOLD][i] = hold
        inflight = depth * hold
    drift = d_f
    if pd:
        drift += lam * de
    elif printed:
        drift -= lam * dqd
    return si + dt * (depth * drift - inflight)


def _implicit_w(
    mode: int, on_barrier: bool, st: float, T: float, i: int, g: Any, P: Any, B: Any
) -> float:
    r"""The robust part :math:`w = (\tilde s - x)/T` of an implicit step, x the law's root.

    x solves :math:`x = \tilde s - T w(x)` for the law's w (:mod:`tsmc.control.implicit`):
    in phase 1 the reaching term's root at :math:`\tilde s` shifted by the adaptive gain —
    :math:`\tilde s - T\hat D \operatorname{sgn}\tilde s` past the set-valued part
    :math:`|\tilde s| \le T\hat D` (where x = 0), or :math:`\tilde s - T\hat D` for the printed
    eq. 24; once switched, the barrier's root :math:`x/(\varepsilon - |x|)`, or the reaching
    term's ``barrier_root`` for ``barrier_tsmc``. Writes the term's next state and the barrier
    gain of a switched coordinate, :math:`|x|/(\varepsilon - |x|)`.
    """
    z_, z_next = B[Z], B[Z_NEXT]
    keep_reaching = (mode & KEEP_REACHING) != 0
    if on_barrier:
        if keep_reaching:
            x = reaching_barrier_root(st, T, g, P[EPS][i])
        else:
            x = barrier_root(st, T, P[EPS][i])
            if STATEFUL:
                z_next[i] = z_[i]  # eq. 34 drops the reaching term after the switch
        w = (st - x) / T
        # The barrier gain |x|/(ε − |x|), read off w (ε − |x| loses digits near ε; w does not).
        psd = abs(w)
        if not STATEFUL:  # noqa: SIM102 (a constant on its own: numba prunes the branch)
            if keep_reaching:
                psd -= abs(reaching_rho(x, g))
        B[PSD][i] = psd
        return w
    shifted = st
    if (mode & ADAPTIVE) != 0:
        b = T * B[DHAT][i]
        if (mode & SIGN_ROBUST) == 0:
            shifted = st - b  # D̂ without sgn (eq. 24 as printed)
        elif abs(st) <= b:
            if STATEFUL:
                z_next[i] = z_[i]
            return st / T  # x = 0: the set-valued sgn absorbs s̃ (the surface in one period)
        else:
            shifted = st - b if st > 0.0 else st + b
    if STATEFUL:
        x, z_next[i] = reaching_root(shifted, T, g, z_[i])
    else:
        x = reaching_root(shifted, T, g)
    return (st - x) / T


def _commit(P: Any, B: Any, mode: int, status: int, t: float) -> None:
    r"""Advance the law's state by the step :func:`_step` computed (a finite one) at time t.

    :math:`\hat D_a` += its pending increment (not where switched), z takes its next value,
    guard events are counted, and every coordinate with :math:`|s_i| \le \varepsilon_i` for
    the first time switches, at t (eq. 31: that sample's command was still phase 1, so the
    gain reported for it is its :math:`\hat D_a`; the barrier gain from the next sample on).
    Where the command is held at a limit (row ``HELD``, set by the controller's limits),
    neither :math:`\hat D_a` nor z integrates and the barrier does not switch (conditional
    integration: the command applied was not the law's). The robust command r joins the
    commands in flight (before the first arrives the drives apply the holding torque, whose r
    the first step wrote).
    """
    adaptive = (mode & ADAPTIVE) != 0
    barrier = (mode & BARRIER) != 0
    tde = (mode & TDE) != 0
    eso = (mode & ESO) != 0
    estimated = eso or (mode & LEVANT) != 0
    depth = _depth(B, mode)
    history = tde or eso or depth > 0
    applied_a = N_ROWS + depth
    held_ = B[HELD]
    eps_ = P[EPS]
    s_, psd_, pending_dhat = B[S], B[PSD], B[PENDING_DHAT]
    dhat_, used_, z_, z_next = B[DHAT], B[DHAT_USED], B[Z], B[Z_NEXT]
    switched_, time_, guards_ = B[SWITCHED], B[SWITCH_TIME], B[GUARDS]
    guard = (status & GUARD) != 0
    latch = (status & LATCH) != 0
    for i in range(len(s_)):
        held = held_[i] != 0.0
        if barrier and switched_[i] != 0.0:
            used_[i] = psd_[i]
            if guard and abs(s_[i]) >= eps_[i]:
                guards_[i] += 1.0
        else:
            if adaptive:
                if not held:
                    dhat_[i] += pending_dhat[i]
                used_[i] = dhat_[i]
            if latch and abs(s_[i]) <= eps_[i] and not held:
                switched_[i] = 1.0
                time_[i] = t
        if STATEFUL and not held:
            z_[i] = z_next[i]
        if tde or eso:
            B[DIST][i] = B[PENDING_DIST][i]
            B[S_PREV][i] = s_[i]
        if estimated:
            B[X_E][i], B[X_DE][i] = B[PENDING_X_E][i], B[PENDING_X_DE][i]
            B[X_D][i], B[X_DD][i] = B[PENDING_X_D][i], B[PENDING_X_DD][i]
        if history:
            primed = B[PRIMED][i] != 0.0
            r = B[PENDING_R][i]
            if primed:
                for j in range(depth):
                    B[R_PREV + j][i] = B[R_PREV + j + 1][i]
            else:  # before the first command arrives, the holding torque
                for j in range(depth):
                    B[R_PREV + j][i] = B[PENDING_HOLD][i]
            B[R_PREV + depth][i] = r
            if eso:  # the error accelerations, as the r
                for j in range(depth):
                    B[applied_a + j][i] = (
                        B[applied_a + j + 1][i] if primed else B[PENDING_HOLD_A][i]
                    )
                B[applied_a + depth][i] = B[PENDING_A][i]
        if history or estimated:
            B[PRIMED][i] = 1.0
        held_[i] = 0.0


# --- specialisation --------------------------------------------------------------------------


def _absent(a: Any, b: Any, c: Any) -> float:
    """What an absent kernel is bound to: NaN (unreachable: the controller refuses the law)."""
    return math.nan


def _absent_stateful(st: float, T: float, g: Any, z: float) -> tuple[float, float]:
    """An absent kernel of a term with state: NaN, NaN (unreachable, like :func:`_absent`)."""
    return math.nan, math.nan


def _absent_barrier_root(st: float, T: float, g: Any, eps: float) -> float:
    """An absent ``barrier_root`` (unreachable: the controller refuses the law)."""
    return math.nan


@dataclass(frozen=True, eq=False)
class Kernels:
    """The functions a law's step is specialised with (the pieces' kernels, or adapters).

    Attributes:
        rho: the reaching term's explicit kernel (``zero_rho`` for none).
        root: its implicit kernel, or None (no implicit step).
        barrier_root: its implicit kernel with the barrier added, or None.
        increment: the adaptation law's kernel (``_absent`` for none).
        stateful: whether ``rho`` and ``root`` take and return a state z.
        uncompiled: why the step cannot be compiled (a piece given by a method), or None.
        names: the pieces' class names, for the compiled step's name and messages.
    """

    rho: Callable[..., Any]
    root: Callable[..., Any] | None
    barrier_root: Callable[..., float] | None
    increment: Callable[..., float]
    stateful: bool = False
    uncompiled: str | None = None
    names: tuple[str, ...] = field(default=())

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("digest", None)  # made again from this process's code
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def bindings(self) -> dict[str, Any]:
        """The names of the source and what each is bound to."""
        absent_root = _absent_stateful if self.stateful else _absent
        return {
            "reaching_rho": self.rho,
            "reaching_root": self.root or absent_root,
            "reaching_barrier_root": self.barrier_root or _absent_barrier_root,
            "adaptation_increment": self.increment,
            "STATEFUL": self.stateful,
        }

    @functools.cached_property
    def digest(self) -> str:
        """A name for this specialisation: its kernels' code and the source's (16 hex digits).

        Computed once per law's kernels (0.26 ms on the panda's ``theorem2``, asked for by the
        backend's choice and again by the compiled step).
        """
        parts = [code_digest(f) for f in (_step, _implicit_w, _predicted, _estimate, _commit)]
        for name, value in sorted(self.bindings().items()):
            parts.append(f"{name}={code_digest(value) if callable(value) else value!r}")
        return hashlib.sha256("|".join(parts).encode()).hexdigest()[:16]


_SOURCE = (
    "_step", "_commit", "_implicit_w", "_predicted", "_estimate", "_depth", "_known_friction",
)  # fmt: skip


def _python(kernels: Kernels) -> tuple[Callable[..., int], Callable[..., None]]:
    """The step and commit of ``kernels`` as plain Python: copies in a namespace of their own."""
    namespace = {**globals(), **kernels.bindings()}
    for name in _SOURCE:
        source = globals()[name]
        namespace[name] = types.FunctionType(source.__code__, namespace, name)
    return namespace["_step"], namespace["_commit"]


_COMPILED: dict[str, tuple[Any, Any]] = {}


def _numba(kernels: Kernels) -> tuple[Any, Any]:
    """The step and commit of ``kernels`` compiled by numba (once per specialisation)."""
    key = kernels.digest
    if key in _COMPILED:
        return _COMPILED[key]
    import numba

    i64, f64, matrix = numba.int64, numba.float64, numba.float64[:, ::1]
    # The inputs are read, never written: typed read-only, they match writable and read-only
    # arrays alike (a read-only array did not match a writable type: numba's TypeError cost
    # about 250 µs a call before the copy).
    vector = numba.types.Array(numba.float64, 1, "A", readonly=True)
    bindings = kernels.bindings()
    # The explicit kernels are inlined: they are called per coordinate in the loop.
    inline = ("reaching_rho", "adaptation_increment")
    commit = njit_tree(
        _commit, numba.void(matrix, matrix, i64, i64, f64), bindings=bindings,
        name=f"_commit_{key}",
    )  # fmt: skip
    step = njit_tree(
        _step,
        i64(
            vector, vector, vector, vector, vector,  # x, dq, xd, dqd, ddqd (any layout)
            matrix, matrix, matrix, i64, f64,  # P, G, B, mode, dt
            i64, f64,  # held, held_t: the commit held back from the last step
        ),
        bindings={**bindings, "_commit": commit},
        name=f"_step_{key}",
        inline=inline,
    )  # fmt: skip
    _COMPILED[key] = step, commit
    return step, commit


def specialise(kernels: Kernels, backend: str) -> tuple[Callable[..., int], Callable[..., None]]:
    """The step and commit of a law, made of its kernels, ``"python"`` or ``"numba"``.

    Raises:
        Exception: whatever numba raises if it cannot compile (the controller says why).
    """
    return _numba(kernels) if backend == "numba" else _python(kernels)


def available() -> bool:
    """Whether numba is installed (the compiled step can be used)."""
    return importlib.util.find_spec("numba") is not None


def blank(size: int) -> np.ndarray:
    """A fresh B block for ``size`` coordinates: zeros, no switch time."""
    block = np.zeros((N_ROWS, size))
    block[SWITCH_TIME] = np.nan
    return block


class PythonStep:
    """A law's step run uncompiled: its specialised :func:`_step` on lists of floats.

    Args:
        spec: the law's :class:`~tsmc.control.laws.StepSpec` (with the controller's bits).
    """

    backend = "python"

    def __init__(self, spec: Any) -> None:
        self.spec = spec
        self.mode = spec.mode
        self.P = spec.parameters.tolist()
        self.G = spec.gains.tolist()
        self.B = spec.initial.tolist()
        self.stateful = (
            bool(spec.mode & (ADAPTIVE | BARRIER | TDE | ESO | LEVANT))
            or spec.kernels.stateful
            or len(spec.initial) > N_ROWS  # commands in flight (a delay)
        )
        self._specialise()

    def _specialise(self) -> None:
        from .limits import finish

        self._kernel, self._commit = _python(self.spec.kernels)
        self._finish = finish

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        # functions of this process's specialisation
        del state["_kernel"], state["_commit"], state["_finish"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._specialise()

    def run(self, x: Any, dq: Any, xd: Any, dqd: Any, ddqd: Any, dt: float) -> tuple[int, Any]:
        """The status bits and the commanded acceleration v (a new array)."""
        B = self.B
        try:
            status = self._kernel(
                x.tolist(), dq.tolist(), xd.tolist(), dqd.tolist(), ddqd.tolist(),
                self.P, self.G, B, self.mode, dt,
                -1, 0.0,  # committed at once (see CompiledStep)
            )  # fmt: skip
        except OverflowError:  # float ** float raises where numba returns inf
            return NON_FINITE, np.full(len(B[V]), np.inf)
        return status, np.array(B[V])

    def friction(self) -> np.ndarray:
        """The known friction torque of the last step (fully actuated)."""
        return np.array(self.B[FRICTION])

    def velocity(self) -> np.ndarray:
        """The output velocity the last step used (measured, or an estimator's)."""
        return np.array(self.B[VELOCITY])

    def finish(self, u: np.ndarray, L: Any, mode: int, dt: float) -> int:
        """:func:`tsmc.control.limits.finish` on ``u`` (in place) and this step's block."""
        values = u.tolist()
        held = self._finish(values, self.B, L, mode, dt)
        if held or mode & 1:  # (ADD_FRICTION)
            u[:] = values
        return held

    def applied(self, dv: np.ndarray) -> None:
        """The command was held: its robust part r is what Δv (applied − commanded) leaves."""
        r, a = self.B[PENDING_R], self.B[PENDING_A]
        for i, change in enumerate(dv.tolist()):
            r[i] -= change
            a[i] += change  # (the ESO's applied error acceleration)

    def hold_all(self) -> None:
        """Mark every output held at a limit (an underactuated map couples them all)."""
        self.B[HELD] = [1.0] * len(self.B[HELD])

    def commit(self, status: int, dt: float, t: float) -> None:
        """Advance the state by the last (finite) step, which started at time ``t``."""
        if self.stateful:
            self._commit(self.P, self.B, self.mode, status, t)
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
    """A law's step compiled by numba: its specialised :func:`_step` on numpy arrays.

    Each call across numba's boundary costs about 0.4 µs of dispatch, a third of the step, so
    the commit of an accepted step is held back and done by the compiled step of the next
    call, at its start; anything that reads the state (:meth:`row`) commits first. What is
    observed is the same as committing at once.

    Raises:
        Exception: whatever numba raises if it cannot compile (see :func:`specialise`).
    """

    backend = "numba"

    def __init__(self, spec: Any) -> None:
        super().__init__(spec)
        self.P = spec.parameters.copy()
        self.G = np.ascontiguousarray(spec.gains, dtype=np.float64)
        self.B = spec.initial.copy()
        self.held, self.held_t = -1, 0.0
        self._views()

    def _specialise(self) -> None:
        from .limits import compiled

        self._kernel, self._commit = _numba(self.spec.kernels)  # compiles, or raises
        self._finish = compiled()

    def _views(self) -> None:
        # The rows run() and friction() return, made once: a view costs ~0.1 µs a call.
        self._v, self._friction, self._velocity = self.B[V], self.B[FRICTION], self.B[VELOCITY]

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        # a pickled view would be a copy, not a view
        del state["_v"], state["_friction"], state["_velocity"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Unpickled in another process: the compiled functions are this module's, not the
        # object's; make sure they exist (numba's cache makes it quick).
        super().__setstate__(state)
        self._views()

    def run(self, x: Any, dq: Any, xd: Any, dqd: Any, ddqd: Any, dt: float) -> tuple[int, Any]:
        """The status bits and the commanded acceleration v (a view of the block)."""
        kernel = self._kernel
        B, held = self.B, self.held
        try:
            status = kernel(
                x, dq, xd, dqd, ddqd, self.P, self.G, B, self.mode, dt, held, self.held_t
            )
        except TypeError:
            # Read-only inputs do not match the compiled signature: copy them.
            x, dq, xd, dqd, ddqd = (np.array(a, dtype=np.float64) for a in (x, dq, xd, dqd, ddqd))
            status = kernel(
                x, dq, xd, dqd, ddqd, self.P, self.G, B, self.mode, dt, held, self.held_t
            )
        self.held = -1
        return status, self._v

    def friction(self) -> np.ndarray:
        """The known friction torque of the last step (a view of the block)."""
        return self._friction

    def velocity(self) -> np.ndarray:
        """The output velocity the last step used (a view of the block)."""
        return self._velocity

    def finish(self, u: np.ndarray, L: Any, mode: int, dt: float) -> int:
        """:func:`tsmc.control.limits.finish`, compiled, on ``u`` (in place) and the block."""
        return self._finish(u, self.B, L, mode, dt)

    def applied(self, dv: np.ndarray) -> None:
        """The command was held: its robust part r is what Δv (applied − commanded) leaves."""
        self.B[PENDING_R] -= dv
        self.B[PENDING_A] += dv  # (the ESO's applied error acceleration)

    def hold_all(self) -> None:
        """Mark every output held at a limit (an underactuated map couples them all)."""
        self.B[HELD] = 1.0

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


# --- adapters: pieces given by methods (any Python, uncompiled) -----------------------------


def _number(function: Callable[..., Any], arguments: str, value: Any) -> float:
    """``value``, which ``function`` returned, as a float, or an error naming ``law``."""
    try:
        return float(value)
    except (TypeError, ValueError):
        name = getattr(function, "__qualname__", repr(function))
        raise InvalidInputError(
            "law", f"{name}{arguments} must return one number, got {value!r}"
        ) from None


@dataclass(frozen=True)
class MethodValue:
    """``rho(s, g)`` of a term given by its method ``value(s, i)`` (g = (i,))."""

    term: Any

    def __call__(self, s: float, g: Any) -> float:
        value = self.term.value
        return _number(value, "(s, i)", value(s, int(g[0])))


@dataclass(frozen=True)
class MethodRoot:
    """``root(st, T, g)`` of a term given by its method ``implicit_root(st, T, D, i)``."""

    term: Any

    def __call__(self, st: float, T: float, g: Any) -> float:
        root = self.term.implicit_root
        return _number(root, "(s, T, D, i)", root(st, T, 0.0, int(g[0])))


@dataclass(frozen=True)
class MethodRate:
    """``increment(s, T, g)`` of an adaptation law given by its method ``rate(s, i)``."""

    law: Any

    def __call__(self, s: float, T: float, g: Any) -> float:
        rate = self.law.rate
        return T * _number(rate, "(s, i)", rate(s, int(g[0])))


def gain_block(reaching: np.ndarray, adaptation: np.ndarray) -> np.ndarray:
    """``G``: the reaching term's gains (n rows) over the adaptation law's (n rows), padded."""
    width = max(reaching.shape[1], adaptation.shape[1])
    block = np.zeros((reaching.shape[0] + adaptation.shape[0], width))
    block[: reaching.shape[0], : reaching.shape[1]] = reaching
    block[reaching.shape[0] :, : adaptation.shape[1]] = adaptation
    return block


def index_rows(size: int) -> np.ndarray:
    """The gains of a piece given by methods: its coordinate's index, one row each."""
    return np.arange(size, dtype=float).reshape(size, 1)


def uncompiled_reason(piece: Any, method: str, kernel: str) -> str:
    """Why a piece given by a method does not compile, and what would."""
    return (
        f"{type(piece).__name__} is given by its method {method}, which numba cannot "
        f"compile (it is a method of the object): give it a static kernel {kernel} in the "
        "compiled subset (see tsmc.control.pieces.reaching)"
    )
