"""A pool of forked worker processes that an interrupt stops at once.

The ``tsmc run`` command runs its laws here, and :func:`tsmc.sweep` (``executor="processes"``)
its runs, one job each. Workers are made by ``fork``, so a job can reach what the parent holds
(scenarios with closures, which do not pickle) through module globals set before the pool
starts. A Ctrl-C in the parent, or a job that raises, terminates every worker rather than
waiting for the jobs they have begun.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

__all__ = ["can_fork", "in_parallel", "stop_workers", "worker_count"]


def can_fork() -> bool:
    """Whether this platform can start workers by ``fork`` (not on Windows)."""
    return "fork" in multiprocessing.get_all_start_methods()


def worker_count(tasks: int) -> int:
    """How many processes to use for ``tasks`` independent jobs (1: run them here)."""
    if tasks < 2 or not can_fork():
        return 1
    return max(1, min(tasks, os.cpu_count() or 1))


def in_parallel(
    job: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int | None = None,
    salvage: Callable[[Any, Any], None] | None = None,
) -> Iterator[tuple[Any, Any]]:
    """Yield ``(item, job(item))`` as they complete, in child processes made by fork.

    Args:
        job: a module-level function of one item.
        items: the items, one job each.
        workers: the number of processes; None: :func:`worker_count` of the items.
        salvage: called as ``salvage(item, result)``, once the workers are stopped, for
            every job that had finished but was not yielded when the pool was interrupted,
            a job failed (a worker died: ``BrokenProcessPool``) or the consumer stopped.
    """
    context = multiprocessing.get_context("fork")
    before = set(multiprocessing.active_children())
    workers = worker_count(len(items)) if workers is None else max(1, int(workers))
    # A SIGINT that lands inside os.fork()'s hooks is swallowed by Python ("Exception
    # ignored in ... _releaseLock"): hold it while the workers are forked, deliver it after.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_unblock_sigint
        )
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        raise
    futures: dict[Any, Any] = {}
    yielded: set[Any] = set()
    try:
        try:
            futures = {pool.submit(job, item): item for item in items}
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)  # a held SIGINT is raised here
        pending = set(futures)
        while pending:
            # Wait in short slices, not in one blocking wait: a SIGINT the kernel hands to
            # another thread of this process (any thread not blocking it may get it) only sets
            # Python's flag, and the main thread acts on it when it next runs Python code. A
            # lock wait without a timeout would hold it there until the jobs end.
            done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            for future in done:
                result = future.result()
                yielded.add(future)
                yield futures[future], result
    except BaseException:
        # Interrupted (or a job failed, or the consumer stopped): stop the workers now. A
        # SIGINT sent to this process alone never reaches them, and waiting would finish
        # every job they have begun.
        stop_workers(pool, set(multiprocessing.active_children()) - before)
        if salvage is not None:  # what finished meanwhile is handed over, not lost
            for future, item in futures.items():
                if future in yielded or not future.done() or future.cancelled():
                    continue
                if future.exception() is None:
                    salvage(item, future.result())
        raise
    pool.shutdown(wait=True)


def stop_workers(
    pool: ProcessPoolExecutor, workers: Iterable[multiprocessing.process.BaseProcess]
) -> None:
    """Terminate the pool's worker processes, abandoning their jobs, and release the pool.

    ``workers`` are the child processes started since the pool was made: the executor has
    no public way to reach its own before Python 3.14 (``terminate_workers``).
    """
    for process in workers:
        with contextlib.suppress(OSError, ValueError):
            process.terminate()
    # A worker that has not gone 5 s after SIGTERM is killed: the pool's shutdown waits for
    # every worker, and an interrupted command must end however its workers are doing.
    deadline = time.monotonic() + 5.0
    for process in workers:
        with contextlib.suppress(OSError, ValueError, AssertionError):
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(1.0)
    pool.shutdown(wait=True, cancel_futures=True)


def _unblock_sigint() -> None:
    """In a worker: take Ctrl-C again (the fork inherited the parent's blocked mask)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
