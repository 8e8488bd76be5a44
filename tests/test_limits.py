"""The controller on real drives (issue 24): delay compensation, effort and rate limits, windup.

What the controller returns is checked against independent computations: the prediction of s
over the commands in flight by hand on a unit double integrator (q̈ = τ, tests/robots.py's
``UNIT``), the torques of tsmc before it knew delays and limits (tests/data/, made by
tests/data/make_torques_before_limits.py from f766d00), and the limits themselves on every
command (hypothesis). The drives' side (the plant's delay and rate limit) is tests/test_drives.py.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tsmc
from robots import robot
from tsmc import InvalidInputError, TSMCController, simulate
from tsmc.control import step as step_module

DATA = Path(__file__).parent / "data"
T = 1e-3


def states(model: pin.Model, n: int, seed: int, spread: float = 0.2):
    """The n random states (q, q̇, q_d, q̇_d, q̈_d) near each other (so that laws adapt and latch)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (
            rng.uniform(-spread, spread, model.nq),
            rng.uniform(-spread, spread, model.nv),
            rng.uniform(-spread, spread, model.nq),
            rng.uniform(-spread, spread, model.nv),
            rng.uniform(-spread, spread, model.nv),
        )


# --- the prediction over the commands in flight ---------------------------------------------

K, PHI, LAM = 2.0, 0.05, 3.0


def boundary_layer_w(st: float, implicit: bool) -> float:
    """The robust term w = K sat(s̃/φ), or its implicit form: x = s̃ − T K sat(x/φ), w = (s̃ − x)/T."""
    if not implicit:
        return K * max(-1.0, min(1.0, st / PHI))
    inside = st * PHI / (PHI + T * K)
    x = inside if abs(st) <= PHI + T * K else st - T * K * math.copysign(1.0, st)
    return (st - x) / T


@pytest.mark.parametrize("estimator", [None, "tde"])
@pytest.mark.parametrize("discretization", ["explicit", "implicit"])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_the_law_is_solved_at_s_predicted_over_the_d_commands_in_flight(
    d, discretization, estimator
):
    """On q̈ = τ: u_k = q̈_d − λė − w(s̃) − d̂, s̃ = s_k + T(d·d̂ − Σ r_{k−d..k−1}), by hand.

    r = w + d̂ is each step's robust command; before the first command arrives the drives
    apply the holding torque (u = 0 here: r = q̈_d − λė of the first sample). TDE compares the
    last period's ṡ with the r applied over it, r_{k−d−1}: d̂ = (s_k − s_{k−1})/T + r_{k−d−1}.
    """
    controller = TSMCController(
        robot("unit"),
        "boundary_layer",
        lam=LAM,
        K=K,
        phi=PHI,
        delay=d,
        discretization=discretization,
        estimator=estimator,
        tde_tau=0.0,
        backend="python",
    )
    history: list[float] = []  # r of every step, oldest first
    s_prev = None
    for k, (q, dq, qd, dqd, ddqd) in enumerate(states(robot("unit").model, 40, seed=d)):
        e, de = q[0] - qd[0], dq[0] - dqd[0]
        s = de + LAM * e
        if k == 0:
            hold = ddqd[0] - LAM * de
            history = [hold] * (d + 1)  # the applied one and the d in flight
        dhat = 0.0 if estimator is None or s_prev is None else (s - s_prev) / T + history[-d - 1]
        st = s + T * (d * dhat - sum(history[-d:]))
        w = boundary_layer_w(st, discretization == "implicit")
        expected = ddqd[0] - LAM * de - w - dhat
        u = controller.compute(q, dq, qd, dqd, ddqd, dt=T)
        assert u[0] == pytest.approx(expected, rel=1e-12, abs=1e-12), k
        history.append(w + dhat)
        s_prev = s
    assert abs(st - s) > 1e-3  # (the prediction does move s)


@pytest.mark.parametrize(
    "law", ["theorem2", "barrier", "boundary_layer", "super_twisting", "computed_torque"]
)
def test_a_delay_changes_the_command_and_delay_zero_does_not(law):
    model = robot("mobayen2021_3dof").model
    rows = list(states(model, 30, seed=3))
    plain, zero, one = (
        TSMCController(robot("mobayen2021_3dof"), law, **options)
        for options in ({}, {"delay": 0}, {"delay": 1})
    )
    a = np.array([plain.compute(*row) for row in rows])
    b = np.array([zero.compute(*row) for row in rows])
    c = np.array([one.compute(*row) for row in rows])
    np.testing.assert_array_equal(b, a)
    assert np.abs(c - a).max() > 1e-6


# --- the torques of before: delay 0 and limits that never bind ------------------------------


def _before_cases():
    spec = __import__("importlib.util").util.spec_from_file_location(
        "make_torques_before_limits", DATA / "make_torques_before_limits.py"
    )
    module = __import__("importlib.util").util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


BEFORE = _before_cases()


@pytest.mark.parametrize("backend", ["python", "numba"])
@pytest.mark.parametrize(
    "limits",
    [{}, {"delay": 0, "saturate": True, "effort_limit": 1e12, "rate_limit": 1e15}],
    ids=["no-limits", "limits-that-never-bind"],
)
@pytest.mark.parametrize("robot_name", BEFORE.ROBOTS)
@pytest.mark.parametrize("case", list(BEFORE.CASES))
def test_delay_zero_and_limits_that_never_bind_give_the_torques_of_before_to_the_bit(
    case, robot_name, limits, backend
):
    if backend == "numba" and not step_module.available():
        pytest.skip("numba not installed")
    before = np.load(DATA / "torques_before_limits.npz")[f"{robot_name}/{case}"]
    law, options = BEFORE.CASES[case]
    rob = tsmc.load_robot(robot_name)
    kwargs = dict(options, **limits, backend=backend)
    if robot_name == "mobayen2021_pendulum":
        kwargs.update(actuated=["arm_joint"], outputs=["pendulum_joint"])
    controller = TSMCController(rob, law, **kwargs)
    now = np.array([controller.compute(*row, dt=T) for row in BEFORE.rows(rob, 11)])
    np.testing.assert_array_equal(now, before)
    assert not controller.state.saturated.any() and not controller.state.rate_limited.any()


# --- the command is inside both limits, always ----------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    law=st.sampled_from(tsmc.LAWS),
    discretization=st.sampled_from(["explicit", "implicit"]),
    estimator=st.sampled_from([None, "tde"]),
    delay=st.integers(0, 2),
    effort=st.floats(0.5, 200.0),
    rate=st.floats(1.0, 1e5),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_returned_command_is_within_the_effort_and_rate_limits(
    law, discretization, estimator, delay, effort, rate, seed
):
    """Every command: |u| ≤ limit, |u − u_prev| ≤ rate·T (the first from the holding torque)."""
    rob = robot("mobayen2021_3dof")
    controller = TSMCController(
        rob,
        law,
        saturate=True,
        effort_limit=effort,
        rate_limit=rate,
        delay=delay,
        discretization=discretization,
        estimator=estimator,
    )
    rows = list(states(rob.model, 25, seed=seed, spread=1.0))
    previous = controller.holding_torque(rows[0][0], rows[0][1])
    assert np.all(np.abs(previous) <= effort)
    for row in rows:
        u = controller.compute(*row, dt=T)
        assert np.all(np.abs(u) <= effort * (1 + 1e-15))
        assert np.all(np.abs(u - previous) <= rate * T * (1 + 1e-12) + 1e-12)
        state = controller.state
        moved = np.abs(u - previous) >= rate * T * (1 - 1e-9)
        assert np.all(state.rate_limited <= moved)  # flagged only where held at the band
        previous = u.copy()


def test_state_says_which_inputs_were_clipped_and_which_were_rate_limited():
    rob = robot("mobayen2021_3dof")
    controller = TSMCController(rob, "smc", saturate=True, effort_limit=[1e6, 5.0, 1e6])
    q = np.array([0.5, -0.5, 0.5])
    u = controller.compute(q, np.zeros(3), np.zeros(3))
    assert abs(u[1]) == 5.0
    np.testing.assert_array_equal(controller.state.saturated, [False, True, False])
    assert not controller.state.rate_limited.any()
    controller = TSMCController(rob, "smc", rate_limit=[1e9, 1.0, 1e9])
    hold = controller.holding_torque(q, np.zeros(3))
    u = controller.compute(q, np.zeros(3), np.zeros(3))
    assert abs(u[1] - hold[1]) == pytest.approx(1.0 * T, rel=1e-12)
    np.testing.assert_array_equal(controller.state.rate_limited, [False, True, False])
    controller.reset()  # a fresh start: the next counts from the holding torque again
    np.testing.assert_array_equal(controller.compute(q, np.zeros(3), np.zeros(3)), u)


def test_the_holding_torque_is_the_inverse_dynamics_of_zero_acceleration_with_known_friction():
    rob = tsmc.load_robot("mobayen2021_3dof")
    model = rob.model
    controller = TSMCController(rob, "theorem2")
    q, dq = np.array([0.3, -0.2, 0.4]), np.array([0.5, -1.0, 0.0])
    expected = pin.rnea(model, model.createData(), q, dq, np.zeros(3))
    expected += model.damping * dq + model.friction * np.sign(dq)
    np.testing.assert_allclose(controller.holding_torque(q, dq), expected, rtol=1e-12)
    unknown = TSMCController(rob, "theorem2", known=set())
    np.testing.assert_allclose(unknown.holding_torque(q, dq), np.zeros(3), atol=1e-12)
    with pytest.raises(InvalidInputError, match="dq"):
        controller.holding_torque(q, np.zeros(2))


def test_the_underactuated_holding_torque_holds_the_pendulum_where_it_is():
    """H(q)⁻¹(0 − g): the arm torque of zero pendulum acceleration, checked with pin.aba."""
    rob = tsmc.load_robot("mobayen2021_pendulum")
    model = rob.model
    controller = TSMCController(rob, "theorem2", actuated=["arm_joint"], outputs=["pendulum_joint"])
    q, dq = np.array([0.2, 0.4]), np.array([0.3, -0.2])
    u = controller.holding_torque(q, dq)
    data = model.createData()
    tau = np.zeros(model.nv)
    tau[model.joints[model.getJointId("arm_joint")].idx_v] = u[0]
    ddq = pin.aba(model, data, q, dq, tau)
    # (the URDF's friction enters the controller's map as it does the plant's)
    friction = -(model.damping * dq + model.friction * np.sign(dq))
    ddq = pin.aba(model, data, q, dq, tau + friction)
    pendulum = model.joints[model.getJointId("pendulum_joint")].idx_v
    assert abs(ddq[pendulum]) < 1e-9


# --- no windup ------------------------------------------------------------------------------


def unit_loop(controller: TSMCController, n: int, q0: float, disturbance: float = 0.0):
    """Run q̈ = τ + a constant disturbance in closed loop (exact ZOH), regulating to 0."""
    q, dq, rows = q0, 0.0, []
    zero = np.zeros(1)
    for _ in range(n):
        u = controller.compute(np.array([q]), np.array([dq]), zero, zero, zero, dt=T)[0]
        rows.append((u, controller.state))
        a = u + disturbance
        q, dq = q + T * dq + 0.5 * T * T * a, dq + T * a
    return rows


def test_adaptation_and_the_super_twisting_integral_stop_while_the_command_is_held():
    """Held at a limit for the whole run, D̂ stays D̂(0) and z stays 0; free, both move."""
    for law, read in (("theorem2", lambda s: s.dhat), ("super_twisting", lambda s: s.z)):
        held = unit_loop(
            TSMCController(robot("unit"), law, saturate=True, effort_limit=1e-3), 200, 1.0
        )
        free = unit_loop(TSMCController(robot("unit"), law), 200, 1.0)
        assert all(state.saturated[0] for _, state in held)
        first = read(held[0][1])
        for _, state in held:
            np.testing.assert_array_equal(read(state), first)
        assert abs(read(free[-1][1])[0] - first[0]) > 1e-3


def test_tde_takes_the_applied_command_not_the_clipped_part_for_the_disturbance():
    """q̈ = τ + 0.5 held at 2 N m from 1 rad: d̂ stays the true 0.5, not the clipped excess.

    Before, TDE compared ṡ with the command it computed: d̂ grew by the clipped part every
    period (the ur5's 39× the effort limit). With the applied command, the estimate explains the
    motion: d̂ = 0.5 to the ZOH residual while held. Held for 3.2 s of overshoots (λ = 8 asks
    for more than 2 N m), it is at 1e-8 rad by 6 s.
    """
    controller = TSMCController(
        robot("unit"),
        "theorem2",
        saturate=True,
        effort_limit=2.0,
        discretization="implicit",
        estimator="tde",
    )
    rows = unit_loop(controller, 6000, 1.0, disturbance=0.5)
    held = [state for u, state in rows if state.saturated[0]]
    assert len(held) > 50
    lam = controller.gains.lam
    for state in held[1:]:
        # TDE's own residual, λ ė's change over the period: λ |q̈| T / 2 = λ 2.5 T / 2
        assert state.disturbance[0] == pytest.approx(0.5, abs=lam * 2.5 * T / 2 * 1.01)
    assert max(abs(u) for u, _ in rows) <= 2.0
    assert abs(rows[-1][1].e[0]) < 1e-6  # and it recovers


@pytest.mark.slow
def test_ur5_started_off_with_clipped_drives_recovers_no_later_than_the_explicit_law():
    """ur5 0.3 rad off, drives clipped: implicit + TDE with saturate=True within the limit.

    Measured: explicit theorem2 held for 67 samples and within 0.01 rad from 0.465 s;
    implicit + TDE held for 66, from 0.464 s (without saturate=True it commanded 39× the
    limit and was clipped for 156 samples).
    """
    sc = tsmc.robot_tracking("ur5", initial_error=0.3, duration=2.0)
    runs = {
        name: simulate(sc, "theorem2", saturate=True, **options)
        for name, options in (
            ("explicit", {"discretization": "explicit"}),
            ("implicit+tde", {"discretization": "implicit", "estimator": "tde"}),
        )
    }

    def held_and_settled(result):
        limit = np.array(result.input_limit)
        assert np.all(np.abs(result.u) <= limit * (1 + 1e-12))  # never beyond
        held = (np.abs(result.u) >= limit * (1 - 1e-12)).any(axis=1).sum()
        far = np.abs(result.e).max(axis=1) > 0.01
        return held, result.t[np.nonzero(far)[0].max() + 1]

    held_explicit, settled_explicit = held_and_settled(runs["explicit"])
    held_tde, settled_tde = held_and_settled(runs["implicit+tde"])
    assert 0 < held_tde <= held_explicit
    assert settled_tde <= settled_explicit + 1e-9
    assert runs["implicit+tde"].max_error(1.0).max() < 1e-4  # (measured 4.7e-5)


# --- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argument", "value"),
    [
        ("delay", -1),
        ("delay", 1.5),
        ("delay", 1.0),
        ("delay", True),
        ("delay", "1"),
        ("rate_limit", 0.0),
        ("rate_limit", -1.0),
        ("rate_limit", math.nan),
        ("rate_limit", [1000.0, 1000.0]),
        ("rate_limit", "fast"),
        ("effort_limit", 0.0),
        ("effort_limit", [1.0, math.nan, 1.0]),
        ("effort_limit", [1.0, 1.0]),
    ],
)
def test_a_bad_delay_rate_or_effort_limit_is_an_error_that_names_it(argument, value):
    with pytest.raises(InvalidInputError, match=argument) as info:
        TSMCController(robot("mobayen2021_3dof"), "theorem2", **{argument: value})
    assert info.value.argument == argument


def test_a_limit_set_later_is_checked_and_applies_from_the_next_step():
    controller = TSMCController(robot("mobayen2021_3dof"), "smc", saturate=True)
    with pytest.raises(InvalidInputError, match="rate_limit"):
        controller.rate_limit = -3.0
    controller.rate_limit = 10.0
    np.testing.assert_array_equal(controller.rate_limit, [10.0] * 3)
    controller.rate_limit = None
    assert np.isinf(controller.rate_limit).all()
