"""The task-space controller (issue 27, part 2): the laws of the paper on a frame task.

With a square, full-rank J and no damping the task controller is the joint controller of a
Cartesian robot whose joints are the task coordinates, mapped through J (torques to 1e-9, for
every law, explicit, implicit and with TDE); on a redundant arm the posture moves nothing the
task sees and converges in the null space; the panda's tool tracks a circle under a payload and
a disturbance within the issue's bounds, on both backends step by step; bad input names itself.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import PLANAR_TOOL, XZ
from tsmc import InvalidInputError, load_robot
from tsmc.control.task import FrameTask
from tsmc.control.task_controller import TaskSpaceController
from tsmc.simulation import scenarios
from tsmc.simulation.plants.rk4 import RK4Plant

FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
FORMS = {
    "explicit": {"discretization": "explicit"},
    "implicit": {"discretization": "implicit"},
    "implicit + TDE": {"discretization": "implicit", "estimator": "tde"},
}


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("law", ["theorem2", "barrier", "smc", "super_twisting", "continuous"])
def test_with_a_square_jacobian_it_is_the_joint_controller_mapped_through_j(law, form):
    arm = load_robot(PLANAR_TOOL)
    task = FrameTask(arm, "tip", axes="xz")
    options = FORMS[form]
    known = {"coriolis", "gravity"}
    tc = TaskSpaceController(arm, task, law, known=known, singular_threshold=0.0, **options)
    # the Cartesian robot whose joints are (x, z): M = diag(2, 0.5), nothing else known
    cartesian = load_robot(XZ)
    jc = tsmc.TSMCController(cartesian, law, known={"coriolis"}, **options)
    M_c = np.diag([2.0, 0.5])
    model, data = arm.model, arm.model.createData()
    rng = np.random.default_rng(2)
    q, dq = np.array([0.4, 1.1]), np.array([0.3, -0.2])
    for k in range(60):
        q = q + 1e-3 * dq + rng.normal(0, 1e-4, 2)
        dq = dq + rng.normal(0, 0.02, 2)
        xd = np.array([0.6, 0.0, -0.5]) + 0.05 * np.array([math.cos(k / 9), 0, math.sin(k / 9)])
        dxd, ddxd = rng.normal(0, 0.1, 2), rng.normal(0, 0.5, 2)
        p, J = task.position(q)[[0, 2]], task.jacobian(q)
        v = np.linalg.solve(M_c, jc.compute(p, J @ dq, xd[[0, 2]], dxd, ddxd))
        qdd = np.linalg.solve(J, v - task.drift(q, dq))
        expected = pin.rnea(model, data, q, dq, qdd)
        np.testing.assert_allclose(tc.compute(q, dq, xd, dxd, ddxd), expected, rtol=1e-9,
                                   atol=1e-9, err_msg=f"step {k}")  # fmt: skip
    assert tc.state.damping == 0.0 and tc.state.sigma_min > 0.1


def panda_run(controller: TaskSpaceController, duration: float, *, mismatch: bool,
              friction: bool = True):  # fmt: skip
    """The panda's hand on a 0.1 m circle at 0.5 Hz in a horizontal plane, orientation held."""
    robot, task = controller.robot, controller.task
    X0 = task.placement(READY)

    def target(t: float):
        w, r = 2 * math.pi * 0.5, 0.1
        c, s = math.cos(w * t), math.sin(w * t)
        X = pin.SE3(X0.rotation, X0.translation + r * np.array([c - 1, s, 0.0]))
        v = np.array([-r * w * s, r * w * c, 0.0])
        a = np.array([-r * w * w * c, -r * w * w * s, 0.0])
        if task.kind == "position":
            return X.translation, v, a
        return X, np.r_[v, 0, 0, 0], np.r_[a, 0, 0, 0]

    def disturbance(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        wobble = scenarios._PANDA_WOBBLE_SIN[:7] * math.sin(2 * t)
        return wobble + scenarios._PANDA_WOBBLE_COS[:7] * math.cos(2 * t)

    sc = tsmc.robot_tracking(robot).with_options(friction=friction)
    if mismatch:  # panda-tracking's: a 1 kg payload and ~1 % of the effort limits
        sc = sc.with_options(payload=tsmc.Payload(1.0, "panda_joint7", (0.0, 0.0, 0.1)),
                             disturbance=disturbance)  # fmt: skip
    plant, substeps = RK4Plant.for_run(sc, robot, np.arange(7), q0=READY, dt=1e-3,
                                       substeps=None, backend=controller.backend)  # fmt: skip
    plant.start(READY, np.zeros(7))
    q, dq = READY.copy(), np.zeros(7)
    errors, torques, postures, samples = [], [], [], []
    for k in range(round(duration / 1e-3)):
        t = k * 1e-3
        u = controller.compute(q, dq, *target(t))
        torques.append(u)
        samples.append((q, dq, controller.state.v))
        plant.hold(u)
        q, dq, bad = plant.advance(t, 1e-3, substeps)
        assert not bad, f"diverged at {t:.3f} s"
        errors.append(task.error(q, target(t + 1e-3)[0]))
        postures.append(controller.state.posture_error)
    return np.array(errors), np.array(torques), np.array(postures), samples


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", locked=FINGERS)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["theorem2"])
def test_the_pandas_hand_tracks_a_circle_under_payload_and_disturbance(panda, law):
    task = FrameTask(panda, kind="pose")
    controller = TaskSpaceController(panda, task, law, discretization="implicit", estimator="tde")
    errors, *_ = panda_run(controller, 3.0, mismatch=True)
    window = errors[2000:]  # t >= 2 s
    assert np.abs(window[:, :3]).max() < 1e-5  # measured 4.8e-7 m
    assert np.abs(window[:, 3:]).max() < 1e-4  # measured 5.6e-6 rad


def test_the_posture_moves_nothing_the_task_sees_and_converges_in_the_null_space(panda):
    task = FrameTask(panda, kind="pose")
    rest = READY + np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0])  # (the elbow's redundancy)
    runs = {}
    for kp, kd in ((0.0, 0.0), (100.0, 20.0)):
        controller = TaskSpaceController(panda, task, "theorem2", discretization="implicit",
                                         known={"coriolis", "gravity"}, posture=rest,
                                         posture_kp=kp, posture_kd=kd)  # fmt: skip
        runs[kp] = panda_run(controller, 1.5, mismatch=False, friction=False)  # (nominal)
    # At every sample, the torque's acceleration on the nominal model realises the task's
    # a_x exactly, the posture's part included: J q̈ + J̇q̇ = a_x.
    model, data = panda.model, panda.model.createData()
    for (q, dq, a_x), u in zip(runs[100.0][3][::50], runs[100.0][1][::50], strict=True):
        qdd = pin.aba(model, data, q, dq, u)
        np.testing.assert_allclose(task.jacobian(q) @ qdd + task.drift(q, dq), a_x, atol=1e-9)
    # Closed loop, the task's error is the same to 4e-4 of itself (measured; not 1e-9: over a
    # period the torque is held while J changes along a path the posture chooses).
    errors, without = runs[100.0][0], runs[0.0][0]
    assert np.abs(errors - without).max() < 1e-3 * np.abs(without).max()

    def in_null_space(run, k: int) -> float:  # |N(q) (q_rest ⊖ q)| at sample k
        J = task.jacobian(run[3][k][0])
        return float(np.linalg.norm((np.eye(7) - np.linalg.pinv(J) @ J) @ run[2][k]))

    # Pulled to rest along the null space, the arm keeps within a band about the self-motion's
    # optimum (which moves with the circle: measured 0.005-0.08 against 0.19 at the start);
    # without the posture the null space drifts (0.6 after 3 s).
    start = in_null_space(runs[100.0], 0)
    pulled = [in_null_space(runs[100.0], k) for k in range(500, 1500, 50)]
    assert np.mean(pulled) < 0.3 * start and max(pulled) < 0.6 * start
    assert in_null_space(runs[0.0], -1) > start


@pytest.mark.parametrize("estimator", [None, "tde"])
def test_pulled_beyond_its_reach_the_arm_stretches_damped_and_bounded(panda, estimator):
    task = FrameTask(panda)  # the hand's position
    controller = TaskSpaceController(panda, task, "theorem2", discretization="implicit",
                                     estimator=estimator)  # fmt: skip
    plant, substeps = RK4Plant.for_run(tsmc.robot_tracking(panda), panda, np.arange(7),
                                       q0=READY, dt=1e-3, substeps=None,
                                       backend=controller.backend)  # fmt: skip
    plant.start(READY, np.zeros(7))
    q, dq = READY.copy(), np.zeros(7)
    start = task.position(READY)
    out = np.array([1.0, 0.0, 0.3]) / np.linalg.norm([1.0, 0.0, 0.3])
    speed, damping, sigma = 0.0, 0.0, math.inf
    for k in range(5000):  # 0.25 m/s outward for 3 s (0.75 m: beyond reach), then held
        t = k * 1e-3
        xd, dxd = start + 0.25 * min(t, 3.0) * out, 0.25 * out * (t < 3.0)
        u = controller.compute(q, dq, xd, dxd)
        plant.hold(u)
        q, dq, bad = plant.advance(t, 1e-3, substeps)
        assert not bad and np.all(np.isfinite(u)), f"diverged at {t:.3f} s"
        speed = max(speed, float(np.abs(dq).max()))
        damping = max(damping, controller.state.damping)
        sigma = min(sigma, controller.state.sigma_min)
    assert sigma < 0.01 and damping > 0.4  # it reached the singularity, and said so
    assert speed < 15.0  # rad/s
    assert np.linalg.norm(task.position(q) - xd) < 0.25  # stretched toward it (0.15–0.22 short)
    assert controller.state.disturbance is None or np.abs(controller.state.disturbance).max() < 1


@pytest.mark.skipif(not tsmc.control.step.available(), reason="numba not installed")
def test_both_backends_agree_step_by_step(panda):
    task = FrameTask(panda, kind="pose")
    runs = [
        panda_run(TaskSpaceController(panda, task, "barrier", discretization="implicit",
                                      estimator="tde", backend=backend), 0.3, mismatch=True)
        for backend in ("python", "numba")
    ]  # fmt: skip
    np.testing.assert_allclose(runs[0][1], runs[1][1], rtol=1e-9, atol=1e-9)


def test_a_position_task_takes_a_frame_name(panda):
    controller = TaskSpaceController(panda, "panda_hand_tcp", "theorem2")
    assert controller.task.kind == "position" and controller.n_outputs == 3
    u = controller.compute(READY, np.zeros(7), controller.task.position(READY))
    assert u.shape == (7,) and np.all(np.isfinite(u))


@pytest.mark.parametrize(
    ("kind", "args", "message"),
    [
        ("position", (READY, np.zeros(7), pin.SE3.Identity()), r"^xd: a position task takes"),
        ("pose", (READY, np.zeros(7), np.diag([1.0, 1.0, 2.0, 1.0])), r"^xd: .*not orthonormal"),
        ("pose", (READY, np.zeros(7), np.eye(4), np.zeros(3)), r"^dxd: expected shape \(6,\)"),
        ("position", (np.full(7, np.nan), np.zeros(7), np.zeros(3)), r"^q: expected finite"),
        ("position", (READY, np.zeros(6), np.zeros(3)), r"^dq: expected shape \(7,\)"),
    ],
)  # fmt: skip
def test_bad_input_is_an_error_that_names_it(panda, kind, args, message):
    controller = TaskSpaceController(panda, FrameTask(panda, kind=kind), "theorem2")
    with pytest.raises(InvalidInputError, match=message):
        controller.compute(*args)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"viscous_from": "auto"}, r"^viscous_from: a task-space controller does not take it"),
        ({"eso_bandwidth": 50.0}, r"^eso_bandwidth: sets the ESO's: give estimator='eso'"),
        ({"eso_order": 3, "velocity_filter": "levant"}, r"^eso_order: sets the ESO's"),
        ({"levant_lipschitz": 5.0, "estimator": "eso"}, r"^levant_lipschitz: sets the diff"),
        ({"estimator": "eso", "velocity_filter": "levant"}, r"^velocity_filter: the ESO est"),
        ({"velocity_filter": "kalman"}, r"^velocity_filter: expected one of"),
        ({"estimator": "eso", "eso_bandwidth": [50.0] * 3},
         r"^eso_bandwidth: expected .* one per joint \(7\), got shape \(3,\)"),
        ({"velocity_filter": "levant", "levant_lipschitz": [5.0] * 6 + [0.0]},
         r"^levant_lipschitz: .*, got 0.0 at joint 6"),
        ({"posture_kp": -1.0}, r"^posture_kp: expected a finite gain >= 0"),
        ({"task": FrameTask(load_robot("ur5"))}, r"^task: the task is on ur5"),
        ({"task": 3}, r"^task: expected a FrameTask or a frame name"),
    ],
)  # fmt: skip
def test_what_a_task_controller_does_not_take_is_named(panda, options, message):
    options = {"task": "panda_hand_tcp", **options}
    with pytest.raises(InvalidInputError, match=message):
        TaskSpaceController(panda, law="theorem2", **options)


def test_the_holding_torque_adds_the_joint_friction_before_the_effort_limit():
    cartesian = load_robot(XZ)  # M = diag(2, 0.5), gravity 0.5 × 9.81 on z, its own friction
    task = FrameTask(cartesian, "slider", axes="xz")
    controller = TaskSpaceController(cartesian, task, "theorem2", saturate=True,
                                     effort_limit=[1000.0, 4.8])  # fmt: skip
    # sliding down at 1 m/s: z's friction -0.1 × 1 - 0.05 = -0.15 N lightens gravity's 4.905 N
    held = controller.holding_torque(np.zeros(2), np.array([0.0, -1.0]))
    np.testing.assert_allclose(held, [0.0, 0.5 * 9.81 - 0.15], atol=1e-12)  # (within 4.8)


# --- on encoders alone: the joint observer ---------------------------------------------------


@pytest.mark.parametrize("options", [{"estimator": "eso"}, {"velocity_filter": "levant"}])
def test_on_positions_alone_the_observer_uses_a_velocity_only_to_start_from(panda, options):
    task = FrameTask(panda, kind="pose")
    a = TaskSpaceController(panda, task, "theorem2", discretization="implicit", **options)
    b = TaskSpaceController(panda, task, "theorem2", discretization="implicit", **options)
    rng = np.random.default_rng(4)
    target = task.placement(READY)
    for k in range(40):
        q = READY + rng.normal(0, 0.01, 7)
        ua = a.compute(q, None, target)
        ub = b.compute(q, np.zeros(7) if k == 0 else rng.normal(0, 5, 7), target)
        np.testing.assert_array_equal(ua, ub)
    np.testing.assert_array_equal(a.state.joint_velocity, b.state.joint_velocity)
    assert np.abs(a.state.joint_velocity).max() > 0.1  # (it observed the jumps of q, not 0)


def test_without_an_observer_the_velocity_is_required(panda):
    controller = TaskSpaceController(panda, "panda_hand_tcp", "theorem2")
    with pytest.raises(InvalidInputError, match=r"^dq: expected the measured velocity"):
        controller.compute(READY, None, np.zeros(3))


def test_the_eso_cancels_the_joint_disturbance_and_the_tool_tracks(panda):
    """Payload and disturbance, measured velocity unused: the ESO's d̂_q does what TDE's d̂ does.

    Without an estimator the same law holds 5.0e-4 m and 2.2e-2 rad.
    """
    task = FrameTask(panda, kind="pose")
    controller = TaskSpaceController(panda, task, "theorem2", discretization="implicit",
                                     estimator="eso")  # fmt: skip
    errors, _, _, samples = panda_run(controller, 3.0, mismatch=True)
    window = errors[2000:]  # t >= 2 s
    assert np.abs(window[:, :3]).max() < 1e-5  # measured 2.4e-6 m
    assert np.abs(window[:, 3:]).max() < 1e-4  # measured 2.2e-5 rad
    state = controller.state
    assert np.abs(state.joint_disturbance).max() > 1.0  # (the payload's share, in rad/s²)
    J = task.jacobian(samples[-1][0])
    np.testing.assert_allclose(state.disturbance, J @ state.joint_disturbance, atol=1e-12)
    assert controller.e_estimated is None  # (the task error is measured: FK of the encoders)
