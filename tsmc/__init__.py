"""tsmc: adaptive and barrier-function terminal sliding mode control for any URDF robot.

Mobayen, Alattas and Assawinchaichote, "Adaptive Continuous Barrier Function Terminal Sliding
Mode Control Technique for Disturbed Robotic Manipulator", IEEE TCAS-I 68(10), 2021, on
Pinocchio's rigid-body dynamics.
"""

from . import _moved
from .control.controller import ControllerState, TSMCController
from .control.laws import (
    BASELINES,
    LAWS,
    PAPER_LAWS,
    BarrierGains,
    BoundaryLayerGains,
    ComputedTorqueGains,
    ComputedTorqueLaw,
    ContinuousGains,
    Law,
    SignGains,
    SlidingModeLaw,
    SuperTwistingGains,
    Theorem1Gains,
    Theorem2Gains,
)
from .control.pieces import PowerRate, ReachingTerm, Saturation, Sign, SuperTwisting
from .control.pieces.adaptation import AdaptationLaw, AdaptiveGain
from .control.pieces.barrier import PSDBarrier
from .exceptions import (
    ActuationError,
    FloatingBaseError,
    InvalidGainError,
    InvalidInputError,
    InvalidModelError,
    MissingExtraError,
    NumericalError,
    ResultFileError,
    RobotNotFoundError,
    SingularInertiaError,
    SnapshotError,
    StudyDirectoryError,
    StudyError,
    StudySpecError,
    TsmcError,
    TsmcWarning,
    UnknownJointError,
    UnknownLawError,
    UnknownScenarioError,
    URDFError,
    URDFFileNotFoundError,
    URDFWarning,
)
from .robots.forces import JointSpring
from .robots.robot import REFERENCE_ROBOTS, Robot, available_robots, load_robot
from .simulation import Payload, Scenario, SimulationResult, simulate
from .simulation.scenarios import SCENARIOS, robot_tracking, scenario
from .simulation.trajectories import JointSinusoid
from .studies import Study, load_spec, sweep  # (pandas, pyarrow, dask: imported when called)

__version__ = "0.1.0.dev0"

_moved.install()


def __getattr__(name: str) -> object:
    """The module paths of 0.1.0.dev0 as attributes (``tsmc.laws``), see :mod:`tsmc._moved`."""
    return _moved.attribute(name)


__all__ = [
    "BASELINES",
    "LAWS",
    "PAPER_LAWS",
    "REFERENCE_ROBOTS",
    "SCENARIOS",
    "ActuationError",
    "AdaptationLaw",
    "AdaptiveGain",
    "BarrierGains",
    "BoundaryLayerGains",
    "ComputedTorqueGains",
    "ComputedTorqueLaw",
    "ContinuousGains",
    "ControllerState",
    "FloatingBaseError",
    "InvalidGainError",
    "InvalidInputError",
    "InvalidModelError",
    "JointSinusoid",
    "JointSpring",
    "Law",
    "MissingExtraError",
    "NumericalError",
    "PSDBarrier",
    "Payload",
    "PowerRate",
    "ReachingTerm",
    "ResultFileError",
    "Robot",
    "RobotNotFoundError",
    "Saturation",
    "Scenario",
    "Sign",
    "SignGains",
    "SimulationResult",
    "SingularInertiaError",
    "SlidingModeLaw",
    "SnapshotError",
    "Study",
    "StudyDirectoryError",
    "StudyError",
    "StudySpecError",
    "SuperTwisting",
    "SuperTwistingGains",
    "TSMCController",
    "Theorem1Gains",
    "Theorem2Gains",
    "TsmcError",
    "TsmcWarning",
    "URDFError",
    "URDFFileNotFoundError",
    "URDFWarning",
    "UnknownJointError",
    "UnknownLawError",
    "UnknownScenarioError",
    "__version__",
    "available_robots",
    "load_robot",
    "load_spec",
    "robot_tracking",
    "scenario",
    "simulate",
    "sweep",
]
