"""The model–plant check (issue 26): synthetic pairs, one parameter changed at a time.

Identical models give an empty report; each change is named on exactly its joint and
quantity; a compensated damping the plant lacks on a joint whose M_jj/Δc is below the period
is the danger; ``simulate`` records the check and warns of the danger before the run.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import robot
from tsmc import InvalidInputError, compare_models


def changed(name: str, **per_joint: tuple[int, float]) -> pin.Model:
    """A copy of the robot's model with one joint's damping, friction, armature or limit set."""
    model = robot(name).model.copy()
    for attribute, (i, value) in per_joint.items():
        values = np.array(getattr(model, attribute), dtype=float)
        values[i] = value
        setattr(model, attribute, values)
    return model


def named(comparison) -> set[tuple[str, str]]:
    return {(d.joint, d.quantity) for d in comparison.differences}


def test_identical_models_give_an_empty_report():
    comparison = compare_models("panda", robot("panda").model.copy())
    assert comparison.same and not comparison.differences and not comparison.dangers
    assert "within 0.01" in comparison.table()
    np.testing.assert_array_equal(comparison.inertia, 0.0)


@pytest.mark.parametrize(
    ("attribute", "quantity", "value"),
    [
        ("damping", "damping", 0.5),
        ("friction", "coulomb", 2.0),
        ("effortLimit", "effort_limit", 40.0),
    ],
)
def test_one_joint_parameter_changed_is_named_on_exactly_that_joint(attribute, quantity, value):
    plant = changed("ur5", **{attribute: (2, value)})
    comparison = compare_models("ur5", plant)
    joint = robot("ur5").joint_names[2]
    assert named(comparison) == {(joint, quantity)}
    (difference,) = comparison.differences
    assert difference.plant == pytest.approx(value)
    assert difference.model == pytest.approx(getattr(robot("ur5").model, attribute)[2])


def test_an_armature_changes_that_joints_inertia_and_nothing_else():
    plant = changed("ur5", armature=(4, 0.5))
    comparison = compare_models("ur5", plant)
    joint = robot("ur5").joint_names[4]
    assert named(comparison) == {(joint, "armature"), (joint, "inertia")}


def test_a_heavier_last_link_is_an_inertia_and_gravity_difference_not_a_danger():
    plant = robot("panda").model.copy()
    j = plant.getJointId("panda_joint7")
    plant.inertias[j] = plant.inertias[j] + pin.Inertia(
        2.0, np.array([0, 0, 0.1]), np.zeros((3, 3))
    )
    comparison = compare_models("panda", plant)
    quantities = {q for _, q in named(comparison)}
    assert quantities == {"inertia", "gravity"}
    assert not comparison.dangers
    assert ("panda_joint2", "gravity") in named(comparison)


def test_a_compensated_damping_the_plant_lacks_on_a_light_joint_is_the_danger():
    """The xarm7 of issue 26: an MJCF with 0.01 N m s/rad where the URDF says 2 to 10."""
    plant = robot("xarm7").model.copy()
    plant.damping = np.full(plant.nv, 0.01)
    comparison = compare_models("xarm7", plant)
    dangers = comparison.dangers
    assert [d.joint for d in dangers] == ["joint7"]  # the wrist: M_jj 1.4e-4 kg m², c 2
    assert dangers[0].quantity == "damping" and "negative damping" in dangers[0].why
    assert "! joint7" in comparison.table()
    # without the compensation (known without friction) nothing is dangerous
    assert not compare_models("xarm7", plant, compensated=False).dangers
    # nor at a period so short that the damping's time constant exceeds it
    assert not compare_models("xarm7", plant, dt=1e-5).dangers


def test_a_joint_one_side_lacks_is_reported_missing():
    comparison = compare_models(
        tsmc.load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"]), "panda"
    )
    assert comparison.missing == (
        "the model lacks 'panda_finger_joint1'",
        "the model lacks 'panda_finger_joint2'",
    )
    assert not comparison.same


def test_simulate_records_the_check_and_warns_of_the_danger_before_the_run(tmp_path):
    sc = tsmc.robot_tracking(robot("xarm7")).with_options(friction=False, duration=0.02)
    with pytest.warns(tsmc.TsmcWarning, match=r"model-plant check: joint7 damping 2 in the model"):
        result = tsmc.simulate(sc, "theorem2")
    check = result.model_check
    assert check["same"] is False
    joints = {d["joint"] for d in check["differences"] if d["dangerous"]}
    assert joints == {"joint7"}
    again = tsmc.SimulationResult.from_npz(result.to_npz(tmp_path / "run"))
    assert again.model_check == check


def test_a_run_on_its_own_model_records_that_the_plant_is_the_model():
    result = tsmc.simulate(tsmc.scenario("paper-3dof").with_options(duration=0.02), "theorem2")
    assert result.model_check["same"] is True and result.model_check["differences"] == []


def test_bad_comparison_arguments_name_them():
    with pytest.raises(InvalidInputError, match=r"^tolerance: expected a relative tolerance > 0"):
        compare_models("ur5", "ur5", tolerance=0)
    with pytest.raises(InvalidInputError, match=r"^dt: expected a period > 0"):
        compare_models("ur5", "ur5", dt=math.nan)
    with pytest.raises(InvalidInputError, match=r"^configurations: expected configurations of 6"):
        compare_models("ur5", "ur5", configurations=[np.zeros(3)])
