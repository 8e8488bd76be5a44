r"""Adaptation laws: the online estimate :math:`\hat D` of the unknown disturbance bound.

The paper's disturbance :math:`d` is bounded, :math:`|d_i| < D_i`, with :math:`D_i` unknown.
Both theorems grow an estimate :math:`\hat D_i` while the state is off the surface and use it
as a switching gain :math:`\hat D_i \operatorname{sgn}(s_i)`:

* Theorem 1, eq. (16): :math:`\dot{\hat D} = \psi |s|` (exponent 1);
* Theorem 2, eq. (23): :math:`\dot{\hat D} = \psi |s|^{m/n - 1}` (exponent m/n - 1).

The estimate only grows (both rates are non-negative): it converges because s reaches zero,
not because it tracks D. :math:`\hat D` is integrated with explicit Euler over each control
period, after the command of that period has been computed (so the command at
:math:`t_k` uses :math:`\hat D(t_k)`, built from :math:`s(t_0), \dots, s(t_{k-1})`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["AdaptiveGain"]


class AdaptiveGain:
    r"""The estimate :math:`\hat D` with the rate :math:`\dot{\hat D} = \psi |s|^p`.

    Args:
        psi: ψ of eqs. (16)/(23), per coordinate, > 0.
        exponent: p: 1 for Theorem 1 (eq. 16), m/n - 1 for Theorem 2 (eq. 23), per coordinate.
        initial: :math:`\hat D(0)`, per coordinate, >= 0 [rad/s²].
    """

    def __init__(self, psi: np.ndarray, exponent: np.ndarray, initial: np.ndarray) -> None:
        self.psi = psi
        self.exponent = exponent
        self.initial = initial
        self.value = initial.copy()
        self._rate = np.zeros_like(initial)

    def update(self, s: np.ndarray, dt: float, mask: np.ndarray | None = None) -> None:
        r"""Advance :math:`\hat D` by one period: :math:`\hat D \mathrel{+}= dt\,\psi |s|^p`.

        Args:
            s: the sliding variable of this period.
            dt: the period [s].
            mask: if given, only the coordinates where it is True adapt (the barrier law
                freezes :math:`\hat D_a` once a joint has switched to the barrier).
        """
        rate = np.abs(s, out=self._rate)
        np.power(rate, self.exponent, out=rate)
        rate *= self.psi
        rate *= dt
        if mask is not None:
            rate *= mask
        self.add(rate)

    def add(self, increment: np.ndarray) -> None:
        r"""Add a precomputed :math:`dt\,\psi|s|^p` (the laws compute it in a fused buffer)."""
        self.value += increment

    def reset(self) -> None:
        r"""Set :math:`\hat D` back to its initial value."""
        self.value[:] = self.initial
