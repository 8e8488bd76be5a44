"""Regenerate docs/robustness.md and its figures: every law under model error, three rates.

Run ``python docs/robustness.py`` (about ten minutes on two cores; ``--workers N`` or
``--scheduler tcp://HOST:8786`` to spread it). It runs the two study specs that ship in
``examples/studies/`` (``robustness.toml``: every law; ``robustness-variants.toml``: the
implicit and implicit + TDE variants of ``theorem2`` and ``barrier``, under the same draws),
into ``--studies DIR`` (default ``build/robustness``, which a second call resumes), and writes
the page from their tables. Every number in docs/robustness.md comes from this script; edit
the prose here. ``--quick`` runs 2 draws of 2 s into a scratch directory (tests/test_docs.py).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import tsmc
from tsmc.plots import study_boxplot, study_scatter

HERE = Path(__file__).resolve().parent
SPECS = HERE.parent / "examples" / "studies"
EXPLICIT, VARIANTS = "robustness.toml", "robustness-variants.toml"


def g(value: float, digits: int = 2) -> str:
    """A number for a table cell."""
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def spread(values) -> str:
    """``median [p5–p95]`` of the finite values."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return "—"
    median, p5, p95 = np.percentile(values, [50, 5, 95])
    return f"{median:.2g} [{p5:.2g}–{p95:.2g}]"


def run(spec_file: str, studies: Path, quick: bool, executor, workers) -> tsmc.Study:
    """One of the shipped specs as a study (resumed from ``studies`` if it is there)."""
    spec = tsmc.load_spec(SPECS / spec_file)
    if quick:
        spec.update(samples=2, duration=2.0)
        spec["grid"]["control_rate"] = [500.0, 1000.0]
    start = time.perf_counter()
    study = tsmc.sweep(
        **spec,
        executor=executor,
        workers=workers,
        out=studies / Path(spec_file).stem,
        progress=lambda done, total, failed: print(
            f"\r{spec_file}: {done}/{total} runs, {failed} not ok", end="", file=sys.stderr
        ),
    )
    print(f" ({time.perf_counter() - start:.0f} s)", file=sys.stderr)
    return study


VARIANT_LABELS = ("implicit", "implicit + TDE")


def variant_of(runs) -> np.ndarray:
    """Each implicit run's variant: ``implicit`` (no estimator) or ``implicit + TDE``."""
    return np.where(runs["estimator"].isna(), *VARIANT_LABELS)


def groups(explicit: tsmc.Study, implicit: tsmc.Study) -> list[tuple[str, object]]:
    """``(label, runs)`` per law, then per implicit variant (every rate and draw pooled)."""
    out = [(f"`{law}`", explicit.runs[explicit.runs["law"] == law]) for law in explicit.laws]
    runs = implicit.runs
    variant = variant_of(runs)
    for law in implicit.laws:
        for label in VARIANT_LABELS:
            out.append((f"`{law}`, {label}", runs[(runs["law"] == law) & (variant == label)]))
    return out


def per_law(labelled) -> tuple[list[str], dict[str, dict[str, float]]]:
    """The table over every run of each law or variant, and its numbers."""
    lines = [
        "| law | runs | not ok | tracking | max\\|e\\| [rad] median [p5–p95] | "
        "HF fraction median [p5–p95] | TV [N m/s] median | peak \\|u\\| [N m] median |",
        "|---|---|---|---|---|---|---|---|",
    ]
    numbers = {}
    for label, rows in labelled:
        ok = rows[rows["status"] == "ok"]
        tracking = int((rows["verdict"] == "tracking").sum())
        err, hf = ok["max_error"].to_numpy(float), ok["hf_fraction"].to_numpy(float)
        numbers[label] = {
            "p95": float(np.nanpercentile(err, 95)) if err.size else math.nan,
            "median": float(np.nanmedian(err)) if err.size else math.nan,
            "hf": float(np.nanmedian(hf)) if hf.size else math.nan,
            "failures": len(rows) - len(ok),
            "tracking": tracking / max(len(rows), 1),
        }
        lines.append(
            f"| {label} | {len(rows)} | {len(rows) - len(ok)} | {tracking / len(rows):.0%} | "
            f"{spread(err)} | {spread(hf)} | {g(float(np.nanmedian(ok['tv_per_s'])))} | "
            f"{g(float(np.nanmedian(ok['peak_abs_u'])))} |"
        )
    return lines, numbers


def per_rate(study: tsmc.Study) -> list[str]:
    """max|e| and HF fraction per law and control rate."""
    rates = sorted(study.runs["control_rate"].unique())
    lines = [
        "| law | " + " | ".join(f"{r:g} Hz: max\\|e\\| [rad]; HF" for r in rates) + " |",
        "|---" * (len(rates) + 1) + "|",
    ]
    for law in study.laws:
        cells = []
        for rate in rates:
            rows = study.runs[(study.runs["law"] == law) & (study.runs["control_rate"] == rate)]
            ok = rows[rows["status"] == "ok"]
            failed = len(rows) - len(ok)
            cell = f"{spread(ok['max_error'])}; {g(float(np.nanmedian(ok['hf_fraction'])))}"
            cells.append(cell + (f" ({failed} not ok)" if failed else ""))
        lines.append(f"| `{law}` | " + " | ".join(cells) + " |")
    return lines


def sensitivity(study: tsmc.Study) -> list[str]:
    """Spearman rank correlation of max|e| with each drawn parameter, per law."""
    runs = study.runs
    drawn = [c for c in runs.attrs.get("perturb", []) if c in runs]
    lines = [
        "| law | " + " | ".join(f"`{c}`" for c in drawn) + " |",
        "|---" * (len(drawn) + 1) + "|",
    ]
    for law in study.laws:
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        cells = [g(float(ok[c].corr(ok["max_error"], method="spearman"))) for c in drawn]
        lines.append(f"| `{law}` | " + " | ".join(cells) + " |")
    return lines


def variants(explicit: tsmc.Study, implicit: tsmc.Study) -> list[str]:
    """The implicit variants against the explicit law, run for run (the same draws)."""
    key = ["law", "control_rate", "sample"]
    base = explicit.runs[explicit.runs["status"] == "ok"].set_index(key)
    lines = [
        "| law | discretization | control rate [Hz] | runs (not ok) | max\\|e\\| [rad] "
        "median [p5–p95] | HF median | max\\|e\\| / explicit, same draw: median |",
        "|---|---|---|---|---|---|---|",
    ]
    for law in implicit.laws:
        for rate in sorted(implicit.runs["control_rate"].unique()):
            rows = explicit.runs[
                (explicit.runs["law"] == law) & (explicit.runs["control_rate"] == rate)
            ]
            ok = rows[rows["status"] == "ok"]
            lines.append(
                f"| `{law}` | explicit | {rate:g} | {len(rows)} ({len(rows) - len(ok)}) | "
                f"{spread(ok['max_error'])} | {g(float(np.nanmedian(ok['hf_fraction'])))} | 1 |"
            )
            runs, variant = implicit.runs, variant_of(implicit.runs)
            for label in VARIANT_LABELS:
                chosen = variant == label
                rows = runs[(runs["law"] == law) & (runs["control_rate"] == rate) & chosen]
                ok = rows[rows["status"] == "ok"]
                paired = ok.set_index(key)["max_error"] / base["max_error"]
                lines.append(
                    f"| `{law}` | {label} | {rate:g} | {len(rows)} ({len(rows) - len(ok)}) | "
                    f"{spread(ok['max_error'])} | {g(float(np.nanmedian(ok['hf_fraction'])))} | "
                    f"{g(float(np.nanmedian(paired.dropna())))} |"
                )
    return lines


def verdict(numbers: dict[str, dict[str, float]], smooth: float = 0.1) -> list[str]:
    """Which laws hold up: the most accurate, the smoothest, and those no other law beats."""
    laws = list(numbers)
    accurate = min(laws, key=lambda law: numbers[law]["p95"])
    smoothest = min(laws, key=lambda law: numbers[law]["hf"])
    front = [
        law
        for law in laws
        if not any(
            numbers[o]["p95"] < numbers[law]["p95"] and numbers[o]["hf"] < numbers[law]["hf"]
            for o in laws
            if o != law
        )
    ]
    smooth_laws = [law for law in laws if numbers[law]["hf"] <= smooth]
    best_smooth = min(smooth_laws, key=lambda law: numbers[law]["p95"]) if smooth_laws else None
    n = numbers
    text = [
        f"* **Most accurate across every draw and rate** (lowest 95th percentile of the worst "
        f"joint's max|e|): {accurate}, {g(n[accurate]['p95'])} rad, with a median HF "
        f"fraction of {g(n[accurate]['hf'])}.",
        f"* **Smoothest** (lowest median HF fraction): {smoothest}, "
        f"{g(n[smoothest]['hf'])}, at a 95th percentile of {g(n[smoothest]['p95'])} rad.",
    ]
    if best_smooth is not None:
        text.append(
            f"* **Accurate and smooth** (the lowest 95th percentile among the laws whose median "
            f"HF fraction is at most {smooth:g}): {best_smooth}, {g(n[best_smooth]['p95'])} "
            f"rad, HF {g(n[best_smooth]['hf'])}."
        )
    text.append(
        "* **No other law is both more accurate (95th percentile) and smoother (median HF)** "
        "than: " + "; ".join(front) + "."
    )
    failing = [law for law in laws if n[law]["failures"]]
    text.append(
        "* **Runs that did not end normally:** "
        + (
            "; ".join(f"{law} {n[law]['failures']}" for law in failing)
            if failing
            else "none, for any law."
        )
    )
    return text


INTRO = """# Robustness: every law under model error, at three controller rates

The paper shows each law once, on its nominal model. This page runs the paper's Example 1
(`paper-3dof`: its disturbance, gravity unknown to the controller) {runs} times: each of the
{n_laws} laws at {rates} Hz, {samples} draws each of a model the controller does
not know: **each link's mass and inertia ×U(0.8, 1.2), drawn per link**, and **a payload of
U(0, 2) kg at the tip** (1 m along joint3's x axis). The draws are paired: sample i has the same
links and payload for every law and rate, so the laws are compared on the same plants. Runs
last {duration} s; max|e| is over t ≥ 2 s. The implicit and implicit + TDE variants of
`theorem2` and `barrier` (docs/discretization.md) run on the same draws. This page is
regenerated by `python docs/robustness.py` from the specs in `examples/studies/`; its runs
took {cpu:.0f} s of simulation on this machine (the sum of their wall times).

"""

HOWTO = """
## Run it yourself, here or on a cluster

```bash
pip install 'pin-tsmc[sweep]'
tsmc sweep examples/studies/robustness.toml --out robustness-study
```

The command prints a progress bar (runs done, not ok, time left), then a table per law and
grid point, and writes `runs.parquet` (one row per run: the settings, the drawn values, the
status, every measure of the worst joint and of each joint), `summary.csv`, `spec.json` and
`figures/`. Run the same command again to resume: the runs already in the directory are not
made again, and a spec that changed is refused rather than mixed in. In Python:
`tsmc.sweep(**tsmc.load_spec("examples/studies/robustness.toml"), out="robustness-study")`,
then `study.runs` (a pandas DataFrame) and `study.summary("max_error")`.

On a cluster, the same spec runs on Dask without a change: start a scheduler and workers (the
workers need tsmc installed), and point the command at the scheduler:

```bash
dask scheduler --host 10.0.0.1 --port 8786          # on one machine
dask worker tcp://10.0.0.1:8786 --nworkers 8 --nthreads 1   # on each machine
tsmc sweep examples/studies/robustness.toml --scheduler tcp://10.0.0.1:8786
```

`dask-jobqueue` (SLURM, PBS) and `dask-kubernetes` start the same scheduler and workers from a
batch system or a Kubernetes cluster; pass their address, or their `Client` as
`tsmc.sweep(..., executor=client)`. The table is the same to the bit on one core, on local
processes and on a cluster
(`tests/test_study.py::test_every_executor_gives_the_same_rows_to_the_bit`,
`tests/test_study.py::test_a_scheduler_and_two_workers_started_by_hand_give_the_same_rows`),
and an interrupted study loses none of the runs it had written
(`tests/test_cli_sweep.py::test_sigint_to_a_sweep_exits_130_keeps_what_finished_and_the_rerun_completes_it`).
"""


def main(argv=None) -> int:
    """Run the studies and write docs/robustness.md (or ``--out DIR/robustness.md``)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, help="a directory for the page and its figures")
    parser.add_argument("--studies", type=Path, help="where the studies are kept (resumed)")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler")
    args = parser.parse_args(argv)
    out = args.out or HERE
    scratch = tempfile.TemporaryDirectory() if args.quick and args.studies is None else None
    studies = (
        Path(scratch.name) if scratch else (args.studies or HERE.parent / "build" / "robustness")
    )
    executor = args.scheduler or "processes"
    explicit = run(EXPLICIT, studies, args.quick, executor, args.workers)
    implicit = run(VARIANTS, studies, args.quick, executor, args.workers)
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    variant = implicit.runs.assign(law=implicit.runs["law"] + ", " + variant_of(implicit.runs))
    every = pd.concat([explicit.runs, variant], ignore_index=True)
    every.attrs = dict(explicit.runs.attrs)
    study_scatter(every, path=figures / "robustness_scatter.png")
    study_boxplot(
        explicit.runs, "max_error", by="control_rate", path=figures / "robustness_max_error.png"
    )
    study_boxplot(
        explicit.runs, "hf_fraction", by="control_rate", path=figures / "robustness_hf.png"
    )
    table, numbers = per_law(groups(explicit, implicit))
    runs = len(explicit.runs) + len(implicit.runs)
    cpu = float(explicit.runs["wall_time"].sum() + implicit.runs["wall_time"].sum())
    spec = explicit.spec
    lines = [
        INTRO.format(
            runs=runs,
            n_laws=len(explicit.laws),
            rates=", ".join(f"{r:g}" for r in sorted(explicit.runs["control_rate"].unique())),
            samples=spec["samples"],
            duration=g(spec["duration"] or tsmc.scenario(spec["scenario"]["name"]).duration),
            cpu=cpu,
        ),
        "## Which law holds up\n",
        *verdict(numbers),
        "",
        "![every run: worst max|e| against HF fraction, one colour per law]"
        "(figures/robustness_scatter.png)",
        "",
        "## Every law and variant, all draws and rates pooled\n",
        "*tracking*: max|e| within 0.01 rad over t ≥ 2 s (the scenario's `tracking_tol`). "
        "*HF fraction*: the share of the control signal's energy above 50 Hz, worst joint "
        "(0: smooth, 1: all chattering).\n",
        *table,
        "",
        "## By controller rate\n",
        "Median [5th–95th percentile] of the worst joint's max|e|, then the median HF fraction.\n",
        *per_rate(explicit),
        "",
        "![max|e| per law and rate](figures/robustness_max_error.png)",
        "",
        "![HF fraction per law and rate](figures/robustness_hf.png)",
        "",
        "## What hurts each law\n",
        "Spearman rank correlation of the worst joint's max|e| with each drawn parameter (over a "
        "law's runs that ended normally, every rate): near +1, a heavier link or payload means a "
        "larger error; near 0, the law does not notice it.\n",
        *sensitivity(explicit),
        "",
        "## The sampled-data variants (docs/discretization.md)\n",
        "The implicit (backward Euler) discretization, alone and with time-delay estimation, "
        "of `theorem2` and `barrier`, on the same draws; the last column divides each run's "
        "max|e| by the explicit law's on the same draw and rate.\n",
        *variants(explicit, implicit),
        HOWTO,
    ]
    page = out / "robustness.md"
    page.write_text("\n".join(lines))
    print(f"wrote {page}")
    if scratch is not None:
        scratch.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
