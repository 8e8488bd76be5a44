"""A study's plan: every run to make, one per law, grid point and sample, in canonical order.

A run holds what to simulate (its law, gains, controller options and scenario changes) and
its row's identity and settings columns, so that any executor makes the same row of it.
Before any run starts, :func:`_check_controllers` makes each run's controller as its run will:
a gain or an option the law refuses is an error of the study, not a row of status ``error``.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import warnings
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.laws import Law, gain_names
from ..exceptions import StudySpecError, TsmcError
from ..robots.robot import load_robot
from ..simulation.loop import Payload, Scenario
from ..simulation.options import run_controller
from ..simulation.plants.rk4 import moving_bodies
from .sampling import _Distribution, draws, sample_seed
from .spec import _jsonable, _kind_of, _law_name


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
        has = set(gain_names(law))
        for p, values in enumerate(points):
            point = dict(zip(grid, values, strict=True))
            for i in range(samples):
                settings = {**point, **sample_draws[i]}
                gains, options, changes, not_applied = _applied(settings, kinds, has, sc)
                changes["seed"] = sample_seed(seed, i)
                if duration is not None:
                    changes["duration"] = float(duration)
                columns = _columns(point, sample_draws[i], as_json)
                columns["seed"] = changes["seed"]
                columns["not_applied"] = ",".join(not_applied)
                runs.append(_Run(li, p, i, law, gains, options, changes, columns, keep))
    return runs


# The scenario fields a run's controller is made of (run_controller; its period from the rate),
# besides its law's gains and its options; the other fields (masses, noise, ...) are the plant's.
_CONTROLLER_FIELDS = (
    "robot",
    "known",
    "actuated",
    "outputs",
    "controller_options",
    "gains",
    "control_rate",
)


def _check_controllers(
    runs: Sequence[_Run], sc: Scenario, grid: Collection[str], perturbed: Collection[str]
) -> None:
    """Make every run's controller, as its run will, before any run starts; refuse what fails.

    The gains and controller options of each law at each grid point (each sample's, if drawn)
    go through the checks the controller makes when it is built (each piece of the law checks
    its gains), once per distinct controller. A run whose controller would refuse them is an
    error of the study here, rather than one row of status ``error`` among the others.

    Args:
        runs: the study's runs (:func:`_plan`).
        sc: the study's scenario.
        grid: the grid's names.
        perturbed: the names drawn at random.

    Raises:
        StudySpecError: naming the law, the grid point (its values; the sample and its draws if
            a drawn name is at fault) and the gain or option with what it expects;
            ``field`` is the setting at fault (``grid.eta``, ``perturb.psi``), else ``grid``,
            ``perturb`` or ``scenario``. The controller's error is its ``__cause__``.
    """
    seen: set[str] = set()
    refused: list[tuple[_Run, TsmcError]] = []
    for run in runs:
        key = _controller_key(run)
        if key in seen:
            continue
        seen.add(key)
        try:
            this = _scenario_of(run, sc)
            rate = float(this.control_rate)
            if not (math.isfinite(rate) and rate > 0):
                continue  # (its run says so: simulate checks the rate)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # (each run's warnings are in its row)
                run_controller(this, run.law, None, 1.0 / rate, {**run.options, **run.gains})
        except TsmcError as exc:
            refused.append((run, exc))
        except (TypeError, ValueError):
            continue  # (a rate that is not a number: its run says so, simulate checks it)
    if refused:
        run, exc = refused[0]
        raise _refusal(run, exc, refused[1:], grid, perturbed) from exc


def _controller_key(run: _Run) -> str:
    """What a run's controller is made of: its law, gains, options and controller fields."""
    fields_ = {k: v for k, v in run.changes.items() if k in _CONTROLLER_FIELDS}
    made_of = [run.law_index, run.gains, run.options, fields_]
    return json.dumps(_jsonable(made_of), sort_keys=True, default=repr)


def _refusal(
    run: _Run,
    exc: TsmcError,
    others: Sequence[tuple[_Run, TsmcError]],
    grid: Collection[str],
    perturbed: Collection[str],
) -> StudySpecError:
    """The error of a study whose run ``run`` has a controller that refused its settings."""
    name = getattr(exc, "gain", None) or getattr(exc, "argument", None)
    if name in grid:
        field = f"grid.{name}"
    elif name in perturbed:
        field = f"perturb.{name}"
    else:
        field = "grid" if grid else ("perturb" if perturbed else "scenario")
    values = ", ".join(f"{k} = {_shown(run.columns[k])}" for k in grid)
    where = f"law {_law_name(run.law)!r} at grid point {run.point}"
    where += f" ({values})" if values else ""
    if name in perturbed:
        drawn = [k for k in run.columns if k == name or k.startswith(f"{name}.")]
        where += (
            f", sample {run.sample} ("
            + ", ".join(f"{k} = {_shown(run.columns[k])} drawn" for k in drawn)
            + ")"
        )
    message = f"{where}: {exc}"
    if others:
        named = [f"{_law_name(r.law)!r} at point {r.point}" for r, _ in others[:3]]
        if perturbed:
            named = [f"{n} sample {r.sample}" for n, (r, _) in zip(named, others, strict=False)]
        more = ", ..." if len(others) > 3 else ""
        message += f" (and {len(others)} other run(s) refused so: {'; '.join(named)}{more})"
    return StudySpecError(field, f"{message}; nothing was run")


def _shown(value: Any) -> str:
    """A setting's value in a message: numbers with ``:g``, the rest as given."""
    return f"{value:g}" if isinstance(value, float) else str(value)


def _applied(
    settings: Mapping[str, Any], kinds: Mapping[str, str], has: set[str], sc: Scenario
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], list[str]]:
    """A run's settings as its gains, controller options, scenario changes, and gains it lacks.

    Args:
        settings: the grid point's values and the sample's draws, by name.
        kinds: how each name is applied (:func:`~tsmc.studies.spec._kind_of`).
        has: the gains of the run's law.
        sc: the study's scenario (its payload, which ``payload.*`` settings change).
    """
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
    return gains, options, changes, not_applied


def _columns(
    point: Mapping[str, Any], drawn: Mapping[str, Any], as_json: set[str]
) -> dict[str, Any]:
    """A run's settings columns: its grid values, then its draws (one column per body)."""
    columns = {name: _cell(value, name in as_json) for name, value in point.items()}
    for name, value in drawn.items():
        if name == "link_mass_scale":
            encode = name in as_json
            columns.update({f"{name}.{b}": _cell(v, encode) for b, v in value.items()})
        else:
            columns[name] = _cell(value, name in as_json)
    return columns


def _field_value(name: str, value: Any) -> Any:
    """A setting as the scenario field takes it (arrays, tuples, frozensets)."""
    if name in ("q0", "dq0", "stiffness", "input_gain") and value is not None:
        return np.asarray(value, dtype=float)
    if name == "encoder_resolution" and isinstance(value, list):
        return tuple(value)
    if name == "known" and value is not None:
        return frozenset(value)
    return value


def _scenario_of(run: _Run, sc: Scenario) -> Scenario:
    """The scenario of one run: the study's with the run's changes."""
    sc = sc.with_options(**run.changes)
    if sc.window_start >= sc.duration:
        # A short run: measure over its second half rather than report empty windows (as the
        # tsmc run command does).
        sc = sc.with_options(window_start=sc.duration / 2)
    return sc


def _cell(value: Any, as_json: bool = False) -> Any:
    """A table cell: numbers and text as they are, lists and mappings (or all) as JSON text."""
    if isinstance(value, np.generic):
        value = value.item()
    if as_json or isinstance(value, Mapping | list | tuple | np.ndarray):
        return json.dumps(_jsonable(value))
    return value


def _value_type(value: Any) -> str | None:
    """``"bool"``, ``"number"``, ``"text"`` or ``"other"`` (None for None)."""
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
