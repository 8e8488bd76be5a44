"""What ``tsmc run`` writes: metrics.json, results/*.npz, figures/ and snapshot.html.

Everything is written into a staging directory that ``tsmc run`` then renames into place:
all or nothing.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .. import __version__
from ..robots.robot import Robot
from ..simulation.loop import SimulationResult
from ..studies.table import metric_units
from . import simulating
from .parser import controller_options

if TYPE_CHECKING:
    from ..simulation import Scenario

# The values of the controller options when not given (the controller's defaults), as
# metrics.json records them.
CONTROLLER_DEFAULTS = {
    "discretization": "explicit",
    "estimator": None,
    "tde_tau": 0.0,
    "eso_bandwidth": None,
    "eso_order": None,
    "velocity_filter": None,
    "levant_lipschitz": None,
    "delay": 0,
    "rate_limit": None,
}


def replayed(args: argparse.Namespace, laws: Sequence[str]) -> str:
    """The law snapshot.html replays: ``--replay``, else barrier if it ran, else the first."""
    if getattr(args, "replay", None):
        return args.replay
    return "barrier" if "barrier" in laws else laws[0]


def written(args: argparse.Namespace, laws: Sequence[str]) -> str:
    """What the run wrote besides metrics.json and results/, for its last line."""
    parts = []
    if not args.no_figures:
        parts.append("figures/")
    if not args.no_snapshot:
        parts.append(f"snapshot.html: the replay of {replayed(args, laws)}")
    return ", ".join(parts) or "no figures"


def write_outputs(
    directory: Path,
    sc: Scenario,
    results: dict[str, SimulationResult],
    args: argparse.Namespace,
) -> None:
    """Write every output of the run into ``directory`` (which exists and is empty).

    The results first (results/*.npz, metrics.json, figures/), the replay last: it reloads
    the robot's meshes, and one that cannot be found draws the replay as a skeleton (with a
    warning) rather than fail the run.
    """
    (directory / "results").mkdir()
    for law, result in results.items():
        result.to_npz(directory / "results" / f"{law}.npz")
    metrics = _metrics(sc, results, controller_options(args))
    (directory / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if not args.no_figures:
        _write_figures(directory / "figures", results)
    if not args.no_snapshot:
        from ..views.snapshot import write_snapshot

        featured = replayed(args, list(results))
        # The scenario's own Robot (with --robot: loaded with --package-dir) draws the replay;
        # a robot given by name is reloaded from the name the result records.
        robot = sc.robot if isinstance(sc.robot, Robot) else None
        write_snapshot(
            results[featured], directory / "snapshot.html", robot=robot, geometry=args.geometry
        )


def _write_figures(figures: Path, results: dict[str, SimulationResult]) -> None:
    """Each law's figures (in worker processes if there are several cores), then the comparison."""
    from ..views.plots import save_comparison, save_figures

    figures.mkdir()
    if simulating.workers(len(results)) > 1:
        simulating.JOB.update(results=results, figures=figures)
        try:
            for _ in simulating.in_workers(_figures_job, list(results)):
                pass
        finally:
            simulating.JOB.clear()
    else:
        for law, result in results.items():
            save_figures(result, figures, law)
    save_comparison(results, figures)


def _figures_job(law: str) -> None:
    """One law's figures, in a worker (:data:`simulating.JOB` holds the results)."""
    from ..views.plots import save_figures

    save_figures(simulating.JOB["results"][law], simulating.JOB["figures"], law)


def _metrics(sc: Scenario, results: Mapping[str, SimulationResult], options: dict) -> dict:
    """The content of metrics.json: the run's settings, its units and limits, each law's."""
    first = next(iter(results.values()))
    return {
        "scenario": sc.name,
        "description": sc.description,
        "robot": first.robot,
        "control_rate_hz": first.control_rate,
        "window_start_s": first.window_start,
        "duration_s": float(first.duration),
        "controller": _controller_metrics(first, options),
        "tsmc_version": __version__,
        "plant": first.plant,
        "tracking_tol": first.tracking_tol,
        "units": {
            **metric_units(first),
            **({"path_error": "m", "orientation_error": "rad"} if first.task else {}),
        },
        "units_per_joint": {
            "outputs": dict(zip(first.output_names, first.output_units, strict=False)),
            "inputs": dict(zip(first.input_names, first.input_units, strict=False)),
        },
        "effort_limits": _per_input(first, first.input_limit),
        # The plant's drives: the delay of every command, the rate limit the commanded rate
        # is judged against (in the inputs' units per second; {} for none).
        "delay_periods": first.delay,
        "rate_limits": _per_input(first, first.rate_limit),
        # the model-plant check before the runs: what differs, per joint (and what is dangerous)
        "model_check": first.model_check,
        # a task-space run's frame, kind and axes (its errors in m and rad), or None
        "task": first.task,
        "laws": {law: _law_metrics(result) for law, result in results.items()},
    }


def _per_input(result: SimulationResult, values: Sequence[float]) -> dict:
    """``{input: value}`` of one value per input, None where it is not finite (none)."""
    return dict(
        zip(result.input_names, [x if math.isfinite(x) else None for x in values], strict=False)
    )


def _controller_metrics(result: SimulationResult, options: dict) -> dict:
    """``discretization``, ``estimator``, ``tde_tau``, ``delay``, ``rate_limit`` for metrics.json.

    As the controller used them where the result records them, else as given, else the
    controller's defaults. A rate limit of no input (every one None: inf) is None.
    """
    recorded = {
        name: result.controller_options.get(name, options.get(name, default))
        for name, default in CONTROLLER_DEFAULTS.items()
    }
    rate = recorded["rate_limit"]
    if isinstance(rate, list) and all(x is None for x in rate):
        recorded["rate_limit"] = None
    return recorded


def _law_metrics(result: SimulationResult) -> dict:
    """One law's entry of metrics.json: its verdict, its measures, its gains and options."""
    summary = result.summary()
    return {
        "verdict": summary["verdict"],
        "verdict_text": result.verdict_text(),
        "verdict_label": result.verdict_label(),
        "tracking": summary["tracking"],
        "chattering": summary["chattering"],
        "within_limits": summary["within_limits"],
        "limit_ratio": summary["limit_ratio"],
        "rate_ratio": summary["rate_ratio"],
        "rms_error": summary["rms_error"],
        "max_error": summary["max_error"],
        "tv_per_s": summary["tv_per_s"],
        "hf_fraction": summary["hf_fraction"],
        "hf_fraction_worst": summary["hf_fraction_worst"],
        "max_abs_u": summary["max_abs_u"],
        "final_Dhat": summary["final_Dhat"],
        "settle_time": summary["settle_time"],
        "status": summary["status"],
        "message": summary["message"],
        "reaching_time": summary["reaching_time"],
        "effort": summary["effort"],
        "peak_abs_u": summary["peak_abs_u"],
        "guard_events": summary["guard_events"],
        "singular_steps": summary["singular_steps"],
        **(
            {"path_error": summary["path_error"], "orientation_error": summary["orientation_error"]}
            if result.task
            else {}
        ),
        "gains": result.gains,
        "controller_options": result.controller_options,
    }
