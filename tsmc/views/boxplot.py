"""A metric's spread per law across a study's perturbations, as box plots."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..exceptions import InvalidInputError
from .runs_table import (
    _format_level,
    _is,
    _levels,
    _numeric,
    _ok,
    _require_column,
    _runs_frame,
    _study_label,
    _study_laws,
    _study_title,
    _wants_log,
    _what,
)
from .style import _FAILED_COLOUR, _save, _study_styles

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def _draw_box(
    ax: Axes,
    data: np.ndarray,
    position: float,
    width: float,
    whiskers: tuple[float, float],
    color: object,
    key: str,
) -> None:
    """One box of ``data`` at ``position``, filled with the law's colour.

    Its box and median carry the gids ``box:<key>`` and ``median:<key>``.
    """
    parts = ax.boxplot(
        [data],
        positions=[position],
        widths=0.8 * width,
        whis=whiskers,
        patch_artist=True,
        manage_ticks=False,
        medianprops={"color": "black", "linewidth": 1.4},
        flierprops={"marker": ".", "markersize": 3, "markeredgecolor": color},
    )
    for box in parts["boxes"]:
        box.set_facecolor(color)
        box.set_alpha(0.6)
        box.set_gid(f"box:{key}")
    parts["medians"][0].set_gid(f"median:{key}")


def _note_failures(ax: Axes, position: float, failed: int, total: int, key: str) -> None:
    """``failed/total failed`` above the box at ``position`` (red if any failed)."""
    ax.annotate(
        f"{failed}/{total}\nfailed",
        (position, 1.0),
        xycoords=("data", "axes fraction"),
        xytext=(0, 3),
        textcoords="offset points",
        ha="center",
        va="bottom",
        fontsize="x-small",
        color=_FAILED_COLOUR if failed else "grey",
        gid=f"failures:{key}",
    )


def _law_ticks(ax: Axes, laws: Sequence[str], styles: Mapping[str, tuple[object, str]]) -> None:
    """The x axis of one box per law: each tick the law's name, in its colour."""
    ax.set_xticks(
        range(len(laws)),
        laws,
        rotation=30 if len(laws) > 4 else 0,
        ha="right" if len(laws) > 4 else "center",
    )
    for tick, law in zip(ax.get_xticklabels(), laws, strict=True):
        tick.set_color(styles[law][0])
    ax.set_xlabel("law")
    ax.set_xlim(-0.6, len(laws) - 0.4)


def _group_ticks(
    fig: Figure,
    ax: Axes,
    label: str,
    groups: Sequence[object],
    laws: Sequence[str],
    styles: Mapping[str, tuple[object, str]],
) -> None:
    """The x axis of one group of boxes per value of a grid axis, and a legend of the laws."""
    ax.set_xticks(range(len(groups)), [_format_level(v) for v in groups])
    ax.set_xlabel(label)
    ax.set_xlim(-0.5, len(groups) - 0.5)
    for g in range(1, len(groups)):
        ax.axvline(g - 0.5, color="0.85", linewidth=0.8, zorder=0)
    fig.legend(
        [Patch(facecolor=styles[law][0], alpha=0.6) for law in laws],
        laws,
        loc="outside lower center",
        ncols=min(len(laws), 5),
        fontsize="x-small",
    )


def study_boxplot(
    runs: Any,
    metric: str = "max_error",
    *,
    by: str | None = None,
    path: str | Path | None = None,
    whiskers: tuple[float, float] = (5.0, 95.0),
) -> Figure:
    """A metric's spread per law across a study's perturbations, as box plots.

    One box per law over its runs that ended normally (quartiles, the median as a black line,
    whiskers to the last runs within the 5th and 95th percentiles, the runs beyond them as
    points); above each
    box, how many of its runs failed (``status`` not ``"ok"``). With ``by``, one group of
    side-by-side boxes (one per law) per value of that grid axis. Log scale for a metric
    that spans decades.

    Args:
        runs: The study's table, one row per run (``Study.runs``, a pandas DataFrame, or a
            study itself).
        metric: The column to show.
        by: A grid axis (a column) whose values group the boxes (None: one box per law).
        path: Where to write the figure as a PNG (None: nowhere).
        whiskers: The percentiles the whiskers reach [%].

    Returns:
        The figure.

    Raises:
        InvalidInputError: ``runs`` is empty or not a table, ``metric`` not a numeric column,
            ``by`` not a column, ``whiskers`` not two percentiles in order.
        MissingExtraError: pandas is not installed.
    """
    frame = _runs_frame(runs)
    values = _numeric(frame, metric, "metric")
    if by is not None:
        _require_column(frame, by, "by")
    low, high = (float(w) for w in whiskers)
    if not 0.0 <= low < high <= 100.0:
        raise InvalidInputError("whiskers", f"{whiskers!r}: two percentiles, 0 ≤ low < high ≤ 100")
    ok = _ok(frame)
    law_of = frame["law"].astype(str).to_numpy()
    laws = _study_laws(frame)
    styles = _study_styles(laws)
    groups = [None] if by is None else _levels(frame[by])
    finite = np.isfinite(values)
    log = _wants_log(metric, values[ok & finite])
    drawable = finite & (values > 0) if log else finite

    n_boxes = len(laws) * len(groups)
    width = 0.8 / len(laws) if by is not None else 0.6
    fig = Figure(figsize=(min(max(6.5, 0.6 * n_boxes + 2.5), 16.0), 5.5), layout="constrained")
    ax = fig.subplots()
    ax.set_yscale("log" if log else "linear")
    for g, level in enumerate(groups):
        in_group = np.ones(len(frame), bool) if by is None else _is(frame[by], level)
        for k, law in enumerate(laws):
            rows = in_group & (law_of == law)
            total = int(rows.sum())
            if total == 0:
                continue
            position = k if by is None else g + (k - (len(laws) - 1) / 2) * width
            data = values[rows & ok & drawable]
            key = law if by is None else f"{law}:{_format_level(level)}"
            if data.size:
                _draw_box(ax, data, position, width, (low, high), styles[law][0], key)
            _note_failures(ax, position, int((rows & ~ok).sum()), total, key)
    if by is None:
        _law_ticks(ax, laws, styles)
    else:
        _group_ticks(fig, ax, _study_label(frame, by), groups, laws, styles)
    ax.set_ylabel(_study_label(frame, metric))
    ax.grid(True, axis="y", which="both", alpha=0.3)
    spread = "across the perturbations" + ("" if by is None else f", by {by}")
    fig.suptitle(
        _study_title(frame, f"{_what(metric, short=True)} per law {spread}"), fontsize="medium"
    )
    ax.set_title(
        f"runs that ended normally: box = quartiles, line = median, whiskers to the last\n"
        f"run within {low:g}–{high:g} %, points beyond; above each box: failed / all its runs",
        fontsize="small",
        loc="left",
        pad=26,
    )
    _save(fig, path)
    return fig
