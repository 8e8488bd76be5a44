r"""The compiled control step: a fully actuated law's element-wise work in one call.

On a 7-joint arm, one ``pin.rnea`` costs 1.5–3 µs, and every numpy call on a 7-vector costs
0.3–0.4 µs of overhead whatever its arithmetic. The numpy path of a step (:mod:`tsmc.laws`,
:mod:`tsmc.actuation`) makes about twenty such calls, so it costs 7–8 RNEAs. This module does
the same arithmetic in one loop over the joints, compiled by numba (the optional extra
``pin-tsmc[fast]``), so that a step costs one RNEA plus a few calls of overhead.

The numpy path stays the reference: the compiled step computes the same quantities in the
same order (tests compare the two, law by law, step by step; they differ at most where numpy's
vectorised ``power`` and libm's ``pow`` round differently), and it changes no state of its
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

from .adaptation import AdaptiveGain
from .barrier import PSDBarrier
from .exceptions import InvalidInputError, TsmcWarning, warn
from .laws import ComputedTorqueLaw, SlidingModeLaw
from .reaching import PowerRate, Saturation, Sign, SuperTwisting

__all__ = ["BACKENDS", "CompiledStep", "available", "resolve_backend", "supports"]

BACKENDS = ("auto", "numpy", "numba")
"""``TSMCController(backend=...)``: ``"numba"`` (the compiled step), ``"numpy"`` (the
reference path), or ``"auto"``: numba if it is installed, the robot fully actuated and the law
one the kernel knows (:func:`supports`)."""

# The argument ``mode``: the reaching term ρ(s) (or the whole law, for computed torque) in its
# low three bits, then one bit per option.
NONE, POWER, SIGN, SATURATION, SUPER_TWISTING, COMPUTED_TORQUE = range(6)
KIND = 7
ADAPTIVE, BARRIER, SIGN_ROBUST, KEEP_REACHING, PRINTED_LAMBDA, VISCOUS, DRY, COULOMB_MEASURED = (
    1 << i for i in range(3, 11)
)
# The returned status.
NON_FINITE, LATCH, GUARD = 1, 2, 4
# Rows of the parameter matrix P (read only).
LAM, K, R, P_EXP, PSI, EPS, KNEE, FLOOR, DAMPING, COULOMB = range(10)
# Rows of the block B: what the kernel writes (v, e, the pending increment, the friction
# torque, s, the barrier gain) and the law's state it reads (D̂, the super-twisting z).
V, E, PENDING, FRICTION, S, PSD, DHAT, Z = range(8)


_REACHING = (PowerRate, Sign, Saturation, SuperTwisting)


def available() -> bool:
    """Whether numba is installed (the compiled step can be used)."""
    return importlib.util.find_spec("numba") is not None


def supports(law) -> bool:
    """Whether the compiled step knows ``law``'s pieces (a law built of new ones runs on numpy)."""
    if type(law) is ComputedTorqueLaw:
        return True
    return (
        type(law) is SlidingModeLaw
        and (law.reaching is None or type(law.reaching) in _REACHING)
        and (law.adaptation is None or type(law.adaptation) is AdaptiveGain)
        and (law.barrier is None or type(law.barrier) is PSDBarrier)
    )


def resolve_backend(backend: str, fully_actuated: bool, law) -> str:
    """``"numpy"`` or ``"numba"`` for a ``backend`` argument, or a clear error.

    ``"auto"`` is numba where it can be used: numba installed, a fully actuated robot, a law
    the kernel knows; it falls back to numpy, with a warning, if numba is installed but cannot
    compile the step (an incompatible numba release).
    """
    if backend not in BACKENDS:
        raise InvalidInputError("backend", f"expected one of {list(BACKENDS)}, got {backend!r}")
    if backend == "auto":
        if not (fully_actuated and supports(law) and available()):
            return "numpy"
        try:
            _kernel()
        except Exception as exc:  # whatever numba raises, numpy still works
            warn(f"numba cannot compile tsmc's step, using numpy instead: {exc}", TsmcWarning)
            return "numpy"
        return "numba"
    if backend == "numba":
        if not fully_actuated:
            raise InvalidInputError(
                "backend",
                "the compiled step covers fully actuated robots; use 'numpy' (or 'auto') with "
                "actuated/outputs",
            )
        if not supports(law):
            raise InvalidInputError(
                "backend", "the compiled step does not know this law's pieces; use 'numpy'"
            )
        if not available():
            raise InvalidInputError("backend", "'numba' needs numba: pip install 'pin-tsmc[fast]'")
        try:
            _kernel()
        except Exception as exc:
            raise InvalidInputError("backend", f"numba cannot compile tsmc's step: {exc}") from exc
    return backend


def _step(x, dq, xd, dqd, ddqd, P, B, switched, mode, dt):
    """One step's element-wise work (see the module docstring); returns the status bits.

    The error is ``x − xd``; ``dq``, ``dqd``, ``ddqd`` are the velocities and the reference
    acceleration; ``P`` and ``B`` are laid out as the row constants above say.
    """
    kind = mode & KIND
    adaptive = (mode & ADAPTIVE) != 0
    barrier = (mode & BARRIER) != 0
    sign_robust = (mode & SIGN_ROBUST) != 0
    keep_reaching = (mode & KEEP_REACHING) != 0
    printed = (mode & PRINTED_LAMBDA) != 0
    viscous = (mode & VISCOUS) != 0
    dry = (mode & DRY) != 0
    coulomb_measured = (mode & COULOMB_MEASURED) != 0
    status = 0
    # As the numpy path: (k|s|^r + D̂) sgn(s) in one product only while no joint has switched.
    fused = adaptive and sign_robust
    if barrier:
        for i in range(x.shape[0]):
            if switched[i]:
                fused = False
                break
    for i in range(x.shape[0]):
        e = x[i] - xd[i]
        de = dq[i] - dqd[i]
        lam = P[LAM, i]
        si = lam * e + de
        B[E, i] = e
        B[S, i] = si
        a = abs(si)
        sg = 1.0 if si > 0.0 else (-1.0 if si < 0.0 else si * 0.0)  # np.sign: 0, or NaN
        if kind == COMPUTED_TORQUE:
            v = ddqd[i] - P[K, i] * si  # kd ė + kp e = kd s
        else:
            v = ddqd[i] - lam * (dq[i] if printed else de)
        on_barrier = barrier and switched[i]
        pending = 0.0
        if kind == POWER:
            if fused:
                v -= (P[K, i] * a ** P[R, i] + B[DHAT, i]) * sg  # theorem2's (k|s|^r + D̂) sgn(s)
            elif keep_reaching or not on_barrier:
                v -= P[K, i] * a ** P[R, i] * sg
        elif kind == SIGN:
            v -= P[K, i] * sg
        elif kind == SATURATION:
            y = si / P[R, i]
            y = 1.0 if y > 1.0 else (-1.0 if y < -1.0 else y)
            v -= P[K, i] * y
        elif kind == SUPER_TWISTING:
            v -= P[K, i] * math.sqrt(a) * sg - B[Z, i]  # numpy's power(·, 0.5) is sqrt
            pending = sg * P[R, i] * dt
        if adaptive:
            if on_barrier:
                # Eq. 33 with the guard of tsmc.barrier: min(|s|, knee) / max(ε − ·, floor).
                c = a if a < P[KNEE, i] else P[KNEE, i]
                den = P[EPS, i] - c
                if den < P[FLOOR, i]:
                    den = P[FLOOR, i]
                gain = c / den
                B[PSD, i] = gain
                v -= gain * sg
                if a >= P[EPS, i]:
                    status |= GUARD
            else:
                if not (kind == POWER and fused):
                    v -= B[DHAT, i] * sg if sign_robust else B[DHAT, i]
                pending = P[PSI, i] * dt * a ** P[P_EXP, i]
                if barrier and a <= P[EPS, i]:
                    status |= LATCH
        B[V, i] = v
        B[PENDING, i] = pending
        if viscous or dry:
            f = 0.0
            if viscous:
                f = P[DAMPING, i] * dq[i]
            if dry:
                d = dq[i] if coulomb_measured else dqd[i]
                f += P[COULOMB, i] * (1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0))
            B[FRICTION, i] = f
        if not (math.isfinite(si) and math.isfinite(v)):
            status |= NON_FINITE
    return status


_compiled = None
_failure: Exception | None = None


def _kernel():
    """The numba-compiled :func:`_step`, compiled (or loaded from numba's cache) once.

    A failure is remembered and raised again (compiling takes about a second).
    """
    global _compiled, _failure
    if _failure is not None:
        raise _failure
    if _compiled is None:
        try:
            _compiled = _compile()
        except Exception as exc:
            _failure = exc
            raise
    return _compiled


def _compile():
    """Compile :func:`_step` for its one signature (numba's on-disk cache makes it fast)."""
    import numba

    vector, matrix = numba.float64[:], numba.float64[:, ::1]
    signature = numba.int64(
        vector, vector, vector, vector, vector,  # x, dq, xd, dqd, ddqd (any layout)
        matrix, matrix, numba.boolean[::1],  # P, B, switched
        numba.int64, numba.float64,  # mode, dt
    )  # fmt: skip
    return numba.njit(signature, cache=True, nogil=True)(_step)


class CompiledStep:
    r"""The compiled step of one controller: its law's parameters, mode and one block of buffers.

    The law object keeps its state (:math:`\hat D`, the barrier latch, the super-twisting
    integral) and its reporting, but its vectors s, :math:`\hat D_{psd}`, :math:`\hat D` and z
    become rows of one block ``B`` (their values kept), so that one argument passes them all
    and ``TSMCController.state`` and the numpy path see what the kernel wrote.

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
        B = np.zeros((8, n))
        mode = 0
        self.adaptation = self.barrier = self.super_twisting = None
        if isinstance(law, ComputedTorqueLaw):
            mode = COMPUTED_TORQUE
            P[LAM], P[K] = law._lam, law.kd
        elif isinstance(law, SlidingModeLaw):
            P[LAM] = law.lam
            reaching = law.reaching
            if reaching is None:
                mode = NONE
            elif isinstance(reaching, PowerRate):
                mode, P[K], P[R] = POWER, reaching.k, reaching.r
            elif isinstance(reaching, Sign):
                mode, P[K] = SIGN, reaching.K
            elif isinstance(reaching, Saturation):
                mode, P[K], P[R] = SATURATION, reaching.K, reaching.phi
            elif isinstance(reaching, SuperTwisting):
                mode, P[K], P[R] = SUPER_TWISTING, reaching.k1, reaching.k2
                self.super_twisting = reaching
            else:
                raise TypeError(f"no compiled step for {type(reaching).__name__}")
            if law.adaptation is not None:
                self.adaptation = law.adaptation
                mode |= ADAPTIVE
                P[P_EXP], P[PSI] = law.adaptation.exponent, law.adaptation.psi
            if law.barrier is not None:
                self.barrier = law.barrier
                mode |= BARRIER
                P[EPS], P[KNEE], P[FLOOR] = law.barrier.eps, law.barrier._knee, law.barrier._floor
            mode |= SIGN_ROBUST if law.sign_robust else 0
            mode |= KEEP_REACHING if law.reaching_after_switch else 0
            mode |= PRINTED_LAMBDA if law.printed_lambda else 0
        else:
            raise TypeError(f"no compiled step for {type(law).__name__}")
        if actuation.viscous:
            mode |= VISCOUS
            P[DAMPING] = actuation.damping
        if actuation.dry:
            mode |= DRY
            P[COULOMB] = actuation.coulomb
        mode |= COULOMB_MEASURED if coulomb_measured else 0
        self.P, self.mode = P, mode
        self.friction = bool(mode & (VISCOUS | DRY))
        self.B = B
        self.v, self.e = B[V], B[E]
        self._bind()
        self.rnea = actuation.rnea

    def _bind(self) -> None:
        """Make the law's vectors and this object's buffers rows of ``B``, values kept."""
        B, law = self.B, self.law
        B[V], B[E], B[S] = self.v, self.e, law.s
        self.v, self.e, self.pending, self.friction_torque = B[V], B[E], B[PENDING], B[FRICTION]
        law.s = B[S]
        if isinstance(law, SlidingModeLaw):
            B[PSD] = law._psd
            law._psd = B[PSD]
        if self.adaptation is not None:
            B[DHAT] = self.adaptation.value
            self.adaptation.value = B[DHAT]
        if self.super_twisting is not None:
            B[Z] = self.super_twisting.z
            self.super_twisting.z = B[Z]
        self._dhat, self._z = B[DHAT], B[Z]
        n = B.shape[1]
        self._switched = np.zeros(n, bool) if self.barrier is None else self.barrier.switched

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["kernel"]  # compiled code: found again on the other side
        return state

    def __setstate__(self, state: dict) -> None:
        # A copy (pickle, deepcopy) gives every array its own memory: bind the rows again.
        self.__dict__.update(state)
        self.kernel = _kernel()
        self._bind()

    def step(self, q, dq, x, xd, dqd, ddqd, dt: float, t: float) -> np.ndarray | None:
        """One whole step: the torques, or None (and no state change) if any is not finite.

        The error is ``x − xd``: ``q − qd`` on a vector space, else ``pin.difference``'s e
        and zero. The kernel checks s and v; the torque u here (a finite u whose dot
        product overflows is huge, not infinite). The state is advanced only for a finite
        step.
        """
        try:
            status = self.kernel(
                x, dq, xd, dqd, ddqd, self.P, self.B, self._switched, self.mode, dt
            )
        except TypeError:
            # Read-only inputs do not match the compiled signature: copy them.
            x, dq, xd, dqd, ddqd = (np.array(a, dtype=np.float64) for a in (x, dq, xd, dqd, ddqd))
            status = self.kernel(
                x, dq, xd, dqd, ddqd, self.P, self.B, self._switched, self.mode, dt
            )
        u = self.rnea(q, dq, self.v)
        if self.friction:
            u += self.friction_torque
        if (status & NON_FINITE or not math.isfinite(u.dot(u))) and (
            status & NON_FINITE or not np.isfinite(u).all()
        ):
            return None
        # The law's commit, from the kernel's pending increment and status bits.
        barrier = self.barrier
        if barrier is None or not (barrier.any_switched or status):
            if self.adaptation is not None:
                self._dhat += self.pending  # D̂ += dt ψ|s|^p
            elif self.super_twisting is not None:
                self._z -= self.pending  # z −= dt k₂ sgn(s)
            return u
        if not barrier.all_switched:
            self._dhat += self.pending  # zero where switched
        self.law.commit_barrier(t, guard=bool(status & GUARD), latch=bool(status & LATCH))
        return u
