"""Figures of closed-loop runs, with matplotlib (object API: no pyplot, no display needed).

The paper's figures of one run — joint tracking with the reference dashed (Figs. 3 and 8),
sliding variables (Figs. 4 and 9, on a symmetric log scale, with the barrier's ±ε), control
inputs (Figs. 5 and 10, with the rated effort limits) and adaptive gains (Figs. 6 and 11, for
laws that adapt) — and two comparisons of several laws on one scenario: accuracy against
smoothness, one point per law, and every law's |e| over time.

Every axis carries its unit (an output in [rad] or, prismatic, [m]; an input in [N m], [N] or
the scenario's unit), every time axis marks the start of the metric window, and every title
the run's verdict (:attr:`tsmc.SimulationResult.verdict`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from ..control.laws import LAWS
from ..exceptions import InvalidInputError, MissingExtraError
from ..simulation.loop import SimulationResult
from ..simulation.metrics import finite_mean, worst

__all__ = [
    "HF_FLOOR",
    "plot_adaptation",
    "plot_comparison",
    "plot_control",
    "plot_errors",
    "plot_sliding",
    "plot_tracking",
    "save_comparison",
    "save_figures",
    "study_boxplot",
    "study_figures",
    "study_heatmap",
    "study_scatter",
]

HF_FLOOR = 1e-6
"""The smallest HF fraction the comparison draws (a smooth law's is 0 or nearly): below it,
a law is drawn at it (a log axis has no 0)."""

_REFERENCE_STYLE = {"color": "tab:red", "linestyle": "--", "linewidth": 1.2}
_ACTUAL_STYLE = {"color": "black", "linewidth": 1.0}
_WINDOW_STYLE = {"facecolor": "0.88", "edgecolor": "none", "zorder": 0}
_LIMIT_STYLE = {"color": "tab:orange", "linestyle": "--", "linewidth": 1.0}
_BAND_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 0.9}
_SWITCH_STYLE = {"color": "tab:purple", "linestyle": "-.", "linewidth": 1.0}
_MARKERS = "osD^v<>phX*P"


# --- units and labels -----------------------------------------------------------------------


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


def _unit_of_all(units) -> str:
    """One unit for a quantity over several joints: ``"rad"``, ``"m"`` or ``"rad or m"``."""
    distinct = list(dict.fromkeys(units))
    return " or ".join(distinct) if distinct else "rad"


def _per_output(value, n: int) -> np.ndarray | None:
    """A gain that is a scalar or one value per output, as n floats (None if it is neither)."""
    try:
        array = np.asarray(value, dtype=float)
        return np.broadcast_to(array, (n,)).copy() if array.ndim <= 1 else None
    except (TypeError, ValueError):
        return None


def _epsilon(result: SimulationResult) -> np.ndarray | None:
    """ε of a barrier law per output (Remark 3), or None for laws without a barrier."""
    if "eps" not in result.gains:
        return None
    return _per_output(result.gains["eps"], len(result.output_names))


def _title(result: SimulationResult, what: str) -> str:
    verdict = result.verdict_text()
    if not result.ok and result.message:
        verdict += f": {result.message}"
    return f"{result.scenario}, {result.law}: {what}\n{verdict}"


def _rows(result: SimulationResult, names, what: str, height: float = 1.9):
    """A figure of one row per joint, sharing the time axis, each row titled by its joint.

    The joint's name is the row's title (left), not part of the y label: long names (the
    panda's ``panda_finger_joint1``) would run into the next row's label.
    """
    n = len(names)
    fig = Figure(figsize=(7.5, 0.9 + height * n), layout="constrained")
    axes = list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    fig.suptitle(_title(result, what), fontsize="medium")
    for ax, name in zip(axes, names, strict=True):
        ax.set_title(name, loc="left", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        _mark_window(ax, result)
    return fig, axes


def _mark_window(ax, result: SimulationResult) -> None:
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


def _legend(fig: Figure, axes) -> None:
    """One legend for the figure, above the rows: it never covers a signal."""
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


# --- the figures of one run -----------------------------------------------------------------


def plot_tracking(result: SimulationResult) -> Figure:
    """Output positions (black) and references (red dashed), as in Figs. 3 and 8.

    An output whose joint has no single coordinate (a continuous joint: cos and sin in q)
    shows its error e instead.
    """
    names = result.output_names
    units = _output_units(result)
    fig, axes = _rows(result, names, "joint positions")
    q_index = result.output_q_indices or [None] * len(names)
    for i, (ax, unit, j) in enumerate(zip(axes, units, q_index, strict=True)):
        if j is None:
            ax.plot(result.t, result.e[:, i], label="error e", **_ACTUAL_STYLE)
            ax.set_ylabel(f"e [{unit}]")
            continue
        # the reference dashed over the actual: visible where they coincide
        ax.plot(result.t, result.q[:, j], label="actual", **_ACTUAL_STYLE)
        ax.plot(result.t, result.qd[:, j], label="reference", **_REFERENCE_STYLE)
        ax.set_ylabel(f"q [{unit}]")
    _legend(fig, axes)
    return fig


def _linthresh(s: np.ndarray, t: np.ndarray, window_start: float, eps) -> float:
    """The linear range of the symmetric log axis of s: a decade below its typical size.

    The typical size is the 10th percentile of |s| over the metric window (over the whole
    run if the window is empty), and the range is at most a tenth of ε, so that the ±ε
    band is on the logarithmic part.
    """
    magnitude = np.abs(s[t >= window_start])
    if magnitude.size == 0:
        magnitude = np.abs(s)
    magnitude = magnitude[np.isfinite(magnitude) & (magnitude > 0)]
    typical = float(np.percentile(magnitude, 10)) if magnitude.size else 1.0
    if eps is not None and math.isfinite(eps) and eps > 0:
        typical = min(typical, eps / 10)
    return 10.0 ** math.floor(math.log10(max(typical, 1e-12)))


def plot_sliding(result: SimulationResult) -> Figure:
    r"""The sliding variables :math:`s = \dot e + \lambda e`, as in Figs. 4 and 9.

    On a symmetric log scale (linear within a decade below the typical |s| of the metric
    window, logarithmic outside), so that the reaching phase and the sliding phase are both
    visible; for a barrier law, the band :math:`|s| \le \varepsilon` of Remark 3 as two lines.
    """
    names = result.output_names
    eps = _epsilon(result)
    fig, axes = _rows(result, names, "sliding variables")
    for i, (ax, unit) in enumerate(zip(axes, _output_units(result), strict=True)):
        s = result.s[:, i]
        e_i = None if eps is None else float(eps[i])
        ax.plot(result.t, s, **_ACTUAL_STYLE)
        ax.set_yscale("symlog", linthresh=_linthresh(s, result.t, result.window_start, e_i))
        ax.axhline(0.0, color="grey", linewidth=0.5)
        if e_i is not None:
            ax.axhline(e_i, label="±ε: the barrier's band (Remark 3)", **_BAND_STYLE)
            ax.axhline(-e_i, **_BAND_STYLE)
            _value_label(ax, e_i, f"ε = {e_i:g} {unit}/s", _BAND_STYLE["color"])
        _mark_switch(ax, result, i)
        ax.set_ylabel(f"s [{unit}/s]")
    _legend(fig, axes)
    return fig


def _value_label(ax, y: float, text: str, color) -> None:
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


def _mark_switch(ax, result: SimulationResult, i: int) -> None:
    """The barrier's switch of output i (Remark 3), if it switched."""
    if result.switched is not None and result.switched[:, i].any():
        t_switch = result.t[np.argmax(result.switched[:, i])]
        ax.axvline(t_switch, label="barrier switch (first |s| ≤ ε)", **_SWITCH_STYLE)


def plot_control(result: SimulationResult) -> Figure:
    """The controller outputs u, as in Figs. 5 and 10, with each input's rated effort limit.

    The limits are drawn where the scenario rates them (``Scenario.rated_limits``) and the
    URDF gives one; the axis always shows them, so that the margin to the limit is visible.
    """
    fig, axes = _rows(result, result.input_names, "control inputs")
    limits = _input_limits(result)
    for i, (ax, unit) in enumerate(zip(axes, _input_units(result), strict=True)):
        ax.plot(result.t, result.u[:, i], **_ACTUAL_STYLE)
        if math.isfinite(limits[i]):
            low, high = ax.get_ylim()  # room for the limit's label above its line
            ax.set_ylim(min(low, -1.3 * limits[i]), max(high, 1.3 * limits[i]))
            ax.axhline(limits[i], label="rated effort limit", **_LIMIT_STYLE)
            ax.axhline(-limits[i], **_LIMIT_STYLE)
            _value_label(ax, limits[i], f"±{limits[i]:g} {unit}", _LIMIT_STYLE["color"])
        ax.set_ylabel(f"u [{unit}]")
    _legend(fig, axes)
    return fig


def plot_adaptation(result: SimulationResult) -> Figure:
    r"""The adaptive gains :math:`\hat D` (the barrier gain where switched), Figs. 6 and 11.

    Raises:
        InvalidInputError: the law has no adaptive gain (``result.dhat`` is None).
    """
    if result.dhat is None:
        raise InvalidInputError(
            "result", f"law {result.law!r} has no adaptive gain (result.dhat is None)"
        )
    fig, axes = _rows(result, result.output_names, "adaptive gains")
    for i, (ax, unit) in enumerate(zip(axes, _output_units(result), strict=True)):
        ax.plot(result.t, result.dhat[:, i], **_ACTUAL_STYLE)
        _mark_switch(ax, result, i)
        ax.set_ylabel(f"D̂ [{unit}/s²]")
    _legend(fig, axes)
    return fig


def save_figures(result: SimulationResult, directory: str | Path, prefix: str = "") -> list[Path]:
    """Write the figures of ``result`` as PNG files; return their paths.

    ``{prefix}_tracking.png``, ``_sliding.png``, ``_control.png`` and, for a law that adapts,
    ``_adaptation.png`` (``prefix`` default: ``{scenario}_{law}``).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stem = prefix or f"{result.scenario}_{result.law}"
    kinds = [("tracking", plot_tracking), ("sliding", plot_sliding), ("control", plot_control)]
    if result.dhat is not None:
        kinds.append(("adaptation", plot_adaptation))
    paths = []
    for kind, plot in kinds:
        path = directory / f"{stem}_{kind}.png"
        plot(result).savefig(path, dpi=110)
        paths.append(path)
    return paths


# --- several laws on one scenario -----------------------------------------------------------


def _law_styles(laws) -> dict[str, tuple[object, str]]:
    """A colour and a marker per law, the same in both comparison figures."""
    from matplotlib import colormaps

    palette = colormaps["tab10" if len(laws) <= 10 else "tab20"]
    return {
        law: (palette(k % palette.N), _MARKERS[k % len(_MARKERS)]) for k, law in enumerate(laws)
    }


# Where a label may go around its point: offset [pt] and alignment, nearest first.
_AROUND = [
    (dx * r, dy * r, ha, va)
    for r in (7.0, 14.0, 24.0, 36.0, 50.0)
    for dx, dy, ha, va in (
        (1, 0, "left", "center"),
        (-1, 0, "right", "center"),
        (0, 1, "center", "bottom"),
        (0, -1, "center", "top"),
        (1, 1, "left", "bottom"),
        (-1, 1, "right", "bottom"),
        (1, -1, "left", "top"),
        (-1, -1, "right", "top"),
    )
]


def _label_box(x, y, offset, width, height):
    dx, dy, ha, va = offset
    x0 = x + dx - {"left": 0.0, "center": width / 2, "right": width}[ha]
    y0 = y + dy - {"bottom": 0.0, "center": height / 2, "top": height}[va]
    return (x0, y0, x0 + width, y0 + height)


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _place_labels(points, labels, size, font: float = 8.0, avoid=()):
    """Offsets for the labels of scattered points such that no label covers another.

    Greedy: each label in turn takes the first place of :data:`_AROUND` where its box stays
    inside the axes and overlaps no label placed before, no point and no box of ``avoid``
    (x0, y0, x1, y1: a line's). ``points`` are in points [pt] from the axes' lower left
    corner, ``size`` is the axes' size [pt]. Text boxes are estimated (0.6 em a character):
    matplotlib measures text only when it draws.
    """
    taken = [(x - 5, y - 5, x + 5, y + 5) for x, y in points] + list(avoid)  # the markers
    offsets = []
    for (x, y), label in zip(points, labels, strict=True):
        width, height = 0.6 * font * len(label) + 2, font + 3
        for offset in _AROUND:
            box = _label_box(x, y, offset, width, height)
            inside = box[0] >= 0 and box[1] >= 0 and box[2] <= size[0] and box[3] <= size[1]
            if inside and not any(_overlap(box, other) for other in taken):
                break
        else:
            offset = _AROUND[0]
            box = _label_box(x, y, offset, width, height)
        taken.append(box)
        offsets.append(offset)
    return offsets


def _log_fraction(value: float, limits) -> float:
    """Where ``value`` lies between ``limits`` on a log axis, from 0 to 1."""
    low, high = (math.log10(v) for v in limits)
    return (math.log10(value) - low) / (high - low)


def plot_comparison(
    results: Mapping[str, SimulationResult], window_start: float | None = None
) -> Figure:
    """Accuracy against smoothness: one labelled point per law, log–log.

    x: the HF fraction of u (the share of its energy above 50 Hz: chattering), the joints'
    mean, as ``tsmc run``'s table; y: the worst joint's max |e|; both over the metric window
    (each result's own, unless ``window_start`` is given). A filled marker tracks (see
    :attr:`tsmc.SimulationResult.verdict`), an open one does not; the dashed line is the
    tracking tolerance. Laws that diverged have no point and are named above the axes.
    Down and to the left is better.
    """
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.subplots()
    styles = _law_styles(list(results))
    first = next(iter(results.values()), None)
    start = window_start if window_start is not None else first.window_start if first else 0.0
    fig.suptitle(
        f"{first.scenario if first else ''}: accuracy against smoothness, every law",
        fontsize="medium",
    )
    drawn, missing, units = [], [], []
    for law, result in results.items():
        own = result.window_start if window_start is None else window_start
        error = worst(result.max_error(own))
        hf = finite_mean(result.hf_fraction(window_start=own))
        units.extend(_output_units(result))
        if result.ok and math.isfinite(error) and math.isfinite(hf):
            drawn.append((law, max(hf, HF_FLOOR), max(error, 1e-12), result.tracking))
        else:
            missing.append(f"{law} ({result.verdict})")
    unit = _unit_of_all(units)
    for law, hf, error, tracking in drawn:
        color, marker = styles[law]
        ax.loglog(
            hf,
            error,
            marker,
            markersize=8,
            color=color,
            markerfacecolor=color if tracking else "white",
            markeredgewidth=1.5,
            linestyle="none",
        )
    errors = [d[2] for d in drawn]
    if first is not None:
        errors.append(first.tracking_tol)
        ax.axhline(first.tracking_tol, color="grey", linestyle="--", linewidth=1.0)
        ax.annotate(
            f"tracking tolerance {first.tracking_tol:g} {unit}",
            (0.01, first.tracking_tol),
            xycoords=("axes fraction", "data"),
            xytext=(0, 3),
            textcoords="offset points",
            fontsize="x-small",
            color="grey",
        )
    if drawn:
        hfs = [d[1] for d in drawn]
        xlim = (10 ** (math.floor(math.log10(min(hfs))) - 0.3), 1.5)  # HF fraction <= 1
        ylim = (10 ** (math.log10(min(errors)) - 0.5), 10 ** (math.log10(max(errors)) + 0.5))
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        # the axes' size in points, about: the figure's less the labels' margins
        size = (0.85 * 72 * fig.get_figwidth(), 0.8 * 72 * fig.get_figheight())
        points = [
            (_log_fraction(hf, xlim) * size[0], _log_fraction(error, ylim) * size[1])
            for _, hf, error, _ in drawn
        ]
        tolerance = [] if first is None else [_log_fraction(first.tracking_tol, ylim) * size[1]]
        lines = [(-1.0, y - 1.5, size[0] + 1, y + 1.5) for y in tolerance]
        offsets = _place_labels(points, [d[0] for d in drawn], size, avoid=lines)
        for (law, hf, error, _), (dx, dy, ha, va) in zip(drawn, offsets, strict=True):
            ax.annotate(
                law,
                (hf, error),
                xytext=(dx, dy),
                textcoords="offset points",
                ha=ha,
                va=va,
                fontsize=8,
                color=styles[law][0],
                # a leader line to a label that had to move away from its point
                arrowprops=None
                if max(abs(dx), abs(dy)) < 10
                else {"arrowstyle": "-", "color": "grey", "linewidth": 0.5},
            )
        if HF_FLOOR in hfs:
            ax.axvline(HF_FLOOR, color="lightgrey", linewidth=0.8, zorder=0)
    window = f"t ≥ {start:g} s"
    ax.set_xlabel(
        f"HF fraction of u: its energy above 50 Hz, joints' mean, over {window} "
        f"(≤ {HF_FLOOR:g} drawn at {HF_FLOOR:g})"
    )
    ax.set_ylabel(f"max |e|, worst joint, over {window} [{unit}]")
    ax.grid(True, which="both", alpha=0.3)
    note = "filled: tracking; open: not tracking"
    if missing:
        note += "; no point (diverged or no measure): " + ", ".join(missing)
    ax.set_title(note, fontsize="small", loc="left")
    return fig


def plot_errors(results: Mapping[str, SimulationResult]) -> Figure:
    """Every law's tracking error |e| per joint over time, one panel per law, shared axes.

    Log scale; each panel marks its metric window and the tracking tolerance and is titled
    by the law's verdict.
    """
    laws = list(results)
    n = max(len(laws), 1)
    cols = 1 if n == 1 else 2
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(5.0 * cols, 0.9 + 2.0 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    first = next(iter(results.values()), None)
    fig.suptitle(
        f"{first.scenario if first else ''}: tracking error of every law", fontsize="medium"
    )
    units: list[str] = []
    floor = math.inf
    for ax, (law, result) in zip(axes, results.items(), strict=False):
        magnitude = np.abs(result.e)
        positive = magnitude[np.isfinite(magnitude) & (magnitude > 0)]
        if positive.size:
            floor = min(floor, float(np.percentile(positive, 1)))
        for i, name in enumerate(result.output_names):
            ax.semilogy(
                result.t,
                np.maximum(magnitude[:, i], 1e-15),
                linewidth=0.7,
                label=name,
                color=f"C{i % 10}",
            )
        ax.axhline(result.tracking_tol, color="grey", linestyle="--", linewidth=0.9)
        _mark_window(ax, result)
        ax.set_title(f"{law}: {result.verdict}", fontsize="small", loc="left")
        units.extend(_output_units(result))
    for ax in axes[len(laws) :]:
        ax.set_visible(False)
    if math.isfinite(floor):
        axes[0].set_ylim(bottom=max(floor / 3, 1e-12))
    unit = _unit_of_all(units)
    for ax in axes[::cols]:
        ax.set_ylabel(f"|e| [{unit}]")
    for k, ax in enumerate(axes[: len(laws)]):
        if k + cols >= len(laws):  # no panel below it: its time axis is labelled
            ax.set_xlabel("time [s]")
            ax.tick_params(labelbottom=True)
    if first is not None:
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncols=min(len(labels), 5),
            fontsize="x-small",
            title=f"dashed: tracking tolerance {first.tracking_tol:g} {unit}",
            title_fontsize="x-small",
        )
    return fig


def save_comparison(
    results: Mapping[str, SimulationResult], directory: str | Path, stem: str = "comparison"
) -> list[Path]:
    """Write the two comparisons of ``results``; return their paths.

    ``{stem}.png`` is :func:`plot_comparison`, ``{stem}_errors.png`` :func:`plot_errors`.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / f"{stem}.png", directory / f"{stem}_errors.png"]
    plot_comparison(results).savefig(paths[0], dpi=110)
    plot_errors(results).savefig(paths[1], dpi=110)
    return paths


# --- the figures of a study -----------------------------------------------------------------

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

_STATISTICS = ("median", "mean", "min", "max")
_FAILED_COLOUR = "tab:red"


def _pandas():
    """The pandas module, or a :class:`MissingExtraError` naming the extra."""
    try:
        import pandas
    except ImportError:
        raise MissingExtraError("sweep", "the figures of a study") from None
    return pandas


def _runs_frame(runs: Any):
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
    if isinstance(table, pd.DataFrame):
        frame = table
    else:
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
    if len(frame) == 0:
        raise InvalidInputError("runs", "the table has no runs (no rows)")
    if "law" not in frame.columns:
        raise InvalidInputError(
            "runs", "the table has no 'law' column; its columns: " + ", ".join(map(str, frame))
        )
    return frame


def _metric_names(frame) -> list[str]:
    """The worst-joint (or per-run) metric columns of the table, for error messages."""
    return [name for name in _STUDY_METRICS if name in frame.columns]


def _require_column(frame, name, argument: str) -> None:
    if not isinstance(name, str) or name not in frame.columns:
        metrics = _metric_names(frame)
        known = ", ".join(metrics) if metrics else ", ".join(map(str, frame.columns))
        raise InvalidInputError(
            argument,
            f"{name!r} is not a column of the runs; its metrics: {known}"
            + (" (per joint: '<metric>.<joint>')" if metrics else ""),
        )


def _numeric(frame, name, argument: str) -> np.ndarray:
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


def _is(column, value) -> np.ndarray:
    """Where a column equals ``value``, as booleans (a missing value equals nothing)."""
    return np.asarray(column.eq(value).fillna(False), dtype=bool)


def _ok(frame) -> np.ndarray:
    """Which runs ended normally (``status == "ok"``; every run if there is no status)."""
    if "status" not in frame.columns:
        return np.ones(len(frame), dtype=bool)
    return _is(frame["status"], "ok")


def _unit(frame, column: str) -> str:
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


def _study_label(frame, column: str) -> str:
    """An axis label with the unit in brackets (none for a column without a known unit)."""
    unit = _unit(frame, column)
    return f"{_what(column)} [{unit}]" if unit else _what(column)


def _study_laws(frame) -> list[str]:
    """The laws of the table: tsmc's in :data:`tsmc.LAWS` order, then any other."""
    present = list(dict.fromkeys(frame["law"].astype(str)))
    return [law for law in LAWS if law in present] + [law for law in present if law not in LAWS]


def _study_styles(laws) -> dict[str, tuple[object, str]]:
    """Each law's colour and marker: the ones ``tsmc run`` gives it when it runs every law."""
    return _law_styles(list(LAWS) + [law for law in laws if law not in LAWS])


def _wants_log(column: str, values) -> bool:
    """A log axis for a metric that spans decades, or for any positive one that spans two."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0 or values.min() <= 0:
        return False
    return column.partition(".")[0] in _LOG_METRICS or values.max() >= 100 * values.min()


def _levels(series) -> list:
    """The distinct values of a grid axis, sorted where they can be."""
    values = list(dict.fromkeys(series.dropna().tolist()))
    try:
        return sorted(values)
    except TypeError:
        return values


def _format_level(value) -> str:
    return (
        f"{value:g}"
        if isinstance(value, float | int) and not isinstance(value, bool)
        else str(value)
    )


def _grid_axes(frame) -> list[str]:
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


def _study_title(frame, what: str) -> str:
    scenario = frame.attrs.get("scenario")
    return f"{scenario}: {what}" if scenario else f"study: {what}"


def _save(fig: Figure, path: str | Path | None) -> None:
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)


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
    xs, ys = _numeric(frame, x, "x"), _numeric(frame, y, "y")
    floored = x.partition(".")[0] == "hf_fraction"
    if floored:
        xs = np.maximum(xs, HF_FLOOR, where=np.isfinite(xs), out=xs)
    ok = _ok(frame)
    law_of = frame["law"].astype(str).to_numpy()
    tracking = _is(frame["verdict"], "tracking") if "verdict" in frame.columns else ok
    measured = np.isfinite(xs) & np.isfinite(ys)
    log_x = _wants_log(x, xs[measured])
    log_y = _wants_log(y, ys[measured])
    # a value a log axis cannot show is no measure there
    if log_x:
        measured &= np.greater(xs, 0, where=measured, out=np.zeros_like(measured))
    if log_y:
        measured &= np.greater(ys, 0, where=measured, out=np.zeros_like(measured))
    laws = _study_laws(frame)
    styles = _study_styles(laws)

    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.subplots()
    ax.set_xscale("log" if log_x else "linear")
    ax.set_yscale("log" if log_y else "linear")
    handles, labels = [], []
    for law in laws:
        color, marker = styles[law]
        mine = law_of == law
        good = mine & ok
        bad = mine & ~ok
        shown = good & measured
        faces = [color if t else "white" for t in tracking[shown]]
        ax.scatter(
            xs[shown],
            ys[shown],
            s=22,
            marker=marker,
            facecolors=faces,
            edgecolors=[color],
            linewidths=1.0,
            alpha=0.85,
            gid=f"ok:{law}",
        )
        if (bad & measured).any():
            ax.scatter(
                xs[bad & measured],
                ys[bad & measured],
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
        if (good & ~measured).any():
            label += f" ({int((good & ~measured).sum())} ok without a measure)"
        handles.append(Line2D([], [], marker=marker, color=color, linestyle="none"))
        labels.append(label)
    at_floor = floored and bool((xs[measured] <= HF_FLOOR).any())
    if at_floor:
        ax.axvline(HF_FLOOR, color="lightgrey", linewidth=0.8, zorder=0)
    if not measured.any():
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
            color, _ = styles[law]
            position = k if by is None else g + (k - (len(laws) - 1) / 2) * width
            data = values[rows & ok & drawable]
            key = law if by is None else f"{law}:{_format_level(level)}"
            if data.size:
                parts = ax.boxplot(
                    [data],
                    positions=[position],
                    widths=0.8 * width,
                    whis=(low, high),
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
            failed = int((rows & ~ok).sum())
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
    if by is None:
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
    else:
        ax.set_xticks(range(len(groups)), [_format_level(v) for v in groups])
        ax.set_xlabel(_study_label(frame, by))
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


def _heatmap_cells(frame, values, x: str, y: str, statistic: str, laws):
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


def _check_axis(frame, name, argument: str) -> None:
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
    laws = _study_laws(frame)
    if law is not None:
        if law not in laws:
            raise InvalidInputError(
                "law", f"no runs of {law!r}; the study's laws: {', '.join(laws)}"
            )
        laws = [law]
    xs, ys, cells = _heatmap_cells(frame, values, x, y, statistic, laws)
    every = np.concatenate([cells[name][0].ravel() for name in laws])
    shown = every[np.isfinite(every)]
    log = _wants_log(metric, shown) and (vmin is None or vmin > 0)
    low = vmin if vmin is not None else (float(shown.min()) if shown.size else 0.0)
    high = vmax if vmax is not None else (float(shown.max()) if shown.size else 1.0)
    if high <= low:  # one value everywhere: a scale around it
        low, high = (low / 2, low * 2) if log else (low - 0.5, high + 0.5)
    norm = colors.LogNorm(low, high) if log else colors.Normalize(low, high)
    from matplotlib import colormaps

    cmap = colormaps["viridis"]

    cols = min(len(laws), 3)
    rows = math.ceil(len(laws) / cols)
    panel = (1.0 * len(xs) + 1.6, 0.65 * len(ys) + 1.3)
    fig = Figure(figsize=(cols * panel[0] + 1.4, rows * panel[1] + 1.0), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    mesh = None
    for ax, name in zip(axes, laws, strict=False):
        stat, runs_in, failed = cells[name]
        ax.set_facecolor("0.85")  # a cell without an ok run shows the axes' grey
        mesh = ax.pcolormesh(
            np.arange(len(xs) + 1) - 0.5,
            np.arange(len(ys) + 1) - 0.5,
            np.ma.masked_invalid(stat),
            cmap=cmap,
            norm=norm,
            edgecolors="white",
            linewidth=0.5,
        )
        for i in range(len(ys)):
            for j in range(len(xs)):
                value = stat[i, j]
                if runs_in[i, j] == 0:
                    text, color = "no run", "black"
                elif not math.isfinite(value):
                    text, color = "no value", "black"
                else:
                    r, g, b, _ = cmap(norm(value))
                    dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5
                    text, color = f"{value:.2g}", "white" if dark else "black"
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


def _file_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "law"


def study_figures(runs: Any, directory: str | Path) -> list[Path]:
    """Write the figures that make sense for a study as PNG files; return their paths.

    Always ``study_scatter.png`` (:func:`study_scatter`: max |e| against HF fraction, or
    total variation if the table has no HF fraction); a box plot of max |e| per law
    (:func:`study_boxplot`), ``study_boxplot.png`` for a study without a grid axis of two
    values or more, else ``study_boxplot_<axis>.png`` grouped by each such axis; and, if
    the study has two such axes or more, ``study_heatmap_<law>.png`` per law over the first
    two (:func:`study_heatmap`, on one colour scale for every law).

    Args:
        runs: The study's table, one row per run (``Study.runs``, a pandas DataFrame, or a
            study itself).
        directory: Where to write them (made if missing).

    Returns:
        The paths written, in the order above.

    Raises:
        InvalidInputError: ``runs`` is empty or not a table, or lacks the ``max_error``
            column or both of ``hf_fraction`` and ``tv_per_s``.
        MissingExtraError: pandas is not installed.
    """
    frame = _runs_frame(runs)
    if "max_error" not in frame.columns:
        raise InvalidInputError("runs", "the table has no 'max_error' column")
    smoothness = next((c for c in ("hf_fraction", "tv_per_s") if c in frame.columns), None)
    if smoothness is None:
        raise InvalidInputError("runs", "the table has neither 'hf_fraction' nor 'tv_per_s'")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / "study_scatter.png"]
    study_scatter(frame, smoothness, "max_error", path=paths[0])
    axes = _grid_axes(frame)
    if axes:
        for axis in axes:
            paths.append(directory / f"study_boxplot_{_file_name(axis)}.png")
            study_boxplot(frame, "max_error", by=axis, path=paths[-1])
    else:
        paths.append(directory / "study_boxplot.png")
        study_boxplot(frame, "max_error", path=paths[-1])
    if len(axes) >= 2:
        laws = _study_laws(frame)
        values = _numeric(frame, "max_error", "runs")
        _, _, cells = _heatmap_cells(frame, values, axes[0], axes[1], "median", laws)
        every = np.concatenate([stat.ravel() for stat, _, _ in cells.values()])
        every = every[np.isfinite(every)]
        vmin, vmax = (float(every.min()), float(every.max())) if every.size else (None, None)
        for law in laws:
            paths.append(directory / f"study_heatmap_{_file_name(law)}.png")
            study_heatmap(
                frame, "max_error", axes[0], axes[1], law=law, path=paths[-1], vmin=vmin, vmax=vmax
            )
    return paths
