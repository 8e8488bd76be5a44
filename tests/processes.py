"""What the tests that start tsmc in a process need to watch it and its workers (Linux /proc)."""

from __future__ import annotations

import contextlib
import signal
from pathlib import Path


def default_sigint() -> None:
    """In the child, before exec: SIGINT handled by default (not inherited as ignored).

    A shell's background job (``&``) starts with SIGINT ignored, and Python keeps an ignored
    SIGINT ignored.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def children(pid: int) -> set[int]:
    """The child processes of ``pid`` (Linux: /proc/PID/task/*/children)."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        with contextlib.suppress(OSError):
            found |= {int(x) for x in task.read_text().split()}
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` is a process that has not exited (a zombie has)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"
