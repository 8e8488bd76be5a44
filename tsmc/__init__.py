"""tsmc: adaptive and barrier-function terminal sliding mode control for any URDF robot.

Mobayen, Alattas and Assawinchaichote, "Adaptive Continuous Barrier Function Terminal Sliding
Mode Control Technique for Disturbed Robotic Manipulator", IEEE TCAS-I 68(10), 2021, on
Pinocchio's rigid-body dynamics.

The namespace holds what a user reaches for: the controller and the pieces of a law, robots,
simulation, studies, and the root error and warning. Every error and warning tsmc raises lives
in :mod:`tsmc.exceptions` and is importable from ``tsmc`` too (``tsmc.InvalidInputError``);
so are the named laws' gains dataclasses (:mod:`tsmc.control.laws`, ``tsmc.Theorem2Gains``).
"""

from . import _moved, exceptions
from .control import laws as _laws
from .control.controller import ControllerState, TSMCController
from .control.laws import BASELINES, LAWS, PAPER_LAWS, ComputedTorqueLaw, Law, SlidingModeLaw
from .control.pieces import (
    AdaptationLaw,
    AdaptiveGain,
    PowerRate,
    PSDBarrier,
    ReachingTerm,
    Saturation,
    Sign,
    SuperTwisting,
)
from .control.task import FrameTask
from .control.task_controller import TaskSpaceController
from .exceptions import InvalidGainError, InvalidInputError, TsmcError, TsmcWarning
from .robots.comparison import ModelComparison, compare_models
from .robots.forces import JointSpring
from .robots.robot import REFERENCE_ROBOTS, Robot, available_robots, load_robot
from .simulation import Payload, Scenario, SimulationResult, simulate
from .simulation.scenarios import SCENARIOS, robot_tracking, scenario
from .simulation.task_scenarios import frame_tracking
from .simulation.trajectories import JointSinusoid
from .studies import Study, load_spec, sweep  # (pandas, pyarrow, dask: imported when called)
from .studies.tuning import Tuning, tune  # (optuna: imported when called)

__version__ = "0.1.0.dev0"

_moved.install()

_GAINS = (
    "BarrierGains",
    "BoundaryLayerGains",
    "ComputedTorqueGains",
    "ContinuousGains",
    "SignGains",
    "SuperTwistingGains",
    "Theorem1Gains",
    "Theorem2Gains",
)
"""The named laws' gains dataclasses, importable from tsmc (``make_gains`` makes them by name)."""


def __getattr__(name: str) -> object:
    """Every error and warning, the gains dataclasses, and the module paths of 0.1.0.dev0."""
    if name in exceptions.__all__:
        return getattr(exceptions, name)
    if name in _GAINS:
        return getattr(_laws, name)
    return _moved.attribute(name)


def __dir__() -> list[str]:
    return sorted({*globals(), *exceptions.__all__, *_GAINS})


__all__ = [
    "BASELINES",
    "LAWS",
    "PAPER_LAWS",
    "REFERENCE_ROBOTS",
    "SCENARIOS",
    "AdaptationLaw",
    "AdaptiveGain",
    "ComputedTorqueLaw",
    "ControllerState",
    "FrameTask",
    "InvalidGainError",
    "InvalidInputError",
    "JointSinusoid",
    "JointSpring",
    "Law",
    "ModelComparison",
    "PSDBarrier",
    "Payload",
    "PowerRate",
    "ReachingTerm",
    "Robot",
    "Saturation",
    "Scenario",
    "Sign",
    "SimulationResult",
    "SlidingModeLaw",
    "Study",
    "SuperTwisting",
    "TSMCController",
    "TaskSpaceController",
    "TsmcError",
    "TsmcWarning",
    "Tuning",
    "__version__",
    "available_robots",
    "compare_models",
    "frame_tracking",
    "load_robot",
    "load_spec",
    "robot_tracking",
    "scenario",
    "simulate",
    "sweep",
    "tune",
]
