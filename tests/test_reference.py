"""tsmc.reference: the shipped URDFs are what the parameters generate, and the back-out is right."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from tsmc.reference import (
    PAPER_3DOF,
    PAPER_PENDULUM,
    ThreeLinkArmParameters,
    rotary_pendulum_urdf,
    three_link_arm_urdf,
)

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"


@pytest.mark.parametrize(
    ("filename", "build"),
    [
        ("mobayen2021_3dof.urdf", three_link_arm_urdf),
        ("mobayen2021_pendulum.urdf", rotary_pendulum_urdf),
    ],
)
def test_committed_urdf_is_what_the_generator_writes(filename, build):
    assert (URDF_DIR / filename).read_text() == build(), "run: python urdf/generate.py"


def test_pendulum_rod_backed_out_from_eq42_constants_reproduces_them():
    p = PAPER_PENDULUM
    m, l, r = p.m_p, p.l_p, p.r_a
    assert m * l**2 / 3 == pytest.approx(0.125, rel=1e-12)
    assert m * r * l / 2 == pytest.approx(0.237, rel=1e-12)
    assert m * 9.81 * l / 2 == pytest.approx(6.052, rel=1e-12)
    assert m * r**2 + p.J_b == pytest.approx(3.291, rel=1e-12)
    # The numbers quoted in docs/reference_robots.md.
    backed_out = (round(m, 4), round(l, 4), round(r, 4), round(p.J_b, 4))
    assert backed_out == (4.0596, 0.3039, 0.3842, 2.6919)


def test_gear_ratio_other_than_one_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="exact only for unit gear ratios"):
        three_link_arm_urdf(ThreeLinkArmParameters(k_r=(1.0, 2.0, 1.0)))


def test_3dof_gravity_torque_at_horizontal_matches_statics():
    """All links horizontal: joint 1 holds every mass at its lever arm."""
    robot = tsmc.load_robot("mobayen2021_3dof")
    tau = pin.computeGeneralizedGravity(robot.model, robot.data(), np.zeros(3))
    p, g = PAPER_3DOF, 9.81
    lever1 = (
        p.m_l[0] * p.l[0]
        + (p.m_m[1] + p.m_l[1]) * p.a[0]
        + p.m_l[1] * p.l[1]
        + p.m_m[2] * (p.a[0] + p.a[1])
        + p.m_l[2] * (p.a[0] + p.a[1] + p.l[2])
    )
    assert tau[0] == pytest.approx(lever1 * g, abs=1e-9)
    assert tau[2] == pytest.approx(p.m_l[2] * p.l[2] * g, abs=1e-9)


def test_3dof_tool_frame_is_at_the_tip_and_positive_angles_raise_it():
    robot = tsmc.load_robot("mobayen2021_3dof")
    data = robot.data()
    frame = robot.model.getFrameId("tool")
    pin.framesForwardKinematics(robot.model, data, np.array([math.pi / 2, 0.0, 0.0]))
    np.testing.assert_allclose(data.oMf[frame].translation, [0.0, 0.0, 3.0], atol=1e-12)


def test_pendulum_is_upright_at_zero_and_its_joint_is_unactuated():
    robot = tsmc.load_robot("mobayen2021_pendulum")
    assert robot.joint_names == ("arm_joint", "pendulum_joint")
    np.testing.assert_array_equal(robot.effort_limit, [6.38 * 12.0, 0.0])
    data = robot.data()
    pin.forwardKinematics(robot.model, data, np.zeros(2))
    com = pin.centerOfMass(robot.model, data, np.zeros(2))
    assert com[2] > 0.25  # above the hub: the rod points up at α = 0
