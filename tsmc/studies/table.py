"""A study's table: the measures of a run's row (:data:`METRICS`), its columns' order and types.

Every row is made of a run's result the same way, and every table (in memory, a part file, the
consolidated ``runs.parquet``) has the same canonical columns and dtypes, however it was made.
The units of the measures (:func:`metric_units`, as ``tsmc run``'s ``metrics.json`` gives them)
and of each measure column (:func:`column_units`, a joint's column in its joint's unit).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..simulation.metrics import CHATTERING_HF, HF_CUTOFF, worst

if TYPE_CHECKING:
    import pandas as pd

    from ..simulation.loop import SimulationResult

__all__ = ["METRICS", "column_units", "metric_units"]

# Per output coordinate, per actuated input, and per run: the measures of a row, named as in
# SimulationResult.summary() and metrics.json; the first two as the worst joint's value plus
# one column per joint, f"{metric}.{joint}".
_PER_OUTPUT = ("max_error", "rms_error", "reaching_time", "final_Dhat", "guard_events")
_PER_INPUT = (
    "hf_fraction",
    "tv_per_s",
    "effort",
    "max_abs_u",
    "peak_abs_u",
    "limit_ratio",
    "rate_ratio",
)
METRICS = (*_PER_OUTPUT[:2], "settle_time", *_PER_INPUT, *_PER_OUTPUT[2:], "singular_steps")
"""The measures of a run in :attr:`Study.runs` (worst joint; ``metric.joint`` per joint)."""

_KEY = ("law", "point", "sample")  # a run's identity: resumed runs are matched by it
_FIRST = ("law", "point", "sample")
_STATUS = ("seed", "not_applied", "status", "message", "verdict", "tracking", "within_limits")
_LAST = ("wall_time", "warnings")


def _measures(result: SimulationResult) -> dict[str, Any]:
    """A run's measures: each of :data:`METRICS` (worst joint) and one column per joint."""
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
        "rate_ratio": result.rate_ratio(),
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


def metric_units(result: SimulationResult) -> dict[str, str]:
    """The unit of each measure of a run, as ``metrics.json``'s ``"units"`` gives them.

    A robot whose joints differ (revolute and prismatic, or inputs of different units) has
    ``"per joint"`` for the measures of those joints: :func:`column_units` gives each joint's.
    """
    _, outputs, _, inputs, input_unit = _joints(result)
    return _units(_one(outputs, "rad"), _one(inputs, input_unit))


def column_units(result: SimulationResult) -> dict[str, str]:
    """The unit of each measure column of a run's row (:func:`_measures`).

    Each of :data:`METRICS` as :func:`metric_units` gives it (``"per joint"`` for the worst
    joint's value where the joints' units differ), and each ``metric.joint`` column in that
    joint's unit (an output's for the errors, an input's for the commands). The unit alone,
    without what ``metrics.json`` says of it in parentheses (``"1"``, not ``"1 (fraction of
    the energy of u above 50 Hz, per input)"``): a figure's axis shows it in brackets.
    """
    return _column_units(_joints(result))


_JOINTS = "_joints"
"""The key of a made run's row that is not a column: its :func:`_joints`, which the study
takes out of the row (the units of the table's columns, :func:`_column_units`)."""

Joints = tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...], str]
"""A run's outputs and their units, its inputs and their units, and its input unit."""


def _joints(result: SimulationResult) -> Joints:
    """What the units of a run's measure columns are made of (:data:`Joints`)."""
    outputs = tuple(result.output_units) or ("rad",) * len(result.output_names)
    inputs = tuple(result.input_units) or (result.input_unit,) * len(result.input_names)
    return tuple(result.output_names), outputs, tuple(result.input_names), inputs, result.input_unit


def _column_units(joints: Joints) -> dict[str, str]:
    """The units of :func:`column_units`, of a run's :func:`_joints`."""
    output_names, outputs, input_names, inputs, input_unit = joints
    e, u = _one(outputs, "rad"), _one(inputs, input_unit)
    units = _units(e, u)
    columns = {name: units[name] for name in METRICS}
    columns["hf_fraction"] = units["hf_fraction_worst"]  # (the worst input's, as the others)
    for joint, unit in zip(output_names, outputs, strict=True):
        own = _units(unit, u)
        columns.update({f"{name}.{joint}": own[name] for name in _PER_OUTPUT})
    for joint, unit in zip(input_names, inputs, strict=True):
        own = _units(e, unit)
        columns.update({f"{name}.{joint}": own[name] for name in _PER_INPUT})
    return {column: unit.partition(" (")[0] for column, unit in columns.items()}


def _one(units: Sequence[str], default: str) -> str:
    """The joints' one unit, ``"per joint"`` if they differ, ``default`` if there is none."""
    return units[0] if len(set(units)) == 1 else ("per joint" if units else default)


def _units(e: str, u: str) -> dict[str, str]:
    """The measures' units given the error's unit ``e`` and the input's ``u`` ("per joint")."""
    return {
        "rms_error": e,
        "max_error": e,
        "tracking_tol": e,
        "settle_time": "s",
        "reaching_time": "s",
        "tv_per_s": u if u == "per joint" else f"{u}/s",
        "hf_fraction": f"1 (fraction of the energy of u above {HF_CUTOFF:g} Hz, per input)",
        "hf_fraction_worst": f"1 (the worst input's hf_fraction; chattering above "
        f"{CHATTERING_HF:g})",
        "effort": u if u == "per joint" else f"({u})^2 s",
        "max_abs_u": u,
        "peak_abs_u": u,
        "limit_ratio": "1 (peak |u| over the effort limit)",
        "rate_ratio": "1 (peak commanded |u_k - u_k-1|/T over the rate limit)",
        "rate_limit": u if u == "per joint" else f"{u}/s",
        "final_Dhat": e if e == "per joint" else f"{e}/s^2",
        "guard_events": "count",
        "singular_steps": "count",
    }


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
    """Whether a column is a measure: one of :data:`METRICS` or ``metric.joint``."""
    return column in METRICS or any(column.startswith(f"{m}.") for m in METRICS)
