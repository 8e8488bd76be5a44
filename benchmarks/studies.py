"""What a study costs beyond its runs: per-worker overhead, scaling with workers, memory.

Measured side by side in one run (interleaved rounds, this machine being shared):

* **overhead**: ``tsmc.sweep`` with ``executor="processes", workers=1`` over 16 short runs of
  ``paper-3dof`` (0.5 s and 2 s simulated) against the same 16 runs called with ``simulate``
  in a loop in this process (issue 13's target: at most 1.1×, per worker);
* **scaling**: the wall time of 16 runs of 2 s of ``paper-3dof`` with one worker over that with
  two, on ``"processes"`` and on a local Dask cluster (a ``dask.distributed.Client`` made
  beforehand, so the cluster's start is not counted; target: at least 1.7× on 2 cores);
* **memory**: the Python memory a finished study keeps per run (``tracemalloc``, a serial
  study of 8 and of 32 runs): its rows, not its time series;
* **tuning overhead**: ``tsmc.tune`` over the same runs made as sweeps, one per trial (the
  tuning layer's own cost; issue 28's target: at most 1.1×) and as one sweep of every trial's
  gains (what making the trials one at a time costs besides; needs the ``tune`` extra).

Run by ``python -m benchmarks`` when the ``sweep`` extra is installed.
"""

from __future__ import annotations

import contextlib
import gc
import time
import tracemalloc
import warnings

import tsmc

from .timing import Ratio


def available() -> bool:
    """Whether the ``sweep`` extra is installed (the tables are left out without it)."""
    try:
        import dask.distributed  # noqa: F401
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def _study(scenario: str, runs: int, duration: float, **kwargs) -> float:
    """Seconds for a study of ``runs`` runs of ``theorem2`` (draws of the mass scale)."""
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tsmc.sweep(
            scenario,
            "theorem2",
            samples=runs,
            perturb={"mass_scale": ("uniform", 0.8, 1.2)},
            duration=duration,
            **kwargs,
        )
    return time.perf_counter() - start


def _loop(scenario: str, runs: int, duration: float) -> float:
    """Seconds for the same runs called with ``simulate`` one after the other, here."""
    from tsmc.study import draws

    sc = tsmc.scenario(scenario)
    perturb = {"mass_scale": ("uniform", 0.8, 1.2)}
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(runs):
            drawn = draws(perturb, seed=0, sample=i)
            run = sc.with_options(**drawn, duration=duration, window_start=duration / 2)
            tsmc.simulate(run, "theorem2")
    return time.perf_counter() - start


def overhead(runs: int = 16, duration: float = 0.5, repeat: int = 3) -> Ratio:
    """A one-worker ``"processes"`` study over the same runs in a loop of ``simulate``."""
    _loop("paper-3dof", 1, duration)  # warm: the compiled step, the robot's file
    study, loop, ratios = [], [], []
    for _ in range(repeat):
        a = _study("paper-3dof", runs, duration, executor="processes", workers=1)
        b = _loop("paper-3dof", runs, duration)
        study.append(a)
        loop.append(b)
        ratios.append(a / b)
    return Ratio.of(ratios, study, loop)


def tuning_available() -> bool:
    """Whether the ``tune`` extra (optuna) is installed too."""
    try:
        import optuna  # noqa: F401
    except ImportError:
        return False
    return available()


def tuning_overhead(
    trials: int = 6, samples: int = 8, duration: float = 4.0, repeat: int = 3, workers: int = 2
) -> dict[str, Ratio]:
    """A tuning's wall time over the same runs made as sweeps, side by side.

    A tuning of ``theorem2``'s λ on paper-3dof (``trials`` trials of ``samples`` draws of
    ``duration`` seconds, ``workers`` forked processes, its journal and studies on disk)
    against, in each round, the same runs made (a) as one sweep per trial, one after the
    other, with the same λ values and draws: what the tuning layer itself adds (the sampler,
    the journal, the scoring; issue 28's target: at most 1.1×); and (b) as one sweep of every
    λ value: what making the trials one at a time costs besides (a pool forked per trial,
    and its workers idle while the trial's last runs finish).
    """
    import tempfile
    from pathlib import Path

    from tsmc.studies.tuning import tune

    perturb = {"mass_scale": ("uniform", 0.8, 1.2)}
    common = {"samples": samples, "perturb": perturb, "duration": duration, "seed": 0}
    sweep = {"executor": "processes", "workers": workers, **common}
    costs: dict[str, list[float]] = {"tune": [], "per trial": [], "one sweep": []}
    with warnings.catch_warnings(), tempfile.TemporaryDirectory() as scratch:
        warnings.simplefilter("ignore")
        tsmc.sweep("paper-3dof", "theorem2", executor="serial", **{**common, "samples": 1})
        for k in range(repeat):
            where = Path(scratch) / str(k)
            start = time.perf_counter()
            tuning = tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, trials=trials,
                          out=where / "tune", **sweep)  # fmt: skip
            costs["tune"].append(time.perf_counter() - start)
            values = tuning.trials["lam"].tolist()
            start = time.perf_counter()
            for i, lam in enumerate(values):
                tsmc.sweep("paper-3dof", "theorem2", grid={"lam": [lam]},
                           out=where / "trials" / str(i), **sweep)  # fmt: skip
            costs["per trial"].append(time.perf_counter() - start)
            start = time.perf_counter()
            tsmc.sweep("paper-3dof", "theorem2", grid={"lam": values}, out=where / "one",
                       **sweep)  # fmt: skip
            costs["one sweep"].append(time.perf_counter() - start)
    tuned = costs["tune"]
    return {
        name: Ratio.of([a / b for a, b in zip(tuned, costs[name], strict=True)], tuned, costs[name])
        for name in ("per trial", "one sweep")
    }


@contextlib.contextmanager
def _client(workers: int):
    from dask.distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def _warm_worker() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tsmc.simulate(tsmc.scenario("paper-3dof"), "theorem2", duration=0.05)


def _warm(client) -> None:
    """Every worker warm: tsmc imported, the compiled step loaded from numba's cache.

    Forked processes inherit that; a small warm-up study may miss one of the workers.
    """
    client.run(_warm_worker)
    _study("paper-3dof", 2, 0.1, executor=client)


def scaling(runs: int = 16, duration: float = 2.0, repeat: int = 2) -> dict[str, Ratio]:
    """Wall time with one worker over wall time with two, per executor."""
    out = {}
    for name in ("processes", "dask"):
        one, two, ratios = [], [], []
        for _ in range(repeat):
            if name == "processes":
                a = _study("paper-3dof", runs, duration, executor="processes", workers=1)
                b = _study("paper-3dof", runs, duration, executor="processes", workers=2)
            else:
                with _client(1) as client:
                    _warm(client)
                    a = _study("paper-3dof", runs, duration, executor=client)
                with _client(2) as client:
                    _warm(client)
                    b = _study("paper-3dof", runs, duration, executor=client)
            one.append(a)
            two.append(b)
            ratios.append(a / b)
        out[name] = Ratio.of(ratios, one, two)
    return out


def memory(sizes: tuple[int, ...] = (8, 32), duration: float = 0.2) -> dict[int, float]:
    """Bytes of Python memory a finished serial study keeps, per run, for each size."""
    out = {}
    _study("paper-3dof", 1, duration, executor="serial")  # imports and caches first
    for runs in sizes:
        gc.collect()
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            study = tsmc.sweep(
                "paper-3dof",
                "theorem2",
                samples=runs,
                perturb={"mass_scale": ("uniform", 0.8, 1.2)},
                duration=duration,
                executor="serial",
            )
        gc.collect()
        kept = tracemalloc.get_traced_memory()[0] - before
        tracemalloc.stop()
        out[runs] = kept / runs
        del study
    return out


def table(
    over: dict[float, Ratio],
    scale: dict[str, Ratio],
    mem: dict[int, float],
    runs: int = 16,
    long: float = 2.0,
) -> list[str]:
    """Markdown lines for ``python -m benchmarks``.

    ``over``: :func:`overhead` per run duration [s]; ``scale``: :func:`scaling` of ``runs``
    runs of ``long`` seconds; ``mem``: :func:`memory`.
    """
    lines = [
        f"### Studies: a one-worker study / the same {runs} runs of `simulate` in a loop "
        "(paper-3dof, median [10–90 %])",
        "",
        "A study's own cost is about fixed: forking its worker and stopping it, and building the "
        "table (tens of ms); per run it adds one task. The shorter the runs, the larger its "
        "share.",
        "",
        "| each run | ratio | study [s] | loop [s] | study − loop [ms] |",
        "|---|---|---|---|---|",
    ]
    for duration, r in over.items():
        lines.append(
            f"| {duration:g} s simulated | {r.cell()} | {r.a_us / 1e6:.2f} | "
            f"{r.b_us / 1e6:.2f} | {(r.a_us - r.b_us) / 1e3:.0f} |"
        )
    lines += [
        "",
        f"### Studies: one worker / two workers, {runs} runs of {long:g} s of paper-3dof "
        "(speed-up, median [10–90 %])",
        "",
        "| executor | speed-up | one worker [s] | two workers [s] |",
        "|---|---|---|---|",
    ]
    for name, r in scale.items():
        lines.append(f"| `{name}` | {r.cell()} | {r.a_us / 1e6:.1f} | {r.b_us / 1e6:.1f} |")
    lines += [
        "",
        "### Studies: Python memory kept per run by a finished study (tracemalloc)",
        "",
        "| runs | kept per run [kB] |",
        "|---|---|",
    ]
    for runs, per_run in mem.items():
        lines.append(f"| {runs} | {per_run / 1e3:.1f} |")
    lines.append("")
    return lines
