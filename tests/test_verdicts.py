"""A run's verdict: did it track, and did its commanded effort stay within the limits.

Tracking is judged against the scenario's tolerance over the metric window, effort against
the actuators' rated limits.

The robots are tests/robots.py's: ``UNIT`` (τ = q̈, effort limit 1000 N m) and ``XY`` (two
prismatic joints, M = diag(2, 1), an effort limit of 3 N on x and none on y). Each expected
verdict follows from a number computed from the recorded samples, not from the verdict code.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import tsmc
from robots import robot
from tsmc import JointSinusoid, Scenario, TsmcWarning, simulate


def hold(name, q0, tol: float = 0.01, **options) -> Scenario:
    """Hold the neutral configuration from ``q0``, metrics over t >= 0.5 s of a 1 s run."""
    rob = robot(name) if isinstance(name, str) else tsmc.load_robot(name)
    model = rob.model
    return Scenario(
        name="hold",
        robot=rob,
        reference=JointSinusoid(model, np.zeros(model.nq), np.zeros(model.nv), 1.0),
        q0=np.asarray(q0, float),
        duration=1.0,
        window_start=0.5,
        tracking_tol=tol,
        **options,
    )


def test_a_run_whose_window_error_is_under_the_tolerance_is_tracking():
    result = simulate(hold("unit", [0.05]), "computed_torque")
    # Critically damped PD (kp = 64, kd = 16): e(t) = e0 (1 + 8t) e^{-8t}, 0.0046 at 0.5 s.
    assert result.max_error()[0] == pytest.approx(0.05 * 5 * math.exp(-4), rel=0.05)
    assert result.verdict == "tracking" and result.tracking


def test_the_same_run_against_a_tighter_tolerance_is_not_tracking_and_says_why():
    worst = simulate(hold("unit", [0.2]), "computed_torque").max_error()[0]
    result = simulate(hold("unit", [0.2], tol=worst / 2), "computed_torque")
    assert result.verdict == "not tracking" and not result.tracking
    text = result.verdict_text()
    assert f"max|e| {worst:.3g} rad on j" in text and f"tolerance {worst / 2:g}" in text


def test_the_tolerance_defaults_to_the_settling_tolerance():
    scenario = hold("unit", [0.2], tol=None).with_options(settle_tol=0.123)
    assert simulate(scenario, "smc", duration=0.6).tracking_tol == 0.123


def test_a_diverged_run_is_neither_tracking_nor_ok():
    result = simulate(hold("unit", [0.2], max_speed=0.01), "computed_torque")
    assert result.status == "diverged" and result.verdict == "diverged" and not result.tracking


def test_limit_ratio_is_the_peak_commanded_force_over_the_urdf_effort_limit():
    # x starts 1 m off: kp e = 64 m/s² on M_xx = 2 kg asks 128 N of a 3 N drive; y has none.
    result = simulate(hold("xy", [1.0, 0.0]), "computed_torque")
    ratio = result.limit_ratio()
    assert ratio[0] == pytest.approx(np.abs(result.u[:, 0]).max() / 3.0)
    assert ratio[0] == pytest.approx(128.0 / 3.0, rel=1e-9)  # the first sample: u = M kp e
    assert math.isnan(ratio[1])
    assert result.within_limits is False
    assert "beyond the effort limit on x (42.7x)" in result.verdict_text()
    assert result.verdict_label() == "not tracking, over limit"  # clipped at 3 N, it lags


def test_a_run_within_its_limits_says_so():
    result = simulate(hold("xy", [0.02, 0.0]), "computed_torque")  # 2.56 N of 3 N at t = 0
    assert result.limit_ratio()[0] == pytest.approx(2.56 / 3.0, rel=1e-9)
    assert result.within_limits is True
    assert result.verdict_text() == "tracking, within the effort limits"


def _hf_by_periodogram(result) -> float:
    """The share of u's energy above 50 Hz over the window, by a plain periodogram (no taper)."""
    window = result.t >= result.window_start
    u = result.u[window, 0] - result.u[window, 0].mean()
    power = np.abs(np.fft.rfft(u)) ** 2
    freqs = np.fft.rfftfreq(u.size, 1.0 / result.control_rate)
    return float(power[freqs > 50].sum() / power[freqs > 0].sum())


def test_a_command_that_switches_at_the_sampling_rate_is_tracking_but_chattering():
    """The bug: theorem2 with HF 1.00 on a plain URDF read "tracking; within the effort limits"."""
    result = simulate(hold("unit", [0.05]), "smc")
    # u = -K sgn(s) flips sign at nearly every sample: the energy is at 500 Hz, none below 50.
    flips = np.mean(np.diff(np.sign(result.u[result.t >= 0.5, 0])) != 0)
    assert flips > 0.5 and _hf_by_periodogram(result) > 0.9
    assert result.tracking and result.chattering is True
    assert result.verdict_label() == "tracking, chattering"
    text = result.verdict_text()
    assert text.startswith("tracking, chattering (HF 1 on j)"), text
    assert result.summary()["chattering"] is True


def test_a_smooth_command_is_not_chattering_and_the_threshold_is_the_documented_one():
    result = simulate(hold("unit", [0.05]), "computed_torque")
    # The decaying error leaks across 50 Hz without a taper (0.026); it is far below 0.1.
    assert _hf_by_periodogram(result) < 0.05 and result.hf_fraction_worst() < 1e-6
    assert result.chattering is False and "chattering" not in result.verdict_text()
    assert tsmc.metrics.CHATTERING_HF == 0.1
    assert result.hf_fraction_worst() == pytest.approx(result.hf_fraction().max())


def test_a_diverged_run_is_not_judged_for_chattering():
    result = simulate(hold("unit", [0.2], max_speed=0.01), "computed_torque")
    assert result.chattering is None and result.verdict_label() == "diverged"


def test_limits_that_are_not_ratings_are_not_judged():
    result = simulate(hold("xy", [1.0, 0.0], rated_limits=False), "computed_torque")
    assert result.input_limit == ()
    assert np.all(np.isnan(result.limit_ratio())) and result.within_limits is None
    assert "effort limit" not in result.verdict_text()


def test_the_paper_scenarios_state_no_limits_to_judge():
    from tsmc import scenario

    for name in ("paper-3dof", "paper-pendulum-hanging"):
        assert scenario(name).rated_limits is False


def test_prismatic_outputs_are_in_metres_and_their_inputs_in_newtons():
    result = simulate(hold("xy", [0.02, 0.0]), "smc", duration=0.6)
    assert result.output_units == ("m", "m") and result.input_units == ("N", "N")
    unit = simulate(hold("unit", [0.2]), "smc", duration=0.6)
    assert unit.output_units == ("rad",) and unit.input_units == ("N m",)


def test_a_scenario_input_unit_names_every_input():
    result = simulate(hold("unit", [0.2], input_unit="V"), "smc", duration=0.6)
    assert result.input_units == ("V",)


def test_verdict_fields_survive_a_round_trip_through_npz(tmp_path):
    result = simulate(hold("xy", [1.0, 0.0]), "computed_torque")
    again = type(result).from_npz(result.to_npz(tmp_path / "run"))
    assert again.input_limit == (3.0, math.inf)  # JSON has no inf: written as null
    assert again.tracking_tol == result.tracking_tol
    assert again.output_units == result.output_units and again.input_units == result.input_units
    assert again.verdict_text() == result.verdict_text()


def test_summary_carries_the_verdict_as_json_values():
    summary = simulate(hold("xy", [1.0, 0.0]), "computed_torque").summary()
    # e(0.5 s) = 1 m · 5 e^{-4} = 0.092 m, over the 0.01 m tolerance.
    assert summary["verdict"] == "not tracking" and summary["tracking"] is False
    assert summary["within_limits"] is False
    assert summary["limit_ratio"][1] is None and summary["tracking_tol"] == 0.01


def disturbed_barrier(rate: float, **options) -> Scenario:
    """The unit joint under d = 15 sin 3t rad/s² (unknown), the barrier with ε = 0.2."""
    unit = robot("unit")
    return Scenario(
        name="disturbed",
        robot=unit,
        reference=JointSinusoid(unit.model, np.zeros(1), np.array([0.5]), omega=3.0),
        disturbance=lambda t, q, dq: np.array([15.0 * math.sin(3.0 * t)]),
        duration=3.0,
        control_rate=rate,
        gains={"barrier": {"eps": 0.2}},
        controller_options=options,
    )


def test_barrier_guard_events_are_in_the_verdict_and_a_warning_names_the_condition():
    """At 250 Hz, ε = 0.2 holds only |d| < √(2ε/T) − 1 = 9 rad/s² stably: d reaches 15."""
    with pytest.warns(
        TsmcWarning, match=r"barrier: \|s\| reached eps .*guard events: \d+ on j\); "
    ) as rec:
        result = simulate(disturbed_barrier(250.0), "barrier")
    message = str(rec[0].message)
    assert "holds only |d| < sqrt(2 eps/dt) - 1 = 9 rad/s^2" in message
    assert "discretization='implicit' with estimator='tde'" in message
    events = int(result.guard_events[0])
    switched = np.argmax(result.switched[:, 0])
    assert events == np.count_nonzero(np.abs(result.s[switched + 1 :, 0]) >= 0.2) > 0
    assert result.verdict_text().endswith(
        f"; barrier guard events (|s| >= eps after the switch): {events} on j"
    )
    with pytest.warns(
        TsmcWarning, match=r"implicit barrier keeps the nominal next s only 0.0263 rad/s"
    ):
        simulate(disturbed_barrier(250.0, discretization="implicit"), "barrier")


def test_a_barrier_that_holds_its_band_has_no_guard_event_in_its_verdict():
    """At 2 kHz the same barrier holds |d| < √(2ε/T) − 1 = 27 rad/s²: d = 15 is held."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", TsmcWarning)
        result = simulate(disturbed_barrier(2000.0), "barrier")
    assert result.guard_events[0] == 0 and "guard" not in result.verdict_text()


def test_a_model_built_in_code_without_limits_has_none_to_judge():
    """Regression: Pinocchio's "no limit" (1.8e308) counted as a limit: "within the limits"."""
    import pinocchio as pin

    model = pin.Model()
    inertia = pin.Inertia(1.0, np.zeros(3), np.eye(3))
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    assert model.effortLimit[0] > 1e300
    model.lowerPositionLimit[:] = -10.0
    model.upperPositionLimit[:] = 10.0
    result = simulate(hold(model, [0.05]), "computed_torque")
    assert result.input_limit == (math.inf,) and result.within_limits is None
