"""An MJCF plant's actuators (issue 26): the torque goes through its motors, servos are refused.

A plant whose MJCF has motors must move exactly as the same MJCF without them driven by
``qfrc_applied`` (the motor's ctrl is τ / gear), clamp the torque where MuJoCo clamps the motor
(and say so in the torque it reports), refuse a position or velocity servo on a joint the
controller drives, naming it, and switch off what acts on no controlled joint.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import tsmc
from tsmc import InvalidInputError, load_robot, simulate

pytest.importorskip("mujoco")

from tsmc.simulation.plants.mujoco import MujocoPlant

ARM = Path(__file__).parent / "data" / "mjcf" / "arm2_motors.xml"
TENDON = Path(__file__).parent / "data" / "mjcf" / "tendon.xml"
MOTORS = re.compile(r"<actuator>.*</actuator>", re.S)


def variant(tmp_path: Path, actuators: str, source: Path = ARM) -> Path:
    """The MJCF with its <actuator> block replaced (written beside nothing it includes)."""
    text = source.read_text()
    block = f"<actuator>{actuators}</actuator>"
    text = (
        MOTORS.sub(block, text)
        if MOTORS.search(text)
        else text.replace("</mujoco>", f"{block}</mujoco>")
    )
    path = tmp_path / source.name
    path.write_text(text)
    return path


def plant_of(mjcf: Path, robot: tsmc.Robot) -> MujocoPlant:
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", mjcf=str(mjcf))
    return MujocoPlant(sc, robot, np.arange(robot.nv))


def test_the_torque_through_motors_moves_the_arm_as_qfrc_applied_does(tmp_path):
    robot = load_robot(ARM, locked=["finger"])
    through_motors = plant_of(ARM, robot)
    direct = plant_of(variant(tmp_path, ""), robot)
    assert list(through_motors.motors.names) == ["m_shoulder", "m_elbow", "m_wrist"]
    assert not direct.motors.any
    rng = np.random.default_rng(1)
    q0 = np.array([0.3, -0.5, 0.2])
    for plant in (through_motors, direct):
        plant.start(q0, np.zeros(3))
    for k in range(400):  # random torques inside every motor's range
        tau = rng.uniform(-1.0, 1.0, 3) * [50.0, 12.0, 3.0]
        for plant in (through_motors, direct):
            plant.hold(tau)
            plant.advance(k * 1e-3, 1e-3, 2)
        np.testing.assert_allclose(through_motors.data.ctrl, tau / [50.0, 20.0, 2.0], rtol=1e-15)
    np.testing.assert_allclose(through_motors.q, direct.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(through_motors.dq, direct.dq, rtol=0, atol=1e-10)
    assert float(np.abs(direct.q - q0).max()) > 0.1  # (it moved)


def test_a_motor_clamps_the_torque_where_mujoco_does_and_the_plant_reports_it():
    robot = load_robot(ARM, locked=["finger"])
    plant = plant_of(ARM, robot)
    plant.start(np.zeros(3), np.zeros(3))
    # shoulder: ctrlrange 1.2 x gear 50; elbow: forcerange 0.75 x gear 20; wrist: no limit
    held = plant.hold(np.array([100.0, -100.0, 7.0]))
    np.testing.assert_array_equal(held, [60.0, -15.0, 7.0])
    plant.advance(0.0, 1e-3, 1)
    np.testing.assert_allclose(plant.data.qfrc_actuator[:3], [60.0, -15.0, 7.0], rtol=1e-12)


def test_a_run_on_an_mjcf_with_motors_stays_within_their_limits():
    robot = load_robot(ARM, locked=["finger"])
    sc = tsmc.robot_tracking(robot).with_options(plant="mujoco", duration=3.0)  # (window 2-3 s)
    result = simulate(sc, "theorem2", discretization="implicit", estimator="tde")
    assert result.ok and result.max_error().max() < 1e-3, result.message
    assert float(np.abs(result.tau[:, 0]).max()) <= 60.0 + 1e-9
    assert float(np.abs(result.tau[:, 1]).max()) <= 15.0 + 1e-9


@pytest.mark.parametrize(
    ("actuator", "message"),
    [
        ('<position name="p_elbow" joint="elbow" kp="100"/>',
         r"actuator 'p_elbow' is a position servo \(kp = 100\) on joint 'elbow'"),
        ('<position name="pd" joint="elbow" kp="100" kv="3"/>',
         r"actuator 'pd' is a position servo \(kp = 100, kv = 3\) on joint 'elbow'"),
        ('<velocity name="v_wrist" joint="wrist" kv="5"/>',
         r"actuator 'v_wrist' is a velocity servo \(kv = 5\) on joint 'wrist'"),
        ('<intvelocity name="iv" joint="shoulder" kp="30" actrange="-1 1"/>',
         r"actuator 'iv' is a integrated-velocity servo \(kp = 30\) on joint 'shoulder'"),
        ('<damper name="brake" joint="elbow" kv="2" ctrlrange="0 1"/>',
         r"actuator 'brake' is a damper or other affine-gain actuator on joint 'elbow'"),
        ('<motor name="a" joint="elbow"/><motor name="b" joint="elbow"/>',
         r"joint 'elbow' has two motors \('a' and 'b'\)"),
    ],
)  # fmt: skip
def test_a_servo_on_a_controlled_joint_is_an_error_that_names_it(tmp_path, actuator, message):
    robot = load_robot(ARM, locked=["finger"])
    with pytest.raises(InvalidInputError, match=f"^mjcf: {message}"):
        plant_of(variant(tmp_path, actuator), robot)


def test_a_motor_through_a_tendon_on_controlled_joints_is_refused(tmp_path):
    path = variant(tmp_path, '<motor name="pull" tendon="coupling"/>', source=TENDON)
    with pytest.warns(tsmc.MJCFWarning):
        robot = load_robot(path)
    with pytest.raises(InvalidInputError, match=r"motor 'pull' drives 'j1', 'j2' through a tendon"):
        plant_of(path, robot)


def test_an_actuator_on_a_locked_joint_is_switched_off_and_the_joint_held(tmp_path):
    motors = '<motor name="m_shoulder" joint="shoulder" gear="50"/>'
    path = variant(tmp_path, motors + '<position name="grip" joint="finger" kp="500"/>')
    robot = load_robot(path, locked={"finger": 0.03})
    plant = plant_of(path, robot)
    assert plant.motors.switched_off == ("grip",)
    plant.start(np.zeros(3), np.zeros(3))
    for k in range(300):  # the servo's set point is 0: switched on, it would pull the finger
        plant.hold(np.array([5.0, -2.0, 0.3]))
        plant.advance(k * 1e-3, 1e-3, 2)
    assert abs(float(plant.data.qpos[3]) - 0.03) < 1e-4
    assert float(plant.data.actuator_force[1]) == 0.0
