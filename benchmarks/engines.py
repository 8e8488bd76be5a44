"""The MuJoCo plant's cost per control period against tsmc's own plant, side by side.

Each round advances both plants over ``number`` control periods from the scenario's start,
gravity's torque held, in interleaved rounds; the plants alone (no controller,
no recording), each at its default number of steps per period (tsmc: RK4 substeps from
``stable_substeps``; MuJoCo: steps of at most ``tsmc.mujoco.DEFAULT_STEP``) and MuJoCo at one
step per period. Run by ``python -m benchmarks`` when the ``mujoco`` extra is installed.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import tsmc
from tsmc.simulation.plants.rk4 import RK4Plant
from tsmc.simulation.plants.steps import stable_substeps

from .timing import Ratio, ratio


def available() -> bool:
    """Whether the ``mujoco`` extra is installed (the table is left out without it)."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


# Periods after which the plant is started again from the scenario's state: held at gravity's
# torque with no control, the panda's fingers drift off and blow up after about 3 s, and a
# blown-up state (which MuJoCo no longer resets) is not what a control period costs.
RESTART = 100


def _advancer(plant, q, dq, tau, dt: float, substeps: int):
    plant.start(q, dq)
    plant.hold(tau)
    periods = [0]

    def advance() -> None:
        periods[0] += 1
        if periods[0] == RESTART:  # (one start per 100 periods: both plants alike)
            periods[0] = 0
            plant.start(q, dq)
        plant.hold(tau)
        plant.advance(0.0, dt, substeps)

    return advance


def mujoco_over_pinocchio(
    scenarios=("panda-tracking", "paper-3dof"), number: int = 500, repeat: int = 9
) -> dict[str, dict[str, Ratio | int]]:
    """Per scenario: MuJoCo's advance over tsmc's, at MuJoCo's default steps and at one."""
    from tsmc.mujoco import MujocoPlant, substeps_for

    out = {}
    for name in scenarios:
        sc = tsmc.scenario(name)
        robot = tsmc.load_robot(sc.robot)
        actuated = np.arange(robot.nv)
        q = np.array(sc.q0, dtype=float)
        dq = np.zeros(robot.nv) if sc.dq0 is None else np.array(sc.dq0, dtype=float)
        backend = "numba" if tsmc.step.available() else "python"
        ours = RK4Plant(sc, robot, actuated, backend=backend)
        theirs = MujocoPlant(sc, robot, actuated)
        # Gravity held: the arm stays about where it starts over the rounds.
        tau = pin.rnea(
            robot.model, robot.model.createData(), q, np.zeros(robot.nv), np.zeros(robot.nv)
        )
        dt = 1.0 / sc.control_rate
        n_ours, n_theirs = stable_substeps(ours, q, dt), substeps_for(theirs, q, dt)
        pin_advance = _advancer(ours, q, dq, tau, dt, n_ours)
        out[name] = {
            "default": ratio(
                _advancer(theirs, q, dq, tau, dt, n_theirs), pin_advance, number, repeat
            ),
            "one step": ratio(_advancer(theirs, q, dq, tau, dt, 1), pin_advance, number, repeat),
            "rk4 substeps": n_ours,
            "mujoco steps": n_theirs,
        }
    return out


def table(results: dict) -> list[str]:
    """Markdown lines for ``python -m benchmarks``."""
    lines = [
        "### MuJoCo plant / tsmc's plant, one control period, the plants alone (median [10–90 %])",
        "",
        "| scenario | MuJoCo, default steps | MuJoCo, one step | tsmc [µs] | MuJoCo [µs] |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        default, one = r["default"], r["one step"]
        lines.append(
            f"| {name} ({r['mujoco steps']} MuJoCo steps, {r['rk4 substeps']} RK4) | "
            f"{default.cell()} | {one.cell()} | {default.b_us:.1f} | {default.a_us:.1f} |"
        )
    lines.append("")
    return lines
