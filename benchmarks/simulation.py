"""Simulation cost per control period, over a bare hand-written RK4 loop on the same robot.

The bare loop does only what the simulator must: one compute() and 4 x substeps ``pin.aba``
calls per control period, with the state update of RK4 (the same plant terms: URDF friction,
the scenario's disturbance). The ratio is the simulator's overhead: recording, the plant's
bookkeeping, progress reporting.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

import tsmc

from .timing import Ratio


def _bare_loop(sc: tsmc.Scenario, law: str, steps: int) -> float:
    robot = tsmc.load_robot(sc.robot)
    model, data = robot.model, robot.data()
    controller = tsmc.TSMCController(robot, law, known=sc.known, **sc.gains_for(law))
    damping, coulomb = robot.damping, robot.friction
    dist = sc.disturbance
    q, dq = np.array(sc.q0, dtype=float), np.zeros(robot.nv)
    h = 1.0 / sc.control_rate

    def f(t, q, v, tau):
        tau_net = tau - damping * v - coulomb * np.sign(v)
        if dist is not None:
            tau_net = tau_net + dist(t, q, v)
        return pin.aba(model, data, q, v, tau_net)

    start = time.perf_counter()
    for k in range(steps):
        t = k * h
        qd, dqd, ddqd = sc.reference(t)
        tau = controller.compute(q, dq, qd, dqd, ddqd, h)
        a1 = f(t, q, dq, tau)
        v2 = dq + 0.5 * h * a1
        a2 = f(t + 0.5 * h, q + 0.5 * h * dq, v2, tau)
        v3 = dq + 0.5 * h * a2
        a3 = f(t + 0.5 * h, q + 0.5 * h * v2, v3, tau)
        v4 = dq + h * a3
        a4 = f(t + h, q + h * v3, v4, tau)
        q = q + (h / 6.0) * (dq + 2 * v2 + 2 * v3 + v4)
        dq = dq + (h / 6.0) * (a1 + 2 * a2 + 2 * a3 + a4)
    return (time.perf_counter() - start) / steps


def per_period(scenarios=("paper-3dof", "panda-tracking"), law="theorem2", steps=2000, repeat=7):
    """``{scenario: Ratio}``: simulate() per control period over the bare RK4 loop."""
    import statistics

    out = {}
    for name in scenarios:
        sc = tsmc.scenario(name).with_options(substeps=1)
        duration = steps / sc.control_rate
        ratios, sims, bares = [], [], []
        tsmc.simulate(sc, law, duration=duration)  # warm up
        _bare_loop(sc, law, steps)
        for _ in range(repeat):
            start = time.perf_counter()
            tsmc.simulate(sc, law, duration=duration)
            sim = (time.perf_counter() - start) / steps
            bare = _bare_loop(sc, law, steps)
            ratios.append(sim / bare)
            sims.append(sim)
            bares.append(bare)
        quartiles = statistics.quantiles(ratios, n=4)
        out[name] = Ratio(
            statistics.median(ratios),
            quartiles[0],
            quartiles[2],
            statistics.median(sims) * 1e6,
            statistics.median(bares) * 1e6,
        )
    return out
