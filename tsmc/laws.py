r"""The named control laws: a surface, a reaching term, an adaptive gain and a barrier, composed.

Every law returns a commanded acceleration of the output coordinates,

.. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D \operatorname{sgn}(s),

which :mod:`tsmc.actuation` turns into torques (Remark 2 of the paper, for n joints). The laws
of the paper (equation numbers of Mobayen, Alattas, Assawinchaichote 2021):

* ``continuous`` — eq. (7): :math:`\rho = k\,\mathrm{sig}(s)^r`, no adaptive term;
* ``theorem1`` — eqs. (16)-(17): :math:`\dot{\hat D} = \psi|s|`, no reaching term;
* ``theorem2`` — eqs. (23)-(24) as the proof needs them: :math:`\rho = k\,\mathrm{sig}(s)^r`,
  :math:`\dot{\hat D} = \psi|s|^{m/n-1}`, robust term :math:`\hat D \operatorname{sgn}(s)`;
* ``theorem2_printed`` — eq. (24) exactly as printed: robust term :math:`\hat D` (no sgn);
* ``barrier`` — Remark 3, eqs. (31)-(34): ``theorem2`` until :math:`|s_i| \le \varepsilon_i`,
  then eq. (34): only :math:`\hat D_{psd} \operatorname{sgn}(s)`;
* ``barrier_tsmc`` — the other reading of eq. (31): eq. (24) with
  :math:`\hat D = \hat D_{psd}` (the reaching term kept);

and the classical baselines ``computed_torque`` (PD on e, ė), ``smc``
(:math:`K \operatorname{sgn} s`), ``boundary_layer`` (:math:`K \operatorname{sat}(s/\phi)`) and
``super_twisting``. Here :math:`k = \mu n / (\eta m)`, :math:`r = b + 1 - m/n`.

Each law's gains are a frozen dataclass whose fields are the paper's symbols; scalars broadcast
to every output coordinate, sequences give one value per coordinate. A new law is a gains
class, a builder, and one entry in :data:`REGISTRY`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from .adaptation import AdaptiveGain
from .barrier import PSDBarrier
from .exceptions import InvalidGainError, TsmcWarning, UnknownLawError, warn
from .reaching import PowerRate, Saturation, Sign, SuperTwisting
from .surface import LinearSurface

__all__ = [
    "BASELINES",
    "LAWS",
    "PAPER_LAWS",
    "REGISTRY",
    "BarrierGains",
    "BoundaryLayerGains",
    "ComputedTorqueGains",
    "ComputedTorqueLaw",
    "ContinuousGains",
    "LawSpec",
    "SignGains",
    "SlidingModeLaw",
    "SuperTwistingGains",
    "Theorem1Gains",
    "Theorem2Gains",
    "make_gains",
]

Gain = float | Sequence[float] | np.ndarray
"""A gain: one number for every coordinate, or one per coordinate."""


def _positive(name: str, value, n: int | None = None) -> np.ndarray:
    array = _real(name, value)
    if not np.all(array > 0):
        raise InvalidGainError(name, f"must be > 0, got {_show(value)}")
    return _sized(name, array, n)


def _non_negative(name: str, value, n: int | None = None) -> np.ndarray:
    array = _real(name, value)
    if not np.all(array >= 0):
        raise InvalidGainError(name, f"must be >= 0, got {_show(value)}")
    return _sized(name, array, n)


def _odd(name: str, value, n: int | None = None) -> np.ndarray:
    array = _real(name, value)
    if not np.all((array == np.round(array)) & (array > 0) & (np.mod(array, 2) == 1)):
        raise InvalidGainError(name, f"must be a positive odd integer, got {_show(value)}")
    return _sized(name, array, n)


def _real(name: str, value) -> np.ndarray:
    if isinstance(value, bool | np.bool_):
        raise InvalidGainError(name, f"must be a number, got {value!r}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # e.g. a ragged sequence
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":  # refuses bools, strings, objects and complex numbers
        raise InvalidGainError(name, f"must be a number or a sequence of numbers, got {value!r}")
    array = raw.astype(float)
    if array.ndim > 1:
        raise InvalidGainError(name, f"must be a scalar or a 1-D sequence, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidGainError(name, f"must be finite, got {_show(value)}")
    return array


def _sized(name: str, array: np.ndarray, n: int | None) -> np.ndarray:
    if n is None:
        return array
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.shape != (n,):
        raise InvalidGainError(
            name, f"has {array.shape[0]} values, expected 1 or {n} (one per output coordinate)"
        )
    return array.copy()


def _show(value) -> str:
    """A gain for a message: plain numbers, never numpy reprs."""
    try:
        return repr(np.asarray(value).tolist())
    except (TypeError, ValueError):
        return repr(value)


@dataclass(frozen=True)
class _Gains:
    """Common behaviour: validation at construction, broadcasting with :meth:`arrays`."""

    _checks: ClassVar[dict[str, Callable]] = {}

    def __post_init__(self) -> None:
        for f in fields(self):
            check = self._checks.get(f.name)
            if check is not None:
                check(f.name, getattr(self, f.name))

    def arrays(self, n: int) -> dict[str, np.ndarray]:
        """Every gain as an array of length ``n`` (scalars broadcast), validated again."""
        return {
            f.name: self._checks.get(f.name, _real)(f.name, getattr(self, f.name), n)
            for f in fields(self)
        }


@dataclass(frozen=True)
class SurfaceGains(_Gains):
    """Gains of the sliding surface.

    Attributes:
        lam: λ of eq. (4), the bandwidth of the sliding motion, > 0 [1/s].
    """

    lam: Gain = 8.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": _positive}


@dataclass(frozen=True)
class ContinuousGains(SurfaceGains):
    r"""Gains of the continuous terminal law, eq. (7). Defaults: the paper's Example 1.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        mu: μ of eq. (10), the decay rate of :math:`V = \eta|s|^{m/n}`, > 0.
        eta: η of eq. (8), the weight of the Lyapunov function, > 0.
        m: m of eq. (7), positive odd integer, m > n.
        n: n of eq. (7), positive odd integer.
        b: b of eq. (10), positive odd integer; finite-time reaching needs b < m/n.
    """

    mu: Gain = 0.4
    eta: Gain = 0.005
    m: Gain = 5
    n: Gain = 3
    b: Gain = 1

    _checks: ClassVar[dict[str, Callable]] = {
        "lam": _positive,
        "mu": _positive,
        "eta": _positive,
        "m": _odd,
        "n": _odd,
        "b": _odd,
    }

    def __post_init__(self) -> None:
        super().__post_init__()
        m, n, b = (np.asarray(x, dtype=float) for x in (self.m, self.n, self.b))
        try:
            np.broadcast_shapes(m.shape, n.shape, b.shape)
        except ValueError:
            raise InvalidGainError(
                "m",
                f"m, n and b must be scalars or have the same length, got m = {_show(self.m)}, "
                f"n = {_show(self.n)}, b = {_show(self.b)}",
            ) from None
        if not np.all(m > n):
            raise InvalidGainError(
                "m", f"must be > n, got m = {_show(self.m)}, n = {_show(self.n)}"
            )
        r = b + 1 - m / n
        if not np.all(r > 0):
            raise InvalidGainError(
                "b",
                f"b + 1 - m/n must be > 0 (else the reaching term |s|^(b+1-m/n) is singular "
                f"at s = 0), got {_show(r)} with m = {_show(self.m)}, n = {_show(self.n)}, "
                f"b = {_show(self.b)}",
            )
        if not np.all(r < 1):
            warn(
                f"b = {_show(self.b)} >= m/n = {_show(m / n)}: the reaching exponent "
                f"b + 1 - m/n = {_show(r)} is >= 1, so reaching is asymptotic, not finite-time",
                TsmcWarning,
            )

    @property
    def k(self) -> np.ndarray:
        r""":math:`k = \mu n / (\eta m)`, the gain of the reaching term of eq. (7)."""
        return (
            np.asarray(self.mu) * np.asarray(self.n) / (np.asarray(self.eta) * np.asarray(self.m))
        )

    @property
    def r(self) -> np.ndarray:
        """:math:`r = b + 1 - m/n`, the exponent of the reaching term of eq. (7)."""
        return np.asarray(self.b) + 1 - np.asarray(self.m) / np.asarray(self.n)


@dataclass(frozen=True)
class Theorem1Gains(SurfaceGains):
    r"""Gains of Theorem 1, eqs. (16)-(17).

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        psi: ψ of eq. (16), the adaptation rate of :math:`\dot{\hat D} = \psi|s|`, > 0 [1/s].
        dhat0: :math:`\hat D(0)`, the initial estimate of the disturbance bound, >= 0 [rad/s²].
    """

    psi: Gain = 3.0
    dhat0: Gain = 0.0

    _checks: ClassVar[dict[str, Callable]] = {
        "lam": _positive,
        "psi": _positive,
        "dhat0": _non_negative,
    }


@dataclass(frozen=True)
class Theorem2Gains(ContinuousGains):
    r"""Gains of Theorem 2, eqs. (23)-(24). Defaults: the paper's Example 1 (ψ: ours).

    Attributes:
        lam, mu, eta, m, n, b: as in :class:`ContinuousGains`.
        psi: ψ of eq. (23), the rate of :math:`\dot{\hat D} = \psi|s|^{m/n-1}`, > 0.
        dhat0: :math:`\hat D(0)`, >= 0 [rad/s²].
    """

    psi: Gain = 0.3
    dhat0: Gain = 0.0

    _checks: ClassVar[dict[str, Callable]] = {
        **ContinuousGains._checks,
        "psi": _positive,
        "dhat0": _non_negative,
    }


def _fraction(name: str, value, n: int | None = None):
    array = _real(name, value)
    if array.ndim != 0 or not 0 < float(array) < 1:
        raise InvalidGainError(name, f"must be a number in (0, 1), got {_show(value)}")
    return float(array)


@dataclass(frozen=True)
class BarrierGains(Theorem2Gains):
    r"""Gains of the barrier laws, Remark 3, eqs. (31)-(34).

    Attributes:
        lam, mu, eta, m, n, b, psi, dhat0: as in :class:`Theorem2Gains` (phase 1).
        eps: ε of eq. (33), the region :math:`|s| < \varepsilon` the barrier keeps, > 0
            [rad/s]. The tracking error then stays below about ε/λ.
        delta: δ of tsmc's sampled-data guard (see :mod:`tsmc.barrier`), in (0, 1): the
            barrier gain is capped at (1 - δ)/δ [rad/s²].
    """

    eps: Gain = 0.2
    delta: float = 1e-3

    _checks: ClassVar[dict[str, Callable]] = {
        **Theorem2Gains._checks,
        "eps": _positive,
        "delta": _fraction,
    }

    def __post_init__(self) -> None:
        super().__post_init__()
        if not np.all(np.asarray(self.eps, dtype=float) * self.delta > 0):
            raise InvalidGainError(
                "eps",
                f"eps * delta underflows to 0 (eps = {_show(self.eps)}, delta = "
                f"{self.delta}): the barrier's guard needs a representable δε",
            )


@dataclass(frozen=True)
class ComputedTorqueGains(_Gains):
    r"""Gains of the computed-torque baseline :math:`v = \ddot q_d - k_d \dot e - k_p e`.

    Attributes:
        kp: proportional gain, > 0 [1/s²] (:math:`\omega_n^2`).
        kd: derivative gain, > 0 [1/s] (:math:`2\zeta\omega_n`).
    """

    kp: Gain = 64.0
    kd: Gain = 16.0

    _checks: ClassVar[dict[str, Callable]] = {"kp": _positive, "kd": _positive}


@dataclass(frozen=True)
class SignGains(SurfaceGains):
    r"""Gains of classical sliding mode, :math:`v = \ddot q_d - \lambda\dot e - K\,\mathrm{sgn}(s)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: switching gain, larger than the disturbance bound, > 0 [rad/s²].
    """

    K: Gain = 30.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": _positive, "K": _positive}


@dataclass(frozen=True)
class BoundaryLayerGains(SignGains):
    r"""Gains of boundary-layer sliding mode, :math:`K \operatorname{sat}(s/\phi)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: gain outside the layer, > 0 [rad/s²].
        phi: layer half-width φ, > 0 [rad/s].
    """

    phi: Gain = 0.05

    _checks: ClassVar[dict[str, Callable]] = {**SignGains._checks, "phi": _positive}


@dataclass(frozen=True)
class SuperTwistingGains(SurfaceGains):
    r"""Gains of the super-twisting baseline (see :class:`tsmc.reaching.SuperTwisting`).

    Defaults follow :math:`k_1 = 1.5\sqrt{L}`, :math:`k_2 = 1.1 L` for L = 100 rad/s³.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        k1: gain of :math:`|s|^{1/2}\operatorname{sgn}(s)`, > 0.
        k2: gain of the integral of :math:`\operatorname{sgn}(s)`, > 0 [rad/s³].
    """

    k1: Gain = 15.0
    k2: Gain = 110.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": _positive, "k1": _positive, "k2": _positive}


class SlidingModeLaw:
    r"""A sliding-mode law: surface, optional reaching term, optional adaptive gain and barrier.

    .. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D\, \sigma(s)

    with :math:`\sigma(s) = \operatorname{sgn}(s)` (or 1 for the printed eq. 24) and
    :math:`\hat D` the adaptive estimate, replaced per coordinate by the PSD barrier gain once
    that coordinate has switched (Remark 3).

    A step is two calls: :meth:`command` computes v from the state of the law and changes
    nothing but scratch buffers; :meth:`commit` then advances the state (adaptation, the
    super-twisting integral, the barrier latch). The controller commits only once the torque
    is known to be finite, so a NaN input never corrupts :math:`\hat D`.

    The hot path is written for small vectors, where each numpy call costs far more than its
    arithmetic: the terminal term's :math:`|s|^r` and the adaptation's :math:`|s|^p` come
    from one ``np.power`` call on a (2, n) buffer, and
    :math:`k\,\mathrm{sig}(s)^r + \hat D\operatorname{sgn}(s)` is computed as
    :math:`(k|s|^r + \hat D)\operatorname{sgn}(s)`.

    Args:
        surface: the sliding surface (eq. 4).
        reaching: ρ(s), or None.
        adaptation: the adaptive :math:`\hat D`, or None.
        barrier: the Remark 3 switch, or None.
        sign_robust: multiply :math:`\hat D` by sgn(s) (True) or not (the printed eq. 24).
        reaching_after_switch: keep ρ(s) on coordinates that have switched to the barrier
            (``barrier_tsmc``) or drop it (``barrier``, eq. 34).
        printed_lambda: use :math:`\lambda \dot q` as printed instead of :math:`\lambda \dot e`.
    """

    def __init__(
        self,
        surface: LinearSurface,
        reaching=None,
        adaptation: AdaptiveGain | None = None,
        barrier: PSDBarrier | None = None,
        *,
        sign_robust: bool = True,
        reaching_after_switch: bool = True,
        printed_lambda: bool = False,
    ) -> None:
        self.surface = surface
        self.reaching = reaching
        self.adaptation = adaptation
        self.barrier = barrier
        self.sign_robust = sign_robust
        self.reaching_after_switch = reaching_after_switch
        self.printed_lambda = printed_lambda
        self.lam = surface.lam
        size = np.shape(surface.lam)
        self.s = np.zeros(size)
        self._term = np.zeros(size)
        self._gain = np.zeros(size)
        self._psd = np.zeros(size)
        self._psd_used = np.zeros(size)  # the barrier gain of the last committed step
        self._sign = np.zeros(size)
        # One np.power call for |s|^r (terminal term) and |s|^p (adaptation).
        self._power_rate = isinstance(reaching, PowerRate)
        exponents = []
        if self._power_rate:
            exponents.append(reaching.r)
        if adaptation is not None:
            exponents.append(adaptation.exponent)
        self._exponents = np.array(exponents, dtype=float).reshape(len(exponents), *size)
        self._powers = np.zeros_like(self._exponents)
        self._view_powers()
        self._dt = None
        self._psi_dt = None

    def _view_powers(self) -> None:
        """|s|^r and |s|^p as the rows of ``_powers`` that one ``np.power`` call fills."""
        self._abs_s_r = self._powers[0] if self._power_rate else None
        self._abs_s_p = self._powers[-1] if self.adaptation is not None else None

    def __setstate__(self, state: dict) -> None:
        # A copy (pickle, deepcopy) gives every array its own memory: view the rows again.
        self.__dict__.update(state)
        self._view_powers()

    def command(self, e, de, dq, ddqd, out: np.ndarray) -> np.ndarray:
        """Write the commanded acceleration v into ``out``; change no state."""
        s, term, sign = self.s, self._term, self._sign
        np.multiply(self.lam, e, out=s)
        s += de
        np.multiply(self.lam, dq if self.printed_lambda else de, out=out)
        np.subtract(ddqd, out, out=out)  # q̈_d − λė
        barrier = self.barrier
        if barrier is not None and barrier.all_switched and not self.reaching_after_switch:
            # Eq. 34 on every coordinate: v = q̈_d − λė − D̂_psd sgn(s), nothing else to compute.
            np.sign(s, out=sign)
            np.multiply(barrier.gain(s, self._psd), sign, out=term)
            out -= term
            return out
        if len(self._powers):
            np.abs(s, out=self._powers)  # broadcast into every row
            np.power(self._powers, self._exponents, out=self._powers)
        np.sign(s, out=sign)
        switched = barrier is not None and barrier.any_switched
        adaptation = self.adaptation
        if self._power_rate:
            np.multiply(self.reaching.k, self._abs_s_r, out=term)
            if adaptation is not None and self.sign_robust and not switched:
                term += adaptation.value  # (k|s|^r + D̂) sgn(s): theorem2's fast path
                term *= sign
                out -= term
                return out
            term *= sign
            if switched and not self.reaching_after_switch:
                np.copyto(term, 0.0, where=barrier.switched)  # eq. 34: no terminal term
            out -= term
        elif self.reaching is not None:
            out -= self.reaching(s, term)
        if adaptation is not None:
            gain = adaptation.value
            if switched:
                gain = self._gain
                np.copyto(gain, adaptation.value)
                np.copyto(gain, barrier.gain(s, self._psd), where=barrier.switched)
            if self.sign_robust:
                np.multiply(gain, sign, out=self._gain)
                gain = self._gain
            out -= gain
        return out

    def commit(self, dt: float, t: float) -> None:
        """Advance the state by one period ``dt`` ending a step that started at time ``t``."""
        adaptation = self.adaptation
        barrier = self.barrier
        if adaptation is not None and not (barrier is not None and barrier.all_switched):
            if dt != self._dt:
                self._dt, self._psi_dt = dt, adaptation.psi * dt
            increment = self._abs_s_p
            increment *= self._psi_dt
            if barrier is not None and barrier.any_switched:
                np.copyto(increment, 0.0, where=barrier.switched)  # D̂_a frozen after t̄
            adaptation.add(increment)
        if self.reaching is not None and not self._power_rate:
            self.reaching.commit(self.s, dt)
        if barrier is not None:
            self.commit_barrier(t, guard=True, latch=True)

    def commit_barrier(self, t: float, guard: bool, latch: bool) -> None:
        r"""The barrier's part of :meth:`commit`: guard events, the gain in use, the latch.

        ``guard`` and ``latch`` say whether a guard event or a switch is possible at this
        sample (the compiled step knows; :meth:`commit` tests both). A coordinate that
        switches at this sample was still in phase 1 for its command, so the gain reported
        for it (:attr:`dhat`) is its :math:`\hat D_a`; the barrier gain from the next sample.
        """
        barrier = self.barrier
        if barrier.any_switched:
            if guard:
                barrier.count_guard(self.s)
            np.copyto(self._psd_used, self._psd)
        if latch:
            new = barrier.latch(self.s, t)
            if new is not None:
                np.copyto(self._psd_used, self.adaptation.value, where=new)

    def __call__(self, e, de, dq, ddqd, dt: float, t: float, out: np.ndarray) -> np.ndarray:
        """One whole step: :meth:`command`, then :meth:`commit`."""
        self.command(e, de, dq, ddqd, out)
        self.commit(dt, t)
        return out

    @property
    def dhat(self) -> np.ndarray | None:
        r"""The gain in use: :math:`\hat D` (or :math:`\hat D_{psd}` where switched), or None."""
        if self.adaptation is None:
            return None
        gain = self.adaptation.value.copy()
        if self.barrier is not None:
            np.copyto(gain, self._psd_used, where=self.barrier.switched)
        return gain

    def reset(self) -> None:
        """Back to the state of a freshly built law."""
        self.s[:] = 0.0
        self._psd[:] = 0.0
        self._psd_used[:] = 0.0
        for part in (self.reaching, self.adaptation, self.barrier):
            if part is not None:
                part.reset()


class ComputedTorqueLaw:
    r"""The computed-torque baseline: :math:`v = \ddot q_d - k_d \dot e - k_p e`.

    Its "sliding variable" is reported as :math:`s = \dot e + (k_p/k_d) e`, the surface on
    which the PD law acts as a first-order filter, so metrics stay comparable.
    """

    reaching = adaptation = barrier = None
    dhat = None

    def __init__(self, kp: np.ndarray, kd: np.ndarray) -> None:
        self.kp = kp
        self.kd = kd
        self.s = np.zeros(np.shape(kp))
        self._term = np.zeros(np.shape(kp))
        self._lam = kp / kd

    def command(self, e, de, dq, ddqd, out: np.ndarray) -> np.ndarray:
        """Write v into ``out``."""
        np.multiply(self._lam, e, out=self.s)
        self.s += de
        np.multiply(self.kd, self.s, out=self._term)  # kd ė + kp e
        np.subtract(ddqd, self._term, out=out)
        return out

    def commit(self, dt: float, t: float) -> None:
        """Stateless: nothing to advance."""

    def __call__(self, e, de, dq, ddqd, dt: float, t: float, out: np.ndarray) -> np.ndarray:
        """One whole step."""
        return self.command(e, de, dq, ddqd, out)

    def reset(self) -> None:
        """Stateless but for the reported s."""
        self.s[:] = 0.0


def _continuous(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(LinearSurface(g["lam"]), _power_rate(g), printed_lambda=printed_lambda)


def _power_rate(g: dict) -> PowerRate:
    return PowerRate(g["mu"] * g["n"] / (g["eta"] * g["m"]), g["b"] + 1.0 - g["m"] / g["n"])


def _theorem1(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    adaptation = AdaptiveGain(g["psi"], np.ones_like(g["psi"]), g["dhat0"])
    return SlidingModeLaw(LinearSurface(g["lam"]), None, adaptation, printed_lambda=printed_lambda)


def _theorem2_parts(g: dict):
    return (
        LinearSurface(g["lam"]),
        _power_rate(g),
        AdaptiveGain(g["psi"], g["m"] / g["n"] - 1.0, g["dhat0"]),
    )


def _theorem2(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(*_theorem2_parts(g), printed_lambda=printed_lambda)


def _theorem2_printed(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(*_theorem2_parts(g), sign_robust=False, printed_lambda=printed_lambda)


def _barrier(keep_reaching: bool):
    def build(g: dict, printed_lambda: bool) -> SlidingModeLaw:
        return SlidingModeLaw(
            *_theorem2_parts(g),
            PSDBarrier(g["eps"], g["delta"]),
            reaching_after_switch=keep_reaching,
            printed_lambda=printed_lambda,
        )

    return build


def _computed_torque(g: dict, printed_lambda: bool) -> ComputedTorqueLaw:
    return ComputedTorqueLaw(g["kp"], g["kd"])


def _smc(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(LinearSurface(g["lam"]), Sign(g["K"]), printed_lambda=printed_lambda)


def _boundary_layer(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(
        LinearSurface(g["lam"]), Saturation(g["K"], g["phi"]), printed_lambda=printed_lambda
    )


def _super_twisting(g: dict, printed_lambda: bool) -> SlidingModeLaw:
    return SlidingModeLaw(
        LinearSurface(g["lam"]), SuperTwisting(g["k1"], g["k2"]), printed_lambda=printed_lambda
    )


@dataclass(frozen=True)
class LawSpec:
    """A law in the registry.

    Attributes:
        name: the law's name, as passed to ``TSMCController(law=...)``.
        gains: its gains dataclass.
        build: ``build(gain arrays, printed_lambda) -> law``.
        equations: where it comes from (the paper's equation numbers, or the literature).
        summary: one line for tables and ``--help``.
    """

    name: str
    gains: type
    build: Callable
    equations: str
    summary: str


REGISTRY: dict[str, LawSpec] = {
    spec.name: spec
    for spec in [
        LawSpec(
            "continuous",
            ContinuousGains,
            _continuous,
            "eq. (7)",
            "continuous terminal law, k sig(s)^r",
        ),
        LawSpec(
            "theorem1",
            Theorem1Gains,
            _theorem1,
            "eqs. (16)-(17)",
            "adaptive switching, dD = psi|s|, D sgn(s)",
        ),
        LawSpec(
            "theorem2",
            Theorem2Gains,
            _theorem2,
            "eqs. (23)-(24), corrected",
            "adaptive terminal, k sig(s)^r + D sgn(s), dD = psi|s|^(m/n-1)",
        ),
        LawSpec(
            "theorem2_printed",
            Theorem2Gains,
            _theorem2_printed,
            "eq. (24) as printed",
            "eq. (24) literally: k sig(s)^r + D (no sgn)",
        ),
        LawSpec(
            "barrier",
            BarrierGains,
            _barrier(False),
            "Remark 3, eqs. (31)-(34)",
            "theorem2, then the PSD barrier |s|/(eps-|s|) sgn(s) once |s| <= eps",
        ),
        LawSpec(
            "barrier_tsmc",
            BarrierGains,
            _barrier(True),
            "eqs. (24) and (31)",
            "theorem2, then k sig(s)^r + PSD barrier once |s| <= eps",
        ),
        LawSpec(
            "computed_torque",
            ComputedTorqueGains,
            _computed_torque,
            "baseline",
            "computed torque, PD on e",
        ),
        LawSpec("smc", SignGains, _smc, "baseline", "classical sliding mode, K sgn(s)"),
        LawSpec(
            "boundary_layer",
            BoundaryLayerGains,
            _boundary_layer,
            "baseline",
            "boundary-layer sliding mode, K sat(s/phi)",
        ),
        LawSpec(
            "super_twisting",
            SuperTwistingGains,
            _super_twisting,
            "baseline",
            "super-twisting, k1|s|^1/2 sgn(s) + int k2 sgn(s)",
        ),
    ]
}
"""Every law by name."""

LAWS: tuple[str, ...] = tuple(REGISTRY)
"""The names of every law: the paper's first, then the baselines."""

PAPER_LAWS: tuple[str, ...] = LAWS[:6]
"""The laws of the paper (including ``theorem2_printed``, the literal eq. 24)."""

BASELINES: tuple[str, ...] = LAWS[6:]
"""The classical baselines, for comparison."""


def make_gains(law: str, **gains) -> _Gains:
    """The gains dataclass of ``law`` with the given values (the rest default).

    Raises:
        UnknownLawError: ``law`` is not in :data:`LAWS`.
        InvalidGainError: a gain is unknown to this law or outside its range.
    """
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    if spec is None:
        raise UnknownLawError(str(law), LAWS)
    names = [f.name for f in fields(spec.gains)]
    for name in gains:
        if name not in names:
            raise InvalidGainError(
                name, f"law {law!r} has no such gain; its gains: {', '.join(names)}"
            )
    return spec.gains(**gains)
