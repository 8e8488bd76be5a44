"""A pool of forked worker processes that an interrupt stops at once.

The ``tsmc run`` command runs its laws here, and :func:`tsmc.sweep` (``executor="processes"``)
its runs, one job each. Workers are made by ``fork``, so a job can reach what the parent holds
(scenarios with closures, which do not pickle) through module globals set before the pool
starts. A Ctrl-C in the parent (any exception there: the ``tsmc`` command raises one on
SIGTERM and SIGHUP too), or a job that raises, terminates every worker rather than waiting for
the jobs they have begun.

An interrupt never lands inside ``concurrent.futures``' own locking: a signal's exception
raised there (between acquiring the futures' locks and entering the block that releases them)
leaves a lock held, and the pool's shutdown then waits on it for ever (seen: a SIGTERM to
``tsmc sweep``, one run in a few dozen). While the parent waits on the pool, a handler that
goes through :func:`interrupt` (the ``tsmc`` command's, and the pool's own for SIGINT) only
records its exception, raised as soon as the wait has let go of its locks.

A worker takes SIGTERM and SIGHUP as a process without handlers does (it ends at once): it does
not inherit the parent's Python handlers of them, which would make it raise inside its job and
go on to the next one. What the parent ignores (``nohup``) it ignores too.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from types import FrameType
from typing import Any

__all__ = ["can_fork", "in_parallel", "interrupt", "stop_workers", "worker_count"]

_HELD = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
"""The signals held while workers are forked: a handler that raises must not run in the fork's
hooks (Python swallows what they raise), nor in a child before it sets its own handlers."""


class _Deferral:
    """The exception of a signal that came while the pool held its locks, raised after.

    Attributes:
        depth: how many :class:`_Deferred` blocks the main thread is in (0: raise at once).
        pending: the first exception a handler gave meanwhile, or None.
    """

    def __init__(self) -> None:
        self.depth = 0
        self.pending: BaseException | None = None


_DEFERRAL = _Deferral()


def interrupt(exc: BaseException) -> None:
    """Raise ``exc`` now, from a signal handler, or once the pool has let go of its locks.

    Inside the pool's waits (``concurrent.futures`` holding its futures' locks) the exception
    is recorded and raised when the wait returns; the first one counts.
    """
    if _DEFERRAL.depth:
        if _DEFERRAL.pending is None:
            _DEFERRAL.pending = exc
        return
    raise exc


class _Deferred:
    """A block of the main thread where :func:`interrupt` waits, its exception raised at the end.

    Only the main thread defers (Python runs signal handlers there alone): a pool waiting in
    another thread leaves the main thread's interrupts as they are.

    Args:
        keep: keep the exception in :attr:`caught` instead of raising it (the pool's cleanup,
            which hands over what finished before anything is raised).
    """

    def __init__(self, keep: bool = False) -> None:
        self.keep = keep
        self.caught: BaseException | None = None
        self._counted = False

    def __enter__(self) -> _Deferred:
        self._counted = threading.current_thread() is threading.main_thread()
        if self._counted:
            _DEFERRAL.depth += 1
        return self

    def __exit__(self, kind: type | None, error: BaseException | None, tb: object) -> bool:
        if not self._counted:
            return False
        _DEFERRAL.depth -= 1
        if _DEFERRAL.depth or _DEFERRAL.pending is None:
            return False
        caught, _DEFERRAL.pending = _DEFERRAL.pending, None
        if self.keep:
            self.caught = caught
            return False
        if error is None:
            raise caught
        if isinstance(error, KeyboardInterrupt):
            return False  # (already interrupted: one is enough)
        # The block failed as the signal came (a group signal ends the workers too, and the
        # wait sees a broken pool): the signal is what the caller must see.
        raise caught from error


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Python's SIGINT handler replaced by one through :func:`interrupt`, in the main thread.

    Only over Python's default handler (a caller's own is left alone).
    """
    ours = (
        threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    )
    if ours:
        signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield
    finally:
        if ours:
            signal.signal(signal.SIGINT, signal.default_int_handler)


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    """SIGINT as Python's handler takes it, a KeyboardInterrupt, through :func:`interrupt`."""
    interrupt(KeyboardInterrupt())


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
    # ignored in ... _releaseLock"): hold it (and SIGTERM, SIGHUP) while the workers are
    # forked, deliver it after.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_worker_signals
        )
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        raise
    futures: dict[Any, Any] = {}
    yielded: set[Any] = set()
    with _sigint_deferred():
        try:
            try:
                with _Deferred():
                    futures = {pool.submit(job, item): item for item in items}
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, held)  # a held signal acts here
            pending = set(futures)
            while pending:
                # Wait in short slices, not in one blocking wait: a SIGINT the kernel hands to
                # another thread of this process (any thread not blocking it may get it) only
                # sets Python's flag, and the main thread acts on it when it next runs Python
                # code. A lock wait without a timeout would hold it there until the jobs end.
                with _Deferred():
                    done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                    results = [(futures[f], f.result()) for f in done]
                for future, item_result in zip(done, results, strict=True):
                    yielded.add(future)
                    yield item_result
            with _Deferred():
                pool.shutdown(wait=True)
        except BaseException as exc:
            # Interrupted (or a job failed, or the consumer stopped): stop the workers now. A
            # SIGINT sent to this process alone never reaches them, and waiting would finish
            # every job they have begun.
            cleanup = _Deferred(keep=True)
            with cleanup:
                stop_workers(pool, set(multiprocessing.active_children()) - before)
            if salvage is not None:  # what finished meanwhile is handed over, not lost
                for future, item in futures.items():
                    if future in yielded or not future.done() or future.cancelled():
                        continue
                    if future.exception() is None:
                        salvage(item, future.result())
            if cleanup.caught is not None and not isinstance(exc, KeyboardInterrupt):
                raise cleanup.caught from exc  # a signal during the cleanup of a failure
            raise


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


def _worker_signals() -> None:
    """In a worker: SIGTERM and SIGHUP at their default, then the held signals taken again.

    The fork inherited the parent's handlers and its mask (the signals held while forking).
    A Python handler of SIGTERM (the command's, one of a user's script) would run in the
    worker's main thread, raise inside its job and leave the worker waiting for the next: it
    must end when :func:`stop_workers` terminates it. An ignored signal stays ignored; SIGINT
    keeps Python's handler (a Ctrl-C to the process group interrupts the job, and the parent
    gets the KeyboardInterrupt as the job's result).
    """
    for signum in (signal.SIGTERM, signal.SIGHUP):
        if callable(signal.getsignal(signum)):
            signal.signal(signum, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)
