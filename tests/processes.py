"""What the tests that start tsmc in a process need to watch it and its workers (Linux /proc).

The tests wait on states (a file written, a process forked, a signal mask changed), never on
elapsed time: :func:`wait_until` polls a state and fails as soon as it can no longer come.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import time
from collections.abc import Callable
from pathlib import Path


def default_sigint() -> None:
    """In the child, before exec: SIGINT handled by default (not inherited as ignored).

    A shell's background job (``&``) starts with SIGINT ignored, and Python keeps an ignored
    SIGINT ignored.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def default_signals() -> None:
    """In the child, before exec: SIGINT, SIGTERM and SIGHUP at their default.

    As :func:`default_sigint`, for the signals a test sends: a suite run under ``nohup``
    ignores SIGHUP, and tsmc keeps an ignored signal ignored.
    """
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def children(pid: int) -> set[int]:
    """The child processes of ``pid`` (Linux: /proc/PID/task/*/children)."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        with contextlib.suppress(OSError):
            found |= {int(x) for x in task.read_text().split()}
    return found


def descendants(pid: int) -> set[int]:
    """Every process below ``pid``: its children, theirs, and so on (a dask nanny's worker)."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        below = children(todo.pop()) - found
        found |= below
        todo.extend(below)
    return found


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (field 3 on), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()


def started(pid: int) -> int | None:
    """When ``pid`` started (clock ticks since boot), or None: with the pid, its identity.

    A pid is reused once its process is gone: ``(pid, started(pid))`` names one process.
    """
    fields = _stat(pid)
    return None if fields is None else int(fields[19])  # field 22, starttime


def alive(pid: int, start: int | None = None) -> bool:
    """Whether ``pid`` is a process that has not exited (a zombie has).

    Args:
        pid: the process.
        start: its :func:`started` time, if known: another process given the same pid since
            is not it.
    """
    fields = _stat(pid)
    if fields is None or fields[0] == "Z":
        return False
    return start is None or int(fields[19]) == start


def running(pid: int) -> bool:
    """Whether ``pid`` is running or runnable (``R``): computing, not waiting on anything."""
    fields = _stat(pid)
    return fields is not None and fields[0] == "R"


def takes_sigint(pid: int) -> bool:
    """Whether ``pid``'s main thread acts on SIGINT now: caught by a handler, not blocked.

    Python's handler (KeyboardInterrupt) shows in ``SigCgt``; a thread that holds the signal
    (``pthread_sigmask``) shows it in ``SigBlk``.
    """
    return disposition(pid, signal.SIGINT) == "caught"


def disposition(pid: int, signum: int) -> str | None:
    """How ``pid``'s main thread takes ``signum`` now, or None (no such process).

    ``"blocked"`` (held: ``SigBlk``), else ``"caught"`` (a handler: ``SigCgt``),
    ``"ignored"`` (``SigIgn``) or ``"default"``.
    """
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    masks = {}
    for line in status.splitlines():
        name, _, value = line.partition(":")
        if name in ("SigBlk", "SigCgt", "SigIgn"):
            masks[name] = int(value.strip(), 16)
    if len(masks) != 3:
        return None
    bit = 1 << (signum - 1)
    for name, kind in (("SigBlk", "blocked"), ("SigCgt", "caught"), ("SigIgn", "ignored")):
        if masks[name] & bit:
            return kind
    return "default"


def ended(pid: int, start: int | None, guard: float = 300.0) -> bool:
    """Wait until process ``pid`` (started at ``start``) has exited; whether it has.

    On the event itself (its pidfd turns readable as it exits), whatever its parent; the
    ``guard`` [s] only stops a test that would hang: it measures nothing.
    """
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return True
    try:
        if alive(pid, start):  # (its pidfd, opened first, is of this very process)
            select.select([fd], [], [], guard)
        return not alive(pid, start)
    finally:
        os.close(fd)


def wait_until(ready: Callable[[], bool], possible: Callable[[], bool], what: str) -> None:
    """Return once ``ready()``; fail as soon as ``possible()`` says it never will be.

    No clock: the wait ends on a state, never after a time, however loaded the machine is.

    Args:
        ready: the state waited for.
        possible: whether it can still come (the process that makes it is alive, ...).
        what: the failure's message.
    """
    while not ready():
        if not possible():
            assert ready(), what  # (it may have come just before the other ended)
            return
        time.sleep(0.01)
