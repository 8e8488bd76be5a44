"""What every plant is: the interface the sampled-data loop drives, and what all plants share.

:class:`Plant` is what :func:`tsmc.simulate` asks of a physics engine: built for a run
(:meth:`Plant.for_run`, which also chooses its integrator steps per control period and warns
about the run before it starts), it holds the actuator torque of a control period
(:meth:`Plant.hold`, zero-order hold) and integrates over the period (:meth:`Plant.advance`).
tsmc's own RK4 plant on Pinocchio (:class:`.rk4.RK4Plant`) and MuJoCo
(:class:`.mujoco.MujocoPlant`) implement it; :data:`tsmc.simulation.plants.ENGINES` names
them for ``Scenario.plant``.

Both read a scenario's model mismatch and actuators the same way: :func:`moving_bodies` and
:func:`link_scales` (``Scenario.link_mass_scale``), :func:`actuator_limits`
(``Scenario.torque_limit``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pinocchio as pin

from ...exceptions import InvalidInputError

if TYPE_CHECKING:
    from ...robots.robot import Robot
    from ..scenario import Scenario

__all__ = ["Plant", "actuator_limits", "link_scales", "moving_bodies"]


class Plant(ABC):
    """A physics engine as the plant of a closed-loop run, in the controller's coordinates.

    The state lives in the plant: :meth:`start` sets it, :meth:`hold` holds the actuator
    torque of a control period, :meth:`advance` integrates over the period (with the torque
    last held) and returns the new state. States are Pinocchio's (the controller's model:
    ``(cos, sin)`` of a continuous joint), torques generalized forces of every DoF (nv,).

    Attributes:
        engine: the engine's name, a key of :data:`tsmc.simulation.plants.ENGINES`
            (``Scenario.plant``).
        name: the plant as a result records it (:attr:`SimulationResult.plant`).
        divergence_report: what a flag of :meth:`advance` on a state that passes the loop's
            exact test (finite, no joint faster than ``Scenario.max_speed``) means: None if
            the flag is only a hint (the run goes on), else the engine's own report of the
            step (the run then stops, diverged, with this message).
    """

    engine: ClassVar[str]
    name: str
    divergence_report: ClassVar[str | None] = None

    @classmethod
    def check(cls, scenario: Scenario) -> None:
        """Refuse a scenario this engine cannot be the plant of, before anything is built.

        Raises:
            InvalidInputError: naming the scenario's field (none by default).
        """
        return None

    @classmethod
    @abstractmethod
    def for_run(
        cls,
        scenario: Scenario,
        robot: Robot,
        actuated: np.ndarray,
        *,
        q0: np.ndarray,
        dt: float,
        substeps: int | None,
        backend: str,
    ) -> tuple[Plant, int]:
        """The plant of a run, and its integrator steps per control period.

        Warns, before the run starts, about what will make it slow or hard to control.

        Args:
            scenario: the plant's description.
            robot: the controller's robot, of which the plant is a copy with the scenario's
                model mismatch.
            actuated: the velocity indices of the actuated joints.
            q0: the initial configuration.
            dt: the control period [s].
            substeps: the integrator steps per control period; None: the engine's choice.
            backend: the controller's backend (``"numba"`` or ``"python"``), for a plant that
                can follow it.

        Returns:
            ``(plant, substeps)``.
        """

    @abstractmethod
    def start(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Set the state (copied)."""

    @property
    @abstractmethod
    def q(self) -> np.ndarray:
        """The configuration (a new array)."""

    @property
    @abstractmethod
    def dq(self) -> np.ndarray:
        """The velocity (a new array)."""

    @abstractmethod
    def hold(self, tau_act: np.ndarray, clip: bool = True) -> np.ndarray:
        """Hold the actuator torques ``tau_act`` (nv,) over the next :meth:`advance`.

        Clipped at the effort limits if the plant has them (and ``clip``). Returns the torque
        held, valid until the next call.
        """

    @abstractmethod
    def advance(self, t: float, dt: float, substeps: int) -> tuple[np.ndarray, np.ndarray, bool]:
        """Integrate from ``t`` over ``dt`` in ``substeps`` steps, the torque held.

        Returns:
            The new ``(q, dq)`` (new arrays), and whether the state may have diverged (the
            loop then tests it; see :attr:`divergence_report`).
        """

    @abstractmethod
    def integrate(self, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
        """The configuration q ⊕ h v in the controller's coordinates (a new array)."""


def moving_bodies(model: pin.Model) -> tuple[str, ...]:
    """The name of each joint's body (its URDF child link), in joint order.

    The bodies a joint moves with nothing between them: Pinocchio holds their inertia as one
    (the joint's), the links welded to it by fixed joints included.
    """
    names = []
    for j in range(1, model.njoints):
        body = next(
            (f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j),
            model.names[j],
        )
        names.append(body)
    return tuple(names)


def link_scales(model: pin.Model, scales: Mapping[str, float] | None) -> dict[int, float]:
    """``Scenario.link_mass_scale`` checked: ``{joint index: factor}``.

    Raises:
        InvalidInputError: a name that is not one of :func:`moving_bodies` (they are listed),
            or a factor that is not a finite number > 0.
    """
    if not scales:
        return {}
    bodies = moving_bodies(model)
    found = {}
    for name, value in dict(scales).items():
        if name not in bodies:
            raise InvalidInputError(
                "link_mass_scale",
                f"{name!r} is not a moving body of {model.name or 'the robot'}; its moving "
                f"bodies: {', '.join(bodies)}",
            )
        factor = float(value)
        if not (math.isfinite(factor) and factor > 0):
            raise InvalidInputError(
                "link_mass_scale", f"the factor of {name!r} must be > 0, got {value}"
            )
        found[bodies.index(name) + 1] = factor
    return found


def actuator_limits(robot: Robot, actuated: np.ndarray) -> np.ndarray:
    """The URDF effort limits of the actuated joints, inf where a joint has none (0 or inf)."""
    limits = robot.effort_limit[actuated]
    return np.where(np.isfinite(limits) & (limits > 0), limits, np.inf)
