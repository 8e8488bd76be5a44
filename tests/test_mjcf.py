"""MJCF robots and locked joints (issue 26, first part).

An MJCF as the controller's model is checked against MuJoCo itself (M, gravity and the
nonlinear effects at random configurations, armature included) and against what the file says
(damping, frictionloss, armature, range, the motors' limits, by hand); a reduced model against
the full model's sub-blocks; a MuJoCo plant's hold of locked joints against a bound; bad input
against the messages that name it. The test MJCFs are in tests/data/mjcf/ (no download).
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from tsmc import InvalidInputError, load_robot, simulate
from tsmc.exceptions import FloatingBaseError, MJCFError, MJCFWarning, UnknownJointError
from tsmc.robots import mjcf

DATA = Path(__file__).parent / "data" / "mjcf"
ARM = DATA / "arm2_motors.xml"


def symmetric(M: np.ndarray) -> np.ndarray:
    return np.triu(M) + np.triu(M, 1).T


# --- an MJCF as the model ---------------------------------------------------------------------


def test_an_mjcf_model_has_mujocos_inertia_gravity_and_nonlinear_effects():
    mujoco = pytest.importorskip("mujoco")
    robot = load_robot(ARM)
    mj_model = mujoco.MjModel.from_xml_path(str(ARM))
    mj_data = mujoco.MjData(mj_model)
    data = robot.data()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 4)
        q[3] = rng.uniform(0.0, 0.04)
        dq = rng.uniform(-2.0, 2.0, 4)
        mj_data.qpos[:], mj_data.qvel[:] = q, dq
        mujoco.mj_forward(mj_model, mj_data)
        M = np.zeros((4, 4))
        mujoco.mj_fullM(mj_model, mj_data, M)
        np.testing.assert_allclose(symmetric(pin.crba(robot.model, data, q)), M, atol=1e-9)
        np.testing.assert_allclose(
            pin.nonLinearEffects(robot.model, data, q, dq), mj_data.qfrc_bias, atol=1e-9
        )
        gravity = pin.computeGeneralizedGravity(robot.model, data, q)
        mj_data.qvel[:] = 0.0
        mujoco.mj_forward(mj_model, mj_data)
        np.testing.assert_allclose(gravity, mj_data.qfrc_bias, atol=1e-9)


def test_an_mjcf_joints_parameters_are_read_as_the_file_says():
    robot = load_robot(ARM)
    assert robot.name == "arm2_motors"
    assert robot.joint_names == ("shoulder", "elbow", "wrist", "finger")
    # damping: the default 0.3, the elbow's own 0.1, the wrist class's 0.05
    np.testing.assert_array_equal(robot.damping, [0.3, 0.1, 0.05, 0.3])
    np.testing.assert_array_equal(robot.friction, [0.4, 0.0, 0.1, 0.0])  # frictionloss
    np.testing.assert_array_equal(robot.armature, [0.02, 0.02, 0.02, 0.0])
    np.testing.assert_array_equal(robot.lower_limits, [-3.0, -2.5, -1.5, 0.0])
    np.testing.assert_array_equal(robot.upper_limits, [3.0, 2.5, 1.5, 0.04])
    # motors: shoulder 1.2 x gear 50; elbow 1 x 20 capped by forcerange 0.75 x 20 (MuJoCo
    # clamps the force before the gear); the wrist's has no range (unlimited); the finger has
    # no motor
    np.testing.assert_array_equal(robot.effort_limit, [60.0, 15.0, math.inf, math.inf])
    assert robot.mjcf == str(ARM.resolve()) and robot.urdf is None


def test_the_motors_limits_read_without_mujoco_are_mujocos():
    pytest.importorskip("mujoco")
    root = ET.parse(ARM).getroot()
    assert mjcf._limits_from_xml(root) == mjcf._limits_from_mujoco(ARM)


def test_an_mjcf_robot_is_its_own_mujoco_plant_and_tracks_on_both_engines():
    pytest.importorskip("mujoco")
    robot = load_robot(ARM, locked=["finger"])
    sc = tsmc.robot_tracking(robot).with_options(duration=3.0)
    runs = {
        plant: simulate(sc.with_options(plant=plant), "theorem2", discretization="implicit")
        for plant in ("pinocchio", "mujoco")
    }
    assert runs["mujoco"].plant == f"mujoco:{ARM.resolve()}"
    for result in runs.values():
        assert result.ok, result.message
        assert result.max_error().max() < 1e-3


@pytest.mark.parametrize(
    ("name", "error", "message"),
    [
        ("ball_joint.xml", MJCFError, r"joint 'socket' is a ball joint \(3 DoFs\)"),
        ("free_body.xml", FloatingBaseError, r"a <freejoint>, a floating base"),
    ],
)
def test_an_mjcf_with_a_joint_tsmc_cannot_model_is_refused_naming_it(name, error, message):
    with pytest.raises(error, match=message):
        load_robot(DATA / name)


def test_an_mjcfs_tendons_are_named_as_missing_from_the_model():
    with pytest.warns(MJCFWarning, match=r"does not have its tendons \(coupling\)"):
        robot = load_robot(DATA / "tendon.xml")
    assert robot.nv == 2


def test_a_malformed_mjcf_is_an_error_naming_the_file(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<mujoco model="x"><worldbody><body></worldbody></mujoco>')
    with pytest.raises(MJCFError, match=r"^invalid MJCF \(.*bad\.xml\): not well-formed XML"):
        load_robot(bad)


def test_an_mjcf_pinocchio_rejects_is_an_error_with_its_reason(tmp_path):
    bad = tmp_path / "missing_include.xml"
    bad.write_text('<mujoco model="x"><include file="nowhere.xml"/><worldbody/></mujoco>')
    with pytest.raises(MJCFError, match=r"^invalid MJCF \(.*missing_include\.xml\): ."):
        load_robot(bad)


def test_an_mjcf_string_asks_for_its_file():
    with pytest.raises(MJCFError, match=r"give the MJCF as a file"):
        load_robot(ARM.read_text())


# --- locked joints -------------------------------------------------------------------------


def test_a_reduced_model_is_the_full_models_sub_block_with_the_locked_joints_held():
    full = load_robot("panda")
    held = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.035}
    robot = load_robot("panda", locked=held)
    assert robot.nv == 7 and robot.locked == held
    assert "locked: panda_finger_joint1 at 0.02, panda_finger_joint2 at 0.035" in str(robot)
    rng = np.random.default_rng(5)
    data, reduced = full.data(), robot.data()
    for _ in range(5):
        q = full.random_configuration(rng)
        q[7], q[8] = held.values()
        dq = np.concatenate([rng.uniform(-1, 1, 7), np.zeros(2)])
        M = symmetric(pin.crba(full.model, data, q))
        Mr = symmetric(pin.crba(robot.model, reduced, q[:7]))
        np.testing.assert_allclose(Mr, M[:7, :7], atol=1e-12)
        np.testing.assert_allclose(
            pin.nonLinearEffects(robot.model, reduced, q[:7], dq[:7]),
            pin.nonLinearEffects(full.model, data, q, dq)[:7],
            atol=1e-12,
        )
    np.testing.assert_array_equal(robot.effort_limit, full.effort_limit[:7])
    np.testing.assert_array_equal(robot.damping, full.damping[:7])


def test_a_mujoco_plant_holds_the_locked_joints_its_model_still_has():
    pytest.importorskip("mujoco")
    from tsmc.simulation.plants.mujoco import MujocoPlant

    robot = load_robot("panda", locked={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.0})
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", duration=1.0)
    plant = MujocoPlant(sc, robot, np.arange(7))
    plant.start(sc.q0, np.zeros(7))
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(500):  # the arm swung by random torques; the fingers must stay
        plant.hold(rng.normal(0.0, 20.0, 7))
        plant.advance(k * 1e-3, 1e-3, 2)
        fingers = plant.data.qpos[7:9]
        worst = max(worst, float(np.abs(fingers - [0.02, 0.0]).max()))
    assert worst < 1e-4  # (a soft equality of 2 ms: measured 2.2e-5 m; MuJoCo's 20 ms: 7e-4)


def test_a_locked_robot_tracks_on_mujocos_compile_of_its_full_urdf():
    pytest.importorskip("mujoco")
    robot = load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", duration=3.0)
    result = simulate(sc, "theorem2", discretization="implicit", estimator="tde")
    assert result.ok and result.max_error().max() < 1e-4  # measured 1.1e-5


@pytest.mark.parametrize(
    ("locked", "error", "message"),
    [
        (["panda_finger"], UnknownJointError, r"^locked: the robot has no joint 'panda_finger'"),
        ({"panda_finger_joint1": 0.5}, InvalidInputError, r"0.5 is outside its range \[0, 0.04\]"),
        ({"panda_finger_joint1": math.nan}, InvalidInputError, r"expected a finite value"),
        ({"panda_finger_joint1": "open"}, InvalidInputError, r"expected a number, got 'open'"),
    ],
)  # fmt: skip
def test_bad_locked_joints_are_errors_that_name_them(locked, error, message):
    with pytest.raises(error, match=message):
        load_robot("panda", locked=locked)


def test_locked_joints_given_by_an_iterator_are_all_locked():
    """Regression: the emptiness test read the iterator, and nothing was left to lock."""
    names = (f"panda_finger_joint{k}" for k in (1, 2))
    robot = load_robot("panda", locked=names)
    assert robot.nv == 7 and set(robot.locked) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_locking_every_joint_is_refused():
    names = load_robot(ARM).joint_names
    with pytest.raises(InvalidInputError, match=r"^locked: every joint would be locked"):
        load_robot(ARM, locked=names)


def test_an_unknown_locked_name_lists_the_robots_joints():
    with pytest.raises(UnknownJointError) as caught:
        load_robot(ARM, locked=["thumb"])
    assert caught.value.available == ("shoulder", "elbow", "wrist", "finger")


def test_no_warning_loads_a_plain_mjcf():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_robot(ARM)


# --- drawing them ----------------------------------------------------------------------------


def test_an_mjcf_robot_is_drawn_by_its_geoms_locked_joints_included():
    from tsmc.views.snapshot import _drawn_geometry

    for locked in (None, ["finger"]):
        robot = load_robot(DATA / "arm_geoms.xml", locked=locked)
        kind, geometry = _drawn_geometry(robot, "auto")
        assert kind == "visual" and geometry.ngeoms == 3  # a capsule, a box, the finger


def test_a_replay_reloads_a_locked_robot_with_its_joints_locked(tmp_path):
    from tsmc.views.snapshot import _robot_of

    robot = load_robot(DATA / "arm_geoms.xml", locked={"finger": 0.01})
    result = simulate(tsmc.robot_tracking(robot).with_options(duration=0.05), "theorem2")
    again = tsmc.SimulationResult.from_npz(result.to_npz(tmp_path / "run"))
    assert again.locked == {"finger": 0.01}
    reloaded = _robot_of(again, ())
    assert reloaded.nv == again.q.shape[1] == 2 and reloaded.locked == {"finger": 0.01}
    page = tsmc.views.snapshot.write_snapshot(again, tmp_path / "replay.html")
    assert page.stat().st_size > 10_000


def test_a_slide_joints_range_is_in_meters_whatever_the_angle_unit():
    """Pinocchio 4.1 reads it in degrees under MuJoCo's default <compiler angle="degree">."""
    robot = load_robot(DATA / "arm_geoms.xml")  # no <compiler angle>: degrees
    assert robot.upper_limits[2] == pytest.approx(0.04)  # the finger, in m (not 0.000698)
    assert math.isinf(robot.upper_limits[0])  # an unlimited hinge stays unlimited
