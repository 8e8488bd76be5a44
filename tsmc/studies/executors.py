"""Where a study's runs run: here, in forked local processes or on a dask cluster.

Every run is its own task, on every executor: a finished run reaches the parent (and, with
out=, the directory) at once, whatever then happens to the study. A pool's task costs well
under a millisecond, a run tens of milliseconds at least (benchmarks/studies.py: overhead).
A run that raises is a row (``status="error"``); a run that kills the process running it
(again, when made alone) is a row of ``status="crashed"``, and the study goes on.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import multiprocessing
import os
import time
import warnings
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..exceptions import MissingExtraError, StudyError, StudySpecError, TsmcError
from ..simulation.loop import Scenario, SimulationResult, simulate
from .plan import _Run, _scenario_of
from .spec import _law_name
from .table import _JOINTS, _joints, _measures

if TYPE_CHECKING:
    from .spec import _Arguments

Row = tuple[dict[str, Any], SimulationResult | None]
"""A run's row, and its result if the run is kept (``keep=``), else None."""

Rows = Generator[Row, None, None]
"""The rows of an executor, as its runs finish (closed: the executor stops)."""

_Executor = Callable[[list[_Run], list[Row]], Rows]
"""An executor: ``(runs, late) -> rows``; rows that finished after it was stopped go to late."""

# The study a forked worker runs, inherited from the parent (scenarios hold closures): set
# just before the pool starts, cleared after. "started" is shared memory: which runs a
# worker began, so that a dead worker's run can be told from the runs it did not touch.
_FORKED: dict[str, Any] = {}
# Scenarios a dask worker has received, by reference: built or unpickled once per process.
_RECEIVED: dict[tuple[str, str], Scenario] = {}


# --- one run ---------------------------------------------------------------------------------


def _execute(run: _Run, sc: Scenario) -> Row:
    """One run, here: its row (a raised exception is a row too) and its result if kept."""
    start = time.perf_counter()
    result = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = simulate(_scenario_of(run, sc), run.law, **run.options, **run.gains)
        except Exception as exc:  # a run that raises is a row, never the end of the study
            failure = f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - start
    row: dict[str, Any] = {
        "law": _law_name(run.law),
        "point": run.point,
        "sample": run.sample,
        **run.columns,
    }
    if result is None:
        row.update(status="error", message=failure, verdict="error")
    else:
        row.update(status=result.status, message=result.message, verdict=result.verdict)
        row.update(_measures(result))
        row[_JOINTS] = _joints(result)  # (not a column: the study takes it out, for units)
    row["wall_time"] = wall
    row["warnings"] = "; ".join(dict.fromkeys(str(w.message) for w in caught))
    return row, result if run.keep else None


def _crashed(run: _Run, how: str) -> Row:
    """The row of a run that killed the process running it, every time it was tried."""
    row: dict[str, Any] = {
        "law": _law_name(run.law),
        "point": run.point,
        "sample": run.sample,
        **run.columns,
        "status": "crashed",
        "message": how,
        "verdict": "error",
        "wall_time": math.nan,
        "warnings": "",
    }
    return row, None


# --- the executor of a study -----------------------------------------------------------------


def _executor(args: _Arguments, stack: contextlib.ExitStack) -> _Executor:
    """The executor ``args.executor`` names, ready: a dask cluster reached (closed by ``stack``).

    Everything that can fail before a run is made fails here: the scenario pickled for dask,
    the cluster reached (before the caller writes its directory).
    """
    sc = args.scenario
    if args.executor == "serial":
        return lambda runs, late: _serial(runs, sc)
    if args.executor == "processes":
        workers = args.workers or os.cpu_count() or 1
        return lambda runs, late: _processes(runs, sc, workers, late)
    reference = ("name", args.name) if args.name is not None else ("pickle", _pickled(sc))
    cluster = _connect(args.executor, args.workers)
    stack.callback(cluster.close)
    return lambda runs, late: _dask(runs, cluster.client, reference, late)


def _serial(runs: Sequence[_Run], sc: Scenario) -> Rows:
    """The runs here, one after the other."""
    for run in runs:
        yield _execute(run, sc)


# --- forked local processes ------------------------------------------------------------------


def _forked_run(index: int) -> Row:
    """Run ``index`` of the study :data:`_FORKED` holds, in a forked worker."""
    _FORKED["started"][index] = 1
    return _execute(_FORKED["runs"][index], _FORKED["scenario"])


def _processes(runs: list[_Run], sc: Scenario, workers: int, late: list[Row]) -> Rows:
    """The runs in forked workers, one task each; a worker's death is survived.

    After a worker dies, the runs it and the others had begun are made again one at a time,
    each in a fresh worker: a run that kills its worker again is a ``crashed`` row, and the
    rest of the study goes on. Rows that finished when the study is stopped (Ctrl-C, or the
    consumer stopping) go to ``late``: the caller writes them.
    """
    from concurrent.futures.process import BrokenProcessPool

    from .pool import can_fork, in_parallel

    if not can_fork():
        yield from _serial(runs, sc)
        return
    _warm_up(sc, runs)
    started = multiprocessing.get_context("fork").RawArray("b", len(runs))
    _FORKED.update(scenario=sc, runs=runs, started=started)
    todo = list(range(len(runs)))
    try:
        while todo:
            received: set[int] = set()
            salvaged: list[tuple[int, Row]] = []

            def salvage(index: int, row: Row, salvaged: list[tuple[int, Row]] = salvaged) -> None:
                salvaged.append((index, row))

            pool = in_parallel(_forked_run, todo, min(workers, len(todo)), salvage=salvage)
            try:
                with contextlib.closing(pool):
                    for index, row in pool:
                        received.add(index)
                        yield row
                todo = []
            except BrokenProcessPool:
                for index, row in salvaged:
                    received.add(index)
                    yield row
                unfinished = [i for i in todo if i not in received]
                suspects = [i for i in unfinished if started[i]]
                for index in suspects:
                    yield _alone(index, runs[index])
                todo = [i for i in unfinished if not started[i]]
            except BaseException:
                late.extend(row for _, row in salvaged)
                raise
    except TsmcError:
        raise
    except Exception as exc:
        raise StudyError(
            f"the worker processes failed ({type(exc).__name__}: {exc}); the runs finished so "
            "far are kept (with out=, the same call resumes)"
        ) from exc
    finally:
        _FORKED.clear()


def _alone(index: int, run: _Run) -> Row:
    """A run that was under way when a worker died, again, alone in a fresh worker."""
    from concurrent.futures.process import BrokenProcessPool

    from .pool import in_parallel

    try:
        with contextlib.closing(in_parallel(_forked_run, [index], 1)) as pool:
            for _, row in pool:
                return row
    except BrokenProcessPool:
        pass
    return _crashed(
        run,
        "the run killed the worker process running it, twice (os._exit, a fatal signal or a "
        "crash in compiled code); the study went on without it",
    )


def _warm_up(sc: Scenario, runs: list[_Run]) -> None:
    """One control period of each law here, so that forked workers inherit compiled steps."""
    seen = set()
    for run in runs:
        if run.key[0] in seen:
            continue
        seen.add(run.key[0])
        with warnings.catch_warnings(), contextlib.suppress(Exception):
            warnings.simplefilter("ignore")
            short = _scenario_of(run, sc)
            simulate(short.with_options(duration=1.0 / short.control_rate), run.law)


# --- a dask cluster --------------------------------------------------------------------------


@dataclass
class _Cluster:
    """A dask client to run a study on, and what to close after it (what sweep started)."""

    client: Any
    cluster: Any = None
    ours: bool = False

    def close(self) -> None:
        """Close the client and the cluster that sweep started (a user's client stays open)."""
        with contextlib.suppress(Exception):
            if self.ours:
                self.client.close()
        with contextlib.suppress(Exception):
            if self.cluster is not None:
                self.cluster.close()


def _connect(executor: Any, workers: int | None) -> _Cluster:
    """The dask executor's client: the user's, a new local cluster's, or a scheduler's."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor='dask')") from None
    if isinstance(executor, Client):
        return _Cluster(executor)
    if executor == "dask":
        cluster = None
        try:
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            return _Cluster(Client(cluster), cluster, ours=True)
        except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close()
            raise StudyError(
                f"could not start a local dask cluster ({type(exc).__name__}: {exc})"
            ) from None
    try:
        return _Cluster(Client(executor), ours=True)
    except (OSError, TimeoutError, ValueError) as exc:
        raise StudySpecError(
            "executor",
            f"cannot reach a dask scheduler at {executor} ({type(exc).__name__}: {exc})",
        ) from None


def _pickled(sc: Scenario) -> bytes:
    """The scenario as cloudpickled bytes, for dask workers (a scenario not registered)."""
    try:
        import cloudpickle
    except ImportError:
        raise MissingExtraError("sweep", "tsmc.sweep(executor='dask')") from None
    try:
        return cloudpickle.dumps(sc)
    except Exception as exc:
        raise StudySpecError(
            "scenario",
            f"cannot be sent to dask workers: it does not pickle ({type(exc).__name__}: {exc})",
        ) from None


def _dask_run(kind: str, value: Any, run: _Run) -> Row:
    """One run on a dask worker; the scenario by name or as cloudpickled bytes."""
    key = (kind, value if kind == "name" else hashlib.sha256(value).hexdigest())
    sc = _RECEIVED.get(key)
    if sc is None:
        if kind == "name":
            from ..simulation.scenarios import scenario

            sc = scenario(value)
        else:
            import cloudpickle

            sc = cloudpickle.loads(value)
        _RECEIVED.clear()  # one study's scenario at a time
        _RECEIVED[key] = sc
    return _execute(run, sc)


def _the_bytes(data: bytes) -> bytes:
    """A dask task that is its argument: data the scheduler can make again if lost."""
    return data


def _dask(runs: list[_Run], client: Any, reference: tuple[str, Any], late: list[Row]) -> Rows:
    """The runs on a dask cluster, one task each.

    A scenario that is not registered goes as cloudpickled bytes inside a task of its own,
    which the scheduler makes again if the workers holding it die. A task whose worker dies
    is moved to another (``distributed.scheduler.allowed-failures`` times, dask's rule): a run
    that kills every worker it is given is a ``crashed`` row. Rows that finished when the
    study is stopped go to ``late``: the caller writes them.
    """
    from dask.distributed import as_completed

    try:
        from distributed.scheduler import KilledWorker
    except ImportError:  # pragma: no cover - older dask
        from distributed import KilledWorker

    kind, value = reference
    if kind == "pickle":
        value = client.submit(_the_bytes, value, pure=True)
    futures = {
        client.submit(_dask_run, kind, value, run, pure=False, retries=1): run for run in runs
    }
    yielded = set()
    try:
        for future in as_completed(futures):
            yielded.add(future)
            try:
                row = future.result()
            except KilledWorker as exc:
                row = _crashed(
                    futures[future],
                    f"the run killed every dask worker it was given ({exc}); the study went on "
                    "without it",
                )
            except Exception as exc:
                raise StudyError(
                    f"the dask cluster lost the study ({type(exc).__name__}: {exc}): its "
                    "scheduler or every worker gone? The runs finished so far are kept (with "
                    "out=, the same call resumes)"
                ) from exc
            yield row
            future.release()
    finally:
        for future in futures:  # stopped: what finished meanwhile is kept too
            if future not in yielded and future.status == "finished":
                with contextlib.suppress(Exception):
                    late.append(future.result(timeout=5))
        with contextlib.suppress(Exception):
            client.cancel([f for f in futures if not f.done()])
            if kind == "pickle":
                client.cancel(value)
