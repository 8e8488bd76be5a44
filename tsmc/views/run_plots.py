"""The figures of one run: tracking, sliding variables, control inputs, adaptive gains.

The paper's figures of one run: joint tracking with the reference dashed (Figs. 3 and 8) and,
below each joint, its |e| on a log scale against the tracking tolerance; sliding variables
(Figs. 4 and 9, on a symmetric log scale, with the barrier's ±ε); control inputs (Figs. 5 and
10, with the rated effort limits and the applied torque where the plant clipped it), each
beside its zoom on the metric window and its spectrum with the HF fraction's 50 Hz cutoff;
and adaptive gains (Figs. 6 and 11, for laws that adapt).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidInputError
from ..simulation import metrics
from ..simulation.loop import SimulationResult
from ..simulation.metrics import HF_CUTOFF
from .style import (
    _ACTUAL_STYLE,
    _APPLIED_STYLE,
    _BAND_STYLE,
    _CUTOFF_STYLE,
    _LIMIT_STYLE,
    _REFERENCE_STYLE,
    _SWITCH_STYLE,
    _input_limits,
    _input_units,
    _legend,
    _mark_window,
    _output_units,
    _panels,
    _plot_errors,
    _rows,
    _unit_of_all,
    _value_label,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def plot_tracking(result: SimulationResult) -> Figure:
    """Output positions (black) and references (red dashed), as in Figs. 3 and 8, and |e|.

    Per output, its position over its reference at full scale, and below it the tracking
    error |e| on a log scale with the tracking tolerance (``result.tracking_tol``) dashed:
    an error of a few mrad, invisible at full scale, is read there against the tolerance
    (drawn as ``comparison_errors.png`` draws it). An output whose joint has no single
    coordinate (a continuous joint: cos and sin in q) shows its error e instead of q. The
    panels carry the gids ``q:<output>`` and ``error:<output>``.
    """
    names = result.output_names
    units = _output_units(result)
    what = "task coordinates' errors" if result.task else "joint positions and tracking errors"
    fig, blocks = _panels(result, names, what, (1.5, 1.1))
    q_index = result.output_q_indices or [None] * len(names)
    tolerance = f"tracking tolerance {result.tracking_tol:g} {_unit_of_all(units)}"
    for i, ((ax, ax_e), name, unit, j) in enumerate(
        zip(blocks, names, units, q_index, strict=True)
    ):
        ax.set_gid(f"q:{name}")
        ax_e.set_gid(f"error:{name}")
        _mark_window(ax, result)
        _mark_window(ax_e, result)
        if j is None:
            ax.plot(result.t, result.e[:, i], label="error e", **_ACTUAL_STYLE)
            ax.set_ylabel(f"e [{unit}]")
        else:
            # the reference dashed over the actual: visible where they coincide
            ax.plot(result.t, result.q[:, j], label="actual", **_ACTUAL_STYLE)
            ax.plot(result.t, result.qd[:, j], label="reference", **_REFERENCE_STYLE)
            ax.set_ylabel(f"q [{unit}]")
        floor = _plot_errors(ax_e, result, [i], ["black"], tolerance_label=tolerance)
        if math.isfinite(floor):  # below it, only the zero crossings' spikes; the tolerance shown
            ax_e.set_ylim(bottom=max(min(floor, result.tracking_tol) / 3, 1e-12))
        ax_e.set_ylabel(f"|e| [{unit}]")
    _legend(fig, [ax for block in blocks for ax in block])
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


def _applied(result: SimulationResult) -> list[np.ndarray | None]:
    """Per input, the applied torque where it differs from u and is in u's units, else None.

    The applied torque is ``tau``, after the plant's clipping at the effort limits. ``tau`` is
    per DoF [N m, or N]: its columns are the inputs' when every DoF is an input
    (the result does not record which DoFs an underactuated robot's inputs drive), and it is
    in u's units when u is a torque or a force (not the pendulum's volts).
    """
    n = len(result.input_names)
    tau = np.asarray(result.tau)
    if tau.ndim != 2 or tau.shape != np.shape(result.u) or tau.shape[1] != n:
        return [None] * n
    units = _input_units(result)
    return [
        tau[:, i]
        if units[i] in ("N m", "N")
        and not np.allclose(tau[:, i], result.u[:, i], rtol=1e-9, atol=1e-12, equal_nan=True)
        else None
        for i in range(n)
    ]


def _applied_label(result: SimulationResult) -> str:
    """The legend's name of the applied torque."""
    if result.torque_limit:
        return "applied τ (the plant clips it at the effort limit)"
    return "applied τ (κ u: the input gain)"


def _draw_whole_run(
    ax: Axes, result: SimulationResult, i: int, applied: np.ndarray | None, limit: float
) -> None:
    """Input i's commanded u over the whole run, the applied τ under it, the rated limit."""
    _mark_window(ax, result)
    if applied is not None:  # under u: it shows where it differs
        ax.plot(result.t, applied, label=_applied_label(result), zorder=1.5, **_APPLIED_STYLE)
    ax.plot(result.t, result.u[:, i], label="commanded u", zorder=2, **_ACTUAL_STYLE)
    if math.isfinite(limit):
        low, high = ax.get_ylim()  # room for the limit's label above its line
        ax.set_ylim(min(low, -1.3 * limit), max(high, 1.3 * limit))
        ax.axhline(limit, label="rated effort limit", **_LIMIT_STYLE)
        ax.axhline(-limit, **_LIMIT_STYLE)
        _value_label(ax, limit, f"±{limit:g} {_input_units(result)[i]}", _LIMIT_STYLE["color"])


def _draw_window(
    ax: Axes, result: SimulationResult, i: int, applied: np.ndarray | None, limit: float
) -> None:
    """Input i over the metric window, its y-range the window's.

    The steady state's chattering sets the scale, not the transient's spike.
    """
    inside = result.t >= result.window_start
    if not inside.any():
        _no_window(ax, result)
        return
    t, u = result.t[inside], result.u[inside, i]
    thin = {**_ACTUAL_STYLE, "linewidth": 0.6}  # the chattering's band keeps its texture
    if applied is not None:
        ax.plot(t, applied[inside], zorder=1.5, **{**_APPLIED_STYLE, "linewidth": 0.9})
    ax.plot(t, u, zorder=2, **thin)
    values = np.concatenate([u, [] if applied is None else applied[inside]])
    values = values[np.isfinite(values)]
    if values.size:
        low, high = float(values.min()), float(values.max())
        pad = 0.06 * (high - low) or 0.06 * max(abs(high), 1e-9)
        if math.isfinite(limit):  # the limit's lines, where the window reaches them
            ax.axhline(limit, **_LIMIT_STYLE)
            ax.axhline(-limit, **_LIMIT_STYLE)
        ax.set_ylim(low - pad, high + pad)
    ax.set_xlim(result.window_start, max(float(t[-1]), result.window_start + 1e-9))


def _no_window(ax: Axes, result: SimulationResult) -> None:
    """An empty panel that says the run has no sample in the metric window."""
    ax.text(
        0.5,
        0.5,
        f"no sample at t ≥ {result.window_start:g} s ({result.verdict})",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize="small",
        color="grey",
    )


def _draw_spectrum(ax: Axes, result: SimulationResult, i: int, hf: float) -> None:
    """Input i's spectrum over the metric window (log-log), the HF fraction's cutoff marked.

    The cutoff is a dotted vertical line; the panel's title gives the HF fraction, outside
    the data (a chattering spectrum fills the panel's top right).
    """
    freqs, amplitude = metrics.spectrum(result.t, result.u[:, i], result.window_start)
    freqs, amplitude = freqs[1:], amplitude[1:]  # (0 Hz: the mean, removed)
    positive = amplitude[np.isfinite(amplitude) & (amplitude > 0)]
    if not positive.size:  # no window, or a constant u: nothing to draw
        if not freqs.size:
            _no_window(ax, result)
        ax.set_xscale("log")
        ax.set_yscale("log")
    else:
        thin = {**_ACTUAL_STYLE, "linewidth": 0.6}
        ax.loglog(freqs, np.maximum(amplitude, positive.min()), **thin)
        # ten decades below the peak: the floor of float rounding is not a signal
        ax.set_ylim(bottom=max(float(positive.min()), float(positive.max()) * 1e-10))
    ax.axvline(HF_CUTOFF, label=f"{HF_CUTOFF:g} Hz: the HF fraction's cutoff", **_CUTOFF_STYLE)
    if math.isfinite(hf):
        share = f"HF fraction {hf:.2g}: energy above {HF_CUTOFF:g} Hz (dotted)"
    else:
        share = f"HF fraction: none ({'u constant' if freqs.size else 'no window'})"
    ax.set_title(share, loc="left", fontsize="small", color=_CUTOFF_STYLE["color"])


def plot_control(result: SimulationResult) -> Figure:
    """The controller outputs u, as in Figs. 5 and 10: the run, its window, its spectrum.

    Per input, three panels (gids ``whole:<input>``, ``window:<input>``,
    ``spectrum:<input>``):

    - the whole run, with each input's rated effort limit where the scenario rates them
      (``Scenario.rated_limits``) and the URDF gives one (the axis always shows it, so that
      the margin to the limit is visible), and the torque applied (``result.tau``, green,
      under u) where it differs from the commanded u: the plant clipped it at the effort
      limit (see :attr:`tsmc.SimulationResult.torque_limit`);
    - the metric window (t ≥ ``result.window_start``), its y-range the window's, so that
      the steady state's chattering is not flattened by the transient's spike;
    - the one-sided amplitude spectrum of u over the window, log-log, with the 50 Hz cutoff
      above which its energy counts in the HF fraction (:func:`tsmc.metrics.hf_fraction`).
    """
    names = result.input_names
    fig, blocks = _panels(result, names, "control inputs", widths=(1.0, 1.0, 0.75), width=13.0)
    limits, applied, units = _input_limits(result), _applied(result), _input_units(result)
    hf = np.broadcast_to(result.hf_fraction(cutoff=HF_CUTOFF), (len(names),))
    for i, ((whole, window, spectrum), name, unit) in enumerate(
        zip(blocks, names, units, strict=True)
    ):
        whole.set_gid(f"whole:{name}")
        window.set_gid(f"window:{name}")
        spectrum.set_gid(f"spectrum:{name}")
        _draw_whole_run(whole, result, i, applied[i], limits[i])
        _draw_window(window, result, i, applied[i], limits[i])
        _draw_spectrum(spectrum, result, i, float(hf[i]))
        whole.set_ylabel(f"u [{unit}]")
        spectrum.set_ylabel(f"|U(f)| [{unit}]")
    window = f"t ≥ {result.window_start:g} s"
    blocks[0][0].set_title("whole run", loc="right", fontsize="small")
    blocks[0][1].set_title(
        f"metric window, {window}: its own y-range", loc="left", fontsize="small"
    )
    blocks[-1][1].set_xlabel(f"time [s], metric window ({window})")
    blocks[-1][2].set_xlabel(f"frequency [Hz] (u over {window})")
    _legend(fig, [ax for block in blocks for ax in block])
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
    ``_adaptation.png``; for a task-space run, ``_path.png`` (``prefix`` default:
    ``{scenario}_{law}``).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stem = prefix or f"{result.scenario}_{result.law}"
    kinds = [("tracking", plot_tracking), ("sliding", plot_sliding), ("control", plot_control)]
    if result.dhat is not None:
        kinds.append(("adaptation", plot_adaptation))
    if result.task:
        from .task_plots import plot_path

        kinds.append(("path", plot_path))
    paths = []
    for kind, plot in kinds:
        path = directory / f"{stem}_{kind}.png"
        plot(result).savefig(path, dpi=110)
        paths.append(path)
    return paths
