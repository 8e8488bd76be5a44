"""The drives between the controller and the plant (issue 24): delay, rate limit, effort clip.

Each test checks a run's recorded samples against what the drives must have done, computed
here from the recorded command u (``SimulationResult.u``, the controller's output) by the
definition in tsmc/simulation/drives.py, not by the drives' code: the applied torque ``tau``
is u_{k-d} (before the first command arrives, the holding torque: the inverse dynamics of
zero acceleration at the initial state, computed here with ``pin.rnea``), moved by at most
rate·T from the torque applied the period before (the first from the holding torque), then
clipped at the effort limits. The robots are tests/robots.py's
``XY`` (two prismatic joints, M = diag(2, 1), no gravity work, no friction: a constant force
per period moves it in closed form, which RK4 integrates exactly; 3 N on x, no limit on y) and
``UNIT`` (q̈ = τ).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import robot
from tsmc import InvalidInputError, JointSinusoid, Scenario, SimulationResult, simulate
from tsmc.simulation.options import run_controller

T = 1e-3  # every run here is at 1 kHz


def _mujoco_or_skip(plant: str) -> None:
    """Skip a MuJoCo case without the extra (``pin-tsmc[mujoco]``)."""
    if plant == "mujoco":
        pytest.importorskip("mujoco")


def swing(name: str = "xy", duration: float = 0.3, **fields) -> Scenario:
    """Track a fast sinusoid on every joint from off the reference: commands that move a lot."""
    rob = robot(name)
    model = rob.model
    fields.setdefault("q0", np.full(model.nq, 0.3))
    return Scenario(
        name="swing",
        robot=rob,
        reference=JointSinusoid(
            model, np.zeros(model.nq), np.full(model.nv, 0.5), np.linspace(3.0, 5.0, model.nv)
        ),
        duration=duration,
        window_start=0.0,
        **fields,
    )


def holding(result: SimulationResult, model: pin.Model) -> np.ndarray:
    """The holding torque at the run's initial state: rnea(q0, q̇0, 0) (no friction here)."""
    return pin.rnea(model, model.createData(), result.q[0], result.dq[0], np.zeros(model.nv))


def delayed(u: np.ndarray, d: int, hold: np.ndarray) -> np.ndarray:
    """The command due at each period: u_{k-d}, and the holding torque before the first."""
    due = u[np.maximum(np.arange(len(u)) - d, 0)].copy()
    due[:d] = hold
    return due


def drives_by_hand(
    u: np.ndarray,
    hold: np.ndarray,
    d: int = 0,
    rate: np.ndarray | float = math.inf,
    limit: np.ndarray | None = None,
) -> np.ndarray:
    """The torque the drives apply, by their definition: delay, rate limit, then the clip."""
    due = delayed(u, d, hold)
    rate = np.broadcast_to(np.asarray(rate, float), u.shape[1:])
    limit = np.full(u.shape[1:], math.inf) if limit is None else np.asarray(limit, float)
    applied = np.empty_like(u)
    last = np.asarray(hold, dtype=float)
    for k in range(len(u)):
        applied[k] = np.clip(np.clip(due[k], last - rate * T, last + rate * T), -limit, limit)
        last = applied[k]
    return applied


# --- the delay ------------------------------------------------------------------------------


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("d", [1, 2, 5])
def test_a_delay_of_d_periods_applies_u_k_from_t_k_plus_d_and_the_holding_torque_before(plant, d):
    _mujoco_or_skip(plant)
    result = simulate(swing(delay=d, plant=plant), "computed_torque")
    assert result.delay == d and result.plant == plant
    np.testing.assert_array_equal(result.tau[d:], result.u[:-d])  # u_k held from t_{k+d}
    hold = holding(result, robot("xy").model)
    np.testing.assert_allclose(result.tau[:d], np.repeat(hold[None], d, axis=0), atol=1e-12)
    assert np.abs(result.u[0] - hold).max() > 0.1  # (the first command is not the hold)
    assert np.abs(result.tau[d:] - result.u[d:]).max() > 0.1  # (the commands do move)


def test_the_delayed_torque_is_what_moves_the_plant():
    """The motion of XY under the delayed torque, in closed form, is the run's to rounding.

    With a force held over each period, x_{k+1} = x_k + T v_k + T² a_k / 2 and
    v_{k+1} = v_k + T a_k, a = τ / m (m = 2 kg on x, 1 kg on y); RK4 is exact for it. The same
    recursion driven by the undelayed command misses the run by far more.
    """
    d = 3
    result = simulate(swing(delay=d), "computed_torque")
    mass = np.array([2.0, 1.0])

    def motion(force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, v = np.empty_like(force), np.empty_like(force)
        q[0], v[0] = result.q[0], result.dq[0]
        for k in range(len(force) - 1):
            a = force[k] / mass
            q[k + 1] = q[k] + T * v[k] + 0.5 * T * T * a
            v[k + 1] = v[k] + T * a
        return q, v

    q, v = motion(delayed(result.u, d, holding(result, robot("xy").model)))
    np.testing.assert_allclose(result.q, q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.dq, v, rtol=0, atol=1e-10)
    undelayed, _ = motion(result.u)
    assert np.abs(result.q - undelayed).max() > 1e-4


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_the_delayed_torque_moves_the_plant_on_either_engine(plant):
    """UNIT (q̈ = τ) on either engine follows the delayed torque, not the command.

    MuJoCo's semi-implicit Euler at 50 steps per period is exact to O(h): 7e-6 rad here
    (RK4: rounding), against 8e-4 rad between the run and the motion of the undelayed command.
    """
    _mujoco_or_skip(plant)
    result = simulate(swing("unit", delay=1, plant=plant, substeps=50), "computed_torque")
    q, v = result.q[0, 0], result.dq[0, 0]
    by_hand, undelayed = [q], [q]
    qu, vu = q, v
    for k in range(len(result.u) - 1):
        a, au = result.tau[k, 0], result.u[k, 0]
        q, v = q + T * v + 0.5 * T * T * a, v + T * a
        qu, vu = qu + T * vu + 0.5 * T * T * au, vu + T * au
        by_hand.append(q)
        undelayed.append(qu)
    np.testing.assert_array_equal(result.tau[1:, 0], result.u[:-1, 0])
    miss = np.abs(result.q[:, 0] - by_hand).max()
    assert miss < 1e-5
    assert np.abs(result.q[:, 0] - undelayed).max() > 50 * miss


def test_the_delay_applies_to_an_underactuated_robots_input_in_its_own_units():
    """The pendulum's volts: τ = κ u_{k-1} on the arm joint, none on the pendulum's.

    Before the first command, the controller's holding torque (in volts) times κ.
    """
    sc = tsmc.scenario("paper-pendulum-hanging").with_options(delay=1, duration=0.2)
    result = simulate(sc, "theorem2")
    kappa = tsmc.robots.reference.PAPER_PENDULUM.I_p
    np.testing.assert_allclose(result.tau[1:, 0], kappa * result.u[:-1, 0], rtol=1e-15)
    controller = run_controller(sc, "theorem2", None, T, {})
    expected = kappa * controller.holding_torque(result.q[0], result.dq[0])[0]
    np.testing.assert_allclose(result.tau[0, 0], expected, rtol=1e-12)
    assert np.all(result.tau[:, 1] == 0.0)


def test_no_delay_and_a_rate_limit_that_never_binds_are_the_undriven_run_to_the_bit():
    plain = simulate(swing(), "computed_torque")
    for fields in ({"delay": 0}, {"rate_limit": math.inf}, {"rate_limit": 1e12}):
        driven = simulate(swing(**fields), "computed_torque")
        np.testing.assert_array_equal(driven.u, plain.u)
        np.testing.assert_array_equal(driven.tau, plain.tau)
        np.testing.assert_array_equal(driven.q, plain.q)
    np.testing.assert_array_equal(plain.tau, plain.u)  # (the drives pass the command on)


# --- the rate limit -------------------------------------------------------------------------


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_the_rate_limited_torque_moves_at_most_rate_times_T_per_period(plant):
    _mujoco_or_skip(plant)
    rate = 200.0  # N/s: 0.2 N per period, against a sign law's jumps of 2 K M = 120 N
    result = simulate(swing(rate_limit=rate, plant=plant), "smc")
    assert np.abs(np.diff(result.u, axis=0)).max() > 10 * rate * T  # the limit binds
    assert np.abs(np.diff(result.tau, axis=0)).max() <= rate * T * (1 + 1e-12)
    hold = holding(result, robot("xy").model)
    assert np.abs(result.tau[0] - hold).max() <= rate * T * (1 + 1e-12)  # from the hold
    by_hand = drives_by_hand(result.u, hold, rate=rate)
    np.testing.assert_allclose(result.tau, by_hand, rtol=0, atol=1e-12)


def test_an_input_without_a_rate_limit_gets_its_command_as_it_is():
    result = simulate(swing(rate_limit=(200.0, math.inf)), "smc")
    np.testing.assert_array_equal(result.tau[:, 1], result.u[:, 1])
    assert np.abs(result.tau[:, 0] - result.u[:, 0]).max() > 0.1
    assert result.rate_limit == (200.0, math.inf)


def test_where_the_rate_limit_does_not_bind_the_applied_torque_is_the_command():
    """A limit 1 % above a smooth command's largest rate never binds: applied = commanded.

    The command is computed torque's from the run without drives; with the limit 1 % above its
    largest step (the first counted from the holding torque) the recorded torque is the command
    to the bit, and 1 % below it the drives bind
    (at that step and after it, until the torque has caught up).
    """
    free = simulate(swing(), "computed_torque")
    steps = np.diff(np.vstack([holding(free, robot("xy").model), free.u]), axis=0)
    fastest = np.abs(steps).max(axis=0) / T  # (the first from the holding torque)
    above = simulate(swing(rate_limit=1.01 * fastest), "computed_torque")
    np.testing.assert_array_equal(above.tau, above.u)
    np.testing.assert_array_equal(above.u, free.u)
    below = simulate(swing(rate_limit=0.99 * fastest), "computed_torque")
    assert np.abs(below.tau - below.u).max() > 0
    hold = holding(below, robot("xy").model)
    by_hand = drives_by_hand(below.u, hold, rate=0.99 * fastest)
    np.testing.assert_allclose(below.tau, by_hand, rtol=0, atol=1e-12)


def test_the_rate_limit_then_the_effort_clip_each_hold_and_both_in_that_order():
    """XY's x is clipped at 3 N by the plant: applied = clip(clip(c, a_{k-1} ± rT), ±3)."""
    rate = 500.0
    result = simulate(swing(rate_limit=rate, torque_limit=True, delay=2), "smc")
    hold = holding(result, robot("xy").model)
    by_hand = drives_by_hand(result.u, hold, d=2, rate=rate, limit=np.array([3.0, math.inf]))
    np.testing.assert_allclose(result.tau, by_hand, rtol=0, atol=1e-12)
    assert np.abs(result.tau[:, 0]).max() == 3.0  # the clip binds ...
    assert np.abs(np.diff(result.tau, axis=0)).max() <= rate * T * (1 + 1e-12)  # ... in the band


def test_the_rate_limit_is_in_the_inputs_units_per_second():
    """The pendulum's input is volts: its rate limit is V/s, on u (τ = κ u)."""
    rate = 20.0
    sc = tsmc.scenario("paper-pendulum-hanging").with_options(rate_limit=rate, duration=0.2)
    result = simulate(sc, "theorem2")
    kappa = tsmc.robots.reference.PAPER_PENDULUM.I_p
    applied = result.tau[:, 0] / kappa
    assert np.abs(np.diff(result.u[:, 0])).max() > 2 * rate * T  # the limit binds
    assert np.abs(np.diff(applied)).max() <= rate * T * (1 + 1e-9)


# --- bad settings ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("delay", -1),
        ("delay", 1.5),
        ("delay", 1.0),
        ("delay", True),
        ("delay", "1"),
        ("delay", None),
        ("rate_limit", 0.0),
        ("rate_limit", -5.0),
        ("rate_limit", math.nan),
        ("rate_limit", (1000.0, math.nan)),
        ("rate_limit", (1000.0, 1000.0, 1000.0)),
        ("rate_limit", [[1000.0, 1000.0]]),
        ("rate_limit", "1000"),
        ("rate_limit", True),
        ("rate_limit", (True, True)),
        ("rate_limit", (1000.0, None)),
        ("rate_limit", {"x": 1000.0}),
    ],
)
def test_a_bad_delay_or_rate_limit_is_an_error_naming_it_before_the_run(field, value):
    steps = []
    with pytest.raises(InvalidInputError, match=field) as info:
        simulate(swing(**{field: value}), "computed_torque", progress=lambda k, n: steps.append(k))
    assert info.value.argument == field
    assert steps == []  # not one period ran


# --- what the result records and its verdicts -----------------------------------------------


def made_up(u, rate_limit=(), input_limit=(), control_rate=1000.0) -> SimulationResult:
    """A result of the commands ``u`` (N, n) on outputs that track exactly (e = 0)."""
    u = np.asarray(u, dtype=float)
    n, m = u.shape
    zeros = np.zeros((n, m))
    return SimulationResult(
        scenario="made up",
        law="computed_torque",
        robot="r",
        output_names=tuple(f"j{i + 1}" for i in range(m)),
        input_names=tuple(f"j{i + 1}" for i in range(m)),
        control_rate=control_rate,
        window_start=0.0,
        settle_tol=0.01,
        t=np.arange(n) / control_rate,
        q=zeros,
        dq=zeros,
        qd=zeros,
        dqd=zeros,
        ddqd=zeros,
        e=zeros,
        s=zeros,
        v=zeros,
        u=u,
        tau=u,
        dhat=None,
        switched=None,
        guard_events=None,
        singular=np.zeros(n, dtype=bool),
        rate_limit=tuple(rate_limit),
        input_limit=tuple(input_limit),
    )


def test_rate_ratio_is_the_largest_commanded_step_over_T_over_the_limit():
    # |Δu| on j1: 0.5, 1.0, 0.5 (max 1.0 per 1 ms = 1000 u/s); on j2: 2.0, 0.2, 0.
    u = [[0.0, 0.0], [0.5, -2.0], [1.5, -2.2], [1.0, -2.2]]
    result = made_up(u, rate_limit=(500.0, 4000.0))
    np.testing.assert_allclose(result.rate_ratio(), [1000.0 / 500.0, 2000.0 / 4000.0], rtol=1e-12)
    assert math.isnan(made_up(u, rate_limit=(500.0, math.inf)).rate_ratio()[1])
    assert np.isnan(made_up(u).rate_ratio()).all()  # no rate limit: nothing judged
    assert np.isnan(made_up(u[:1], rate_limit=(1.0, 1.0)).rate_ratio()).all()  # no step


def test_a_rate_violation_makes_the_run_not_within_limits_and_the_verdict_names_it():
    u = [[0.0, 0.0], [0.05, 0.0], [0.0, 0.001], [0.0, 0.0]]  # 50 u/s on j1 against 1 u/s
    result = made_up(u, rate_limit=(1.0, 1.0), input_limit=(10.0, 10.0))
    assert result.rate_ratio()[0] == pytest.approx(50.0, rel=1e-12)
    assert result.limit_ratio().max() < 1  # the effort is within its limits
    assert result.within_limits is False
    assert "over rate limit" in result.verdict_label()
    assert "over limit," not in result.verdict_label() + ","  # (not the effort's)
    text = result.verdict_text()
    assert "beyond the rate limit on j1 (50x)" in text and "effort limit" not in text
    assert result.summary()["within_limits"] is False
    assert result.summary()["rate_ratio"] == pytest.approx([50.0, 1.0])


def test_within_limits_covers_effort_and_rate_and_says_which_it_judged():
    u = [[0.0, 0.0], [0.0005, 0.0], [0.001, 0.0005], [0.001, 0.0]]  # at most 0.5 u/s
    assert made_up(u, rate_limit=(1.0, 1.0)).within_limits is True
    assert "within the rate limits" in made_up(u, rate_limit=(1.0, 1.0)).verdict_text()
    both = made_up(u, rate_limit=(1.0, 1.0), input_limit=(1.0, 1.0))
    assert both.within_limits is True and "within the effort and rate limits" in both.verdict_text()
    assert made_up(u, input_limit=(1.0, 1.0)).verdict_text().endswith("within the effort limits")
    assert made_up(u).within_limits is None  # nothing limited: nothing judged
    over = made_up(u, rate_limit=(1.0, 1.0), input_limit=(0.0005, 1.0))
    assert (
        over.within_limits is False and "beyond the effort limit on j1 (2x)" in over.verdict_text()
    )
    assert over.verdict_label().endswith("over limit")


def test_a_command_held_at_the_rate_limit_is_within_it_whatever_the_rounding():
    """u_k = u_{k-1} + rT in floating point: |Δu| / T can exceed r by an ulp of |u|.

    87 N m climbing at 700 N m/s (0.7 N m per period, not a binary fraction): some steps
    measure 1 + 1e-15 of the limit. That is the limit, not beyond it; 1e-9 more is beyond.
    """
    u = np.empty((400, 1))
    u[0] = -87.3
    for k in range(1, len(u)):
        u[k] = u[k - 1] + 700.0 * T
    held = made_up(u, rate_limit=(700.0,))
    assert held.rate_ratio()[0] > 1.0  # rounding, measured
    assert held.rate_ratio()[0] < 1.0 + 1e-12
    assert held.within_limits is True and "over rate limit" not in held.verdict_label()
    u[200:] += 1e-9 * 0.7  # one step beyond by a billionth
    assert made_up(u, rate_limit=(700.0,)).within_limits is False


def test_a_run_records_its_delay_and_rate_limit_and_a_file_keeps_them(tmp_path):
    result = simulate(swing(delay=2, rate_limit=(200.0, math.inf)), "computed_torque")
    assert result.delay == 2 and result.rate_limit == (200.0, math.inf)
    assert result.info["delay"] == 2 and result.info["rate_limit"] == [200.0, None]
    json.dumps(result.info, allow_nan=False)  # JSON as JSON: no inf
    loaded = SimulationResult.from_npz(result.to_npz(tmp_path / "run.npz"))
    assert loaded.delay == 2 and loaded.rate_limit == (200.0, math.inf)
    assert type(loaded.rate_limit) is tuple
    np.testing.assert_array_equal(loaded.rate_ratio(), result.rate_ratio())
    plain = simulate(swing(duration=0.01), "computed_torque")
    assert plain.delay == 0 and plain.rate_limit == () and np.isnan(plain.rate_ratio()).all()


def test_a_rate_limited_run_is_judged_on_the_command_not_on_the_applied_torque():
    """The drives keep the applied torque in the band; the verdict judges what was asked."""
    result = simulate(swing(rate_limit=200.0), "smc")
    expected = np.abs(np.diff(result.u, axis=0)).max(axis=0) / T / 200.0
    np.testing.assert_allclose(result.rate_ratio(), expected, rtol=1e-12)
    assert result.rate_ratio().max() > 10 and result.within_limits is False
    assert "over rate limit" in result.verdict_label()


# --- panda-hardware -------------------------------------------------------------------------


def test_panda_hardware_is_panda_tracking_on_frankas_drives():
    hardware, tracking = tsmc.scenario("panda-hardware"), tsmc.scenario("panda-tracking")
    assert "panda-hardware" in tsmc.SCENARIOS
    assert hardware.control_rate == 1000.0 and hardware.delay == 1 and hardware.torque_limit
    np.testing.assert_array_equal(hardware.rate_limit, [1000.0] * 7 + [math.inf] * 2)
    options = hardware.controller_options
    assert options["discretization"] == "implicit" and options["estimator"] == "tde"
    assert options["delay"] == 1 and options["saturate"] is True
    np.testing.assert_array_equal(options["rate_limit"], hardware.rate_limit)
    for field in ("reference", "disturbance", "payload", "gains", "robot"):
        assert getattr(hardware, field) is not None
    assert hardware.payload == tracking.payload
    assert hardware.gains == {**tracking.gains, "barrier": {"eps": 0.02}}
    np.testing.assert_array_equal(hardware.q0, tracking.q0)
    np.testing.assert_array_equal(hardware.robot.effort_limit[:7], [87.0] * 4 + [12.0] * 3)
    assert "FCI" in hardware.description and "1000 N m/s" in hardware.description


def test_panda_hardwares_drives_delay_rate_limit_and_clip_a_controller_that_knows_none():
    """The plant side alone, with a controller of delay 0 and no limits of its own."""
    sc = tsmc.scenario("panda-hardware").with_options(
        controller_options={"discretization": "explicit"}, duration=0.05
    )
    result = simulate(sc, "theorem2")
    limit = sc.robot.effort_limit
    hold = holding(result, sc.robot.model)
    by_hand = drives_by_hand(result.u, hold, d=1, rate=np.array(sc.rate_limit), limit=limit)
    np.testing.assert_allclose(result.tau, by_hand, rtol=0, atol=1e-9)
    assert np.abs(np.diff(result.tau[:, :7], axis=0)).max() <= 1.0 + 1e-9  # 1 N m per period
    assert result.rate_limit == tuple(sc.rate_limit) and result.delay == 1


def test_panda_hardware_runs_and_its_controller_keeps_within_both_limits():
    """The full scenario, its controller compensating the delay within both limits."""
    result = simulate(tsmc.scenario("panda-hardware"), "theorem2", duration=0.2)
    assert result.ok
    assert result.controller_options["delay"] == 1
    assert result.controller_options["rate_limit"] == [1000.0] * 7 + [None] * 2
    assert result.within_limits is True
    assert np.all(result.rate_ratio()[:7] <= 1.0 + 1e-12)
    assert "over" not in result.verdict_label()
