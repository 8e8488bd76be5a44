"""What the figures share: line styles, units, one row per joint, one legend, law colours.

Every axis carries its unit (an output in [rad] or, prismatic, [m]; an input in [N m], [N] or
the scenario's unit), every time axis marks the start of the metric window, and every title
the run's verdict (:attr:`tsmc.SimulationResult.verdict`).
"""

from __future__ import annotations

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


def _title(result: SimulationResult, what: str) -> str:
    """A figure's title: the scenario, the law and what it shows, then the run's verdict."""
    verdict = result.verdict_text()
    if not result.ok and result.message:
        verdict += f": {result.message}"
    return f"{result.scenario}, {result.law}: {what}\n{verdict}"


def _rows(
    result: SimulationResult, names: Sequence[str], what: str, height: float = 1.9
) -> tuple[Figure, list[Axes]]:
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
