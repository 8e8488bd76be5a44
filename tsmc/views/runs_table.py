"""A study's table of runs as the figures read it: its columns, metrics, units and grid axes.

The table is ``Study.runs``, one row per run, or any table pandas reads; pandas (extra
``sweep``) is imported on first use.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.laws import LAWS
from ..exceptions import InvalidInputError, MissingExtraError

if TYPE_CHECKING:
    from types import ModuleType

    from pandas import DataFrame, Series

# A study's own columns, besides its grid axes, its perturbed parameters and its metrics.
_RUN_COLUMNS = frozenset(
    {
        "law",
        "point",
        "sample",
        "seed",
        "not_applied",
        "status",
        "message",
        "verdict",
        "tracking",
        "within_limits",
        "wall_time",
        "warnings",
    }
)

# Metric: what it measures, its unit when the table records none, whether it is the worst
# joint's value (True) or the run's (False). Per-joint columns are ``f"{metric}.{joint}"``.
_STUDY_METRICS: dict[str, tuple[str, str, bool]] = {
    "max_error": ("max |e|", "rad", True),
    "rms_error": ("RMS e", "rad", True),
    "hf_fraction": ("HF fraction of u (energy above 50 Hz)", "-", True),
    "tv_per_s": ("total variation of u per second", "N m/s", True),
    "effort": ("control effort ∫u² dt", "N² m² s", True),
    "max_abs_u": ("max |u|", "N m", True),
    "settle_time": ("settling time", "s", False),
    "limit_ratio": ("peak |u| / effort limit", "-", True),
    "wall_time": ("wall time of the run", "s", False),
}

# Metrics that span decades across gains and perturbations: log axes where all are positive.
_LOG_METRICS = frozenset({"max_error", "rms_error", "hf_fraction", "tv_per_s", "effort"})


def _pandas() -> ModuleType:
    """The pandas module, or a :class:`MissingExtraError` naming the extra."""
    try:
        import pandas
    except ImportError:
        raise MissingExtraError("sweep", "the figures of a study") from None
    return pandas


def _as_frame(table: Any) -> DataFrame:
    """A table that is not a DataFrame, as one, with the table's ``attrs`` (if it has any).

    Raises:
        InvalidInputError: ``table`` is not a table.
    """
    pd = _pandas()
    try:
        if hasattr(table, "to_pandas"):  # pyarrow, polars
            frame = table.to_pandas()
        elif hasattr(table, "compute") and hasattr(table, "columns"):  # dask
            frame = table.compute()
        else:
            frame = pd.DataFrame(table)
        if not isinstance(frame, pd.DataFrame):
            raise TypeError(f"it gave a {type(frame).__name__}")
    except (TypeError, ValueError) as error:
        raise InvalidInputError("runs", f"not a table of runs ({error})") from None
    frame.attrs.update(getattr(table, "attrs", None) or {})
    return frame


def _runs_frame(runs: Any) -> DataFrame:
    """The table of runs as a pandas DataFrame.

    From a DataFrame, a study (its ``runs``), a table with ``to_pandas()`` (pyarrow, polars)
    or ``compute()`` (dask), or anything ``pandas.DataFrame`` takes (a dict of columns, a
    list of rows).

    Raises:
        InvalidInputError: ``runs`` is not a table, has no rows or no ``law`` column.
    """
    pd = _pandas()
    table = runs
    if not isinstance(table, pd.DataFrame) and hasattr(table, "runs"):
        table = table.runs  # a study
    frame = table if isinstance(table, pd.DataFrame) else _as_frame(table)
    if len(frame) == 0:
        raise InvalidInputError("runs", "the table has no runs (no rows)")
    if "law" not in frame.columns:
        raise InvalidInputError(
            "runs", "the table has no 'law' column; its columns: " + ", ".join(map(str, frame))
        )
    return frame


def _metric_names(frame: DataFrame) -> list[str]:
    """The worst-joint (or per-run) metric columns of the table, for error messages."""
    return [name for name in _STUDY_METRICS if name in frame.columns]


def _require_column(frame: DataFrame, name: object, argument: str) -> None:
    """Check that ``name`` is a column of the table.

    Raises:
        InvalidInputError: it is not (the message names the table's metrics).
    """
    if not isinstance(name, str) or name not in frame.columns:
        metrics = _metric_names(frame)
        known = ", ".join(metrics) if metrics else ", ".join(map(str, frame.columns))
        raise InvalidInputError(
            argument,
            f"{name!r} is not a column of the runs; its metrics: {known}"
            + (" (per joint: '<metric>.<joint>')" if metrics else ""),
        )


def _numeric(frame: DataFrame, name: object, argument: str) -> np.ndarray:
    """Column ``name`` as an array of floats (NaN where a run has no value).

    Raises:
        InvalidInputError: no such column, or a column of non-numbers.
    """
    pd = _pandas()
    _require_column(frame, name, argument)
    column = frame[name]
    values = pd.to_numeric(column, errors="coerce").astype(float).to_numpy(dtype=float, copy=True)
    if column.notna().any() and np.isnan(values).all():
        raise InvalidInputError(argument, f"column {name!r} holds no numbers")
    return values


def _is(column: Series, value: object) -> np.ndarray:
    """Where a column equals ``value``, as booleans (a missing value equals nothing)."""
    return np.asarray(column.eq(value).fillna(False), dtype=bool)


def _ok(frame: DataFrame) -> np.ndarray:
    """Which runs ended normally (``status == "ok"``; every run if there is no status)."""
    if "status" not in frame.columns:
        return np.ones(len(frame), dtype=bool)
    return _is(frame["status"], "ok")


def _unit(frame: DataFrame, column: str) -> str:
    """The unit of a column: the table's (``attrs["units"]``), else tsmc's for its metrics."""
    units = frame.attrs.get("units") or {}
    base = column.partition(".")[0]
    for key in (column, base):
        if key in units and units[key] is not None:
            return str(units[key])
    return _STUDY_METRICS[base][1] if base in _STUDY_METRICS else ""


def _what(column: str, short: bool = False) -> str:
    """What a column measures, in words: ``"max |e|, worst joint"``, ``"max |e|, joint2"``.

    ``short``: without the joint (for titles).
    """
    base, _, joint = column.partition(".")
    if base not in _STUDY_METRICS:
        return column
    what, _, worst_joint = _STUDY_METRICS[base]
    if short:
        return what
    if joint:
        return f"{what}, {joint}"
    return f"{what}, worst joint" if worst_joint else what


def _study_label(frame: DataFrame, column: str) -> str:
    """An axis label with the unit in brackets (none for a column without a known unit)."""
    unit = _unit(frame, column)
    return f"{_what(column)} [{unit}]" if unit else _what(column)


def _study_laws(frame: DataFrame) -> list[str]:
    """The laws of the table: tsmc's in :data:`tsmc.LAWS` order, then any other."""
    present = list(dict.fromkeys(frame["law"].astype(str)))
    return [law for law in LAWS if law in present] + [law for law in present if law not in LAWS]


def _wants_log(column: str, values: Iterable[float] | np.ndarray) -> bool:
    """A log axis for a metric that spans decades, or for any positive one that spans two."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0 or values.min() <= 0:
        return False
    return column.partition(".")[0] in _LOG_METRICS or values.max() >= 100 * values.min()


def _levels(series: Series) -> list:
    """The distinct values of a grid axis, sorted where they can be."""
    values = list(dict.fromkeys(series.dropna().tolist()))
    try:
        return sorted(values)
    except TypeError:
        return values


def _format_level(value: object) -> str:
    """A grid axis' value as a tick label: numbers with ``:g``, anything else as it prints."""
    return (
        f"{value:g}"
        if isinstance(value, float | int) and not isinstance(value, bool)
        else str(value)
    )


def _grid_axes(frame: DataFrame) -> list[str]:
    """The study's grid axes with two values or more.

    From ``attrs["grid"]`` if the table has it; else every column that is neither a study's
    own, nor a metric, nor a perturbed parameter listed in ``attrs["perturb"]``.
    """
    grid = frame.attrs.get("grid")
    if grid is not None:
        names = [name for name in grid if name in frame.columns]
    else:
        perturbed = set(frame.attrs.get("perturb") or ())
        names = [
            name
            for name in frame.columns
            if isinstance(name, str)
            and name not in _RUN_COLUMNS
            and name.partition(".")[0] not in _STUDY_METRICS
            and name not in perturbed
        ]
    return [name for name in names if frame[name].nunique(dropna=True) >= 2]


def _study_title(frame: DataFrame, what: str) -> str:
    """A figure's title: the study's scenario (if the table records it), then ``what``."""
    scenario = frame.attrs.get("scenario")
    return f"{scenario}: {what}" if scenario else f"study: {what}"
