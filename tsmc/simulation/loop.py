r"""Closed-loop simulation: an honest plant, sampled-data control, and the result as data.

tsmc's plant (:mod:`tsmc.simulation.plants.rk4`) is Pinocchio's forward dynamics
(``pin.aba``) of the *plant's* model — which may differ from the controller's nominal model
(a payload, scaled masses) — plus what ``aba`` leaves out: the URDF's viscous and Coulomb
friction (``pin.aba`` ignores ``model.damping`` and ``model.friction``), a scenario's passive
springs, and external disturbance torques:

.. math:: M_p(q)\ddot q + n_p(q, \dot q) = S^\top \kappa u - F_d \dot q
          - F_s \operatorname{sgn}(\dot q) - K q + \tau_{ext}(t, q, \dot q)

with :math:`\kappa` the input gain (the pendulum's :math:`I_p`) and sgn(0) = 0. MuJoCo can be
the plant instead (:mod:`tsmc.simulation.plants.mujoco`); both are a
:class:`~tsmc.simulation.plants.base.Plant`, chosen by ``Scenario.plant``.

Sampled data, as on a real robot: the controller runs at ``control_rate`` and its output is
held (zero-order hold) over the period, during which the plant is integrated by fixed-step
RK4 with ``substeps`` steps; friction and the disturbance are evaluated at every RK4 stage.
Sensor noise, if any, is added to what the controller sees, never to the plant's state;
position encoders, if any, then round the measured configuration to whole counts. Between the
controller and the plant, the drives (:mod:`.drives`) delay the command by whole periods
(``Scenario.delay``) and limit its rate (``Scenario.rate_limit``) before the plant clips it at
the effort limits (``Scenario.torque_limit``).

:func:`simulate` is a pipeline of named stages: the arguments checked (:func:`_timing`), the
controller built (:mod:`.options`), the drives checked (:mod:`.drives`), the initial state, the
plant built by its engine (:mod:`.plants`), the sensors (:mod:`.sensors`), the loop run
(:class:`_Loop`, the only code run per control period), and the result recorded
(:mod:`.recording`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, TsmcError, TsmcWarning
from . import model_check
from .dofs import dof_name
from .drives import Drives
from .guard_events import warn_guard_events
from .options import controller_option_names, run_controller
from .plants import PLANTS, Plant, plant_class
from .recording import Recorder, Samples, result_of
from .result import SimulationResult
from .scenario import Payload, Reference, Scenario
from .sensors import Sensors

if TYPE_CHECKING:
    from ..control.controller import TSMCController
    from ..control.laws import Law

__all__ = [
    "PLANTS",
    "Payload",
    "Scenario",
    "SimulationResult",
    "controller_option_names",
    "simulate",
]


def simulate(
    scenario: Scenario,
    law: str | Law = "barrier",
    *,
    controller: TSMCController | None = None,
    duration: float | None = None,
    control_rate: float | None = None,
    substeps: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    plant: str | None = None,
    **options: Any,
) -> SimulationResult:
    """Run ``law`` on ``scenario`` in closed loop and return every sample and its measures.

    Args:
        scenario: the robot, plant, task and timing.
        law: the control law, a name or a :class:`tsmc.Law` object (ignored if
            ``controller`` is given); the scenario's gains apply to a named law only.
        controller: a controller of your own (its robot must be the scenario's); it is
            ``reset()`` first, and no ``**options`` may be given beside it. Default:
            ``TSMCController(scenario.robot, law, ...)`` with the scenario's known terms,
            actuation, controller options and gains for ``law``, updated by ``options``.
        duration: override of the scenario's duration [s].
        control_rate: override of the scenario's controller rate [Hz].
        substeps: override of the scenario's integrator steps per control period (RK4 steps
            on tsmc's plant, MuJoCo steps on MuJoCo's).
        progress: called as ``progress(step, n_steps)`` every control period (e.g. a
            progress bar's update).
        plant: override of the scenario's physics engine, ``"pinocchio"`` (tsmc's plant:
            ABA and RK4, :mod:`tsmc.simulation.plants.rk4`) or ``"mujoco"``
            (:mod:`tsmc.mujoco`, the extra ``pin-tsmc[mujoco]``).
        **options: gains for ``law``, on top of the scenario's, and options of
            :class:`tsmc.TSMCController` (``saturate``, ``coulomb_from``, ``backend``,
            ``printed_lambda``, ...: every keyword-only parameter of its constructor but
            ``known``, ``actuated``, ``outputs`` and ``dt``, see
            :func:`controller_option_names`), on top of ``scenario.controller_options``.

    Returns:
        The result; a run that diverges (a non-finite state, a joint faster than
        ``scenario.max_speed``, or a controller error on such a state) stops early with
        ``status == "diverged"`` and a message naming the joint and the time.

    Raises:
        InvalidInputError: a bad duration, rate, substeps, initial state, plant, drive
            (``delay``, ``rate_limit``) or encoder setting, a keyword argument simulate sets
            itself (``known``, ``actuated``, ``outputs``, ``dt``), or a controller option
            beside ``controller=`` (it is already built).
        InvalidGainError: a keyword argument that is neither an option of the controller
            nor a gain of the law, a gain beside ``controller=``, or a gain out of range (the
            controller checks the values).
        SingularInertiaError: the plant's M(q0) is singular or nearly so (a robot loaded with
            ``allow_singular=True``): it has no forward dynamics.
    """
    timing = _timing(scenario, duration, control_rate, substeps, plant)
    _warn_empty_window(scenario.window_start, timing.duration)
    controller = run_controller(scenario, law, controller, timing.dt, options)
    drives = Drives.of(
        scenario, timing.dt, controller.actuated, _input_gain(scenario, controller.n_inputs)
    )
    q0, dq0 = _initial_state(scenario, controller.robot.model)
    physics, timing = _plant(scenario, controller, q0, timing)
    checked = model_check.check(scenario, controller, q0, timing.dt)
    sensors = Sensors.of(scenario, controller.robot.model, physics.integrate, timing.dt)
    loop = _Loop(scenario, controller, physics, sensors, drives, timing, q0)
    status, message = loop.run(q0, dq0, progress)
    result = replace(loop.result(status, message), model_check=checked)
    warn_guard_events(controller, result, timing.dt)
    return result


def _warn_empty_window(window_start: float, duration: float) -> None:
    """A metric window that holds no sample: said before the run, not found as NaN after it."""
    if window_start >= duration:
        warnings.warn(
            f"window_start = {window_start:g} s is not before the run's end ({duration:g} s): "
            "the metric window is empty, so max_error, rms_error, hf_fraction and the verdict "
            "have no sample (NaN); give window_start < duration (tsmc run and a study measure "
            "a short run over its second half)",
            TsmcWarning,
            stacklevel=3,
        )


@dataclass(frozen=True)
class _Timing:
    """A run's engine and timing, checked: simulate's overrides of the scenario's applied.

    Attributes:
        engine: the plant's class (``Scenario.plant``, or simulate's ``plant=``).
        duration: the simulated time [s].
        rate: the control rate [Hz].
        dt: the control period [s].
        n_steps: the number of control periods.
        substeps: the integrator steps per period, or None (the engine's choice).
    """

    engine: type[Plant]
    duration: float
    rate: float
    dt: float
    n_steps: int
    substeps: int | None


def _timing(
    scenario: Scenario,
    duration: float | None,
    control_rate: float | None,
    substeps: int | None,
    plant: str | None,
) -> _Timing:
    """The arguments: the engine, duration, rate and substeps of the run, checked.

    Raises:
        InvalidInputError: an unknown engine, a scenario the engine refuses (an MJCF for
            tsmc's plant), a duration or rate not > 0 or not finite, substeps not an integer
            >= 1, or a duration shorter than one control period.
    """
    duration = scenario.duration if duration is None else float(duration)
    rate = scenario.control_rate if control_rate is None else float(control_rate)
    substeps = scenario.substeps if substeps is None else substeps
    engine = plant_class(scenario.plant if plant is None else plant)
    engine.check(scenario)
    if not (math.isfinite(duration) and duration > 0):
        raise InvalidInputError("duration", f"expected a time > 0 in seconds, got {duration}")
    if not (math.isfinite(rate) and rate > 0):
        raise InvalidInputError("control_rate", f"expected a rate > 0 in Hz, got {rate}")
    dt = 1.0 / rate
    if substeps is not None and not (isinstance(substeps, int | np.integer) and substeps >= 1):
        raise InvalidInputError("substeps", f"expected an integer >= 1, got {substeps!r}")
    n_steps = round(duration * rate)
    if n_steps < 1:
        raise InvalidInputError(
            "duration", f"{duration} s is shorter than one control period ({dt} s)"
        )
    return _Timing(engine, duration, rate, dt, n_steps, substeps)


def _initial_state(scenario: Scenario, model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """The initial state ``(q0, dq0)``: the scenario's (new arrays), or its defaults.

    Raises:
        InvalidInputError: (``q0``, ``dq0``) of the wrong shape.
    """
    q = pin.neutral(model) if scenario.q0 is None else np.array(scenario.q0, dtype=float)
    if q.shape != (model.nq,):
        raise InvalidInputError("q0", f"expected shape ({model.nq},), got {q.shape}")
    dq = np.zeros(model.nv) if scenario.dq0 is None else np.array(scenario.dq0, dtype=float)
    if dq.shape != (model.nv,):
        raise InvalidInputError("dq0", f"expected shape ({model.nv},), got {dq.shape}")
    return q, dq


def _plant(
    scenario: Scenario, controller: TSMCController, q0: np.ndarray, timing: _Timing
) -> tuple[Plant, _Timing]:
    """The plant, built by its engine; the timing with the plant's substeps.

    The plant follows the controller's backend where it can (tsmc's: compiled when the
    controller is, with the same results).
    """
    plant, substeps = timing.engine.for_run(
        scenario,
        controller.robot,
        controller.actuated,
        q0=q0,
        dt=timing.dt,
        substeps=timing.substeps,
        backend=getattr(controller, "backend", "python"),
    )
    return plant, replace(timing, substeps=substeps)


def _input_gain(scenario: Scenario, n_in: int) -> np.ndarray:
    """κ per actuated input: the plant's torque is κ u (ones without ``Scenario.input_gain``)."""
    if scenario.input_gain is None:
        return np.ones(n_in)
    return np.broadcast_to(np.asarray(scenario.input_gain, float), (n_in,)).copy()


class _Hold:
    """The reference that holds a configuration: ``t -> (q0, 0, 0)``."""

    def __init__(self, q0: np.ndarray, nv: int) -> None:
        self.q0, self.zero = q0, np.zeros(nv)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.q0, self.zero, self.zero


def _sampled(reference: Reference, timing: _Timing) -> Samples | None:
    """The reference at every control instant, if it can be sampled at once, else None.

    A reference with a ``sample(times)`` method (see :mod:`tsmc.trajectories`) is: the loop
    then reads rows, and the recorder keeps the arrays.
    """
    sample = getattr(reference, "sample", None)
    return None if sample is None else sample(np.arange(timing.n_steps) * timing.dt)


class _Loop:
    """The sampled-data loop of a run, set up: reference, input gain and recorder.

    Args:
        scenario: the run's scenario.
        controller: the run's controller.
        plant: the run's plant.
        sensors: the run's sensors, or None (ideal).
        drives: the run's drives (delay and rate limit) between the controller and the plant.
        timing: the run's timing, with the plant's substeps.
        q0: the initial configuration (the reference of a scenario without one holds it).
    """

    def __init__(
        self,
        scenario: Scenario,
        controller: TSMCController,
        plant: Plant,
        sensors: Sensors | None,
        drives: Drives,
        timing: _Timing,
        q0: np.ndarray,
    ) -> None:
        model = controller.robot.model
        self.scenario, self.controller, self.plant = scenario, controller, plant
        self.sensors, self.timing, self.max_speed = sensors, timing, scenario.max_speed
        self.drives = drives
        self.kappa = _input_gain(scenario, controller.n_inputs)
        task = getattr(controller, "task", None)
        if scenario.reference is not None:
            self.reference = scenario.reference
        elif task is not None:  # hold the frame where it starts
            start = task.placement(q0) if task.kind == "pose" else task.position(q0)
            self.reference = _Hold(start, task.dim)
        else:
            self.reference = _Hold(q0.copy(), model.nv)
        n_out, n_in = controller.n_outputs, controller.n_inputs
        samples = _sampled(self.reference, timing)
        self.recorder = Recorder(
            timing.n_steps, model.nq, model.nv, n_out, n_in, controller, timing.dt, samples
        )

    def run(
        self, q: np.ndarray, dq: np.ndarray, progress: Callable[[int, int], None] | None
    ) -> tuple[str, str]:
        """Run the loop from ``(q, dq)``: per control period, measure, control, hold, step.

        Each period reads the reference and the sensors (if not ideal), computes the control,
        passes it through the drives (if not ideal: the command due this period, rate
        limited), holds the actuators' torque κ u and advances the plant over the period; the
        recorder takes the sample, the command u and the torque held (its ``n`` is set to the
        periods run). This is the only code run per
        period: what it calls is bound to local names before the loop.

        Returns:
            ``(status, message)``: ``"ok"``, or ``"diverged"`` with what happened and when (a
            state the controller refused, a non-finite state or a joint faster than
            ``max_speed``).
        """
        plant, controller, recorder, kappa = self.plant, self.controller, self.recorder, self.kappa
        model, reference, max_speed = controller.robot.model, self.reference, self.max_speed
        dt, n_steps, substeps = self.timing.dt, self.timing.n_steps, self.timing.substeps
        samples = recorder.reference
        if samples is not None:
            sampled_qd, sampled_dqd, sampled_ddqd = samples
        tau_full = np.zeros(model.nv)
        unit_gain = bool(np.all(kappa == 1.0))  # u = torque / κ and κ u are then the torque itself
        every_joint = controller.n_inputs == model.nv and bool(
            np.all(controller.actuated == np.arange(model.nv))
        )
        measure = None if self.sensors is None else self.sensors.read
        compute, record, actuated = controller.compute, recorder.record, controller.actuated
        hold, advance = plant.hold, plant.advance
        drives = self.drives
        drive = None if drives.ideal else drives.command
        settle = drives.applied if drives.rate_limited else None
        drives.start(None if drives.ideal else controller.holding_torque(q, dq))
        plant.start(q, dq)
        for k in range(n_steps):  # (u: the command, recorded; applied: what the drives pass on)
            t = k * dt
            if samples is None:
                qd, dqd, ddqd = reference(t)
            else:
                qd, dqd, ddqd = sampled_qd[k], sampled_dqd[k], sampled_ddqd[k]
            if measure is None:
                q_meas, dq_meas = q, dq
            else:
                q_meas, dq_meas = measure(q, dq)
            try:
                torque = compute(q_meas, dq_meas, qd, dqd, ddqd, dt)
            except TsmcError as exc:
                recorder.n = k
                return "diverged", f"controller refused the state at t = {t:.4g} s: {exc}"
            if unit_gain:
                u = torque
                applied = torque if drive is None else drive(torque)
            else:
                u = torque / kappa
                applied = kappa * (u if drive is None else drive(u))
            if every_joint:
                tau_full = applied
            else:
                tau_full[:] = 0.0
                tau_full[actuated] = applied
            # The torque held over the period, clipped at the limits if the plant has them.
            held = hold(tau_full)
            if settle is not None:
                settle(held)
            record(k, q, dq, qd, dqd, ddqd, u, held, controller)
            q, dq, suspect = advance(t, dt, substeps)
            if suspect and (why := _divergence(q, dq, max_speed, plant, model)) is not None:
                recorder.n = k + 1
                return "diverged", f"diverged at t = {t + dt:.4g} s: {why}"
            if progress is not None:
                progress(k + 1, n_steps)
        recorder.n = n_steps
        return "ok", f"ran {self.timing.duration:g} s at {self.timing.rate:g} Hz"

    def result(self, status: str, message: str) -> SimulationResult:
        """The result: the samples of the run, what it was and how it ended."""
        encoders = None if self.sensors is None else self.sensors.encoders
        return result_of(
            self.recorder,
            self.scenario,
            self.controller,
            rate=self.timing.rate,
            duration=self.timing.duration,
            substeps=self.timing.substeps,
            kappa=self.kappa,
            encoder_resolution=None if encoders is None else encoders.recorded,
            delay=self.drives.delay,
            rate_limit=self.drives.rate_limit,
            plant=self.plant.name,
            status=status,
            message=message,
        )


def _divergence(
    q: np.ndarray, dq: np.ndarray, max_speed: float, plant: Plant, model: pin.Model
) -> str | None:
    """Why the state the plant flagged has diverged, or None if it has not.

    The first offending DoF (by its velocity), else a non-finite configuration; a state that
    passes both is the plant's own report (:attr:`Plant.divergence_report`: None when its
    flag is only a hint).
    """
    # A NaN fails the comparison, an inf exceeds the bound: one test on dq, one on q.
    if np.abs(dq).max() <= max_speed and np.isfinite(q).all():
        return plant.divergence_report
    bad = np.flatnonzero(~np.isfinite(dq) | (np.abs(dq) > max_speed))
    if bad.size:
        i = int(bad[0])
        return f"joint {dof_name(model, i)!r} (velocity {dq[i]:.3g} rad/s)"
    return "the configuration is not finite"  # with finite velocities
