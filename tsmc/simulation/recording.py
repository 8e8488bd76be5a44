"""What a run records: its samples, one row per control period, and its metadata.

:class:`Recorder` holds the samples as the loop takes them (preallocated, truncated to the
steps simulated); :func:`result_of` makes them a :class:`SimulationResult` with what the run
was: the law's gains, the controller's options, the plant, the sensors, the limits, the units.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..control.controller import friction_dominated
from .dofs import dof_name, dof_unit, q_index
from .result import SimulationResult, jsonable

if TYPE_CHECKING:
    from ..control.controller import TSMCController
    from ..control.task import FrameTask
    from ..robots.robot import Robot
    from .scenario import Scenario

__all__ = ["RECORDED_OPTIONS", "Recorder", "result_of"]

RECORDED_OPTIONS = (
    "discretization",
    "estimator",
    "tde_tau",
    "coulomb_from",
    "known_forces",
    "saturate",
    "backend",
    "delay",
    "rate_limit",
    "viscous_from",
    "eso_bandwidth",
    "eso_order",
    "velocity_filter",
    "levant_lipschitz",
)
"""The controller's options recorded in ``SimulationResult.controller_options`` (those it has).

Each read from the controller's attribute of that name, if it has one (a controller of an
earlier tsmc lacks some). A float that is not finite (``rate_limit``'s inf: none) is recorded
as None, so that the options go to JSON as JSON (metrics.json, a result's file).
"""

Samples = tuple[np.ndarray, np.ndarray, np.ndarray]


class Recorder:
    r"""Preallocated rows for a run, truncated to the steps actually simulated.

    The vectors of a sample (q, dq, u, tau, the error the controller measured, s, v, dhat for
    adaptive laws, the estimated error of an estimator that has one, and qd, dqd, ddqd unless
    the reference was sampled before the run) are side by side in one row of one matrix,
    written by one ``np.concatenate``: each numpy call on small vectors costs about the same
    whatever its size, and a row written per array cost eleven. The true error
    :math:`q \ominus q_d` of the plant's state is computed from q and q_d once, at the end.

    Args:
        n: the number of control periods of the run.
        nq: the configuration's size.
        nv: the velocity's size.
        n_out: the number of outputs.
        n_in: the number of actuated inputs.
        controller: the run's controller (what its law records: dhat, the barrier's phase).
        dt: the control period [s].
        reference: ``(qd, dqd, ddqd)`` sampled at every control instant before the run, or
            None (the loop then records each sample's reference).
    """

    def __init__(
        self,
        n: int,
        nq: int,
        nv: int,
        n_out: int,
        n_in: int,
        controller: TSMCController,
        dt: float,
        reference: Samples | None = None,
    ) -> None:
        self.n, self.dt = 0, dt
        law = controller.law
        self.adaptive = law.adaptation is not None
        self.reference = reference  # (qd, dqd, ddqd) sampled before the run, or None
        sizes = dict(q=nq, dq=nv, u=n_in, tau=nv, e_measured=n_out, s=n_out, v=n_out)
        if self.adaptive:
            sizes["dhat"] = n_out
        self.estimated = getattr(controller, "estimates_state", False)
        if self.estimated:
            sizes["e_estimated"] = n_out
        self.task = getattr(controller, "task", None)  # a task-space run's FrameTask
        if self.task is not None:  # the frame's target, its velocity and acceleration
            sizes.update(qd=self.task.target_size, dqd=n_out, ddqd=n_out)
        elif reference is None:
            sizes.update(qd=nq, dqd=nv, ddqd=nv)
        self.columns, end = {}, 0
        for name, size in sizes.items():  # the order of a sample in record()
            self.columns[name], end = slice(end, end + size), end + size
        self.rows = np.zeros((n, end))
        self.switched = np.zeros((n, n_out), dtype=bool) if law.barrier is not None else None
        self.singular = np.zeros(n, dtype=bool)  # (always False if fully actuated)
        self.fully_actuated = controller.fully_actuated
        self._controller = controller

    def record(
        self,
        k: int,
        q: np.ndarray,
        dq: np.ndarray,
        qd: np.ndarray,
        dqd: np.ndarray,
        ddqd: np.ndarray,
        u: np.ndarray,
        tau: np.ndarray,
        controller: TSMCController,
    ) -> None:
        """Write sample ``k``: the state, the reference, ``u``, ``tau`` and the controller's."""
        sample = (q, dq, u, tau, controller.e, controller.s, controller.v)
        if self.adaptive:
            sample += (controller.dhat,)
        if self.estimated:
            sample += (controller.e_estimated,)
        if self.task is not None:
            task = self.task
            sample += (task.target_row(qd), task.rate_row(dqd), task.rate_row(ddqd))
        elif self.reference is None:
            sample += (qd, dqd, ddqd)
        np.concatenate(sample, out=self.rows[k])
        if self.switched is not None:
            self.switched[k] = controller.switched
        if not self.fully_actuated:
            self.singular[k] = controller.actuation.singular

    def result(self, **meta: Any) -> SimulationResult:
        """The result of the ``n`` samples taken, with the metadata ``meta``."""
        n = self.n
        cut = {name: self.rows[:n, columns].copy() for name, columns in self.columns.items()}
        if not self.adaptive:
            cut["dhat"] = None
        if not self.estimated:
            cut["e_estimated"] = None
        if self.reference is not None:
            qd, dqd, ddqd = self.reference
            cut.update(qd=qd[:n].copy(), dqd=dqd[:n].copy(), ddqd=ddqd[:n].copy())
        controller = self._controller
        if self.task is not None:
            cut["e"] = task_error(self.task, cut["q"], cut["qd"])
        else:
            cut["e"] = true_error(controller.robot, controller.outputs, cut["q"], cut["qd"])
        # t_k = k dt, the very numbers the loop computed
        cut.update(t=np.arange(n) * self.dt, singular=self.singular[:n].copy())
        cut["switched"] = None if self.switched is None else self.switched[:n].copy()
        return SimulationResult(**meta, **cut, guard_events=self._controller.guard_events)


def true_error(robot: Robot, outputs: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    r"""The plant's tracking error :math:`q \ominus q_d` per output, one row per sample.

    ``q - qd`` where the robot's configuration space is a vector space
    (:attr:`Robot.is_euclidean`, the controller's own test: the very float operations its
    step does, so a run with ideal sensors records the error the controller saw, bit for
    bit), else ``pin.difference(qd, q)`` row by row.
    """
    if robot.is_euclidean:
        return (q - qd)[:, outputs]
    rows = np.empty((len(q), len(outputs)))
    for k in range(len(q)):
        rows[k] = pin.difference(robot.model, qd[k], q[k])[outputs]
    return rows


def task_error(task: FrameTask, q: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The plant's task error per sample: the frame at q against the target of that row."""
    rows = np.empty((len(q), task.dim))
    for k in range(len(q)):
        rows[k] = task.error(q[k], task.target_of_row(targets[k]))
    return rows


def result_of(
    recorder: Recorder,
    scenario: Scenario,
    controller: TSMCController,
    *,
    rate: float,
    duration: float,
    substeps: int,
    kappa: np.ndarray,
    encoder_resolution: float | tuple[float, ...] | None,
    plant: str,
    status: str,
    message: str,
    delay: int = 0,
    rate_limit: np.ndarray | None = None,
) -> SimulationResult:
    """The run's result: the recorder's samples, what the run was, and how it ended.

    Args:
        recorder: the run's samples.
        scenario: the run's scenario.
        controller: the run's controller.
        rate: the control rate [Hz].
        duration: the simulated time asked for [s].
        substeps: the plant's integrator steps per control period.
        kappa: the input gain per actuated input.
        encoder_resolution: the encoders' count size as recorded, or None.
        plant: the plant as the result names it (``Plant.name``).
        status: ``"ok"`` or ``"diverged"``.
        message: what happened, for a person.
        delay: the drives' delay, whole control periods (``Scenario.delay``, checked).
        rate_limit: the drives' rate limit per actuated input (inf where none), or None
            (``Scenario.rate_limit``, checked): what the run's commanded rate is judged
            against.
    """
    model = controller.robot.model
    task = getattr(controller, "task", None)
    outputs = (
        tuple(dof_name(model, i) for i in controller.outputs)
        if task is None
        else task.coordinate_names
    )
    return recorder.result(
        scenario=scenario.name,
        law=controller.law_name,
        robot=controller.robot.name,
        output_names=outputs,
        input_names=tuple(dof_name(model, i) for i in controller.actuated),
        control_rate=rate,
        window_start=scenario.window_start,
        settle_tol=scenario.settle_tol,
        status=status,
        message=message,
        substeps=int(substeps),
        duration=duration,
        encoder_resolution=encoder_resolution,
        plant=plant,
        delay=int(delay),
        rate_limit=() if rate_limit is None else tuple(float(x) for x in rate_limit),
        **{**_controller_metadata(controller), **_task_metadata(task)},
        **_scenario_metadata(scenario, controller, kappa),
    )


def _task_metadata(task: FrameTask | None) -> dict[str, Any]:
    """A task-space run's frame and kind; its outputs' units (m, rad) and no joint indices."""
    if task is None:
        return {}
    return {
        "task": {"frame": task.frame, "kind": task.kind, "axes": task.axes},
        "output_q_indices": (None,) * task.dim,
        "output_units": task.coordinate_units,
    }


def _controller_metadata(controller: TSMCController) -> dict[str, Any]:
    """What the result records of the controller: gains, known terms, options, units."""
    model = controller.robot.model
    gains = controller.law.parameters() if controller.gains is None else vars(controller.gains)
    options = {
        name: getattr(controller, name) for name in RECORDED_OPTIONS if hasattr(controller, name)
    }
    return {
        "gains": jsonable(gains),
        "known": tuple(sorted(controller.known)),
        "printed_lambda": controller.printed_lambda,
        "singular_events": int(controller.state.singular_events),
        "output_q_indices": tuple(q_index(model, i) for i in controller.outputs),
        "controller_options": _finite_or_none(jsonable(options)),
        "output_units": tuple(dof_unit(model, i) for i in controller.outputs),
        "friction_dominated": friction_dominated_names(controller),
        "locked": dict(controller.robot.locked),
    }


def friction_dominated_names(controller: TSMCController) -> tuple[str, ...]:
    """The controller's joints whose damping's time constant is below two periods, by name."""
    model = controller.robot.model
    dominated = friction_dominated(model, controller.robot.damping, controller.dt)
    return tuple(dof_name(model, i) for i in np.flatnonzero(dominated))


def _finite_or_none(value: Any) -> Any:
    """``value`` (JSON-ready) with every float that is not finite as None (JSON has no inf)."""
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _scenario_metadata(
    scenario: Scenario, controller: TSMCController, kappa: np.ndarray
) -> dict[str, Any]:
    """What the result records of the scenario: mismatch, noise, limits, robot, input units."""
    robot, model = controller.robot, controller.robot.model
    return {
        "mass_scale": scenario.mass_scale,
        "link_mass_scale": None
        if not scenario.link_mass_scale
        else {str(k): float(v) for k, v in scenario.link_mass_scale.items()},
        "payload": None if scenario.payload is None else jsonable(vars(scenario.payload)),
        "noise": (scenario.noise_q, scenario.noise_dq),
        "velocity": getattr(scenario, "velocity", "sensor"),
        "torque_limit": scenario.torque_limit,
        "input_unit": scenario.input_unit,
        # a URDF file by its absolute path: the result replays from any directory
        "robot_source": os.path.abspath(robot.source)  # (a symlink kept: its package folders)
        if Path(robot.source).is_file()
        else robot.source,
        "urdf": robot.urdf if robot.source == "<URDF string>" else None,
        "tracking_tol": float(
            scenario.settle_tol if scenario.tracking_tol is None else scenario.tracking_tol
        ),
        "input_limit": tuple(
            # (Pinocchio's "no limit" of a model built in code is 1.8e308, not inf)
            float(x) if x < 1e300 else math.inf
            for x in controller.effort_limit / np.abs(np.where(kappa == 0, 1.0, kappa))
        )
        if scenario.rated_limits
        else (),
        "input_units": tuple(
            scenario.input_unit
            if scenario.input_unit != "N m"  # the scenario's own unit (the pendulum's volts)
            else ("N" if dof_unit(model, i) == "m" else "N m")
            for i in controller.actuated
        ),
    }
