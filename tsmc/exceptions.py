"""Exceptions and warnings raised by tsmc.

Every error tsmc raises derives from :class:`TsmcError`, so a caller can catch the
library's failures without depending on Pinocchio's or numpy's exceptions. Each subclass
also derives from the builtin exception a Python user would expect (``ValueError``,
``LookupError``, ``FileNotFoundError``), so existing ``except ValueError`` code keeps working.
"""

from __future__ import annotations

import difflib
import os
import sys
import warnings
from collections.abc import Iterable
from pathlib import Path
from types import FrameType

_PACKAGE_DIR = str(Path(__file__).resolve().parent)


def did_you_mean(name: object, available: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the available name nearest ``name``, whatever its case."""
    by_fold = {a.casefold(): a for a in available}
    match = difflib.get_close_matches(str(name).casefold(), list(by_fold), n=1, cutoff=0.6)
    return f" (did you mean {by_fold[match[0]]!r}?)" if match else ""


class TsmcError(Exception):
    """Root of every exception raised by tsmc."""


class TsmcWarning(UserWarning):
    """Root of every warning issued by tsmc."""


class InvalidModelError(TsmcError, ValueError):
    """A robot model tsmc cannot use: physically invalid (negative mass) or without joints."""


class SingularInertiaError(InvalidModelError):
    r"""A robot whose joint-space inertia matrix M(q) is singular or nearly so.

    Links without mass or inertia (a URDF link with no ``<inertial>``) leave some joint motion
    without inertia: forward dynamics (:math:`\ddot q = M^{-1}(\tau - n)`) is undefined, and a
    torque controller (:math:`\tau = M v + n`) commands nothing for that motion.
    :func:`tsmc.load_robot` refuses such a robot unless ``allow_singular=True``; a simulation
    or an underactuated controller, which need :math:`M^{-1}`, always refuses it.

    Attributes:
        source: Where the robot came from.
        smallest: The smallest eigenvalue of M at the configuration checked [kg m² or kg].
        largest: The largest eigenvalue of M there.
        joints: The joints whose motion has (almost) no inertia (those the eigenvectors of the
            smallest eigenvalues move).
        links: The links moved by those joints that have (almost) no mass (all the links
            they move if none is that light).
    """

    def __init__(
        self,
        source: str,
        message: str,
        *,
        smallest: float,
        largest: float,
        joints: Iterable[str] = (),
        links: Iterable[str] = (),
    ) -> None:
        super().__init__(f"{source}: {message}")
        self.source = source
        self.smallest = smallest
        self.largest = largest
        self.joints = tuple(joints)
        self.links = tuple(links)


class URDFError(InvalidModelError):
    """A URDF that cannot be turned into a model: malformed, not a URDF, or physically invalid.

    Attributes:
        source: Where the URDF came from (a path, or ``"<URDF string>"``).
        reason: The specific problem, e.g. the message of Pinocchio's URDF parser.
    """

    def __init__(self, source: str, reason: str) -> None:
        super().__init__(f"invalid URDF ({source}): {reason}")
        self.source = source
        self.reason = reason


class URDFWarning(TsmcWarning):
    """A URDF that loads but declares something that is probably not what its author meant."""


class MJCFError(InvalidModelError):
    """An MJCF that cannot be the controller's model: malformed, rejected, or beyond tsmc.

    Attributes:
        source: The MJCF file.
        reason: The specific problem, e.g. the message of Pinocchio's MJCF parser.
    """

    def __init__(self, source: str, reason: str) -> None:
        super().__init__(f"invalid MJCF ({source}): {reason}")
        self.source = source
        self.reason = reason


class MJCFWarning(TsmcWarning):
    """An MJCF that loads, with something the controller's model will not have (tendons, ...)."""


class RobotNotFoundError(TsmcError, LookupError):
    """A robot name that is neither a shipped reference robot nor an example-robot-data arm.

    Attributes:
        name: The name that was asked for.
        available: The names that would have been valid.
    """

    def __init__(self, name: str, available: Iterable[str], hint: str = "") -> None:
        self.name = name
        self.available = tuple(available)
        message = f"unknown robot {name!r}"
        if hint:
            message += f" ({hint})"
        message += "; available robots: " + ", ".join(self.available)
        super().__init__(message)


class URDFFileNotFoundError(TsmcError, FileNotFoundError):
    """A path given as a URDF source that does not exist."""


class FloatingBaseError(TsmcError, ValueError):
    """A robot whose base is floating (free-flyer or planar root joint).

    tsmc controls fixed-base, fully actuated arms (and underactuated chains through an
    explicit actuation map); a floating base is refused rather than half supported.
    """


class InvalidGainError(TsmcError, ValueError):
    """A controller gain outside its allowed range (the message names the gain and the range).

    Attributes:
        gain: The gain's name (``"m"``, ``"lam"``, ...).
    """

    def __init__(self, gain: str, message: str) -> None:
        super().__init__(f"gain {gain!r}: {message}")
        self.gain = gain


class InvalidInputError(TsmcError, ValueError):
    """An input to a control step with the wrong shape, type, or a NaN/inf value.

    Attributes:
        argument: The argument's name (``"q"``, ``"dt"``, ...).
    """

    def __init__(self, argument: str, message: str) -> None:
        super().__init__(f"{argument}: {message}")
        self.argument = argument


class UnknownLawError(TsmcError, LookupError):
    """A control-law name that is not one of :data:`tsmc.LAWS`."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = tuple(available)
        super().__init__(
            f"unknown law {name!r}{did_you_mean(name, self.available)}; available laws: "
            f"{', '.join(self.available)}"
        )


class UnknownScenarioError(TsmcError, LookupError):
    """A scenario name that is not in :data:`tsmc.SCENARIOS`.

    Attributes:
        name: The name that was asked for.
        available: The names that would have been valid.
    """

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = tuple(available)
        super().__init__(
            f"unknown scenario {name!r}{did_you_mean(name, self.available)}; available scenarios: "
            f"{', '.join(self.available)}"
        )


class UnknownJointError(TsmcError, LookupError):
    """A joint name that the robot does not have (the message lists the ones it has)."""

    def __init__(self, argument: str, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = tuple(available)
        super().__init__(
            f"{argument}: the robot has no joint {name!r}; its joints: {', '.join(self.available)}"
        )


class ResultFileError(TsmcError, OSError):
    """A result file (``.npz``, ``.csv``) that cannot be written or read.

    Attributes:
        path: The file.
    """

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


class SnapshotError(TsmcError, RuntimeError):
    """A snapshot that could not be written (no geometry, unwritable file)."""


class MissingExtraError(TsmcError, ImportError):
    """A feature whose optional dependency is not installed; the message names the extra."""

    def __init__(self, extra: str, feature: str) -> None:
        self.extra = extra
        super().__init__(f"{feature} needs the {extra!r} extra: pip install 'pin-tsmc[{extra}]'")


class NumericalError(TsmcError, FloatingPointError):
    """A control step whose output is not finite although its inputs are (an overflow)."""


class ActuationError(TsmcError, ValueError):
    """An actuation setup that cannot work (outputs and actuated joints of different sizes)."""


class StudyError(TsmcError, RuntimeError):
    """A study (:func:`tsmc.sweep`) that could not go on or end.

    The dask cluster lost it (its scheduler or every worker gone), a part file could not be
    written, or its directory holds other runs than its own. Its runs that finished before are
    kept in its output directory: the same call resumes. (A run that kills its worker is a
    ``crashed`` row, not this error.)
    """


class StudySpecError(TsmcError, ValueError):
    """A study's specification that cannot run, or that differs from the one in its directory.

    Attributes:
        field: the field at fault (``"grid.eta"``, ``"perturb.mass_scale"``, ``"samples"``, ...).
        source: the file the specification came from (a TOML spec, a study's ``spec.json``), or
            None.
    """

    def __init__(
        self, field: str, message: str, source: str | os.PathLike[str] | None = None
    ) -> None:
        where = f"{source}: " if source is not None else ""
        super().__init__(f"{where}{field}: {message}")
        self.field = field
        self.reason = message
        self.source = source


class StudyDirectoryError(TsmcError, OSError):
    """A study's output directory that holds something other than a tsmc study.

    Attributes:
        path: the directory.
    """

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


def warn(message: str, category: type[Warning]) -> None:
    """Issue a warning attributed to the first caller outside the tsmc package.

    (``stacklevel`` counted by hand breaks as soon as the call chain changes; Python 3.11 has
    no ``skip_file_prefixes``.)
    """

    def internal(frame: FrameType) -> bool:
        name = frame.f_code.co_filename
        # A dataclass's generated __init__ ("<string>") called from tsmc counts as tsmc.
        generated = name == "<string>" and frame.f_back is not None and internal(frame.f_back)
        return name.startswith(_PACKAGE_DIR) or generated

    level, frame = 2, sys._getframe(1)
    while frame is not None and internal(frame):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)


__all__ = [
    "ActuationError",
    "FloatingBaseError",
    "InvalidGainError",
    "InvalidInputError",
    "InvalidModelError",
    "MJCFError",
    "MJCFWarning",
    "MissingExtraError",
    "NumericalError",
    "ResultFileError",
    "RobotNotFoundError",
    "SingularInertiaError",
    "SnapshotError",
    "StudyDirectoryError",
    "StudyError",
    "StudySpecError",
    "TsmcError",
    "TsmcWarning",
    "URDFError",
    "URDFFileNotFoundError",
    "URDFWarning",
    "UnknownJointError",
    "UnknownLawError",
    "UnknownScenarioError",
]
