"""Regenerate tests/data/torques_before_limits.npz: the torques of tsmc before issue 24.

Run from a checkout of f766d00 (the last commit before the controller knew delays and
limits): ``python tests/data/make_torques_before_limits.py OUT.npz``. The cases are listed in
tests/test_limits.py (``BEFORE_LIMITS``), which replays them on today's controller with
``delay=0`` and no limit that binds and asserts the same torques to the bit.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

import tsmc

CASES = {
    "theorem2-explicit": ("theorem2", {}),
    "theorem2-implicit-tde": ("theorem2", {"discretization": "implicit", "estimator": "tde"}),
    "theorem2-implicit-tde-tau": (
        "theorem2",
        {"discretization": "implicit", "estimator": "tde", "tde_tau": 2e-3},
    ),
    "barrier-explicit": ("barrier", {"eps": 0.05}),
    "barrier-implicit-tde": (
        "barrier",
        {"eps": 0.05, "discretization": "implicit", "estimator": "tde"},
    ),
    "super_twisting-implicit": ("super_twisting", {"discretization": "implicit"}),
    "computed_torque": ("computed_torque", {}),
    "smc-tde": ("smc", {"estimator": "tde"}),
}
ROBOTS = ("mobayen2021_3dof", "mobayen2021_pendulum")
STEPS = 300


def rows(robot: tsmc.Robot, seed: int) -> list[tuple[np.ndarray, ...]]:
    """A smooth random walk of states near a reference (so that laws latch and adapt)."""
    rng = np.random.default_rng(seed)
    model = robot.model
    q = np.zeros(model.nq) + rng.uniform(-0.1, 0.1, model.nq)
    dq = np.zeros(model.nv)
    out = []
    for k in range(STEPS):
        t = k * 1e-3
        qd = 0.2 * np.sin(2 * t + np.arange(model.nq))
        dqd = 0.4 * np.cos(2 * t + np.arange(model.nv))
        ddqd = -0.8 * np.sin(2 * t + np.arange(model.nv))
        dq = 0.9 * dq + rng.normal(0, 0.05, model.nv)
        q = q + 1e-3 * dq + 0.02 * (qd - q)
        out.append((q.copy(), dq.copy(), qd, dqd, ddqd))
    return out


def torques(robot_name: str, law: str, options: dict, backend: str) -> np.ndarray:
    robot = tsmc.load_robot(robot_name)
    kwargs = dict(options)
    if robot_name == "mobayen2021_pendulum":
        kwargs.update(actuated=["arm_joint"], outputs=["pendulum_joint"])
    controller = tsmc.TSMCController(robot, law, backend=backend, **kwargs)
    return np.array([controller.compute(*row, dt=1e-3) for row in rows(robot, 11)])


def main(path: str) -> None:
    warnings.simplefilter("ignore")
    data = {}
    for robot_name in ROBOTS:
        for case, (law, options) in CASES.items():
            data[f"{robot_name}/{case}"] = torques(robot_name, law, options, "python")
    np.savez_compressed(path, **data)


if __name__ == "__main__":
    main(sys.argv[1])
