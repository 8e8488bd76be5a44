r"""The super-twisting algorithm (Levant 1993), with its kernels: a reaching term with state."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..gains import Gain, positive
from ..implicit import sgn
from .reaching import ReachingTerm

__all__ = ["SuperTwisting", "super_twisting_implicit"]


@dataclass(frozen=True)
class SuperTwisting(ReachingTerm):
    r"""The super-twisting algorithm (Levant 1993; Moreno and Osorio 2012).

    .. math:: \rho(s) = k_1 |s|^{1/2} \operatorname{sgn}(s) - z, \qquad
              \dot z = -k_2 \operatorname{sgn}(s)

    A second-order sliding mode: the control is continuous (the discontinuity is in
    :math:`\dot z`), and :math:`s = \dot s = 0` is reached in finite time against a
    disturbance whose derivative is bounded by L if, e.g., :math:`k_1 = 1.5\sqrt{L}`,
    :math:`k_2 = 1.1 L`. z (in the controller's state) is integrated with explicit Euler over
    each period (implicitly with ``discretization="implicit"``: :func:`super_twisting_implicit`).
    After a barrier's switch (eq. 34 drops the reaching term) z is frozen.

    Attributes:
        k1: gain of the :math:`|s|^{1/2}` term, > 0 [rad^(1/2) s^(-3/2)].
        k2: gain of the integral term, > 0 [rad/s³].
    """

    k1: Gain
    k2: Gain

    stateful: ClassVar[bool] = True
    with_adaptive_gain: ClassVar[bool] = False  # its root is not a shift of s̃ (z moves with x)

    def __post_init__(self) -> None:
        positive("k1", self.k1)
        positive("k2", self.k2)

    @staticmethod
    def rho(s: float, T: float, g: np.ndarray, z: float) -> tuple[float, float]:
        """k₁|s|^½ sgn(s) − z, and z − T k₂ sgn(s) (explicit Euler)."""
        sg = sgn(s)
        return g[0] * math.sqrt(abs(s)) * sg - z, z - sg * g[1] * T

    @staticmethod
    def root(st: float, T: float, g: np.ndarray, z: float) -> tuple[float, float]:
        """(x, z_next) of :func:`super_twisting_implicit`."""
        return super_twisting_implicit(st, z, T, g[0], g[1])


def super_twisting_implicit(
    st: float, z: float, T: float, k1: float, k2: float
) -> tuple[float, float]:
    r"""The implicit super-twisting step: ``(x, z_next)``.

    Law ``super_twisting``: :math:`w = k_1 |s|^{1/2} \operatorname{sgn}(s) - z`,
    :math:`\dot z = -k_2 \operatorname{sgn}(s)`, discretized implicitly as in Brogliato,
    Polyakov and Efimov, "The implicit discretization of the super-twisting sliding-mode
    control algorithm", IEEE TAC 65(8), 2020 (their :math:`x_1 = s`, :math:`x_2 = z`):

    .. math:: x = \tilde s - T\,(k_1\,\mathrm{sig}(x)^{1/2} - z_{k+1}), \qquad
              z_{k+1} = z - T k_2 \operatorname{sgn}(x),

    sgn set-valued at 0. Derivation (done here, not copied): substituting the second
    equation into the first, with :math:`v = \tilde s + T z`,

    .. math:: x + T k_1 |x|^{1/2} \sigma + T^2 k_2 \sigma = v, \qquad
              \sigma \in \operatorname{Sgn}(x).

    * x = 0 needs :math:`\sigma = v/(T^2 k_2) \in [-1, 1]`, i.e. :math:`|v| \le T^2 k_2`;
      then :math:`z_{k+1} = z - T k_2 \sigma = z - v/T = -\tilde s/T` (and indeed
      :math:`\tilde s + T z_{k+1} = 0`), with :math:`|z_{k+1} - z| = |v|/T \le T k_2`.
    * Otherwise :math:`\sigma = \operatorname{sgn} v` (the left side is increasing in x) and
      :math:`y = |x|^{1/2} > 0` solves :math:`y^2 + T k_1 y - c = 0`, :math:`c = |v| - T^2
      k_2 > 0`: :math:`y = 2c/(T k_1 + \sqrt{(T k_1)^2 + 4c})` (no cancellation; the square
      root is scaled by the larger of :math:`T k_1` and :math:`2\sqrt c`, so that nothing
      overflows), :math:`x = \sigma y^2`,
      :math:`z_{k+1} = z - T k_2 \sigma`. With :math:`T k_1 = 0` (k₁ = 0), :math:`y^2 = c`:
      :math:`x = \sigma c` exactly.

    The command is :math:`w = (\tilde s - x)/T = k_1\,\mathrm{sig}(x)^{1/2} - z_{k+1}`.

    Once s has converged, the x = 0 branch holds at every step: the command is dead-beat
    (:math:`w = \tilde s/T`) and, held over the period against a disturbance d, leaves
    :math:`s_{k+1} = \int d\,dt` over that period, :math:`|s| \le T \max|d|`, whatever the
    gains. That is O(T): in ``tests/test_implicit.py`` the explicit super-twisting reaches
    :math:`|s| \approx 1.9\,T^2` with small gains, but chatters with large ones, where the
    implicit one does not change.

    Args:
        st: :math:`\tilde s`.
        z: the integral :math:`z_k`.
        T: the control period, > 0.
        k1: the gain of the square-root term, ≥ 0.
        k2: the gain of the integral, ≥ 0.

    Returns:
        ``(x, z_next)``: the predicted next s and :math:`z_{k+1}`.
    """
    v = st + T * z
    b = T * T * k2
    if abs(v) <= b:
        return 0.0, -st / T
    sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)  # NaN stays NaN
    c = abs(v) - b
    p = T * k1
    if p == 0.0:  # k1 = 0: y² = c, so |x| = c exactly ((√c)² would round)
        return sg * c, z - T * k2 * sg
    root_c = math.sqrt(c)
    q = 2.0 * root_c
    # sqrt(p² + 4c), scaled (math.hypot would round differently in CPython and in numba)
    big, small = (p, q) if p >= q else (q, p)
    root = big * math.sqrt(1.0 + (small / big) * (small / big))
    y = root_c * (q / (p + root))
    return sg * (y * y), z - T * k2 * sg
