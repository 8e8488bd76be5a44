"""Simulation cost per control period, against what it cannot avoid doing, side by side.

Two measures. :func:`per_period`: over a bare hand-written RK4 loop on the same robot, which
does only what the simulator must: one compute() and 4 x substeps ``pin.aba`` calls per control
period, with the state update of RK4 (the same plant terms: URDF friction, the scenario's
disturbance). :func:`over_dynamics`: over its dynamics and control alone, one compute() and
4 x substeps ``pin.aba`` per period and nothing else (issue 11's measure), on a 2-joint arm
(its default task, and the same under every plant term: friction with stiction, springs, a
disturbance, torque limits) and on the panda. The ratios are the simulator's overhead: the
plant's arithmetic between the ``aba`` calls, recording, the reference, the divergence test,
and the scenario's own disturbance.

Both are timed in CPU time of the thread (``time.thread_time``): every side is single-threaded
and never waits, and on a shared machine the time the thread was not running is not its cost
(at a load average of about 3 on two cores, the quartiles of the wall-clock ratios were
10-40 % apart, those of thread time 1-3 %).
"""

from __future__ import annotations

import math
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

    start = time.thread_time()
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
    return (time.thread_time() - start) / steps


def per_period(scenarios=("paper-3dof", "panda-tracking"), law="theorem2", steps=2000, repeat=7):
    """``{scenario: Ratio}``: simulate() per control period over the bare RK4 loop."""
    out = {}
    for name in scenarios:
        # The law explicit, as the bare loop runs it (panda-tracking's own default is implicit +
        # TDE): the same control work on both sides of the ratio.
        sc = tsmc.scenario(name).with_options(substeps=1, controller_options={})
        duration = steps / sc.control_rate
        ratios, sims, bares = [], [], []
        tsmc.simulate(sc, law, duration=duration)  # warm up
        _bare_loop(sc, law, steps)
        for _ in range(repeat):
            start = time.thread_time()
            tsmc.simulate(sc, law, duration=duration)
            sim = (time.thread_time() - start) / steps
            bare = _bare_loop(sc, law, steps)
            ratios.append(sim / bare)
            sims.append(sim)
            bares.append(bare)
        out[name] = Ratio.of(ratios, sims, bares)
    return out


ARM2 = """<robot name="arm2">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0.15 0 0"/><mass value="1.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="fore"><inertial><origin xyz="0.12 0 0"/><mass value="0.8"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="20" velocity="10"/>
    <dynamics damping="0.05" friction="0.1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
    <dynamics damping="0.03" friction="0.05"/></joint>
</robot>"""
"""A 2-link arm in the vertical plane, with viscous and Coulomb friction on both joints."""

_WOBBLE = np.array([0.2, 0.1])  # [N m]


def _wobble(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    return _WOBBLE * math.sin(3.0 * t)


def arm2() -> tsmc.Scenario:
    """The 2-joint arm's default task (``tsmc run --robot arm2.urdf``), one RK4 substep."""
    return tsmc.robot_tracking(tsmc.load_robot(ARM2)).with_options(substeps=1)


def arm2_every_term() -> tsmc.Scenario:
    """The same task under every plant term.

    Friction with stiction, springs, torque limits and a sinusoidal disturbance at every RK4
    stage (one numpy product, 0.3 µs a call).
    """
    return arm2().with_options(
        name="arm2-every-term",
        stiffness=np.array([0.5, 0.2]),
        disturbance=_wobble,
        torque_limit=True,
    )


CASES = {
    "2-joint arm, default task": arm2,
    "2-joint arm, every plant term": arm2_every_term,
    "panda-tracking": lambda: tsmc.scenario("panda-tracking").with_options(
        substeps=1,
        controller_options={},  # theorem2 explicit, as the table has always measured
    ),
}
"""The scenarios of :func:`over_dynamics`, by the name its table gives them."""


def _dynamics_loop(sc: tsmc.Scenario, law: str, backend: str, run: tsmc.SimulationResult):
    """A plain loop of one compute() and 4 x substeps ``pin.aba`` per period, along ``run``.

    The states, references and torques are ``run``'s, so that the law and ABA see what they
    saw in the simulation; the loop returns seconds per period.
    """
    robot = tsmc.load_robot(sc.robot)
    model = robot.model.copy()
    data = model.createData()
    controller = tsmc.TSMCController(
        robot,
        law,
        known=sc.known,
        actuated=sc.actuated,
        outputs=sc.outputs,
        backend=backend,
        **sc.controller_options,
        **sc.gains_for(law),
    )
    h = 1.0 / sc.control_rate
    n_aba = 4 * run.substeps
    arrays = (run.q, run.dq, run.qd, run.dqd, run.ddqd, run.tau)
    rows = list(zip(*([row.copy() for row in array] for array in arrays), strict=True))
    aba, compute = pin.aba, controller.compute

    def loop() -> float:
        controller.reset()
        start = time.thread_time()
        for q, dq, qd, dqd, ddqd, tau in rows:
            compute(q, dq, qd, dqd, ddqd, h)
            for _ in range(n_aba):
                aba(model, data, q, dq, tau)
        return (time.thread_time() - start) / len(rows)

    return loop


def over_dynamics(
    cases=tuple(CASES), backends=("numba", "python"), law="theorem2", steps=2000, repeat=7
) -> dict:
    """``{(case, backend): Ratio}``: simulate() per period over compute() + 4 x substeps aba.

    The whole of ``simulate(scenario, law, duration=steps periods)`` (setting up, the loop,
    the result) per control period, against a plain loop of one ``compute()`` and
    4 x substeps ``pin.aba`` per period on the same states (what the run cannot avoid).
    ``backend`` is simulate's, which the controller and the plant both use. The two sides
    are timed alternately, ``repeat`` times, after a warm-up run of each.
    """
    out = {}
    for name in cases:
        sc = CASES[name]()
        duration = steps / sc.control_rate
        for backend in backends:
            run = tsmc.simulate(sc, law, duration=duration, backend=backend)  # warm up
            if not run.ok:
                raise RuntimeError(f"{name}: {run.message}")
            bare = _dynamics_loop(sc, law, backend, run)
            bare()
            ratios, sims, bares = [], [], []
            for _ in range(repeat):
                start = time.thread_time()
                tsmc.simulate(sc, law, duration=duration, backend=backend)
                sim = (time.thread_time() - start) / steps
                base = bare()
                ratios.append(sim / base)
                sims.append(sim)
                bares.append(base)
            out[name, backend] = Ratio.of(ratios, sims, bares)
    return out
