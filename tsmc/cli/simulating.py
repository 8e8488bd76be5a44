"""The runs of ``tsmc run``: every law on the scenario, one law per forked worker process.

The laws are independent, and a run of every law is the main job: with more than one core,
each law runs in a worker (the progress bar then advances law by law); else they run here,
one after the other, the bar advancing every 500 steps.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..exceptions import TsmcError, TsmcWarning
from ..simulation.loop import SimulationResult, simulate
from ..studies.pool import in_parallel, worker_count
from .notices import show_once

if TYPE_CHECKING:
    from tqdm import tqdm

    from ..simulation import Scenario

JOB: dict = {}
"""The work of one child process, inherited through fork (scenarios hold closures, which do
not pickle): set just before the pool starts, cleared after."""


def workers(tasks: int) -> int:
    """How many processes to use for ``tasks`` independent jobs (1: run them here)."""
    return worker_count(tasks)


def in_workers(job: Callable[[Any], Any], items: Sequence) -> Iterator[tuple[Any, Any]]:
    """Yield ``(item, job(item))`` as they complete, in forked worker processes."""
    return in_parallel(job, items, workers=workers(len(items)))


def preflight(sc: Scenario, laws: Iterable[str], rate: float, options: dict) -> None:
    """One control period of every law, here, before the runs.

    Their warnings (a plant that needs many substeps, stiff joints, a controller's own) are
    printed now rather than when a worker finishes its law, and a bad option or gain fails
    before any long work starts.
    """
    one_period = sc.with_options(window_start=0.0)  # (its own window: not the run's to warn of)
    for law in laws:
        simulate(one_period, law, duration=1.0 / rate, control_rate=rate, **options)


def _progress_bar(total: int, quiet: bool) -> tqdm | None:
    """The progress bar of ``total`` steps on stderr (None if ``quiet``)."""
    if quiet:
        return None
    from tqdm import tqdm

    tqdm.monitor_interval = 0  # no monitor thread: the laws run in forked processes
    return tqdm(
        total=total,
        unit="step",
        unit_scale=True,
        leave=False,
        file=sys.stderr,
        disable=None,  # off when stderr is not a terminal
    )


def simulate_all(
    sc: Scenario,
    laws: Sequence[str],
    duration: float,
    rate: float,
    quiet: bool,
    options: dict | None = None,
) -> dict[str, SimulationResult]:
    """Every law's run on ``sc``, by law in the order of ``laws``.

    In worker processes if :func:`workers` gives more than one, else here; with a progress
    bar unless ``quiet``. ``options`` are the controller options given (passed to simulate).
    """
    options = options or {}
    steps = round(duration * rate)
    bar = _progress_bar(steps * len(laws), quiet)
    try:
        if workers(len(laws)) > 1:
            if bar is not None:
                bar.set_description(f"{sc.name}: {len(laws)} laws")
            JOB.update(scenario=sc, duration=duration, rate=rate, options=options)
            return _simulate_in_workers(laws, steps, bar)
        return _simulate_here(sc, laws, duration, rate, options, bar)
    finally:
        if bar is not None:
            bar.close()
        JOB.clear()


def _simulate_in_workers(
    laws: Sequence[str], steps: int, bar: tqdm | None
) -> dict[str, SimulationResult]:
    """The runs of :data:`JOB`, one law per worker; their warnings printed here, once each."""
    results = {}
    for law, (result, raised) in in_workers(_simulate_job, laws):
        results[law] = result
        for text in raised:
            show_once(text, TsmcWarning, "", 0)
        if bar is not None:
            bar.update(steps)
    return {law: results[law] for law in laws}


def _simulate_here(
    sc: Scenario,
    laws: Sequence[str],
    duration: float,
    rate: float,
    options: dict,
    bar: tqdm | None,
) -> dict[str, SimulationResult]:
    """The runs one after the other in this process, the bar advancing every 500 steps."""
    steps = round(duration * rate)
    results = {}
    for law in laws:
        if bar is not None:
            bar.set_description(f"{sc.name}: {law}")
        done = [0]

        def progress(k: int, n: int, done: list[int] = done) -> None:
            if k - done[0] >= 500 or k == n:
                bar.update(k - done[0])
                done[0] = k

        results[law] = simulate(
            sc,
            law,
            duration=duration,
            control_rate=rate,
            progress=progress if bar is not None else None,
            **options,
        )
        if bar is not None:
            bar.update(steps - done[0])
    return results


def _simulate_job(law: str) -> tuple[SimulationResult, list[str]]:
    """One law's run in a worker, and the warnings it raised (the parent prints them once)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(
                JOB["scenario"],
                law,
                duration=JOB["duration"],
                control_rate=JOB["rate"],
                **JOB["options"],
            )
        return result, [str(w.message) for w in caught]
    except TsmcError as exc:
        # The subclasses take several arguments and do not unpickle: the parent would see a
        # broken pool. The message crosses the process boundary as a plain TsmcError.
        raise TsmcError(str(exc)) from None
