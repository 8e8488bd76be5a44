"""Implicit discretization and time-delay estimation in the controller (issue 10).

The scalar solves themselves are checked against their equations in test_implicit.py; here:
the controller's command is the implicit root of each law (on the unit double integrator,
τ = v, with the root found by an independent bisection), the TDE estimate is the formula of
the issue step by step, both backends agree on every law × discretization × estimator, the
closed loop is second order with TDE, the implicit barrier keeps |s| < ε where the explicit
one cannot, and bad options are refused by name.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tsmc
from robots import robot
from tsmc import InvalidInputError, TSMCController
from tsmc.control.pieces.power_rate import barrier_power_root
from tsmc.control.pieces.super_twisting import super_twisting_implicit

pytestmark = pytest.mark.usefixtures("each_backend")

UNIT = robot("unit")
Z = np.zeros(1)
T = 1e-3


def root(w, st: float, T: float) -> float:
    """X with x + T w(x) = st, w non-decreasing, by bisection (the set-valued sgn at 0 too)."""
    if st == 0.0:
        return 0.0
    sign = math.copysign(1.0, st)
    if abs(st) <= T * sign * w(sign * 0.0 + sign * 1e-300):
        return 0.0
    lo, hi = 0.0, abs(st)
    for _ in range(3000):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if mid + T * sign * w(sign * mid) < abs(st):
            lo = mid
        else:
            hi = mid
    return sign * 0.5 * (lo + hi)


def sgn(x: float) -> float:
    return float((x > 0) - (x < 0))


def implicit_command(law: str, s: float, lam: float = 2.0, **gains) -> float:
    """The torque of one implicit step at e = 0, ė = s on the unit robot (τ = v = -λ s - w)."""
    ctrl = TSMCController(UNIT, law, discretization="implicit", lam=lam, **gains)
    return float(ctrl.compute(Z, np.array([s]), Z, dt=T)[0])


K, R = 3.6, 1.0 / 3.0  # k = μn/(ηm) = 0.6·3/(0.1·5), r = b + 1 − m/n
TERMINAL = dict(mu=0.6, eta=0.1, m=5, n=3, b=1)


@pytest.mark.parametrize("s", [0.5, -0.5, 1e-4, -3e-3, 20.0])
def test_implicit_theorem2_commands_the_root_of_its_law_at_the_next_sample(s):
    dhat0 = 0.7
    w = lambda x: K * abs(x) ** R * sgn(x) + dhat0 * sgn(x)  # noqa: E731
    x = root(w, s, T)
    tau = implicit_command("theorem2", s, dhat0=dhat0, psi=0.3, **TERMINAL)
    assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("s", [0.5, -0.5, 1e-4, -3e-3])
def test_implicit_sign_law_is_k_sat_of_s_over_t_k(s):
    tau = implicit_command("smc", s, K=30.0)
    expected = 30.0 * max(-1.0, min(1.0, s / (T * 30.0)))
    assert tau == pytest.approx(-2.0 * s - expected, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("s", [0.04, -0.02, 1e-3, 0.3])
def test_implicit_boundary_layer_and_printed_theorem2_are_their_roots(s):
    sat = lambda x: 30.0 * max(-1.0, min(1.0, x / 0.05))  # noqa: E731
    tau = implicit_command("boundary_layer", s, K=30.0, phi=0.05)
    assert tau == pytest.approx(-2.0 * s - (s - root(sat, s, T)) / T, rel=1e-9, abs=1e-9)
    # eq. 24 as printed: w = k sig(x)^r + D̂, a constant D̂ without sgn
    d = 0.7
    x = root(lambda x: K * abs(x) ** R * sgn(x), s - T * d, T)
    tau = implicit_command("theorem2_printed", s, dhat0=d, psi=0.3, **TERMINAL)
    assert tau == pytest.approx(-2.0 * s - d - (s - T * d - x) / T, rel=1e-9, abs=1e-9)


def test_implicit_barrier_after_the_switch_is_the_smaller_root_and_never_reaches_eps():
    eps = 0.2
    ctrl = TSMCController(UNIT, "barrier", discretization="implicit", lam=2.0, eps=eps)
    ctrl.compute(Z, Z, Z, dt=T)  # s = 0: switches
    for s in [0.05, -0.19, 0.199999, 5.0, -1e6]:
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        x = root(lambda x: x / (eps - abs(x)) if abs(x) < eps else math.inf * sgn(x), s, T)
        assert abs(x) < eps
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-9)
        # the gain in use, |x|/(ε − |x|) = |w| (w = (s − x)/T is the better conditioned)
        assert ctrl.state.dhat[0] == pytest.approx(abs(s - x) / T, rel=1e-9)
        if abs(s) < 1:
            assert ctrl.state.dhat[0] == pytest.approx(abs(x) / (eps - abs(x)), rel=1e-6)


def test_implicit_barrier_tsmc_reports_only_the_barrier_part_of_its_gain() -> None:
    """After the switch, the gain in use is |x|/(ε − |x|), x the barrier-power root.

    Gap: the reported gain (|w| less k|x|^r) was checked only for ``barrier``, whose w has no
    reaching term; reporting |w| whole for ``barrier_tsmc`` passed every test.
    """
    eps = 0.2
    ctrl = TSMCController(UNIT, "barrier_tsmc", discretization="implicit", lam=2.0, eps=eps,
                          psi=0.3, dhat0=0.7, **TERMINAL)  # fmt: skip
    ctrl.compute(Z, Z, Z, dt=T)  # s = 0: switches
    assert ctrl.state.switched[0]
    k = 0.6 * 3 / (0.1 * 5)  # μn/(ηm), as the gains compute it
    for s in [0.05, -0.15, 0.5, -3.0]:
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        x = barrier_power_root(s, T, k, R, eps)
        assert 0.0 < abs(x) < eps
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-12)
        assert ctrl.state.dhat[0] == pytest.approx(abs(x) / (eps - abs(x)), rel=1e-9)


def super_twisting_by_hand(s: float, z: float, k1: float, k2: float) -> tuple[float, float]:
    """(x, z_next) of x = s̃ − T(k₁ sig(x)^½ − z_next), z_next = z − T k₂ sgn x, solved here.

    With v = s̃ + T z: x = 0 if |v| ≤ T² k₂ (then z_next = −s̃/T), else sgn x = sgn v and
    y = |x|^½ is the positive root of y² + T k₁ y − (|v| − T² k₂) = 0.
    """
    v = s + T * z
    if abs(v) <= T * T * k2:
        return 0.0, -s / T
    sign = sgn(v)
    c = abs(v) - T * T * k2
    y = (-T * k1 + math.sqrt((T * k1) ** 2 + 4.0 * c)) / 2.0
    return sign * y * y, z - T * k2 * sign


ST_GAINS = dict(lam=2.0, k1=3.0, k2=50.0)  # k₁ ≠ k₂: swapping them changes x and z


def test_one_implicit_super_twisting_step_commands_its_root_and_keeps_its_next_integral() -> None:
    """τ = −λė − (s − x)/T at e = 0, ė = s, and state.z = z_next, (x, z_next) of the kernel.

    Gap: the implicit super-twisting was checked only as a scalar solve and for backend
    agreement; a controller passing k₂ for k₁ (or integrating z backwards) passed every test.
    """
    ctrl = TSMCController(UNIT, "super_twisting", discretization="implicit", **ST_GAINS)
    s = 0.4
    x, z_next = super_twisting_implicit(s, 0.0, T, 3.0, 50.0)
    assert x != 0.0 and z_next != 0.0
    tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
    assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-12)
    assert ctrl.state.z[0] == z_next


def test_implicit_super_twisting_over_a_few_periods_is_the_hand_recurrence() -> None:
    """Six periods, both branches (x ≠ 0, and x = 0 where |s̃ + T z| ≤ T² k₂), by hand.

    Gap: the step integrating z the wrong way (z_next = 2z − z_kernel) agreed with itself on
    both backends and passed every test; here z follows the recurrence written above.
    """
    ctrl = TSMCController(UNIT, "super_twisting", discretization="implicit", **ST_GAINS)
    z, branches = 0.0, set()
    for s in [0.4, -0.25, None, 0.05, None, -1e-3]:
        if s is None:  # a sample on the set: |s̃ + T z| ≤ T² k₂
            s = -T * z + 0.5 * T * T * 50.0
        x, z = super_twisting_by_hand(s, z, 3.0, 50.0)
        branches.add(x == 0.0)
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-9, abs=1e-9)
        assert ctrl.state.z[0] == pytest.approx(z, rel=1e-12)
    assert branches == {True, False}


def test_tde_feeds_forward_the_disturbance_that_explains_the_last_period():
    """d̂_k = (s_k − s_{k−1})/T + r_{k−1}, r = d̂ + w; filtered with a = exp(−T/τ)."""
    tau = 0.004
    a = math.exp(-T / tau)
    ctrl = TSMCController(UNIT, "smc", K=3.0, lam=2.0, estimator="tde", tde_tau=tau)
    s_values = [0.3, 0.28, 0.25, 0.27]
    d_f, r_prev, s_prev = 0.0, 0.0, None
    for k, s in enumerate(s_values):
        tau_cmd = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        if k:
            d_f = a * d_f + (1 - a) * ((s - s_prev) / T + r_prev)
        w = 3.0 * sgn(s)
        assert ctrl.state.disturbance[0] == pytest.approx(d_f, rel=1e-12, abs=1e-12)
        assert tau_cmd == pytest.approx(-2.0 * s - d_f - w, rel=1e-12)
        r_prev, s_prev = d_f + w, s
    assert d_f != 0.0
    plain = TSMCController(UNIT, "smc")
    assert plain.state.disturbance is None and plain.estimator is None


def test_a_rejected_step_does_not_move_the_tde_estimate():
    ctrl = TSMCController(UNIT, "theorem2", estimator="tde", discretization="implicit")
    for s in (0.3, 0.2):
        ctrl.compute(Z, np.array([s]), Z, dt=T)
    before = ctrl.state
    with pytest.raises(InvalidInputError, match=r"^dq: contains NaN"):
        ctrl.compute(Z, np.array([np.nan]), Z, dt=T)
    ctrl.compute(Z, np.array([0.1]), Z, dt=T)
    twin = TSMCController(UNIT, "theorem2", estimator="tde", discretization="implicit")
    for s in (0.3, 0.2, 0.1):
        twin.compute(Z, np.array([s]), Z, dt=T)
    np.testing.assert_array_equal(ctrl.state.disturbance, twin.state.disturbance)
    assert before.steps == 2


class TanhReaching(tsmc.ReachingTerm):
    def __init__(self, K, phi):
        self.K, self.phi = K, phi

    def value(self, s, i):
        return self.K * math.tanh(s / self.phi)


@pytest.mark.parametrize("s", [0.3, -0.01, 1e-5])
def test_a_reaching_term_of_ones_own_is_solved_implicitly_by_its_default_bisection(s):
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=TanhReaching(30.0, 0.05))
    ctrl = TSMCController(UNIT, law, discretization="implicit")
    x = root(lambda x: 30.0 * math.tanh(x / 0.05), s, T)
    tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
    assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    ("options", "argument", "message"),
    [
        ({"discretization": "backward"}, "discretization", r"expected one of \['explicit'"),
        ({"estimator": "kalman"}, "estimator", r"expected one of \[None, 'tde', 'eso'\]"),
        ({"estimator": "tde", "tde_tau": -1.0}, "tde_tau", "expected a finite time >= 0"),
        ({"estimator": "tde", "tde_tau": math.nan}, "tde_tau", "expected a finite time >= 0"),
        ({"estimator": "tde", "tde_tau": "5ms"}, "tde_tau", "expected a time >= 0"),
        ({"tde_tau": 0.005}, "tde_tau", "filters the TDE estimate: give estimator='tde'"),
    ],
)
def test_bad_discretization_options_are_refused_by_name(options, argument, message):
    with pytest.raises(InvalidInputError, match=rf"^{argument}: {message}"):
        TSMCController(UNIT, "theorem2", **options)


def test_implicit_changes_nothing_for_computed_torque():
    rows = [(np.array([0.1]), np.array([0.3]), Z), (np.array([-0.2]), np.array([0.1]), Z)]
    a = TSMCController(UNIT, "computed_torque", discretization="implicit")
    b = TSMCController(UNIT, "computed_torque")
    for row in rows:
        np.testing.assert_array_equal(a.compute(*row), b.compute(*row))


# --- the closed loop ---------------------------------------------------------------------------


def paper(**options) -> tsmc.Scenario:
    sc = tsmc.scenario("paper-3dof")
    return sc.with_options(controller_options={**sc.controller_options, **options})


@pytest.mark.slow
def test_implicit_tde_theorem2_error_is_second_order_in_the_period():
    errors = {}
    for rate in (500, 1000):
        result = tsmc.simulate(
            paper(discretization="implicit", estimator="tde"), "theorem2", control_rate=rate
        )
        assert result.ok
        errors[rate] = result.max_error().max()
    ratio = errors[500] / errors[1000]
    assert 3.0 < ratio < 5.0, errors  # O(T²): about 4
    assert errors[1000] < 5e-5  # the target, on every joint


def test_at_250_hz_the_explicit_barrier_oscillates_the_implicit_one_degrades_and_tde_holds():
    """Unit double integrator, ε = 0.2, λ = 8, a disturbance 15 sin(3t) rad/s², 250 Hz.

    The explicit barrier's equilibrium |s| = ε|d|/(1 + |d|) is unstable once T(1 + |d|)² > 2ε
    (|d| above √(2ε/T) − 1 = 9 here): it oscillates (guard events, HF fraction 0.44). The guard's
    gain, at most |s|/T, never carries s past the surface in one period, so after the switch
    |s| < ε + T max|d| = 0.26 on the nominal model (measured 0.208) and |e| stays below
    (ε + T max|d|)/λ = 0.0325 (measured 0.021; with the fixed cap 999 of earlier versions s
    was thrown across ±ε and the error reached 0.15 rad). The implicit barrier is smooth but
    plans on the nominal model: its next s stays at most √(εT) − T/2 inside ε, so a
    disturbance with T|d| above that (|d| above about 7) pushes s out (1080 guard events, 0.030
    rad). Time-delay estimation removes the disturbance from what the barrier must hold: no
    guard event at all (0.0033 rad).
    """
    sc = tsmc.Scenario(
        "unit-disturbed",
        UNIT,
        reference=tsmc.JointSinusoid(UNIT.model, Z, np.array([0.5]), omega=3.0),
        disturbance=lambda t, q, dq: np.array([15.0 * math.sin(3.0 * t)]),
        duration=6.0,
        control_rate=250.0,
        gains={"barrier": {"eps": 0.2}},
    )
    runs = {
        name: tsmc.simulate(sc.with_options(controller_options=options), "barrier")
        for name, options in [
            ("explicit", {}),
            ("implicit", {"discretization": "implicit"}),
            ("implicit+tde", {"discretization": "implicit", "estimator": "tde"}),
        ]
    }
    assert all(r.ok and r.switched[-1].all() for r in runs.values())
    explicit, implicit, tde = (runs[k] for k in ("explicit", "implicit", "implicit+tde"))
    assert explicit.guard_events.sum() > 50 and np.mean(explicit.hf_fraction()) > 0.1
    switch = explicit.t >= explicit.t[np.argmax(explicit.switched[:, 0])]
    assert np.abs(explicit.s[switch]).max() < 0.2 + 0.004 * 15.0
    assert explicit.max_error().max() < (0.2 + 0.004 * 15.0) / 8.0
    assert implicit.guard_events.sum() > 100 and implicit.max_error().max() < 0.05
    assert np.mean(implicit.hf_fraction()) < 1e-6
    assert tde.guard_events.sum() == 0 and tde.max_error().max() < 0.005
    after = tde.t >= tde.t[np.argmax(tde.switched[:, 0])]
    assert np.abs(tde.s[after]).max() < 0.2


@pytest.mark.slow
def test_on_example_1_the_implicit_tde_barrier_has_no_guard_event_at_250_hz():
    """With Example 1's unknown gravity the disturbance exceeds that margin: TDE removes it.

    Explicit at 250 Hz, ε = 0.2 holds only |d| < √(2ε/T) − 1 = 9 rad/s²; Example 1's reaches
    about 20 after the switch, so the explicit barrier oscillates: 419 guard events (4, 240,
    175 per joint; 10350 with the fixed cap 999 of earlier versions), 0.0225 rad of error.
    """
    explicit = tsmc.simulate(paper(), "barrier", control_rate=250)
    implicit_tde = tsmc.simulate(
        paper(discretization="implicit", estimator="tde"), "barrier", control_rate=250
    )
    assert explicit.guard_events.sum() > 200
    assert implicit_tde.guard_events.sum() == 0
    assert implicit_tde.max_error().max() < 0.01 < explicit.max_error().max()
