"""How a command stops: SIGTERM and SIGHUP as a Ctrl-C, and no interrupt lost.

A signal that stops ``tsmc`` must stop its workers too (a fork pool's, a local Dask
cluster's) and keep what finished, as a Ctrl-C does: :class:`Terminated` is a
:class:`KeyboardInterrupt` raised in the main thread, so every cleanup written for Ctrl-C
runs for these signals too. Python drops an exception raised inside a finalizer
(``__del__``, where llvmlite frees its objects while numba compiles): the interrupt is then
delivered again.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from ..studies.pool import interrupt

__all__ = ["Stop", "Terminated", "stopped"]

_STOPPING = (signal.SIGTERM, signal.SIGHUP)
"""The signals that stop a command as SIGINT does (their exit status: 128 + their number)."""

_REDELIVERY_DELAY = 0.05  # [s] a swallowed interrupt is raised again once its hook has returned


class Terminated(KeyboardInterrupt):
    """A command stopped by SIGTERM or SIGHUP, raised in its main thread as a Ctrl-C is.

    A :class:`KeyboardInterrupt`, so that everything that stops and cleans up on a Ctrl-C (the
    pool's workers, a study's finished runs kept, ``tsmc run``'s staging directory removed)
    does so on these signals too.

    Attributes:
        signum: the signal's number (``signal.SIGTERM``, ``signal.SIGHUP``).
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


class Stop:
    """While a command runs: SIGTERM and SIGHUP raise :class:`Terminated`, once; no interrupt lost.

    Attributes:
        received: the first of SIGTERM and SIGHUP received, or None.
    """

    def __init__(self) -> None:
        self.received: int | None = None
        self._raised = False
        self._timers: list[threading.Timer] = []

    @contextlib.contextmanager
    def installed(self) -> Iterator[Stop]:
        """The handlers and the unraisable hook set, the previous ones back afterwards.

        Only in the main thread (Python runs handlers nowhere else), and only over a signal at
        its default: an ignored one (``nohup``) or a caller's own handler is left alone.
        """
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {}
        for signum in _STOPPING:
            if signal.getsignal(signum) is signal.SIG_DFL:
                previous[signum] = signal.signal(signum, self._handle)
        hook, sys.unraisablehook = sys.unraisablehook, self._unraisable(sys.unraisablehook)
        try:
            yield self
        finally:
            for timer in self._timers:  # (the command is over: nothing left to interrupt)
                timer.cancel()
            sys.unraisablehook = hook
            for signum, handler in previous.items():
                signal.signal(signum, handler)

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        """Raise :class:`Terminated`, the first time: a second signal never cuts the cleanup."""
        if self.received is None:
            self.received = signum
        if not self._raised:
            self._raised = True
            interrupt(Terminated(signum))  # (after the pool's wait, if it holds its locks)

    def _unraisable(self, hook: Callable[[Any], object]) -> Callable[[Any], None]:
        """``sys.unraisablehook`` that delivers again an interrupt Python swallowed.

        A handler's exception raised inside a ``__del__`` (llvmlite frees its objects so while
        numba compiles, for seconds at a law's first run) or a fork hook is printed ("Exception
        ignored in ...") and dropped, and the command would go on to its end. The signal is
        sent again to the main thread, once this hook has returned (raised inside it, it would
        be dropped again).
        """

        def unraisable(info: Any) -> None:
            error = info.exc_value
            if not isinstance(error, KeyboardInterrupt):
                hook(info)
                return
            signum = error.signum if isinstance(error, Terminated) else signal.SIGINT
            if isinstance(error, Terminated):
                self._raised = False  # (it did not get through)
            main = threading.main_thread().ident
            timer = threading.Timer(_REDELIVERY_DELAY, signal.pthread_kill, (main, signum))
            timer.daemon = True
            self._timers.append(timer)
            timer.start()

        return unraisable


def stopped(signum: int | None) -> int:
    """Say that the command was interrupted (None: SIGINT) or stopped; its exit status."""
    if signum is None:
        print("tsmc: interrupted", file=sys.stderr)
        return 130
    print(f"tsmc: stopped by {signal.Signals(signum).name}", file=sys.stderr)
    return 128 + signum
