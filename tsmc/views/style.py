"""What the figures share: line styles, units, one row per joint, one legend, law colours.

Every axis carries its unit (an output in [rad] or, prismatic, [m]; an input in [N m], [N] or
the scenario's unit), every time axis marks the start of the metric window, and every title
the run's verdict (:attr:`tsmc.SimulationResult.verdict`).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..control.laws import LAWS
from ..simulation.loop import SimulationResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes

HF_FLOOR = 1e-6
"""The smallest HF fraction the comparison draws (a smooth law's is 0 or nearly): below it,
a law is drawn at it (a log axis has no 0)."""


_REFERENCE_STYLE = {"color": "tab:red", "linestyle": "--", "linewidth": 1.2}
_ACTUAL_STYLE = {"color": "black", "linewidth": 1.0}
_WINDOW_STYLE = {"facecolor": "0.88", "edgecolor": "none", "zorder": 0}
_LIMIT_STYLE = {"color": "tab:orange", "linestyle": "--", "linewidth": 1.0}
_BAND_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 0.9}
_SWITCH_STYLE = {"color": "tab:purple", "linestyle": "-.", "linewidth": 1.0}
_TOLERANCE_STYLE = {"color": "grey", "linestyle": "--", "linewidth": 0.9}
_APPLIED_STYLE = {"color": "tab:green", "linewidth": 1.4}
_CUTOFF_STYLE = {"color": "tab:red", "linestyle": ":", "linewidth": 1.2}
_MARKERS = "osD^v<>phX*P"
_FAILED_COLOUR = "tab:red"  # a study's runs that failed


def _output_units(result: SimulationResult) -> tuple[str, ...]:
    """Per output, its unit: ``"rad"`` or ``"m"`` (results of tsmc 0.1 record none: rad)."""
    n = len(result.output_names)
    units = tuple(result.output_units)
    return units if len(units) == n else ("rad",) * n


def _input_units(result: SimulationResult) -> tuple[str, ...]:
    """Per input, the unit of u (results of tsmc 0.1 record one for all)."""
    n = len(result.input_names)
    units = tuple(result.input_units)
    return units if len(units) == n else (result.input_unit,) * n


def _input_limits(result: SimulationResult) -> np.ndarray:
    """Per input, its rated effort limit in u's units (inf: none, or none rated).

    A limit of 1e300 or more is none: Pinocchio's default for a model built in code is the
    largest double.
    """
    n = len(result.input_names)
    if len(result.input_limit) != n:
        return np.full(n, np.inf)
    limits = np.asarray(result.input_limit, dtype=float)
    return np.where(limits < 1e300, limits, np.inf)


def _unit_of_all(units: Iterable[str]) -> str:
    """One unit for a quantity over several joints: ``"rad"``, ``"m"`` or ``"rad or m"``."""
    distinct = list(dict.fromkeys(units))
    return " or ".join(distinct) if distinct else "rad"


def _title(result: SimulationResult, what: str, width: float = 7.5) -> str:
    """A figure's title: the scenario, the law and what it shows, then the run's verdict.

    The verdict is wrapped to lines that fit a figure ``width`` inches wide (at the suptitle's
    10 pt, about 6 pt a character): a verdict grows with each finding (tracking, chattering,
    effort limits, guard events) and a diverged run's message is long.
    """
    verdict = result.verdict_text()
    if not result.ok and result.message:
        verdict += f": {result.message}"
    columns = max(40, int(0.9 * 72 * width / 6.0))
    return "\n".join(
        textwrap.wrap(f"{result.scenario}, {result.law}: {what}", columns)
        + textwrap.wrap(verdict, columns)
    )


def _panels(
    result: SimulationResult,
    names: Sequence[str],
    what: str,
    heights: Sequence[float] = (1.9,),
    widths: Sequence[float] = (1.0,),
    width: float = 7.5,
) -> tuple[Figure, list[list[Axes]]]:
    """A figure of a block of panels per joint: ``len(heights)`` rows of ``len(widths)``.

    Each column shares its x axis; the joint's name titles the block's first panel (left),
    not part of a y label: long names (the panda's ``panda_finger_joint1``) would run into
    the next row's label. The first column's last panel is labelled ``time [s]``.

    Args:
        result: the run, for the title.
        names: the joints, one block each.
        what: what the figure shows, for the title.
        heights: the height of each row of a block [in].
        widths: the relative width of each column.
        width: the figure's width [in].

    Returns:
        The figure and, per joint, its block's panels row by row.
    """
    n, rows = len(names), len(heights)
    title = _title(result, what, width)
    extra = 0.17 * max(title.count("\n") - 1, 0)  # [in] a title of more than two lines
    fig = Figure(figsize=(width, 0.9 + extra + sum(heights) * n), layout="constrained")
    grid = fig.subplots(
        n * rows,
        len(widths),
        sharex="col",
        squeeze=False,
        height_ratios=list(heights) * n,
        width_ratios=list(widths),
    )
    fig.suptitle(title, fontsize="medium")
    blocks = [list(grid[j * rows : (j + 1) * rows].ravel()) for j in range(n)]
    for block, name in zip(blocks, names, strict=True):
        block[0].set_title(name, loc="left", fontsize="small")
    grid[-1, 0].set_xlabel("time [s]")
    return fig, blocks


def _rows(
    result: SimulationResult, names: Sequence[str], what: str, height: float = 1.9
) -> tuple[Figure, list[Axes]]:
    """A figure of one row per joint, sharing the time axis, each row titled by its joint.

    Every row marks the metric window (:func:`_mark_window`); see :func:`_panels`.
    """
    fig, blocks = _panels(result, names, what, heights=(height,))
    axes = [ax for (ax,) in blocks]
    for ax in axes:
        _mark_window(ax, result)
    return fig, axes


def _mark_window(ax: Axes, result: SimulationResult) -> None:
    """Shade the time before the metric window (the table's measures are after it).

    A shade rather than a line: it cannot be mistaken for a signal or a limit.
    """
    if len(result.t) and result.t[0] < result.window_start <= result.t[-1]:
        ax.axvspan(
            result.t[0],
            result.window_start,
            label=f"before the metric window (t < {result.window_start:g} s)",
            **_WINDOW_STYLE,
        )


def _legend(fig: Figure, axes: Sequence[Axes]) -> None:
    """One legend for the figure, below the rows: it never covers a signal."""
    seen: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(
            list(seen.values()),
            list(seen),
            loc="outside lower center",
            ncols=min(len(seen), 3),
            fontsize="x-small",
        )


def _value_label(ax: Axes, y: float, text: str, color: str) -> None:
    """A small label at the right end of a horizontal line at ``y``, just above it."""
    ax.annotate(
        text,
        (1.0, y),
        xycoords=("axes fraction", "data"),
        xytext=(-3, 2),
        textcoords="offset points",
        ha="right",
        fontsize="x-small",
        color=color,
    )


def _plot_errors(
    ax: Axes,
    result: SimulationResult,
    outputs: Sequence[int],
    colors: Sequence[object],
    labels: Sequence[str] | None = None,
    tolerance_label: str | None = None,
) -> float:
    """The tracking error |e| of ``outputs`` on a log scale, and the tracking tolerance.

    One line per output (|e| of 0 drawn at 1e-15: a log axis has no 0); the tolerance
    (``result.tracking_tol``) is a dashed grey line across the axes.

    Args:
        ax: where to draw.
        result: the run.
        outputs: the output indices to draw.
        colors: each output's colour.
        labels: each output's legend label; None: none.
        tolerance_label: the tolerance line's legend label; None: none.

    Returns:
        The 1st percentile of the positive |e| drawn (inf if none): a y-limit below which
        there are only the zero crossings' spikes.
    """
    magnitude = np.abs(result.e[:, list(outputs)])
    positive = magnitude[np.isfinite(magnitude) & (magnitude > 0)]
    for k, color in enumerate(colors):
        ax.semilogy(
            result.t,
            np.maximum(magnitude[:, k], 1e-15),
            linewidth=0.7,
            color=color,
            **({} if labels is None else {"label": labels[k]}),
        )
    ax.axhline(
        result.tracking_tol,
        **_TOLERANCE_STYLE,
        **({} if tolerance_label is None else {"label": tolerance_label}),
    )
    return float(np.percentile(positive, 1)) if positive.size else math.inf


def _law_styles(laws: Sequence[str]) -> dict[str, tuple[object, str]]:
    """A colour and a marker per law, the same in both comparison figures."""
    from matplotlib import colormaps

    palette = colormaps["tab10" if len(laws) <= 10 else "tab20"]
    return {
        law: (palette(k % palette.N), _MARKERS[k % len(_MARKERS)]) for k, law in enumerate(laws)
    }


def _study_styles(laws: Sequence[str]) -> dict[str, tuple[object, str]]:
    """Each law's colour and marker: the ones ``tsmc run`` gives it when it runs every law."""
    return _law_styles(list(LAWS) + [law for law in laws if law not in LAWS])


def _save(fig: Figure, path: str | Path | None) -> None:
    """Write ``fig`` as a PNG at ``path`` (its folder made if missing); None: nowhere."""
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
