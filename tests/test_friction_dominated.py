"""Friction the model gets wrong on light joints (issue 24): where a damping outruns the period.

A joint whose damping's time constant M_jj/F_d is below two control periods is named before the
run and in the verdict; ``viscous_from`` chooses the velocity its compensation multiplies.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from tsmc import InvalidInputError, TSMCController, simulate
from tsmc.control.controller import FRICTION_DOMINATED, friction_dominated


def test_friction_dominated_joints_are_those_whose_damping_outruns_two_periods():
    """z1 at 1 kHz: F_d T / M_jj(neutral) by hand; joint6 and the gripper are above 0.5."""
    model = tsmc.load_robot("z1").model
    M = pin.crba(model, model.createData(), pin.neutral(model))
    ratio = model.damping * 1e-3 / np.diag(M)
    np.testing.assert_array_equal(
        friction_dominated(model, model.damping, 1e-3), ratio >= FRICTION_DOMINATED
    )
    assert friction_dominated(model, model.damping, 1e-3).tolist() == [False] * 5 + [True] * 2
    assert not friction_dominated(model, model.damping, 1e-5).any()  # at 100 kHz, none


def test_the_controller_names_friction_dominated_joints_it_compensates():
    named = r"friction-dominated joints.*joint6 \(M/F_d \d+ µs\)"
    with pytest.warns(tsmc.TsmcWarning, match=named):
        TSMCController(tsmc.load_robot("z1"), "theorem2")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TSMCController(tsmc.load_robot("z1"), "theorem2", viscous_from="auto")
        TSMCController(tsmc.load_robot("z1"), "theorem2", known={"gravity", "coriolis"})
        TSMCController(tsmc.load_robot("panda"), "theorem2")


def test_viscous_from_reference_compensates_the_damping_at_the_reference_velocity():
    """u(reference) − u(measured) = F_d (q̇_d − q̇), joint by joint (paper arm, F_d = 5)."""
    robot = tsmc.load_robot("mobayen2021_3dof")
    q, dq = np.array([0.1, -0.2, 0.3]), np.array([0.4, -0.5, 0.6])
    qd, dqd = np.array([0.0, 0.1, 0.2]), np.array([-0.3, 0.2, 0.1])
    torques = {}
    for source in ("measured", "reference", "auto"):
        controller = TSMCController(robot, "theorem2", viscous_from=source)
        torques[source] = controller.compute(q, dq, qd, dqd)
    expected = robot.damping * (dqd - dq)
    np.testing.assert_allclose(torques["reference"] - torques["measured"], expected, rtol=1e-12)
    np.testing.assert_array_equal(torques["auto"], torques["measured"])  # none dominated


def test_auto_takes_the_reference_only_on_the_friction_dominated_joints():
    with pytest.warns(tsmc.TsmcWarning):
        measured = TSMCController(tsmc.load_robot("z1"), "theorem2")
    auto = TSMCController(tsmc.load_robot("z1"), "theorem2", viscous_from="auto")
    np.testing.assert_array_equal(auto.viscous_reference, [0, 0, 0, 0, 0, 1, 1])
    np.testing.assert_array_equal(measured.viscous_reference, np.zeros(7))


def test_a_bad_viscous_from_is_an_error_naming_it():
    with pytest.raises(InvalidInputError, match="viscous_from") as info:
        TSMCController(tsmc.load_robot("mobayen2021_3dof"), "theorem2", viscous_from="sampled")
    assert info.value.argument == "viscous_from"


def test_z1_without_the_friction_it_compensates_diverges_measured_and_holds_auto():
    """The plant's friction off, the URDF's compensated: implicit + TDE, 1 s of the default task.

    Measured: from q̇ it diverges at 0.013 s on the gripper (F_d T / M = 3.1); from q̇_d on the
    two friction-dominated joints it runs (0.19 rad over 10 s: docs/hardware.md).
    """
    sc = tsmc.robot_tracking("z1", duration=1.0).with_options(friction=False)
    options = {"discretization": "implicit", "estimator": "tde"}
    with pytest.warns(tsmc.TsmcWarning):
        measured = simulate(sc, "theorem2", **options)
    assert measured.status == "diverged" and measured.t[-1] < 0.05
    auto = simulate(sc, "theorem2", viscous_from="auto", **options)
    assert auto.ok and np.abs(auto.e).max() < 0.5
    assert auto.friction_dominated == ("joint6", "jointGripper")
    assert "friction-dominated" in auto.verdict_text() and "jointGripper" in auto.verdict_text()
    assert auto.info["friction_dominated"] == ["joint6", "jointGripper"]
    assert auto.controller_options["viscous_from"] == "auto"
