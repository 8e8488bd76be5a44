"""The types of the command's arguments: each turns a string into a value, or a clear error.

An error is an :class:`argparse.ArgumentTypeError`: argparse prints it as one line,
``tsmc: error: argument --flag: ...``, and exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..control.laws import LAWS, REGISTRY
from ..robots.robot import available_robots
from ..simulation.scenarios import SCENARIOS

DISCRETIZATIONS = ("explicit", "implicit")
ESTIMATORS = ("none", "tde")


def law(value: str) -> str:
    """A law of :data:`tsmc.LAWS`."""
    if value not in REGISTRY:
        raise argparse.ArgumentTypeError(f"unknown law {value!r}; choose from {', '.join(LAWS)}")
    return value


def scenario_name(value: str) -> str:
    """A scenario ``tsmc scenarios`` lists."""
    if value not in SCENARIOS:
        raise argparse.ArgumentTypeError(
            f"unknown scenario {value!r}; choose from {', '.join(SCENARIOS)}"
        )
    return value


def robot(value: str) -> str:
    """A robot name ``tsmc robots`` lists, or the path of a URDF file of one's own."""
    robots = available_robots()
    if value in robots:
        return value
    path = Path(value).expanduser()
    if path.is_file():
        return str(path.resolve())
    if path.suffix.lower() == ".urdf" or os.sep in value:
        raise argparse.ArgumentTypeError(f"no such URDF file: {value}")
    raise argparse.ArgumentTypeError(
        f"unknown robot {value!r}: give a URDF file, or a name from {', '.join(robots)} "
        "(see: tsmc robots)"
    )


def positive(value: str) -> float:
    """A finite number > 0."""
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {value}")
    return number


def positive_int(value: str) -> int:
    """A whole number >= 1."""
    try:
        number = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value!r}") from None
    if number < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value!r}")
    return number


def non_negative(value: str) -> float:
    """A finite number >= 0."""
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return number


def discretization(value: str) -> str:
    """One of :data:`DISCRETIZATIONS`."""
    if value not in DISCRETIZATIONS:
        raise argparse.ArgumentTypeError(
            f"unknown discretization {value!r}; choose from {', '.join(DISCRETIZATIONS)}"
        )
    return value


def estimator(value: str) -> str | None:
    """One of :data:`ESTIMATORS`, ``none`` as None (the controller's "no estimator")."""
    if value not in ESTIMATORS:
        raise argparse.ArgumentTypeError(
            f"unknown estimator {value!r}; choose from {', '.join(ESTIMATORS)}"
        )
    return None if value == "none" else value
