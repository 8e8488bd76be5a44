"""``tsmc tune``: gains found by Optuna from a TOML spec; the best printed ready to paste.

The tuning (extra ``tune``: optuna, with the study extra) runs each trial as a small study on
local cores or a Dask cluster, with a progress bar that shows the best value so far; then a
table of the best trials, the figures (history, importance, the Pareto front of two
objectives) and the best gains as a TOML block (a study spec's ``[grid]`` or ``tsmc run
--set``) and as Python keyword arguments. The same command again resumes: the finished trials
are kept (SIGINT or SIGTERM stop it as Ctrl-C does, exit status 130 or 143).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import StudySpecError
from .table import aligned

if TYPE_CHECKING:
    from tqdm import tqdm

    from ..studies.tuning import Tuning

_SHOWN = 10
"""Trials in the printed table (Tuning.trials and the directory have every one)."""


class _Progress:
    """The trials' progress bar, with the best feasible value so far."""

    def __init__(self, name: str, quiet: bool) -> None:
        self.name, self.quiet = name, quiet
        self.bar: tqdm | None = None
        self.earlier: int | None = None

    def __call__(self, done: int, total: int, best: float) -> None:
        if self.earlier is None:
            self.earlier = done
        if self.quiet:
            return
        if self.bar is None:
            from tqdm import tqdm

            tqdm.monitor_interval = 0
            self.bar = tqdm(total=total, initial=done, unit="trial", desc=self.name, leave=True)
        self.bar.update(done - self.bar.n)
        self.bar.set_postfix(best=f"{best:.3g}" if math.isfinite(best) else "-", refresh=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def tune_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``tsmc tune`` with its parsed ``args``; return the exit status.

    0: done; 1: no trial met the constraints (the trials are written all the same).
    """
    from ..studies import specfile
    from ..studies import tuning as studies_tuning  # (looked up at each call)

    if args.scheduler is not None and args.workers is not None:
        parser.error(
            "argument --workers: not allowed with argument --scheduler (the cluster's "
            "workers run the trials)"
        )
    spec = specfile.load_tuning_spec(args.spec)
    if args.trials is not None:
        spec["trials"] = args.trials
    out = args.out or Path(f"tuning-{args.spec.stem}")
    executor = args.scheduler or args.executor or "processes"
    progress = _Progress(args.spec.stem, args.quiet)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # each run's warnings are in its study's rows
            tuning = studies_tuning.tune(
                **spec, executor=executor, workers=args.workers, out=out, progress=progress
            )
    except StudySpecError as exc:
        if exc.source is None:
            raise StudySpecError(exc.field, exc.reason, source=args.spec) from None
        raise
    finally:
        progress.close()
    figures = [] if args.no_figures else tuning.figures(out / "figures")
    if not args.quiet:
        print(trials_table(tuning))
        print()
    earlier = progress.earlier or 0
    print(
        f"{len(tuning.trials)} trials ({earlier} resumed) in {out}: tuning.json, "
        f"optuna.journal, trials/" + (f", figures/ ({len(figures)} PNG)" if figures else "")
    )
    if tuning.best is None:
        print("tsmc: error: no trial met the constraints", file=sys.stderr)
        return 1
    print()
    print(best_block(tuning))
    return 0


def trials_table(tuning: Tuning) -> str:
    """The best trials (feasible first, by the first objective), as text."""
    trials = tuning.trials
    if not len(trials):
        return "no finished trial"
    first = tuning.objectives[0]
    shown = trials.sort_values(["feasible", first], ascending=[False, True], kind="stable")
    shown = shown.head(_SHOWN)
    columns = [c for c in shown.columns if c != "feasible"] + ["feasible"]
    rows = [[_cell(row[c]) for c in columns] for _, row in shown.iterrows()]
    lines = aligned(columns, rows, right=True)
    more = len(trials) - len(shown)
    if more > 0:
        lines.append(f"({more} more trials in Tuning.load(out).trials)")
    return "\n".join(lines)


def best_block(tuning: Tuning) -> str:
    """The best gains as a TOML block and as Python keyword arguments."""
    best = {**tuning.options, **(tuning.best or {})}
    toml = "\n".join(f"{k} = {_toml(v)}" for k, v in best.items())
    python = ", ".join(f"{k}={v!r}" for k, v in best.items())  # (options first, then gains)
    return (
        f"best gains of {tuning.law} ({', '.join(tuning.objectives)}):\n\n"
        f"# TOML (a study's [grid] takes them in lists)\n{toml}\n\n"
        f"# Python\ntsmc.TSMCController(robot, {tuning.law!r}, {python})"
    )


def _toml(value: Any) -> str:
    if value is None:
        return '"none"'
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
