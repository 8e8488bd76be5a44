r"""The terminal reaching term of eq. (7), :math:`\rho(s) = k\,\operatorname{sig}(s)^r`.

The paper's gains μ, η, m, n, b give :math:`k = \mu n / (\eta m)` and :math:`r = b + 1 - m/n`
(eqs. 10-11), computed here and nowhere else (:meth:`PowerRate.terminal`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...exceptions import InvalidGainError, TsmcWarning, warn
from ..gains import Gain, odd_integer, positive, show
from ..implicit import ITERATIONS, SMALLEST, TOLERANCE, power_magnitude, power_term, sgn
from .barrier import barrier_root
from .reaching import ReachingTerm

__all__ = ["PowerRate", "barrier_power_root", "power_sign_root", "terminal_gains"]


@dataclass(frozen=True)
class PowerRate(ReachingTerm):
    r"""The terminal reaching term of eq. (7): :math:`\rho(s) = k\,\operatorname{sig}(s)^r`.

    With :math:`k = \mu n / (\eta m)` and :math:`r = b + 1 - m/n` (eqs. 10-11): the
    Lyapunov function :math:`V = \eta |s|^{m/n}` then decreases as
    :math:`\dot V = -\mu |s|^b`. The nominal reaching :math:`\dot s = -k\,\operatorname{sig}(s)^r`
    takes :math:`t_r = |s(0)|^{1-r} / (k (1 - r))` when :math:`0 < r < 1` (finite time; needs
    :math:`b < m/n`), and is only asymptotic for :math:`r \ge 1` (:meth:`terminal` warns).

    Attributes:
        k: :math:`\mu n / (\eta m)`, > 0 [rad^(1-r) s^(r-2)].
        r: :math:`b + 1 - m/n`, > 0 [-].
    """

    k: Gain
    r: Gain

    def __post_init__(self) -> None:
        positive("k", self.k)
        positive("r", self.r)

    @classmethod
    def terminal(cls, mu: Gain, eta: Gain, m: Gain, n: Gain, b: Gain) -> PowerRate:
        r"""The term of the paper's gains, :func:`terminal_gains`; warns if r >= 1.

        Raises:
            InvalidGainError: a gain out of its range, named; m, n and b of different lengths.
        """
        k, r = terminal_gains(mu, eta, m, n, b)
        if not np.all(r < 1):
            warn(
                f"b = {show(b)} >= m/n = {show(np.asarray(m) / np.asarray(n))}: the reaching "
                f"exponent b + 1 - m/n = {show(r)} is >= 1, so reaching is asymptotic, not "
                "finite-time",
                TsmcWarning,
            )
        return cls(_plain(k), _plain(r))

    @staticmethod
    def rho(s: float, g: np.ndarray) -> float:
        """K sig(s)^r, eq. (7)."""
        return g[0] * abs(s) ** g[1] * sgn(s)

    @staticmethod
    def root(st: float, T: float, g: np.ndarray) -> float:
        """X = s̃ − T k sig(x)^r (:func:`power_sign_root` with D = 0)."""
        return power_sign_root(st, T, g[0], g[1], 0.0)

    @staticmethod
    def barrier_root(st: float, T: float, g: np.ndarray, eps: float) -> float:
        """X = s̃ − T(k sig(x)^r + x/(ε − |x|)) (:func:`barrier_power_root`)."""
        return barrier_power_root(st, T, g[0], g[1], eps)


def terminal_gains(mu: Gain, eta: Gain, m: Gain, n: Gain, b: Gain) -> tuple[np.ndarray, np.ndarray]:
    r"""The power rate's k and r of the paper's gains (eqs. 10-11).

    :math:`k = \mu n/(\eta m)`, :math:`r = b + 1 - m/n`.

    The one place they are computed.

    Args:
        mu: μ of eq. (10), > 0.
        eta: η of eq. (8), > 0.
        m: positive odd integer of eq. (7), m > n.
        n: positive odd integer of eq. (7).
        b: positive odd integer of eq. (10); finite-time reaching needs b < m/n (r < 1).

    Raises:
        InvalidGainError: a gain out of its range, named; m, n and b of different lengths.
    """
    mu_, eta_ = positive("mu", mu), positive("eta", eta)
    m_, n_, b_ = odd_integer("m", m), odd_integer("n", n), odd_integer("b", b)
    try:
        np.broadcast_shapes(m_.shape, n_.shape, b_.shape)
    except ValueError:
        raise InvalidGainError(
            "m",
            f"m, n and b must be scalars or have the same length, got m = {show(m)}, "
            f"n = {show(n)}, b = {show(b)}",
        ) from None
    sizes = {name: a.shape[0] for name, a in (("mu", mu_), ("eta", eta_), ("m", m_)) if a.ndim}
    sizes.update({name: a.shape[0] for name, a in (("n", n_), ("b", b_)) if a.ndim})
    if len(set(sizes.values())) > 1:
        (first, length), *others = sizes.items()
        name, other = next((nm, ln) for nm, ln in others if ln != length)
        raise InvalidGainError(
            name,
            f"has {other} values where {first} has {length} (one value per output "
            "coordinate each, or one for all)",
        )
    if not np.all(m_ > n_):
        raise InvalidGainError("m", f"must be > n, got m = {show(m)}, n = {show(n)}")
    r = b_ + 1 - m_ / n_
    if not np.all(r > 0):
        raise InvalidGainError(
            "b",
            f"b + 1 - m/n must be > 0 (else the reaching term |s|^(b+1-m/n) is singular "
            f"at s = 0), got {show(r)} with m = {show(m)}, n = {show(n)}, b = {show(b)}",
        )
    return mu_ * n_ / (eta_ * m_), r


def _plain(value: np.ndarray) -> float | np.ndarray:
    """A 0-d array as a float (as the gains were given), else the array."""
    return float(value) if np.ndim(value) == 0 else value


def power_sign_root(st: float, T: float, k: float, r: float, D: float) -> float:
    r"""The implicit power-rate law with a sign term.

    It solves :math:`x = \tilde s - T(k\,\mathrm{sig}(x)^r + D \operatorname{sgn}(x))`.
    Laws ``continuous`` (eq. 7 of Mobayen et al. 2021, D = 0), ``theorem2`` (eq. 24 with the
    robust term :math:`\hat D \operatorname{sgn} s`, D = :math:`\hat D`) and ``barrier``'s
    phase 1. x = 0 when :math:`|\tilde s| \le T D` (the set-valued sgn absorbs it); else
    :math:`\operatorname{sgn} x = \operatorname{sgn}\tilde s` and :math:`a = |x|` solves
    :math:`a + T k\,a^r = |\tilde s| - T D` (:func:`power_magnitude`: Cardano for r = 1/3,
    safeguarded Newton otherwise).

    Args:
        st: :math:`\tilde s`.
        T: the control period, > 0.
        k: the reaching gain, ≥ 0.
        r: the exponent, > 0.
        D: the gain of the sign term, ≥ 0.

    Returns:
        x, the predicted next s.
    """
    c = abs(st) - T * D
    if c <= 0.0:
        return 0.0
    a = power_magnitude(c, T * k, r)
    return a if st > 0.0 else -a


def barrier_power_root(st: float, T: float, k: float, r: float, eps: float) -> float:
    r"""The implicit barrier law that keeps the reaching term.

    It solves :math:`x = \tilde s - T(k\,\mathrm{sig}(x)^r + x/(\varepsilon - |x|))`.
    Law ``barrier_tsmc`` after its switch (the reading of eq. 31 of Mobayen et al. 2021 that
    keeps eq. 24's :math:`k\,\mathrm{sig}(s)^r` with :math:`\hat D = \hat D_{psd}`). With
    :math:`a = |x|`, :math:`s = |\tilde s|`, :math:`\operatorname{sgn} x =
    \operatorname{sgn}\tilde s`:

    .. math:: F(a) = a + T k\,a^r + \frac{T a}{\varepsilon - a} - s = 0, \qquad
              0 \le a < \varepsilon,

    F increases from :math:`-s` to :math:`+\infty`. Each of its two sub-equations (without
    the power term, :func:`barrier_root`; without the barrier term,
    :func:`power_magnitude`) has a root where F ≥ 0, so the smaller one is an upper bound
    and the starting point; safeguarded Newton on F (bisection when a step leaves the
    bracket), stopping at a relative step of 1e-15. The result is below ε strictly.
    """
    s = abs(st)
    if s != s:
        return st
    if s == 0.0:
        return 0.0
    p = T * k
    below = math.nextafter(eps, 0.0)
    hi = barrier_root(s, T, eps)
    if p > 0.0:
        other = power_magnitude(s, p, r)
        if other < hi:
            hi = other
    lo = 0.0
    a = hi
    if p > 0.0 and a > 0.0 and a < below:
        log_p = math.log(p)
        for _ in range(ITERATIONS):
            gap = eps - a
            t = power_term(a, p, r, log_p)
            f = a + t + T * a / gap - s
            if f == 0.0:
                break
            if f < 0.0:
                lo = a
            else:
                hi = a
            step = f / (1.0 + r * t / a + (T * eps / gap) / gap)  # gap² could underflow
            nxt = a - step
            if abs(step) <= TOLERANCE * a:
                if nxt >= lo and nxt <= hi:
                    a = nxt
                break
            if not (nxt >= lo and nxt <= hi and nxt > 0.0):  # outside, at 0, or NaN
                floor = lo if lo > 0.0 else SMALLEST  # a root below it rounds to 0
                geometric = hi > 4.0 * floor
                nxt = math.sqrt(floor) * math.sqrt(hi) if geometric else 0.5 * lo + 0.5 * hi
                if not (nxt > lo and nxt < hi):  # the bracket is one ulp wide
                    if nxt > 0.0:
                        a = nxt
                    break
            a = nxt
    if a > below:
        a = below
    return -a if st < 0.0 else a
