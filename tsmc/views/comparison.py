"""Several laws on one scenario: accuracy against smoothness, and every law's |e| over time.

Both figures give each law the same colour and marker (:func:`tsmc.views.style._law_styles`)
and mark the tracking tolerance.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from ..simulation.loop import SimulationResult
from ..simulation.metrics import HF_CUTOFF, worst
from .labels import Box, _place_labels, has_leader
from .style import (
    _TOLERANCE_STYLE,
    HF_FLOOR,
    _law_styles,
    _mark_window,
    _output_units,
    _plot_errors,
    _unit_of_all,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

_Point = tuple[str, float, float, bool]
"""A law's point of the comparison: law, HF fraction, max |e|, whether it tracks."""


def _measures(
    results: Mapping[str, SimulationResult], window_start: float | None
) -> tuple[list[_Point], list[str], str]:
    """The points to draw, the laws without one (with their verdicts) and the unit of |e|.

    A law has a point if it ran to the end with a finite max |e| and HF fraction; an HF
    fraction below :data:`HF_FLOOR` is drawn at it.
    """
    drawn, missing, units = [], [], []
    for law, result in results.items():
        own = result.window_start if window_start is None else window_start
        error = worst(result.max_error(own))
        hf = result.hf_fraction_worst(window_start=own)
        units.extend(_output_units(result))
        if result.ok and math.isfinite(error) and math.isfinite(hf):
            drawn.append((law, max(hf, HF_FLOOR), max(error, 1e-12), result.tracking))
        else:
            missing.append(f"{law} ({result.verdict})")
    return drawn, missing, _unit_of_all(units)


def _draw_tolerance(ax: Axes, tolerance: float, unit: str) -> list[Artist]:
    """The tracking tolerance: a dashed grey line, named at its left end; return both."""
    line = ax.axhline(tolerance, **_TOLERANCE_STYLE)
    name = ax.annotate(
        f"tracking tolerance {tolerance:g} {unit}",
        (0.01, tolerance),
        xycoords=("axes fraction", "data"),
        xytext=(0, 3),
        textcoords="offset points",
        fontsize="x-small",
        color="grey",
    )
    return [line, name]


def _in_points(fig: Figure, box: Bbox, origin: Bbox) -> Box:
    """A box of the figure's display [px] in points [pt] from the lower left of ``origin``."""
    scale = 72.0 / fig.dpi
    return (
        (box.x0 - origin.x0) * scale,
        (box.y0 - origin.y0) * scale,
        (box.x1 - origin.x0) * scale,
        (box.y1 - origin.y0) * scale,
    )


def _label_points(
    fig: Figure,
    ax: Axes,
    drawn: Sequence[_Point],
    errors: Sequence[float],
    avoid: Sequence[Artist],
    styles: Mapping[str, tuple[object, str]],
) -> None:
    """The axes' limits around the points, and each law's name beside its point.

    No name covers another, a point or an artist of ``avoid`` (the tolerance's line and its
    name); a name that had to move away from its point has a leader line to it. The names
    are placed on the figure as it is laid out: it is drawn once (without rendering) to
    measure the axes and each name, rather than estimating them.
    """
    hfs = [d[1] for d in drawn]
    ax.set_xlim(10 ** (math.floor(math.log10(min(hfs))) - 0.3), 1.5)  # HF fraction <= 1
    ax.set_ylim(10 ** (math.log10(min(errors)) - 0.5), 10 ** (math.log10(max(errors)) + 0.5))
    if HF_FLOOR in hfs:
        ax.axvline(HF_FLOOR, color="lightgrey", linewidth=0.8, zorder=0)
    probes = [ax.text(hf, error, law, fontsize=8) for law, hf, error, _ in drawn]
    for probe in probes:  # measured on the layout of the saved figure, which they are not in
        probe.set_in_layout(False)
    fig.draw_without_rendering()  # the layout, as it will be saved
    frame = ax.get_window_extent()
    size = _in_points(fig, frame, frame)[2:]
    sizes = []
    for probe in probes:
        box = _in_points(fig, probe.get_window_extent(), frame)
        sizes.append((box[2] - box[0] + 2, box[3] - box[1] + 1))  # a point of margin
        probe.remove()
    points = [
        _in_points(fig, Bbox([xy, xy]), frame)[:2]
        for xy in ax.transData.transform([(d[1], d[2]) for d in drawn])
    ]
    lines = [  # with two points and a half of margin: a line's box is 0 high
        _in_points(fig, artist.get_window_extent().padded(2.5 * fig.dpi / 72), frame)
        for artist in avoid
    ]
    offsets = _place_labels(points, [d[0] for d in drawn], size, avoid=lines, sizes=sizes)
    for (law, hf, error, _), offset in zip(drawn, offsets, strict=True):
        dx, dy, ha, va = offset
        label = ax.annotate(
            law,
            (hf, error),
            xytext=(dx, dy),
            textcoords="offset points",
            ha=ha,
            va=va,
            fontsize=8,
            color=styles[law][0],
            # a leader line to a label that had to move away from its point
            arrowprops={"arrowstyle": "-", "color": "grey", "linewidth": 0.5, "shrinkA": 0}
            if has_leader(offset)
            else None,
        )
        label.set_in_layout(False)  # the layout the names were placed on stays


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
    drawn, missing, unit = _measures(results, window_start)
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
    avoid: list[Artist] = []
    if first is not None:
        errors.append(first.tracking_tol)
        avoid.extend(_draw_tolerance(ax, first.tracking_tol, unit))
    window = f"t ≥ {start:g} s"
    ax.set_xlabel(
        f"HF fraction of u: its energy above {HF_CUTOFF:g} Hz, worst joint, over {window} "
        f"(≤ {HF_FLOOR:g} drawn at {HF_FLOOR:g})"
    )
    ax.set_ylabel(f"max |e|, worst joint, over {window} [{unit}]")
    ax.grid(True, which="both", alpha=0.3)
    note = "filled: tracking; open: not tracking"
    if missing:
        note += "; no point (diverged or no measure): " + ", ".join(missing)
    ax.set_title("\n".join(textwrap.wrap(note, 110)), fontsize="small", loc="left")
    if drawn:  # last: the names are placed on the figure as laid out
        _label_points(fig, ax, drawn, errors, avoid, styles)
    return fig


def _error_panels(
    results: Mapping[str, SimulationResult], axes: Sequence[Axes]
) -> tuple[list[str], float]:
    """Draw each law's |e| per joint in its panel; return the units and the smallest |e|.

    The smallest |e| is the 1st percentile of the positive ones of every law (inf if none).
    """
    units: list[str] = []
    floor = math.inf
    for ax, (law, result) in zip(axes, results.items(), strict=False):
        n = len(result.output_names)
        colors = [f"C{i % 10}" for i in range(n)]
        floor = min(floor, _plot_errors(ax, result, range(n), colors, result.output_names))
        _mark_window(ax, result)
        ax.set_title(f"{law}: {result.verdict}", fontsize="small", loc="left")
        units.extend(_output_units(result))
    return units, floor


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
    units, floor = _error_panels(results, axes)
    for ax in axes[len(laws) :]:
        ax.set_visible(False)
    if math.isfinite(floor):  # (the tolerance line shown, however far above it every law is)
        tol = min((r.tracking_tol for r in results.values()), default=floor)
        axes[0].set_ylim(bottom=max(min(floor, tol) / 3, 1e-12))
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
