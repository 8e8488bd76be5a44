r"""Reference trajectories: callables ``t -> (qd, dqd, ddqd)``.

A reference gives, at time t, a configuration (nq,) and its velocity and acceleration (nv,);
a task scenario's (``Scenario.frame``), the frame's target — a position (3,) or a pose
(``pin.SE3``) — and its velocity and acceleration in ``LOCAL_WORLD_ALIGNED`` (3, or 6:
linear, then angular), as :class:`FrameCircle` does.
Configurations are built with ``pin.integrate`` so that they stay valid on robots with
continuous joints (nq != nv).

A reference may also have a ``sample(times)`` method that gives the reference at many times at
once, as arrays whose row k is what the call at ``times[k]`` returns: :func:`tsmc.simulate`
then samples it once for the whole run instead of calling it every control period (about
3 µs a call for a sinusoid: a tenth of a small arm's simulated period).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from ..robots.robot import Robot

__all__ = ["FrameCircle", "JointSinusoid"]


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
        rate, acceleration = self._coefficients  # a ω and −a ω², the same numbers every call
        angle = np.multiply(self.omega, t) + self.phase
        sin, cos = np.sin(angle), np.cos(angle)
        qd = pin.integrate(self.model, self.center, self.amplitude * sin)
        return qd, rate * cos, acceleration * sin

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at each of ``times`` [s]: ``(qd, dqd, ddqd)`` of shapes (n, nq), (n, nv).

        Row k is ``self(times[k])``, by the same arithmetic.
        """
        t = np.asarray(times, dtype=float).reshape(-1, 1)
        shape = (len(t), self.model.nv)
        rate, acceleration = self._coefficients
        angle = np.multiply(self.omega, t) + self.phase
        sin, cos = np.sin(angle), np.cos(angle)
        delta = np.broadcast_to(self.amplitude * sin, shape)
        if self._vector_space:  # q ⊕ δ is q + δ, as pin.integrate computes it
            qd = self.center + delta
        else:
            qd = np.array([pin.integrate(self.model, self.center, d) for d in delta])
            qd = qd.reshape(len(t), self.model.nq)
        return (
            qd,
            np.broadcast_to(rate * cos, shape).copy(),
            np.broadcast_to(acceleration * sin, shape).copy(),
        )

    @cached_property
    def _coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        # Computed once: in a 1 kHz loop each numpy call on a small vector costs 0.3 µs.
        return self.amplitude * self.omega, -self.amplitude * np.square(self.omega)

    @cached_property
    def _vector_space(self) -> bool:
        return Robot(name="", model=self.model, source="").is_euclidean


@dataclass(frozen=True, eq=False)
class FrameCircle:
    r"""A frame's target on a circle at constant speed, its orientation held.

    .. math:: p_d(t) = c + r(\cos(\omega t + \varphi)\,u + \sin(\omega t + \varphi)\,w),
              \quad \omega = 2\pi f

    with u, w the circle's plane (orthonormal), and its derivatives; with ``rotation`` a pose
    (``pin.SE3`` of that rotation), spatial velocity and acceleration (6,) with zero angular
    parts, else a position (3,).

    Attributes:
        center: c [m] (3,).
        radius: r [m].
        frequency: f [Hz].
        u: the first axis of the plane (3,); default x.
        w: the second (3,), orthogonal to u; default y (a horizontal circle).
        phase: φ [rad]; default 0: the circle starts at c + r u (see :meth:`through`).
        rotation: the held orientation (3, 3), or None for a position target.
    """

    center: np.ndarray
    radius: float
    frequency: float
    u: np.ndarray = (1.0, 0.0, 0.0)
    w: np.ndarray = (0.0, 1.0, 0.0)
    phase: float = 0.0
    rotation: np.ndarray | None = None

    def __call__(self, t: float):
        """The target at time ``t`` [s]: ``(p_d or X_d, ẋ_d, ẍ_d)``."""
        omega = 2.0 * np.pi * self.frequency
        angle = omega * t + self.phase
        c, s = np.cos(angle), np.sin(angle)
        u, w = np.asarray(self.u, float), np.asarray(self.w, float)
        r = self.radius
        p = np.asarray(self.center, float) + r * (c * u + s * w)
        v = r * omega * (-s * u + c * w)
        a = -(omega**2) * r * (c * u + s * w)
        if self.rotation is None:
            return p, v, a
        zero = np.zeros(3)
        return pin.SE3(np.asarray(self.rotation, float), p), np.r_[v, zero], np.r_[a, zero]

    @classmethod
    def through(cls, start: np.ndarray, radius: float, frequency: float, **kwargs) -> FrameCircle:
        """The circle that starts (t = 0) at ``start`` going along w, its centre at start − r u."""
        u = np.asarray(kwargs.get("u", (1.0, 0.0, 0.0)), float)
        center = np.asarray(start, float) - radius * u
        return cls(center=center, radius=radius, frequency=frequency, **kwargs)
