"""``tsmc sweep``: a study from a TOML spec, its summary table, and where it was written.

The study (extra ``sweep``: dask, pandas, pyarrow) runs on local cores or a Dask cluster and
resumes: the runs found in its directory are not made again.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm

    from ..studies import Study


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
    """Run ``tsmc sweep`` with its parsed ``args``; return the exit status (0)."""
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
    if not args.quiet:
        print(study_table(result))
        print()
    print(
        f"{_finished(result, progress.earlier or 0)} in {out}: runs.parquet, summary.csv, "
        "spec.json" + (f", figures/ ({len(figures)} PNG)" if figures else "")
    )
    return 0


def _finished(study: Study, earlier: int) -> str:
    """How many runs the study holds, how many came from an earlier call, how many not ok."""
    runs = study.runs
    failed = int((runs["status"] != "ok").sum()) if len(runs) else 0
    if earlier == len(runs):
        return f"{len(runs)} runs, all {earlier} from an earlier call,"
    if earlier:
        return f"finished {len(runs)} runs ({earlier} from an earlier call, {failed} not ok)"
    return f"finished {len(runs)} runs ({failed} not ok)"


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
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


def _cell_text(value: object) -> str:
    """A grid value in the table: ``none`` for a missing one, numbers with ``:g``."""
    import pandas as pd

    if value is None or (pd.api.types.is_scalar(value) and pd.isna(value)):
        return "none"  # the estimator None, as the spec and `tsmc run --estimator` write it
    return f"{value:g}" if isinstance(value, float) else str(value)
