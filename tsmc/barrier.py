r"""Remark 3 of the paper: the switch to a positive-semi-definite (PSD) barrier gain.

Eq. (31): each coordinate starts with Theorem 2 (phase 1, the adaptive gain
:math:`\hat D_a`). From the first sample at which :math:`|s_i| \le \varepsilon_i` (time
:math:`\bar t_i`, latched: it never switches back), the gain is the PSD barrier of Obeid,
Fridman, Laghrouche and Harmouche (Automatica 2018), eq. (33):

.. math:: \hat D_{psd}(s) = \frac{|s|}{\varepsilon - |s|}

which is zero on the surface and grows without bound as :math:`|s| \to \varepsilon`, so in
continuous time it keeps :math:`|s| < \varepsilon` against any bounded disturbance.

**The guard (sampled data).** A controller sampled at a finite rate can see
:math:`|s| \ge \varepsilon` after the switch (a disturbance step, noise, a long period). There
the formula is singular (:math:`|s| = \varepsilon`) or negative (:math:`|s| > \varepsilon`: the
gain would push s *away* from the surface). tsmc's policy: the gain is capped at its value at
:math:`|s| = (1 - \delta)\varepsilon`,

.. math:: \hat D_{psd} = \min\left(\frac{|s|}{\varepsilon - |s|},\ \frac{1 - \delta}{\delta}\right)
          \quad (|s| < \varepsilon), \qquad
          \hat D_{psd} = \frac{1 - \delta}{\delta} \quad (|s| \ge \varepsilon),

which is continuous in :math:`|s|`, never divides by a non-positive number, never changes sign,
and keeps pushing s back towards the surface with the largest gain the barrier allows. Every
sample with :math:`|s_i| \ge \varepsilon_i` after the switch is counted in
:attr:`PSDBarrier.guard_events` (per coordinate, by :meth:`PSDBarrier.count_guard`, when the
step is committed): a non-zero count means the barrier's
invariance premise was broken and the ε-accuracy claim does not hold for that run.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PSDBarrier"]


class PSDBarrier:
    r"""Phase latch and PSD barrier gain of Remark 3 (eqs. 31 and 33), with the guard.

    Args:
        eps: ε of eq. (33), the half-width of the region kept around the surface, per
            coordinate, > 0 [rad/s].
        delta: δ of the guard, the fraction of ε at which the gain is capped, in (0, 1); the
            cap is (1 - δ)/δ [rad/s²].
    """

    def __init__(self, eps: np.ndarray, delta: float) -> None:
        self.eps = eps
        self.delta = delta
        self.cap = (1.0 - delta) / delta
        self._knee = (1.0 - delta) * eps
        self._floor = delta * eps
        size = np.shape(eps)
        self.switched = np.zeros(size, dtype=bool)
        # switched.any() and switched.all(), kept up to date by latch() and reset().
        self.any_switched = False
        self.all_switched = False
        self.switch_time = np.full(size, np.nan)
        self.guard_events = np.zeros(size, dtype=np.int64)
        self._abs = np.zeros(size)
        self._den = np.zeros(size)
        self._outside = np.zeros(size, dtype=bool)

    def latch(self, s: np.ndarray, t: float) -> np.ndarray | None:
        r"""Switch every coordinate with :math:`|s_i| \le \varepsilon_i` for the first time.

        Call once per sample, after this sample's command: the switching sample itself is
        still phase 1 (eq. 31: :math:`\hat D_a` for :math:`t \le \bar t`).

        Returns:
            The mask of the coordinates that switched at this sample, or None.
        """
        if self.all_switched:
            return None
        np.abs(s, out=self._abs)
        new = (self._abs <= self.eps) & ~self.switched
        if not new.any():
            return None
        self.switched |= new
        self.switch_time[new] = t
        self.any_switched = True
        self.all_switched = bool(self.switched.all())
        return new

    def gain(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the guarded PSD gain into ``out`` and return it (no state change)."""
        a = np.abs(s, out=self._abs)
        np.minimum(a, self._knee, out=a)  # beyond the knee, the gain is the cap
        np.subtract(self.eps, a, out=self._den)
        # ε − min(|s|, (1−δ)ε) ≥ δε in exact arithmetic; the floor keeps it so when (1−δ)ε
        # rounds to ε (a tiny δ): never a division by a non-positive number.
        np.maximum(self._den, self._floor, out=self._den)
        np.divide(a, self._den, out=out)
        return out

    def count_guard(self, s: np.ndarray) -> None:
        """Count a guard event for every switched coordinate with |s| ≥ ε (once per step)."""
        np.abs(s, out=self._abs)
        np.greater_equal(self._abs, self.eps, out=self._outside)
        if not self.all_switched:
            self._outside &= self.switched
        if self._outside.any():
            self.guard_events += self._outside

    def reset(self) -> None:
        """Back to phase 1 everywhere, with no switch time and no events."""
        self.switched[:] = False
        self.any_switched = self.all_switched = False
        self.switch_time[:] = np.nan
        self.guard_events[:] = 0
