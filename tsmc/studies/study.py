r"""Studies at scale: a grid of settings times Monte-Carlo draws, every law, as one table.

:func:`sweep` runs the full product of a grid (gains, controller options, scenario fields)
for every law, ``samples`` times per grid point with model mismatch and noise drawn at random,
on this process, forked local processes or a dask cluster, and returns a :class:`Study`: one
row per run (:attr:`Study.runs`) and its statistics (:meth:`Study.summary`).

Reproducible and paired: the draws of sample ``i`` are a function of ``(seed, i)`` only (and
of the name drawn), the same for every law and grid point, and so is the noise seed of its
runs; the table is the same, to the bit, whatever the executor, the number of workers or the
order in which runs finish. With ``out=``, finished rows are written as they come (Parquet
part files, each renamed into place whole) and the same call again resumes where the last
one stopped. Each run is its own task on every executor, so a Ctrl-C, a killed worker or a
crashed run loses no run already finished; a run that kills the process running it (again,
when made alone) is a row of ``status="crashed"``, and the study goes on. One sweep at a time
writes to a directory (a lock, ``out/.lock``).

The distributions of ``perturb`` (:data:`DISTRIBUTIONS`):

========================  ==========================================================
``("uniform", a, b)``     uniform on [a, b], a <= b
``("normal", m, s)``      normal of mean m and standard deviation s >= 0
``("normal+", m, s)``     its absolute value, \|N(m, s)\|: a non-negative draw
``("loguniform", a, b)``  log-uniform on [a, b], 0 < a <= b
``("choice", [v...])``    one of the values, equally likely
========================  ==========================================================

``"link_mass_scale"`` draws one factor per moving body (:func:`tsmc.plant.moving_bodies`),
each independently, into :attr:`tsmc.Scenario.link_mass_scale`.

Needs the ``sweep`` extra (pandas, pyarrow for ``out=``, dask for the dask executors).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import re
import time
import tomllib
import types
import warnings
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import BACKENDS, DISCRETIZATIONS, ESTIMATORS
from ..control.laws import REGISTRY, Law
from ..exceptions import (
    MissingExtraError,
    StudyDirectoryError,
    StudyError,
    StudySpecError,
    TsmcError,
    UnknownLawError,
)
from ..robots.robot import Robot, load_robot
from ..simulation.loop import Payload, Scenario, SimulationResult, controller_option_names, simulate
from ..simulation.metrics import worst
from ..simulation.plants.rk4 import moving_bodies

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DISTRIBUTIONS",
    "EXECUTORS",
    "METRICS",
    "Study",
    "draws",
    "fingerprint",
    "load_spec",
    "sample_seed",
    "sweep",
]

DISTRIBUTIONS = ("uniform", "normal", "normal+", "loguniform", "choice")
"""The distributions a ``perturb`` entry may name."""

EXECUTORS = ("serial", "processes", "dask")
"""The named executors; a ``"tcp://host:port"`` address or a ``dask.distributed.Client`` too."""

# Per output coordinate, per actuated input, and per run: the measures of a row, named as in
# SimulationResult.summary() and metrics.json; the first two as the worst joint's value plus
# one column per joint, f"{metric}.{joint}".
_PER_OUTPUT = ("max_error", "rms_error", "reaching_time", "final_Dhat", "guard_events")
_PER_INPUT = ("hf_fraction", "tv_per_s", "effort", "max_abs_u", "peak_abs_u", "limit_ratio")
METRICS = (*_PER_OUTPUT[:2], "settle_time", *_PER_INPUT, *_PER_OUTPUT[2:], "singular_steps")
"""The measures of a run in :attr:`Study.runs` (worst joint; ``metric.joint`` per joint)."""

_KEY = ("law", "point", "sample")  # a run's identity: resumed runs are matched by it
_SPEC_VERSION = 1
_FLUSH_SECONDS = 2.0  # a part file at least this often while runs finish ...
_FLUSH_ROWS = 256  # ... or after this many rows
_NOT_GRIDDED = {"name": "the scenario's name", "seed": "sweep's seed= sets it per sample"}
_PAYLOAD_FIELDS = tuple(f"payload.{f.name}" for f in fields(Payload))


# --- the specification ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Distribution:
    """A ``perturb`` entry: ``kind`` of :data:`DISTRIBUTIONS` and its parameters."""

    kind: str
    params: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One draw (a float, or one of the values of a choice)."""
        kind, p = self.kind, self.params
        if kind == "uniform":
            return float(rng.uniform(p[0], p[1]))
        if kind == "normal":
            return float(rng.normal(p[0], p[1]))
        if kind == "normal+":
            return float(abs(rng.normal(p[0], p[1])))
        if kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(p[0]), math.log(p[1]))))
        values = p[0]
        return values[int(rng.integers(len(values)))]

    def to_json(self) -> list[Any]:
        """``[kind, *params]``, as a TOML spec writes it."""
        return [self.kind, *[list(x) if isinstance(x, tuple | list) else x for x in self.params]]


def _distribution(name: str, spec: Any) -> _Distribution:
    where = f"perturb.{name}"
    if not isinstance(spec, Sequence) or isinstance(spec, str) or not spec:
        raise StudySpecError(
            where,
            f"expected (distribution, parameters...), e.g. ('uniform', 0.8, 1.2); got {spec!r}",
        )
    kind, params = spec[0], tuple(spec[1:])
    if kind not in DISTRIBUTIONS:
        raise StudySpecError(
            where, f"unknown distribution {kind!r}; choose from {', '.join(DISTRIBUTIONS)}"
        )
    if kind == "choice":
        if len(params) != 1 or isinstance(params[0], str) or not isinstance(params[0], Sequence):
            raise StudySpecError(where, "choice takes one list of values: ('choice', [a, b, ...])")
        if not params[0]:
            raise StudySpecError(where, "choice needs at least one value")
        return _Distribution(kind, (tuple(params[0]),))
    if len(params) != 2:
        raise StudySpecError(where, f"{kind} takes two numbers, got {len(params)}")
    try:
        a, b = (float(x) for x in params)
    except (TypeError, ValueError):
        raise StudySpecError(where, f"{kind} takes two numbers, got {params!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise StudySpecError(where, f"{kind} takes finite numbers, got {params!r}")
    if kind in ("uniform", "loguniform") and a > b:
        raise StudySpecError(where, f"{kind}: low {a:g} > high {b:g}")
    if kind == "loguniform" and a <= 0:
        raise StudySpecError(where, f"loguniform needs 0 < low, got {a:g}")
    if kind in ("normal", "normal+") and b < 0:
        raise StudySpecError(where, f"{kind}: the standard deviation {b:g} is < 0")
    return _Distribution(kind, (a, b))


def _law_name(law: str | Law) -> str:
    return law if isinstance(law, str) else law.name


def _gain_names(law: str | Law) -> tuple[str, ...]:
    if isinstance(law, Law):
        return ()  # a law object carries its own gains
    return tuple(f.name for f in fields(REGISTRY[law].gains))


def _scenario_fields() -> tuple[str, ...]:
    return tuple(f.name for f in fields(Scenario) if f.name not in _NOT_GRIDDED)


def _kind_of(name: str, laws: Sequence[str | Law], where: str) -> str:
    """``"gain"``, ``"option"`` or ``"scenario"``: how a grid or perturb name is applied."""
    if name in _NOT_GRIDDED:
        raise StudySpecError(where, f"{name!r} cannot be varied: {_NOT_GRIDDED[name]}")
    gains = {g for law in laws for g in _gain_names(law)}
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


def _laws(laws: str | Law | Sequence[str | Law]) -> list[str | Law]:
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


def _grid(grid: Mapping[str, Sequence[Any]] | None, laws) -> dict[str, tuple[Any, ...]]:
    result = {}
    for name, values in (grid or {}).items():
        where = f"grid.{name}"
        _kind_of(name, laws, where)
        if isinstance(values, str) or not isinstance(values, Sequence | np.ndarray):
            raise StudySpecError(where, f"expected a list of values, got {values!r}")
        if len(values) == 0:
            raise StudySpecError(where, "an empty list of values: the grid would have no point")
        values = tuple(v.item() if isinstance(v, np.generic) else v for v in values)
        for value in values:
            _check_value(name, value, where)
        result[name] = values
    return result


# Controller options whose values are checked before a study runs (the controller's own lists).
_OPTION_CHOICES = {
    "estimator": ESTIMATORS,
    "discretization": DISCRETIZATIONS,
    "backend": (*BACKENDS, "numpy"),  # ("numpy": the former name of "python")
}


def _check_value(name: str, value: Any, where: str) -> None:
    """A grid value or a choice's value that cannot run, refused before anything runs."""
    if name in _OPTION_CHOICES and value not in _OPTION_CHOICES[name]:
        shown = ", ".join("none" if v is None else repr(v) for v in _OPTION_CHOICES[name])
        raise StudySpecError(where, f"unknown {name} {value!r}; choose from {shown}")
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


def _perturb(perturb: Mapping[str, Any] | None, laws, grid) -> dict[str, _Distribution]:
    result = {}
    for name, spec in (perturb or {}).items():
        where = f"perturb.{name}"
        if name in grid:
            raise StudySpecError(where, f"{name!r} is in the grid too: vary it one way")
        _kind_of(name, laws, where)
        dist = _distribution(name, spec)
        if dist.kind == "choice":
            for value in dist.params[0]:
                _check_value(name, value, where)
        elif name in _OPTION_CHOICES or name == "payload.position":
            takes = "a position [x, y, z]" if name == "payload.position" else "one of a list"
            raise StudySpecError(
                where, f"{dist.kind} draws a number; {name} takes {takes}: ('choice', [...])"
            )
        result[name] = dist
    return result


def _check_count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise StudySpecError(name, f"expected a whole number >= {minimum}, got {value!r}")
    return int(value)


# --- the runs --------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Run:
    """One run to make: what to simulate, and the row's identity and settings columns."""

    law_index: int
    point: int
    sample: int
    law: str | Law
    gains: dict[str, Any]
    options: dict[str, Any]
    changes: dict[str, Any]
    columns: dict[str, Any]
    keep: bool = False

    @property
    def key(self) -> tuple[str, int, int]:
        """``(law, point, sample)``: the run's identity in its study."""
        return _law_name(self.law), self.point, self.sample


def sample_seed(seed: int, sample: int) -> int:
    """The noise seed (``Scenario.seed``) of the runs of ``sample``: from (seed, sample) only."""
    return int(np.random.SeedSequence(seed, spawn_key=(sample,)).generate_state(1)[0])


def _stream(seed: int, sample: int, *names: str) -> np.random.Generator:
    """The random stream of one drawn name (and body) of one sample: its own, whatever else."""
    keys = tuple(zlib.crc32(n.encode()) for n in names)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(sample, *keys)))


def draws(
    perturb: Mapping[str, Any], seed: int, sample: int, bodies: Sequence[str] = ()
) -> dict[str, Any]:
    """The values drawn for ``sample``: ``{name: value}``, ``link_mass_scale`` as a dict.

    A function of ``(seed, sample)`` and of each name alone: adding a name to ``perturb``
    leaves the others' draws as they were; each body's factor has its own stream.

    Args:
        perturb: ``{name: (distribution, parameters...)}`` (see the module's table).
        seed: the study's seed.
        sample: the sample's index.
        bodies: the robot's moving bodies, for ``link_mass_scale``.
    """
    values: dict[str, Any] = {}
    for name, spec in perturb.items():
        dist = spec if isinstance(spec, _Distribution) else _distribution(name, spec)
        if name == "link_mass_scale":
            values[name] = {b: dist.draw(_stream(seed, sample, name, b)) for b in bodies}
        else:
            values[name] = dist.draw(_stream(seed, sample, name))
    return values


def _cell(value: Any, as_json: bool = False) -> Any:
    """A table cell: numbers and text as they are, lists and mappings (or all) as JSON text."""
    if isinstance(value, np.generic):
        value = value.item()
    if as_json or isinstance(value, Mapping | list | tuple | np.ndarray):
        return json.dumps(_jsonable(value))
    return value


def _value_type(value: Any) -> str | None:
    if value is None:
        return None
    if isinstance(value, bool | np.bool_):
        return "bool"
    if isinstance(value, int | float | np.integer | np.floating):
        return "number"
    return "text" if isinstance(value, str) else "other"


def _json_columns(
    grid: Mapping[str, tuple[Any, ...]], perturb: Mapping[str, _Distribution]
) -> set[str]:
    """The settings columns written as JSON text, every value of them: one type per column.

    A column whose values are not all numbers, all booleans or all text (None beside any of
    them) would not be one Parquet column: a list among numbers, a number among text.
    """
    columns = set()
    values = {**grid, **{k: d.params[0] for k, d in perturb.items() if d.kind == "choice"}}
    for name, options in values.items():
        types_ = {_value_type(v) for v in options} - {None}
        if "other" in types_ or len(types_) > 1:
            columns.add(name)
    return columns


def _plan(
    sc: Scenario,
    laws: Sequence[str | Law],
    grid: Mapping[str, tuple[Any, ...]],
    perturb: Mapping[str, _Distribution],
    samples: int,
    seed: int,
    duration: float | None,
    keep: bool,
) -> list[_Run]:
    """Every run of the study, in canonical order (law, grid point, sample)."""
    bodies = moving_bodies(load_robot(sc.robot).model) if "link_mass_scale" in perturb else ()
    kinds = {name: _kind_of(name, laws, name) for name in (*grid, *perturb)}
    points = list(itertools.product(*grid.values()))
    sample_draws = [draws(perturb, seed, i, bodies) for i in range(samples)]
    as_json = _json_columns(grid, perturb)
    runs = []
    for li, law in enumerate(laws):
        has = set(_gain_names(law))
        for p, values in enumerate(points):
            point = dict(zip(grid, values, strict=True))
            for i in range(samples):
                settings = {**point, **sample_draws[i]}
                gains, options, changes, payload = {}, {}, {}, {}
                not_applied = []
                for name, value in settings.items():
                    kind = kinds[name]
                    if kind == "gain":
                        if name in has:
                            gains[name] = value
                        else:
                            not_applied.append(name)
                    elif kind == "option":
                        options[name] = value
                    elif name.startswith("payload."):
                        payload[name.removeprefix("payload.")] = value
                    else:
                        changes[name] = _field_value(name, value)
                if payload:
                    base = sc.payload or Payload(mass=0.0)
                    if "position" in payload:
                        payload["position"] = tuple(float(x) for x in payload["position"])
                    changes["payload"] = dataclasses.replace(base, **payload)
                changes["seed"] = sample_seed(seed, i)
                if duration is not None:
                    changes["duration"] = float(duration)
                columns = {name: _cell(value, name in as_json) for name, value in point.items()}
                for name, value in sample_draws[i].items():
                    if name == "link_mass_scale":
                        encode = name in as_json
                        columns.update({f"{name}.{b}": _cell(v, encode) for b, v in value.items()})
                    else:
                        columns[name] = _cell(value, name in as_json)
                columns["seed"] = changes["seed"]
                columns["not_applied"] = ",".join(not_applied)
                runs.append(_Run(li, p, i, law, gains, options, changes, columns, keep))
    return runs


def _field_value(name: str, value: Any) -> Any:
    if name in ("q0", "dq0", "stiffness", "input_gain") and value is not None:
        return np.asarray(value, dtype=float)
    if name == "encoder_resolution" and isinstance(value, list):
        return tuple(value)
    if name == "known" and value is not None:
        return frozenset(value)
    return value


def _scenario_of(run: _Run, sc: Scenario) -> Scenario:
    sc = sc.with_options(**run.changes)
    if sc.window_start >= sc.duration:
        # A short run: measure over its second half rather than report empty windows (as the
        # tsmc run command does).
        sc = sc.with_options(window_start=sc.duration / 2)
    return sc


def _execute(run: _Run, sc: Scenario) -> tuple[dict[str, Any], SimulationResult | None]:
    """One run, here: its row (a raised exception is a row too) and its result if kept."""
    start = time.perf_counter()
    result = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = simulate(_scenario_of(run, sc), run.law, **run.options, **run.gains)
        except Exception as exc:  # a run that raises is a row, never the end of the study
            failure = f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - start
    row: dict[str, Any] = {
        "law": _law_name(run.law),
        "point": run.point,
        "sample": run.sample,
        **run.columns,
    }
    if result is None:
        row.update(status="error", message=failure, verdict="error")
    else:
        row.update(status=result.status, message=result.message, verdict=result.verdict)
        row.update(_measures(result))
    row["wall_time"] = wall
    row["warnings"] = "; ".join(dict.fromkeys(str(w.message) for w in caught))
    return row, result if run.keep else None


def _measures(result: SimulationResult) -> dict[str, Any]:
    row: dict[str, Any] = {"tracking": result.tracking, "within_limits": result.within_limits}
    per_output = {
        "max_error": result.max_error(),
        "rms_error": result.rms_error(),
        "reaching_time": result.reaching_time(),
        "final_Dhat": result.final_dhat(),
        "guard_events": result.guard_events,
    }
    per_input = {
        "hf_fraction": result.hf_fraction(),
        "tv_per_s": result.tv_per_s(),
        "effort": result.effort(),
        "max_abs_u": result.max_abs_u(),
        "peak_abs_u": result.peak_abs_u(),
        "limit_ratio": result.limit_ratio(),
    }
    per_run = {
        "settle_time": result.settle_time(),
        "singular_steps": float(np.count_nonzero(result.singular)),
    }
    for name in METRICS:
        if name in per_run:
            row[name] = float(per_run[name])
            continue
        values = per_output.get(name, per_input.get(name))
        joints = result.output_names if name in per_output else result.input_names
        if values is None:
            continue
        values = np.asarray(values, dtype=float)
        row[name] = worst(values)
        row.update({f"{name}.{j}": float(v) for j, v in zip(joints, values, strict=True)})
    return row


# --- where the runs run ----------------------------------------------------------------------

# Every run is its own task, on every executor: a finished run reaches the parent (and, with
# out=, the directory) at once, whatever then happens to the study. A pool's task costs well
# under a millisecond, a run tens of milliseconds at least (benchmarks/studies.py: overhead).

# The study a forked worker runs, inherited from the parent (scenarios hold closures): set
# just before the pool starts, cleared after. "started" is shared memory: which runs a
# worker began, so that a dead worker's run can be told from the runs it did not touch.
_FORKED: dict[str, Any] = {}
# Scenarios a dask worker has received, by reference: built or unpickled once per process.
_RECEIVED: dict[tuple[str, str], Scenario] = {}

Row = tuple[dict[str, Any], SimulationResult | None]


def _forked_run(index: int) -> Row:
    _FORKED["started"][index] = 1
    return _execute(_FORKED["runs"][index], _FORKED["scenario"])


def _crashed(run: _Run, how: str) -> Row:
    """The row of a run that killed the process running it, every time it was tried."""
    row: dict[str, Any] = {
        "law": _law_name(run.law),
        "point": run.point,
        "sample": run.sample,
        **run.columns,
        "status": "crashed",
        "message": how,
        "verdict": "error",
        "wall_time": math.nan,
        "warnings": "",
    }
    return row, None


def _dask_run(kind: str, value: Any, run: _Run) -> Row:
    """One run on a dask worker; the scenario by name or as cloudpickled bytes."""
    key = (kind, value if kind == "name" else hashlib.sha256(value).hexdigest())
    sc = _RECEIVED.get(key)
    if sc is None:
        if kind == "name":
            from ..simulation.scenarios import scenario

            sc = scenario(value)
        else:
            import cloudpickle

            sc = cloudpickle.loads(value)
        _RECEIVED.clear()  # one study's scenario at a time
        _RECEIVED[key] = sc
    return _execute(run, sc)


def _the_bytes(data: bytes) -> bytes:
    """A dask task that is its argument: data the scheduler can make again if lost."""
    return data


def _serial(runs, sc):
    for run in runs:
        yield _execute(run, sc)


def _processes(runs: list[_Run], sc: Scenario, workers: int, late: list[Row]):
    """The runs in forked workers, one task each; a worker's death is survived.

    After a worker dies, the runs it and the others had begun are made again one at a time,
    each in a fresh worker: a run that kills its worker again is a ``crashed`` row, and the
    rest of the study goes on. Rows that finished when the study is stopped (Ctrl-C, or the
    consumer stopping) go to ``late``: the caller writes them.
    """
    from concurrent.futures.process import BrokenProcessPool

    from .pool import can_fork, in_parallel

    if not can_fork():
        yield from _serial(runs, sc)
        return
    _warm_up(sc, runs)
    started = multiprocessing.get_context("fork").RawArray("b", len(runs))
    _FORKED.update(scenario=sc, runs=runs, started=started)
    todo = list(range(len(runs)))
    try:
        while todo:
            received: set[int] = set()
            salvaged: list[tuple[int, Row]] = []

            def salvage(index, row, salvaged=salvaged):
                salvaged.append((index, row))

            pool = in_parallel(_forked_run, todo, min(workers, len(todo)), salvage=salvage)
            try:
                with contextlib.closing(pool):
                    for index, row in pool:
                        received.add(index)
                        yield row
                todo = []
            except BrokenProcessPool:
                for index, row in salvaged:
                    received.add(index)
                    yield row
                unfinished = [i for i in todo if i not in received]
                suspects = [i for i in unfinished if started[i]]
                for index in suspects:
                    yield _alone(index, runs[index])
                todo = [i for i in unfinished if not started[i]]
            except BaseException:
                late.extend(row for _, row in salvaged)
                raise
    except TsmcError:
        raise
    except Exception as exc:
        raise StudyError(
            f"the worker processes failed ({type(exc).__name__}: {exc}); the runs finished so "
            "far are kept (with out=, the same call resumes)"
        ) from exc
    finally:
        _FORKED.clear()


def _alone(index: int, run: _Run) -> Row:
    """A run that was under way when a worker died, again, alone in a fresh worker."""
    from concurrent.futures.process import BrokenProcessPool

    from .pool import in_parallel

    try:
        with contextlib.closing(in_parallel(_forked_run, [index], 1)) as pool:
            for _, row in pool:
                return row
    except BrokenProcessPool:
        pass
    return _crashed(
        run,
        "the run killed the worker process running it, twice (os._exit, a fatal signal or a "
        "crash in compiled code); the study went on without it",
    )


def _warm_up(sc: Scenario, runs: list[_Run]) -> None:
    """One control period of each law here, so that forked workers inherit compiled steps."""
    seen = set()
    for run in runs:
        if run.key[0] in seen:
            continue
        seen.add(run.key[0])
        with warnings.catch_warnings(), contextlib.suppress(Exception):
            warnings.simplefilter("ignore")
            short = _scenario_of(run, sc)
            simulate(short.with_options(duration=1.0 / short.control_rate), run.law)


_SCHEMES = ("tcp", "tls", "inproc", "ws", "wss", "ucx")  # dask's communication protocols


@dataclass
class _Cluster:
    """A dask client to run a study on, and what to close after it (what sweep started)."""

    client: Any
    cluster: Any = None
    ours: bool = False

    def close(self) -> None:
        with contextlib.suppress(Exception):
            if self.ours:
                self.client.close()
        with contextlib.suppress(Exception):
            if self.cluster is not None:
                self.cluster.close()


def _connect(executor: Any, workers: int | None) -> _Cluster:
    """The dask executor's client: the user's, a new local cluster's, or a scheduler's."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor='dask')") from None
    if isinstance(executor, Client):
        return _Cluster(executor)
    if executor == "dask":
        cluster = None
        try:
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            return _Cluster(Client(cluster), cluster, ours=True)
        except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close()
            raise StudyError(
                f"could not start a local dask cluster ({type(exc).__name__}: {exc})"
            ) from None
    try:
        return _Cluster(Client(executor), ours=True)
    except (OSError, TimeoutError, ValueError) as exc:
        raise StudySpecError(
            "executor",
            f"cannot reach a dask scheduler at {executor} ({type(exc).__name__}: {exc})",
        ) from None


def _dask(runs: list[_Run], client: Any, reference: tuple[str, Any], late: list[Row]):
    """The runs on a dask cluster, one task each.

    A scenario that is not registered goes as cloudpickled bytes inside a task of its own,
    which the scheduler makes again if the workers holding it die. A task whose worker dies
    is moved to another (``distributed.scheduler.allowed-failures`` times, dask's rule): a run
    that kills every worker it is given is a ``crashed`` row. Rows that finished when the
    study is stopped go to ``late``: the caller writes them.
    """
    from dask.distributed import as_completed

    try:
        from distributed.scheduler import KilledWorker
    except ImportError:  # pragma: no cover - older dask
        from distributed import KilledWorker

    kind, value = reference
    if kind == "pickle":
        value = client.submit(_the_bytes, value, pure=True)
    futures = {
        client.submit(_dask_run, kind, value, run, pure=False, retries=1): run for run in runs
    }
    yielded = set()
    try:
        for future in as_completed(futures):
            yielded.add(future)
            try:
                row = future.result()
            except KilledWorker as exc:
                row = _crashed(
                    futures[future],
                    f"the run killed every dask worker it was given ({exc}); the study went on "
                    "without it",
                )
            except Exception as exc:
                raise StudyError(
                    f"the dask cluster lost the study ({type(exc).__name__}: {exc}): its "
                    "scheduler or every worker gone? The runs finished so far are kept (with "
                    "out=, the same call resumes)"
                ) from exc
            yield row
            future.release()
    finally:
        for future in futures:  # stopped: what finished meanwhile is kept too
            if future not in yielded and future.status == "finished":
                with contextlib.suppress(Exception):
                    late.append(future.result(timeout=5))
        with contextlib.suppress(Exception):
            client.cancel([f for f in futures if not f.done()])
            if kind == "pickle":
                client.cancel(value)


def _pickled(sc: Scenario) -> bytes:
    try:
        import cloudpickle
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor='dask')") from None
    try:
        return cloudpickle.dumps(sc)
    except Exception as exc:
        raise StudySpecError(
            "scenario",
            f"cannot be sent to dask workers: it does not pickle ({type(exc).__name__}: {exc})",
        ) from None


# --- the output directory --------------------------------------------------------------------


class _Directory:
    """A study's directory: ``spec.json``, ``parts/``, ``runs.parquet``, ``summary.csv``."""

    def __init__(self, path: Path, spec: dict[str, Any]) -> None:
        self.path = path
        self.parts = path / "parts"
        self._spec = spec
        self._rows: list[dict[str, Any]] = []
        self._last = time.monotonic()
        self._lock: int | None = None
        self._next = 0
        self._check(spec)  # (nothing written yet: open() does)

    def open(self) -> None:
        """Make the directory (and its spec.json) if new, and lock it against other sweeps.

        Raises:
            StudyDirectoryError: another sweep holds the lock.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        spec_file = self.path / "spec.json"
        if not spec_file.is_file():
            _atomic_write(spec_file, (json.dumps(self._spec, indent=2) + "\n").encode())
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            fcntl = None
        if fcntl is not None:
            handle = os.open(self.path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(handle)
                raise StudyDirectoryError(
                    self.path,
                    "another sweep is writing to it (it holds .lock); wait for that one to "
                    "end, or choose another out=",
                ) from None
            self._lock = handle
        self._check(self._spec)  # again, locked: another sweep may have written it meanwhile
        self.parts.mkdir(exist_ok=True)
        numbers = [_part_number(p) for p in self.parts.glob("part-*.parquet")]
        self._next = max(numbers, default=-1) + 1

    def close(self) -> None:
        """Release the lock (the lock file stays: removing it would race another sweep)."""
        if self._lock is not None:
            os.close(self._lock)  # (closing the descriptor releases the flock)
            self._lock = None

    def _check(self, spec: dict[str, Any]) -> None:
        path = self.path
        if path.exists() and not path.is_dir():
            raise StudyDirectoryError(path, "exists and is not a directory")
        spec_file = path / "spec.json"
        if spec_file.is_file():
            try:
                old = json.loads(spec_file.read_text())
            except (OSError, ValueError) as exc:
                raise StudyDirectoryError(
                    path, f"spec.json is not a study's spec ({exc})"
                ) from None
            if not isinstance(old, dict) or old.get("study") != _SPEC_VERSION:
                raise StudyDirectoryError(path, "spec.json is not the spec of a tsmc study")
            for name in sorted(set(old) | set(spec)):
                if old.get(name) != spec.get(name):
                    raise StudySpecError(
                        name,
                        f"differs from the study already in this directory "
                        f"({_short(old.get(name))} there, {_short(spec.get(name))} now): "
                        "choose another out= or remove it",
                        source=spec_file,
                    )
            return
        if path.is_dir() and any(p.name != ".lock" for p in path.iterdir()):
            raise StudyDirectoryError(
                path, "is not empty and holds no study (no spec.json): choose another out="
            )

    def done(self) -> pd.DataFrame | None:
        """The rows already written (consolidated file and part files), or None."""
        return _read_rows(self.path)

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Buffer finished rows; write a part file every few seconds or rows."""
        self._rows.extend(rows)
        if len(self._rows) >= _FLUSH_ROWS or time.monotonic() - self._last >= _FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as the next part file (whole or not at all)."""
        self._last = time.monotonic()
        if not self._rows:
            return
        import pandas as pd

        frame = _normalize(pd.DataFrame(self._rows))
        target = self.parts / f"part-{self._next:06d}.parquet"
        _atomic_parquet(frame, target)
        self._next += 1
        self._rows = []

    def series(self, key: tuple[str, int, int], result: SimulationResult) -> None:
        """Save a kept run's time series as ``series/<run key>.npz`` (:func:`_file_key`)."""
        folder = self.path / "series"
        folder.mkdir(exist_ok=True)
        target = folder / f"{_file_key(key)}.npz"
        temporary = folder / f".{target.name}.tmp.npz"
        result.to_npz(temporary, overwrite=True)
        os.replace(temporary, target)

    def finish(self, runs: pd.DataFrame, summary: pd.DataFrame) -> None:
        """The consolidated ``runs.parquet`` and ``summary.csv``; the part files then go."""
        _atomic_parquet(runs, self.path / "runs.parquet")
        _atomic_write(self.path / "summary.csv", summary.to_csv(index=False).encode())
        for part in self.parts.glob("part-*.parquet"):
            part.unlink()


def _part_number(path: Path) -> int:
    try:
        return int(path.stem.removeprefix("part-"))
    except ValueError:
        return -1


def _file_key(key: tuple[str, int, int]) -> str:
    """A kept run's file name: ``<law>-p<point>-s<sample>``.

    A law name with characters other than ``[A-Za-z0-9_.+-]`` has them replaced by ``_`` and
    a digest of the name added, so that two names never give one file.
    """
    law, point, sample = key
    safe = re.sub(r"[^A-Za-z0-9_.+-]", "_", law)
    if safe != law:
        safe += "-" + hashlib.sha256(law.encode()).hexdigest()[:8]
    return f"{safe}-p{point}-s{sample}"


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _atomic_write(path: Path, data: bytes) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_bytes(data)
    os.replace(temporary, path)


def _atomic_parquet(frame: pd.DataFrame, path: Path) -> None:
    import pyarrow as pa

    temporary = path.with_name(f".{path.name}.tmp")
    try:
        frame.to_parquet(temporary, engine="pyarrow", index=False)
    except (pa.ArrowException, ValueError, TypeError) as exc:
        with contextlib.suppress(OSError):
            temporary.unlink()
        bad = []
        for name in frame.columns:
            try:
                pa.array(frame[name], from_pandas=True)
            except (pa.ArrowException, ValueError, TypeError):
                bad.append(str(name))
        where = f"column {', '.join(bad)}" if bad else "the table"
        raise StudyError(
            f"cannot write {path.name}: {where} does not make one Parquet column "
            f"({type(exc).__name__}: {exc}); the rows not written are in memory only"
        ) from None
    os.replace(temporary, path)


def _read_rows(path: Path) -> pd.DataFrame | None:
    import pandas as pd

    files = []
    if (path / "runs.parquet").is_file():
        files.append(path / "runs.parquet")
    files += sorted((path / "parts").glob("part-*.parquet"))
    frames = [pd.read_parquet(f, engine="pyarrow") for f in files]
    frames = [f for f in frames if len(f)]
    if not frames:
        return None
    rows = pd.concat(frames, ignore_index=True)
    return rows.drop_duplicates(subset=list(_KEY), keep="first")


# --- the table -------------------------------------------------------------------------------

# The units of the scenario fields a study varies most (for figures' axes).
_SETTING_UNITS = {
    "control_rate": "Hz",
    "duration": "s",
    "mass_scale": "-",
    "link_mass_scale": "-",
    "payload": "kg",  # payload.mass (payload.position: m)
    "payload.mass": "kg",
    "payload.position": "m",
    "noise_q": "rad",
    "noise_dq": "rad/s",
    "encoder_resolution": "rad",
    "tde_tau": "s",
}

_FIRST = ("law", "point", "sample")
_STATUS = ("seed", "not_applied", "status", "message", "verdict", "tracking", "within_limits")
_LAST = ("wall_time", "warnings")


def _normalize(runs: pd.DataFrame, laws: Sequence[str] | None = None) -> pd.DataFrame:
    """Canonical columns, dtypes and (given the laws' order) rows: the same table however made."""
    import pandas as pd

    # Every measure has its column, NaN where no run gave it (a study in which no run
    # succeeded has no measure at all, and is a table all the same).
    missing = {name: np.nan for name in METRICS if name not in runs.columns}
    if missing and len(runs.columns):
        runs = runs.assign(**missing)
    columns = list(runs.columns)
    settings = [c for c in columns if c not in (*_FIRST, *_STATUS, *_LAST) and not _metric(c)]
    measures = []
    for name in METRICS:
        if name in columns:
            measures.append(name)
        measures += [c for c in columns if c.startswith(f"{name}.")]
    order = [c for c in (*_FIRST, *settings, *_STATUS, *measures, *_LAST) if c in columns]
    runs = runs[order].copy()
    for name in ("point", "sample", "seed"):
        if name in runs:
            runs[name] = runs[name].astype("int64")
    for name in ("tracking", "within_limits"):
        if name in runs:
            runs[name] = runs[name].astype("boolean")
    numeric = [*measures, "wall_time"]
    try:  # one conversion of the whole block (a column at a time is most of this function)
        runs[numeric] = runs[numeric].astype("float64")
    except (TypeError, ValueError):  # a text cell among the numbers: NaN there
        for name in numeric:
            runs[name] = pd.to_numeric(runs[name], errors="coerce").astype("float64")
    for name in ("law", "not_applied", "status", "message", "verdict", "warnings"):
        if name in runs:
            runs[name] = runs[name].fillna("").astype(object)
    if laws is not None:
        rank = {law: i for i, law in enumerate(laws)}
        runs = runs.assign(_rank=runs["law"].map(rank))
        runs = runs.sort_values(["_rank", "point", "sample"], kind="stable").drop(columns="_rank")
        runs = runs.reset_index(drop=True)
    return runs


def _metric(column: str) -> bool:
    return column in METRICS or any(column.startswith(f"{m}.") for m in METRICS)


def _summary(
    runs: pd.DataFrame, metric: str, by: Sequence[str], laws: Sequence[str]
) -> pd.DataFrame:
    import pandas as pd

    if not isinstance(metric, str) or (metric not in runs.columns and metric not in METRICS):
        choices = list(dict.fromkeys([*METRICS, *(c for c in runs.columns if _metric(c))]))
        raise StudySpecError("metric", f"no column {metric!r}; the metrics: {', '.join(choices)}")
    if metric in runs.columns and not pd.api.types.is_numeric_dtype(runs[metric]):
        raise StudySpecError(
            "metric", f"{metric!r} is not a numeric column; the metrics: {', '.join(METRICS)}"
        )
    if not by:
        raise StudySpecError("by", "no column to group by: give one or more, or None")
    stats_columns = ["runs", "failures", "failure_rate", "tracking", "n", "median", "p5", "p95"]
    if not len(runs):  # no run written yet: no group
        return pd.DataFrame(columns=[*by, *stats_columns, "not_applied"])
    for name in by:
        if not isinstance(name, str) or name not in runs.columns:
            raise StudySpecError("by", f"no column {name!r}; the columns: {', '.join(runs)}")
    if metric not in runs.columns:  # a known measure no run gave
        runs = runs.assign(**{metric: np.nan})
    out = []
    for keys, group in runs.groupby(list(by), sort=False, dropna=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        ok = group["status"] == "ok"
        values = group.loc[ok, metric].to_numpy(dtype=float)
        values = values[np.isfinite(values)]
        stats = np.percentile(values, [50, 5, 95]) if values.size else np.full(3, np.nan)
        row = dict(zip(by, keys, strict=True))
        row.update(
            runs=len(group),
            failures=int((~ok).sum()),
            failure_rate=float((~ok).mean()),
            tracking=int((group["verdict"] == "tracking").sum()) if "verdict" in group else 0,
            n=int(values.size),
            median=float(stats[0]),
            p5=float(stats[1]),
            p95=float(stats[2]),
            not_applied=",".join(dict.fromkeys(x for x in group["not_applied"] if x)),
        )
        out.append(row)
    table = pd.DataFrame(out)
    if "law" in table and len(table):
        rank = {law: i for i, law in enumerate(laws)}
        table = table.iloc[np.argsort(table["law"].map(rank).to_numpy(), kind="stable")]
    return table.reset_index(drop=True)


@dataclass(frozen=True, eq=False)
class Study:
    """A study's runs, one row each, and its specification.

    Attributes:
        runs: one row per run, in canonical order (law order, grid point, sample): ``law``,
            ``point`` (the grid point's index), ``sample``, one column per grid name and per
            perturbed name (the drawn value; ``link_mass_scale.<body>`` per body), ``seed``
            (the noise seed of the run), ``not_applied`` (the grid or perturbed gains this
            law does not have, comma-separated), ``status`` (``ok``, ``diverged``, ``error``: it
            raised, ``crashed``: it killed the worker process running it), ``message``,
            ``verdict``, ``tracking``, ``within_limits``, the measures of
            :data:`METRICS` as the worst joint's value (a column for each, NaN where a run gave
            none) and one column ``metric.joint`` per joint, ``wall_time`` [s] and
            ``warnings`` (those the run raised, ``; ``-joined). A setting whose values are not
            all numbers, all booleans or all text (a list among numbers) is JSON text.
        spec: the canonical specification (as ``spec.json`` holds it).
        out: the study's directory, or None.
    """

    runs: pd.DataFrame
    spec: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None

    def __post_init__(self) -> None:
        # What the figures need to tell settings from measures, and the settings' units.
        perturbed = [
            c
            for name in self.spec.get("perturb", {})
            for c in self.runs.columns
            if c == name or c.startswith(f"{name}.")
        ]
        self.runs.attrs.update(
            grid=self.grid_names,
            perturb=perturbed,
            units={c: _SETTING_UNITS.get(c.partition(".")[0]) for c in perturbed}
            | {c: _SETTING_UNITS.get(c) for c in self.grid_names},
            scenario=(self.spec.get("scenario") or {}).get("name"),
        )

    @property
    def laws(self) -> list[str]:
        """The laws' names, in the study's order."""
        return [law if isinstance(law, str) else law["name"] for law in self.spec.get("laws", [])]

    @property
    def grid_names(self) -> list[str]:
        """The grid's names, in order."""
        return list(self.spec.get("grid", {}))

    def summary(self, metric: str = "max_error", by: str | Sequence[str] | None = None):
        """Median, 5th and 95th percentiles of ``metric`` and the failure rate, per group.

        Args:
            metric: a column of :attr:`runs` (``max_error``, ``rms_error.joint2``, ...).
            by: the columns to group by; None: the law and every grid name (one row per law
                and grid point).

        Returns:
            A DataFrame, one row per group in the study's order: the ``by`` columns, ``runs``,
            ``failures`` (runs not ``ok``), ``failure_rate``, ``tracking`` (runs whose verdict
            is ``tracking``), ``n`` (the values the statistics
            are of: the ``ok`` runs whose ``metric`` is finite, so ``runs - failures - n`` ok
            runs have no value, e.g. a ``reaching_time`` never reached), ``median``, ``p5``,
            ``p95`` (NaN if ``n`` is 0), ``not_applied`` (grid or drawn gains the group's law
            does not have). A measure of :data:`METRICS` that no run gave (every run failed)
            has NaN statistics; an empty study, no row.

        Raises:
            StudySpecError: ``metric`` is not a numeric column nor one of :data:`METRICS`,
                ``by`` is empty or names no column.
        """
        groups = (
            ["law", *self.grid_names] if by is None else ([by] if isinstance(by, str) else list(by))
        )
        return _summary(self.runs, metric, groups, self.laws)

    @classmethod
    def load(cls, out: str | Path) -> Study:
        """Read a study's directory back (finished, or the rows written so far).

        Raises:
            StudyDirectoryError: the directory holds no study.
        """
        _require(parquet=True)
        path = Path(out)
        try:
            spec = json.loads((path / "spec.json").read_text())
        except (OSError, ValueError):
            raise StudyDirectoryError(path, "holds no study (no readable spec.json)") from None
        if not isinstance(spec, dict) or spec.get("study") != _SPEC_VERSION:
            raise StudyDirectoryError(path, "spec.json is not the spec of a tsmc study")
        rows = _read_rows(path)
        import pandas as pd

        study = cls(pd.DataFrame(columns=list(_KEY)), spec, path)
        if rows is not None:
            study = cls(_normalize(rows, study.laws), spec, path)
        return study

    def figures(self, directory: str | Path) -> list[Path]:
        """Write the study's figures to ``directory`` (:func:`tsmc.plots.study_figures`)."""
        from ..views.plots import study_figures

        return study_figures(self.runs, directory)

    def plot(self, kind: str = "scatter", **kwargs: Any):
        """A figure of the runs: ``kind`` is ``scatter``, ``boxplot`` or ``heatmap``.

        The figures are :func:`tsmc.plots.study_scatter`, ``study_boxplot`` and
        ``study_heatmap``, given :attr:`runs` and ``kwargs``.
        """
        from ..views import plots

        draw = getattr(plots, f"study_{kind}", None)
        if draw is None:
            raise StudySpecError("kind", f"no study figure {kind!r} (scatter, boxplot, heatmap)")
        return draw(self.runs, **kwargs)


# --- sweep -----------------------------------------------------------------------------------


def _require(parquet: bool = False) -> None:
    try:
        import pandas  # noqa: F401

        if parquet:
            import pyarrow  # noqa: F401
    except ImportError:
        raise MissingExtraError("sweep", "a study (tsmc.sweep, tsmc.Study, tsmc sweep)") from None


def sweep(
    scenario: str | Scenario,
    laws: str | Law | Sequence[str | Law],
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: int = 1,
    perturb: Mapping[str, Any] | None = None,
    seed: int = 0,
    executor: Any = "processes",
    workers: int | None = None,
    out: str | Path | None = None,
    duration: float | None = None,
    keep: str | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> Study:
    """Run every law at every grid point, ``samples`` times with drawn perturbations.

    Args:
        scenario: a :class:`tsmc.Scenario` or the name of a registered one.
        laws: a law name or :class:`tsmc.Law`, or a list of them.
        grid: ``{name: [values]}``, run as a full product (in the order given) for every law.
            A name is a gain of the laws (applied to those that have it; the others' rows
            say so in ``not_applied``), a controller option (:func:`controller_option_names`)
            or a scenario field (``control_rate``, ``mass_scale``, ``noise_dq``,
            ``duration``, ``payload.mass``, ...).
        samples: runs per law and grid point, each with its own draws and noise seed.
        perturb: ``{name: (distribution, parameters...)}`` (see the module's table), the same
            names as the grid's (never one in both) and ``link_mass_scale`` (one draw per
            moving body).
        seed: the study's seed: the draws and the noise seed of sample ``i`` come from
            ``(seed, i)`` alone, the same for every law and grid point.
        executor: ``"serial"`` (here), ``"processes"`` (forked local processes, one or more),
            ``"dask"`` (a local ``dask.distributed.LocalCluster``, closed afterwards), a
            scheduler's address (``tcp://host:8786``; also ``tls``, ``inproc``, ``ws``, ``wss``,
            ``ucx``), reached before ``out`` is written, or a ``dask.distributed.Client`` (left
            open).
        workers: processes (``"processes"``, ``"dask"``); None: one per core.
        out: a directory for the runs (Parquet part files as they finish, then
            ``runs.parquet``, ``summary.csv`` and ``spec.json``); the same call again
            resumes: the runs found there are not made again. None: in memory only.
        duration: the simulated time of every run [s]; None: the scenario's.
        keep: ``"npz"`` to keep every run's time series as ``out/series/<run key>.npz``
            (needs ``out``); None: measures only.
        progress: called as ``progress(done, total, failures)`` when runs finish (``done``
            counts the runs resumed from ``out``; failures are runs not ``ok``).

    Returns:
        The study (from ``out``'s consolidated file if given).

    Raises:
        StudySpecError: an unknown or doubly varied name, an empty grid list, a bad
            distribution, a value that cannot run (``payload.position`` not [x, y, z], an
            unknown ``estimator`` or ``discretization``), ``samples < 1``, a scenario dask
            cannot receive, a scheduler that cannot be reached (``field="executor"``), a
            scenario that cannot be fingerprinted given ``out``, or a spec that differs from
            the study already in ``out``.
        StudyDirectoryError: ``out`` holds something that is not a study, or another sweep
            is writing to it.
        StudyError: the dask cluster lost the study, a part file could not be written, or
            ``out`` holds other runs than the study's (finished runs are kept).
        MissingExtraError: pandas, pyarrow or dask is not installed (``pin-tsmc[sweep]``).
    """
    _require(parquet=out is not None)
    name = scenario if isinstance(scenario, str) else None
    if name is not None:
        from ..simulation.scenarios import scenario as registered

        sc = registered(name)
    elif isinstance(scenario, Scenario):
        sc = scenario
    else:
        raise StudySpecError("scenario", f"expected a Scenario or a name, got {scenario!r}")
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

    try:
        digest = fingerprint(sc)
    except StudySpecError:
        if out is not None:  # a resume could not tell this scenario from another
            raise
        digest = None
    spec = _spec(sc, digest, name, laws, grid_, perturb_, samples, seed, duration, keep)
    runs = _plan(sc, laws, grid_, perturb_, samples, seed, duration, keep is not None)
    expected = {run.key for run in runs}
    total, failures = len(runs), 0
    directory = None if out is None else _Directory(Path(out), spec)  # checked, not made yet
    with contextlib.ExitStack() as stack:
        # Everything that can fail before a run is made fails before out= is written: the
        # scenario pickled for dask, the cluster reached.
        cluster = None
        if executor not in ("serial", "processes"):
            reference = ("name", name) if name is not None else ("pickle", _pickled(sc))
            cluster = _connect(executor, workers)
            stack.callback(cluster.close)
        if directory is not None:
            directory.open()  # made if new, and locked until the study ends
            stack.callback(directory.close)
        rows: list[dict[str, Any]] = []  # (with out=, the directory holds them)
        done = None if directory is None else directory.done()
        if done is not None:  # resumed: the runs already there are not made again
            finished = set(zip(done["law"], done["point"], done["sample"], strict=True))
            runs = [run for run in runs if run.key not in finished]
            failures = int((done["status"] != "ok").sum())
        count = total - len(runs)
        if progress is not None:
            progress(count, total, failures)

        late: list[Row] = []  # rows a stopped executor hands over after the fact

        def keep_rows(made: list[Row]) -> None:
            for row, result in made:
                if directory is not None and result is not None:
                    directory.series((row["law"], row["point"], row["sample"]), result)
            if directory is not None:
                directory.add([row for row, _ in made])
            else:
                rows.extend(row for row, _ in made)

        if executor == "serial":
            made = _serial(runs, sc)
        elif executor == "processes":
            made = _processes(runs, sc, workers or os.cpu_count() or 1, late)
        else:
            made = _dask(runs, cluster.client, reference, late)
        try:
            with contextlib.closing(made):
                for row, result in made:  # each run as it finishes
                    keep_rows([(row, result)])
                    failures += row["status"] != "ok"
                    count += 1
                    if progress is not None:
                        progress(count, total, failures)
        finally:
            if late:
                keep_rows(late)
            if directory is not None:
                directory.flush()  # whatever happened: nothing finished is lost
        import pandas as pd

        law_names = [_law_name(law) for law in laws]
        if directory is None:
            table = _normalize(pd.DataFrame(rows), law_names) if rows else pd.DataFrame()
            return Study(table, spec, None)
        study = Study.load(directory.path)
        keys = list(zip(study.runs["law"], study.runs["point"], study.runs["sample"], strict=True))
        if len(keys) != total or set(keys) != expected:
            missing, extra = expected - set(keys), set(keys) - expected
            raise StudyError(
                f"{directory.path}: {len(keys)} distinct runs after the study, {total} expected "
                f"({len(missing)} missing, e.g. {sorted(missing)[:3]}; {len(extra)} not of this "
                "study): not consolidated; the part files are kept"
            )
        directory.finish(study.runs, study.summary())  # runs.parquet holds study.runs now
        return study


def _check_executor(executor: Any) -> Any:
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


# --- the canonical spec ----------------------------------------------------------------------


def _spec(sc, digest, name, laws, grid, perturb, samples, seed, duration, keep) -> dict[str, Any]:
    from .. import __version__

    spec = {
        "study": _SPEC_VERSION,
        "scenario": {
            "name": sc.name,
            "registered": name is not None,
            "fingerprint": digest,
        },
        "laws": [
            law
            if isinstance(law, str)
            else {"name": law.name, "class": _qualname(type(law)), "parameters": _canonical(law)}
            for law in laws
        ],
        "grid": {k: [_jsonable(v) for v in values] for k, values in grid.items()},
        "perturb": {k: d.to_json() for k, d in perturb.items()},
        "samples": samples,
        "seed": seed,
        "duration": duration,
        "keep": keep,
        "tsmc_version": __version__,
    }
    return json.loads(json.dumps(spec))  # as spec.json reads back (tuples become lists)


class _UnfingerprintableError(Exception):
    """A value whose content cannot be digested (it neither is known nor pickles)."""


def fingerprint(sc: Scenario) -> str:
    """A digest of everything a scenario holds, stable from one process to the next.

    Arrays by value, robots by their inertias and friction, functions by their code, closure,
    defaults and the plain values of the globals they read, ``functools.partial`` by its
    function and arguments, bound methods by their function and object, objects by their
    attributes (``__dict__`` and ``__slots__``), anything else by its cloudpickle bytes: a
    changed scenario gets another fingerprint.

    Raises:
        StudySpecError: something in the scenario can be digested none of these ways (a study
            of it in ``out=`` could not tell a resume of the same study from another).
    """
    try:
        text = json.dumps(_canonical(sc), sort_keys=True, default=str)
    except _UnfingerprintableError as exc:
        raise StudySpecError(
            "scenario",
            f"cannot be fingerprinted: {exc}; a study of it cannot be resumed from out= "
            "(run it without out=, or make that part plain data)",
        ) from None
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _qualname(obj: Any) -> str:
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', type(obj).__name__)}"


def _code_digest(code: types.CodeType) -> str:
    digest = hashlib.sha256(code.co_code)
    for const in code.co_consts:
        digest.update(
            (_code_digest(const) if isinstance(const, types.CodeType) else repr(const)).encode()
        )
    digest.update(repr(code.co_names).encode())
    return digest.hexdigest()[:16]


_PLAIN = (type(None), bool, int, float, str, np.ndarray, np.generic)


def _pickled_digest(value: Any) -> dict[str, str]:
    """Anything else: the digest of its cloudpickle bytes, or un-fingerprintable."""
    try:
        import cloudpickle

        data = cloudpickle.dumps(value)
    except Exception as exc:
        raise _UnfingerprintableError(
            f"a {_qualname(type(value))} that does not pickle ({type(exc).__name__}: {exc})"
        ) from None
    return {"class": _qualname(type(value)), "pickle": hashlib.sha256(data).hexdigest()[:16]}


def _slots(value: Any) -> dict[str, Any]:
    names = []
    for klass in type(value).__mro__:
        slots = klass.__dict__.get("__slots__", ())
        names += [slots] if isinstance(slots, str) else list(slots)
    state = {}
    for name in dict.fromkeys(names):
        if name not in ("__dict__", "__weakref__") and hasattr(value, name):
            state[name] = getattr(value, name)
    return state


def _canonical(value: Any, depth: int = 0) -> Any:
    import pinocchio as pin

    if depth > 32:  # deeper than data is nested: a structure that refers to itself
        return _pickled_digest(value)
    down = depth + 1
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else repr(float(value))
    if isinstance(value, np.ndarray):
        return {"array": _canonical(value.tolist(), down), "dtype": str(value.dtype)}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        return {
            str(k): _canonical(v, down) for k, v in sorted(value.items(), key=lambda i: str(i[0]))
        }
    if isinstance(value, set | frozenset):
        return sorted((_canonical(v, down) for v in value), key=json.dumps)
    if isinstance(value, list | tuple):
        return [_canonical(v, down) for v in value]
    if isinstance(value, Robot):
        return {"robot": value.name, "source": value.source, "model": _canonical(value.model, down)}
    if isinstance(value, pin.Model):
        inertias = [
            [x.mass, *x.lever.tolist(), *x.inertia.ravel().tolist()] for x in value.inertias
        ]
        return {
            "model": value.name,
            "joints": list(value.names),
            "inertias": _canonical(inertias, down),
            "armature": _canonical(value.armature, down),
            "damping": _canonical(value.damping, down),
            "friction": _canonical(value.friction, down),
            "gravity": _canonical(value.gravity.linear, down),
        }
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            "class": _qualname(type(value)),
            **{f.name: _canonical(getattr(value, f.name), down) for f in fields(value)},
        }
    if isinstance(value, types.FunctionType):
        cells = []
        for cell in value.__closure__ or ():
            try:
                cells.append(cell.cell_contents)
            except ValueError:  # a cell not filled yet
                cells.append(None)
        names = value.__code__.co_names
        read = {n: value.__globals__[n] for n in names if n in value.__globals__}
        return {
            "function": _qualname(value),
            "code": _code_digest(value.__code__),
            "closure": _canonical(cells, down),
            "defaults": _canonical(value.__defaults__, down),
            "kwdefaults": _canonical(value.__kwdefaults__, down),
            # the plain values it reads from its module (a constant changed between two calls)
            "globals": _canonical({k: v for k, v in read.items() if isinstance(v, _PLAIN)}, down),
        }
    if isinstance(value, functools.partial):
        return {
            "partial": _canonical(value.func, down),
            "args": _canonical(value.args, down),
            "keywords": _canonical(value.keywords, down),
        }
    if isinstance(value, types.MethodType):
        return {
            "method": _canonical(value.__func__, down),
            "self": _canonical(value.__self__, down),
        }
    if isinstance(value, type):
        return {"type": _qualname(value)}
    if isinstance(value, types.ModuleType):
        return {"module": value.__name__}
    if isinstance(value, types.BuiltinFunctionType):
        return {
            "builtin": _qualname(value),
            "self": _canonical(
                value.__self__ if not isinstance(value.__self__, types.ModuleType) else None, down
            ),
        }
    state = dict(vars(value)) if hasattr(value, "__dict__") else {}
    state.update(_slots(value))
    if state:
        return {"class": _qualname(type(value)), "state": _canonical(state, down)}
    return _pickled_digest(value)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [_jsonable(v) for v in value]
    return value


# --- TOML specs ------------------------------------------------------------------------------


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
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise StudySpecError("file", f"cannot read: {exc.strerror or exc}", source=path) from None
    except tomllib.TOMLDecodeError as exc:
        raise StudySpecError("file", f"not TOML: {exc}", source=path) from None
    for key, value in data.items():
        if key not in _TOML_KEYS:
            raise StudySpecError(
                key, f"unknown key; the keys of a study: {', '.join(_TOML_KEYS)}", source=path
            )
        expected = _TOML_KEYS[key]
        if isinstance(value, bool) or not isinstance(value, expected):
            raise StudySpecError(key, f"wrong type: {type(value).__name__}", source=path)
    if "scenario" in data and "robot" in data:
        raise StudySpecError(
            "robot", "give a scenario or a robot (its default tracking task), not both", source=path
        )
    if "laws" not in data or not ("scenario" in data or "robot" in data):
        missing = "laws" if "laws" not in data else "scenario"
        raise StudySpecError(
            missing, "missing: a study needs a scenario (or a robot) and laws", source=path
        )
    if "robot" in data:
        data["scenario"] = _robot_task(data.pop("robot"), path)
    # A bare dotted key (payload.mass = [...] unquoted) is a nested table in TOML: the same
    # name as the quoted "payload.mass".
    for key in ("grid", "perturb"):
        if key in data:
            data[key] = _flatten(data[key], key, path)
    # TOML has no null: "none" is the estimator None (as `tsmc run --estimator none`), in a
    # grid's list and in a choice's list alike.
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
