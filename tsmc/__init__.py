"""tsmc: adaptive and barrier-function terminal sliding mode control for any URDF robot.

Mobayen, Alattas and Assawinchaichote, "Adaptive Continuous Barrier Function Terminal Sliding
Mode Control Technique for Disturbed Robotic Manipulator", IEEE TCAS-I 68(10), 2021, on
Pinocchio's rigid-body dynamics.
"""

from .exceptions import (
    FloatingBaseError,
    InvalidModelError,
    RobotNotFoundError,
    TsmcError,
    TsmcWarning,
    URDFError,
    URDFFileNotFoundError,
    URDFWarning,
)
from .robot import REFERENCE_ROBOTS, Robot, available_robots, load_robot

__version__ = "0.1.0.dev0"

__all__ = [
    "REFERENCE_ROBOTS",
    "FloatingBaseError",
    "InvalidModelError",
    "Robot",
    "RobotNotFoundError",
    "TsmcError",
    "TsmcWarning",
    "URDFError",
    "URDFFileNotFoundError",
    "URDFWarning",
    "__version__",
    "available_robots",
    "load_robot",
]
