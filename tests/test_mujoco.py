"""MuJoCo as the plant (tsmc.mujoco): the same robot in a second engine.

The references are Pinocchio's: its mass matrix and bias forces on the same URDF (two
independent implementations of the same rigid-body equations must agree to rounding), and
tsmc's own plant (ABA + RK4) integrated finely over the same interval.
"""

from __future__ import annotations

import builtins
import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import (
    CONTINUOUS_THEN_REVOLUTE,
    TOOL_ARM,
    TWO_LINK_VERTICAL,
    WHEEL,
    robot,
    with_scaled_links,
)
from tsmc import InvalidInputError, MissingExtraError, Payload, Scenario

mujoco = pytest.importorskip("mujoco")
from tsmc.mujoco import JointMap, MujocoPlant, attach, model_from_urdf  # noqa: E402

SHIPPED = ["mobayen2021_3dof", "mobayen2021_pendulum", "panda", "ur5"]


def mass_and_bias(mj_model, mapping: JointMap, q, dq):
    """MuJoCo's M(q) and bias forces c(q, q̇) + g(q), in Pinocchio's DoF order."""
    data = mujoco.MjData(mj_model)
    mapping.to_mujoco(q, dq, data.qpos, data.qvel)
    mujoco.mj_forward(mj_model, data)
    M = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, data, M)
    d = mapping.dof
    return M[np.ix_(d, d)], data.qfrc_bias[d].copy()


def pin_mass_and_bias(model, q, dq):
    data = model.createData()
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T, pin.nonLinearEffects(model, data, q, dq)


@pytest.mark.parametrize("name", SHIPPED)
def test_both_engines_have_the_same_mass_matrix_and_bias_forces_on_the_same_urdf(name):
    rob = robot(name)
    mj_model = model_from_urdf(rob)
    mapping = JointMap(rob.model, mj_model)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = pin.randomConfiguration(rob.model, -np.ones(rob.nq), np.ones(rob.nq))
        dq = rng.uniform(-2, 2, rob.nv)
        M, bias = mass_and_bias(mj_model, mapping, q, dq)
        M_pin, bias_pin = pin_mass_and_bias(rob.model, q, dq)
        assert np.abs(M - M_pin).max() <= 1e-8 * max(1.0, np.abs(M_pin).max())
        assert np.abs(bias - bias_pin).max() <= 1e-8 * max(1.0, np.abs(bias_pin).max())


def plant_of(scenario: Scenario) -> MujocoPlant:
    rob = tsmc.load_robot(scenario.robot)
    return MujocoPlant(scenario, rob, np.arange(rob.nv))


def test_payload_and_mass_scale_reach_the_mujoco_model_as_they_reach_tsmcs_plant():
    """Regression: a payload body fused into its link landed 0.1 m off (its ipos was unset)."""
    from tsmc.simulation.plants.rk4 import RK4Plant

    sc = tsmc.scenario("panda-tracking").with_options(
        payload=Payload(1.0, "panda_joint7", (0.1, 0.05, 0.1)), mass_scale=1.3
    )
    mj = plant_of(sc)
    reference = RK4Plant(sc, tsmc.load_robot(sc.robot), np.arange(9))
    q, dq = sc.q0, np.full(9, 0.3)
    M, bias = mass_and_bias(mj.model, mj.map, q, dq)
    M_pin, bias_pin = pin_mass_and_bias(reference.model, q, dq)
    assert np.abs(M - M_pin).max() < 1e-9 and np.abs(bias - bias_pin).max() < 1e-9


def finely_integrated(sc: Scenario, q0, dq0, duration: float) -> tuple[np.ndarray, np.ndarray]:
    from tsmc.simulation.plants.rk4 import RK4Plant
    from tsmc.simulation.plants.steps import stable_substeps

    rob = tsmc.load_robot(sc.robot)
    plant = RK4Plant(sc, rob, np.arange(rob.nv))
    q, dq = np.array(q0, float), np.array(dq0, float)
    substeps = 4 * stable_substeps(plant, q, 1e-3)  # RK4 well inside its stability region
    for k in range(round(duration / 1e-3)):
        q, dq = plant.rk4(k * 1e-3, q, dq, np.zeros(rob.nv), 1e-3, substeps)
    return q, dq


@pytest.mark.parametrize(
    ("name", "q0"),
    [
        ("mobayen2021_3dof", [-2.0, -1.0, 5.0]),
        ("panda", [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8, 0.02, 0.02]),
    ],
)
def test_open_loop_trajectories_of_both_engines_agree_over_half_a_second(name, q0):
    # Zero torque, viscous damping only (Coulomb friction is modelled differently: see docs).
    rob = robot(name)
    sc = Scenario(name="fall", robot=rob, friction=False)
    dq0 = np.linspace(-1.0, 1.0, rob.nv)
    q_ref, dq_ref = finely_integrated(sc, q0, dq0, 0.5)
    plant = plant_of(sc)
    plant.start(np.array(q0, float), dq0)
    plant.hold(np.zeros(rob.nv))
    for k in range(500):  # implicitfast at 0.05 ms: first order, so 20 steps per period
        q, dq, bad = plant.advance(k * 1e-3, 1e-3, 20)
        assert not bad
    # First-order semi-implicit Euler at h = 5e-5 s against RK4 over 0.5 s of a fall that
    # reaches 13 rad/s: measured 1.8e-3 rad and 0.2 % of the speed on the panda.
    assert np.abs(q - q_ref).max() < 3e-3
    assert np.abs(dq - dq_ref).max() < 5e-3 * max(1.0, np.abs(dq_ref).max())
    assert np.abs(q - q_ref).max() > 0.0  # two integrators, not one result read twice


def test_a_spring_and_a_disturbance_act_on_the_mujoco_plant_as_on_tsmcs():
    # One joint of I = 1 (tests/robots.py's UNIT): q̈ = −K q + d; K = 4, d = 1 → q → d/K.
    rob = robot("unit")
    sc = Scenario(
        name="spring",
        robot=rob,
        stiffness=np.array([4.0]),
        disturbance=lambda t, q, dq: np.array([1.0]),
    )
    plant = plant_of(sc)
    plant.start(np.zeros(1), np.zeros(1))
    plant.hold(np.zeros(1))
    for k in range(round(math.pi / 2 / 1e-3)):  # a quarter period of ω = 2: q = (1 − cos 2t)/4
        q, _, _ = plant.advance(k * 1e-3, 1e-3, 10)
    t = round(math.pi / 2 / 1e-3) * 1e-3
    assert q[0] == pytest.approx((1 - math.cos(2 * t)) / 4, abs=2e-4)


def test_coulomb_friction_holds_a_joint_at_rest_below_its_friction_loss():
    # tests/robots.py's ONE_JOINT: I = 2, Coulomb 0.2 N m. 0.15 N m does not move it.
    sc = Scenario(name="stiction", robot=robot("one_joint"))
    plant = plant_of(sc)
    plant.start(np.zeros(1), np.zeros(1))
    plant.hold(np.array([0.15]))
    for k in range(200):
        q, dq, _ = plant.advance(k * 1e-3, 1e-3, 1)
    assert abs(q[0]) < 1e-4 and abs(dq[0]) < 1e-3
    plant.hold(np.array([0.6]))  # above it: accelerates at (0.6 − 0.2) / 2 = 0.2 rad/s²
    q0 = q.copy()
    for k in range(1000):
        q, dq, _ = plant.advance(0.2 + k * 1e-3, 1e-3, 1)
    assert dq[0] == pytest.approx(0.2 * 1.0, rel=0.1)
    assert q[0] - q0[0] == pytest.approx(0.5 * 0.2 * 1.0, rel=0.15)


def test_torque_limit_clips_the_held_torque_at_the_urdf_effort():
    sc = Scenario(name="clip", robot=robot("xy"), torque_limit=True)  # x: 3 N, y: none
    held = plant_of(sc).hold(np.array([10.0, -50.0]))
    assert held.tolist() == [3.0, -50.0]


def rename(urdf_robot, prefix: str, drop: str | None = None, extra: bool = False) -> str:
    """An MJCF of the robot with its joints renamed ``prefix + name``, as a user's would be.

    ``drop`` leaves one joint out, ``extra`` adds a surplus slide joint.
    """
    from tsmc.mujoco import _spec_from_urdf

    spec = _spec_from_urdf(urdf_robot)
    for joint in list(spec.joints):
        if joint.name == drop:
            spec.delete(joint)
        else:
            joint.name = prefix + joint.name
    if extra:
        body = spec.bodies[-1].add_body(
            name="extra", mass=0.1, inertia=[1e-3] * 3, ipos=[0, 0, 0], explicitinertial=True
        )
        body.add_joint(name="extra_slide", type=mujoco.mjtJoint.mjJNT_SLIDE)
    return spec.to_xml()


def test_a_user_mjcf_with_other_joint_names_is_the_plant_through_joint_map(tmp_path):
    rob = robot("mobayen2021_3dof")
    path = tmp_path / "arm.xml"
    path.write_text(rename(rob, "my_"))
    joint_map = {name: f"my_{name}" for name in rob.joint_names}
    sc = tsmc.scenario("paper-3dof").with_options(plant="mujoco", mjcf=path, joint_map=joint_map)
    plant = MujocoPlant(sc, rob, np.arange(3))
    M, bias = mass_and_bias(plant.model, plant.map, sc.q0, np.ones(3))
    M_pin, bias_pin = pin_mass_and_bias(rob.model, sc.q0, np.ones(3))
    # The same robot to the precision MuJoCo writes an MJCF with (inertias to ~1e-6).
    assert np.abs(M - M_pin).max() < 1e-6 * np.abs(M_pin).max()
    assert np.abs(bias - bias_pin).max() < 1e-6 * np.abs(bias_pin).max()


@pytest.mark.parametrize(
    ("make", "joint_map", "message"),
    [
        (lambda r: rename(r, "my_"), {}, "joint 'joint1' has no MuJoCo joint 'joint1'"),
        (
            lambda r: rename(r, "", drop="joint2"),
            {},
            "joint 'joint2' has no MuJoCo joint 'joint2'",
        ),
        (lambda r: rename(r, "", extra=True), {}, "joints no robot joint maps to: extra_slide"),
        (lambda r: rename(r, ""), {"elbow": "joint1"}, "the robot has no joint 'elbow'"),
    ],
    ids=["other names, no map", "missing joint", "surplus joint", "map of an unknown joint"],
)
def test_an_mjcf_the_map_cannot_place_is_an_error_naming_the_joint(
    tmp_path, make, joint_map, message
):
    rob = robot("mobayen2021_3dof")
    path = tmp_path / "arm.xml"
    path.write_text(make(rob))
    sc = Scenario(name="x", robot=rob, plant="mujoco", mjcf=path, joint_map=joint_map)
    with pytest.raises(InvalidInputError, match="joint_map") as info:
        MujocoPlant(sc, rob, np.arange(3))
    assert message in str(info.value)


@pytest.mark.parametrize("content", [None, "<mujoco><worldbody><body>"], ids=["missing", "bad"])
def test_a_missing_or_unreadable_mjcf_is_an_error_naming_it(tmp_path, content):
    path = tmp_path / "arm.xml"
    if content is not None:
        path.write_text(content)
    rob = robot("mobayen2021_3dof")
    sc = Scenario(name="x", robot=rob, plant="mujoco", mjcf=path)
    with pytest.raises(InvalidInputError, match="mjcf"):
        MujocoPlant(sc, rob, np.arange(3))


def test_without_the_extra_the_mujoco_plant_is_an_error_naming_it(monkeypatch):
    real = builtins.__import__

    def no_mujoco(name, *args, **kwargs):
        if name == "mujoco":
            raise ImportError("No module named 'mujoco'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mujoco)
    with pytest.raises(MissingExtraError, match=r"pip install 'pin-tsmc\[mujoco\]'"):
        model_from_urdf(robot("mobayen2021_3dof"))


def test_a_run_that_blows_up_in_mujoco_is_reported_not_reset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sc = Scenario(name="blow", robot=robot("unit"), max_speed=1e300)
    plant = plant_of(sc)
    plant.start(np.zeros(1), np.zeros(1))
    plant.hold(np.array([1e300]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, _, bad = plant.advance(0.0, 1e-3, 3)
    # MuJoCo's own words, as Python warnings (then of the bad position and velocity the
    # blown-up state goes on to have: its auto-reset is off).
    told = [str(w.message) for w in caught if w.category is RuntimeWarning]
    assert any(t.startswith("MuJoCo: Nan, Inf or huge value in QACC") for t in told), told
    assert bad  # the blown-up state itself: MuJoCo's auto-reset to q = 0 is off
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT where the user runs


def test_attach_holds_the_torque_between_control_samples_and_matches_simulate():
    sc = tsmc.scenario("paper-3dof").with_options(disturbance=None)  # the user's loop has none
    rob = tsmc.load_robot(sc.robot)
    run = tsmc.simulate(sc, "theorem2", plant="mujoco", substeps=5, duration=0.2)

    plant = MujocoPlant(sc, rob, np.arange(3))  # the user's model: the same MuJoCo model
    model, data = plant.model, mujoco.MjData(plant.model)
    plant.map.to_mujoco(sc.q0, sc.dq0, data.qpos, data.qvel)
    model.opt.timestep = 2e-4
    controller = tsmc.TSMCController(rob, "theorem2", known=sc.known, **sc.gains_for("theorem2"))
    callback = attach(controller, model, data, sc.reference)
    torques, states = [], []
    for step in range(1000):
        if step % 5 == 0:
            states.append(plant.map.from_mujoco(data.qpos, data.qvel)[0])
        callback(model, data)
        torques.append(data.qfrc_applied.copy())
        mujoco.mj_step(model, data)
    torques = np.array(torques)
    assert callback.samples == 200
    changes = np.flatnonzero(np.any(np.diff(torques, axis=0) != 0, axis=1)) + 1
    assert set(changes) <= set(range(5, 1000, 5))  # only at the control instants
    assert np.allclose(torques[::5], run.tau, atol=1e-9)  # the torques simulate applied
    assert np.allclose(np.array(states), run.q, atol=1e-9)


# --- simulate on the MuJoCo plant ------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(("law", "within"), [("theorem2", 0.05), ("computed_torque", 0.02)])
def test_the_paper_arm_on_both_engines_ends_within_the_issues_agreement(law, within):
    """Issue 12's targets: max|e| after 2 s per joint within 5 % (2 % for computed torque)."""
    sc = tsmc.scenario("paper-3dof")
    ours, theirs = (tsmc.simulate(sc, law, plant=p) for p in ("pinocchio", "mujoco"))
    assert ours.plant == "pinocchio" and theirs.plant == "mujoco" and theirs.substeps == 2
    relative = np.abs(theirs.max_error() - ours.max_error()) / ours.max_error()
    assert np.all(relative < within), relative
    assert relative.max() > 0.0  # two engines


def test_the_plant_is_recorded_and_survives_a_round_trip(tmp_path):
    result = tsmc.simulate(tsmc.scenario("paper-3dof"), "smc", plant="mujoco", duration=0.05)
    again = tsmc.SimulationResult.from_npz(result.to_npz(tmp_path / "run"))
    assert result.plant == again.plant == "mujoco"


@pytest.mark.parametrize(
    ("changes", "argument"),
    [({"plant": "bullet"}, "plant"), ({"mjcf": "arm.xml"}, "mjcf")],
    ids=["unknown engine", "mjcf without mujoco"],
)
def test_a_bad_plant_is_refused_naming_it(changes, argument):
    sc = tsmc.scenario("paper-3dof").with_options(**changes)
    with pytest.raises(InvalidInputError, match=argument):
        tsmc.simulate(sc, "smc", duration=0.01)


def test_a_user_mjcf_plant_tracks_in_closed_loop(tmp_path):
    rob = robot("mobayen2021_3dof")
    path = tmp_path / "arm.xml"
    path.write_text(rename(rob, "my_"))
    sc = tsmc.scenario("paper-3dof").with_options(
        plant="mujoco", mjcf=path, joint_map={n: f"my_{n}" for n in rob.joint_names}
    )
    result = tsmc.simulate(sc, "theorem2", duration=3.0)
    assert result.plant == f"mujoco:{path}" and result.verdict == "tracking"


def test_the_command_runs_on_mujoco_and_says_so(tmp_path, capsys):
    from tsmc.cli import main

    out = tmp_path / "o"
    argv = ["run", "--plant", "mujoco", "--law", "smc", "--duration", "0.05", "--no-figures"]
    assert main([*argv, "--no-snapshot", "--out", str(out)]) == 0
    assert "paper-3dof at 1000 Hz, plant mujoco;" in capsys.readouterr().out
    import json

    assert json.loads((out / "metrics.json").read_text())["plant"] == "mujoco"


def test_joint_limits_on_stop_a_joint_at_its_range_as_a_hard_stop_would():
    # tests/robots.py's UNIT: range [-100, 100]; the XY robot's x: [-10, 10], 1 kg + 1 kg.
    rob = robot("xy")
    for limits, expected in ((False, "past"), (True, "stopped")):
        sc = Scenario(name="stop", robot=rob, joint_limits=limits)
        plant = plant_of(sc)
        plant.start(np.array([9.9, 0.0]), np.zeros(2))
        plant.hold(np.array([20.0, 0.0]))  # 10 m/s² on x (M_xx = 2 kg)
        for k in range(500):
            q, _, _ = plant.advance(k * 1e-3, 1e-3, 2)
        if expected == "past":
            assert q[0] == pytest.approx(9.9 + 0.5 * 10.0 * 0.5**2, rel=1e-2)
        else:
            assert q[0] < 10.05  # MuJoCo's soft limit: a few mm of penetration at most


def test_the_replay_of_a_mujoco_run_names_its_plant(tmp_path):
    from tsmc.snapshot import write_snapshot

    result = tsmc.simulate(tsmc.scenario("paper-3dof"), "smc", plant="mujoco", duration=0.05)
    html = write_snapshot(result, tmp_path / "replay.html", geometry="skeleton").read_text()
    assert "plant mujoco" in html


def test_link_mass_scale_gives_mujoco_the_mass_matrix_of_the_urdf_with_that_link_scaled():
    """l2 x 1.7 scales the tool MuJoCo keeps as a body of its own, welded to l2, too."""
    nominal = robot("tool_arm")
    sc = Scenario(name="t", robot=nominal, link_mass_scale={"l2": 1.7}, plant="mujoco")
    plant = plant_of(sc)
    edited = tsmc.load_robot(with_scaled_links(TOOL_ARM, {"l2": 1.7, "tool": 1.7}))
    expected_model = model_from_urdf(edited)
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, dq = rng.uniform(-2, 2, nominal.nq), rng.uniform(-1, 1, nominal.nv)
        M, bias = mass_and_bias(plant.model, plant.map, q, dq)
        M_ref, bias_ref = mass_and_bias(
            expected_model, JointMap(edited.model, expected_model), q, dq
        )
        assert np.allclose(M, M_ref, rtol=1e-10, atol=1e-12)
        assert np.allclose(bias, bias_ref, rtol=1e-10, atol=1e-12)
        M_pin, _ = pin_mass_and_bias(edited.model, q, dq)  # and tsmc's plant agrees
        assert np.allclose(M, M_pin, rtol=1e-8, atol=1e-10)


# --- continuous joints, the disturbance's time, armature (issue 23) ----------------------------


def continuous_robot(name: str) -> tsmc.Robot:
    return tsmc.load_robot({"wheel": WHEEL, "shoulder": CONTINUOUS_THEN_REVOLUTE}[name])


@pytest.mark.parametrize("name", ["wheel", "shoulder"])
def test_a_continuous_joints_cos_sin_maps_to_its_mujoco_angle_and_back(name):
    """A continuous joint's (cos θ, sin θ) in tsmc is MuJoCo's hinge angle θ, both ways.

    Gap (issue 23): no continuous joint ever ran on MuJoCo, so a configuration read at the
    joint's velocity index, or atan2's arguments swapped, survived.
    """
    rob = continuous_robot(name)
    mj_model = model_from_urdf(rob)
    mapping = JointMap(rob.model, mj_model)
    assert not mapping.identity and mj_model.nq == rob.nv  # one angle per hinge
    elbow = 0.7
    for theta in (0.3, 1.2, 2.9, -0.4, -2.2, math.pi - 1e-9, -math.pi + 1e-9):
        angles = np.array([theta, elbow][: rob.nv])
        q = pin.integrate(rob.model, pin.neutral(rob.model), angles)
        assert q[:2].tolist() == pytest.approx([math.cos(theta), math.sin(theta)], abs=1e-15)
        dq = np.array([1.5, -0.25][: rob.nv])
        qpos, qvel = np.full(mj_model.nq, np.nan), np.full(mj_model.nv, np.nan)
        mapping.to_mujoco(q, dq, qpos, qvel)
        np.testing.assert_allclose(qpos, angles, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(qvel, dq)
        q_back, dq_back = mapping.from_mujoco(qpos, qvel)
        np.testing.assert_allclose(q_back, q, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(dq_back, dq)


def fine_rk4(
    rob: tsmc.Robot, q0: np.ndarray, dq0: np.ndarray, tau: np.ndarray, periods: int
) -> tuple[np.ndarray, np.ndarray]:
    """The RK4 plant's state after ``periods`` of 1 ms from (q0, dq0), ``tau`` held (16 steps)."""
    from tsmc.simulation.plants.rk4 import RK4Plant

    plant = RK4Plant(Scenario(name="open", robot=rob), rob, np.arange(rob.nv))
    q, dq = q0, dq0
    for k in range(periods):
        q, dq = plant.rk4(k * 1e-3, q, dq, tau, 1e-3, 16)
    return q, dq


@pytest.mark.parametrize(
    ("name", "angles", "dq0", "tau", "within"),
    [
        # q̈ = 0.8 from θ = 3 rad at 1 rad/s: θ(0.5 s) = 3.6 rad, across π. Semi-implicit
        # Euler is a h t / 2 = 1e-5 rad ahead of the exact parabola (RK4's).
        ("wheel", [3.0], [1.0], [0.8], (3e-5, 1e-9)),
        # The shoulder swings across ±π under gravity: measured 7.7e-5 rad, 1.1e-4 rad/s.
        ("shoulder", [3.0, 0.4], [2.0, -1.0], [6.0, -0.5], (4e-4, 5e-4)),
    ],
)
def test_both_engines_agree_open_loop_on_continuous_joints_under_a_held_torque(
    name, angles, dq0, tau, within
):
    """No controller, a torque held for 0.5 s: MuJoCo's trajectory is tsmc's RK4's.

    Gap (issue 23): no continuous joint ever ran on MuJoCo (a continuous joint alone, and one
    before a revolute joint, whose configuration and velocity indices differ).
    """
    rob = continuous_robot(name)
    q0 = pin.integrate(rob.model, pin.neutral(rob.model), np.array(angles))
    dq0, tau = np.array(dq0), np.array(tau)
    q_ref, dq_ref = fine_rk4(rob, q0, dq0, tau, 500)
    plant = plant_of(Scenario(name="open", robot=rob))
    plant.start(q0, dq0)
    plant.hold(tau)
    for k in range(500):
        q, dq, bad = plant.advance(k * 1e-3, 1e-3, 20)
        assert not bad
    gap = np.abs(pin.difference(rob.model, q_ref, q)).max()
    assert 0.0 < gap < within[0]  # two integrators, not one result read twice
    assert np.abs(dq - dq_ref).max() < within[1] * max(1.0, np.abs(dq_ref).max())
    assert np.linalg.norm(q[:2]) == pytest.approx(1.0, abs=1e-12)  # (cos, sin) of an angle


@pytest.mark.parametrize("name", ["unit", "wheel"], ids=["same coordinates", "continuous"])
def test_the_disturbance_is_evaluated_at_each_mujoco_substeps_start(name):
    """MuJoCo calls the disturbance at t = k dt + i dt / substeps, i = 0 … substeps − 1.

    Gap (issue 23): the time the MuJoCo plant gives the disturbance at its substeps was not
    checked, on either of its paths (MuJoCo's own arrays, or converted coordinates).
    """
    calls: list[float] = []

    def recording(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        calls.append(t)
        return np.zeros(1)

    rob = robot(name) if name == "unit" else continuous_robot(name)
    plant = plant_of(Scenario(name="rec", robot=rob, disturbance=recording))
    assert plant.map.identity == (name == "unit")
    dt, substeps, periods = 1e-3, 4, 3
    plant.start(pin.neutral(rob.model), np.ones(1))
    plant.hold(np.zeros(1))
    for k in range(periods):
        plant.advance(k * dt, dt, substeps)
    expected = [k * dt + i * dt / substeps for k in range(periods) for i in range(substeps)]
    np.testing.assert_allclose(calls, expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("name", "armature"),
    [("two_link_vertical", 0.05), ("shoulder", 0.05), ("shoulder", (0.05, 0.02))],
    ids=["revolute", "continuous", "per joint"],
)
def test_armature_reaches_the_mujoco_plant_as_tsmcs_mass_matrix_has_it(name, armature):
    """MuJoCo's M(q) (mj_fullM) with ``load_robot(..., armature=)`` is CRBA's plus armature.

    Pinocchio's CRBA of the URDF without armature, plus the armature on its diagonal.

    Gap (issue 23): armature never reached MuJoCo in any test (``dof_armature`` unset
    survived).
    """
    urdf = {"two_link_vertical": TWO_LINK_VERTICAL, "shoulder": CONTINUOUS_THEN_REVOLUTE}[name]
    bare, rob = tsmc.load_robot(urdf), tsmc.load_robot(urdf, armature=armature)
    plant = plant_of(Scenario(name="armature", robot=rob))
    extra = np.diag(np.broadcast_to(np.asarray(armature, float), (rob.nv,)))
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = pin.integrate(bare.model, pin.neutral(bare.model), rng.uniform(-3, 3, rob.nv))
        M, _ = mass_and_bias(plant.model, plant.map, q, np.zeros(rob.nv))
        M_bare, _ = pin_mass_and_bias(bare.model, q, np.zeros(rob.nv))
        np.testing.assert_allclose(M, M_bare + extra, rtol=0, atol=1e-10)
