"""The figures of one run: tracking, sliding variables, control inputs, adaptive gains.

The paper's figures of one run: joint tracking with the reference dashed (Figs. 3 and 8),
sliding variables (Figs. 4 and 9, on a symmetric log scale, with the barrier's ±ε), control
inputs (Figs. 5 and 10, with the rated effort limits) and adaptive gains (Figs. 6 and 11, for
laws that adapt).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidInputError
from ..simulation.loop import SimulationResult
from .style import (
    _ACTUAL_STYLE,
    _BAND_STYLE,
    _LIMIT_STYLE,
    _REFERENCE_STYLE,
    _SWITCH_STYLE,
    _input_limits,
    _input_units,
    _legend,
    _output_units,
    _rows,
    _value_label,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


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


def _per_output(value: object, n: int) -> np.ndarray | None:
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


def _linthresh(s: np.ndarray, t: np.ndarray, window_start: float, eps: float | None) -> float:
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


def _mark_switch(ax: Axes, result: SimulationResult, i: int) -> None:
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
