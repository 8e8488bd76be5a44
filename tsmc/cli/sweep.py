"""``tsmc sweep``: a study from a TOML spec, its summary table, and where it was written.

The study (extra ``sweep``: dask, pandas, pyarrow) runs on local cores or a Dask cluster and
resumes: the runs found in its directory are not made again.

A gain or controller option that a law refuses, at any grid point, is an error before any run
starts (``tsmc: error: grid.eta: law 'theorem2' at grid point 0 (eta = -0.01): ...``, exit
status 1, nothing written). Runs that are not ok are listed after the table, grouped by
message. Exit status: 0 when every run is ``ok`` or ``diverged`` (a law that diverges with
some gains is a result of the study, not a failure of tsmc); 1 when a run raised (``error``)
or killed its worker (``crashed``): the study is written all the same, and those runs are in
it (a rerun in the same directory does not make them again).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd
    from tqdm import tqdm

    from ..studies import Study

from .table import aligned

_FAILED = ("error", "crashed")
"""The statuses of runs tsmc could not make (exit status 1); ``diverged`` is a result."""

_GROUPS_SHOWN = 8  # message groups listed after the table (runs.parquet has every message)


class _Progress:
    """The study's progress bar, made at the first call (when the total is known).

    Also remembers how many runs the directory held already: the first call's ``done``.
    """

    def __init__(self, name: str, quiet: bool) -> None:
        self.name, self.quiet = name, quiet
        self.bar: tqdm | None = None
        self.earlier: int | None = None

    def __call__(self, done: int, total: int, failures: int) -> None:
        """Show ``done`` of ``total`` runs, ``failures`` of them not ok."""
        if self.earlier is None:
            self.earlier = done
        if self.quiet:
            return
        if self.bar is None:  # the first call: the total is known, and the runs resumed
            from tqdm import tqdm

            tqdm.monitor_interval = 0  # no monitor thread: the runs are made in forked processes
            self.bar = tqdm(total=total, initial=done, unit="run", desc=self.name, leave=True)
        self.bar.update(done - self.bar.n)
        self.bar.set_postfix(failed=failures, refresh=False)

    def close(self) -> None:
        """Close the bar, if there is one."""
        if self.bar is not None:
            self.bar.close()


def sweep_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``tsmc sweep`` with its parsed ``args``; return the exit status.

    0: every run ``ok`` or ``diverged``; 1: some run raised (``error``) or crashed its worker
    (``crashed``), the study written all the same (the runs not ok are listed after the
    table, grouped by message, and the most frequent error is repeated on stderr).
    """
    from .. import studies  # (looked up at each call: tests replace studies.sweep)

    if args.scheduler is not None and args.workers is not None:
        # (argparse's groups cannot say "--workers with --executor, not with --scheduler")
        parser.error(
            "argument --workers: not allowed with argument --scheduler (the cluster's "
            "workers run the study)"
        )
    spec = studies.load_spec(args.spec)
    out = args.out or Path(f"study-{args.spec.stem}")
    if args.scheduler is not None:
        executor, workers = args.scheduler, None
    else:
        executor, workers = args.executor or "processes", args.workers
    progress = _Progress(args.spec.stem, args.quiet)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # each run's warnings are in its row
            result = studies.sweep(
                **spec, executor=executor, workers=workers, out=out, progress=progress
            )
    finally:
        progress.close()
    figures = [] if args.no_figures else result.figures(out / "figures")
    failures = result.failures()
    if not args.quiet:
        print(study_table(result))
        print()
        if len(failures):
            print(failure_report(result, failures))
            print()
    print(
        f"{_finished(result, progress.earlier or 0)} in {out}: runs.parquet, summary.csv, "
        "spec.json" + (f", figures/ ({len(figures)} PNG)" if figures else "")
    )
    failed = failures[failures["status"].isin(_FAILED)]
    if not len(failed):
        return 0
    count = int(failed["runs"].sum())
    first = failed.sort_values("runs", ascending=False, kind="stable").iloc[0]
    print(
        f"tsmc: error: {count} of {len(result.runs)} runs raised or crashed (kept in "
        f"runs.parquet, status and message); the most frequent, {int(first['runs'])} runs: "
        f"{first['message']}",
        file=sys.stderr,
    )
    return 1


def _finished(study: Study, earlier: int) -> str:
    """How many runs the study holds, how many came from an earlier call, how many not ok."""
    runs = study.runs
    failed = int((runs["status"] != "ok").sum()) if len(runs) else 0
    if failed:
        counts = runs.loc[runs["status"] != "ok", "status"].value_counts(sort=False)
        kinds = ", ".join(f"{n} {status}" for status, n in counts.items())
        not_ok = f"{failed} not ok: {kinds}"
    else:
        not_ok = "0 not ok"
    if earlier == len(runs):
        return f"{len(runs)} runs, all {earlier} from an earlier call ({not_ok}),"
    if earlier:
        return f"finished {len(runs)} runs ({earlier} from an earlier call, {not_ok})"
    return f"finished {len(runs)} runs ({not_ok})"


def failure_report(study: Study, failures: pd.DataFrame | None = None) -> str:
    """The runs not ok, by status and message (:meth:`Study.failures`), a few runs named each.

    Args:
        study: the study.
        failures: ``study.failures()``, if made already.
    """
    failures = study.failures() if failures is None else failures
    lines = [f"runs not ok: {int(failures['runs'].sum())} of {len(study.runs)}"]
    runs = study.runs.set_index(["law", "point", "sample"])
    grid = study.grid_names
    for _, group in failures.head(_GROUPS_SHOWN).iterrows():
        lines.append(f"  {group['status']}, {group['runs']} run(s) of {group['laws']}: ")
        lines[-1] += str(group["message"])
        named = []
        for law, point, sample in group["examples"]:
            values = ", ".join(
                f"{g} = {_cell_text(runs.loc[(law, point, sample), g])}" for g in grid
            )
            named.append(
                f"{law} point {point}" + (f" ({values})" if values else "") + f" sample {sample}"
            )
        lines.append("      e.g. " + "; ".join(named))
    if len(failures) > _GROUPS_SHOWN:
        rest = failures.iloc[_GROUPS_SHOWN:]
        lines.append(
            f"  and {int(rest['runs'].sum())} more run(s), {len(rest)} other message(s): "
            "runs.parquet's message column"
        )
    return "\n".join(lines)


def study_table(study: Study) -> str:
    """Per law and grid point: runs, failures, max|e| median [p5–p95], median HF and verdicts."""
    error = study.summary("max_error")
    hf = study.summary("hf_fraction")
    # (dropna=False: a None among the values, estimator = ["none", "tde"], is a value too)
    grid = [name for name in study.grid_names if study.runs[name].nunique(dropna=False) > 1]
    header = ["law", *grid, "runs", "not ok", "tracking", "max|e| median [p5–p95]", "HF median"]
    rows = []
    for (_, e), (_, h) in zip(error.iterrows(), hf.iterrows(), strict=True):
        cells = [str(e["law"]), *(_cell_text(e[name]) for name in grid)]
        cells += [
            str(int(e["runs"])),
            str(int(e["failures"])),
            str(int(e["tracking"])),
            f"{e['median']:.3g} [{e['p5']:.3g}–{e['p95']:.3g}]",
            f"{h['median']:.3g}",
        ]
        if e["not_applied"]:
            cells[0] += f" (not applied: {e['not_applied']})"
        rows.append(cells)
    return "\n".join(aligned(header, rows))


def _cell_text(value: object) -> str:
    """A grid value in the table: ``none`` for a missing one, numbers with ``:g``."""
    import pandas as pd

    if value is None or (pd.api.types.is_scalar(value) and pd.isna(value)):
        return "none"  # the estimator None, as the spec and `tsmc run --estimator` write it
    return f"{value:g}" if isinstance(value, float) else str(value)
