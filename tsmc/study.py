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
one stopped.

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
import hashlib
import itertools
import json
import math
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

from .exceptions import (
    MissingExtraError,
    StudyDirectoryError,
    StudyError,
    StudySpecError,
    TsmcError,
    UnknownLawError,
)
from .laws import REGISTRY, Law
from .metrics import worst
from .plant import moving_bodies
from .robot import Robot, load_robot
from .simulation import Payload, Scenario, SimulationResult, controller_option_names, simulate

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
_CHUNK_RUNS = 32  # at most this many runs per task sent to a worker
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
        result[name] = tuple(v.item() if isinstance(v, np.generic) else v for v in values)
    return result


def _perturb(perturb: Mapping[str, Any] | None, laws, grid) -> dict[str, _Distribution]:
    result = {}
    for name, spec in (perturb or {}).items():
        where = f"perturb.{name}"
        if name in grid:
            raise StudySpecError(where, f"{name!r} is in the grid too: vary it one way")
        _kind_of(name, laws, where)
        result[name] = _distribution(name, spec)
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


def _cell(value: Any) -> Any:
    """A table cell: numbers and text as they are, lists and mappings as JSON text."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping | list | tuple | np.ndarray):
        return json.dumps(_jsonable(value))
    return value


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
                columns = {name: _cell(value) for name, value in point.items()}
                for name, value in sample_draws[i].items():
                    if name == "link_mass_scale":
                        columns.update({f"{name}.{b}": v for b, v in value.items()})
                    else:
                        columns[name] = _cell(value)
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

# The study a forked worker runs, inherited from the parent (scenarios hold closures): set
# just before the pool starts, cleared after.
_FORKED: dict[str, Any] = {}
# Scenarios a dask worker has received, by reference: built or unpickled once per process.
_RECEIVED: dict[tuple[str, str], Scenario] = {}


def _forked_chunk(runs: list[_Run]) -> list[tuple[dict[str, Any], SimulationResult | None]]:
    return [_execute(run, _FORKED["scenario"]) for run in runs]


def _dask_chunk(reference: tuple[str, Any], runs: list[_Run]):
    """A chunk of runs on a dask worker; the scenario by name or as cloudpickled bytes."""
    kind, value = reference
    key = (kind, value if kind == "name" else hashlib.sha256(value).hexdigest())
    sc = _RECEIVED.get(key)
    if sc is None:
        if kind == "name":
            from .scenarios import scenario

            sc = scenario(value)
        else:
            import cloudpickle

            sc = cloudpickle.loads(value)
        _RECEIVED.clear()  # one study's scenario at a time
        _RECEIVED[key] = sc
    return [_execute(run, sc) for run in runs]


def _chunks(runs: list[_Run], workers: int) -> list[list[_Run]]:
    """Tasks of several runs (per-task overhead), enough of them to balance the workers."""
    if not runs:
        return []
    count = max(min(len(runs), 4 * workers), math.ceil(len(runs) / _CHUNK_RUNS))
    return [runs[k::count] for k in range(count)]  # strided: each law in every task


def _serial(runs, sc):
    for run in runs:
        yield [_execute(run, sc)]


def _processes(runs, sc, workers: int):
    from .pool import can_fork, in_parallel

    if workers < 2 or len(runs) < 2 or not can_fork():
        yield from _serial(runs, sc)
        return
    _warm_up(sc, runs)
    _FORKED["scenario"] = sc
    try:
        with contextlib.closing(in_parallel(_forked_chunk, _chunks(runs, workers), workers)) as it:
            for _, rows in it:
                yield rows
    except Exception as exc:
        if isinstance(exc, TsmcError):
            raise
        raise StudyError(
            f"a worker process failed ({type(exc).__name__}: {exc}); the runs finished so far "
            "are kept (with out=, the same call resumes)"
        ) from exc
    finally:
        _FORKED.clear()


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


def _dask(runs, sc, name: str | None, executor, workers: int | None):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor='dask')") from None
    reference = ("name", name) if name is not None else ("pickle", _pickled(sc))
    cluster = client = None
    ours = not isinstance(executor, Client)
    try:
        if isinstance(executor, Client):
            client = executor
        elif executor == "dask":
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            client = Client(executor)
        count = workers or max(1, len(client.scheduler_info().get("workers", {})))
        shared = (
            client.scatter(reference, broadcast=True) if reference[0] == "pickle" else reference
        )
        futures = [
            client.submit(_dask_chunk, shared, chunk, pure=False) for chunk in _chunks(runs, count)
        ]
        try:
            for future in as_completed(futures):
                try:
                    rows = future.result()
                except Exception as exc:
                    raise StudyError(
                        f"a dask task failed ({type(exc).__name__}: {exc}); the runs finished "
                        "so far are kept (with out=, the same call resumes)"
                    ) from exc
                yield rows
                future.release()
        finally:
            client.cancel([f for f in futures if not f.done()])
    finally:
        if ours and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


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
        self._rows: list[dict[str, Any]] = []
        self._last = time.monotonic()
        self._check(spec)
        self.parts.mkdir(parents=True, exist_ok=True)
        numbers = [_part_number(p) for p in self.parts.glob("part-*.parquet")]
        self._next = max(numbers, default=-1) + 1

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
        if path.is_dir() and any(path.iterdir()):
            raise StudyDirectoryError(
                path, "is not empty and holds no study (no spec.json): choose another out="
            )
        path.mkdir(parents=True, exist_ok=True)
        _atomic_write(spec_file, (json.dumps(spec, indent=2) + "\n").encode())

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
        """Save a kept run's time series as ``series/<run key>.npz``."""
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
    law, point, sample = key
    return f"{re.sub(r'[^A-Za-z0-9_.+-]', '_', law)}-p{point}-s{sample}"


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _atomic_write(path: Path, data: bytes) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_bytes(data)
    os.replace(temporary, path)


def _atomic_parquet(frame: pd.DataFrame, path: Path) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    frame.to_parquet(temporary, engine="pyarrow", index=False)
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
    for name in (*measures, "wall_time"):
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

    if metric not in runs.columns:
        choices = [c for c in runs.columns if _metric(c)]
        raise StudySpecError("metric", f"no column {metric!r}; the metrics: {', '.join(choices)}")
    for name in by:
        if name not in runs.columns:
            raise StudySpecError("by", f"no column {name!r}; the columns: {', '.join(runs)}")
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
            law does not have, comma-separated), ``status`` (``ok``, ``diverged``, ``error``),
            ``message``, ``verdict``, ``tracking``, ``within_limits``, the measures of
            :data:`METRICS` as the worst joint's value and one column ``metric.joint`` per
            joint, ``wall_time`` [s] and ``warnings`` (those the run raised, ``; ``-joined).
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
            ``failures`` (runs not ``ok``), ``failure_rate``, ``median``, ``p5``, ``p95`` (over
            the ``ok`` runs with a finite value; NaN if none), ``not_applied`` (grid or drawn
            gains the group's law does not have).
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
        from .plots import study_figures

        return study_figures(self.runs, directory)

    def plot(self, kind: str = "scatter", **kwargs: Any):
        """A figure of the runs: ``kind`` is ``scatter``, ``boxplot`` or ``heatmap``.

        The figures are :func:`tsmc.plots.study_scatter`, ``study_boxplot`` and
        ``study_heatmap``, given :attr:`runs` and ``kwargs``.
        """
        from . import plots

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
        raise MissingExtraError("sweep", "tsmc.sweep and tsmc.Study") from None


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
        executor: ``"serial"`` (here), ``"processes"`` (forked local processes), ``"dask"``
            (a local ``dask.distributed.LocalCluster``, closed afterwards), a scheduler's
            address (``"tcp://host:8786"``) or a ``dask.distributed.Client`` (left open).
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
            distribution, ``samples < 1``, a scenario dask cannot receive, or a spec that
            differs from the study already in ``out``.
        StudyDirectoryError: ``out`` holds something that is not a study.
        StudyError: a worker process or a dask task died (finished runs are kept).
        MissingExtraError: pandas, pyarrow or dask is not installed (``pin-tsmc[sweep]``).
    """
    _require(parquet=out is not None)
    name = scenario if isinstance(scenario, str) else None
    if name is not None:
        from .scenarios import scenario as registered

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

    spec = _spec(sc, name, laws, grid_, perturb_, samples, seed, duration, keep)
    runs = _plan(sc, laws, grid_, perturb_, samples, seed, duration, keep is not None)
    directory = None if out is None else _Directory(Path(out), spec)
    rows: list[dict[str, Any]] = []  # (with out=, the directory holds them)
    total, failures = len(runs), 0
    done = None if directory is None else directory.done()
    if done is not None:  # resumed: the runs already there are not made again
        finished = set(zip(done["law"], done["point"], done["sample"], strict=True))
        runs = [run for run in runs if run.key not in finished]
        failures = int((done["status"] != "ok").sum())
    count = total - len(runs)
    if progress is not None:
        progress(count, total, failures)

    if executor == "serial":
        chunks = _serial(runs, sc)
    elif executor == "processes":
        chunks = _processes(runs, sc, workers or os.cpu_count() or 1)
    else:
        chunks = _dask(runs, sc, name, executor, workers)
    try:
        with contextlib.closing(chunks):
            for chunk in chunks:
                for row, result in chunk:
                    if directory is not None and result is not None:
                        directory.series((row["law"], row["point"], row["sample"]), result)
                    failures += row["status"] != "ok"
                chunk_rows = [row for row, _ in chunk]
                if directory is not None:
                    directory.add(chunk_rows)
                else:
                    rows.extend(chunk_rows)
                count += len(chunk)
                if progress is not None:
                    progress(count, total, failures)
    finally:
        if directory is not None:
            directory.flush()  # whatever happened: nothing finished is lost
    import pandas as pd

    law_names = [_law_name(law) for law in laws]
    if directory is None:
        table = _normalize(pd.DataFrame(rows), law_names) if rows else pd.DataFrame()
        return Study(table, spec, None)
    study = Study.load(directory.path)
    directory.finish(study.runs, study.summary())
    return Study.load(directory.path)


def _check_executor(executor: Any) -> Any:
    if isinstance(executor, str):
        if executor in EXECUTORS or "://" in executor:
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


def _spec(sc, name, laws, grid, perturb, samples, seed, duration, keep) -> dict[str, Any]:
    from . import __version__

    spec = {
        "study": _SPEC_VERSION,
        "scenario": {
            "name": sc.name,
            "registered": name is not None,
            "fingerprint": fingerprint(sc),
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


def fingerprint(sc: Scenario) -> str:
    """A digest of everything a scenario holds, stable from one process to the next.

    Arrays by value, robots by their inertias and friction, functions by their code and
    closure, objects by their attributes: a changed scenario gets another fingerprint.
    """
    text = json.dumps(_canonical(sc), sort_keys=True, default=str)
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


def _canonical(value: Any, depth: int = 0) -> Any:
    import pinocchio as pin

    if depth > 8:
        return _qualname(type(value))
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
        cells = [c.cell_contents for c in value.__closure__ or ()]
        return {
            "function": _qualname(value),
            "code": _code_digest(value.__code__),
            "closure": _canonical(cells, down),
            "defaults": _canonical(value.__defaults__, down),
        }
    if hasattr(value, "__dict__"):
        return {"class": _qualname(type(value)), "state": _canonical(vars(value), down)}
    return _qualname(type(value))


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
    from .scenarios import robot_tracking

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
    # TOML has no null: "none" is the estimator None (as `tsmc run --estimator none`).
    for table in (data.get("grid") or {}, data.get("perturb") or {}):
        if isinstance(table.get("estimator"), list):
            table["estimator"] = [None if v == "none" else v for v in table["estimator"]]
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
