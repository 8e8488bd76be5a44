"""Task-space scenarios: a frame of the robot on a circle (issue 27).

``panda-cartesian`` is the panda's hand on a circle of 0.1 m radius at 0.5 Hz in a horizontal
plane, its orientation held, under panda-tracking's mismatch; :func:`frame_tracking` makes the
same kind of task for any fixed-base arm: its tool (or any frame) on a small circle about a
well-conditioned configuration, so that the damped inverse stays exact.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..control.task import KINDS, FrameTask
from ..exceptions import InvalidInputError
from ..robots.robot import Robot, load_robot
from .scenario import Payload, Scenario
from .trajectories import FrameCircle

__all__ = ["PANDA_READY", "frame_tracking", "panda_cartesian"]

PANDA_READY = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
"""The panda's ready configuration: its hand's pose Jacobian has σ_min ≈ 0.22 there."""

TASK_GAINS = {"*": {"lam": 10.0, "eps": 0.01}}
"""Gains per task coordinate: λ = 10 /s; the barrier's ε = 0.01 (m/s, rad/s): on
panda-cartesian its default 0.2 leaves 9.5e-5 m and 1.1e-3 rad, 0.02 9.6e-6 m and 1.1e-4 rad,
0.01 5.0e-6 m and 5.6e-5 rad (HF 1e-13; each with a few guard events: TDE's residual)."""


def panda_cartesian() -> Scenario:
    """The panda's hand on a circle, orientation held, under panda-tracking's mismatch."""
    from .scenarios import _PANDA_WOBBLE_COS, _PANDA_WOBBLE_SIN

    robot = load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
    q0 = np.array(PANDA_READY)
    start = FrameTask(robot, kind="pose").placement(q0)
    wobble_sin, wobble_cos = _PANDA_WOBBLE_SIN[:7], _PANDA_WOBBLE_COS[:7]

    def disturbance(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return wobble_sin * math.sin(2.0 * t) + wobble_cos * math.cos(2.0 * t)

    return Scenario(
        name="panda-cartesian",
        robot=robot,
        reference=FrameCircle.through(start.translation, 0.1, 0.5, rotation=start.rotation),
        q0=q0,
        duration=10.0,
        frame="panda_hand_tcp",
        task_kind="pose",
        gains=TASK_GAINS,
        controller_options={"discretization": "implicit", "estimator": "tde"},
        disturbance=disturbance,
        payload=Payload(1.0, "panda_joint7", (0.0, 0.0, 0.1)),
        torque_limit=True,
        tracking_tol=1e-3,
        description=(
            "The Franka Panda's hand (panda_hand_tcp, fingers locked) on a circle of 0.1 m "
            "radius at 0.5 Hz in a horizontal plane, its orientation held, from the ready "
            "configuration (σ_min of the pose Jacobian 0.22: no damping), under "
            "panda-tracking's mismatch: a 1 kg payload the controller does not know and a "
            "sinusoidal disturbance of ~1 % of the effort limits. Task-space "
            "(TaskSpaceController), implicit + TDE; errors in m and rad, tracking within 1 mm."
        ),
    )


def frame_tracking(
    robot: str | Robot,
    frame: str | None = None,
    *,
    kind: str = "position",
    radius: float | None = None,
    frequency: float = 0.5,
    duration: float = 10.0,
    seed: int = 0,
) -> Scenario:
    """A default task-space task for any fixed-base arm: a frame on a circle inside its reach.

    The start is the best-conditioned of 200 random configurations within the joint limits
    (the largest smallest singular value of the frame's task Jacobian; the neutral one is
    often a singularity), and the circle is small (``radius``: default 5 % of the frame's
    distance from the base, at most 0.05 m) in the horizontal plane through the frame — or, for
    an arm whose frame moves in a plane only (a position Jacobian of rank 2), in that plane, a
    position task on its two axes. The posture is held in the null space. What was chosen is
    in the description.

    Args:
        robot: anything :func:`tsmc.load_robot` accepts.
        frame: the frame; default the tool frame on the last joint (:class:`FrameTask`).
        kind: ``"position"`` or ``"pose"`` (its orientation held).
        radius: the circle's radius [m].
        frequency: its frequency [Hz].
        duration: simulated time [s].
        seed: of the random configurations.

    Raises:
        InvalidInputError: (``kind``, ``radius``, ``frequency``) out of range; (``frame``) a
            frame the robot lacks.
    """
    robot = load_robot(robot)
    if kind not in KINDS:
        raise InvalidInputError("kind", f"expected 'position' or 'pose', got {kind!r}")
    for name, value in (("radius", radius), ("frequency", frequency)):
        if value is not None and not (
            isinstance(value, int | float) and math.isfinite(value) and value > 0
        ):
            raise InvalidInputError(name, f"expected a number > 0, got {value!r}")
    probe = FrameTask(robot, frame)
    if kind == "pose" and robot.nv < 6:
        raise InvalidInputError(
            "kind", f"a pose has 6 coordinates and {robot.name} {robot.nv} DoFs: give 'position'"
        )
    axes = _plane_axes(probe, robot)
    if axes is not None and kind == "pose":
        raise InvalidInputError(
            "kind", f"{probe.frame} moves in the {axes} plane only: a pose task is singular"
        )
    task = FrameTask(robot, probe.frame, kind, axes)
    q0, sigma = _best_conditioned(task, robot, seed)
    start = task.placement(q0)
    reach = float(np.linalg.norm(start.translation))
    r = radius if radius is not None else min(0.05, 0.05 * max(reach, 0.2))
    u, w = (np.array([1.0, 0, 0]), np.array([0, 1.0, 0])) if axes is None else _plane(axes)
    rotation = start.rotation if kind == "pose" else None
    plane = "horizontal" if axes is None else axes
    return Scenario(
        name=f"{robot.name}-frame-tracking",
        robot=robot,
        reference=FrameCircle.through(start.translation, r, frequency, u=u, w=w, rotation=rotation),
        q0=q0,
        duration=duration,
        frame=task.frame,
        task_kind=kind,
        task_axes=axes,
        gains=TASK_GAINS,
        controller_options={
            "discretization": "implicit",
            "estimator": "tde",
            "coulomb_from": "reference",
        },
        torque_limit=True,
        tracking_tol=1e-3,
        description=(
            f"A default task-space task on {robot.name}: {task.frame}'s "
            f"{'pose (orientation held)' if kind == 'pose' else 'position'} on a circle of "
            f"{r:.3g} m radius at {frequency:g} Hz in the {plane} plane, from the best-"
            f"conditioned of 200 random configurations (σ_min of the task Jacobian {sigma:.3g}, "
            "above the damping's threshold 0.2 if it is), URDF friction, implicit + TDE."
        ),
    )


def _plane_axes(task: FrameTask, robot: Robot) -> str | None:
    """The two world axes a planar arm's frame moves in, or None for a spatial arm."""
    rng = np.random.default_rng(1)
    samples = [task.jacobian(robot.random_configuration(rng))[:3] for _ in range(5)]
    if max(np.linalg.matrix_rank(J, tol=1e-9) for J in samples) >= 3:
        return None
    reach = np.max([np.abs(J).max(axis=1) for J in samples], axis=0)  # per world axis
    still = int(np.argmin(reach))
    return "".join(a for i, a in enumerate("xyz") if i != still)


def _plane(axes: str) -> tuple[np.ndarray, np.ndarray]:
    basis = np.eye(3)
    return basis["xyz".index(axes[0])], basis["xyz".index(axes[1])]


def _best_conditioned(task: FrameTask, robot: Robot, seed: int) -> tuple[np.ndarray, float]:
    """The configuration of largest σ_min(J) among 200 random ones (and the neutral)."""
    rng = np.random.default_rng(seed)
    best, best_sigma = pin.neutral(robot.model), -1.0
    for k in range(201):
        q = best if k == 0 else robot.random_configuration(rng)
        sigma = float(np.linalg.svd(task.jacobian(q), compute_uv=False)[-1])
        if sigma > best_sigma:
            best, best_sigma = q, sigma
    return best, best_sigma
