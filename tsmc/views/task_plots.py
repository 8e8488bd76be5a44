"""The figure of a task-space run: the tool's path against its target's (issue 27).

Left, the path in the plane the target moves in most (the two world axes of largest travel),
the target dashed over the actual; right, over time, the distance of the frame's origin from
the target's (m, log scale) and, for a pose task, the orientation error's angle (rad), with the
tracking tolerance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidInputError
from .style import _ACTUAL_STYLE, _REFERENCE_STYLE, _mark_window, _title

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..simulation.result import SimulationResult

__all__ = ["plot_path"]


def plot_path(result: SimulationResult) -> Figure:
    """The tool's path in its plane and its distance from the target over time.

    Raises:
        InvalidInputError: (``result``) a joint-space run (no task).
    """
    from matplotlib.figure import Figure

    if not result.task:
        raise InvalidInputError("result", "a path figure needs a task-space run (frame=)")
    target = np.asarray(result.qd[:, :3])
    actual = target + _position_error(result)
    travel = np.ptp(target, axis=0)
    a, b = sorted(np.argsort(travel)[-2:])
    names = "xyz"
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    plane, errors = fig.subplots(1, 2, width_ratios=(1.0, 1.4))
    plane.plot(actual[:, a], actual[:, b], label="actual", **_ACTUAL_STYLE)
    plane.plot(target[:, a], target[:, b], label="target", **_REFERENCE_STYLE)
    plane.plot(*target[0, [a, b]], "o", color="tab:red", markersize=4, label="start")
    plane.set_aspect("equal", adjustable="datalim")
    plane.set_xlabel(f"{names[a]} [m]")
    plane.set_ylabel(f"{names[b]} [m]")
    plane.set_title(f"{result.task['frame']}'s path", fontsize=9)
    plane.set_gid("path")
    plane.legend(fontsize=8)
    distance = np.linalg.norm(actual - target, axis=1)
    errors.semilogy(result.t, np.maximum(distance, 1e-16), label="|p − p_d| [m]", color="black")
    if result.task["kind"] == "pose":
        angle = np.linalg.norm(result.e[:, -3:], axis=1)
        errors.semilogy(result.t, np.maximum(angle, 1e-16), label="|log₃(R R_dᵀ)| [rad]",
                        color="tab:blue")  # fmt: skip
    errors.axhline(result.tracking_tol, color="0.5", linestyle="--", linewidth=1,
                   label=f"tracking tolerance {result.tracking_tol:g}")  # fmt: skip
    window = result.t >= min(result.window_start, 0.5 * result.t[-1])
    floor = float(np.min(distance[window])) if window.any() else 0.0
    if floor > 0:  # (the start is on the target: zero, off any log scale)
        errors.set_ylim(bottom=max(floor / 10, 1e-12))
    _mark_window(errors, result)
    errors.set_xlabel("time [s]")
    errors.set_gid("distance")
    errors.legend(fontsize=8)
    fig.suptitle(_title(result, "the tool's path and its error", width=11), fontsize=10)
    return fig


def _position_error(result: SimulationResult) -> np.ndarray:
    """The position error p − p_d per sample (N, 3), zeros on uncontrolled axes."""
    error = np.zeros((len(result.t), 3))
    for i, name in enumerate(result.output_names):
        if name in ("x", "y", "z"):
            error[:, "xyz".index(name)] = result.e[:, i]
    return error
