"""Structural facts behind the benchmarks (never wall-clock time) and the scripts' shape."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
import tsmc.step

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks import latency, loop, scaling, simulation, timing

COUNTED = ["rnea", "crba", "aba", "computeMinverse", "nonLinearEffects", "difference"]


@pytest.fixture
def calls(monkeypatch):
    """Count calls of Pinocchio's dynamics functions made through the ``pin`` module."""
    counts = dict.fromkeys(COUNTED, 0)
    for name in COUNTED:
        original = getattr(pin, name)

        def counted(*args, _name=name, _original=original, **kwargs):
            counts[_name] += 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(pin, name, counted)
    return counts


BACKENDS = ["python", "numba"] if tsmc.step.available() else ["python"]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("law", tsmc.LAWS)
@pytest.mark.parametrize("robot", ["panda", "mobayen2021_3dof", "ur5"])
def test_fully_actuated_step_is_one_rnea_and_nothing_else(robot, law, backend, calls):
    r = tsmc.load_robot(robot)
    controller = tsmc.TSMCController(r, law, backend=backend)
    q, dq, qd, dqd, ddqd = latency.state(r)
    for name in calls:
        calls[name] = 0
    controller.compute(q, dq, qd, dqd, ddqd)
    assert calls == {
        "rnea": 1,
        "crba": 0,
        "aba": 0,
        "computeMinverse": 0,
        "nonLinearEffects": 0,
        "difference": 0,
    }


@pytest.mark.parametrize("backend", BACKENDS)
def test_continuous_joints_add_one_difference_and_no_other_call(backend, calls):
    r = tsmc.load_robot("kinova")
    controller = tsmc.TSMCController(r, "theorem2", backend=backend)
    q, dq, qd, dqd, ddqd = latency.state(r)
    for name in calls:
        calls[name] = 0
    controller.compute(q, dq, qd, dqd, ddqd)
    assert calls["rnea"] == 1 and calls["difference"] == 1
    assert calls["crba"] == calls["aba"] == calls["computeMinverse"] == 0


def test_underactuated_step_is_one_rnea_and_one_minverse(calls):
    controller = tsmc.TSMCController(
        "mobayen2021_pendulum", "theorem2", actuated=["arm_joint"], outputs=["pendulum_joint"]
    )
    for name in calls:
        calls[name] = 0
    controller.compute(np.array([0.1, 0.2]), np.zeros(2), np.zeros(2))
    assert calls["rnea"] == 1 and calls["computeMinverse"] == 1
    assert calls["crba"] == calls["aba"] == 0


def test_ratio_reports_median_quartiles_and_10_90_range_of_interleaved_rounds():
    r = timing.ratio(lambda: sum(range(200)), lambda: sum(range(20)), number=50, repeat=5)
    assert r.p10 <= r.q1 <= r.median <= r.q3 <= r.p90
    assert all(math.isfinite(x) and x > 0 for x in (r.median, r.a_us, r.b_us, r.p10))
    assert r.cell() == f"{r.median:.2f} [{r.p10:.2f}–{r.p90:.2f}]"
    # Built positionally as before (median, q1, q3, a_us, b_us): the quartiles are its spread.
    assert timing.Ratio(2.0, 1.5, 2.5, 1.0, 0.5).cell() == "2.00 [1.50–2.50]"


def test_ratio_of_few_rounds_stays_inside_the_observed_range():
    median, p10, p90, q1, q3 = timing.spread([1.0, 10.0, 2.0])
    assert 1.0 <= p10 <= q1 <= median == 2.0 <= q3 <= p90 <= 10.0


def test_statements_are_timed_as_direct_calls_in_their_namespace():
    calls = []
    ns = {"f": calls.append}
    r = timing.ratio("f(1); f(2)", "f(3)", number=10, repeat=3, namespace=ns)
    assert r.median > 0 and calls.count(1) == calls.count(2) == calls.count(3) == 40


def test_the_measured_call_is_issue_11s_form():
    """Direct calls, every input given including dt, against one bare rnea on the same state."""
    assert latency.COMPUTE == "controller.compute(q, dq, qd, dqd, ddqd, dt)"
    assert latency.RNEA == "pin.rnea(model, data, q, dq, a)"
    robot = tsmc.load_robot("mobayen2021_3dof")
    ns = latency.namespace(tsmc.TSMCController(robot, "theorem2"), robot)
    assert type(ns["dt"]) is float
    exec(latency.COMPUTE, ns)
    exec(latency.RNEA, ns)


def test_call_forms_table_has_a_ratio_per_law_and_form():
    table = latency.call_forms("mobayen2021_3dof", ("theorem2",), 20, 2, BACKENDS[-1])
    assert set(table) == {("theorem2", form) for form in latency.CALL_FORMS}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


def test_loop_table_times_compute_in_every_mode():
    table = loop.in_loop("mobayen2021_3dof", rate=5000.0, ticks=5, rounds=1)
    assert set(table) == set(loop.MODES)
    assert all(0 < p10 <= median <= p90 <= p99 for median, p10, p90, p99 in table.values())


def test_latency_table_has_a_ratio_per_robot_and_law():
    table = latency.fully_actuated(["mobayen2021_3dof"], ["theorem2", "smc"], number=20, repeat=2)
    assert set(table["mobayen2021_3dof"]) == {"theorem2", "smc"}
    assert all(isinstance(r, timing.Ratio) for r in table["mobayen2021_3dof"].values())


def test_generated_chain_has_n_joints_and_loads_cleanly():
    for n in (2, 7, 30):
        robot = tsmc.load_robot(scaling.chain_urdf(n))
        assert robot.nq == robot.nv == n
        tau = pin.rnea(robot.model, robot.data(), robot.neutral(), np.zeros(n), np.zeros(n))
        assert np.all(np.isfinite(tau))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    "options", list(latency.DISCRETIZATIONS.values()), ids=list(latency.DISCRETIZATIONS)
)
def test_implicit_and_tde_steps_are_one_rnea_and_nothing_else(options, backend, calls):
    r = tsmc.load_robot("panda")
    controller = tsmc.TSMCController(r, "theorem2", backend=backend, **options)
    q, dq, qd, dqd, ddqd = latency.state(r)
    for name in calls:
        calls[name] = 0
    controller.compute(q, dq, qd, dqd, ddqd)
    assert calls["rnea"] == 1 and sum(calls.values()) == 1


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("options", list(latency.DRIVES.values()), ids=list(latency.DRIVES))
def test_a_step_within_the_limits_is_one_rnea_and_held_adds_one_crba(options, backend, calls):
    """On real drives (issue 24): within both limits, nothing but the rnea.

    Held at a limit, the crba whose Cholesky solve tells the step what was applied (the first
    call of a rate-limited controller also computes the holding torque: one rnea more, once).
    """
    r = tsmc.load_robot("panda")
    controller = tsmc.TSMCController(
        r, "theorem2", backend=backend, discretization="implicit", estimator="tde", **options
    )
    q, dq, qd, dqd, ddqd = latency.state(r)
    controller.compute(qd, dqd, qd, dqd, ddqd)
    for name in calls:
        calls[name] = 0
    controller.compute(qd, dqd, qd, dqd, ddqd)
    assert not controller.state.saturated.any() and not controller.state.rate_limited.any()
    assert calls["rnea"] == 1 and sum(calls.values()) == 1
    if options:
        controller.effort_limit = 1e-3  # now every input is held
        for name in calls:
            calls[name] = 0
        controller.compute(q, dq, qd, dqd, ddqd)
        assert controller.state.saturated.all()
        assert calls["rnea"] == 1 and calls["crba"] == 1 and sum(calls.values()) == 2


def test_drives_table_has_a_ratio_per_law_option_and_hold():
    table = latency.drives("mobayen2021_3dof", ("theorem2",), 20, 2, BACKENDS[-1])
    assert set(table) == {("theorem2", o, h) for o in latency.DRIVES for h in (False, True)}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


def test_sensing_table_has_a_ratio_per_law_estimator_and_call():
    table = latency.sensing("mobayen2021_3dof", ("theorem2",), 20, 2, BACKENDS[-1])
    forms = {
        name: ("q, dq", "q, None") if latency.velocity_free(o) else ("q, dq",)
        for name, o in latency.SENSING.items()
    }
    assert set(table) == {("theorem2", n, f) for n in latency.SENSING for f in forms[n]}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


def test_task_space_table_has_a_ratio_per_law_and_kind():
    table = latency.task_space(laws=("theorem2",), number=20, repeat=3, backend="python")
    assert set(table) == {("theorem2", "position"), ("theorem2", "pose")}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


def test_task_space_pieces_have_a_ratio_each_and_the_whole_call():
    pieces = latency.task_space_pieces(number=20, repeat=3, backend="python")
    assert set(pieces) == set(latency.TASK_PIECES) and "the whole `compute()`" in pieces
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in pieces.values())


def test_tuning_overhead_has_both_ratios():
    pytest.importorskip("optuna")
    pytest.importorskip("pyarrow")
    from benchmarks import studies

    ratios = studies.tuning_overhead(trials=2, samples=2, duration=0.2, repeat=1)
    assert set(ratios) == {"per trial", "one sweep"}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in ratios.values())


def test_discretization_table_has_a_ratio_per_law_discretization_and_backend():
    table = latency.discretized("mobayen2021_3dof", ("theorem2",), 20, 2, tuple(BACKENDS))
    assert set(table) == {("theorem2", d, b) for d in latency.DISCRETIZATIONS for b in BACKENDS}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


def test_simulation_overhead_table_has_a_ratio_per_scenario_and_backend():
    cases = tuple(simulation.CASES)
    table = simulation.over_dynamics(cases, tuple(BACKENDS), steps=20, repeat=2)
    assert set(table) == {(c, b) for c in cases for b in BACKENDS}
    assert all(isinstance(r, timing.Ratio) and r.median > 0 for r in table.values())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("substeps", [1, 3])
def test_a_simulated_period_is_one_rnea_and_four_aba_per_substep(substeps, backend, calls):
    """What simulate's loop adds to compute()'s one RNEA: 4 x substeps ABA, nothing else.

    panda-tracking's plant has no Coulomb friction, so no stiction step (with its CRBA and
    extra ABA) ever runs; the difference of two run lengths removes the set-up's calls.
    """
    sc = tsmc.scenario("panda-tracking").with_options(substeps=substeps)
    counts = []
    for periods in (5, 8):
        for name in calls:
            calls[name] = 0
        tsmc.simulate(sc, "theorem2", duration=periods * 1e-3, backend=backend)
        counts.append(dict(calls))
    per_period = {name: (counts[1][name] - counts[0][name]) / 3 for name in calls}
    assert per_period == {
        "rnea": 1,
        "crba": 0,
        "aba": 4 * substeps,
        "computeMinverse": 0,
        "nonLinearEffects": 0,
        "difference": 0,
    }


def test_engines_table_has_both_ratios_per_scenario():
    pytest.importorskip("mujoco")
    from benchmarks import engines

    results = engines.mujoco_over_pinocchio(scenarios=("paper-3dof",), number=20, repeat=2)
    (line,) = [x for x in engines.table(results) if x.startswith("| paper-3dof")]
    assert "(2 MuJoCo steps, 1 RK4)" in line and line.count("[") == 2
    r = results["paper-3dof"]
    assert r["default"].median > 0 and r["one step"].median > 0
