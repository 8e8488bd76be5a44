"""The ``tsmc`` command: run scenarios, list robots, replay results, run studies.

``tsmc run`` is the main job: every law of the paper and the baselines on a scenario (default
``paper-3dof``, the paper's Example 1), a comparison table on the terminal, and an output
directory with ``metrics.json``, figures, the raw results and an animated 3D replay.

One module per part: the command line (:mod:`.parser`, the argument types in
:mod:`.arguments`), each command (:mod:`.run`, :mod:`.sweep`, :mod:`.snapshot`,
:mod:`.listings`), and what ``tsmc run`` does (:mod:`.simulating`, :mod:`.outputs`,
:mod:`.table`); :mod:`.notices` prints the warnings.
"""

from __future__ import annotations

import argparse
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
from .sweep import study_table as _study_table  # noqa: F401  (its name before the package)
from .sweep import sweep_command

__all__ = ["get_argument_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tsmc`` console script; returns the exit status."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")  # show_once prints each message once
            warnings.showwarning = notices.show_once
            return _command(args, parser)
    except KeyboardInterrupt:
        print("tsmc: interrupted", file=sys.stderr)
        return 130
    except TsmcError as exc:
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
    return 2  # pragma: no cover - argparse only lets known commands through
