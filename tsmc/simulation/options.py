"""The controller of a run: simulate's keyword arguments split into options and gains, and built.

:func:`simulate` passes on to :class:`tsmc.TSMCController` every keyword-only option of its
constructor (:func:`controller_option_names`, read from its signature) except those it sets
itself; the other keyword arguments are gains of the law. :func:`run_controller` builds the
run's controller from them, or checks and resets the one given.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import TSMCController
from ..control.laws import REGISTRY, Law, gain_names
from ..exceptions import InvalidGainError, InvalidInputError
from ..robots.robot import load_robot

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["SIMULATE_SETS", "controller_option_names", "run_controller"]

SIMULATE_SETS = {
    "known": "simulate takes it from the scenario: set Scenario.known",
    "actuated": "simulate takes it from the scenario: set Scenario.actuated",
    "outputs": "simulate takes it from the scenario: set Scenario.outputs",
    "dt": "simulate sets it from the control rate: give control_rate= instead",
}
"""Keyword arguments of TSMCController that simulate sets itself, and why."""


TASK_OPTIONS = ("posture", "posture_kp", "posture_kd", "singular_threshold", "max_damping")
"""The task-space controller's own options (a scenario with ``frame``)."""


def _task_controller(
    scenario: Scenario, law: str | Law, dt: float, options: dict, gains: dict
) -> TSMCController:
    """The TaskSpaceController of a task scenario (``Scenario.frame``)."""
    from ..control.task import FrameTask
    from ..control.task_controller import TaskSpaceController

    for name in ("actuated", "outputs"):
        if getattr(scenario, name) is not None:
            raise InvalidInputError(name, "a task scenario (frame=) drives every joint")
    robot = load_robot(scenario.robot)
    try:
        task = FrameTask(robot, scenario.frame, scenario.task_kind, scenario.task_axes)
    except InvalidInputError as exc:  # named as the scenario names them
        field = {"kind": "task_kind", "axes": "task_axes"}.get(exc.argument, exc.argument)
        raise InvalidInputError(field, str(exc).split(": ", 1)[1]) from None
    if scenario.reference is not None:
        _check_task_reference(scenario.reference, task)
    return TaskSpaceController(
        robot,
        task,
        law,
        known=scenario.known,
        dt=dt,
        **options,
        **{**scenario.gains_for(law), **gains},
    )


def _check_task_reference(reference: Any, task: Any) -> None:
    """A task scenario's reference at t = 0 is the frame's target, or an error naming it."""
    from ..control.task import as_pose, as_position

    what = "a position (3,)" if task.kind == "position" else "a pose (pin.SE3 or 4x4)"
    rates = {task.dim} | ({3} if task.axes is not None else set())
    try:
        target, velocity, acceleration = reference(0.0)
        (as_position if task.kind == "position" else as_pose)(target)
        shapes = {np.shape(velocity)[0] if np.ndim(velocity) == 1 else -1,
                  np.shape(acceleration)[0] if np.ndim(acceleration) == 1 else -1}  # fmt: skip
    except (InvalidInputError, TypeError, ValueError) as exc:
        raise InvalidInputError(
            "reference",
            f"a task scenario (frame={task.frame!r}) takes t -> (x_d, dx_d, ddx_d) with x_d "
            f"{what}: {exc}",
        ) from None
    if not shapes <= rates:
        raise InvalidInputError(
            "reference",
            f"a task scenario's velocity and acceleration have {task.dim} coordinates "
            f"({', '.join(task.coordinate_names)}), got {sorted(shapes)}",
        )


def controller_option_names() -> tuple[str, ...]:
    """The options :func:`simulate` passes on to :class:`tsmc.TSMCController`.

    Every keyword-only parameter of ``TSMCController.__init__`` (read from its signature, so
    the list follows the controller) except those simulate sets itself: ``known``,
    ``actuated``, ``outputs`` (from the scenario) and ``dt`` (from the control rate).
    """
    parameters = inspect.signature(TSMCController.__init__).parameters.values()
    return tuple(
        p.name for p in parameters if p.kind is p.KEYWORD_ONLY and p.name not in SIMULATE_SETS
    )


def _split_options(
    law: str | Law, given: Mapping[str, Any], scenario: Scenario
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(options, gains)`` of simulate's keyword arguments, each name checked.

    Options override the scenario's ``controller_options``; a name simulate sets itself is an
    :class:`InvalidInputError`, a name that is neither an option nor a gain of the law an
    :class:`InvalidGainError`, both naming it.
    """
    for name in scenario.controller_options:
        if name in SIMULATE_SETS:
            raise InvalidInputError(
                "controller_options", f"{name!r} is not an option here: {SIMULATE_SETS[name]}"
            )
    names = controller_option_names() + (TASK_OPTIONS if scenario.frame is not None else ())
    options, gains = {}, {}
    for name, value in given.items():
        if name in SIMULATE_SETS:
            raise InvalidInputError(name, SIMULATE_SETS[name])
        (options if name in names else gains)[name] = value
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    if isinstance(law, Law) or spec is not None:  # (an unknown law name: the controller says)
        names_of_law = gain_names(law)
        for name in gains:
            if name not in names_of_law:
                whose = (
                    "a law object carries its own gains (set them on the object)"
                    if spec is None
                    else f"law {law!r} has no such gain (its gains: {', '.join(names_of_law)})"
                )
                raise InvalidGainError(
                    name,
                    f"{whose}, and TSMCController has no such option (its options: "
                    f"{', '.join(names)})",
                )
    return {**scenario.controller_options, **options}, gains


def run_controller(
    scenario: Scenario,
    law: str | Law,
    controller: TSMCController | None,
    dt: float,
    options: Mapping[str, Any],
) -> TSMCController:
    """The run's controller: built from the scenario and ``options``, or ``controller`` reset.

    Args:
        scenario: the run's scenario (robot, known terms, actuation, options, gains).
        law: the law of a controller to build.
        controller: a controller of the user's own, or None.
        dt: the control period [s].
        options: simulate's other keyword arguments: options of the controller and gains of
            the law (none beside ``controller``).

    Raises:
        InvalidInputError: an argument simulate sets itself, or an option beside
            ``controller``.
        InvalidGainError: a name that is neither an option nor a gain, or a gain beside
            ``controller``.
    """
    if controller is None:
        options, gains = _split_options(law, options, scenario)
        if scenario.frame is not None:
            return _task_controller(scenario, law, dt, options, gains)
        return TSMCController(
            load_robot(scenario.robot),
            law,
            known=scenario.known,
            actuated=scenario.actuated,
            outputs=scenario.outputs,
            dt=dt,
            **options,
            **{**scenario.gains_for(law), **gains},
        )
    for name in options:  # nothing can reach a controller that is already built
        if name in SIMULATE_SETS:
            raise InvalidInputError(name, SIMULATE_SETS[name])
        if name in controller_option_names():
            raise InvalidInputError(
                name,
                "controller= is already built: give its options to TSMCController(...), "
                "or leave controller= out",
            )
        raise InvalidGainError(
            name,
            "controller= is already built: give its gains to TSMCController(...), or "
            "leave controller= out",
        )
    controller.reset()
    return controller
