"""The ``tsmc`` command: run scenarios, list robots, replay results.

``tsmc run`` is the main job: every law of the paper and the baselines on a scenario (default
``paper-3dof``, the paper's Example 1), a comparison table on the terminal, and an output
directory with ``metrics.json``, figures, the raw results and an animated 3D replay.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import sys
import tempfile
import warnings
import zipfile
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .control.laws import LAWS, REGISTRY
from .exceptions import TsmcError, TsmcWarning
from .robots.robot import available_robots, load_robot
from .simulation.loop import SimulationResult, controller_option_names, simulate
from .simulation.metrics import finite_mean, worst
from .simulation.scenarios import SCENARIOS, robot_tracking, scenario
from .studies.pool import in_parallel, worker_count

__all__ = ["get_argument_parser", "main"]

DEFAULT_SCENARIO = "paper-3dof"
DEFAULT_OUT = Path("tsmc-out")

DISCRETIZATIONS = ("explicit", "implicit")
ESTIMATORS = ("none", "tde")
# The controller options the command sets (flag -> option), and their values when not given
# (the controller's defaults), as metrics.json records them.
CONTROLLER_FLAGS = {
    "--discretization": "discretization",
    "--estimator": "estimator",
    "--tde-tau": "tde_tau",
}
CONTROLLER_DEFAULTS = {"discretization": "explicit", "estimator": None, "tde_tau": 0.0}


class _Parser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line on stderr and exit status 2."""

    def error(self, message: str):
        """Print ``prog: error: message`` and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def _law(value: str) -> str:
    if value not in REGISTRY:
        raise argparse.ArgumentTypeError(f"unknown law {value!r}; choose from {', '.join(LAWS)}")
    return value


def _scenario(value: str) -> str:
    if value not in SCENARIOS:
        raise argparse.ArgumentTypeError(
            f"unknown scenario {value!r}; choose from {', '.join(SCENARIOS)}"
        )
    return value


def _robot(value: str) -> str:
    """A robot name ``tsmc robots`` lists, or the path of a URDF file of one's own."""
    robots = available_robots()
    if value in robots:
        return value
    path = Path(value).expanduser()
    if path.is_file():
        return str(path.resolve())
    if path.suffix.lower() == ".urdf" or os.sep in value:
        raise argparse.ArgumentTypeError(f"no such URDF file: {value}")
    raise argparse.ArgumentTypeError(
        f"unknown robot {value!r}: give a URDF file, or a name from {', '.join(robots)} "
        "(see: tsmc robots)"
    )


def _positive(value: str) -> float:
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {value}")
    return number


def _positive_int(value: str) -> int:
    try:
        number = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value!r}") from None
    if number < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value!r}")
    return number


def _non_negative(value: str) -> float:
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return number


def _discretization(value: str) -> str:
    if value not in DISCRETIZATIONS:
        raise argparse.ArgumentTypeError(
            f"unknown discretization {value!r}; choose from {', '.join(DISCRETIZATIONS)}"
        )
    return value


def _estimator(value: str) -> str | None:
    if value not in ESTIMATORS:
        raise argparse.ArgumentTypeError(
            f"unknown estimator {value!r}; choose from {', '.join(ESTIMATORS)}"
        )
    return None if value == "none" else value


def get_argument_parser() -> argparse.ArgumentParser:
    """The parser of the ``tsmc`` command (tests call it directly)."""
    parser = _Parser(
        prog="tsmc",
        description=(
            "Terminal sliding mode control (Mobayen, Alattas, Assawinchaichote, IEEE TCAS-I "
            "2021) for any robot with a URDF, on Pinocchio."
        ),
        epilog="Run 'tsmc run' to reproduce the paper's Example 1 with every law.",
    )
    parser.add_argument("--version", action="version", version=f"tsmc {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = commands.add_parser(
        "run",
        help="simulate laws on a scenario and write metrics, figures and a 3D replay",
        description=(
            "Simulate control laws in closed loop on a scenario, print a comparison table and "
            "write metrics.json, figures/, results/*.npz and snapshot.html to a new output "
            "directory. With no arguments: the paper's Example 1 (paper-3dof), every law."
        ),
    )
    run.add_argument(
        "scenario",
        nargs="?",
        type=_scenario,
        metavar="SCENARIO",
        help=f"one of: {', '.join(SCENARIOS)} (default: {DEFAULT_SCENARIO})",
    )
    run.add_argument(
        "--law",
        nargs="+",
        action="extend",  # --law a b and --law a --law b alike
        type=_law,
        metavar="LAW",
        help=f"laws to run (default: all): {', '.join(LAWS)}",
    )
    run.add_argument(
        "--robot",
        type=_robot,
        metavar="NAME|URDF",
        help="run a default tracking task (tsmc.robot_tracking) on this robot instead of a "
        "scenario: a name (see: tsmc robots) or the path of a URDF file",
    )
    run.add_argument(
        "--plant",
        choices=("pinocchio", "mujoco"),
        help="the plant's physics engine (default: the scenario's, pinocchio): tsmc's own "
        "(ABA + RK4) or MuJoCo (pip install 'pin-tsmc[mujoco]')",
    )
    run.add_argument(
        "--substeps",
        type=_positive_int,
        metavar="N",
        help="integrator steps per control period (default: as the plant needs)",
    )
    run.add_argument(
        "--armature",
        type=_non_negative,
        metavar="KG_M2",
        help="with --robot: reflected rotor inertia added to every joint (URDFs have none)",
    )
    run.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"output directory, must not exist yet (default: {DEFAULT_OUT}, or the next free "
        f"{DEFAULT_OUT}-N)",
    )
    run.add_argument("--duration", type=_positive, metavar="S", help="simulated time [s]")
    run.add_argument("--rate", type=_positive, metavar="HZ", help="control rate [Hz]")
    # Given only when asked for (SUPPRESS: absent from the namespace otherwise), so that a run
    # without them asks nothing of the controller.
    run.add_argument(
        "--discretization",
        type=_discretization,
        default=argparse.SUPPRESS,
        metavar="{explicit,implicit}",
        help="how the controller discretizes its law (default: the controller's, explicit)",
    )
    run.add_argument(
        "--estimator",
        type=_estimator,
        default=argparse.SUPPRESS,
        metavar="{none,tde}",
        help="disturbance estimator: tde (time-delay estimation) or none (default: none)",
    )
    run.add_argument(
        "--tde-tau",
        type=_non_negative,
        default=argparse.SUPPRESS,
        metavar="S",
        help="time constant of the TDE estimate's low-pass filter [s] (default: 0, none)",
    )
    run.add_argument(
        "--geometry",
        choices=("auto", "visual", "collision", "skeleton"),
        default="auto",
        help="what the 3D replay draws (default: auto, visual meshes unless they are large)",
    )
    run.add_argument(
        "--replay",
        type=_law,
        metavar="LAW",
        help="the law snapshot.html replays, one of the laws run (default: barrier if run, "
        "else the first)",
    )
    run.add_argument("--no-snapshot", action="store_true", help="do not write snapshot.html")
    run.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table")

    commands.add_parser(
        "robots",
        help="list the robots tsmc can load, with nq and nv",
        description="List the shipped reference robots and the example-robot-data robots.",
    )
    commands.add_parser("scenarios", help="list the scenarios", description="List the scenarios.")
    commands.add_parser("laws", help="list the control laws", description="List the laws.")

    study = commands.add_parser(
        "sweep",
        help="run a gain sweep or Monte-Carlo study from a TOML spec (extra: pin-tsmc[sweep])",
        description=(
            "Run every law of a study spec (TOML: scenario or robot, laws, samples, seed, "
            "duration, [grid], [perturb]; examples in examples/studies/) on local cores or a "
            "Dask cluster, print a summary table and write runs.parquet, summary.csv, "
            "spec.json and figures/ to the output directory. Run the same command again to "
            "resume: finished runs are not made again."
        ),
    )
    study.add_argument("spec", type=Path, metavar="SPEC.toml", help="the study's spec")
    study.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="the study's directory (default: study-<spec name>); an existing study of the "
        "same spec there is resumed",
    )
    study.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="local worker processes, of the fork pool or of the local Dask cluster "
        "(default: one per core); not with --scheduler",
    )
    where = study.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler (tcp://host:8786) whose workers run the study",
    )
    where.add_argument(
        "--executor",
        choices=("serial", "processes", "dask"),
        help="serial (this process), processes (forked local processes, the default) or dask "
        "(a local Dask cluster)",
    )
    study.add_argument("--no-figures", action="store_true", help="do not write figures/")
    study.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table")

    snap = commands.add_parser(
        "snapshot",
        help="write an animated 3D replay (HTML) of a saved result",
        description="Write a self-contained animated meshcat HTML replay of a results .npz.",
    )
    snap.add_argument("result", type=Path, metavar="RESULT.npz", help="a saved result")
    snap.add_argument(
        "--out", type=Path, required=True, metavar="FILE.html", help="the HTML file to write"
    )
    snap.add_argument(
        "--geometry", choices=("auto", "visual", "collision", "skeleton"), default="auto"
    )
    snap.add_argument(
        "--robot",
        type=_robot,
        metavar="NAME|URDF",
        help="the robot to draw (default: the one the result records; give it if that file "
        "has moved)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tsmc`` console script; returns the exit status."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")  # _show_once prints each message once
            warnings.showwarning = _show_once
            return _command(args, parser)
    except KeyboardInterrupt:
        print("tsmc: interrupted", file=sys.stderr)
        return 130
    except TsmcError as exc:
        print(f"tsmc: error: {exc}", file=sys.stderr)
        return 1
    finally:
        _SHOWN.clear()


# The warnings printed by this command so far: each is printed once, whichever process (the
# parent or a worker running one law) raised it, and without a source line.
_SHOWN: set[str] = set()


def _show_once(message, category, filename, lineno, file=None, line=None) -> None:
    text = str(message)
    if text not in _SHOWN:
        _SHOWN.add(text)
        print(f"tsmc: warning: {text}", file=sys.stderr)


def _command(args, parser) -> int:
    if args.command == "run":
        return _run(args, parser)
    if args.command == "robots":
        return _robots()
    if args.command == "scenarios":
        for name, build in SCENARIOS.items():
            print(f"{name:24s} {build().description}")
        return 0
    if args.command == "laws":
        for name, spec in REGISTRY.items():
            print(f"{name:18s} {spec.equations:28s} {spec.summary}")
        return 0
    if args.command == "snapshot":
        return _snapshot(args, parser)
    if args.command == "sweep":
        return _sweep(args, parser)
    return 2  # pragma: no cover - argparse only lets known commands through


def _robots() -> int:
    print(f"{'name':28s} {'nq':>3s} {'nv':>3s}  source")
    for name, where in available_robots().items():
        try:
            robot = load_robot(name)
        except TsmcError as exc:  # a broken file in the installed example-robot-data
            print(f"{name:28s} {'-':>3s} {'-':>3s}  {where} (cannot load: {exc})")
            continue
        print(f"{name:28s} {robot.nq:3d} {robot.nv:3d}  {where}")
    return 0


def _snapshot(args, parser) -> int:
    from .views.snapshot import write_snapshot

    if not args.result.is_file():
        parser.error(f"argument RESULT.npz: no such file: {args.result}")
    if args.out.exists():
        parser.error(
            f"argument --out: {args.out} already exists; tsmc never overwrites (choose another "
            "file or remove it)"
        )
    try:
        result = SimulationResult.from_npz(args.result)
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as exc:
        parser.error(f"argument RESULT.npz: not a tsmc result ({exc})")
    robot = None if args.robot is None else load_robot(args.robot)
    path = write_snapshot(result, args.out, robot=robot, geometry=args.geometry)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): replay of {result.law}")
    return 0


def _sweep(args, parser) -> int:
    from .studies.study import load_spec, sweep

    if args.scheduler is not None and args.workers is not None:
        # (argparse's groups cannot say "--workers with --executor, not with --scheduler")
        parser.error(
            "argument --workers: not allowed with argument --scheduler (the cluster's "
            "workers run the study)"
        )
    spec = load_spec(args.spec)
    out = args.out or Path(f"study-{args.spec.stem}")
    if args.scheduler is not None:
        executor, workers = args.scheduler, None
    else:
        executor, workers = args.executor or "processes", args.workers
    bar = None
    earlier = None  # the runs found in the directory: the first call's ``done``

    def progress(done: int, total: int, failures: int) -> None:
        nonlocal bar, earlier
        if earlier is None:
            earlier = done
        if args.quiet:
            return
        if bar is None:  # the first call: the total is known, and the runs resumed
            from tqdm import tqdm

            tqdm.monitor_interval = 0  # no monitor thread: the runs are made in forked processes
            bar = tqdm(total=total, initial=done, unit="run", desc=args.spec.stem, leave=True)
        bar.update(done - bar.n)
        bar.set_postfix(failed=failures, refresh=False)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # each run's warnings are in its row
            result = sweep(**spec, executor=executor, workers=workers, out=out, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    figures = [] if args.no_figures else result.figures(out / "figures")
    if not args.quiet:
        print(_study_table(result))
        print()
    failed = int((result.runs["status"] != "ok").sum()) if len(result.runs) else 0
    earlier = earlier or 0
    if earlier == len(result.runs):
        what = f"{len(result.runs)} runs, all {earlier} from an earlier call,"
    elif earlier:
        what = f"finished {len(result.runs)} runs ({earlier} from an earlier call, "
        what += f"{failed} not ok)"
    else:
        what = f"finished {len(result.runs)} runs ({failed} not ok)"
    print(
        f"{what} in {out}: runs.parquet, summary.csv, spec.json"
        + (f", figures/ ({len(figures)} PNG)" if figures else "")
    )
    return 0


def _study_table(study) -> str:
    """Per law and grid point: runs, failures, max|e| median [p5–p95], median HF and verdicts."""
    error = study.summary("max_error")
    hf = study.summary("hf_fraction")
    # (dropna=False: a None among the values, estimator = ["none", "tde"], is a value too)
    grid = [name for name in study.grid_names if study.runs[name].nunique(dropna=False) > 1]
    header = ["law", *grid, "runs", "not ok", "tracking", "max|e| median [p5–p95]", "HF median"]
    rows = []
    for (_, e), (_, h) in zip(error.iterrows(), hf.iterrows(), strict=True):
        cells = [str(e["law"]), *(_cell_text(e[name]) for name in grid)]
        cells += [
            str(int(e["runs"])),
            str(int(e["failures"])),
            str(int(e["tracking"])),
            f"{e['median']:.3g} [{e['p5']:.3g}–{e['p95']:.3g}]",
            f"{h['median']:.3g}",
        ]
        if e["not_applied"]:
            cells[0] += f" (not applied: {e['not_applied']})"
        rows.append(cells)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


def _cell_text(value) -> str:
    import pandas as pd

    if value is None or (pd.api.types.is_scalar(value) and pd.isna(value)):
        return "none"  # the estimator None, as the spec and `tsmc run --estimator` write it
    return f"{value:g}" if isinstance(value, float) else str(value)


def _output_directory(requested: Path | None, parser) -> tuple[Path, str]:
    """The directory to create, and a note for the user if it is not the one asked for."""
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


def _run(args, parser) -> int:
    if args.robot and args.scenario:
        parser.error("give a SCENARIO or --robot, not both")
    if args.armature is not None and not args.robot:
        parser.error("argument --armature: only with --robot")
    if args.robot:
        robot = load_robot(args.robot, armature=args.armature)
        sc = robot_tracking(robot)
    else:
        sc = scenario(args.scenario or DEFAULT_SCENARIO)
    if args.plant is not None:
        sc = sc.with_options(plant=args.plant)
    if args.substeps is not None:
        sc = sc.with_options(substeps=args.substeps)
    options = _controller_options(args)
    supported = controller_option_names()
    for flag, name in CONTROLLER_FLAGS.items():
        if name in options and name not in supported:
            parser.error(
                f"argument {flag}: this version of tsmc's TSMCController has no {name!r} "
                f"option (its options: {', '.join(supported)})"
            )
    laws = list(dict.fromkeys(args.law or LAWS))
    _check_replay(args, laws, parser)
    duration = args.duration or sc.duration
    rate = args.rate or sc.control_rate
    if sc.window_start >= duration:
        # A short run: measure over its second half rather than report empty windows.
        sc = sc.with_options(window_start=duration / 2)
    out, note = _output_directory(args.out, parser)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    except OSError as exc:
        parser.error(f"argument --out: cannot write to {out.parent}: {exc.strerror or exc}")
    if note and not args.quiet:
        print(note)
    if args.robot and not args.quiet:
        print(sc.description)  # what the default task chose for this robot
    try:
        _preflight(sc, laws, rate, options)
        results = _simulate_all(sc, laws, duration, rate, quiet=args.quiet, options=options)
        _write_outputs(staging, sc, results, args)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(staging, 0o777 & ~umask)  # mkdtemp makes it 0700
        out = _move_into_place(staging, out, explicit=args.out is not None, quiet=args.quiet)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        if not args.quiet and not isinstance(exc, TsmcError):  # a TsmcError says it itself
            print(f"nothing written: {out} was not created", file=sys.stderr)
        raise
    if not args.quiet:
        _print_table(sc.name, rate, sc.window_start, results, options)
    print(f"wrote {out}/ (metrics.json, results/, " + _written(args, list(results)) + ")")
    return 0


def _preflight(sc, laws, rate: float, options: dict) -> None:
    """One control period of every law, here, before the runs.

    Their warnings (a plant that needs many substeps, stiff joints, a controller's own) are
    printed now rather than when a worker finishes its law, and a bad option or gain fails
    before any long work starts.
    """
    for law in laws:
        simulate(sc, law, duration=1.0 / rate, control_rate=rate, **options)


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


def _written(args, laws) -> str:
    parts = []
    if not args.no_figures:
        parts.append("figures/")
    if not args.no_snapshot:
        parts.append(f"snapshot.html: the replay of {_replayed(args, laws)}")
    return ", ".join(parts) or "no figures"


def _replayed(args, laws) -> str:
    """The law snapshot.html replays: ``--replay``, else barrier if it ran, else the first."""
    if getattr(args, "replay", None):
        return args.replay
    return "barrier" if "barrier" in laws else laws[0]


def _check_replay(args, laws, parser) -> None:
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


def _controller_options(args) -> dict:
    """The controller options given on the command line (only those given), by option name."""
    return {name: getattr(args, name) for name in CONTROLLER_FLAGS.values() if hasattr(args, name)}


def _simulate_all(
    sc, laws, duration, rate, quiet: bool, options: dict | None = None
) -> dict[str, SimulationResult]:
    options = options or {}
    steps = round(duration * rate)
    bar = None
    if not quiet:
        from tqdm import tqdm

        tqdm.monitor_interval = 0  # no monitor thread: the laws run in forked processes
        bar = tqdm(
            total=steps * len(laws),
            unit="step",
            unit_scale=True,
            leave=False,
            file=sys.stderr,
            disable=None,  # off when stderr is not a terminal
        )
    results = {}
    try:
        if _workers(len(laws)) > 1:
            # One law per process: the laws are independent, and a run of every law is the
            # main job (the progress bar then advances law by law).
            if bar is not None:
                bar.set_description(f"{sc.name}: {len(laws)} laws")
            _JOB.update(scenario=sc, duration=duration, rate=rate, options=options)
            for law, (result, raised) in _in_parallel(_simulate_job, laws):
                results[law] = result
                for text in raised:
                    _show_once(text, TsmcWarning, "", 0)
                if bar is not None:
                    bar.update(steps)
            return {law: results[law] for law in laws}
        for law in laws:
            if bar is not None:
                bar.set_description(f"{sc.name}: {law}")
            done = [0]

            def progress(k: int, n: int, done=done) -> None:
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
    finally:
        if bar is not None:
            bar.close()
        _JOB.clear()
    return results


# The work of one child process, inherited through fork (scenarios hold closures, which do
# not pickle): set just before the pool starts, cleared after.
_JOB: dict = {}


def _workers(tasks: int) -> int:
    """How many processes to use for ``tasks`` independent jobs (1: run them here)."""
    return worker_count(tasks)


def _in_parallel(job, items):
    """Yield ``(item, job(item))`` as they complete, in forked worker processes."""
    return in_parallel(job, items, workers=_workers(len(items)))


def _simulate_job(law: str) -> tuple[SimulationResult, list[str]]:
    """One law's run in a worker, and the warnings it raised (the parent prints them once)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(
                _JOB["scenario"],
                law,
                duration=_JOB["duration"],
                control_rate=_JOB["rate"],
                **_JOB["options"],
            )
        return result, [str(w.message) for w in caught]
    except TsmcError as exc:
        # The subclasses take several arguments and do not unpickle: the parent would see a
        # broken pool. The message crosses the process boundary as a plain TsmcError.
        raise TsmcError(str(exc)) from None


def _figures_job(law: str) -> None:
    from .views.plots import save_figures

    save_figures(_JOB["results"][law], _JOB["figures"], law)


def _write_outputs(directory: Path, sc, results: dict[str, SimulationResult], args) -> None:
    (directory / "results").mkdir()
    for law, result in results.items():
        result.to_npz(directory / "results" / f"{law}.npz")
    first = next(iter(results.values()))
    metrics = {
        "scenario": sc.name,
        "description": sc.description,
        "robot": first.robot,
        "control_rate_hz": first.control_rate,
        "window_start_s": first.window_start,
        "duration_s": float(first.duration),
        "controller": _controller_metrics(first, _controller_options(args)),
        "tsmc_version": __version__,
        "plant": first.plant,
        "tracking_tol": first.tracking_tol,
        "units": _metric_units(first),
        "units_per_joint": {
            "outputs": dict(zip(first.output_names, first.output_units, strict=False)),
            "inputs": dict(zip(first.input_names, first.input_units, strict=False)),
        },
        "effort_limits": dict(
            zip(
                first.input_names,
                [x if math.isfinite(x) else None for x in first.input_limit],
                strict=False,
            )
        ),
        "laws": {law: _law_metrics(result) for law, result in results.items()},
    }
    (directory / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if not args.no_figures:
        from .views.plots import save_comparison, save_figures

        figures = directory / "figures"
        figures.mkdir()
        if _workers(len(results)) > 1:
            _JOB.update(results=results, figures=figures)
            try:
                for _ in _in_parallel(_figures_job, list(results)):
                    pass
            finally:
                _JOB.clear()
        else:
            for law, result in results.items():
                save_figures(result, figures, law)
        save_comparison(results, figures)
    if not args.no_snapshot:
        from .views.snapshot import write_snapshot

        featured = _replayed(args, list(results))
        write_snapshot(results[featured], directory / "snapshot.html", geometry=args.geometry)


def _controller_metrics(result: SimulationResult, options: dict) -> dict:
    """``discretization``, ``estimator``, ``tde_tau`` for metrics.json.

    As the controller used them where the result records them, else as given, else the
    controller's defaults.
    """
    return {
        name: result.controller_options.get(name, options.get(name, default))
        for name, default in CONTROLLER_DEFAULTS.items()
    }


def _law_metrics(result: SimulationResult) -> dict:
    summary = result.summary()
    return {
        "verdict": summary["verdict"],
        "verdict_text": result.verdict_text(),
        "tracking": summary["tracking"],
        "within_limits": summary["within_limits"],
        "limit_ratio": summary["limit_ratio"],
        "rms_error": summary["rms_error"],
        "max_error": summary["max_error"],
        "tv_per_s": summary["tv_per_s"],
        "hf_fraction": summary["hf_fraction"],
        "max_abs_u": summary["max_abs_u"],
        "final_Dhat": summary["final_Dhat"],
        "settle_time": summary["settle_time"],
        "status": summary["status"],
        "message": summary["message"],
        "reaching_time": summary["reaching_time"],
        "effort": summary["effort"],
        "peak_abs_u": summary["peak_abs_u"],
        "guard_events": summary["guard_events"],
        "singular_steps": summary["singular_steps"],
        "gains": result.gains,
        "controller_options": result.controller_options,
    }


def _metric_units(result: SimulationResult) -> dict:
    """The unit of each per-law metric in metrics.json.

    A robot whose joints differ (revolute and prismatic) gets "per joint": ``units_per_joint``
    gives each joint's.
    """

    def one(units, default):
        return units[0] if len(set(units)) == 1 else ("per joint" if units else default)

    e = one(result.output_units, "rad")
    u = one(result.input_units, result.input_unit)
    return {
        "rms_error": e,
        "max_error": e,
        "tracking_tol": e,
        "settle_time": "s",
        "reaching_time": "s",
        "tv_per_s": u if u == "per joint" else f"{u}/s",
        "hf_fraction": "1 (fraction of the energy of u above 50 Hz)",
        "effort": u if u == "per joint" else f"({u})^2 s",
        "max_abs_u": u,
        "peak_abs_u": u,
        "limit_ratio": "1 (peak |u| over the effort limit)",
        "final_Dhat": e if e == "per joint" else f"{e}/s^2",
        "guard_events": "count",
        "singular_steps": "count",
    }


def _controller_label(options: dict) -> str:
    """The given controller options for the table's title: ``implicit + TDE (tau 5 ms)``."""
    parts = []
    if "discretization" in options:
        parts.append(options["discretization"])
    if "estimator" in options:
        parts.append("no estimator" if options["estimator"] is None else "TDE")
    if "tde_tau" in options:
        tau = f"tau {options['tde_tau'] * 1e3:g} ms"
        if parts and parts[-1] == "TDE":
            parts[-1] = f"TDE ({tau})"
        else:
            parts.append(tau)
    return " + ".join(parts)


def _print_table(name: str, rate: float, window: float, results, options=None) -> None:
    label = _controller_label(options or {})
    title = f"{name} at {rate:g} Hz" + (f", {label}" if label else "")
    engine = next(iter(results.values())).plant if results else "pinocchio"
    if engine != "pinocchio":  # (the default plant goes unsaid, as the default options do)
        title += f", plant {engine}"
    print(f"\n{title}; metrics over t >= {window:g} s (worst joint; HF, TV: joints' mean)")
    header = (
        f"{'law':18s} {'verdict':12s} {'max|e|':>9s} {'RMS e':>9s} {'settle':>7s} "
        f"{'HF frac':>7s} {'TV [u/s]':>9s} {'max|u|':>9s} {'u/limit':>7s} {'final D^':>9s}"
    )
    print(header)
    print("-" * len(header))
    for law, r in results.items():
        dhat = r.final_dhat()
        print(
            f"{law:18s} {r.verdict:12s} {_cell(worst(r.max_error()), 9)} "
            f"{_cell(worst(r.rms_error()), 9)} {_cell(r.settle_time(), 7)} "
            f"{_cell(finite_mean(r.hf_fraction()), 7, '.2f')} "
            f"{_cell(finite_mean(r.tv_per_s()), 9)} {_cell(worst(r.max_abs_u()), 9)} "
            f"{_cell(worst(r.limit_ratio()), 7, '.2g')} "
            f"{_cell(None if dhat is None else worst(dhat), 9)}"
        )
    first = next(iter(results.values()), None)
    if first is not None:
        print(
            f"verdict: tracking if max|e| <= {first.tracking_tol:g} over the window; "
            "u/limit: peak commanded |u| over the rated effort limit (-: none rated)"
        )
    for law, r in results.items():
        if not r.ok:  # where and why, not only in metrics.json
            print(f"{law}: {r.message}")
        elif not r.tracking or r.within_limits is False:
            print(f"{law}: {r.verdict_text()}")


def _cell(value, width: int, spec: str = ".3g") -> str:
    with contextlib.suppress(TypeError, ValueError):
        if value is not None and math.isfinite(float(value)):
            return f"{float(value):{width}{spec}}"
    return f"{'-':>{width}s}"


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
