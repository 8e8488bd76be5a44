"""Frame tasks' geometry (issue 27, part 1) against independent computations.

J against finite differences of the frame's placement, J̇q̇ against finite differences of J q̇
along a trajectory, the pose error against a rotation built by hand and against pin.log6, the
damped inverse's exactness away from singularities and its bound at one, the task unaffected
by the posture in the null space; bad input against the messages that name it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tsmc import InvalidInputError, load_robot
from tsmc.control.task import FrameTask, damped_inverse

FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="module")
def panda() -> FrameTask:
    return FrameTask(load_robot("panda", locked=FINGERS), kind="pose")


def state(task: FrameTask, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = task.robot.random_configuration(rng)
    return q, rng.normal(size=task.robot.nv), rng.normal(size=task.robot.nv)


def test_the_default_frame_is_the_tool_on_the_last_joint():
    assert FrameTask(load_robot("panda", locked=FINGERS)).frame == "panda_hand_tcp"
    assert FrameTask(load_robot("ur5")).frame == "tool0"
    assert FrameTask(load_robot("mobayen2021_3dof")).frame == "tool"


@pytest.mark.parametrize("seed", range(3))
def test_the_jacobian_is_the_derivative_of_the_frames_placement(panda, seed):
    q, v, _ = state(panda, seed)
    model, h = panda.robot.model, 1e-6
    plus = panda.placement(pin.integrate(model, q, h * v))
    minus = panda.placement(pin.integrate(model, q, -h * v))
    linear = (plus.translation - minus.translation) / (2 * h)
    angular = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)  # (world axes)
    np.testing.assert_allclose(panda.jacobian(q) @ v, np.concatenate([linear, angular]),
                               atol=1e-7)  # fmt: skip


@pytest.mark.parametrize("seed", range(3))
def test_the_drift_is_the_derivative_of_j_qdot_at_zero_acceleration(panda, seed):
    q, v, a = state(panda, seed)
    model, h = panda.robot.model, 1e-5

    def j_qdot(t: float) -> np.ndarray:  # along q(t) = q ⊕ (v t + a t²/2), q̇(t) = v + a t
        qt = pin.integrate(model, q, v * t + 0.5 * a * t * t)
        return panda.jacobian(qt) @ (v + a * t)

    derivative = (j_qdot(h) - j_qdot(-h)) / (2 * h)  # = J̇q̇ + J q̈
    np.testing.assert_allclose(panda.drift(q, v), derivative - panda.jacobian(q) @ a,
                               atol=1e-5)  # fmt: skip


def test_the_pose_error_is_the_rotation_built_by_hand_and_log6s_in_world_axes(panda):
    q, _, _ = state(panda)
    X = panda.placement(q)
    axis, angle = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5]), 0.3
    offset = np.array([0.01, -0.02, 0.03])
    # the target: the tool turned back by angle about its own axis, and moved by -offset
    Xd = pin.SE3(X.rotation @ pin.exp3(-angle * axis), X.translation - offset)
    e = panda.error(q, Xd)
    np.testing.assert_allclose(e[:3], offset, atol=1e-15)
    np.testing.assert_allclose(e[3:], angle * (X.rotation @ axis), atol=1e-12)
    log6 = pin.log6(Xd.inverse() * X)
    np.testing.assert_allclose(e[3:], Xd.rotation @ log6.angular, atol=1e-12)
    np.testing.assert_allclose(panda.error(q, Xd.homogeneous), e, atol=0)  # (a 4x4 too)


def test_the_damped_inverse_is_exact_away_from_a_singularity_and_bounded_at_one(panda):
    q, _, _ = state(panda)
    J = panda.jacobian(q)
    inverse = damped_inverse(J)
    assert inverse.damping == 0.0 and inverse.sigma_min > 0.05
    np.testing.assert_allclose(J @ inverse.pinv, np.eye(6), atol=1e-10)
    np.testing.assert_allclose(J @ inverse.null, 0.0, atol=1e-12)
    singular = J.copy()
    singular[5] = singular[4]  # two equal rows: rank 5
    at_singularity = damped_inverse(singular, threshold=0.05, max_damping=0.05)
    assert at_singularity.sigma_min < 1e-12
    assert at_singularity.damping == pytest.approx(0.05)
    # no singular value is amplified beyond 1 / (2 λ)
    assert np.linalg.norm(at_singularity.pinv, 2) <= 1 / (2 * 0.05) + 1e-9


def test_the_posture_moves_nothing_the_task_sees(panda):
    q, dq, _ = state(panda, 4)
    a_x = np.array([0.5, -0.2, 0.1, 1.0, 0.0, -0.5])
    rest = pin.neutral(panda.robot.model)
    qdd0 = panda.posture_acceleration(q, dq, rest, kp=100.0, kd=20.0)
    J, drift = panda.jacobian(q), panda.drift(q, dq)
    for posture in (None, qdd0, 10 * qdd0):
        qdd, _ = panda.joint_acceleration(q, dq, a_x, posture)
        np.testing.assert_allclose(J @ qdd + drift, a_x, atol=1e-9)
    with_posture, _ = panda.joint_acceleration(q, dq, a_x, qdd0)
    without, _ = panda.joint_acceleration(q, dq, a_x)
    assert np.linalg.norm(with_posture - without) > 1.0  # (it does move the arm)


@pytest.mark.parametrize(
    ("build", "target", "message"),
    [
        (dict(frame="panda_hnd"), None, r"^frame: panda has no frame 'panda_hnd'; its links: "
         r"panda_link0, .*panda_hand_tcp"),
        (dict(kind="orientation"), None, r"^kind: expected 'position' or 'pose'"),
        (dict(kind="position"), pin.SE3.Identity(), r"^xd: a position task takes a position"),
        (dict(kind="position"), [0.1, 0.2], r"^xd: expected a position \(3,\), got shape"),
        (dict(kind="position"), [0.1, np.nan, 0.2], r"^xd: expected finite numbers"),
        (dict(kind="pose"), np.diag([1.0, 2.0, 1.0, 1.0]), r"^xd: the pose's rotation is not "
         r"orthonormal"),
        (dict(kind="pose"), np.eye(3), r"^xd: a pose task takes a pin.SE3 or a 4x4"),
    ],
)  # fmt: skip
def test_bad_tasks_and_targets_are_errors_that_name_them(build, target, message):
    robot = load_robot("panda", locked=FINGERS)
    with pytest.raises(InvalidInputError, match=message):
        task = FrameTask(robot, **build)
        task.error(pin.neutral(robot.model), target)
