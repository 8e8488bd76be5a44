"""``tsmc robots``, ``tsmc scenarios`` and ``tsmc laws``: what the command can run, listed."""

from __future__ import annotations

from dataclasses import fields

from ..control.laws import REGISTRY
from ..exceptions import TsmcError
from ..robots.robot import available_robots, load_robot
from ..simulation.scenarios import SCENARIOS


def list_robots() -> int:
    """Print every robot tsmc can load, with nq, nv and where it comes from; exit status 0.

    A robot that cannot load (a broken file in the installed example-robot-data) is listed
    with the reason.
    """
    print(f"{'name':28s} {'nq':>3s} {'nv':>3s}  source")
    for name, where in available_robots().items():
        try:
            robot = load_robot(name)
        except TsmcError as exc:  # a broken file in the installed example-robot-data
            print(f"{name:28s} {'-':>3s} {'-':>3s}  {where} (cannot load: {exc})")
            continue
        print(f"{name:28s} {robot.nq:3d} {robot.nv:3d}  {where}")
    return 0


def list_scenarios() -> int:
    """Print every scenario with its description; exit status 0."""
    for name, build in SCENARIOS.items():
        print(f"{name:24s} {build().description}")
    return 0


def list_laws() -> int:
    """Print every law with its equations and summary, then its gains' defaults; status 0.

    The gains are the names ``tsmc run --set`` takes (their symbols, equations and units:
    the law's gains dataclass, e.g. :class:`tsmc.control.laws.Theorem2Gains`).
    """
    for name, spec in REGISTRY.items():
        print(f"{name:18s} {spec.equations:28s} {spec.summary}")
        defaults = " ".join(f"{f.name}={f.default:g}" for f in fields(spec.gains))
        print(f"{'':18s} gains: {defaults}")
    return 0
