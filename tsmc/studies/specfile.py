"""A study's TOML file: the arguments of :func:`tsmc.sweep` it gives (:func:`load_spec`)."""

from __future__ import annotations

import tomllib
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import StudySpecError, TsmcError, UnknownLawError
from ..robots.robot import load_robot
from .spec import _check_count, _grid, _laws, _perturb

if TYPE_CHECKING:
    from ..simulation.loop import Scenario

__all__ = ["load_spec", "load_tuning_spec"]

_TOML_KEYS = {
    "scenario": str,
    "robot": str,
    "laws": (str, list),
    "samples": int,
    "seed": int,
    "duration": (int, float),
    "keep": str,
    "grid": dict,
    "perturb": dict,
}


def load_spec(path: str | Path) -> dict[str, Any]:
    """The keyword arguments of :func:`sweep` that a TOML study file gives.

    .. code-block:: toml

        scenario = "paper-3dof"
        laws = ["theorem2", "barrier"]
        samples = 20
        seed = 1
        duration = 5.0

        [grid]
        eta = [0.005, 0.01]

        [perturb]
        mass_scale = ["uniform", 0.8, 1.2]
        link_mass_scale = ["normal+", 1.0, 0.1]

    A dotted name may be quoted (``"payload.mass" = [0, 1]``) or not (``payload.mass = [0,
    1]``, a nested table in TOML). TOML has no null: ``"none"`` in an ``estimator`` list, of
    the grid or of a choice, is None (no estimator).

    Returns:
        ``{"scenario": ..., "laws": ..., "grid": ..., ...}``: pass it as ``sweep(**spec)``.

    Raises:
        StudySpecError: an unreadable file, an unknown key, a value of the wrong type, or a
            bad grid or perturb entry; the message names the field and the file.
    """
    path = Path(path)
    data = _read(path)
    _check_keys(data, path)
    if "robot" in data:
        data["scenario"] = _robot_task(data.pop("robot"), path)
    # A bare dotted key (payload.mass = [...] unquoted) is a nested table in TOML: the same
    # name as the quoted "payload.mass".
    for key in ("grid", "perturb"):
        if key in data:
            data[key] = _flatten(data[key], key, path)
    _estimator_nones(data)
    return _checked_spec(data, path)


def _read(path: Path) -> dict[str, Any]:
    """The file's TOML table.

    Raises:
        StudySpecError: the file cannot be read or is not TOML (``field="file"``).
    """
    try:
        return tomllib.loads(path.read_text())
    except OSError as exc:
        raise StudySpecError("file", f"cannot read: {exc.strerror or exc}", source=path) from None
    except tomllib.TOMLDecodeError as exc:
        raise StudySpecError("file", f"not TOML: {exc}", source=path) from None


def _check_keys(data: dict[str, Any], path: Path) -> None:
    """Known keys of the right types; a scenario or a robot (not both), and laws.

    Raises:
        StudySpecError: an unknown key, a value of the wrong type, or a key missing.
    """
    _known_keys(data, _TOML_KEYS, "a study", path)
    if "laws" not in data or not ("scenario" in data or "robot" in data):
        missing = "laws" if "laws" not in data else "scenario"
        raise StudySpecError(
            missing, "missing: a study needs a scenario (or a robot) and laws", source=path
        )


def _known_keys(data: dict[str, Any], keys: dict[str, Any], what: str, path: Path) -> None:
    """Every key one of ``keys``, of its type; a scenario or a robot, not both.

    Raises:
        StudySpecError: an unknown key (the keys of ``what`` listed), a value of the wrong
            type, or both a scenario and a robot.
    """
    for key, value in data.items():
        if key not in keys:
            raise StudySpecError(
                key, f"unknown key; the keys of {what}: {', '.join(keys)}", source=path
            )
        if isinstance(value, bool) or not isinstance(value, keys[key]):
            raise StudySpecError(key, f"wrong type: {type(value).__name__}", source=path)
    if "scenario" in data and "robot" in data:
        raise StudySpecError(
            "robot", "give a scenario or a robot (its default tracking task), not both", source=path
        )


def _robot_task(robot: str, path: Path) -> Scenario:
    """``robot = ...`` of a spec: the default tracking task (:func:`tsmc.robot_tracking`).

    A robot name (``tsmc robots``) or a URDF file, relative to the spec's directory.
    """
    from ..simulation.scenarios import robot_tracking

    source: str | Path = robot
    if robot.endswith((".urdf", ".xml")):
        source = (path.parent / robot).resolve()
        if not source.is_file():
            raise StudySpecError("robot", f"no URDF file {source}", source=path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the task's choices; its description says them
            return robot_tracking(load_robot(source))
    except TsmcError as exc:
        raise StudySpecError("robot", str(exc), source=path) from None


def _flatten(table: dict[str, Any], where: str, path: Path, prefix: str = "") -> dict[str, Any]:
    """``{"payload": {"mass": [...]}}`` as ``{"payload.mass": [...]}``."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, where, path, f"{name}."))
        elif name in flat:
            raise StudySpecError(f"{where}.{name}", "given twice", source=path)
        else:
            flat[name] = value
    return flat


def _estimator_nones(data: dict[str, Any]) -> None:
    """``"none"`` as the estimator None, in a grid's list and in a choice's list alike.

    TOML has no null: ``"none"`` is the estimator None (as ``tsmc run --estimator none``).
    """
    grid_estimator = (data.get("grid") or {}).get("estimator")
    if isinstance(grid_estimator, list):
        data["grid"]["estimator"] = [None if v == "none" else v for v in grid_estimator]
    drawn = (data.get("perturb") or {}).get("estimator")
    if (
        isinstance(drawn, list)
        and len(drawn) == 2
        and drawn[0] == "choice"
        and isinstance(drawn[1], list)
    ):
        drawn[1] = [None if v == "none" else v for v in drawn[1]]


def _checked_spec(data: dict[str, Any], path: Path) -> dict[str, Any]:
    """The spec's laws, grid, perturb and counts checked, as sweep's keyword arguments.

    Raises:
        StudySpecError: a bad law, grid or perturb entry or count, naming the file.
    """
    try:
        laws = _laws(data["laws"])
        grid = _grid(data.get("grid"), laws)
        perturb = _perturb(data.get("perturb"), laws, grid)
        for name in ("samples", "seed"):
            if name in data:
                _check_count(name, data[name], 1 if name == "samples" else 0)
    except StudySpecError as exc:
        raise StudySpecError(exc.field, exc.reason, source=path) from None
    except UnknownLawError as exc:
        raise StudySpecError("laws", str(exc), source=path) from None
    spec = dict(data)
    spec["grid"] = {k: list(v) for k, v in grid.items()}
    spec["perturb"] = {k: tuple(d.to_json()) for k, d in perturb.items()}
    return spec


_TUNING_KEYS = {
    "scenario": str,
    "robot": str,
    "law": str,
    "samples": int,
    "trials": int,
    "seed": int,
    "duration": (int, float),
    "objective": (str, list),
    "space": dict,
    "constraints": dict,
    "perturb": dict,
    "options": dict,
}


def load_tuning_spec(path: str | Path) -> dict[str, Any]:
    """The keyword arguments of :func:`tsmc.tune` that a TOML tuning file gives.

    .. code-block:: toml

        scenario = "paper-3dof"
        law = "theorem2"
        samples = 8
        trials = 200
        duration = 4.0
        objective = "max_error:p95"        # or ["max_error", "hf_fraction"]: a front

        [space]                            # a range, on a log scale, or a list of values
        lam = ["uniform", 2.0, 20.0]
        eta = ["log", 1e-3, 1e-1]
        m = [5, 7, 9]

        [constraints]                      # upper bounds; within the limits; no failed draw
        hf_fraction = 0.05
        failures = 0

        [perturb]                          # the draws, as a study's
        mass_scale = ["uniform", 0.8, 1.2]

        [options]                          # the same for every trial
        discretization = "implicit"

    Returns:
        ``{"scenario": ..., "law": ..., "space": ..., ...}``: pass it as ``tune(**spec)``
        (a range as a tuple, a list of values as a list).

    Raises:
        StudySpecError: an unreadable file, an unknown key, a value of the wrong type, a key
            missing; the message names the field and the file.
    """
    path = Path(path)
    data = _read(path)
    _known_keys(data, _TUNING_KEYS, "a tuning", path)
    for key in ("law", "space"):
        if key not in data:
            raise StudySpecError(key, "missing: a tuning needs a law and a space", source=path)
    if not ("scenario" in data or "robot" in data):
        raise StudySpecError("scenario", "missing: a tuning needs a scenario (or a robot)",
                             source=path)  # fmt: skip
    if "robot" in data:
        data["scenario"] = _robot_task(data.pop("robot"), path)
    space = {}
    for name, value in data["space"].items():
        ranged = isinstance(value, list) and len(value) == 3 and isinstance(value[0], str)
        if ranged and value[0] == "uniform":
            space[name] = (value[1], value[2])
        elif ranged:
            space[name] = tuple(value)
        else:
            space[name] = value
    data["space"] = space
    for key in ("perturb", "constraints"):
        if key in data:
            data[key] = _flatten(data[key], key, path)
    options = data.pop("options", {})
    if options.get("estimator") == "none":
        options["estimator"] = None
    return {**data, **options}
