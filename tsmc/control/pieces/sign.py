r"""Classical sliding mode: :math:`\rho(s) = K \operatorname{sgn}(s)`, with its kernels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gains import Gain, positive
from ..implicit import sgn
from .reaching import ReachingTerm

__all__ = ["Sign", "sign_root"]


@dataclass(frozen=True)
class Sign(ReachingTerm):
    r"""Classical sliding mode: :math:`\rho(s) = K \operatorname{sgn}(s)` (sgn(0) = 0).

    Attributes:
        K: switching gain, > the disturbance bound, > 0 [rad/s²].
    """

    K: Gain

    def __post_init__(self) -> None:
        positive("K", self.K)

    @staticmethod
    def rho(s: float, g: np.ndarray) -> float:
        """K sgn(s)."""
        return g[0] * sgn(s)

    @staticmethod
    def root(st: float, T: float, g: np.ndarray) -> float:
        """X = s̃ − T K sgn(x) (:func:`sign_root`)."""
        return sign_root(st, T, g[0])


def sign_root(st: float, T: float, K: float) -> float:
    r"""The implicit sign law: :math:`x = \tilde s - T K \operatorname{sgn}(x)`.

    Laws ``smc`` (:math:`w = K \operatorname{sgn} s`) and ``theorem1`` (eq. 17 of Mobayen et
    al. 2021, :math:`w = \hat D \operatorname{sgn} s`, with K = :math:`\hat D`): the
    implicit sign controller of Acary and Brogliato (2010). Closed form: x = 0 if
    :math:`|\tilde s| \le T K`, else :math:`\tilde s - T K \operatorname{sgn}(\tilde s)`, so
    that the command is :math:`w = K \operatorname{sat}(\tilde s / (T K))`.

    Args:
        st: :math:`\tilde s`, the current sliding variable.
        T: the control period, > 0.
        K: the gain, ≥ 0.

    Returns:
        x, the predicted next s.
    """
    b = T * K
    if abs(st) <= b:
        return 0.0
    if st > 0.0:
        return st - b
    return st + b  # st < 0, or NaN
