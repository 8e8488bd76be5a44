r"""Boundary-layer sliding mode, :math:`\rho(s) = K \operatorname{sat}(s/\phi)`, and kernels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gains import Gain, positive
from .reaching import ReachingTerm
from .sign import sign_root

__all__ = ["Saturation", "saturation_root"]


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

    def __post_init__(self) -> None:
        positive("K", self.K)
        positive("phi", self.phi)

    @staticmethod
    def rho(s: float, g: np.ndarray) -> float:
        """K sat(s/φ)."""
        y = s / g[1]
        return g[0] * (1.0 if y > 1.0 else (-1.0 if y < -1.0 else y))

    @staticmethod
    def root(st: float, T: float, g: np.ndarray) -> float:
        """X = s̃ − T K sat(x/φ) (:func:`saturation_root`)."""
        return saturation_root(st, T, g[0], g[1])


def saturation_root(st: float, T: float, K: float, phi: float) -> float:
    r"""The implicit boundary-layer law: :math:`x = \tilde s - T K \operatorname{sat}(x/\phi)`.

    Law ``boundary_layer`` (:math:`w = K \operatorname{sat}(s/\phi)`). Piecewise linear:
    inside the layer, :math:`|\tilde s| \le \phi + T K`, :math:`x = \tilde s\,\phi/(\phi +
    T K)` (so :math:`|x| \le \phi`); outside, :math:`x = \tilde s - T K
    \operatorname{sgn}(\tilde s)`. φ = 0 is the sign law (:func:`sign_root`).
    """
    b = T * K
    if phi == 0.0:
        return sign_root(st, T, K)
    if abs(st) <= phi + b:
        x = st * (phi / (phi + b))
        if abs(x) <= phi:
            return x
    if st > 0.0:
        return st - b
    return st + b
