"""The scenario of a closed-loop run: everything it needs except the law.

A :class:`Scenario` names the robot, the plant (its engine, model mismatch, friction, springs,
disturbance, actuators and their drives), the task (reference, initial state), the sensors
(noise, encoders), the timing and the metric window; :func:`tsmc.simulate` runs a law on it. A
:class:`Payload` is a point mass the plant carries and the controller does not know of. The
drives between the controller and the plant (``delay``, ``rate_limit``, ``torque_limit``) are
:mod:`tsmc.simulation.drives`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..control.laws import Law, gain_names
from ..robots.robot import Robot

__all__ = ["Disturbance", "Payload", "Reference", "Scenario"]

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""``t -> (qd, dqd, ddqd)``: the reference configuration, velocity and acceleration at t."""

Disturbance = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
"""``(t, q, dq) -> (nv,)``: an external generalized force on the plant [N m]."""


@dataclass(frozen=True)
class Payload:
    """A point mass rigidly attached to a joint's body, in the plant only (model mismatch).

    Attributes:
        mass: the payload's mass [kg].
        joint: the joint whose body carries it (None: the last joint of the model).
        position: its position in that joint's frame [m].
    """

    mass: float
    joint: str | None = None
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Scenario:
    r"""Everything a closed-loop run needs except the law: robot, plant, task, timing, gains.

    Attributes:
        name: the scenario's name.
        robot: the controller's (nominal) robot: anything :func:`tsmc.load_robot` accepts.
        reference: ``t -> (qd, dqd, ddqd)``; for an underactuated robot a full configuration
            of which the output joints are tracked. None: hold ``q0``. A reference with a
            ``sample(times)`` method (:class:`tsmc.JointSinusoid`) is sampled once, at every
            control instant, before the run (see :mod:`tsmc.trajectories`).
        q0: initial configuration (nq,); None: the neutral configuration.
        dq0: initial velocity (nv,); None: zero.
        duration: simulated time [s].
        known: what the controller compensates (see :class:`tsmc.TSMCController`).
        gains: per-law gain overrides, ``{law: {gain: value}}``; ``"*"`` applies to every
            law that has that gain.
        controller_options: other keyword arguments of :class:`tsmc.TSMCController`
            (``coulomb_from``, ``saturate``, ``printed_lambda``, ``singular_tol``, ...; see
            :func:`controller_option_names`); those given to :func:`simulate` override them.
        actuated: actuated joint names (underactuated robots), with ``outputs``.
        outputs: controlled joint names (underactuated robots), with ``actuated``.
        frame: a frame of the robot: the run is a task-space one
            (:class:`tsmc.TaskSpaceController` on ``tsmc.FrameTask(robot, frame, task_kind,
            task_axes)``), its ``reference`` the frame's target ``t -> (x_d, ẋ_d, ẍ_d)`` (a
            position (3,) or a ``pin.SE3``; velocities in ``LOCAL_WORLD_ALIGNED``), its
            metrics in m and rad. None: a joint-space run.
        task_kind: ``"position"`` or ``"pose"``, with ``frame``.
        task_axes: the world axes of a position task (``"xz"``), with ``frame``; None: all.
        disturbance: external generalized force ``(t, q, dq) -> (nv,)`` on the plant [N m],
            evaluated at every RK4 stage; ``q`` and ``dq`` are read-only views of the stage's
            state, valid during the call (copy them to keep them).
        friction: whether the plant has the URDF's viscous and Coulomb friction.
        stiffness: passive spring per DoF on the plant, :math:`-K q` [N m/rad] (robots
            without continuous joints only); unknown to the controller unless its
            ``known_forces`` include it (``controller_options={"known_forces":
            tsmc.JointSpring(K)}``).
        input_gain: :math:`\kappa`, per actuated input: the plant's torque is
            :math:`\kappa u`. The controller's torque is divided by it, so ``u`` is in the
            input's own units (the pendulum's volts).
        input_unit: the unit of ``u`` for reports and figures.
        mass_scale: every body's mass and inertia in the plant, times this (model mismatch).
        link_mass_scale: per moving body (a joint's child link, see
            :func:`tsmc.simulation.plants.base.moving_bodies`), a factor on its mass and
            inertia in the plant only, the links welded to it by fixed joints included, on top
            of ``mass_scale`` (model mismatch body by body, as a Monte-Carlo study draws it);
            None: none.
        payload: a point mass added to the plant only (model mismatch).
        noise_q: standard deviation of the noise on the measured q [rad].
        noise_dq: standard deviation of the noise on the measured dq [rad/s].
        encoder_resolution: position encoders: the size of one count [rad, or m for a
            prismatic joint], a scalar or one value per joint; None: no quantisation. The
            measured configuration (after ``noise_q``, which models what moves the angle the
            encoder reads: vibration, compliance, runout) is rounded to whole counts,
            ``round(q / res) * res``, so every reading is on the encoder's grid; a continuous
            joint's angle ``atan2(sin, cos)`` is rounded the same way. Velocities are not
            quantised (``noise_dq`` models their sensor). Every joint must have one DoF.
        velocity: how the measured velocity is made: ``"sensor"`` (default: the plant's q̇
            plus ``noise_dq``) or ``"difference"``: the backward difference of the measured
            configuration over one period, :math:`(q_k \ominus q_{k-1})/T` of the readings
            (after noise and encoders; zero at the first sample), what a drive without a
            tachometer reports (with 17-bit encoders at 1 kHz a count is 0.048 rad/s). A
            controller whose estimator provides the velocity (``estimator="eso"``,
            ``velocity_filter="levant"``) does not use it (see :mod:`tsmc.simulation.sensors`).
        seed: seed of the noise.
        torque_limit: clip the plant's actuator torques at the URDF effort limits.
        delay: the drives' computation delay, whole control periods (an int >= 0): the
            command computed from the sample at t_k is held by the plant from t_{k+d}, over
            [t_{k+d}, t_{k+d+1}). Before the first command can arrive (periods 0 … d−1) the
            drives apply the controller's holding torque at the initial state (what held the
            arm before it started; ``TSMCController(delay=d)`` assumes the same). The
            controller compensates a delay only if told (its ``delay`` option, in
            ``controller_options``). See
            :mod:`tsmc.simulation.drives`.
        rate_limit: the drives' torque-rate limit, in u's units per second (N m/s; N/s for a
            prismatic joint), a scalar or one value per actuated input, each > 0 (inf: none);
            None: none. The applied command moves by at most ``rate_limit · T`` per period
            from the one applied before (the first from the holding torque), then the effort clip
            (``torque_limit``). The run's commanded rate is judged against it
            (:meth:`SimulationResult.rate_ratio`, :attr:`~SimulationResult.within_limits`);
            the controller keeps its commands within it only if told (its ``rate_limit``
            option).
        rated_limits: whether the URDF's effort limits are the actuators' ratings, against
            which a run's commanded torque is judged (:attr:`SimulationResult.within_limits`).
            False for a model whose limits are placeholders (the paper states none for its
            two robots): the result then records no limits.
        control_rate: controller rate [Hz].
        substeps: the plant's integrator steps per control period (RK4 steps on tsmc's
            plant, MuJoCo steps on MuJoCo's); None: the engine's choice (RK4: enough for the
            plant's fastest passive mode, see
            :func:`tsmc.simulation.plants.steps.stable_substeps`).
        window_start: start of the metric window [s].
        settle_tol: tolerance of the settling time [rad].
        tracking_tol: the largest |e| over the metric window for the run to count as
            tracking (its verdict, see :attr:`SimulationResult.verdict`) [rad, or m for a
            prismatic joint]; None: ``settle_tol``.
        plant: the physics engine of the plant: ``"pinocchio"`` (tsmc's own: ABA and RK4) or
            ``"mujoco"`` (:mod:`tsmc.mujoco`, the optional extra ``pin-tsmc[mujoco]``).
        mjcf: with ``plant="mujoco"``, the user's own MJCF file as the plant (the controller
            keeps the URDF model); None: MuJoCo compiles the robot's URDF.
        joint_map: ``{urdf_joint: mjcf_joint}`` for an MJCF whose joint names differ (joints
            not in it keep their names).
        joint_limits: MuJoCo's joint limits on (a real arm's hard stops); off by default, as
            tsmc's own plant has none.
        max_speed: a joint faster than this means the run diverged [rad/s].
        description: one paragraph for reports.
    """

    name: str
    robot: str | Robot
    reference: Reference | None = None
    q0: np.ndarray | None = None
    dq0: np.ndarray | None = None
    duration: float = 10.0
    known: frozenset[str] | None = None
    gains: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    controller_options: Mapping[str, Any] = field(default_factory=dict)
    actuated: tuple[str, ...] | None = None
    outputs: tuple[str, ...] | None = None
    frame: str | None = None
    task_kind: str = "position"
    task_axes: str | None = None
    disturbance: Disturbance | None = None
    friction: bool = True
    stiffness: np.ndarray | None = None
    input_gain: np.ndarray | None = None
    input_unit: str = "N m"
    mass_scale: float = 1.0
    link_mass_scale: Mapping[str, float] | None = None
    payload: Payload | None = None
    noise_q: float = 0.0
    noise_dq: float = 0.0
    encoder_resolution: float | np.ndarray | tuple[float, ...] | None = None
    velocity: str = "sensor"
    seed: int = 0
    torque_limit: bool = False
    delay: int = 0
    rate_limit: float | np.ndarray | tuple[float, ...] | None = None
    rated_limits: bool = True
    control_rate: float = 1000.0
    substeps: int | None = None
    window_start: float = 2.0
    settle_tol: float = 0.01
    tracking_tol: float | None = None
    plant: str = "pinocchio"
    mjcf: str | Path | None = None
    joint_map: Mapping[str, str] | None = None
    joint_limits: bool = False
    max_speed: float = 1000.0
    description: str = ""

    def gains_for(self, law: str | Law) -> dict[str, Any]:
        """The gains this scenario sets for ``law`` (``"*"`` entries the law has, then its own).

        None for a law object: its gains are its own.
        """
        if isinstance(law, Law):
            return {}
        names = gain_names(law)
        common = {k: v for k, v in self.gains.get("*", {}).items() if k in names}
        return {**common, **self.gains.get(law, {})}

    def with_options(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``duration``, ``control_rate``, ...)."""
        return replace(self, **changes)
