"""A study's result: its runs as one table (:class:`Study`), their statistics and figures."""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import MissingExtraError, StudyDirectoryError, StudySpecError
from .spec import _SPEC_VERSION
from .store import _read_rows
from .table import _KEY, METRICS, _metric, _normalize

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Study"]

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


# A number standing alone in a message (not inside a name: joint2 stays), for grouping runs
# whose messages differ in their numbers only ("diverged at t = 0.12 s", "... 0.31 s").
_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")
# The statuses of runs not ok, those tsmc could not make first.
_NOT_OK = ("crashed", "error", "diverged")


def _require(parquet: bool = False) -> None:
    """Raise if the sweep extra is not installed (pyarrow too, given ``parquet``)."""
    try:
        import pandas  # noqa: F401

        if parquet:
            import pyarrow  # noqa: F401
    except ImportError:
        raise MissingExtraError("sweep", "a study (tsmc.sweep, tsmc.Study, tsmc sweep)") from None


def _summary(
    runs: pd.DataFrame, metric: str, by: Sequence[str], laws: Sequence[str]
) -> pd.DataFrame:
    """The statistics of :meth:`Study.summary`: one row per group of ``by``, laws in order."""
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
        # The measures' units come with the table (sweep sets them, runs.parquet keeps them).
        measures = {c: u for c, u in self.runs.attrs.get("units", {}).items() if _metric(c)}
        self.runs.attrs.update(
            grid=self.grid_names,
            perturb=perturbed,
            units=measures
            | {c: _SETTING_UNITS.get(c.partition(".")[0]) for c in perturbed}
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

    def summary(
        self, metric: str = "max_error", by: str | Sequence[str] | None = None
    ) -> pd.DataFrame:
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

    def failures(self, examples: int = 3) -> pd.DataFrame:
        """The runs not ok, grouped by status and message: what went wrong, and how often.

        Runs whose messages differ in their numbers only (the time a run diverged at, a
        velocity) are one group.

        Args:
            examples: how many runs each group names.

        Returns:
            A DataFrame, one row per group: ``status`` (``crashed`` and ``error`` first: runs
            tsmc could not make, then ``diverged``: runs made, whose law diverged), ``message``
            (the first run's), ``runs`` (how many), ``laws`` (theirs, in the study's order,
            comma-joined), ``examples`` (``(law, point, sample)`` of the first run at each of
            its first grid points); most runs first within a status. No row if every run is
            ok.
        """
        import pandas as pd

        columns = ["status", "message", "runs", "laws", "examples"]
        runs = self.runs
        if not len(runs):
            return pd.DataFrame(columns=columns)
        bad = runs[runs["status"] != "ok"]
        rank = {law: i for i, law in enumerate(self.laws)}
        groups = []
        keys = bad["message"].map(lambda text: _NUMBER.sub("#", str(text)))
        for (status, _), group in bad.groupby([bad["status"], keys], sort=False):
            laws = sorted(set(group["law"]), key=lambda law: rank.get(law, len(rank)))
            first = group.drop_duplicates(["law", "point"]).head(examples)  # points apart
            groups.append(
                {
                    "status": status,
                    "message": str(group["message"].iloc[0]),
                    "runs": len(group),
                    "laws": ",".join(laws),
                    "examples": list(
                        zip(first["law"], first["point"], first["sample"], strict=True)
                    ),
                }
            )
        order = {status: i for i, status in enumerate(_NOT_OK)}
        groups.sort(key=lambda g: (order.get(g["status"], -1), -g["runs"]))
        return pd.DataFrame(groups, columns=columns)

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

    def plot(self, kind: str = "scatter", **kwargs: Any) -> Any:
        """A figure of the runs: ``kind`` is ``scatter``, ``boxplot`` or ``heatmap``.

        The figures are :func:`tsmc.plots.study_scatter`, ``study_boxplot`` and
        ``study_heatmap``, given :attr:`runs` and ``kwargs``.
        """
        from ..views import plots

        draw = getattr(plots, f"study_{kind}", None)
        if draw is None:
            raise StudySpecError("kind", f"no study figure {kind!r} (scatter, boxplot, heatmap)")
        return draw(self.runs, **kwargs)
