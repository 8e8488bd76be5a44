"""A study's specification: the arguments of :func:`tsmc.sweep` checked, and its canonical form.

Every argument is checked before anything runs or is written, and the checked arguments give
the canonical specification a study's directory records (``spec.json``): the same study again
has the same one, and a resume is refused if it differs.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..control.controller import BACKENDS, DISCRETIZATIONS, ESTIMATORS, choice
from ..control.laws import REGISTRY, Law, gain_names
from ..exceptions import InvalidInputError, MissingExtraError, StudySpecError, UnknownLawError
from ..simulation.loop import Payload, Scenario, controller_option_names
from .fingerprints import _canonical, _qualname, fingerprint
from .sampling import _Distribution, _distribution

__all__ = ["EXECUTORS"]

EXECUTORS = ("serial", "processes", "dask")
"""The named executors; a ``"tcp://host:port"`` address or a ``dask.distributed.Client`` too."""

_SCHEMES = ("tcp", "tls", "inproc", "ws", "wss", "ucx")  # dask's communication protocols
_SPEC_VERSION = 1
_NOT_GRIDDED = {"name": "the scenario's name", "seed": "sweep's seed= sets it per sample"}
_PAYLOAD_FIELDS = tuple(f"payload.{f.name}" for f in fields(Payload))

# Controller options whose values are checked before a study runs (the controller's own lists).
_OPTION_CHOICES = {
    "estimator": ESTIMATORS,
    "discretization": DISCRETIZATIONS,
    "backend": (*BACKENDS, "numpy"),  # ("numpy": the former name of "python")
}


# --- the names a study varies ----------------------------------------------------------------


def _law_name(law: str | Law) -> str:
    """A law's name (a registered law is given by its name)."""
    return law if isinstance(law, str) else law.name


def _scenario_fields() -> tuple[str, ...]:
    """The scenario fields a study may vary."""
    return tuple(f.name for f in fields(Scenario) if f.name not in _NOT_GRIDDED)


def _kind_of(name: str, laws: Sequence[str | Law], where: str) -> str:
    """``"gain"``, ``"option"`` or ``"scenario"``: how a grid or perturb name is applied."""
    if name in _NOT_GRIDDED:
        raise StudySpecError(where, f"{name!r} cannot be varied: {_NOT_GRIDDED[name]}")
    gains = {g for law in laws for g in gain_names(law)}
    every_gain = sorted({f.name for spec in REGISTRY.values() for f in fields(spec.gains)})
    if name in gains:
        return "gain"
    if name in every_gain:
        raise StudySpecError(
            where,
            f"{name!r} is a gain of none of the laws studied ({', '.join(map(_law_name, laws))})",
        )
    if name in controller_option_names():
        return "option"
    if name in _scenario_fields() or name in _PAYLOAD_FIELDS:
        return "scenario"
    raise StudySpecError(
        where,
        f"unknown name {name!r}; a name is a gain ({', '.join(every_gain)}), a controller option "
        f"({', '.join(controller_option_names())}) or a scenario field "
        f"({', '.join(_scenario_fields() + _PAYLOAD_FIELDS)})",
    )


# --- each argument checked -------------------------------------------------------------------


def _laws(laws: str | Law | Sequence[str | Law]) -> list[str | Law]:
    """The laws of a study as a list: registered names or law objects, each once."""
    items = [laws] if isinstance(laws, str | Law) else list(laws)
    if not items:
        raise StudySpecError("laws", "no law given")
    for law in items:
        if isinstance(law, str):
            if law not in REGISTRY:
                raise UnknownLawError(law, REGISTRY)
        elif not isinstance(law, Law):
            raise StudySpecError("laws", f"expected law names or tsmc.Law objects, got {law!r}")
    names = [_law_name(law) for law in items]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise StudySpecError("laws", f"a law given twice: {', '.join(twice)}")
    return items


def _grid(
    grid: Mapping[str, Sequence[Any]] | None, laws: Sequence[str | Law]
) -> dict[str, tuple[Any, ...]]:
    """The grid as ``{name: (values...)}``: known names, non-empty lists of values that run."""
    result = {}
    for name, values in (grid or {}).items():
        where = f"grid.{name}"
        _kind_of(name, laws, where)
        if isinstance(values, str) or not isinstance(values, Sequence | np.ndarray):
            raise StudySpecError(where, f"expected a list of values, got {values!r}")
        if len(values) == 0:
            raise StudySpecError(where, "an empty list of values: the grid would have no point")
        values = tuple(v.item() if isinstance(v, np.generic) else v for v in values)
        result[name] = tuple(_check_value(name, value, where) for value in values)
    return result


def _check_value(name: str, value: Any, where: str) -> Any:
    """A grid value or a choice's value, as the controller takes it; refused if it cannot run.

    An option's value in any case (``"TDE"`` is ``"tde"``, as ``TSMCController`` takes it).
    """
    if name in _OPTION_CHOICES:
        try:
            value = choice(name, value, _OPTION_CHOICES[name])
        except InvalidInputError:
            shown = ", ".join("none" if v is None else repr(v) for v in _OPTION_CHOICES[name])
            raise StudySpecError(where, f"unknown {name} {value!r}; choose from {shown}") from None
    if name == "tde_tau" and not (
        isinstance(value, int | float) and not isinstance(value, bool) and 0 <= value < math.inf
    ):
        raise StudySpecError(where, f"expected a time >= 0 in seconds, got {value!r}")
    if name == "payload.position":
        ok = isinstance(value, Sequence | np.ndarray) and not isinstance(value, str)
        try:
            ok = ok and len(value) == 3 and all(math.isfinite(float(x)) for x in value)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise StudySpecError(where, f"expected a position [x, y, z] in metres, got {value!r}")
    return value


def _perturb(
    perturb: Mapping[str, Any] | None,
    laws: Sequence[str | Law],
    grid: Mapping[str, tuple[Any, ...]],
) -> dict[str, _Distribution]:
    """The perturbations as ``{name: distribution}``: known names, none also in the grid."""
    result = {}
    for name, spec in (perturb or {}).items():
        where = f"perturb.{name}"
        if name in grid:
            raise StudySpecError(where, f"{name!r} is in the grid too: vary it one way")
        _kind_of(name, laws, where)
        dist = _distribution(name, spec)
        if dist.kind == "choice":
            values = tuple(_check_value(name, value, where) for value in dist.params[0])
            dist = _Distribution(dist.kind, (values, *dist.params[1:]))
        elif name in _OPTION_CHOICES or name == "payload.position":
            takes = "a position [x, y, z]" if name == "payload.position" else "one of a list"
            raise StudySpecError(
                where, f"{dist.kind} draws a number; {name} takes {takes}: ('choice', [...])"
            )
        result[name] = dist
    return result


def _check_count(name: str, value: Any, minimum: int) -> int:
    """A whole number of at least ``minimum`` (``samples``, ``seed``, ``workers``)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise StudySpecError(name, f"expected a whole number >= {minimum}, got {value!r}")
    return int(value)


def _check_executor(executor: Any) -> Any:
    """A named executor, a dask scheduler's address or a ``dask.distributed.Client``."""
    if isinstance(executor, str):
        if executor in EXECUTORS:
            return executor
        scheme, separator, rest = executor.partition("://")
        if separator:
            if scheme not in _SCHEMES or not rest:
                raise StudySpecError(
                    "executor",
                    f"{executor!r} is not a dask scheduler address: expected "
                    f"{'|'.join(_SCHEMES)}://host:port",
                )
            return executor
        raise StudySpecError(
            "executor",
            f"expected one of {', '.join(EXECUTORS)}, a scheduler address (tcp://host:port) or a "
            f"dask.distributed.Client, got {executor!r}",
        )
    try:
        from dask.distributed import Client
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor=Client)") from None
    if not isinstance(executor, Client):
        raise StudySpecError("executor", f"expected a name or a dask Client, got {executor!r}")
    return executor


def _scenario(scenario: str | Scenario) -> Scenario:
    """The scenario itself, or the registered one of that name."""
    if isinstance(scenario, str):
        from ..simulation.scenarios import scenario as registered

        return registered(scenario)
    if isinstance(scenario, Scenario):
        return scenario
    raise StudySpecError("scenario", f"expected a Scenario or a name, got {scenario!r}")


# --- sweep's arguments, all checked ----------------------------------------------------------


@dataclass(frozen=True)
class _Arguments:
    """The arguments of :func:`tsmc.sweep`, checked (:func:`_checked`).

    Attributes:
        scenario: the scenario (the registered one, given its name).
        name: the registered scenario's name, or None for a scenario given itself.
        laws, grid, perturb, samples, seed, executor, workers, duration, keep: as sweep takes
            them, checked; ``grid`` as tuples of values, ``perturb`` as distributions.
        out: the study's directory, or None.
    """

    scenario: Scenario
    name: str | None
    laws: list[str | Law]
    grid: dict[str, tuple[Any, ...]]
    perturb: dict[str, _Distribution]
    samples: int
    seed: int
    executor: Any
    workers: int | None
    duration: float | None
    keep: str | None
    out: Path | None

    @property
    def law_names(self) -> list[str]:
        """The laws' names, in the study's order."""
        return [_law_name(law) for law in self.laws]


def _checked(
    scenario: str | Scenario,
    laws: str | Law | Sequence[str | Law],
    grid: Mapping[str, Sequence[Any]] | None,
    samples: int,
    perturb: Mapping[str, Any] | None,
    seed: int,
    executor: Any,
    workers: int | None,
    out: str | Path | None,
    duration: float | None,
    keep: str | None,
) -> _Arguments:
    """Every argument of :func:`tsmc.sweep` checked, in the order of its parameters.

    The arguments are sweep's, in the order of its signature.

    Raises:
        StudySpecError: the first argument that cannot run (see :func:`tsmc.sweep`).
        UnknownScenarioError, UnknownLawError: a name that is not registered.
    """
    sc = _scenario(scenario)
    laws = _laws(laws)
    grid_ = _grid(grid, laws)
    perturb_ = _perturb(perturb, laws, grid_)
    samples = _check_count("samples", samples, 1)
    seed = _check_count("seed", seed, 0)
    if duration is not None:
        if "duration" in grid_ or "duration" in perturb_:
            raise StudySpecError("duration", "given to sweep and varied in the grid or perturb")
        if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
            raise StudySpecError("duration", f"expected a time > 0 in seconds, got {duration!r}")
    if keep not in (None, "npz"):
        raise StudySpecError("keep", f"expected None or 'npz', got {keep!r}")
    if keep is not None and out is None:
        raise StudySpecError("keep", "keeping time series needs an out= directory")
    if workers is not None:
        workers = _check_count("workers", workers, 1)
    executor = _check_executor(executor)
    name = scenario if isinstance(scenario, str) else None
    directory = None if out is None else Path(out)
    return _Arguments(
        sc, name, laws, grid_, perturb_, samples, seed, executor, workers, duration, keep, directory
    )


# --- the canonical spec ----------------------------------------------------------------------


def _jsonable(value: Any) -> Any:
    """``value`` as JSON data: numpy scalars and arrays as numbers and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [_jsonable(v) for v in value]
    return value


def _spec(args: _Arguments) -> dict[str, Any]:
    """The canonical specification of a study, as its ``spec.json`` holds it.

    Raises:
        StudySpecError: the scenario cannot be fingerprinted and the study has a directory (a
            resume could not tell this scenario from another).
    """
    from .. import __version__

    try:
        digest = fingerprint(args.scenario)
    except StudySpecError:
        if args.out is not None:  # a resume could not tell this scenario from another
            raise
        digest = None
    spec = {
        "study": _SPEC_VERSION,
        "scenario": {
            "name": args.scenario.name,
            "registered": args.name is not None,
            "fingerprint": digest,
        },
        "laws": [
            law
            if isinstance(law, str)
            else {"name": law.name, "class": _qualname(type(law)), "parameters": _canonical(law)}
            for law in args.laws
        ],
        "grid": {k: [_jsonable(v) for v in values] for k, values in args.grid.items()},
        "perturb": {k: d.to_json() for k, d in args.perturb.items()},
        "samples": args.samples,
        "seed": args.seed,
        "duration": args.duration,
        "keep": args.keep,
        "tsmc_version": __version__,
    }
    return json.loads(json.dumps(spec))  # as spec.json reads back (tuples become lists)
