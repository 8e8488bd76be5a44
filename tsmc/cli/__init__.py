"""The ``tsmc`` command: run scenarios, list robots, replay results, run studies.

``tsmc run`` is the main job: every law of the paper and the baselines on a scenario (default
``paper-3dof``, the paper's Example 1), a comparison table on the terminal, and an output
directory with ``metrics.json``, figures, the raw results and an animated 3D replay.

One module per part: the command line (:mod:`.parser`, the argument types in
:mod:`.arguments`), each command (:mod:`.run`, :mod:`.sweep`, :mod:`.snapshot`,
:mod:`.listings`), and what ``tsmc run`` does (:mod:`.simulating`, :mod:`.outputs`,
:mod:`.table`); :mod:`.notices` prints the warnings, :mod:`.stopping` stops a command on a
signal.

Exit status: 0 done; 1 an error (``tsmc: error: ...``; for ``tsmc sweep``, also a study written
whose runs raised or crashed); 2 a bad command line; 130 interrupted (SIGINT, Ctrl-C); 143 and
129 stopped by SIGTERM and SIGHUP. A signal stops the command as a Ctrl-C does: its workers are
stopped, ``tsmc run`` writes nothing, ``tsmc sweep`` keeps the runs that finished (the same
command resumes).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
from collections.abc import Sequence

from ..exceptions import TsmcError
from . import notices
from .listings import list_laws, list_robots, list_scenarios
from .parser import DEFAULT_OUT as DEFAULT_OUT  # (here as before: tests import them)
from .parser import DEFAULT_SCENARIO as DEFAULT_SCENARIO
from .parser import get_argument_parser
from .run import run_command
from .snapshot import snapshot_command
from .stopping import Stop, Terminated, stopped
from .sweep import study_table as _study_table  # noqa: F401  (its name before the package)
from .sweep import sweep_command
from .tune import tune_command

__all__ = ["Terminated", "get_argument_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tsmc`` console script; returns the exit status.

    0: done; 1: an error (``tsmc: error: ...``), or a study whose runs raised or crashed (see
    ``tsmc sweep``); 2: a bad command line; 130: interrupted (SIGINT); 128 + the signal's
    number, 143 and 129: stopped by SIGTERM or SIGHUP, as by an interrupt.
    """
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    stop = Stop()
    try:
        with stop.installed(), warnings.catch_warnings():
            warnings.simplefilter("always")  # show_once prints each message once
            warnings.showwarning = notices.show_once
            status = _command(args, parser)
        if stop.received is not None:  # a stop that nothing raised (it came as the work ended)
            return stopped(stop.received)
        return status
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Terminated) else stop.received
        return stopped(signum)
    except BrokenPipeError:  # the reader went away (tsmc tune ... | head): not an error of tsmc
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # (128 + SIGPIPE, as a shell reports a command a closed pipe stopped)
    except Exception as exc:
        if stop.received is not None:  # what failed as the command stopped: the signal's doing
            # (a signal to the process group ends the workers too, maybe before tsmc sees it)
            print(f"tsmc: while stopping: {type(exc).__name__}: {exc}", file=sys.stderr)
            return stopped(stop.received)
        if not isinstance(exc, TsmcError):
            raise
        print(f"tsmc: error: {exc}", file=sys.stderr)
        return 1
    finally:
        notices.SHOWN.clear()


def _command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run the command ``args`` name; return its exit status."""
    if args.command == "run":
        return run_command(args, parser)
    if args.command == "robots":
        return list_robots()
    if args.command == "scenarios":
        return list_scenarios()
    if args.command == "laws":
        return list_laws()
    if args.command == "snapshot":
        return snapshot_command(args, parser)
    if args.command == "sweep":
        return sweep_command(args, parser)
    if args.command == "tune":
        return tune_command(args, parser)
    return 2  # pragma: no cover - argparse only lets known commands through
