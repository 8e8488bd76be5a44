r"""Remark 3 of the paper: the switch to a positive-semi-definite (PSD) barrier gain.

Eq. (31): each coordinate starts with Theorem 2 (phase 1, the adaptive gain
:math:`\hat D_a`). From the first sample at which :math:`|s_i| \le \varepsilon_i` (time
:math:`\bar t_i`, latched: it never switches back), the gain is the PSD barrier of Obeid,
Fridman, Laghrouche and Harmouche (Automatica 2018), eq. (33):

.. math:: \hat D_{psd}(s) = \frac{|s|}{\varepsilon - |s|}

which is zero on the surface and grows without bound as :math:`|s| \to \varepsilon`, so in
continuous time it keeps :math:`|s| < \varepsilon` against any bounded disturbance.

**Sampled, the barrier has a stability condition** (not in the paper). Held for a period T
after the switch, on the nominal model, :math:`s_{k+1} = s_k + T(d - \hat D_{psd}(s_k)
\operatorname{sgn} s_k)`. The equilibrium :math:`|s^*| = \varepsilon|d|/(1 + |d|)`, where the
gain balances a constant d, is where the gain's slope is
:math:`\varepsilon/(\varepsilon - |s^*|)^2 = (1 + |d|)^2/\varepsilon`, so the map's multiplier
there is :math:`1 - T(1 + |d|)^2/\varepsilon`: the sampled barrier holds its equilibrium only if

.. math:: \varepsilon > \frac{T (1 + |d|)^2}{2}, \qquad\text{i.e.}\qquad
          |d| < \sqrt{2\varepsilon/T} - 1 \quad (:meth:`PSDBarrier.stable_disturbance`),

and beyond it s oscillates about :math:`s^*` and reaches ε. Ovalle, González, Fridman and
Haimovich (arXiv:2502.15201, 2025) show more generally that under uniform sampling the
continuous-time objective of barrier-function adaptation (|s| < ε against any bounded d) cannot
be met, and relate the actuator capacity, the sampling period and the barrier's width.

**The guard.** A sampled |s| can therefore reach or pass ε after the switch, where the formula
is singular (:math:`|s| = \varepsilon`) or negative (:math:`|s| > \varepsilon`: the gain would
push s *away* from the surface). tsmc's gain, with T the step's period, is

.. math:: \hat D_{psd} = \min\left(\frac{|s|}{\varepsilon - |s|},\ \frac{|s|}{T},\
          \frac{1 - \delta}{\delta}\right) \quad (|s| < \varepsilon), \qquad
          \hat D_{psd} = \min\left(\frac{|s|}{T},\ \frac{1 - \delta}{\delta}\right)
          \quad (|s| \ge \varepsilon),

which is continuous, even and non-decreasing in s, never divides by a non-positive number,
never changes sign, and keeps pushing s back towards the surface. The cap |s|/T scales with the
period: held for T, a gain G moves s by TG (plus Td), so with G ≤ |s|/T one period brings s at
most to the surface on the nominal model, never past it and so never across the band. Inside
the band it binds only where :math:`\varepsilon - |s| < T`, where it is ε/T to within one
rad/s²; there any sample lands at Td. With it and a constant d the band |s| < ε is invariant
as long as :math:`\varepsilon > T(1 + |d|)^2/4` and :math:`\varepsilon > T|d|`, twice as far as
the equilibrium is stable (between the two, s cycles inside the band); beyond ε the gain is
that of the implicit sign law, :math:`\min(|s|/T, K)` with K = (1 − δ)/δ, and returns s to
about T|d| in one period whatever ε. A fixed cap, as tsmc had before (:math:`(1 -
\delta)/\delta = 999` whatever T and ε), moves s by 999T ≈ 1 rad/s per step at 1 kHz, 5–10 ε:
every sample near ε was a throw to the other side, and the guard drove a relay limit cycle of
amplitude about 999T (docs/discretization.md compares the two). A constant cap ε/T would throw
no better inside the band but could hold no |d| above ε/T outside it. δ still bounds the gain,
(1 − δ)/δ, where |s|/T is larger (a large |s|, or a small T). Its kernel
:meth:`PSDBarrier.gain` computes
:math:`\min(|s|, \text{knee}) / \max(\varepsilon - \min(|s|, \text{knee}), \text{floor})` with
knee :math:`(1 - \delta)\varepsilon` and floor :math:`\delta\varepsilon` (the floor keeps the
denominator positive when :math:`(1 - \delta)\varepsilon` rounds to ε), then at most |s|/T.
Every sample with :math:`|s_i| \ge \varepsilon_i` after the switch is counted in the
controller's ``state.guard_events`` (per coordinate, when the step is committed): a non-zero
count means the barrier's invariance premise was broken and the ε-accuracy claim does not hold
for that run.

With ``discretization="implicit"`` the barrier needs no guard and δ does not apply: the gain is
:math:`|x|/(\varepsilon - |x|)` at the predicted next s, x, which is always inside ε
(:func:`barrier_root`, the kernel :meth:`PSDBarrier.root`); it can exceed (1 − δ)/δ when the
measured |s| is far beyond ε.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...exceptions import InvalidGainError, InvalidInputError
from ..gains import Gain, broadcast, fraction, positive, show

__all__ = ["PSDBarrier", "barrier_root"]


@dataclass(frozen=True)
class PSDBarrier:
    r"""Phase latch and PSD barrier gain of Remark 3 (eqs. 31 and 33), with the guard.

    The latch, the switch times and the guard counts are the controller's state.

    Attributes:
        eps: ε of eq. (33), the half-width of the region kept around the surface, > 0
            [rad/s] (a scalar or one value per coordinate).
        delta: δ of the guard, in (0, 1): the gain is at most (1 − δ)/δ, its value at
            |s| = (1 − δ)ε (and at most |s|/T at period T, see the module docstring).
        keep_reaching: keep the reaching term on a coordinate that has switched (the reading
            of eq. 31 that keeps eq. 24, ``barrier_tsmc``) or drop it (eq. 34, ``barrier``).
    """

    eps: Gain = 0.2
    delta: float = 1e-3
    keep_reaching: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.keep_reaching, bool | np.bool_):
            raise InvalidInputError(
                "keep_reaching", f"expected True or False, got {self.keep_reaching!r}"
            )
        eps = positive("eps", self.eps)
        delta = fraction("delta", self.delta)
        if not np.all(eps * delta > 0):
            raise InvalidGainError(
                "eps",
                f"eps * delta underflows to 0 (eps = {show(self.eps)}, delta = "
                f"{self.delta}): the barrier's guard needs a representable δε",
            )

    @property
    def cap(self) -> float:
        r"""The largest gain at any period, :math:`(1 - \delta)/\delta` [rad/s²]."""
        return (1.0 - self.delta) / self.delta

    def stable_disturbance(self, dt: float, size: int = 1) -> np.ndarray:
        r"""The largest constant |d| whose equilibrium the barrier holds at period ``dt``.

        :math:`\sqrt{2\varepsilon/T} - 1` per coordinate [rad/s²] (the condition
        :math:`\varepsilon > T(1 + |d|)^2/2` of the module docstring); at or below zero the
        sampled barrier is unstable even without a disturbance.
        """
        eps = broadcast("eps", self.eps, size)
        return np.sqrt(2.0 * eps / float(dt)) - 1.0

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""``(ε, (1 − δ)ε, δε)`` per coordinate: the kernels' ε, knee and floor."""
        eps = broadcast("eps", self.eps, size)
        return eps, (1.0 - self.delta) * eps, self.delta * eps

    @staticmethod
    def gain(a: float, T: float, eps: float, knee: float, floor: float) -> float:
        r"""The guarded barrier gain of an explicit step at :math:`|s|` = a (eq. 33, guarded).

        :math:`\min(a, \text{knee}) / \max(\varepsilon - \min(a, \text{knee}), \text{floor})`,
        and at most a/T: one period of it never carries s past the surface (module docstring).
        """
        c = a if a < knee else knee
        den = eps - c
        if den < floor:
            den = floor
        gain = c / den
        limit = a / T
        return limit if gain > limit else gain

    @staticmethod
    def root(st: float, T: float, eps: float) -> float:
        """The implicit step after the switch, x = s̃ − T x/(ε − |x|) (:func:`barrier_root`)."""
        return barrier_root(st, T, eps)


def barrier_root(st: float, T: float, eps: float) -> float:
    r"""The implicit PSD barrier law: :math:`x = \tilde s - T\,x/(\varepsilon - |x|)`.

    Law ``barrier`` after its switch, eq. (34) of Mobayen et al. (2021): w is the PSD barrier
    gain :math:`|x|/(\varepsilon - |x|)` (eq. 33, Obeid et al., Automatica 2018) times
    :math:`\operatorname{sgn} x`. With :math:`a = |x|`, :math:`\operatorname{sgn} x =
    \operatorname{sgn}\tilde s` and :math:`s = |\tilde s|`, multiplying by
    :math:`\varepsilon - a > 0`:

    .. math:: a^2 - B a + s\varepsilon = 0, \qquad B = \varepsilon + T + s,

    whose smaller root lies in :math:`[0, \varepsilon)` (the quadratic is :math:`-T\varepsilon
    < 0` at ε). With the discriminant written as a sum of non-negative terms,
    :math:`R = \sqrt{B^2 - 4 s \varepsilon} = \sqrt{(s - \varepsilon)^2 + T(T + 2\varepsilon
    + 2 s)}`, it is computed without cancellation:

    * :math:`a = \varepsilon\,2 s/(B + R)`, accurate to a few ulps of a;
    * where that is above ε/2 (a may then be within a few ulps of ε, and what matters is
      :math:`\varepsilon - a`), :math:`a = \varepsilon - \varepsilon N/(B + R)` with
      :math:`N = B + R - 2s = (\varepsilon - s) + T + R` for :math:`s \le \varepsilon`, and,
      for :math:`s > \varepsilon`, since :math:`R - (s - \varepsilon) = T(T + 2\varepsilon +
      2s)/(R + s - \varepsilon)`,

      .. math:: N = T\,(1 + \rho), \qquad
                \rho = \frac{T + 2\varepsilon + 2 s}{R + s - \varepsilon},

      sums of positive terms both.

    R is scaled by max(s, ε, T) and the other sums are halved, so that nothing overflows. The
    root is below ε for every :math:`\tilde s` and T: the implicit barrier is never crossed by
    its own command. When the exact root is within half an ulp of ε the result is the float
    just below ε (so a residual evaluated with :math:`x/(\varepsilon - |x|)` at the float x
    can be far from 0 there: the equation is that ill-conditioned, the root is within an ulp).
    """
    s = abs(st)
    if s != s:
        return st
    below = math.nextafter(eps, 0.0)
    if s == math.inf:
        a = below
    else:
        m = max(s, max(eps, T))
        dd = (s - eps) / m
        tt = T / m
        half_root = 0.5 * m * math.sqrt(dd * dd + tt * (tt + 2.0 * (eps / m) + 2.0 * (s / m)))
        half_b = 0.5 * eps + 0.5 * T + 0.5 * s
        a = eps * (s / (half_b + half_root))
        if a > 0.5 * eps:  # near the barrier: ε − a without cancellation, then a
            if s <= eps:
                half_n = 0.5 * (eps - s) + 0.5 * T + half_root
            else:
                half_n = 0.5 * T * (1.0 + (0.5 * T + eps + s) / (half_root + 0.5 * (s - eps)))
            a = eps - eps * (half_n / (half_b + half_root))
        if a > below:
            a = below
    return -a if st < 0.0 else a
