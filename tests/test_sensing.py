"""Real sensors (issue 25): velocity by difference, the true error, the ESO and the differentiator.

The sensors' side (``Scenario.velocity``, the metrics on the plant's true error) is checked
against hand computations of counts and against runs of before the change
(tests/data/make_runs_before_sensing.py); the estimators' kernels against their closed forms
(the ESO's error recurrence, derived here with numpy from Φ and Ackermann's formula, and the
differentiator's error bounds); the controller with them in closed loop, on both backends,
with the delay and limits of the drives, and on bad input.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import TWO_LINK_CONTINUOUS, robot
from tsmc import InvalidInputError, Scenario, TSMCController, simulate
from tsmc.control import step as step_module
from tsmc.control.estimators import eso_gains, eso_update, levant_update
from tsmc.simulation.scenarios import ENCODER_17_BIT
from tsmc.simulation.sensors import Sensors

DATA = Path(__file__).parent / "data"


def needs_numba(backend: str) -> None:
    if backend == "numba" and not step_module.available():
        pytest.skip("numba not installed")


# --- velocity by difference ----------------------------------------------------------------


def test_velocity_by_difference_is_the_change_of_the_encoder_counts_over_one_period():
    res, dt = 0.01, 2e-3
    model = robot("mobayen2021_3dof").model
    sc = tsmc.scenario("paper-3dof").with_options(
        encoder_resolution=res, velocity="difference", control_rate=1 / dt
    )
    sensors = Sensors.of(sc, model, lambda q, v, h: q + h * v, dt)
    rng = np.random.default_rng(3)
    q = np.cumsum(rng.normal(0.0, 0.02, (50, 3)), axis=0)
    readings = [sensors.read(qk, np.full(3, 99.0)) for qk in q]  # the true dq is not read
    counts = [[round(x / res) for x in row] for row in q.tolist()]
    for k, (q_meas, dq_meas) in enumerate(readings):
        np.testing.assert_allclose(q_meas, np.array(counts[k]) * res, rtol=0, atol=1e-15)
        expected = [0, 0, 0] if k == 0 else [
            (c - p) * res / dt for c, p in zip(counts[k], counts[k - 1], strict=True)
        ]  # fmt: skip
        np.testing.assert_allclose(dq_meas, expected, rtol=1e-12, atol=1e-9)


def test_velocity_by_difference_of_a_continuous_joint_differences_its_angle():
    model = robot(TWO_LINK_CONTINUOUS).model
    sc = Scenario("continuous", robot(TWO_LINK_CONTINUOUS), velocity="difference")
    sensors = Sensors.of(sc, model, lambda q, v, h: pin.integrate(model, q, h * v), 1e-3)
    # across ±π the angle wraps: the difference must not see a jump of 2π
    angles = (math.pi - 0.002, math.pi + 0.001)
    for a in angles:
        q = np.array([0.5, math.cos(a), math.sin(a)])
        _, dq = sensors.read(q, np.zeros(2))
    np.testing.assert_allclose(dq, [0.0, 0.003 / 1e-3], rtol=1e-9)


def test_velocity_by_difference_refuses_velocity_noise_and_unknown_kinds_naming_them():
    model = robot("mobayen2021_3dof").model
    sc = tsmc.scenario("paper-3dof")
    with pytest.raises(InvalidInputError, match=r"^noise_dq: velocity='difference' has no"):
        Sensors.of(sc.with_options(velocity="difference", noise_dq=1e-3), model, None, 1e-3)
    with pytest.raises(
        InvalidInputError, match=r"^velocity: expected one of \['sensor', 'difference'\]"
    ) as caught:
        Sensors.of(sc.with_options(velocity="diference"), model, None, 1e-3)
    assert "did you mean 'difference'" in str(caught.value)


@pytest.mark.parametrize("case", ["encoders-theorem2-implicit-tde", "noise-barrier"])
def test_a_velocity_sensor_gives_the_runs_of_before_to_the_bit(case):
    spec = __import__("importlib.util").util.spec_from_file_location(
        "make_runs_before_sensing", DATA / "make_runs_before_sensing.py"
    )
    module = __import__("importlib.util").util.module_from_spec(spec)
    spec.loader.exec_module(module)
    before = np.load(DATA / "runs_before_sensing.npz")
    result = module.run(case)
    assert result.velocity == "sensor"
    np.testing.assert_array_equal(result.u, before[f"{case}/u"])
    # what the controller saw is what tsmc recorded as e before: now e_measured
    np.testing.assert_array_equal(result.e_measured, before[f"{case}/e"])


# --- the metrics read the true error ----------------------------------------------------------


def test_the_metrics_read_the_plants_error_not_the_encoders_reading():
    sc = tsmc.scenario("paper-3dof-positions").with_options(duration=0.6, window_start=0.3)
    result = simulate(sc, "theorem2", estimator="eso", discretization="implicit")
    assert result.ok and result.velocity == "difference"
    np.testing.assert_array_equal(result.e, result.q - result.qd)
    counts = (result.e_measured + result.qd) / ENCODER_17_BIT
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.abs(result.e_measured - result.e).max() > ENCODER_17_BIT / 4
    assert result.e_estimated is not None
    assert np.abs(result.e_estimated - result.e_measured).max() > 0
    window = result.t >= 0.3
    np.testing.assert_array_equal(result.max_error(), np.abs(result.e[window]).max(axis=0))


def test_a_result_keeps_its_measured_and_estimated_error_through_a_file(tmp_path):
    sc = tsmc.scenario("paper-3dof-positions").with_options(duration=0.05)
    result = simulate(sc, "theorem2", estimator="eso")
    again = tsmc.SimulationResult.from_npz(result.to_npz(tmp_path / "run"))
    np.testing.assert_array_equal(again.e_measured, result.e_measured)
    np.testing.assert_array_equal(again.e_estimated, result.e_estimated)
    assert again.velocity == "difference"


# --- the ESO's kernels against their closed forms ----------------------------------------------


def transition(order: int, T: float) -> np.ndarray:
    """Φ of the chain of integrators (e, ė, d[, ḋ]) over T."""
    return np.array(
        [[T ** (j - i) / math.factorial(j - i) if j >= i else 0.0 for j in range(order)]
         for i in range(order)]
    )  # fmt: skip


def ackermann(order: int, T: float, p: float) -> np.ndarray:
    """The current estimator's L by Ackermann's formula: every pole of (I − LC)Φ at p."""
    Phi = transition(order, T)
    C = np.eye(order)[:1]
    O = np.vstack([C @ np.linalg.matrix_power(Phi, k + 1) for k in range(order)])
    alpha = np.linalg.matrix_power(Phi - p * np.eye(order), order)
    return alpha @ np.linalg.solve(O, np.eye(order)[:, -1])


@pytest.mark.parametrize("order", [3, 4])
@pytest.mark.parametrize("wT", [1e-3, 0.05, 0.15, 1.0, 10.0])
def test_eso_gains_are_ackermanns_and_put_every_pole_at_the_bandwidth(order, wT):
    T = 1e-3
    p = math.exp(-wT)
    L = np.array(eso_gains(order, T, wT / T)[:order])
    np.testing.assert_allclose(L, ackermann(order, T, p), rtol=1e-6, atol=1e-12)
    error = (np.eye(order) - np.outer(L, np.eye(order)[0])) @ transition(order, T)
    # (z − p)^n: (A − p I)^n vanishes (the eigenvalues of a repeated pole are ill-conditioned)
    scale = np.abs(np.linalg.matrix_power(error, order)).max() + 1.0
    residue = np.linalg.matrix_power(error - p * np.eye(order), order)
    assert np.abs(residue).max() < 1e-9 * scale


def double_integrator(order: int, T: float, n: int, d0: float, ramp: float, seed: int = 0):
    """Samples of ë = a + d, d = d0 + ramp t, exactly: (y, a, e, ė, d, ḋ) per sample."""
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 2.0, n)
    x = np.array([0.3, -0.5, d0, ramp])
    rows = []
    for k in range(n):
        rows.append((x[0], a[k], *x))
        e, de, d, dd = x
        x = np.array([
            e + T * de + T * T / 2 * (a[k] + d) + T**3 / 6 * dd,
            de + T * (a[k] + d) + T * T / 2 * dd,
            d + T * dd,
            dd,
        ])  # fmt: skip
    return rows


@pytest.mark.parametrize(("order", "ramp"), [(3, 0.0), (4, 0.0), (4, 3.0)])
def test_eso_error_follows_its_recurrence_and_decays_at_the_bandwidths_rate(order, ramp):
    T, w = 1e-3, 150.0
    rows = double_integrator(order, T, 400, d0=2.0, ramp=ramp)
    A = (np.eye(order) - np.outer(eso_gains(order, T, w)[:order], np.eye(order)[0])) @ (
        transition(order, T)
    )
    estimate = (rows[0][0], 0.0, 0.0, 0.0)  # from the measured e, ė = 0, d = 0
    truth0 = np.array(rows[0][2 : 2 + order])
    error = np.array(estimate[:order]) - truth0
    p = math.exp(-w * T)
    for k in range(1, len(rows)):
        y, a_prev = rows[k][0], rows[k - 1][1]
        estimate = eso_update(order, T, w, y, a_prev, *estimate)
        error = A @ error  # the recurrence, computed independently
        truth = np.array(rows[k][2 : 2 + order])
        np.testing.assert_allclose(np.array(estimate[:order]) - truth, error, atol=1e-9)
        # decays as k^(n−1) p^k (its initial size: 2 rad/s² of d, 0.5 rad/s of ė)
        bound = 10.0 * (1 + k) ** (order - 1) * p**k * np.abs(truth0).sum() / T
        assert np.abs(error).max() <= bound + 1e-9
    assert abs(estimate[2] - rows[-1][4]) < 1e-8  # d̂ has converged


def test_a_third_order_eso_lags_a_ramp_by_a_constant_the_fourth_order_does_not():
    T, w, ramp = 1e-3, 150.0, 5.0
    lag = {}
    for order in (3, 4):
        rows = double_integrator(4, T, 3000, d0=0.0, ramp=ramp)
        estimate = (rows[0][0], rows[0][3], 0.0, 0.0)
        for k in range(1, len(rows)):
            estimate = eso_update(order, T, w, rows[k][0], rows[k - 1][1], *estimate)
        lag[order] = rows[-1][4] - estimate[2]
    # order 3 (d constant in its model): the steady lag of a type-1 loop, of order ramp / ω_o
    assert ramp / w / 10 < lag[3] < 10 * ramp / w
    assert abs(lag[4]) < 1e-9


@pytest.mark.parametrize("order", [3, 4])
@pytest.mark.parametrize("wT", [1e-3, 1e-2, 1.0, 3.0, 10.0])
def test_eso_is_stable_for_every_bandwidth_times_period(order, wT):
    T = 1e-3
    w = wT / T
    steps = int(min(max(20.0 / wT, 60), 4e4))  # (p^k ~ e^-20 at the end, or n k^3 p^k)
    estimate = (1.0, 1.0, 1.0, 1.0)  # a wrong start, the truth at rest at zero
    peak = 0.0
    for _ in range(steps):
        estimate = eso_update(order, T, w, 0.0, 0.0, *estimate)
        peak = max(peak, max(abs(x) for x in estimate))
    assert all(math.isfinite(x) for x in estimate)
    assert max(abs(x) for x in estimate[:2]) < 1e-3
    assert peak < 1e13


# --- the differentiator ----------------------------------------------------------------------


@pytest.mark.parametrize("T", [1e-3, 1e-2])
@pytest.mark.parametrize("signal", ["quadratic", "sine"])
def test_the_implicit_differentiator_is_exact_to_half_lipschitz_times_period(T, signal):
    L = 10.0
    t = np.arange(0.0, 10.0, T)
    if signal == "quadratic":  # |f''| = L: the bound
        f, df = 0.5 * L * t**2 - t, L * t - 1.0
    else:
        f, df = L / 4 * np.sin(2 * t), L / 2 * np.cos(2 * t)
    z0, z1 = f[0], 0.0
    errors = []
    for k in range(1, len(t)):
        z0, z1 = levant_update(T, L, f[k], z0, z1)
        errors.append(z1 - df[k])
    tail = np.abs(errors[len(errors) // 2 :])
    # On its sliding set the implicit step is the backward difference: error |f''| T / 2.
    assert tail.max() <= L * T / 2 * (1 + 1e-6) + T * T * L
    assert tail.max() > L * T / 2 * 0.9  # and not better: the bound is reached


def test_the_differentiator_keeps_noise_to_the_square_root_of_lipschitz_times_noise():
    T, L = 1e-3, 10.0
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 10.0, T)
    for eps in (1e-5, 1e-4, 1e-3):
        f = L / 4 * np.sin(2 * t) + rng.uniform(-eps, eps, len(t))
        df = L / 2 * np.cos(2 * t)
        z0, z1 = f[0], 0.0
        errors = []
        for k in range(1, len(t)):
            z0, z1 = levant_update(T, L, f[k], z0, z1)
            errors.append(z1 - df[k])
        tail = np.abs(errors[len(errors) // 2 :]).max()
        assert tail <= 3.0 * math.sqrt(L * eps) + L * T  # measured 1.7–2.3 √(L ε)
        difference = np.abs(np.diff(f) / T - df[1:])[len(t) // 2 :].max()
        assert tail < difference  # (the difference's noise is 2 ε / T)


# --- the controller with them ----------------------------------------------------------------


def test_the_eso_runs_on_positions_alone_and_uses_a_velocity_only_to_start_from():
    arm = robot("mobayen2021_3dof")
    rng = np.random.default_rng(0)
    rows = [(rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3)) for _ in range(30)]
    a = TSMCController(arm, "theorem2", estimator="eso", known={"coriolis", "friction"})
    b = TSMCController(arm, "theorem2", estimator="eso", known={"coriolis", "friction"})
    for k, (q, qd) in enumerate(rows):
        ua = a.compute(q, None, qd)
        ub = b.compute(q, np.zeros(3) if k == 0 else rng.normal(0, 5, 3), qd)
        np.testing.assert_array_equal(ua, ub)
    assert a.state.velocity.shape == (3,) and a.state.e_estimated.shape == (3,)
    np.testing.assert_array_equal(a.state.velocity, b.state.velocity)


def test_the_eso_integrates_the_command_the_rate_limit_applied():
    """A held command is what the ESO integrates (the unit double integrator, τ = q̈).

    The first command is held by the rate limit; the next sample is exactly the ESO's
    prediction with the applied torque: no innovation, so the estimate is that prediction
    (and d̂ stays 0).
    """
    unit, T, rate = robot("unit"), 1e-3, 50.0
    ctrl = TSMCController(unit, "theorem2", estimator="eso", rate_limit=rate, lam=5.0)
    q1, qd1, dqd1 = np.array([0.2]), np.array([0.0]), np.array([0.0])
    u1 = ctrl.compute(q1, np.zeros(1), qd1, dqd1, np.zeros(1))
    assert ctrl.rate_limited[0] and abs(u1[0]) == pytest.approx(rate * T)  # from 0 (holding)
    e1, de1 = 0.2, 0.0
    a = u1[0] - 0.0  # applied v − q̈_d (M = 1, no bias force)
    e2 = e1 + T * de1 + T * T / 2 * a
    de2 = de1 + T * a
    qd2 = np.array([0.01])
    ctrl.compute(qd2 + e2, None, qd2, dqd1, np.zeros(1))
    state = ctrl.state
    assert state.e_estimated[0] == pytest.approx(e2, abs=1e-15)
    assert state.velocity[0] == pytest.approx(dqd1[0] + de2, abs=1e-12)
    assert state.disturbance[0] == pytest.approx(0.0, abs=1e-9)


def test_velocity_filter_levant_differentiates_the_measured_error():
    unit, T, L = robot("unit"), 1e-3, 20.0
    ctrl = TSMCController(unit, "smc", velocity_filter="levant", levant_lipschitz=L)
    z0, z1 = 0.0, 0.0
    for k in range(40):
        q = np.array([0.3 * math.sin(2 * k * T) + 1e-4 * (-1) ** k])
        ctrl.compute(q, None if k else np.zeros(1), np.zeros(1))
        if k == 0:
            z0, z1 = q[0], 0.0
        else:
            z0, z1 = levant_update(T, L, q[0], z0, z1)
        assert ctrl.state.velocity[0] == pytest.approx(z1, abs=1e-12)
        assert ctrl.state.e[0] == q[0]  # e stays the measured error


ESTIMATORS = {
    "eso4": {"estimator": "eso"},
    "eso3": {"estimator": "eso", "eso_order": 3, "eso_bandwidth": 80.0},
    "levant": {"velocity_filter": "levant", "levant_lipschitz": 200.0},
    "levant-tde": {"velocity_filter": "levant", "estimator": "tde"},
}


@pytest.mark.parametrize("backend", ["numba"])
@pytest.mark.parametrize(
    "drives", [{}, {"delay": 1, "rate_limit": 200.0, "saturate": True, "effort_limit": 30.0}],
    ids=["ideal", "delay-and-limits"],
)  # fmt: skip
@pytest.mark.parametrize(
    ("law", "discretization"),
    [(law, kind) for law in ("theorem2", "barrier", "super_twisting") for kind in
     ("explicit", "implicit")] + [("computed_torque", "explicit")],
)  # fmt: skip
@pytest.mark.parametrize("estimator", list(ESTIMATORS))
def test_both_backends_agree_step_by_step_for_every_estimator(
    estimator, law, discretization, drives, backend
):
    needs_numba(backend)
    arm = robot("mobayen2021_3dof")
    options = {**ESTIMATORS[estimator], **drives, "discretization": discretization}
    rng = np.random.default_rng(7)
    python = TSMCController(arm, law, backend="python", **options)
    compiled = TSMCController(arm, law, backend=backend, **options)
    q = rng.normal(0, 0.3, 3)
    for k in range(60):
        qd = 0.2 * np.sin(0.05 * k + np.arange(3))
        q = q + rng.normal(0, 2e-3, 3)
        counts = np.round(q / ENCODER_17_BIT) * ENCODER_17_BIT
        up = python.compute(counts, None, qd, np.zeros(3), np.zeros(3))
        uc = compiled.compute(counts, None, qd, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(uc, up, rtol=1e-12, atol=1e-12)
    for name in ("velocity", "e_estimated", "disturbance", "s"):
        a, b = getattr(python.state, name), getattr(compiled.state, name)
        if a is None:
            assert b is None
        else:
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)


def test_the_pendulum_runs_the_eso_on_its_output_with_the_measured_velocity():
    sc = tsmc.scenario("paper-pendulum-hanging").with_options(duration=3.0)
    result = simulate(sc, "theorem2", estimator="eso", discretization="implicit")
    assert result.ok, result.message
    assert result.e_estimated is not None and result.e_estimated.shape[1] == 1
    # measured 2.7e-8 rad (TDE 8.6e-7, no estimator 4.3e-6 over 5 s)
    assert result.max_error().max() < 1e-6


def test_an_underactuated_robot_needs_the_velocity_even_with_the_eso():
    pendulum = tsmc.scenario("paper-pendulum")
    ctrl = TSMCController(
        pendulum.robot, "theorem2", estimator="eso", actuated=pendulum.actuated,
        outputs=pendulum.outputs,
    )  # fmt: skip
    q = pin.neutral(ctrl.robot.model)
    with pytest.raises(InvalidInputError, match=r"^dq: .*passive joints' velocity"):
        ctrl.compute(q, None, q)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"estimator": "eso", "eso_bandwidth": 0.0}, r"^eso_bandwidth: expected a finite num"),
        ({"estimator": "eso", "eso_bandwidth": -5.0}, r"^eso_bandwidth: expected a finite num"),
        ({"estimator": "eso", "eso_bandwidth": math.nan}, r"^eso_bandwidth: .*got nan at output 0"),
        ({"estimator": "eso", "eso_bandwidth": math.inf}, r"^eso_bandwidth: .*got inf"),
        ({"estimator": "eso", "eso_bandwidth": [100.0, 9.0]}, r"^eso_bandwidth: .*shape \(2,\)"),
        ({"estimator": "eso", "eso_bandwidth": "fast"}, r"^eso_bandwidth: .*got 'fast'"),
        ({"estimator": "eso", "eso_order": 5}, r"^eso_order: expected 3 \(e, ė, d\) or 4"),
        ({"estimator": "eso", "eso_order": 3.0}, r"^eso_order: expected 3"),
        ({"eso_bandwidth": 100.0}, r"^eso_bandwidth: sets the ESO's: give estimator='eso'"),
        ({"estimator": "tde", "eso_order": 3}, r"^eso_order: sets the ESO's"),
        ({"velocity_filter": "levnt"}, r"^velocity_filter: expected one of \[None, 'levant'\]"),
        ({"levant_lipschitz": 10.0}, r"^levant_lipschitz: sets the differentiator's"),
        ({"velocity_filter": "levant", "levant_lipschitz": 0}, r"^levant_lipschitz: expected"),
        ({"estimator": "eso", "velocity_filter": "levant"}, r"^velocity_filter: the ESO estimates"),
        ({"estimator": "esoo"}, r"^estimator: expected one of \[None, 'tde', 'eso'\]"),
    ],
)  # fmt: skip
def test_bad_estimator_options_are_errors_that_name_them(options, message):
    with pytest.raises(InvalidInputError, match=message):
        TSMCController(robot("mobayen2021_3dof"), "theorem2", **options)


def test_eso_bandwidth_per_output_is_accepted_and_kept():
    ctrl = TSMCController(
        robot("mobayen2021_3dof"), "theorem2", estimator="eso", eso_bandwidth=[100, 150, 200]
    )
    np.testing.assert_array_equal(ctrl.eso_bandwidth, [100.0, 150.0, 200.0])


@pytest.mark.parametrize("rate", [1000.0, 2000.0])
def test_the_barrier_with_the_eso_tracks_on_positions_alone_without_chattering(rate):
    """Issue 25's target: max|e| <= 1e-3 rad at HF <= 1e-3, at 1 and 2 kHz.

    paper-3dof-positions (17-bit encoders, velocity by difference), barrier ε = 0.02 implicit
    + ESO (measured 9.1e-4 / 6.0e-4 and 9.1e-4 / 2.6e-4; TDE on the same sensors: HF 0.96).
    """
    sc = tsmc.scenario("paper-3dof-positions")
    gains = {**sc.gains, "barrier": {**sc.gains.get("barrier", {}), "eps": 0.02}}
    sc = sc.with_options(gains=gains, duration=10.0, control_rate=rate)
    result = simulate(sc, "barrier", discretization="implicit", estimator="eso")
    assert result.ok, result.message
    assert result.max_error().max() <= 1e-3
    assert result.hf_fraction_worst() <= 1e-3


def test_on_frankas_drives_with_positions_alone_the_eso_tracks_where_tde_does_not():
    """The ESO integrates the commands applied: it tracks on Franka's drives.

    panda-hardware (delay 1, 1000 N m/s, effort limits) with 17-bit encoders and the velocity
    by difference: within both limits, 4.4e-4 rad over 3 s; TDE on the differenced velocity
    does not track (0.19 rad).
    """
    sc = tsmc.scenario("panda-hardware").with_options(
        duration=3.0, encoder_resolution=ENCODER_17_BIT, velocity="difference"
    )
    eso = simulate(sc, "theorem2", estimator="eso")
    tde = simulate(sc, "theorem2", estimator="tde")
    assert eso.ok and eso.within_limits
    assert eso.max_error().max() < 1e-3
    assert tde.max_error().max() > 50 * eso.max_error().max()


def test_the_mujoco_plant_runs_on_positions_alone_with_the_eso():
    pytest.importorskip("mujoco")
    sc = tsmc.scenario("paper-3dof-positions").with_options(duration=3.0, plant="mujoco")
    result = simulate(sc, "barrier")
    assert result.ok, result.message
    assert result.controller_options["estimator"] == "eso"
    assert result.max_error().max() < 1e-3  # measured 2.7e-4 over t >= 2 s


# --- the joint observer (a task-space controller's sensor side) ------------------------------


def _double_integrator(T: float, steps: int, d: float) -> tuple[np.ndarray, np.ndarray, list]:
    """Exact samples of q̈ = a + d under a held a_k = sin(3 k T): q, q̇ and the a's."""
    q, v, qs, vs, a_s = 0.3, -0.5, [], [], []
    for k in range(steps):
        a = math.sin(3.0 * k * T)
        qs.append(q), vs.append(v), a_s.append(a)
        q, v = q + T * v + T * T / 2 * (a + d), v + T * (a + d)
    return np.array(qs), np.array(vs), a_s


def test_the_joint_eso_observes_velocity_and_a_constant_disturbance_from_positions():
    from tsmc.control.estimators import JointObserver

    T, d = 1e-3, 0.7
    qs, vs, a_s = _double_integrator(T, 800, d)
    model = robot("unit").model
    observer = JointObserver(model, "eso", np.array([100.0]), 4, euclidean=True)
    applied = np.zeros(1)
    for k in range(len(qs)):
        velocity, disturbance = observer.update(qs[k : k + 1], None, applied, T)
        observer.commit()
        applied = np.array([a_s[k]])
    # the estimation error decays as k³ e^{-ω T k}: 1e-13 of the start after 0.8 s
    assert velocity[0] == pytest.approx(vs[-1], abs=1e-9)
    assert disturbance[0] == pytest.approx(d, abs=1e-7)


def test_the_joint_observer_is_the_steps_eso_on_q_itself():
    """On a vector space, observing y = q − q̂ and moving q̂ is the kernel on q (shift invariance)."""
    from tsmc.control.estimators import JointObserver

    T, w = 1e-3, 80.0
    qs, _, a_s = _double_integrator(T, 200, -0.2)
    observer = JointObserver(robot("unit").model, "eso", np.array([w]), 4, euclidean=True)
    state = (qs[0], 0.0, 0.0, 0.0)
    applied = np.zeros(1)
    for k in range(len(qs)):
        velocity, disturbance = observer.update(qs[k : k + 1], np.zeros(1), applied, T)
        observer.commit()
        if k:
            state = eso_update(4, T, w, qs[k], a_s[k - 1], *state)
        applied = np.array([a_s[k]])
        assert observer.q[0] == pytest.approx(state[0], abs=1e-12)
        assert velocity[0] == pytest.approx(state[1], abs=1e-9)
        assert disturbance[0] == pytest.approx(state[2], abs=1e-6)


@pytest.mark.parametrize("kind", ["eso", "levant"])
def test_the_joint_observer_turns_a_continuous_joint_through_pi_without_a_wrap(kind):
    from tsmc.control.estimators import JointObserver

    wheel = robot("wheel").model  # nq = 2 (cos, sin), nv = 1
    T, speed = 1e-3, 3.0
    observer = JointObserver(wheel, kind, np.array([100.0]), 4, np.array([1.0]))
    estimates = []
    for k in range(2500):  # 7.5 rad: through ±π twice
        angle = 0.5 + speed * k * T
        q = np.array([math.cos(angle), math.sin(angle)])
        velocity, _ = observer.update(q, np.array([speed]), np.zeros(1), T)
        observer.commit()
        estimates.append(velocity[0])
    np.testing.assert_allclose(estimates, speed, atol=1e-9)  # a jump of 2π/T if it wrapped


def test_the_joint_differentiator_follows_a_smooth_joint_within_its_bound():
    from tsmc.control.estimators import JointObserver

    T = 1e-3
    observer = JointObserver(robot("unit").model, "levant", lipschitz=np.array([2.0]),
                             euclidean=True)  # fmt: skip
    errors = []
    for k in range(3000):
        t = k * T
        velocity, disturbance = observer.update(np.array([math.sin(t)]), None, np.zeros(1), T)
        observer.commit()
        errors.append(abs(velocity[0] - math.cos(t)))
        assert disturbance[0] == 0.0  # (model-free: it estimates no disturbance)
    assert max(errors[1000:]) < 1e-3  # |q̈| <= 1 < L: converged within 1 s (measured 5.0e-4)
