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

Each law carries its kernel in the compiled subset (see :mod:`tsmc.control.pieces.reaching`):
``increment(s, T, g)``, the change of :math:`\hat D` over a period T of explicit Euler, g the
law's gains of the coordinate (its dataclass's fields, in order).

**An adaptation law of your own** is a subclass of :class:`AdaptationLaw`: a frozen dataclass
with a static ``increment`` compiles like tsmc's own; one that implements the method
:meth:`AdaptationLaw.rate` instead runs on the uncompiled step (``backend="python"``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..gains import Gain, broadcast, non_negative, odd_integer, positive

__all__ = ["AdaptationLaw", "AdaptiveGain"]


class AdaptationLaw:
    r"""Base class of an adaptation law :math:`\dot{\hat D} = \text{rate}(s)`, per coordinate.

    A subclass gives the kernel ``increment(s, T, g)`` (a static function in the compiled
    subset) or the method :meth:`rate`.

    Attributes:
        initial: :math:`\hat D(0)`, >= 0 [rad/s²] (a scalar or one value per coordinate).
    """

    increment: ClassVar[Callable[..., float] | None] = None
    r"""The kernel ``increment(s, T, g)``: :math:`\hat D_{k+1} - \hat D_k` over a period T."""

    initial: Gain = 0.0

    @classmethod
    def kernels(cls) -> bool:
        """Whether the law is given by its kernel (else by :meth:`rate`, uncompiled)."""
        return cls.increment is not None

    def gains(self, size: int) -> np.ndarray:
        """The kernel's gains, one row per coordinate: the dataclass's fields, in order."""
        if not dataclasses.is_dataclass(self):
            return np.zeros((size, 0))
        columns = [broadcast(f.name, getattr(self, f.name), size) for f in dataclasses.fields(self)]
        return np.ascontiguousarray(np.array(columns, dtype=float).reshape(len(columns), size).T)

    def rate(self, s: float, i: int) -> float:
        r""":math:`\dot{\hat D}_i` of output coordinate ``i`` at the sliding variable ``s``.

        It should be >= 0 (the proofs need a non-decreasing estimate); change no state here.
        A law of kernels evaluates its ``increment`` over a unit period.
        """
        increment = type(self).increment
        if increment is None:
            raise NotImplementedError(f"{type(self).__name__} must implement rate(s, i)")
        return float(increment(float(s), 1.0, self.gains(i + 1)[i]))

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

    def __post_init__(self) -> None:
        positive("psi", self.psi)
        non_negative("exponent", self.exponent)  # |s|^p with p < 0 is infinite on s = 0
        non_negative("initial", self.initial)

    @classmethod
    def theorem1(cls, psi: Gain, dhat0: Gain) -> AdaptiveGain:
        r"""Theorem 1's law, eq. (16): :math:`\dot{\hat D} = \psi|s|`, from dhat0.

        Raises:
            InvalidGainError: ``psi`` is not > 0 or ``dhat0`` not >= 0 (named so).
        """
        positive("psi", psi)
        non_negative("dhat0", dhat0)
        return cls(psi, 1.0, dhat0)

    @classmethod
    def theorem2(cls, psi: Gain, m: Gain, n: Gain, dhat0: Gain) -> AdaptiveGain:
        r"""Theorem 2's law, eq. (23): :math:`\dot{\hat D} = \psi|s|^{m/n - 1}`.

        Raises:
            InvalidGainError: ``psi``, ``dhat0``, ``m`` or ``n`` out of range (named so).
        """
        positive("psi", psi)
        non_negative("dhat0", dhat0)
        exponent = odd_integer("m", m) / odd_integer("n", n) - 1.0
        return cls(psi, float(exponent) if np.ndim(exponent) == 0 else exponent, dhat0)

    @staticmethod
    def increment(s: float, T: float, g: np.ndarray) -> float:
        """T ψ |s|^p: explicit Euler of eqs. (16), (23) over a period T."""
        return g[0] * T * abs(s) ** g[1]
