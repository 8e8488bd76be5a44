r"""Reaching terms: what drives the sliding variable s to zero.

Every law commands :math:`v = \ddot q_d - \lambda \dot e - \rho(s) - \dots`, so that on the nominal
model :math:`\dot s = -\rho(s) + d`. A reaching term is the :math:`\rho(s)` of one law; each class
here is one term, with the equation it comes from, its gains (a scalar for every output
coordinate or one value per coordinate) and the ``kind`` by which the control step
(:mod:`tsmc.step`) computes it.

**A term of your own** is a subclass of :class:`ReachingTerm` that implements
:meth:`ReachingTerm.value` (and :meth:`~ReachingTerm.commit` and :meth:`~ReachingTerm.reset`
if it has state), passed in a :class:`tsmc.SlidingModeLaw`::

    class TanhReaching(tsmc.ReachingTerm):
        def __init__(self, K=30.0, phi=0.05):
            self.K, self.phi = K, phi

        def value(self, s, i):
            return self.K * math.tanh(s / self.phi)

    law = tsmc.SlidingModeLaw(lam=8.0, reaching=TanhReaching())
    controller = tsmc.TSMCController(robot, law)

It runs on the uncompiled step (``backend="python"``): the compiled one knows only the terms
of this module.

:math:`\operatorname{sig}(s)^p = |s|^p \operatorname{sgn}(s)` is the real, sign-keeping reading of
the paper's powers of s with odd-integer ratios.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import step
from ..gains import Gain, broadcast, positive

__all__ = ["PowerRate", "ReachingTerm", "Saturation", "Sign", "SuperTwisting"]


class ReachingTerm:
    r"""Base class of a reaching term :math:`\rho(s)`, evaluated per output coordinate.

    A subclass of your own implements :meth:`value`; the built-in terms set ``kind`` and
    :meth:`rows` instead, which is how the control step computes them compiled.
    """

    kind: ClassVar[int] = step.CUSTOM
    """How :mod:`tsmc.step` computes the term (``step.CUSTOM``: by calling :meth:`value`)."""

    def value(self, s: float, i: int) -> float:
        r""":math:`\rho_i(s)` of output coordinate ``i`` at the sliding variable ``s`` [rad/s²].

        Called once per coordinate and step, before the step is known to be accepted: change
        no state here (see :meth:`commit`).
        """
        raise NotImplementedError(f"{type(self).__name__} must implement value(s, i)")

    def commit(self, s: np.ndarray, dt: float) -> None:
        """Advance the term's own state, if any, once a step of period ``dt`` is accepted.

        ``s`` is the accepted step's sliding variable, one value per output coordinate. A term
        with state of its own keeps it on the object: give each controller its own instance.
        """

    def reset(self) -> None:
        """Return the term's own state, if any, to its initial value."""

    def implicit_root(self, st: float, T: float, D: float, i: int) -> float:
        r"""The implicit step of coordinate ``i``: x solving :math:`x = \tilde s - T w(x)`.

        With :math:`w(x) = \rho_i(x) + D \operatorname{sgn}(x)` (sgn set-valued at 0) and
        :math:`\tilde s` = ``st``, the sliding variable now; x is the predicted next s and
        the step commands :math:`w = (\tilde s - x)/T` (see :mod:`tsmc.implicit`). This
        default solves it by bisection, for any :meth:`value` that is non-decreasing in s and
        has the sign of s; a term with a closed form may override it.
        """
        if not st or st != st:  # zero, or NaN
            return st
        sign = 1.0 if st > 0.0 else -1.0

        def excess(a: float) -> float:  # f(x) = x + T w(x) − s̃ along the sign of s̃, over |s̃|
            return a + T * (sign * self.value(sign * a, i) + D) - abs(st)

        if excess(0.0) >= 0.0:
            return 0.0  # inside the set T·[ρ(0) − D, ρ(0) + D]: the surface in one period
        lo, hi = 0.0, abs(st)
        for _ in range(2000):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if excess(mid) < 0.0:
                lo = mid
            else:
                hi = mid
        return sign * 0.5 * (lo + hi)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """The term's two parameter rows of :mod:`tsmc.step` (built-in terms; zeros here)."""
        return np.zeros(size), np.zeros(size)


@dataclass(frozen=True)
class PowerRate(ReachingTerm):
    r"""The terminal reaching term of eq. (7): :math:`\rho(s) = k\,\operatorname{sig}(s)^r`.

    With :math:`k = \mu n / (\eta m)` and :math:`r = b + 1 - m/n` (eqs. 10-11): the
    Lyapunov function :math:`V = \eta |s|^{m/n}` then decreases as
    :math:`\dot V = -\mu |s|^b`. The nominal reaching :math:`\dot s = -k\,\operatorname{sig}(s)^r`
    takes :math:`t_r = |s(0)|^{1-r} / (k (1 - r))` when :math:`0 < r < 1` (finite time; needs
    :math:`b < m/n`), and is only asymptotic for :math:`r \ge 1`.

    Attributes:
        k: :math:`\mu n / (\eta m)`, > 0 [rad^(1-r) s^(r-2)].
        r: :math:`b + 1 - m/n`, > 0 [-].
    """

    k: Gain
    r: Gain

    kind: ClassVar[int] = step.POWER

    def __post_init__(self) -> None:
        positive("k", self.k)
        positive("r", self.r)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """``(k, r)`` per coordinate."""
        return broadcast("k", self.k, size), broadcast("r", self.r, size)


@dataclass(frozen=True)
class Sign(ReachingTerm):
    r"""Classical sliding mode: :math:`\rho(s) = K \operatorname{sgn}(s)` (sgn(0) = 0).

    Attributes:
        K: switching gain, > the disturbance bound, > 0 [rad/s²].
    """

    K: Gain

    kind: ClassVar[int] = step.SIGN

    def __post_init__(self) -> None:
        positive("K", self.K)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """``(K, 0)`` per coordinate."""
        return broadcast("K", self.K, size), np.zeros(size)


@dataclass(frozen=True)
class Saturation(ReachingTerm):
    r"""Boundary-layer sliding mode: :math:`\rho(s) = K \operatorname{sat}(s / \phi)`.

    Inside the layer :math:`|s| < \phi` the term is linear (gain :math:`K/\phi`), which removes
    chattering at the price of a residual :math:`|s| \lesssim \phi D / K`.

    Attributes:
        K: gain outside the layer, > 0 [rad/s²].
        phi: layer half-width φ, > 0 [rad/s].
    """

    K: Gain
    phi: Gain

    kind: ClassVar[int] = step.SATURATION

    def __post_init__(self) -> None:
        positive("K", self.K)
        positive("phi", self.phi)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """``(K, φ)`` per coordinate."""
        return broadcast("K", self.K, size), broadcast("phi", self.phi, size)


@dataclass(frozen=True)
class SuperTwisting(ReachingTerm):
    r"""The super-twisting algorithm (Levant 1993; Moreno and Osorio 2012).

    .. math:: \rho(s) = k_1 |s|^{1/2} \operatorname{sgn}(s) - z, \qquad
              \dot z = -k_2 \operatorname{sgn}(s)

    A second-order sliding mode: the control is continuous (the discontinuity is in
    :math:`\dot z`), and :math:`s = \dot s = 0` is reached in finite time against a
    disturbance whose derivative is bounded by L if, e.g., :math:`k_1 = 1.5\sqrt{L}`,
    :math:`k_2 = 1.1 L`. z (in the controller's state) is integrated with explicit Euler over
    each period.

    Attributes:
        k1: gain of the :math:`|s|^{1/2}` term, > 0 [rad^(1/2) s^(-3/2)].
        k2: gain of the integral term, > 0 [rad/s³].
    """

    k1: Gain
    k2: Gain

    kind: ClassVar[int] = step.SUPER_TWISTING

    def __post_init__(self) -> None:
        positive("k1", self.k1)
        positive("k2", self.k2)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """``(k₁, k₂)`` per coordinate."""
        return broadcast("k1", self.k1, size), broadcast("k2", self.k2, size)
