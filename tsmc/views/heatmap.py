"""A metric over two grid axes of a study: one heatmap panel per law, values written in."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..exceptions import InvalidInputError
from .runs_table import (
    _format_level,
    _grid_axes,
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
    from matplotlib.collections import QuadMesh
    from matplotlib.colors import Colormap, Normalize
    from pandas import DataFrame

_STATISTICS = ("median", "mean", "min", "max")

_Cells = dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
"""Per law, the statistic in each (y, x) cell of a heatmap, its runs and its failed runs."""


def _heatmap_cells(
    frame: DataFrame,
    values: np.ndarray,
    x: str,
    y: str,
    statistic: str,
    laws: Sequence[str],
) -> tuple[list, list, _Cells]:
    """Per law, the statistic of the metric in each (y, x) cell, its runs and its failed runs.

    The statistic is over the cell's runs that ended normally; the three arrays have the
    shape (len(y levels), len(x levels)).
    """
    ok = _ok(frame)
    finite = np.isfinite(values)
    xs, ys = _levels(frame[x]), _levels(frame[y])
    law_of = frame["law"].astype(str).to_numpy()
    reduce = {"median": np.median, "mean": np.mean, "min": np.min, "max": np.max}[statistic]
    cells = {}
    for law in laws:
        stat = np.full((len(ys), len(xs)), np.nan)
        runs = np.zeros(stat.shape, int)
        failed = np.zeros(stat.shape, int)
        mine = law_of == law
        x_at = [_is(frame[x], level) for level in xs]
        for i, y_level in enumerate(ys):
            y_at = _is(frame[y], y_level)
            for j in range(len(xs)):
                rows = mine & x_at[j] & y_at
                runs[i, j] = rows.sum()
                failed[i, j] = (rows & ~ok).sum()
                data = values[rows & ok & finite]
                if data.size:
                    stat[i, j] = reduce(data)
        cells[law] = (stat, runs, failed)
    return xs, ys, cells


def _check_axis(frame: DataFrame, name: str | None, argument: str) -> None:
    """Check that ``name`` is a column with two values or more, a heatmap's axis.

    Raises:
        InvalidInputError: it is None, not a column, or a column of one value.
    """
    if name is None:
        raise InvalidInputError(
            argument, "give the grid axis; the study's: " + (", ".join(_grid_axes(frame)) or "none")
        )
    _require_column(frame, name, argument)
    levels = _levels(frame[name])
    if len(levels) < 2:
        raise InvalidInputError(
            argument,
            f"column {name!r} has {len(levels)} value"
            + (f" ({_format_level(levels[0])})" if levels else "s")
            + "; a heatmap's axis needs two or more",
        )


def _heatmap_axes(
    frame: DataFrame, x: str | None, y: str | None, statistic: str
) -> tuple[str, str, list[str]]:
    """The heatmap's x and y (by default the study's first two grid axes), and its grid.

    Raises:
        InvalidInputError: ``x`` or ``y`` not a column or with a single value, or the same;
            ``statistic`` unknown.
    """
    grid = _grid_axes(frame)
    if x is None:
        x = next((name for name in grid if name != y), None)
    if y is None:
        y = next((name for name in grid if name != x), None)
    _check_axis(frame, x, "x")
    _check_axis(frame, y, "y")
    if x == y:
        raise InvalidInputError("y", f"the same axis as x ({x!r}); give two different ones")
    if statistic not in _STATISTICS:
        raise InvalidInputError("statistic", f"{statistic!r}; choose from {', '.join(_STATISTICS)}")
    return x, y, grid


def _colour_scale(metric: str, cells: _Cells, vmin: float | None, vmax: float | None) -> Normalize:
    """The colour scale every panel shares: over every cell's value, log if they span decades."""
    every = np.concatenate([stat.ravel() for stat, _, _ in cells.values()])
    shown = every[np.isfinite(every)]
    log = _wants_log(metric, shown) and (vmin is None or vmin > 0)
    low = vmin if vmin is not None else (float(shown.min()) if shown.size else 0.0)
    high = vmax if vmax is not None else (float(shown.max()) if shown.size else 1.0)
    if high <= low:  # one value everywhere: a scale around it
        low, high = (low / 2, low * 2) if log else (low - 0.5, high + 0.5)
    return colors.LogNorm(low, high) if log else colors.Normalize(low, high)


def _cell_text(value: float, runs: int, cmap: Colormap, norm: Normalize) -> tuple[str, str]:
    """A cell's text and its colour: the value, white on a dark cell, or why there is none."""
    if runs == 0:
        return "no run", "black"
    if not math.isfinite(value):
        return "no value", "black"
    r, g, b, _ = cmap(norm(value))
    dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5
    return f"{value:.2g}", "white" if dark else "black"


def _heatmap_panel(
    ax: Axes,
    cells: tuple[np.ndarray, np.ndarray, np.ndarray],
    shape: tuple[int, int],
    cmap: Colormap,
    norm: Normalize,
) -> QuadMesh:
    """One law's panel: its cells coloured, each with its value, a failed one framed in red.

    ``shape`` is (len(y levels), len(x levels)). Returns the coloured mesh (for the colorbar).
    """
    stat, runs_in, failed = cells
    n_y, n_x = shape
    ax.set_facecolor("0.85")  # a cell without an ok run shows the axes' grey
    mesh = ax.pcolormesh(
        np.arange(n_x + 1) - 0.5,
        np.arange(n_y + 1) - 0.5,
        np.ma.masked_invalid(stat),
        cmap=cmap,
        norm=norm,
        edgecolors="white",
        linewidth=0.5,
    )
    for i in range(n_y):
        for j in range(n_x):
            text, color = _cell_text(stat[i, j], runs_in[i, j], cmap, norm)
            if failed[i, j]:
                text += f"\n{failed[i, j]}/{runs_in[i, j]} failed"
                ax.add_patch(
                    Rectangle(
                        (j - 0.5, i - 0.5),
                        1.0,
                        1.0,
                        fill=False,
                        edgecolor=_FAILED_COLOUR,
                        linewidth=2.0,
                        gid=f"failed:{i}:{j}",
                    )
                )
            ax.text(j, i, text, ha="center", va="center", fontsize="small", color=color)
    return mesh


def study_heatmap(
    runs: Any,
    metric: str = "max_error",
    x: str | None = None,
    y: str | None = None,
    *,
    law: str | None = None,
    statistic: str = "median",
    path: str | Path | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
) -> Figure:
    """A metric over two grid axes of a study: one heatmap panel per law, values written in.

    Each cell is the ``statistic`` (default the median) of the metric over the cell's runs
    that ended normally: its samples, and the values of any other grid axis. The colour
    scale is shared by the panels, logarithmic for a metric that spans decades; a cell
    with failed runs has a red frame and says how many, a cell without a run that ended
    normally is grey.

    Args:
        runs: The study's table, one row per run (``Study.runs``, a pandas DataFrame, or a
            study itself).
        metric: The column to show.
        x: The grid axis across (default: the study's first with two values or more).
        y: The grid axis up (default: the study's next one).
        law: Only this law's panel (None: every law's).
        statistic: ``"median"``, ``"mean"``, ``"min"`` or ``"max"`` over a cell's runs.
        path: Where to write the figure as a PNG (None: nowhere).
        vmin: The colour scale's lower end (None: the smallest cell).
        vmax: Its upper end (None: the largest cell).

    Returns:
        The figure.

    Raises:
        InvalidInputError: ``runs`` is empty or not a table, ``metric`` not a numeric column,
            ``x`` or ``y`` not a column or with a single value, or the same, ``law`` not in
            the table, ``statistic`` unknown.
        MissingExtraError: pandas is not installed.
    """
    frame = _runs_frame(runs)
    values = _numeric(frame, metric, "metric")
    x, y, grid = _heatmap_axes(frame, x, y, statistic)
    laws = _study_laws(frame)
    if law is not None:
        if law not in laws:
            raise InvalidInputError(
                "law", f"no runs of {law!r}; the study's laws: {', '.join(laws)}"
            )
        laws = [law]
    xs, ys, cells = _heatmap_cells(frame, values, x, y, statistic, laws)
    norm = _colour_scale(metric, cells, vmin, vmax)
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    cols = min(len(laws), 3)
    rows = math.ceil(len(laws) / cols)
    panel = (1.0 * len(xs) + 1.6, 0.65 * len(ys) + 1.3)
    fig = Figure(figsize=(cols * panel[0] + 1.4, rows * panel[1] + 1.0), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    mesh = None
    for ax, name in zip(axes, laws, strict=False):
        mesh = _heatmap_panel(ax, cells[name], (len(ys), len(xs)), cmap, norm)
        ax.set_xticks(range(len(xs)), [_format_level(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_format_level(v) for v in ys])
        ax.set_xlabel(_study_label(frame, x))
        ax.set_ylabel(_study_label(frame, y))
        ax.set_title(name, loc="left", fontsize="small", color=_study_styles(laws)[name][0])
    for ax in axes[len(laws) :]:
        ax.set_visible(False)
    label = f"{statistic} of {_study_label(frame, metric)}"
    fig.colorbar(mesh, ax=list(axes[: len(laws)]), label=label, shrink=0.9 if rows == 1 else 0.6)
    others = [name for name in grid if name not in (x, y)]
    over = "samples" + "".join(f" and {name}" for name in others)
    fig.suptitle(
        _study_title(frame, f"{statistic} of {_what(metric, short=True)} over {over}")
        + "\nruns that ended normally; red frame: a cell with failed runs",
        fontsize="medium",
    )
    _save(fig, path)
    return fig
