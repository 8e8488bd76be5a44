r"""Reaching terms: what drives the sliding variable s to zero.

Every law commands :math:`v = \ddot q_d - \lambda \dot e - \rho(s) - \dots`, so that on the nominal
model :math:`\dot s = -\rho(s) + d`. A reaching term is the :math:`\rho(s)` of one law; each class
here is one term, with the equation it comes from. A new reaching law is one more class with
``__call__(s, out)`` (the term, no state change), ``commit(s, dt)`` (advance its state, if
any, once the step's torque is accepted) and ``reset()``.

``sig(s, p) = |s|^p sgn(s)`` is the real, sign-keeping reading of the paper's powers of s with
odd-integer ratios (``np.power`` of a negative base would give NaN).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PowerRate", "Saturation", "Sign", "SuperTwisting", "sig"]


def sig(s: np.ndarray, p: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    r""":math:`\operatorname{sig}(s)^p = |s|^p \operatorname{sgn}(s)`, elementwise (0 at s = 0)."""
    out = np.abs(s, out=out)
    np.power(out, p, out=out)
    np.copysign(out, s, out=out)
    return out


class PowerRate:
    r"""The terminal reaching term of eq. (7): :math:`\rho(s) = k\,\operatorname{sig}(s)^r`.

    With :math:`k = \mu n / (\eta m)` and :math:`r = b + 1 - m/n` (eqs. 10-11): the
    Lyapunov function :math:`V = \eta |s|^{m/n}` then decreases as
    :math:`\dot V = -\mu |s|^b`. The nominal reaching :math:`\dot s = -k\,\operatorname{sig}(s)^r`
    takes :math:`t_r = |s(0)|^{1-r} / (k (1 - r))` when :math:`0 < r < 1` (finite time; needs
    :math:`b < m/n`), and is only asymptotic for :math:`r \ge 1`.

    Args:
        k: :math:`\mu n / (\eta m)`, per coordinate [rad^(1-r) s^(r-2)].
        r: :math:`b + 1 - m/n`, per coordinate, > 0 [-].
    """

    def __init__(self, k: np.ndarray, r: np.ndarray) -> None:
        self.k = k
        self.r = r

    def __call__(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ρ(s) into ``out`` and return it."""
        sig(s, self.r, out=out)
        out *= self.k
        return out

    def commit(self, s: np.ndarray, dt: float) -> None:
        """Stateless: nothing to advance."""

    def reset(self) -> None:
        """Stateless: nothing to reset."""


class Sign:
    r"""Classical sliding mode: :math:`\rho(s) = K \operatorname{sgn}(s)` (sgn(0) = 0).

    Args:
        K: switching gain, > the disturbance bound, per coordinate [rad/s²].
    """

    def __init__(self, K: np.ndarray) -> None:
        self.K = K

    def __call__(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ρ(s) into ``out`` and return it."""
        np.sign(s, out=out)
        out *= self.K
        return out

    def commit(self, s: np.ndarray, dt: float) -> None:
        """Stateless: nothing to advance."""

    def reset(self) -> None:
        """Stateless: nothing to reset."""


class Saturation:
    r"""Boundary-layer sliding mode: :math:`\rho(s) = K \operatorname{sat}(s / \phi)`.

    Inside the layer :math:`|s| < \phi` the term is linear (gain :math:`K/\phi`), which removes
    chattering at the price of a residual :math:`|s| \lesssim \phi D / K`.

    Args:
        K: gain outside the layer, per coordinate [rad/s²].
        phi: layer half-width φ, per coordinate, > 0 [rad/s].
    """

    def __init__(self, K: np.ndarray, phi: np.ndarray) -> None:
        self.K = K
        self.phi = phi

    def __call__(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ρ(s) into ``out`` and return it."""
        np.divide(s, self.phi, out=out)
        np.clip(out, -1.0, 1.0, out=out)
        out *= self.K
        return out

    def commit(self, s: np.ndarray, dt: float) -> None:
        """Stateless: nothing to advance."""

    def reset(self) -> None:
        """Stateless: nothing to reset."""


class SuperTwisting:
    r"""The super-twisting algorithm (Levant 1993; Moreno and Osorio 2012).

    .. math:: \rho(s) = k_1 |s|^{1/2} \operatorname{sgn}(s) - z, \qquad
              \dot z = -k_2 \operatorname{sgn}(s)

    A second-order sliding mode: the control is continuous (the discontinuity is in
    :math:`\dot z`), and :math:`s = \dot s = 0` is reached in finite time against a
    disturbance whose derivative is bounded by L if, e.g., :math:`k_1 = 1.5\sqrt{L}`,
    :math:`k_2 = 1.1 L`. ``z`` is integrated with explicit Euler over each period ``dt``.

    Args:
        k1: gain of the :math:`|s|^{1/2}` term, per coordinate [rad^(1/2) s^(-3/2)].
        k2: gain of the integral term, per coordinate [rad/s³].
    """

    def __init__(self, k1: np.ndarray, k2: np.ndarray) -> None:
        self.k1 = k1
        self.k2 = k2
        self.z = np.zeros(np.shape(k1))
        self._sign = np.zeros(np.shape(k1))

    def __call__(self, s: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ρ(s) into ``out``, with the z of this sample."""
        sig(s, 0.5, out=out)
        out *= self.k1
        out -= self.z
        return out

    def commit(self, s: np.ndarray, dt: float) -> None:
        r"""Advance z by ``dt``: :math:`z \mathrel{-}= dt\,k_2 \operatorname{sgn}(s)`."""
        np.sign(s, out=self._sign)
        self._sign *= self.k2
        self._sign *= dt
        self.z -= self._sign

    def reset(self) -> None:
        """Set the integral state z back to zero."""
        self.z[:] = 0.0
