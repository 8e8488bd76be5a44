r"""The compiled control step: a fully actuated law's element-wise work in one call.

On a 7-joint arm, one ``pin.rnea`` costs 1.5–3 µs, and every numpy call on a 7-vector costs
0.3–0.4 µs of overhead whatever its arithmetic. The numpy path of a step (:mod:`tsmc.laws`,
:mod:`tsmc.actuation`) makes about twenty such calls, so it costs 7–8 RNEAs. This module does
the same arithmetic in one loop over the joints, compiled by numba (the optional extra
``pin-tsmc[fast]``), so that a step costs one RNEA plus a few calls of overhead.

The numpy path stays the reference: the compiled step computes the same quantities in the
same order (tests compare the two, law by law, step by step), and it changes no state of its
own. :func:`_step` writes

* the error e, the sliding variable s (eq. 4), the commanded acceleration v (every law of
  :mod:`tsmc.laws`), the barrier gain where a coordinate has switched (eq. 33, guarded), and
  the known friction;
* the *pending* state increment of the step: :math:`dt\,\psi|s|^p` for :math:`\hat D`
  (eqs. 16, 23; zero where the barrier has switched), or :math:`dt\,k_2\operatorname{sgn}(s)`
  for the super-twisting integral;

and returns status bits: a non-finite s or v; a coordinate that reached
:math:`|s_i| \le \varepsilon_i` and must be latched (eq. 31); a switched coordinate outside
the barrier (a guard event). :class:`CompiledStep` then applies the pending increment only once
the torque is known to be finite, exactly as :meth:`tsmc.laws.SlidingModeLaw.commit` does.

It covers fully actuated robots (an underactuated step is dominated by ``computeMinverse``).
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np

from .exceptions import InvalidInputError
from .laws import ComputedTorqueLaw, SlidingModeLaw
from .reaching import PowerRate, Saturation, Sign, SuperTwisting

__all__ = ["BACKENDS", "CompiledStep", "available", "resolve_backend"]

BACKENDS = ("auto", "numpy", "numba")
"""``TSMCController(backend=...)``: ``"numba"`` (the compiled step), ``"numpy"`` (the
reference path), or ``"auto"``: numba if it is installed and the robot fully actuated."""

# The reaching term ρ(s) (or the whole law, for computed torque): the argument ``kind``.
NONE, POWER, SIGN, SATURATION, SUPER_TWISTING, COMPUTED_TORQUE = range(6)
# The argument ``flags``.
ADAPTIVE, BARRIER, SIGN_ROBUST, KEEP_REACHING, PRINTED_LAMBDA, VISCOUS, DRY, COULOMB_MEASURED = (
    1 << i for i in range(8)
)
# The returned status.
NON_FINITE, LATCH, GUARD = 1, 2, 4
# Rows of the parameter matrix P.
LAM, K, R, P_EXP, PSI, EPS, KNEE, FLOOR, DAMPING, COULOMB = range(10)
# Rows of the work matrix W.
V, E, PENDING, FRICTION = range(4)


def available() -> bool:
    """Whether numba is installed (the compiled step can be used)."""
    return importlib.util.find_spec("numba") is not None


def resolve_backend(backend: str, fully_actuated: bool) -> str:
    """``"numpy"`` or ``"numba"`` for a ``backend`` argument, or a clear error."""
    if backend not in BACKENDS:
        raise InvalidInputError("backend", f"expected one of {list(BACKENDS)}, got {backend!r}")
    if backend == "auto":
        return "numba" if fully_actuated and available() else "numpy"
    if backend == "numba":
        if not fully_actuated:
            raise InvalidInputError(
                "backend",
                "the compiled step covers fully actuated robots; use 'numpy' (or 'auto') with "
                "actuated/outputs",
            )
        if not available():
            raise InvalidInputError("backend", "'numba' needs numba: pip install 'pin-tsmc[fast]'")
    return backend


def _step(q, dq, qd, dqd, ddqd, P, W, s, psd, dhat, z, switched, kind, flags, dt):
    """One step's element-wise work (see the module docstring); returns the status bits."""
    adaptive = (flags & ADAPTIVE) != 0
    barrier = (flags & BARRIER) != 0
    sign_robust = (flags & SIGN_ROBUST) != 0
    keep_reaching = (flags & KEEP_REACHING) != 0
    printed = (flags & PRINTED_LAMBDA) != 0
    viscous = (flags & VISCOUS) != 0
    dry = (flags & DRY) != 0
    coulomb_measured = (flags & COULOMB_MEASURED) != 0
    status = 0
    for i in range(q.shape[0]):
        e = q[i] - qd[i]
        de = dq[i] - dqd[i]
        lam = P[LAM, i]
        si = lam * e + de
        W[E, i] = e
        s[i] = si
        a = abs(si)
        sg = 1.0 if si > 0.0 else (-1.0 if si < 0.0 else 0.0)
        if kind == COMPUTED_TORQUE:
            v = ddqd[i] - P[K, i] * si  # kd ė + kp e = kd s
        else:
            v = ddqd[i] - lam * (dq[i] if printed else de)
        on_barrier = barrier and switched[i]
        pending = 0.0
        if kind == POWER:
            if adaptive and sign_robust and not on_barrier:
                v -= (P[K, i] * a ** P[R, i] + dhat[i]) * sg  # theorem2's (k|s|^r + D̂) sgn(s)
            elif keep_reaching or not on_barrier:
                v -= P[K, i] * a ** P[R, i] * sg
        elif kind == SIGN:
            v -= P[K, i] * sg
        elif kind == SATURATION:
            x = si / P[R, i]
            x = 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)
            v -= P[K, i] * x
        elif kind == SUPER_TWISTING:
            v -= P[K, i] * math.sqrt(a) * sg - z[i]  # numpy's power(·, 0.5) is sqrt
            pending = sg * P[R, i] * dt
        if adaptive:
            if on_barrier:
                # Eq. 33 with the guard of tsmc.barrier: min(|s|, knee) / max(ε − ·, floor).
                c = a if a < P[KNEE, i] else P[KNEE, i]
                den = P[EPS, i] - c
                if den < P[FLOOR, i]:
                    den = P[FLOOR, i]
                gain = c / den
                psd[i] = gain
                v -= gain * sg
                if a >= P[EPS, i]:
                    status |= GUARD
            else:
                if not (kind == POWER and sign_robust):
                    v -= dhat[i] * sg if sign_robust else dhat[i]
                pending = P[PSI, i] * dt * a ** P[P_EXP, i]
                if barrier and a <= P[EPS, i]:
                    status |= LATCH
        W[V, i] = v
        W[PENDING, i] = pending
        if viscous or dry:
            f = 0.0
            if viscous:
                f = P[DAMPING, i] * dq[i]
            if dry:
                d = dq[i] if coulomb_measured else dqd[i]
                f += P[COULOMB, i] * (1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0))
            W[FRICTION, i] = f
        if not (math.isfinite(si) and math.isfinite(v)):
            status |= NON_FINITE
    return status


_compiled = None


def _kernel():
    """The numba-compiled :func:`_step`, compiled (or loaded from numba's cache) once."""
    global _compiled
    if _compiled is None:
        import numba

        vector, out = numba.float64[:], numba.float64[::1]
        signature = numba.int64(
            vector, vector, vector, vector, vector,  # q, dq, qd, dqd, ddqd (any layout)
            numba.float64[:, ::1], numba.float64[:, ::1],  # P, W
            out, out, out, out, numba.boolean[::1],  # s, psd, dhat, z, switched
            numba.int64, numba.int64, numba.float64,  # kind, flags, dt
        )  # fmt: skip
        _compiled = numba.njit(signature, cache=True, nogil=True)(_step)
    return _compiled


class CompiledStep:
    r"""The compiled step of one controller: its law's parameters, flags and buffers.

    The law object keeps its state (:math:`\hat D`, the barrier latch, the super-twisting
    integral) and its reporting; this object writes into the same arrays, so
    ``TSMCController.state`` and the numpy path see the same thing.

    Args:
        law: the controller's law (:class:`~tsmc.laws.SlidingModeLaw` or
            :class:`~tsmc.laws.ComputedTorqueLaw`).
        actuation: the controller's :class:`~tsmc.actuation.FullyActuated` map (its
            friction and its RNEA).
        coulomb_measured: the Coulomb compensation takes the sign of q̇ (else of q̇_d).
    """

    def __init__(self, law, actuation, coulomb_measured: bool) -> None:
        n = np.shape(law.s)[0]
        self.law = law
        self.kernel = _kernel()
        P = np.zeros((10, n))
        flags = 0
        if isinstance(law, ComputedTorqueLaw):
            kind = COMPUTED_TORQUE
            P[LAM], P[K] = law._lam, law.kd
        else:
            if not isinstance(law, SlidingModeLaw):
                raise TypeError(f"no compiled step for {type(law).__name__}")
            P[LAM] = law.lam
            reaching = law.reaching
            if reaching is None:
                kind = NONE
            elif isinstance(reaching, PowerRate):
                kind, P[K], P[R] = POWER, reaching.k, reaching.r
            elif isinstance(reaching, Sign):
                kind, P[K] = SIGN, reaching.K
            elif isinstance(reaching, Saturation):
                kind, P[K], P[R] = SATURATION, reaching.K, reaching.phi
            elif isinstance(reaching, SuperTwisting):
                kind, P[K], P[R] = SUPER_TWISTING, reaching.k1, reaching.k2
            else:
                raise TypeError(f"no compiled step for {type(reaching).__name__}")
            if law.adaptation is not None:
                flags |= ADAPTIVE
                P[P_EXP], P[PSI] = law.adaptation.exponent, law.adaptation.psi
            if law.barrier is not None:
                flags |= BARRIER
                P[EPS], P[KNEE], P[FLOOR] = law.barrier.eps, law.barrier._knee, law.barrier._floor
            flags |= SIGN_ROBUST if law.sign_robust else 0
            flags |= KEEP_REACHING if law.reaching_after_switch else 0
            flags |= PRINTED_LAMBDA if law.printed_lambda else 0
        if actuation.viscous:
            flags |= VISCOUS
            P[DAMPING] = actuation.damping
        if actuation.dry:
            flags |= DRY
            P[COULOMB] = actuation.coulomb
        flags |= COULOMB_MEASURED if coulomb_measured else 0
        self.P, self.kind, self.flags = P, kind, flags
        self.friction = bool(flags & (VISCOUS | DRY))
        self.W = np.zeros((4, n))
        self.v, self.e, self.pending, self.friction_torque = self.W
        self.adaptation = getattr(law, "adaptation", None)
        self.barrier = getattr(law, "barrier", None)
        self.super_twisting = law.reaching if kind == SUPER_TWISTING else None
        unused = np.zeros(n)
        self._psd = law._psd if self.barrier is not None else unused
        self._dhat = self.adaptation.value if self.adaptation is not None else unused
        self._z = self.super_twisting.z if self.super_twisting is not None else unused
        self._switched = self.barrier.switched if self.barrier is not None else np.zeros(n, bool)
        self._adaptive_only = self.adaptation is not None and self.barrier is None
        self.rnea = actuation.rnea

    def step(self, q, dq, x, xd, dqd, ddqd, dt: float, t: float) -> np.ndarray | None:
        """One whole step: the torques, or None (and no state change) if any is not finite.

        The error is ``x − xd``: ``q − qd`` on a vector space, else ``pin.difference``'s e
        and zero. The kernel checks s and v; the torque u here (a finite u whose dot
        product overflows is huge, not infinite). The state is advanced only for a finite
        step.
        """
        try:
            status = self.kernel(
                x, dq, xd, dqd, ddqd, self.P, self.W, self.law.s, self._psd, self._dhat,
                self._z, self._switched, self.kind, self.flags, dt,
            )  # fmt: skip
        except TypeError:
            # Read-only inputs do not match the compiled signature: copy them.
            status = self.kernel(
                *(np.array(a, dtype=np.float64) for a in (x, dq, xd, dqd, ddqd)), self.P,
                self.W, self.law.s, self._psd, self._dhat, self._z, self._switched, self.kind,
                self.flags, dt,
            )  # fmt: skip
        u = self.rnea(q, dq, self.v)
        if self.friction:
            u += self.friction_torque
        if (status & NON_FINITE or not math.isfinite(u.dot(u))) and (
            status & NON_FINITE or not np.isfinite(u).all()
        ):
            return None
        if self._adaptive_only:
            self._dhat += self.pending
        else:
            self._commit(status, t)
        return u

    def _commit(self, status: int, t: float) -> None:
        """Apply the pending increment and the barrier's latch: the law's ``commit``."""
        barrier = self.barrier
        if self.adaptation is not None and not (barrier is not None and barrier.all_switched):
            self.adaptation.add(self.pending)
        elif self.super_twisting is not None:
            self.super_twisting.z -= self.pending
        if barrier is not None:
            self.law.commit_barrier(t, guard=bool(status & GUARD), latch=bool(status & LATCH))
