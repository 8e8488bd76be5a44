"""The model–plant check of a run: the plant the scenario describes against the controller's.

Before a run, :func:`check` builds the plant's model as the scenario makes it — the
controller's robot with the scenario's mass scales and payload (tsmc's plant, and MuJoCo's
compile of the URDF), or the MJCF the MuJoCo plant loads (``Scenario.mjcf``), each without its
friction if ``Scenario.friction`` is off — and compares the two with
:func:`tsmc.robots.comparison.compare_models` along the reference. Every difference is in the
result (:attr:`SimulationResult.model_check`, metrics.json); the dangerous ones (a damping
the controller compensates that the plant lacks, on a joint where that is a negative damping
faster than the period) are also a :class:`~tsmc.exceptions.TsmcWarning` before the run.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import TsmcWarning, warn
from ..robots.comparison import ModelComparison, compare_models
from ..robots.robot import Robot, load_robot
from .plants.base import link_scales, moving_bodies
from .plants.rk4 import _mismatched

if TYPE_CHECKING:
    from ..control.controller import TSMCController
    from .scenario import Scenario

__all__ = ["check", "plant_robot"]


def plant_robot(scenario: Scenario, robot: Robot) -> Robot:
    """The plant's model as a robot: what the scenario's plant integrates (see the module)."""
    if scenario.plant == "mujoco" and scenario.mjcf is not None:
        plant = load_robot(scenario.mjcf)
        model = _mismatched(plant.model, _in_plant_names(scenario, robot, plant))
    else:
        plant = robot
        model = _mismatched(robot.model, scenario)
    if not scenario.friction:
        model.damping = np.zeros(model.nv)
        model.friction = np.zeros(model.nv)
    return dataclasses.replace(plant, model=model)


def _in_plant_names(scenario: Scenario, robot: Robot, plant: Robot) -> Scenario:
    """The scenario's link scales and payload named as the MJCF plant names its bodies.

    The MuJoCo plant applies them to the bodies of the robot joints' mapped joints
    (``Scenario.joint_map``); so does the check's copy of the plant's model.
    """
    joint_map = dict(scenario.joint_map or {})
    model, theirs = robot.model, plant.model
    bodies = moving_bodies(theirs)
    scales = {}
    for j, factor in link_scales(model, scenario.link_mass_scale).items():
        target = joint_map.get(model.names[j], model.names[j])
        if theirs.existJointName(target):
            scales[bodies[theirs.getJointId(target) - 1]] = factor
    payload = scenario.payload
    if payload is not None:
        name = model.names[model.njoints - 1] if payload.joint is None else payload.joint
        payload = dataclasses.replace(payload, joint=joint_map.get(name, name))
    return dataclasses.replace(scenario, link_mass_scale=scales or None, payload=payload)


def check(scenario: Scenario, controller: TSMCController, q0: np.ndarray, dt: float) -> dict:
    """The comparison's summary (JSON-ready); warns, before the run, of what is dangerous."""
    robot = controller.robot
    plant = plant_robot(scenario, robot)
    comparison = compare_models(
        robot,
        plant,
        configurations=_along_reference(scenario, robot, q0),
        dt=dt,
        compensated=bool(getattr(controller.actuation, "friction", False)),
        joint_map=dict(scenario.joint_map or {}),
        held={dict(scenario.joint_map or {}).get(n, n) for n in robot.locked},
    )
    if comparison.dangers:
        warn(_warning(comparison), TsmcWarning)
    return comparison.summary()


def _along_reference(scenario: Scenario, robot: Robot, q0: np.ndarray) -> list[np.ndarray]:
    """q0 and the reference at five instants of the run (the configurations that matter)."""
    qs = [np.asarray(q0, dtype=float)]
    if scenario.reference is not None:
        for t in np.linspace(0.0, scenario.duration, 5):
            qd = np.asarray(scenario.reference(float(t))[0], dtype=float)
            if qd.shape == (robot.nq,) and np.isfinite(qd).all():
                qs.append(qd)
    return qs


def _warning(comparison: ModelComparison) -> str:
    """One message naming each dangerous difference."""
    parts = [f"{d.joint} {d.quantity} {d.model:.3g} in the model, {d.plant:.3g} in the plant"
             for d in comparison.dangers]  # fmt: skip
    why = comparison.dangers[0].why
    return (
        f"model-plant check: {'; '.join(parts)}: {why} (tsmc.compare_models shows every "
        "difference; compensate only what the plant has: known without 'friction', "
        "viscous_from='reference', or the plant's own values in the model)"
    )
