"""The command line of ``tsmc``: its commands, their arguments and the help they print."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NoReturn

from .. import __version__
from ..control.laws import LAWS
from ..simulation.scenarios import SCENARIOS
from . import arguments

DEFAULT_SCENARIO = "paper-3dof"
DEFAULT_OUT = Path("tsmc-out")

# The controller options the command sets (flag -> option).
CONTROLLER_FLAGS = {
    "--discretization": "discretization",
    "--estimator": "estimator",
    "--tde-tau": "tde_tau",
    "--eso-bandwidth": "eso_bandwidth",
    "--eso-order": "eso_order",
    "--velocity-filter": "velocity_filter",
    "--levant-lipschitz": "levant_lipschitz",
    "--delay": "delay",
    "--rate-limit": "rate_limit",
}

# The controller options that are also the scenario's drives (``Scenario.delay``,
# ``Scenario.rate_limit``): the flag sets both, the plant's and the controller's.
DRIVE_OPTIONS = ("delay", "rate_limit")

_GEOMETRIES = ("auto", "visual", "collision", "skeleton")


class _Parser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``prog: error: message`` and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def controller_options(args: argparse.Namespace) -> dict:
    """The controller options given on the command line (only those given), by option name."""
    return {name: getattr(args, name) for name in CONTROLLER_FLAGS.values() if hasattr(args, name)}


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
    _add_run(commands)
    commands.add_parser(
        "robots",
        help="list the robots tsmc can load, with nq and nv",
        description="List the shipped reference robots and the example-robot-data robots.",
    )
    commands.add_parser("scenarios", help="list the scenarios", description="List the scenarios.")
    commands.add_parser("laws", help="list the control laws", description="List the laws.")
    _add_sweep(commands)
    _add_tune(commands)
    _add_snapshot(commands)
    return parser


def _add_run(commands: argparse._SubParsersAction) -> None:
    """``tsmc run``: what to simulate, the controller's options, what to write."""
    run = commands.add_parser(
        "run",
        help="simulate laws on a scenario and write metrics, figures and a 3D replay",
        description=(
            "Simulate control laws in closed loop on a scenario, print a comparison table and "
            "write metrics.json, figures/, results/*.npz and snapshot.html to a new output "
            "directory. With no arguments: the paper's Example 1 (paper-3dof), every law."
        ),
    )
    _add_task(run)
    run.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"output directory, must not exist yet (default: {DEFAULT_OUT}, or the next free "
        f"{DEFAULT_OUT}-N)",
    )
    run.add_argument("--duration", type=arguments.positive, metavar="S", help="simulated time [s]")
    run.add_argument("--rate", type=arguments.positive, metavar="HZ", help="control rate [Hz]")
    _add_controller_options(run)
    run.add_argument(
        "--geometry",
        choices=_GEOMETRIES,
        default="auto",
        help="what the 3D replay draws (default: auto, visual meshes unless they are large)",
    )
    run.add_argument(
        "--replay",
        type=arguments.law,
        metavar="LAW",
        help="the law snapshot.html replays, one of the laws run (default: barrier if run, "
        "else the first)",
    )
    run.add_argument("--no-snapshot", action="store_true", help="do not write snapshot.html")
    run.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table")


def _add_task(run: argparse.ArgumentParser) -> None:
    """What ``tsmc run`` simulates: a scenario or a robot, the laws, the plant."""
    run.add_argument(
        "scenario",
        nargs="?",
        type=arguments.scenario_name,
        metavar="SCENARIO",
        help=f"one of: {', '.join(SCENARIOS)} (default: {DEFAULT_SCENARIO})",
    )
    run.add_argument(
        "--law",
        nargs="+",
        action="extend",  # --law a b and --law a --law b alike
        type=arguments.law,
        metavar="LAW",
        help=f"laws to run (default: all): {', '.join(LAWS)}",
    )
    run.add_argument(
        "--robot",
        type=arguments.robot,
        metavar="NAME|FILE",
        help="run a default tracking task (tsmc.robot_tracking) on this robot instead of a "
        "scenario: a name (see: tsmc robots) or the path of a URDF or MJCF file",
    )
    run.add_argument(
        "--plant",
        choices=("pinocchio", "mujoco"),
        help="the plant's physics engine (default: the scenario's, pinocchio): tsmc's own "
        "(ABA + RK4) or MuJoCo (pip install 'pin-tsmc[mujoco]')",
    )
    run.add_argument(
        "--substeps",
        type=arguments.positive_int,
        metavar="N",
        help="integrator steps per control period (default: as the plant needs)",
    )
    run.add_argument(
        "--armature",
        type=arguments.non_negative,
        metavar="KG_M2",
        help="with --robot: reflected rotor inertia added to every joint (URDFs have none)",
    )
    run.add_argument(
        "--package-dir",
        action="append",
        type=arguments.folder,
        metavar="DIR",
        help="with --robot: a folder where the URDF's package:// meshes resolve, searched "
        "before the URDF's ancestors, ROS_PACKAGE_PATH and example-robot-data's (repeatable)",
    )
    run.add_argument(
        "--mjcf",
        type=arguments.mjcf_file,
        metavar="FILE",
        help="the MuJoCo plant's MJCF (implies --plant mujoco): another model of the robot, "
        "its joints mapped by name or by --joint-map",
    )
    run.add_argument(
        "--joint-map",
        action="append",
        type=arguments.joint_pair,
        default=[],
        metavar="JOINT=MJCF_JOINT|order",
        help="with --mjcf: the MJCF's joint of a robot joint (repeatable), or 'order': the "
        "robot's joints to the MJCF's in order",
    )
    run.add_argument(
        "--frame",
        metavar="FRAME",
        help="with --robot: a task-space run instead (tsmc.frame_tracking): FRAME on a small "
        "circle, its errors in m and rad; 'tool' for the default frame (the tool on the last "
        "joint)",
    )
    run.add_argument(
        "--task-kind",
        choices=("position", "pose"),
        help="with --frame: control the frame's position (default) or its pose",
    )
    run.add_argument(
        "--lock",
        action="append",
        type=arguments.locked_joint,
        default=[],
        metavar="JOINT[=VALUE]",
        help="with --robot: hold a joint still, out of the model (a gripper's fingers), at "
        "VALUE [rad or m] or its neutral value (repeatable)",
    )


def _add_controller_options(run: argparse.ArgumentParser) -> None:
    """The controller's options of ``tsmc run`` (:data:`CONTROLLER_FLAGS`).

    Given only when asked for (SUPPRESS: absent from the namespace otherwise), so that a run
    without them asks nothing of the controller.
    """
    run.add_argument(
        "--discretization",
        type=arguments.discretization,
        default=argparse.SUPPRESS,
        metavar="{explicit,implicit}",
        help="how the controller discretizes its law (default: the scenario's, else explicit; "
        "panda-tracking: implicit)",
    )
    run.add_argument(
        "--estimator",
        type=arguments.estimator,
        default=argparse.SUPPRESS,
        metavar="{none,tde,eso}",
        help="disturbance estimator: tde (time-delay estimation), eso (extended-state "
        "observer: the error, its velocity and the disturbance from positions alone; for "
        "encoders and a velocity by difference) or none (default: the scenario's, else none; "
        "panda-tracking: tde)",
    )
    run.add_argument(
        "--tde-tau",
        type=arguments.non_negative,
        default=argparse.SUPPRESS,
        metavar="S",
        help="time constant of the TDE estimate's low-pass filter [s] (default: 0, none; "
        "with a delay of d periods, d periods)",
    )
    run.add_argument(
        "--eso-bandwidth",
        type=arguments.positive,
        default=argparse.SUPPRESS,
        metavar="W",
        help="the ESO's bandwidth [rad/s]: every pole of its error at exp(-W dt) (default 130)",
    )
    run.add_argument(
        "--eso-order",
        type=arguments.eso_order,
        default=argparse.SUPPRESS,
        metavar="{3,4}",
        help="the ESO's states: 3 (e, de, d) or 4 (e, de, d, dd: a ramp disturbance; default)",
    )
    run.add_argument(
        "--velocity-filter",
        type=arguments.velocity_filter,
        default=argparse.SUPPRESS,
        metavar="{none,levant}",
        help="levant: the velocity in s from Levant's robust exact differentiator of the "
        "measured error (implicit, model-free), not the measured one (default: none)",
    )
    run.add_argument(
        "--levant-lipschitz",
        type=arguments.positive,
        default=argparse.SUPPRESS,
        metavar="L",
        help="the differentiator's bound on the error's acceleration [rad/s^2] (default 200)",
    )
    run.add_argument(
        "--delay",
        type=arguments.non_negative_int,
        default=argparse.SUPPRESS,
        metavar="N",
        help="computation delay, whole control periods: the plant's drives apply each command "
        "N periods after the sample it was computed from (the holding torque before), and the "
        "controller compensates them (default: the scenario's, else 0; panda-hardware: 1)",
    )
    run.add_argument(
        "--rate-limit",
        type=arguments.positive,
        default=argparse.SUPPRESS,
        metavar="R",
        help="torque-rate limit of every actuated input [N m/s]: the plant's drives limit "
        "the applied torque's rate, the controller keeps its commands within it, and the "
        "verdict judges the commanded rate against it (du/limit) (default: the scenario's, "
        "else none; panda-hardware: 1000 on the arm's joints)",
    )
    run.add_argument(
        "--set",
        dest="gains",
        action="append",
        type=arguments.gain_setting,
        default=[],
        metavar="[LAW.]GAIN=VALUE",
        help="a gain of every law run that has it (eta=0.01), or of one law "
        "(theorem2.lam=8,8,4: one value per joint); repeatable; checked by the laws (see: "
        "tsmc laws, docs/gains.md)",
    )


def _add_tune(commands: argparse._SubParsersAction) -> None:
    """``tsmc tune``: gains found by Optuna from a TOML spec (extra: pin-tsmc[tune])."""
    tune = commands.add_parser(
        "tune",
        help="find robust gains of a law with Optuna from a TOML spec (extra: pin-tsmc[tune])",
        description=(
            "Tune a law's gains (TOML: scenario or robot, law, [space], objective, "
            "[constraints], samples, trials, seed, duration, [perturb], [options]; an example "
            "in examples/studies/) with Optuna, every trial a small study of the same paired "
            "draws, on local cores or a Dask cluster; print the best trials, write figures/ "
            "and print the best gains as TOML and as Python. Run the same command again to "
            "resume: finished trials are kept. Exit status: 0, 1 when no trial met the "
            "constraints, 130/143 on SIGINT/SIGTERM (the finished trials are kept)."
        ),
    )
    tune.add_argument("spec", type=Path, metavar="SPEC.toml", help="the tuning's spec")
    tune.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="the tuning's directory (default: tuning-<spec name>); the same spec there is resumed",
    )
    tune.add_argument(
        "--trials", type=arguments.positive_int, metavar="N", help="trials (default: the spec's)"
    )
    _add_where_and_output(tune, "the trials")


def _add_sweep(commands: argparse._SubParsersAction) -> None:
    """``tsmc sweep``: a study from a TOML spec, on local cores or a Dask cluster."""
    study = commands.add_parser(
        "sweep",
        help="run a gain sweep or Monte-Carlo study from a TOML spec (extra: pin-tsmc[sweep])",
        description=(
            "Run every law of a study spec (TOML: scenario or robot, laws, samples, seed, "
            "duration, [grid], [perturb]; examples in examples/studies/) on local cores or a "
            "Dask cluster, print a summary table and write runs.parquet, summary.csv, "
            "spec.json and figures/ to the output directory. Run the same command again to "
            "resume: finished runs are not made again. Every run's gains and options are "
            "checked by its law before any run starts. Exit status: 0 when every run is ok or "
            "diverged, 1 when a run raised or crashed (listed after the table; the study is "
            "written), 130/143/129 on SIGINT/SIGTERM/SIGHUP (the finished runs are kept)."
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
    _add_where_and_output(study, "the study")


def _add_where_and_output(command: argparse.ArgumentParser, what: str) -> None:
    """Where the runs go and what is shown: the options ``tsmc sweep`` and ``tsmc tune`` share."""
    command.add_argument(
        "--workers",
        type=arguments.positive_int,
        metavar="N",
        help="local worker processes, of the fork pool or of the local Dask cluster "
        "(default: one per core); not with --scheduler",
    )
    where = command.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help=f"a running Dask scheduler (tcp://host:8786) whose workers run {what}",
    )
    where.add_argument(
        "--executor",
        choices=("serial", "processes", "dask"),
        help="serial (this process), processes (forked local processes, the default) or dask "
        "(a local Dask cluster)",
    )
    command.add_argument("--no-figures", action="store_true", help="do not write figures/")
    command.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table")


def _add_snapshot(commands: argparse._SubParsersAction) -> None:
    """``tsmc snapshot``: the 3D replay of a saved result."""
    snap = commands.add_parser(
        "snapshot",
        help="write an animated 3D replay (HTML) of a saved result",
        description="Write a self-contained animated meshcat HTML replay of a results .npz.",
    )
    snap.add_argument("result", type=Path, metavar="RESULT.npz", help="a saved result")
    snap.add_argument(
        "--out", type=Path, required=True, metavar="FILE.html", help="the HTML file to write"
    )
    snap.add_argument("--geometry", choices=_GEOMETRIES, default="auto")
    snap.add_argument(
        "--robot",
        type=arguments.robot,
        metavar="NAME|FILE",
        help="the robot to draw (default: the one the result records; give it if that file "
        "has moved)",
    )
    snap.add_argument(
        "--package-dir",
        action="append",
        type=arguments.folder,
        metavar="DIR",
        help="a folder where the robot's package:// meshes resolve, searched before the "
        "URDF's ancestors, ROS_PACKAGE_PATH and example-robot-data's (repeatable)",
    )
