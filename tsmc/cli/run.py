"""``tsmc run``: laws on a scenario, a table, and a new output directory, all or nothing.

The outputs are written into a hidden staging directory beside the one asked for, then
renamed into place: an interrupted or failed run leaves nothing, and an earlier run's
directory is never overwritten.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from ..control.laws import LAWS, gain_names, make_gains, make_law
from ..exceptions import InvalidGainError, TsmcError
from ..robots.robot import load_robot
from ..simulation.loop import controller_option_names
from ..simulation.scenarios import robot_tracking, scenario
from ..simulation.task_scenarios import frame_tracking
from . import outputs, simulating
from .parser import (
    CONTROLLER_FLAGS,
    DEFAULT_OUT,
    DEFAULT_SCENARIO,
    DRIVE_OPTIONS,
    controller_options,
)
from .table import print_table

if TYPE_CHECKING:
    from ..simulation import Scenario


def run_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``tsmc run`` with its parsed ``args``; return the exit status (0).

    A bad combination of arguments is a one-line error (``parser.error``), made before
    anything runs. Once the laws have run, the table is printed, then the results are
    written, the replay last: a replay whose meshes cannot be loaded is drawn as a skeleton
    with a warning, and costs nothing else.
    """
    sc = _task(args, parser)
    options = _options(args, parser)
    laws = list(dict.fromkeys(args.law or LAWS))
    _check_replay(args, laws, parser)
    sc = _with_gains(sc, args, laws, parser)
    duration = args.duration or sc.duration
    rate = args.rate or sc.control_rate
    if sc.window_start >= duration:
        # A short run: measure over its second half rather than report empty windows.
        sc = sc.with_options(window_start=duration / 2)
    out, note = _output_directory(args.out, parser)
    staging = _staging(out, parser)
    if note and not args.quiet:
        print(note)
    if args.robot and not args.quiet:
        print(sc.description)  # what the default task chose for this robot
    try:
        simulating.preflight(sc, laws, rate, options)
        results = simulating.simulate_all(
            sc, laws, duration, rate, quiet=args.quiet, options=options
        )
        if not args.quiet:  # the results, before anything can go wrong in writing them
            print_table(
                sc.name, rate, sc.window_start, results, {**sc.controller_options, **options}
            )
        outputs.write_outputs(staging, sc, results, args)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(staging, 0o777 & ~umask)  # mkdtemp makes it 0700
        out = _move_into_place(staging, out, explicit=args.out is not None, quiet=args.quiet)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        if not args.quiet and not isinstance(exc, TsmcError):  # a TsmcError says it itself
            print(f"nothing written: {out} was not created", file=sys.stderr)
        raise
    print(f"wrote {out}/ (metrics.json, results/, " + outputs.written(args, list(results)) + ")")
    return 0


def _task(args: argparse.Namespace, parser: argparse.ArgumentParser) -> Scenario:
    """The scenario to run: the one named (default ``paper-3dof``) or a robot's default task.

    With ``--plant``, ``--substeps`` and the drives of ``--delay`` and ``--rate-limit``
    applied (the scenario's ``delay`` and ``rate_limit``; they reach the controller as its
    options too, :func:`_options`).
    """
    if args.robot and args.scenario:
        parser.error("give a SCENARIO or --robot, not both")
    if args.armature is not None and not args.robot:
        parser.error("argument --armature: only with --robot")
    if args.package_dir and not args.robot:
        parser.error("argument --package-dir: only with --robot")
    if args.lock and not args.robot:
        parser.error("argument --lock: only with --robot")
    if args.frame and not args.robot:
        parser.error("argument --frame: only with --robot (a named scenario has its own task)")
    if args.task_kind and not args.frame:
        parser.error("argument --task-kind: only with --frame")
    if args.robot:
        robot = load_robot(
            args.robot,
            package_dirs=args.package_dir,
            armature=args.armature,
            locked=dict(args.lock) or None,
        )
        if args.frame:
            frame = None if args.frame == "tool" else args.frame
            sc = frame_tracking(robot, frame, kind=args.task_kind or "position")
        else:
            sc = robot_tracking(robot)
    else:
        sc = scenario(args.scenario or DEFAULT_SCENARIO)
    if args.plant is not None:
        sc = sc.with_options(plant=args.plant)
    if args.mjcf is not None or args.joint_map:
        sc = _mjcf_plant(args, parser, sc)
    if args.substeps is not None:
        sc = sc.with_options(substeps=args.substeps)
    drives = {name: getattr(args, name) for name in DRIVE_OPTIONS if hasattr(args, name)}
    if drives:
        sc = sc.with_options(**drives)
    return sc


def _mjcf_plant(args: argparse.Namespace, parser: argparse.ArgumentParser, sc: Scenario):
    """The scenario on the MuJoCo plant of ``--mjcf``, its joints mapped by ``--joint-map``."""
    if args.mjcf is None:
        parser.error("argument --joint-map: only with --mjcf")
    if args.plant == "pinocchio":
        parser.error("argument --mjcf: the MJCF is a MuJoCo plant, not --plant pinocchio")
    pairs = dict(args.joint_map)
    if "order" in pairs:
        if len(pairs) > 1:
            parser.error("argument --joint-map: 'order' or JOINT=MJCF_JOINT pairs, not both")
        robot = sc.robot
        theirs = [n for n in load_robot(args.mjcf).model.names[1:] if n not in robot.locked]
        ours = list(robot.model.names[1:])
        if len(theirs) != len(ours):
            parser.error(
                f"argument --joint-map: order maps {len(ours)} joints of {robot.name} to "
                f"{len(theirs)} of {args.mjcf} ({', '.join(theirs)}): give JOINT=MJCF_JOINT"
            )
        pairs = dict(zip(ours, theirs, strict=True))
    return sc.with_options(plant="mujoco", mjcf=str(args.mjcf), joint_map=pairs or None)


def _options(args: argparse.Namespace, parser: argparse.ArgumentParser) -> dict:
    """The controller options given, each one that this tsmc's controller takes."""
    options = controller_options(args)
    supported = controller_option_names()
    for flag, name in CONTROLLER_FLAGS.items():
        if name in options and name not in supported:
            parser.error(
                f"argument {flag}: this version of tsmc's TSMCController has no {name!r} "
                f"option (its options: {', '.join(supported)})"
            )
    return options


def _check_replay(
    args: argparse.Namespace, laws: list[str], parser: argparse.ArgumentParser
) -> None:
    """``--replay`` names a law that runs, and there is a replay to make (before simulating)."""
    if args.replay is None:
        return
    if args.no_snapshot:
        parser.error("argument --replay: not with --no-snapshot (there is no replay)")
    if args.replay not in laws:
        parser.error(
            f"argument --replay: {args.replay!r} is not among the laws run "
            f"({', '.join(laws)}); add it to --law"
        )


def _output_directory(
    requested: Path | None, parser: argparse.ArgumentParser | None
) -> tuple[Path, str]:
    """The directory to create, and a note for the user if it is not the one asked for.

    ``requested`` is ``--out`` (None: the default, :data:`DEFAULT_OUT`, or the next free
    ``tsmc-out-N``); ``parser`` reports a requested directory that exists.
    """
    if requested is not None:
        if requested.exists():
            parser.error(
                f"argument --out: {requested} already exists; tsmc never overwrites an earlier "
                "run (choose another directory or remove it)"
            )
        return requested, ""
    if not DEFAULT_OUT.exists():
        return DEFAULT_OUT, ""
    n = 2
    while Path(f"{DEFAULT_OUT}-{n}").exists():
        n += 1
    chosen = Path(f"{DEFAULT_OUT}-{n}")
    return chosen, f"{DEFAULT_OUT} exists (an earlier run); writing to {chosen} instead"


def _staging(out: Path, parser: argparse.ArgumentParser) -> Path:
    """A new hidden directory beside ``out``, where the run writes before it is renamed."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    except OSError as exc:
        parser.error(f"argument --out: cannot write to {out.parent}: {exc.strerror or exc}")


def _move_into_place(staging: Path, out: Path, explicit: bool, quiet: bool) -> Path:
    """Rename the finished staging directory to ``out`` (all or nothing).

    If another run took ``out`` meanwhile: the default directory moves on to the next free
    ``tsmc-out-N`` (and says so); an explicit ``--out`` is an error.
    """
    while True:
        try:
            os.rename(staging, out)
            return out
        except OSError:
            if explicit or not out.exists():
                raise TsmcError(
                    f"cannot create {out}: "
                    + (
                        "it was created by another process meanwhile"
                        if out.exists()
                        else "rename failed"
                    )
                    + "; nothing written"
                ) from None
            taken, (out, _) = out, _output_directory(None, None)
            if not quiet:
                print(f"{taken} was created meanwhile by another run; writing to {out} instead")


def _with_gains(
    sc: Scenario, args: argparse.Namespace, laws: list[str], parser: argparse.ArgumentParser
) -> Scenario:
    """``sc`` with the gains of ``--set``, each checked by the laws it applies to.

    ``GAIN=VALUE`` sets the gain of every law run that has it (an error if none has it);
    ``LAW.GAIN=VALUE`` one law's, which must be run and have it. A value out of the gain's
    range is the law's own error (:class:`~tsmc.exceptions.InvalidGainError`), as
    ``TSMCController`` and :func:`tsmc.simulate` raise it, on one line.
    """
    settings = getattr(args, "gains", None) or []
    if not settings:
        return sc
    gains = {law: dict(values) for law, values in sc.gains.items()}
    for law, name, value in settings:
        given = f"{law}.{name}" if law else name
        if law is not None and law not in laws:
            parser.error(
                f"argument --set: {given}: {law!r} is not among the laws run; add it to --law"
            )
        applies = [law] if law is not None else [x for x in laws if name in gain_names(x)]
        if not applies or name not in gain_names(applies[0]):
            owners = sorted({x for x in laws for g in gain_names(x) if g == name})
            if law is None:
                whose = f"no law run has a gain {name!r} (see: tsmc laws)"
            else:
                whose = f"{law} has no gain {name!r} (its gains: {', '.join(gain_names(law))})"
            parser.error(
                f"argument --set: {given}: {whose}"
                + (f"; {', '.join(owners)} has it" if owners else "")
            )
        for target in applies:
            gains.setdefault(target, {})[name] = value
    sc = sc.with_options(gains=gains)
    size = len(sc.outputs) if sc.outputs else load_robot(sc.robot).nv  # output coordinates
    for law in laws:
        try:
            make_law(law, make_gains(law, **sc.gains_for(law)), size)
        except InvalidGainError as exc:
            parser.error(f"argument --set: {law}: {exc}")
    return sc
