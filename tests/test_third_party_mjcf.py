"""Third-party MJCFs of arms (robosuite's panda and xarm7) against example-robot-data (issue 26).

The issue's targets, as tests: robosuite's panda as the plant of example-robot-data's panda
with its fingers locked tracks within 1e-4 rad and the effort limits, and the check reports
the inertia and gravity differences; the same MJCF as model and plant runs every law as its
URDF of equal parameters does; robosuite's xarm7 under the URDF's damping is named as the
danger before the run. The MJCFs are in tests/data/mjcf/ (cut from robosuite 1.5.2, MIT).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from tsmc import load_robot, simulate
from tsmc.robots.urdf_export import urdf_of

DATA = Path(__file__).parent / "data" / "mjcf"
PANDA = DATA / "robosuite_panda.xml"
XARM7 = DATA / "robosuite_xarm7.xml"
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
BY_ORDER = {f"panda_joint{i}": f"joint{i}" for i in range(1, 8)}


def symmetric(M: np.ndarray) -> np.ndarray:
    return np.triu(M) + np.triu(M, 1).T


@pytest.mark.parametrize("path", [PANDA, XARM7, DATA / "arm2_motors.xml"], ids=lambda p: p.stem)
def test_the_urdf_of_an_mjcf_robot_is_the_same_model(path):
    robot = load_robot(path)
    twin = load_robot(robot.to_urdf(), armature=robot.armature)
    assert [twin.model.names[j] for j in range(1, twin.model.njoints)] == [
        robot.model.names[j] for j in range(1, robot.model.njoints)
    ]
    rng = np.random.default_rng(3)
    data, twin_data = robot.model.createData(), twin.model.createData()
    for _ in range(10):
        q = rng.uniform(np.maximum(robot.lower_limits, -3), np.minimum(robot.upper_limits, 3))
        v = rng.normal(size=robot.nv)
        M = pin.crba(robot.model, data, q)
        np.testing.assert_allclose(np.triu(pin.crba(twin.model, twin_data, q)), np.triu(M),
                                   rtol=0, atol=1e-9 * np.abs(M).max())  # fmt: skip
        nle = pin.nle(robot.model, data, q, v)
        np.testing.assert_allclose(pin.nle(twin.model, twin_data, q, v), nle, rtol=1e-9,
                                   atol=1e-9)  # fmt: skip
    for field in ("damping", "friction", "armature", "lower_limits", "upper_limits"):
        np.testing.assert_array_equal(getattr(twin, field), getattr(robot, field))
    finite = np.isfinite(robot.effort_limit)
    np.testing.assert_array_equal(twin.effort_limit[finite], robot.effort_limit[finite])


def test_a_joint_urdf_cannot_hold_is_refused_naming_it():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "shoulder_ball")
    with pytest.raises(tsmc.InvalidInputError, match=r"joint 'shoulder_ball' is a Spherical"):
        urdf_of(model)


def test_an_unnamed_mapping_is_an_error_that_offers_the_map_by_order():
    pytest.importorskip("mujoco")
    robot = load_robot("panda", locked=FINGERS)
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", mjcf=str(PANDA), duration=0.1)
    with pytest.raises(tsmc.InvalidInputError, match=r"in order, that is \{'panda_joint1': "
                       r"'joint1', .* 'panda_joint7': 'joint7'\}"):  # fmt: skip
        simulate(sc, "theorem2")


@pytest.fixture(scope="module")
def panda_on_robosuite() -> tsmc.Scenario:
    robot = load_robot("panda", locked=FINGERS)
    return tsmc.robot_tracking(robot).with_options(
        plant="mujoco", mjcf=str(PANDA), joint_map=BY_ORDER, duration=4.0
    )


def test_the_check_reports_robosuites_panda_inertia_and_gravity_per_joint(panda_on_robosuite):
    robot = panda_on_robosuite.robot
    report = tsmc.compare_models(robot, PANDA, joint_map=BY_ORDER)
    differing = {(d.joint, d.quantity) for d in report.differences}
    for i in range(1, 8):
        assert (f"panda_joint{i}", "inertia") in differing
    for i in range(2, 7):  # (joint 1's axis is vertical: no gravity torque in either)
        assert (f"panda_joint{i}", "gravity") in differing
    assert not report.dangers and not report.missing
    # the first joint's inertia row: 47 % off (robosuite's links weigh 3, 3, 2, 2, 2, 1.5, 0.5)
    assert report.inertia[0] == pytest.approx(0.47, abs=0.01)


def test_implicit_tde_tracks_robosuites_panda_within_the_effort_limits(panda_on_robosuite):
    pytest.importorskip("mujoco")
    robot = panda_on_robosuite.robot
    limits = np.minimum(robot.effort_limit, load_robot(PANDA).effort_limit)  # (ERD's 12 N m
    options = {"saturate": True, "effort_limit": limits}  # on joint 5, robosuite's motor 80)
    sc = panda_on_robosuite.with_options(
        controller_options={**panda_on_robosuite.controller_options, **options}
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", tsmc.TsmcWarning)  # no danger to warn of
        result = simulate(sc, "theorem2", discretization="implicit", estimator="tde")
    assert result.ok, result.message
    assert result.max_error().max() < 1e-4  # measured 1.5e-5 rad
    assert np.all(np.abs(result.u).max(axis=0) <= limits + 1e-9)  # commanded, not clipped
    assert not result.model_check["same"] and result.model_check["differences"]


def test_an_mjcf_as_model_and_plant_runs_every_law_as_its_urdf_of_equal_parameters(tmp_path):
    pytest.importorskip("mujoco")
    robot = load_robot(PANDA)
    urdf = tmp_path / "panda_equal.urdf"
    urdf.write_text(robot.to_urdf())
    twin = load_robot(urdf, armature=robot.armature)
    assert tsmc.compare_models(robot, twin).same
    for law in tsmc.LAWS:
        runs = []
        for model in (robot, twin):  # the MJCF's motors, and MuJoCo's compile of the URDF
            sc = tsmc.robot_tracking(model).with_options(plant="mujoco", duration=3.0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", tsmc.TsmcWarning)
                runs.append(simulate(sc, law))
        mjcf, twin_run = runs
        assert mjcf.ok and twin_run.ok, law
        for metric in ("max_error", "rms_error"):
            a, b = getattr(mjcf, metric)(), getattr(twin_run, metric)()
            np.testing.assert_allclose(a, b, rtol=0.01, err_msg=f"{law} {metric}")  # 1e-10
        assert mjcf.hf_fraction_worst() == pytest.approx(twin_run.hf_fraction_worst(), abs=0.01)


@pytest.mark.filterwarnings("ignore:friction-dominated joints")
def test_robosuites_xarm7_under_the_urdfs_damping_names_the_wrist_before_the_run():
    pytest.importorskip("mujoco")
    robot = load_robot("xarm7")
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", mjcf=str(XARM7), duration=0.1)
    with pytest.warns(tsmc.TsmcWarning, match=r"model-plant check: joint7 damping 2 in the "
                      r"model, 0.01 in the plant") as caught:  # fmt: skip
        result = simulate(sc, "theorem2", discretization="implicit", estimator="tde")
    # said before the run, which then diverges as the check foresaw
    assert [w for w in caught if "model-plant" in str(w.message)]
    assert not result.ok
    dangers = [d for d in result.model_check["differences"] if d["dangerous"]]
    assert [(d["joint"], d["quantity"]) for d in dangers] == [("joint7", "damping")]


@pytest.mark.parametrize(
    "mismatch",
    [{"mass_scale": 1.2}, {"link_mass_scale": {"panda_link4": 1.5, "panda_link7": 0.5}},
     {"payload": tsmc.Payload(mass=1.5, position=(0.0, 0.0, 0.1))}],
    ids=["mass_scale", "link_mass_scale", "payload"],
)  # fmt: skip
def test_the_check_sees_an_mjcf_plant_as_mujoco_builds_it(panda_on_robosuite, mismatch):
    pytest.importorskip("mujoco")
    import mujoco

    from tsmc.simulation.model_check import plant_robot
    from tsmc.simulation.plants.mujoco import MujocoPlant

    sc = panda_on_robosuite.with_options(**mismatch)
    robot = sc.robot
    checked = plant_robot(sc, robot).model  # what the check compares the model with
    plant = MujocoPlant(sc, robot, np.arange(7))  # what MuJoCo steps
    data, mj = checked.createData(), plant.data
    for q in np.random.default_rng(5).uniform(-1.0, 1.0, (4, 7)):
        q[3] = -1.5  # (joint 4's range is negative)
        plant.start(q, np.zeros(7))
        M = np.zeros((7, 7))
        mujoco.mj_fullM(plant.model, mj, M)
        np.testing.assert_allclose(symmetric(pin.crba(checked, data, q)), M, atol=1e-9)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(checked, data, q),
                                   mj.qfrc_bias, atol=1e-9)  # fmt: skip
