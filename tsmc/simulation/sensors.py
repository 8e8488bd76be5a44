r"""What the controller measures of the plant's state: sensor noise, encoders, the velocity.

The plant's state is never changed by its measurement. Noise (``Scenario.noise_q``,
``noise_dq``, drawn from one generator seeded by ``Scenario.seed``: the q noise of a sample,
then its dq noise) is added to what the controller sees; position encoders
(``Scenario.encoder_resolution``) then round the measured configuration to whole counts.
The velocity is a sensor's (``Scenario.velocity = "sensor"``: the plant's q̇ plus
``noise_dq``) or, as most drives without a tachometer report it, the backward difference of
the measured configuration over one period (``"difference"``:
:math:`(q_k \ominus q_{k-1})/T` of the readings, zero at the first sample, which has no
reading before it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, did_you_mean

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["VELOCITIES", "Encoders", "Sensors"]

VELOCITIES = ("sensor", "difference")
"""``Scenario.velocity``: a velocity sensor's reading, or the difference of the positions."""


class Encoders:
    """Position encoders: the measured configuration rounded to whole counts.

    A coordinate of a 1-DoF joint with nq = 1 (revolute, prismatic) becomes
    ``round(q / res) * res``; a continuous joint's (cos θ, sin θ) becomes that of θ so rounded,
    θ = atan2(sin, cos). Joints of more than one DoF are refused.

    Args:
        model: the controller's model.
        resolution: the size of one count [rad, or m for a prismatic joint], a scalar or one
            per joint (``Scenario.encoder_resolution``).

    Raises:
        InvalidInputError: (``encoder_resolution``) a joint of more than one DoF, or sizes
            that are not finite numbers > 0, one or one per joint.
    """

    def __init__(
        self, model: pin.Model, resolution: float | np.ndarray | tuple[float, ...]
    ) -> None:
        joints = [model.joints[j] for j in range(1, model.njoints)]
        for j, joint in enumerate(joints, start=1):
            if joint.nv != 1:
                raise InvalidInputError(
                    "encoder_resolution",
                    f"joint {model.names[j]!r} has {joint.nv} DoFs: encoders are modelled on "
                    "1-DoF joints only",
                )
        try:
            res = np.array(resolution, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(
                "encoder_resolution", f"expected a size in rad per count, got {resolution!r}"
            ) from None
        n = len(joints)
        if res.ndim > 1 or (res.ndim == 1 and res.shape != (n,)):
            raise InvalidInputError(
                "encoder_resolution",
                f"expected a scalar or one value per joint ({n}), got shape {res.shape}",
            )
        if not (np.all(np.isfinite(res)) and np.all(res > 0)):
            raise InvalidInputError(
                "encoder_resolution",
                f"expected finite sizes > 0 (rad per count), got {res.tolist()}",
            )
        self.recorded: float | tuple[float, ...] = (
            float(res) if res.ndim == 0 else tuple(float(x) for x in res)
        )
        per_joint = np.broadcast_to(res, (n,))
        linear = [j for j, joint in enumerate(joints) if joint.nq == 1]
        self.index = np.array([joints[j].idx_q for j in linear], dtype=int)
        self.res = per_joint[linear].astype(float)
        self.every = len(linear) == model.nq  # every coordinate is an angle (or a length)
        # Continuous joints (nq = 2: cos θ, sin θ): their angle is quantised.
        self.angles = [
            (joint.idx_q, float(per_joint[j])) for j, joint in enumerate(joints) if joint.nq == 2
        ]

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """The reading of the encoders at ``q`` (a new array)."""
        if self.every:
            return np.round(q / self.res) * self.res
        out = q.copy()
        out[self.index] = np.round(q[self.index] / self.res) * self.res
        for i, res in self.angles:
            theta = round(math.atan2(q[i + 1], q[i]) / res) * res
            out[i], out[i + 1] = math.cos(theta), math.sin(theta)
        return out


class Sensors:
    """The measurement of a run: noise on q and dq, then the encoders.

    Args:
        model: the controller's model (its DoFs and joints).
        noise_q: standard deviation of the noise on the measured q [rad].
        noise_dq: standard deviation of the noise on the measured dq [rad/s].
        seed: seed of the noise's generator.
        encoders: the position encoders, or None.
        integrate: ``(q, v, h) -> q ⊕ h v``, the plant's (the q noise is a displacement).
        velocity: ``"sensor"`` or ``"difference"`` (see the module docstring).
        dt: the control period, the difference's [s].
    """

    def __init__(
        self,
        model: pin.Model,
        noise_q: float,
        noise_dq: float,
        seed: int,
        encoders: Encoders | None,
        integrate: Callable[[np.ndarray, np.ndarray, float], np.ndarray],
        velocity: str = "sensor",
        dt: float = 1e-3,
    ) -> None:
        self.nv = model.nv
        self.noise_q, self.noise_dq, self.encoders = noise_q, noise_dq, encoders
        self.rng = np.random.default_rng(seed)
        self.integrate = integrate
        self.velocity, self.dt = velocity, dt
        self.model = model
        self._previous: np.ndarray | None = None  # the last reading (velocity by difference)
        if velocity == "difference":
            self.read = self._read_difference  # type: ignore[method-assign]

    @classmethod
    def of(
        cls,
        scenario: Scenario,
        model: pin.Model,
        integrate: Callable[[np.ndarray, np.ndarray, float], np.ndarray],
        dt: float = 1e-3,
    ) -> Sensors | None:
        """The scenario's sensors at control period ``dt``; None if they are ideal.

        Raises:
            InvalidInputError: (``encoder_resolution``) see :class:`Encoders`; (``noise_q``,
                ``noise_dq``) not a finite standard deviation >= 0; (``velocity``) not one of
                :data:`VELOCITIES`; (``noise_dq``) given with ``velocity="difference"``, which
                has no velocity sensor.
        """
        for name in ("noise_q", "noise_dq"):
            value = getattr(scenario, name)
            try:
                valid = math.isfinite(float(value)) and float(value) >= 0.0
            except (TypeError, ValueError):
                valid = False
            if not valid:
                raise InvalidInputError(
                    name, f"expected a standard deviation, a finite number >= 0, got {value!r}"
                )
        velocity = getattr(scenario, "velocity", "sensor")
        if not (isinstance(velocity, str) and velocity in VELOCITIES):
            hint = did_you_mean(velocity, list(VELOCITIES))
            raise InvalidInputError(
                "velocity", f"expected one of {list(VELOCITIES)}, got {velocity!r}{hint}"
            )
        if velocity == "difference" and scenario.noise_dq:
            raise InvalidInputError(
                "noise_dq",
                "velocity='difference' has no velocity sensor to be noisy: the noise of the "
                "difference comes from the encoders (encoder_resolution) and noise_q",
            )
        resolution = scenario.encoder_resolution
        encoders = None if resolution is None else Encoders(model, resolution)
        if (
            encoders is None
            and not scenario.noise_q
            and not scenario.noise_dq
            and velocity == "sensor"
        ):
            return None
        return cls(
            model, scenario.noise_q, scenario.noise_dq, scenario.seed, encoders, integrate,
            velocity, dt,
        )  # fmt: skip

    def read(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller measures at the plant's state ``(q, dq)`` (never changed)."""
        q_meas, dq_meas = q, dq
        if self.noise_q:
            q_meas = self.integrate(q, self.rng.normal(0.0, self.noise_q, self.nv), 1.0)
        if self.noise_dq:
            dq_meas = dq + self.rng.normal(0.0, self.noise_dq, self.nv)
        if self.encoders is not None:
            q_meas = self.encoders(q_meas)
        return q_meas, dq_meas

    def _read_difference(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`read` with the velocity by difference of the readings (zero at first)."""
        q_meas, _ = Sensors.read(self, q, dq)
        previous, self._previous = self._previous, q_meas
        if previous is None:
            return q_meas, np.zeros(self.nv)
        # (on a revolute or prismatic joint pin.difference is q_k - q_{k-1} exactly)
        return q_meas, pin.difference(self.model, previous, q_meas) / self.dt
