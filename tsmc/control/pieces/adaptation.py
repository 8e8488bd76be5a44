r"""Adaptation laws: the online estimate :math:`\hat D` of the unknown disturbance bound.

The paper's disturbance :math:`d` is bounded, :math:`|d_i| < D_i`, with :math:`D_i` unknown.
Both theorems grow an estimate :math:`\hat D_i` while the state is off the surface and use it
as a switching gain :math:`\hat D_i \operatorname{sgn}(s_i)`:

* Theorem 1, eq. (16): :math:`\dot{\hat D} = \psi |s|` (exponent 1);
* Theorem 2, eq. (23): :math:`\dot{\hat D} = \psi |s|^{m/n - 1}` (exponent m/n - 1).

The estimate only grows (both rates are non-negative): it converges because s reaches zero,
not because it tracks D. :math:`\hat D` is integrated with explicit Euler over each control
period, after the command of that period has been computed (so the command at
:math:`t_k` uses :math:`\hat D(t_k)`, built from :math:`s(t_0), \dots, s(t_{k-1})`). The
estimate itself is the controller's state (``TSMCController.state.dhat``), not the law's: one
law object can serve several controllers.

**An adaptation law of your own** is a subclass of :class:`AdaptationLaw` that implements
:meth:`AdaptationLaw.rate`; it runs on the uncompiled step (``backend="python"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import step
from ..gains import Gain, broadcast, non_negative, positive

__all__ = ["AdaptationLaw", "AdaptiveGain"]


class AdaptationLaw:
    r"""Base class of an adaptation law :math:`\dot{\hat D} = \text{rate}(s)`, per coordinate.

    Attributes:
        initial: :math:`\hat D(0)`, >= 0 [rad/s²] (a scalar or one value per coordinate).
    """

    kind: ClassVar[int] = step.CUSTOM
    """How :mod:`tsmc.step` computes the rate (``step.CUSTOM``: by calling :meth:`rate`)."""

    initial: Gain = 0.0

    def rate(self, s: float, i: int) -> float:
        r""":math:`\dot{\hat D}_i` of output coordinate ``i`` at the sliding variable ``s``.

        It should be >= 0 (the proofs need a non-decreasing estimate); change no state here.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement rate(s, i)")

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """The rate's parameter rows ``(p, ψ)`` of :mod:`tsmc.step` (built-in law; zeros)."""
        return np.zeros(size), np.zeros(size)

    def initial_value(self, size: int) -> np.ndarray:
        r""":math:`\hat D(0)` per coordinate."""
        return non_negative("initial", self.initial, size)


@dataclass(frozen=True)
class AdaptiveGain(AdaptationLaw):
    r"""The paper's adaptation :math:`\dot{\hat D} = \psi |s|^p` (eqs. 16 and 23).

    Attributes:
        psi: ψ of eqs. (16)/(23), > 0.
        exponent: p: 1 for Theorem 1 (eq. 16), m/n - 1 for Theorem 2 (eq. 23), >= 0.
        initial: :math:`\hat D(0)`, >= 0 [rad/s²].
    """

    psi: Gain
    exponent: Gain = 1.0
    initial: Gain = 0.0

    kind: ClassVar[int] = step.POWER

    def __post_init__(self) -> None:
        positive("psi", self.psi)
        non_negative("exponent", self.exponent)  # |s|^p with p < 0 is infinite on s = 0
        non_negative("initial", self.initial)

    def rows(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """``(p, ψ)`` per coordinate."""
        return broadcast("exponent", self.exponent, size), broadcast("psi", self.psi, size)
