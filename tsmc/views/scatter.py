"""A study's accuracy against smoothness: one point per run, one colour per law."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .runs_table import (
    _is,
    _numeric,
    _ok,
    _runs_frame,
    _study_label,
    _study_laws,
    _study_title,
    _wants_log,
    _what,
)
from .style import _FAILED_COLOUR, HF_FLOOR, _save, _study_styles

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from pandas import DataFrame


class _Scatter(NamedTuple):
    """What a scatter draws, per run: where, and how (the masks are boolean arrays)."""

    xs: np.ndarray
    ys: np.ndarray
    ok: np.ndarray  # the run ended normally
    tracking: np.ndarray  # its verdict is tracking
    measured: np.ndarray  # it has a value of both that the axes can show
    log_x: bool
    log_y: bool
    floored: bool  # x is an HF fraction, drawn at HF_FLOOR at least


def _scatter_data(frame: DataFrame, x: str, y: str) -> _Scatter:
    """The runs' values of columns ``x`` and ``y``, which to draw, and the axes' scales.

    Raises:
        InvalidInputError: ``x`` or ``y`` not a numeric column.
    """
    xs, ys = _numeric(frame, x, "x"), _numeric(frame, y, "y")
    floored = x.partition(".")[0] == "hf_fraction"
    if floored:
        xs = np.maximum(xs, HF_FLOOR, where=np.isfinite(xs), out=xs)
    ok = _ok(frame)
    tracking = _is(frame["verdict"], "tracking") if "verdict" in frame.columns else ok
    measured = np.isfinite(xs) & np.isfinite(ys)
    log_x = _wants_log(x, xs[measured])
    log_y = _wants_log(y, ys[measured])
    # a value a log axis cannot show is no measure there
    if log_x:
        measured &= np.greater(xs, 0, where=measured, out=np.zeros_like(measured))
    if log_y:
        measured &= np.greater(ys, 0, where=measured, out=np.zeros_like(measured))
    return _Scatter(xs, ys, ok, tracking, measured, log_x, log_y, floored)


def _scatter_law(
    ax: Axes, law: str, style: tuple[object, str], mine: np.ndarray, data: _Scatter
) -> tuple[Line2D, str]:
    """Draw one law's runs (``mine``); return its legend entry, counting its runs.

    A filled marker tracks, an open one does not, a red-edged one failed.
    """
    color, marker = style
    good = mine & data.ok
    bad = mine & ~data.ok
    shown = good & data.measured
    faces = [color if t else "white" for t in data.tracking[shown]]
    ax.scatter(
        data.xs[shown],
        data.ys[shown],
        s=22,
        marker=marker,
        facecolors=faces,
        edgecolors=[color],
        linewidths=1.0,
        alpha=0.85,
        gid=f"ok:{law}",
    )
    if (bad & data.measured).any():
        ax.scatter(
            data.xs[bad & data.measured],
            data.ys[bad & data.measured],
            s=48,
            marker=marker,
            facecolors=[color],
            edgecolors=_FAILED_COLOUR,
            linewidths=2.0,
            gid=f"failed:{law}",
        )
    label = f"{law}: {int(good.sum())} ok"
    if bad.any():
        label += f", {int(bad.sum())} failed"
    if (good & ~data.measured).any():
        label += f" ({int((good & ~data.measured).sum())} ok without a measure)"
    return Line2D([], [], marker=marker, color=color, linestyle="none"), label


def study_scatter(
    runs: Any,
    x: str = "hf_fraction",
    y: str = "max_error",
    *,
    path: str | Path | None = None,
) -> Figure:
    """Accuracy against smoothness over a study: one point per run, one colour per law.

    The default is the worst joint's max |e| against its HF fraction of u (``x="tv_per_s"``
    for total variation instead). Each law has the colour ``tsmc run`` gives it; a filled
    marker is a run that tracks (``verdict``), an open one a run that does not, a cross a run
    that failed (``status`` not ``"ok"``: diverged or error) drawn where it was measured.
    The legend counts each law's runs that ended normally and failed. An axis is logarithmic
    where its values span decades (errors, chattering) and are positive; an HF fraction of
    :data:`HF_FLOOR` or less is drawn at it.

    Args:
        runs: The study's table, one row per run (``Study.runs``, a pandas DataFrame, or a
            study itself).
        x: The column on the horizontal axis.
        y: The column on the vertical axis.
        path: Where to write the figure as a PNG (None: nowhere).

    Returns:
        The figure.

    Raises:
        InvalidInputError: ``runs`` is empty or not a table, ``x`` or ``y`` not a numeric
            column of it.
        MissingExtraError: pandas is not installed.
    """
    frame = _runs_frame(runs)
    data = _scatter_data(frame, x, y)
    law_of = frame["law"].astype(str).to_numpy()
    laws = _study_laws(frame)
    styles = _study_styles(laws)

    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.subplots()
    ax.set_xscale("log" if data.log_x else "linear")
    ax.set_yscale("log" if data.log_y else "linear")
    handles, labels = [], []
    for law in laws:
        handle, label = _scatter_law(ax, law, styles[law], law_of == law, data)
        handles.append(handle)
        labels.append(label)
    at_floor = data.floored and bool((data.xs[data.measured] <= HF_FLOOR).any())
    if at_floor:
        ax.axvline(HF_FLOOR, color="lightgrey", linewidth=0.8, zorder=0)
    if not data.measured.any():
        ax.text(0.5, 0.5, "no run has a value of both", ha="center", transform=ax.transAxes)
    x_label = _study_label(frame, x)
    if at_floor:
        x_label += f" (≤ {HF_FLOOR:g} drawn at {HF_FLOOR:g})"
    ax.set_xlabel(x_label)
    ax.set_ylabel(_study_label(frame, y))
    ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(
        _study_title(
            frame, f"{_what(y, short=True)} against {_what(x, short=True)}, {len(frame)} runs"
        ),
        fontsize="medium",
    )
    ax.set_title(
        "one point per run; filled: tracking, open: not tracking, "
        "red edge: failed (diverged or error), where measured",
        fontsize="small",
        loc="left",
    )
    fig.legend(
        handles,
        labels,
        loc="outside lower center",
        ncols=min(len(labels), 3),
        fontsize="x-small",
    )
    _save(fig, path)
    return fig
