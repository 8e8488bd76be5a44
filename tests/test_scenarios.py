"""The named scenarios: what they contain, and what each law achieves on them in closed loop.

Bounds are measured on these runs (1 kHz control, RK4) and given a margin; the comment at
each bound says what was measured and why the bound is what it is.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

import tsmc
from closed_forms import PAPER_PENDULUM as PAPER_PENDULUM_CF
from closed_forms import eq42, eq42_passive
from tsmc import PAPER_LAWS, SCENARIOS, UnknownScenarioError, scenario, simulate
from tsmc.scenarios import paper_disturbance

NAMES = (
    "paper-3dof",
    "paper-3dof-encoders",
    "paper-3dof-positions",
    "paper-pendulum",
    "paper-pendulum-hanging",
    "paper-pendulum-upright",
    "panda-tracking",
    "panda-hardware",
    "panda-cartesian",
)
LAM, EPS = 8.0, 0.2  # Example 1: λ as printed, ε ours (tsmc.scenarios.PAPER_3DOF_GAINS)
PAPER_DHAT = np.array([0.4338, 0.9665, 0.4142])  # Example 1's reported final D̂ (t = 20 s)
SHORT = 6.0  # paper-3dof shortened from 20 s: the metric window [2, 6] s is steady state


# --- the registry -------------------------------------------------------------------------


def test_scenarios_lists_the_paper_examples_their_variants_and_the_panda():
    assert tuple(SCENARIOS) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_each_named_scenario_builds_a_scenario_of_that_name(name):
    sc = scenario(name)
    assert isinstance(sc, tsmc.Scenario)
    assert sc.name == name
    assert sc.description
    assert sc.duration > 0


def test_unknown_scenario_raises_listing_every_name():
    with pytest.raises(UnknownScenarioError, match="unknown scenario 'nope'") as info:
        scenario("nope")
    for name in NAMES:
        assert name in str(info.value)
    assert info.value.available == NAMES
    assert isinstance(info.value, LookupError) and isinstance(info.value, tsmc.TsmcError)


# --- what paper-3dof is ----------------------------------------------------------------------


def test_paper_disturbance_is_example_1s_tau1():
    # τ1 = 10(1 + cos(πt/2) + sin 2t + sin 1.5t + sin(πt/2)), evaluated by hand.
    assert paper_disturbance(0.0) == pytest.approx(20.0)
    assert paper_disturbance(1.0) == pytest.approx(
        10 * (1 + 0 + math.sin(2) + math.sin(1.5) + 1), rel=1e-12
    )
    assert paper_disturbance(2.0) == pytest.approx(
        10 * (1 - 1 + math.sin(4) + math.sin(3) + 0), abs=1e-12
    )


def test_paper_3dof_has_example_1s_initial_state_reference_and_disturbance():
    sc = scenario("paper-3dof")
    np.testing.assert_array_equal(sc.q0, [-2.0, -1.0, 5.0])
    np.testing.assert_array_equal(sc.dq0, [0.0, 0.0, 0.0])
    assert sc.duration == 20.0
    assert sc.known == frozenset({"coriolis", "friction"})  # gravity left to the disturbance
    t = 0.7
    qd, dqd, ddqd = sc.reference(t)
    np.testing.assert_allclose(qd, [2 * math.sin(t) + 1, 2 * math.sin(t) - 3, 8 * math.sin(t)])
    np.testing.assert_allclose(dqd, [2 * math.cos(t), 2 * math.cos(t), 8 * math.cos(t)])
    np.testing.assert_allclose(ddqd, [-2 * math.sin(t), -2 * math.sin(t), -8 * math.sin(t)])
    # Eq. (41) has +T0 on the left: on the plant it is -τ1 on every joint.
    np.testing.assert_allclose(sc.disturbance(t, sc.q0, sc.dq0), -paper_disturbance(t))
    robot = sc.robot
    np.testing.assert_array_equal(robot.damping, [5.0, 5.0, 5.0])  # f_d = 5
    np.testing.assert_array_equal(robot.friction, [5.0, 5.0, 5.0])  # f_s = 5


def test_scenario_gains_reach_each_law_only_where_the_law_has_them():
    sc = scenario("paper-3dof")
    assert sc.gains_for("smc") == {"lam": 8.0, "K": 30.0}
    assert sc.gains_for("theorem1") == {"lam": 8.0, "psi": 3.0}
    assert sc.gains_for("theorem2") == {
        "lam": 8.0,
        "mu": 0.4,
        "eta": 0.005,
        "m": 5,
        "n": 3,
        "b": 1,
        "psi": 0.3,
    }
    assert sc.gains_for("barrier")["eps"] == EPS
    result = simulate(sc, "theorem1", duration=0.01)
    assert result.info["gains"]["psi"] == 3.0


# --- paper-3dof in closed loop ---------------------------------------------------------------


@functools.cache
def paper_run(law: str, printed_lambda: bool = False) -> tsmc.SimulationResult:
    """paper-3dof for SHORT seconds, run once per (law, printed_lambda) for this module."""
    extra = {"printed_lambda": True} if printed_lambda else {}
    return simulate(scenario("paper-3dof"), law, duration=SHORT, **extra)


# Max |e| over [2, 6] s, measured per joint: continuous [2.0, 7.1, 8.6] mrad, theorem1
# [1.6, 2.4, 2.4], theorem2 [1.8, 6.9, 8.0], theorem2_printed [2.2, 7.4, 8.0], barrier_tsmc
# [1.9, 6.7, 7.9]; barrier [23.1, 23.7, 23.6], just inside ε/λ = 25 mrad (it lets s ride
# near the barrier at ε). Bounds: 12 mrad (40 % over the worst 8.6), 5 mrad for theorem1,
# ε/λ + 5 % for barrier.
MAX_ERROR_BOUND = {
    "continuous": 0.012,
    "theorem1": 0.005,
    "theorem2": 0.012,
    "theorem2_printed": 0.012,
    "barrier": 1.05 * EPS / LAM,
    "barrier_tsmc": 0.012,
}


def test_every_paper_law_has_a_bound():
    assert set(MAX_ERROR_BOUND) == set(PAPER_LAWS)


@pytest.mark.parametrize("law", PAPER_LAWS)
def test_paper_3dof_every_paper_law_tracks_after_two_seconds(law):
    result = paper_run(law)
    assert result.ok, result.message
    assert len(result.t) == round(SHORT * 1000)
    assert result.max_error(2.0).max() < MAX_ERROR_BOUND[law]
    assert np.all(np.isfinite(result.u))


@pytest.mark.parametrize("law", ["continuous", "theorem2", "theorem2_printed", "barrier_tsmc"])
def test_paper_3dof_continuous_laws_track_to_millirads_rms_after_one_second(law):
    # Measured RMS over [1, 6] s: [1.1-1.2, 2.5-2.7, 2.6-2.9] mrad for all four.
    assert paper_run(law).rms_error(1.0).max() < 0.005


@pytest.mark.parametrize("law", ["barrier", "barrier_tsmc"])
def test_paper_3dof_barrier_keeps_s_inside_eps_once_switched(law):
    result = paper_run(law)
    assert result.switched[-1].all()
    switch = np.array([result.t[np.argmax(result.switched[:, j])] for j in range(3)])
    assert np.all(switch < 0.5)  # measured 0.21-0.30 s
    np.testing.assert_array_equal(result.guard_events, [0, 0, 0])
    for j in range(3):
        after = result.t > switch[j]
        assert np.abs(result.s[after, j]).max() < EPS  # barrier: measured 0.194
    # The barrier law itself rides near the barrier: its error is close to ε/λ.
    if law == "barrier":
        assert result.max_error(2.0).min() > 0.5 * EPS / LAM


def test_paper_3dof_barrier_law_is_the_least_chattering():
    # Eq. (34) drops the |s|^(1/3) term: measured hf_fraction [0, 0, 2e-4], TV ~ 4e3 N m/s.
    result = paper_run("barrier")
    assert result.hf_fraction().max() < 0.01
    assert np.all(result.tv_per_s() < 0.1 * paper_run("continuous").tv_per_s())


def test_paper_3dof_chattering_of_continuous_laws_is_far_below_sign_based_ones():
    """hf_fraction of u above 50 Hz and TV per second, over [2, 6] s, per joint.

    Measured hf: continuous [0.26, 0.09, 0.16], theorem2 [0.42, 0.13, 0.32]; smc [0.96, 0.88,
    0.95], theorem1 [0.99, 0.95, 0.98]. TV [N m/s]: continuous [1.8e5, 1.2e5, 4.0e4],
    theorem2 [2.4e5, 1.5e5, 5.9e4]; smc [2.0e6, 1.2e6, 4.0e5], theorem1 [3.6e6, 2.1e6, 6.7e5].
    The continuous laws are not chattering-free at 1 kHz (see test_simulation's period-two
    cycle of k sig(s)^(1/3)), but an order of magnitude below sgn-based switching.
    """
    smooth = {law: paper_run(law) for law in ("continuous", "theorem2")}
    switching = {law: paper_run(law) for law in ("smc", "theorem1")}
    for a in smooth.values():
        for b in switching.values():
            assert np.all(a.hf_fraction() < 0.6 * b.hf_fraction())
            assert np.all(a.tv_per_s() < b.tv_per_s() / 5)
    for b in switching.values():
        assert b.hf_fraction().min() > 0.8
    for a in smooth.values():
        assert a.hf_fraction().mean() < 0.4


def test_paper_3dof_printed_lambda_qdot_tracks_visibly_worse_than_lambda_edot():
    """The printed -λq̇ leaves -λq̇_d in ṡ: a disturbance of amplitude λ a ω per joint.

    That is 8·2 = 16 rad/s² on joints 1-2 and 8·8 = 64 rad/s² on joint 3. Measured RMS over
    [1, 6] s, theorem2: corrected [1.1, 2.5, 2.6] mrad, printed [5.1, 6.2, 197] mrad, ratios
    [4.8, 2.5, 75] (over t >= 2 s of the paper's 20 s, docs/reproduction.md: 7.4, 4.0, 90);
    max |e| over [2, 6] s on joint 3: 8 mrad vs 0.43 rad. Bounds: the ratios less 25 %.
    """
    corrected, printed = paper_run("theorem2"), paper_run("theorem2", printed_lambda=True)
    assert printed.ok
    assert printed.info["printed_lambda"] is True and corrected.info["printed_lambda"] is False
    ratio = printed.rms_error(1.0) / corrected.rms_error(1.0)
    assert np.all(ratio > [3.6, 1.9, 56.0])
    assert printed.max_error(2.0)[2] > 0.1
    assert corrected.max_error(2.0)[2] < 0.012


def test_paper_3dof_theorem2_final_dhat_is_of_the_order_the_paper_reports():
    """Theorem 2's D̂ after the paper's 20 s is within a factor of 3 of the reported one.

    Measured D̂ = [0.571, 0.473, 0.642] vs the paper's [0.434, 0.967, 0.414] (ratios 1.32,
    0.49, 1.55). ψ is not printed (ours: 0.3), so only the order of magnitude can match.
    """
    result = simulate(scenario("paper-3dof"), "theorem2")
    assert result.ok
    assert len(result.t) == 20000
    dhat = result.final_dhat()
    assert np.all(dhat > PAPER_DHAT / 3) and np.all(dhat < 3 * PAPER_DHAT)
    # D̂ only grows (eq. 23's rate is >= 0).
    assert np.all(np.diff(result.dhat, axis=0) >= 0)
    json.dumps(result.summary(), allow_nan=False)


# --- paper-3dof-encoders ---------------------------------------------------------------------

ENCODER_17_BIT = 2 * math.pi / 131072  # rad per count


def test_paper_3dof_encoders_is_example_1_with_17_bit_encoders_and_velocity_noise():
    sc, paper = scenario("paper-3dof-encoders"), scenario("paper-3dof")
    assert sc.encoder_resolution == ENCODER_17_BIT
    assert (sc.noise_q, sc.noise_dq, sc.seed) == (0.0, 1e-3, 0)
    assert "17-bit" in sc.description
    # Everything else is Example 1's.
    assert paper.encoder_resolution is None and paper.noise_dq == 0.0
    np.testing.assert_array_equal(sc.q0, paper.q0)
    np.testing.assert_array_equal(sc.dq0, paper.dq0)
    assert (sc.duration, sc.known, sc.gains, sc.control_rate) == (
        paper.duration,
        paper.known,
        paper.gains,
        paper.control_rate,
    )
    assert sc.robot.source == paper.robot.source
    t = 0.7
    for a, b in zip(sc.reference(t), paper.reference(t), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(
        sc.disturbance(t, sc.q0, sc.dq0), paper.disturbance(t, paper.q0, paper.dq0)
    )


def test_paper_3dof_encoders_runs_and_tracks_as_example_1_does():
    result = simulate(scenario("paper-3dof-encoders"), "theorem2", duration=SHORT)
    assert result.ok, result.message
    assert result.max_error(2.0).max() < MAX_ERROR_BOUND["theorem2"]  # measured 8.1 mrad
    assert result.encoder_resolution == ENCODER_17_BIT
    assert result.noise == (0.0, 1e-3)
    # What the controller saw of q: the true angle rounded to a count (dq noise leaves e alone).
    rounding = result.e_measured - (result.q - result.qd)
    assert np.abs(rounding).max() <= ENCODER_17_BIT / 2 + 1e-12
    assert np.abs(rounding).max() > ENCODER_17_BIT / 4
    counts = (result.e_measured + result.qd) / ENCODER_17_BIT
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.abs(result.u - paper_run("theorem2").u).max() > 1.0  # the sensors changed the run


# --- Example 2: the rotary pendulum ----------------------------------------------------------


@pytest.mark.parametrize("law", ["theorem2", "barrier"])
def test_paper_pendulum_as_printed_diverges_with_a_report_not_an_exception(law):
    """Example 2 as printed: α tracks 0.5 sin t about upright, starting from hanging.

    The swing-up passes α = π/2, where H ∝ cos α vanishes (singular steps), and the arm then
    runs away (~1e3 rad/s at 1.8 s).
    """
    sc = scenario("paper-pendulum")
    result = simulate(sc, law)
    assert result.status == "diverged"
    assert "arm_joint" in result.message and "diverged at t = " in result.message
    assert result.t[-1] < 3.0  # measured 1.77-1.80 s
    assert result.singular.any()
    assert result.info["singular_events"] == int(result.singular.sum()) >= 1
    alpha = result.q[result.singular, 1]
    assert np.all(np.abs(np.cos(alpha)) < 0.05)  # measured |cos α| <= 0.012
    for name in ("t", "q", "dq", "e", "s", "u", "tau"):
        assert np.all(np.isfinite(getattr(result, name))), name
    summary = result.summary()
    json.dumps(summary, allow_nan=False)
    assert summary["status"] == "diverged" and summary["singular_steps"] >= 1


# Max |e| over [2, 10] s, measured with the arm spring known (as the paper's controller knows
# eq. 42 whole): hanging theorem2 9.9e-6, barrier_tsmc 9.7e-6; upright theorem2 1.28e-6,
# barrier_tsmc 1.25e-6. The controller's model is then the plant's (no disturbance), so what
# is left is the sampled floor of the terminal term: s oscillates about (kT/2)^(3/2) and e by
# about T/2 of that. About the hanging position it is about 1e-6 while the arm turns steadily
# (t = 2-4 s, 8-10 s) and 1e-5 while it slows down and reverses (t = 4-8 s; reversals at 5.4 s
# and 7.2 s). Bounds: three times the measured values.
PENDULUM_BOUNDS = {
    ("paper-pendulum-hanging", "theorem2"): 3e-5,
    ("paper-pendulum-hanging", "barrier_tsmc"): 3e-5,
    ("paper-pendulum-upright", "theorem2"): 4e-6,
    ("paper-pendulum-upright", "barrier_tsmc"): 4e-6,
}


@pytest.mark.parametrize(("name", "law"), list(PENDULUM_BOUNDS))
def test_feasible_pendulum_variants_track_the_pendulum_angle(name, law):
    sc = scenario(name)
    result = simulate(sc, law)
    assert result.ok, result.message
    assert len(result.t) == 10000
    assert result.output_names == ("pendulum_joint",)
    assert result.input_names == ("arm_joint",)
    assert result.max_error(2.0)[0] < PENDULUM_BOUNDS[(name, law)]
    assert not result.singular.any()
    assert np.abs(result.dq[:, 0]).max() < 10.0  # the arm drifts but does not run away: 7.3
    # u is in volts: the arm's torque is I_p u.
    np.testing.assert_allclose(result.tau[:, 0], 6.38 * result.u[:, 0], rtol=1e-12)
    assert result.controller_options["known_forces"] == "JointSpring(stiffness=[1.72, 0.0])"


def test_the_pendulum_scenarios_know_the_plants_spring():
    for name in ("paper-pendulum", "paper-pendulum-hanging", "paper-pendulum-upright"):
        sc = scenario(name)
        spring = sc.controller_options["known_forces"]
        np.testing.assert_array_equal(spring.stiffness, sc.stiffness)
        np.testing.assert_array_equal(sc.stiffness, [1.72, 0.0])  # eq. 42's H_p, on the arm


# With the spring unknown (tsmc before 0.1's known_forces), measured: hanging theorem2 0.0506
# (growing: 0.0039 over [2, 3] s, 0.018 over [2, 5] s), barrier_tsmc 0.0116; upright theorem2
# 0.0041, barrier_tsmc 0.0038. The arm is not controlled and winds up (θ from -4 to 34 rad
# about the hanging position, to 13.8 rad upright), so the unknown H_p θ grows into a
# disturbance of up to 58 N m on the arm, which reaches α through the coupling.
UNKNOWN_SPRING = {
    ("paper-pendulum-hanging", "theorem2"): (0.04, 0.06),
    ("paper-pendulum-upright", "theorem2"): (0.003, 0.005),
}


@pytest.mark.parametrize(("name", "law"), list(UNKNOWN_SPRING))
def test_the_pendulum_with_its_spring_unknown_tracks_a_thousand_times_worse(name, law):
    sc = scenario(name)
    unknown = simulate(sc.with_options(controller_options={}), law)
    assert unknown.ok and unknown.controller_options["known_forces"] is None
    low, high = UNKNOWN_SPRING[(name, law)]
    assert low < unknown.max_error(2.0)[0] < high
    assert unknown.max_error(2.0)[0] > 1000 * PENDULUM_BOUNDS[(name, law)] / 3


def eq42_closed_loop(known_spring: bool, duration: float = 10.0, dt: float = 1e-3):
    """paper-pendulum-hanging with theorem2, independently: eq. 42 by hand, no tsmc, no pin.

    The plant is eq. 42 (tests/closed_forms.py: M, c, g and the passive terms, the spring
    H_p θ among them), integrated by one RK4 step per control period with the input held, as
    tsmc's plant does here; Coulomb friction is a plain sgn (no stiction model). The
    controller is theorem2 (eqs. 23-24, corrected) on α, written out: s = ė + λe,
    v = α̈_d − λė − k|s|^r sgn(s) − D̂ sgn(s), D̂' = ψ|s|^(m/n−1), then u from eq. 42 itself,
    τ = (v + (M⁻¹ n_k)[α]) / (M⁻¹)[α, θ], with n_k = c + g + passive (the spring only if
    ``known_spring``). Returns the times and α errors.
    """
    P = PAPER_PENDULUM_CF
    lam, mu, eta, m, n, b, psi = 8.0, 0.4, 0.005, 5, 3, 1, 0.3
    k, r, p = mu * n / (eta * m), b + 1 - m / n, m / n - 1

    def known(q, dq):
        M, c, g = eq42(q, dq)
        passive = eq42_passive(q, dq)
        if not known_spring:
            passive[0] -= P["H"] * q[0]
        return M, c + g + passive

    def acceleration(q, dq, tau):
        M, c, g = eq42(q, dq)
        return np.linalg.solve(M, np.array([tau, 0.0]) - c - g - eq42_passive(q, dq))

    q, dq, dhat = np.array([-4.0, math.pi]), np.array([2.0, -1.0]), 0.0
    steps = round(duration / dt)
    t, errors = np.arange(steps) * dt, np.zeros(steps)
    for i in range(steps):
        alpha_d = math.pi + 0.5 * math.sin(t[i])
        dalpha_d, ddalpha_d = 0.5 * math.cos(t[i]), -0.5 * math.sin(t[i])
        e, de = q[1] - alpha_d, dq[1] - dalpha_d
        s = de + lam * e
        v = ddalpha_d - lam * de - (k * abs(s) ** r + dhat) * np.sign(s)
        M, n_k = known(q, dq)
        Minv = np.linalg.inv(M)
        tau = (v + Minv[1] @ n_k) / Minv[1, 0]
        dhat += dt * psi * abs(s) ** p
        errors[i] = e
        a1 = acceleration(q, dq, tau)
        a2 = acceleration(q + dt / 2 * dq, dq + dt / 2 * a1, tau)
        a3 = acceleration(q + dt / 2 * (dq + dt / 2 * a1), dq + dt / 2 * a2, tau)
        a4 = acceleration(q + dt * (dq + dt / 2 * a2), dq + dt * a3, tau)
        q = q + dt * dq + dt**2 / 6 * (a1 + a2 + a3)
        dq = dq + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return t, errors


@pytest.mark.parametrize("known_spring", [True, False], ids=["spring-known", "spring-unknown"])
def test_paper_pendulum_hanging_matches_an_independent_closed_loop_of_eq42(known_spring):
    """The scenario's run and eq. 42 by hand agree, the spring known or not.

    One is Pinocchio on the shipped URDF, tsmc's step, its PFL and its plant; the other shares
    nothing with it but the paper. Max |e| over [2, 10] s: 9.94e-6 rad in both with the spring
    known, 0.0506 in both with it unknown (issue 11 expected about 8e-3 with the spring known;
    see docs/reproduction.md).
    """
    sc = scenario("paper-pendulum-hanging")
    if not known_spring:
        sc = sc.with_options(controller_options={})
    result = simulate(sc, "theorem2")
    t, e = eq42_closed_loop(known_spring)
    window = t >= 2.0
    assert result.max_error(2.0)[0] == pytest.approx(np.abs(e[window]).max(), rel=1e-3)
    # Measured: 7e-15 apart with the spring known, 1.1e-5 with it unknown: that loop amplifies
    # rounding (moving θ(0) by 1e-15 rad moves this function's own e by 2e-5).
    np.testing.assert_allclose(result.e[:, 0], e, rtol=0, atol=1e-10 if known_spring else 5e-5)


# --- panda-tracking --------------------------------------------------------------------------


# Max |e| over [2, 3] s, measured (implicit + TDE, the scenario's default): theorem2 and
# barrier_tsmc 4.9e-6 rad, RMS 2.9e-6. Bound 1e-4 rad.
@pytest.mark.parametrize("law", ["theorem2", "barrier_tsmc"])
def test_panda_tracking_runs_and_tracks_under_payload_friction_and_disturbance(law):
    sc = scenario("panda-tracking")
    result = simulate(sc, law, duration=3.0)
    assert result.ok, result.message
    assert result.info["payload"] == {"mass": 1.0, "joint": "panda_joint7", "position": [0, 0, 0.1]}
    assert len(result.output_names) == 9
    assert result.controller_options["discretization"] == "implicit"
    assert result.controller_options["estimator"] == "tde"
    assert result.max_error(2.0).max() < 1e-4
    assert result.rms_error(2.0).max() < 5e-5


def test_panda_tracking_also_tracks_within_the_effort_limits():
    # The first steps ask at most 0.61 of a limit (mu = 0.2; 1.31x on joint 6 with 0.4):
    # clipping changes nothing.
    sc = scenario("panda-tracking").with_options(torque_limit=True)
    result = simulate(sc, "theorem2", duration=3.0)
    limit = tsmc.load_robot("panda").effort_limit
    assert result.ok
    assert np.all(np.abs(result.tau) <= limit + 1e-9)
    assert np.all(np.abs(result.u) <= limit)
    assert result.max_error(2.0).max() < 1e-4


@pytest.mark.slow
def test_every_law_tracks_the_shipped_panda_task_within_its_limits_by_default():
    """Issue 22: panda-tracking failed by default (theorem2, barrier not tracking, 3.7x a limit).

    Measured, 10 s, metrics over t >= 2 s: max |e| 8.4e-6 rad (theorem2) to 2.2e-3 (barrier,
    its ε/λ design), peak |u| 0.36 to 0.86 of a limit, HF <= 1.3e-10.
    """
    sc = scenario("panda-tracking")
    for law in tsmc.LAWS:
        result = simulate(sc, law)
        assert result.verdict_label() == "tracking", (law, result.verdict_text())
        assert result.verdict_text() == "tracking, within the effort limits"


def test_the_panda_task_sampled_as_the_paper_does_chatters_and_says_so():
    """Explicit, no estimator: the light wrist chatters at 1 kHz (HF 0.99), 0.14 rad lost."""
    sc = scenario("panda-tracking")
    result = simulate(sc, "theorem2", duration=3.0, discretization="explicit", estimator=None)
    assert result.max_error(2.0).max() > 0.05
    assert result.chattering and result.verdict_label().startswith("not tracking, chattering")


def test_saturation_lets_the_barrier_pass_eps_in_the_transient_of_example_1():
    """docs/guarantees.md, saturation: clipped, the barrier's gains are not delivered.

    Clipped at 2000 N m from the standing start, the barrier's large gains near |s| = ε are
    not delivered and |s| passes ε on the coupled joints (guard events measured 0, 40, 65, all
    before 0.75 s; 265, 248, 335 before the controller clipped its own command and held its
    latch while clipped); without saturation it has none. The error over [2, 3] s is the same
    to 3e-6 rad: saturation is reported, not compensated.
    """
    sc = scenario("paper-3dof")
    with pytest.warns(tsmc.TsmcWarning, match=r"clipping at the effort limits \(saturate=True\)"):
        clipped = simulate(sc, "barrier", saturate=True, duration=3.0)
    free = simulate(sc, "barrier", duration=3.0)
    assert clipped.guard_events.sum() > 50 and np.all(free.guard_events == 0)
    assert np.abs(clipped.u).max() == pytest.approx(2000.0)
    for j in range(3):
        after = np.argmax(clipped.switched[:, j]) + 1
        outside = clipped.t[after:][np.abs(clipped.s[after:, j]) >= EPS]
        assert outside.size == 0 or outside.max() < 0.75
    np.testing.assert_allclose(clipped.max_error(2.0), free.max_error(2.0), atol=1e-5)
