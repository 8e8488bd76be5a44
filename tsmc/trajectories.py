r"""Reference trajectories: callables ``t -> (qd, dqd, ddqd)``.

A reference gives, at time t, a configuration (nq,) and its velocity and acceleration (nv,).
Configurations are built with ``pin.integrate`` so that they stay valid on robots with
continuous joints (nq != nv).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["JointSinusoid"]


@dataclass(frozen=True, eq=False)
class JointSinusoid:
    r"""Per-joint sinusoids about a centre configuration.

    .. math:: q_d(t) = q_c \oplus a \sin(\omega t + \varphi), \quad
              \dot q_d = a \omega \cos(\omega t + \varphi), \quad
              \ddot q_d = -a \omega^2 \sin(\omega t + \varphi)

    (per velocity coordinate; exact for revolute, prismatic and continuous joints).

    Attributes:
        model: the robot model (for ``pin.integrate``).
        center: :math:`q_c`, the centre configuration (nq,).
        amplitude: :math:`a`, per velocity coordinate (nv,) [rad].
        omega: :math:`\omega`, per velocity coordinate (nv,) or a scalar [rad/s].
        phase: :math:`\varphi`, per velocity coordinate (nv,) or a scalar [rad].
    """

    model: pin.Model
    center: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray | float = 1.0
    phase: np.ndarray | float = 0.0

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference ``(qd, dqd, ddqd)`` at time ``t`` [s]."""
        angle = np.multiply(self.omega, t) + self.phase
        sin, cos = np.sin(angle), np.cos(angle)
        delta = self.amplitude * sin
        qd = pin.integrate(self.model, self.center, delta)
        dqd = self.amplitude * self.omega * cos
        ddqd = -self.amplitude * np.square(self.omega) * sin
        return qd, dqd, ddqd
