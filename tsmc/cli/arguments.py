"""The types of the command's arguments: each turns a string into a value, or a clear error.

An error is an :class:`argparse.ArgumentTypeError`: argparse prints it as one line,
``tsmc: error: argument --flag: ...``, and exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..control import controller
from ..control.laws import LAWS, REGISTRY
from ..exceptions import InvalidInputError, did_you_mean
from ..robots.robot import available_robots
from ..simulation.scenarios import SCENARIOS

DISCRETIZATIONS = ("explicit", "implicit")
ESTIMATORS = ("none", "tde", "eso")
VELOCITY_FILTERS = ("none", "levant")


def law(value: str) -> str:
    """A law of :data:`tsmc.LAWS`."""
    if value not in REGISTRY:
        raise argparse.ArgumentTypeError(
            f"unknown law {value!r}{did_you_mean(value, LAWS)}; choose from {', '.join(LAWS)}"
        )
    return value


def scenario_name(value: str) -> str:
    """A scenario ``tsmc scenarios`` lists."""
    if value not in SCENARIOS:
        raise argparse.ArgumentTypeError(
            f"unknown scenario {value!r}{did_you_mean(value, SCENARIOS)}; choose from "
            f"{', '.join(SCENARIOS)}"
        )
    return value


def robot(value: str) -> str:
    """A robot name ``tsmc robots`` lists, or the path of a URDF file of one's own.

    A folder is refused with the URDF files it holds (itself or one level down, as a ROS
    package's ``urdf/``), so that the user can pick one.
    """
    robots = available_robots()
    if value in robots:
        return value
    path = Path(value).expanduser()
    if path.is_file():
        return os.path.abspath(path)  # (not resolved: a symlink's folders hold its packages)
    if path.is_dir():
        found = sorted({*path.glob("*.urdf"), *path.glob("*/*.urdf")})
        if not found:
            raise argparse.ArgumentTypeError(
                f"{value} is a folder, not a URDF file, and holds no .urdf file (nor do its "
                "subfolders)"
            )
        shown = ", ".join(str(p.relative_to(path)) for p in found[:4])
        more = f" and {len(found) - 4} more" if len(found) > 4 else ""
        raise argparse.ArgumentTypeError(
            f"{value} is a folder, not a URDF file; it holds {shown}{more}: give one of them"
        )
    if path.suffix.lower() == ".urdf" or os.sep in value:
        raise argparse.ArgumentTypeError(f"no such URDF file: {value}")
    raise argparse.ArgumentTypeError(
        f"unknown robot {value!r}: give a URDF file, or a name from {', '.join(robots)} "
        "(see: tsmc robots)"
    )


def mjcf_file(value: str) -> Path:
    """The path of an MJCF file that exists (``--mjcf``)."""
    path = Path(value).expanduser()
    if not path.is_file():
        raise argparse.ArgumentTypeError(
            f"{'not a file' if path.exists() else 'no such MJCF file'}: {value}"
        )
    return path


def folder(value: str) -> Path:
    """The path of a folder that exists (``--package-dir``)."""
    path = Path(value).expanduser()
    if not path.is_dir():
        raise argparse.ArgumentTypeError(
            f"{'not a folder' if path.exists() else 'no such folder'}: {value}"
        )
    return path


def joint_pair(value: str) -> tuple[str, str]:
    """``JOINT=MJCF_JOINT`` of ``--joint-map``, or ``order`` (as ``("order", "")``)."""
    if value.strip() == "order":
        return "order", ""
    name, sep, target = (part.strip() for part in value.partition("="))
    if not (name and sep and target):
        raise argparse.ArgumentTypeError(f"expected JOINT=MJCF_JOINT or 'order', got {value!r}")
    return name, target


def locked_joint(value: str) -> tuple[str, float | None]:
    """``NAME`` or ``NAME=VALUE`` of ``--lock``: the joint and the value it is held at."""
    name, sep, text = value.partition("=")
    name = name.strip()
    if not name or (sep and not text.strip()):
        raise argparse.ArgumentTypeError(f"expected JOINT or JOINT=VALUE, got {value!r}")
    if not sep:
        return name, None
    try:
        number = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number after '{name}=', got {text.strip()!r}"
        ) from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"expected a finite number after '{name}=', got {text}")
    return name, number


def positive(value: str) -> float:
    """A finite number > 0."""
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {value}")
    return number


def _whole(value: str, least: int) -> int:
    """A whole number >= ``least``, or the error argparse reports for the option."""
    expected = f"expected a whole number >= {least}, got {value!r}"
    try:
        number = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(expected) from None
    if number < least:
        raise argparse.ArgumentTypeError(expected)
    return number


def positive_int(value: str) -> int:
    """A whole number >= 1."""
    return _whole(value, 1)


def non_negative_int(value: str) -> int:
    """A whole number >= 0 (``--delay``: control periods)."""
    return _whole(value, 0)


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
    """One of :data:`DISCRETIZATIONS`, whatever its case (the controller's :func:`choice`)."""
    return _controller_choice("discretization", value, DISCRETIZATIONS, controller.DISCRETIZATIONS)


def estimator(value: str) -> str | None:
    """One of :data:`ESTIMATORS`, whatever its case; ``none`` as None (no estimator)."""
    return _controller_choice("estimator", value, ESTIMATORS, controller.ESTIMATORS)


def velocity_filter(value: str) -> str | None:
    """One of :data:`VELOCITY_FILTERS`, whatever its case; ``none`` as None (dq as measured)."""
    return _controller_choice(
        "velocity_filter", value, VELOCITY_FILTERS, controller.VELOCITY_FILTERS
    )


def eso_order(value: str) -> int:
    """3 or 4 (``--eso-order``)."""
    if value.strip() not in ("3", "4"):
        raise argparse.ArgumentTypeError(f"expected 3 or 4, got {value!r}")
    return int(value)


def _controller_choice(
    option: str, value: str, shown: tuple[str, ...], choices: tuple[str | None, ...]
) -> str | None:
    """``value`` as the controller takes its ``option`` (``shown``: its choices on the line)."""
    try:
        return controller.choice(option, value, choices)
    except InvalidInputError:
        raise argparse.ArgumentTypeError(
            f"unknown {option} {value!r}; choose from {', '.join(shown)}"
        ) from None


def _number(text: str) -> int | float:
    """A whole number as int (an exponent such as m, n stays one), else a float."""
    try:
        return int(text)
    except ValueError:
        return float(text)


def gain_setting(value: str) -> tuple[str | None, str, int | float | list[int | float]]:
    """``NAME=VALUE`` or ``LAW.NAME=VALUE`` of ``--set``: ``(law or None, name, value)``.

    VALUE is a number, or numbers separated by commas (one per output coordinate,
    ``lam=8,8,4``); whether the law has the gain and the value is in its range is checked by
    the law itself, once the laws run are known.
    """
    key, sep, text = value.partition("=")
    key, text = key.strip(), text.strip()
    if not sep or not key or not text:
        raise argparse.ArgumentTypeError(
            f"expected NAME=VALUE or LAW.NAME=VALUE (eta=0.01, theorem2.lam=8,8,4), got {value!r}"
        )
    law_name, dot, name = key.rpartition(".")
    if dot and law_name not in REGISTRY:
        raise argparse.ArgumentTypeError(
            f"unknown law {law_name!r}{did_you_mean(law_name, LAWS)} in {value!r}; choose from "
            f"{', '.join(LAWS)}"
        )
    if not name.isidentifier():
        raise argparse.ArgumentTypeError(f"expected a gain's name before '=', got {key!r}")
    try:
        numbers = [_number(part) for part in text.strip("[]").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number or numbers separated by commas after '{key}=', got {text!r}"
        ) from None
    try:
        finite = all(math.isfinite(x) for x in numbers)
    except OverflowError:  # an integer beyond any float
        finite = False
    if not finite:
        raise argparse.ArgumentTypeError(f"expected finite numbers after '{key}=', got {text!r}")
    return (law_name or None), name, numbers[0] if len(numbers) == 1 else numbers
