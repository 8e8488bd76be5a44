"""TSMCController as a user meets it: construction, gains, inputs, state, reset, saturation.

Values are checked on robots whose dynamics are known by hand (one revolute joint with
M = 1; two prismatic joints x, y with M = diag(2, 1); no gravity torque, no friction), on the
paper's 3-DOF arm against Pinocchio's CRBA, and on the example-robot-data arms for finiteness.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import UNIT, WHEEL, robot
from tsmc import (
    InvalidGainError,
    InvalidInputError,
    TSMCController,
    TsmcError,
    UnknownLawError,
)

# The by-hand tests here run on both backends (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("each_backend")

UNIT_ROBOT = robot("unit")
XY_ROBOT = robot("xy")  # M = diag(2, 1); x has an effort limit of 3 N, y none
ARM = robot("mobayen2021_3dof")
PENDULUM = robot("mobayen2021_pendulum")
UNDER = dict(actuated=["arm_joint"], outputs=["pendulum_joint"])
ARMS = ["ur5", "ur10", "panda", "kinova", "talos_arm", "z1", "xarm7", "mobayen2021_3dof"]
SLIDING_LAWS = [law for law in tsmc.LAWS if law != "computed_torque"]


def mass_matrix(rob: tsmc.Robot, q: np.ndarray) -> np.ndarray:
    M = pin.crba(rob.model, rob.data(), q)
    return np.triu(M) + np.triu(M, 1).T


def arm_state(seed: int = 0, scale: float = 1.0):
    rng = np.random.default_rng(seed)
    q, qd = ARM.random_configuration(rng), ARM.random_configuration(rng)
    dq, dqd, ddqd = rng.uniform(-1, 1, (3, 3))
    return q, dq, q + scale * (qd - q), dqd, ddqd


def assert_states_equal(a: tsmc.ControllerState, b: tsmc.ControllerState) -> None:
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=field.name)
        else:
            assert x == y, field.name


# --- construction ---------------------------------------------------------------------------


def test_plain_pin_model_with_default_gains_runs_the_barrier_law():
    ctrl = TSMCController(pin.buildModelFromXML(UNIT))
    assert ctrl.law_name == "barrier"
    assert ctrl.gains == tsmc.BarrierGains()
    assert "law='barrier'" in repr(ctrl)
    # defaults: lam 8, k = 0.4 * 3 / (0.005 * 5) = 48, r = 1/3, D̂(0) = 0; M = 1.
    # q = 0.1, dq = 0: s = 0.8, v = -48 * 0.8^(1/3)
    tau = ctrl.compute(np.array([0.1]), np.zeros(1), np.zeros(1))
    assert tau[0] == pytest.approx(-48 * 0.8 ** (1 / 3), rel=1e-12)
    assert ctrl.state.s[0] == pytest.approx(0.8, rel=1e-12)


def test_robot_name_and_robot_object_give_the_same_controller():
    q, dq, qd, dqd, ddqd = arm_state()
    by_name = TSMCController("mobayen2021_3dof", "theorem2").compute(q, dq, qd, dqd, ddqd)
    by_robot = TSMCController(ARM, "theorem2").compute(q, dq, qd, dqd, ddqd)
    np.testing.assert_array_equal(by_name, by_robot)


def test_unknown_law_lists_every_law():
    with pytest.raises(UnknownLawError) as info:
        TSMCController(ARM, "tsmc")
    assert info.value.available == tsmc.LAWS
    assert str(info.value) == (
        "unknown law 'tsmc' (did you mean 'smc'?); available laws: " + ", ".join(tsmc.LAWS)
    )
    assert isinstance(info.value, LookupError) and isinstance(info.value, TsmcError)
    for bad in [None, 3, "Barrier"]:
        with pytest.raises(UnknownLawError, match="available laws: continuous, theorem1"):
            TSMCController(ARM, bad)


def test_unknown_gain_is_named_with_the_laws_gains():
    with pytest.raises(InvalidGainError) as info:
        TSMCController(ARM, "barrier", lamda=3.0)
    assert info.value.gain == "lamda"
    assert str(info.value) == (
        "gain 'lamda': law 'barrier' has no such gain; its gains: "
        "lam, mu, eta, m, n, b, psi, dhat0, eps, delta"
    )


@pytest.mark.parametrize(
    ("law", "gain", "listed"),
    [
        ("theorem1", "eps", "lam, psi, dhat0"),
        ("continuous", "psi", "lam, mu, eta, m, n, b"),
        ("smc", "kp", "lam, K"),
        ("computed_torque", "lam", "kp, kd"),
        ("super_twisting", "K", "lam, k1, k2"),
        ("boundary_layer", "k1", "lam, K, phi"),
    ],
)
def test_gain_of_another_law_is_refused(law, gain, listed):
    with pytest.raises(InvalidGainError) as info:
        TSMCController(ARM, law, **{gain: 0.5})
    assert info.value.gain == gain
    assert str(info.value).endswith(f"law {law!r} has no such gain; its gains: {listed}")


INVALID_GAINS = [
    ("continuous", dict(m=4), "m", "must be a positive odd integer, got 4"),
    ("continuous", dict(m=-5), "m", "must be a positive odd integer, got -5"),
    ("continuous", dict(n=2), "n", "must be a positive odd integer, got 2"),
    ("continuous", dict(b=1.5), "b", "must be a positive odd integer, got 1.5"),
    ("theorem2", dict(b=2), "b", "must be a positive odd integer, got 2"),
    ("continuous", dict(m=3, n=3), "m", "must be > n, got m = 3, n = 3"),
    ("barrier", dict(m=3, n=5), "m", "must be > n, got m = 3, n = 5"),
    ("continuous", dict(lam=0.0), "lam", "must be > 0, got 0.0"),
    ("smc", dict(lam=-1), "lam", "must be > 0, got -1"),
    ("barrier", dict(eps=0.0), "eps", "must be > 0, got 0.0"),
    ("barrier_tsmc", dict(eps=[0.1, -0.1, 0.1]), "eps", "must be > 0, got [0.1, -0.1, 0.1]"),
    ("theorem2", dict(mu=float("nan")), "mu", "must be finite, got nan"),
    ("theorem1", dict(psi=float("inf")), "psi", "must be finite, got inf"),
    ("theorem1", dict(psi=0), "psi", "must be > 0, got 0"),
    ("theorem1", dict(dhat0=-0.1), "dhat0", "must be >= 0, got -0.1"),
    ("continuous", dict(lam=[1.0, 2.0]), "lam", "has 2 values, expected 1 or 3"),
    ("continuous", dict(lam=[1.0, 2.0, 3.0, 4.0]), "lam", "has 4 values, expected 1 or 3"),
    ("continuous", dict(lam=[[1.0, 2.0, 3.0]]), "lam", "must be a scalar or a 1-D sequence"),
    ("continuous", dict(lam=True), "lam", "must be a number, got True"),
    ("smc", dict(K=np.array([True, True, True])), "K", "must be a number"),
    ("continuous", dict(eta=1j), "eta", "must be a number or a sequence of numbers, got 1j"),
    ("continuous", dict(eta=[1.0, "x", 2.0]), "eta", "must be a number or a sequence"),
    ("barrier", dict(delta=0.0), "delta", "must be a number in (0, 1), got 0.0"),
    ("barrier", dict(delta=1.0), "delta", "must be a number in (0, 1), got 1.0"),
    ("barrier", dict(delta=[0.1, 0.1, 0.1]), "delta", "must be a number in (0, 1)"),
    ("computed_torque", dict(kp=0), "kp", "must be > 0, got 0"),
    ("computed_torque", dict(kd=-1.0), "kd", "must be > 0, got -1.0"),
    ("smc", dict(K=0.0), "K", "must be > 0"),
    ("boundary_layer", dict(phi=0.0), "phi", "must be > 0"),
    ("super_twisting", dict(k1=0.0), "k1", "must be > 0"),
    ("super_twisting", dict(k2=-1.0), "k2", "must be > 0"),
]


@pytest.mark.parametrize(("law", "gains", "gain", "message"), INVALID_GAINS)
def test_invalid_gain_is_refused_with_its_name_and_range(law, gains, gain, message):
    with pytest.raises(InvalidGainError) as info:
        TSMCController(ARM, law, **gains)
    assert info.value.gain == gain
    assert str(info.value).startswith(f"gain {gain!r}: {message}")
    assert isinstance(info.value, ValueError) and isinstance(info.value, TsmcError)


def test_per_joint_exponents_of_different_lengths_are_an_invalid_gain():
    with pytest.raises(InvalidGainError):
        TSMCController(ARM, "continuous", m=[5, 7], n=[3, 3, 3])


def test_string_gain_is_refused():
    with pytest.raises(InvalidGainError, match="must be a number"):
        TSMCController(ARM, "smc", lam="8")


def test_numpy_bool_gain_is_refused_like_a_python_bool():
    with pytest.raises(InvalidGainError, match="must be a number"):
        TSMCController(ARM, "smc", lam=np.True_)


def test_scalar_gain_equals_the_same_value_repeated_per_joint():
    q, dq, qd, dqd, ddqd = arm_state()
    for law in ["barrier", "super_twisting", "boundary_layer"]:
        a = TSMCController(ARM, law, lam=5.0)
        b = TSMCController(ARM, law, lam=[5.0, 5.0, 5.0])
        for _ in range(3):
            np.testing.assert_array_equal(
                a.compute(q, dq, qd, dqd, ddqd), b.compute(q, dq, qd, dqd, ddqd)
            )


def test_per_joint_lam_changes_only_that_joints_term():
    """theorem1 with D̂(0) = 0 on its first sample: v = ddqd - lam de, nothing else."""
    q, dq = np.array([0.3, -0.2]), np.array([0.5, -0.7])
    qd, dqd, ddqd = np.zeros(2), np.array([0.1, 0.2]), np.array([1.0, -1.0])
    same = TSMCController(XY_ROBOT, "theorem1", lam=2.0).compute(q, dq, qd, dqd, ddqd)
    ctrl = TSMCController(XY_ROBOT, "theorem1", lam=[2.0, 5.0])
    tau = ctrl.compute(q, dq, qd, dqd, ddqd)
    # de_y = -0.9: v_y = -1 + 5 * 0.9 = 3.5 instead of -1 + 2 * 0.9 = 0.8; M = diag(2, 1)
    np.testing.assert_allclose(same, [2 * (1.0 - 2 * 0.4), -1.0 + 2 * 0.9], rtol=1e-12)
    np.testing.assert_allclose(tau, [2 * (1.0 - 2 * 0.4), -1.0 + 5 * 0.9], rtol=1e-12)
    np.testing.assert_allclose(ctrl.state.s, [0.4 + 2 * 0.3, -0.9 + 5 * -0.2], rtol=1e-12)
    # on the coupled 3-DOF arm the difference is M(q) times the change in v
    q, dq, qd, dqd, ddqd = arm_state(1)
    a = TSMCController(ARM, "theorem1", lam=8.0).compute(q, dq, qd, dqd, ddqd)
    b = TSMCController(ARM, "theorem1", lam=[8.0, 3.0, 8.0]).compute(q, dq, qd, dqd, ddqd)
    dv = np.array([0.0, -(3.0 - 8.0) * (dq[1] - dqd[1]), 0.0])
    np.testing.assert_allclose(b - a, mass_matrix(ARM, q) @ dv, rtol=1e-10, atol=1e-10)


BAD_PERIODS = [0.0, -1e-3, float("nan"), float("inf"), True, [1e-3], "soon"]


@pytest.mark.parametrize("dt", [*BAD_PERIODS, None])
def test_invalid_period_at_construction_is_an_invalid_input(dt):
    with pytest.raises(InvalidInputError) as info:
        TSMCController(ARM, dt=dt)
    assert info.value.argument == "dt" and str(info.value).startswith("dt: expected")


@pytest.mark.parametrize("dt", BAD_PERIODS)
def test_invalid_period_of_a_step_is_an_invalid_input_and_changes_nothing(dt):
    ctrl = TSMCController(ARM)
    q = np.zeros(3)
    with pytest.raises(InvalidInputError) as info:
        ctrl.compute(q, q, q, dt=dt)
    assert info.value.argument == "dt"
    assert ctrl.state.steps == 0 and ctrl.state.t == 0.0


def test_step_without_a_period_uses_the_controllers_dt():
    ctrl = TSMCController(ARM, dt=0.004)
    q = np.zeros(3)
    ctrl.compute(q, q, q)
    ctrl.compute(q, q, q, dt=None)
    assert ctrl.state.t == pytest.approx(0.008, rel=1e-15)
    ctrl.compute(q, q, q, dt=0.001)
    assert ctrl.state.t == pytest.approx(0.009, rel=1e-15) and ctrl.state.steps == 3


@pytest.mark.parametrize("dt", [np.float64(0.002), np.float32(0.002), 0.002])
def test_a_period_of_any_real_float_type_is_used_as_given(dt):
    ctrl = TSMCController(ARM)
    q = np.zeros(3)
    ctrl.compute(q, q, q, dt=dt)
    ctrl.compute(q, q, q, dt=dt)
    assert ctrl.state.t == pytest.approx(0.004, rel=1e-6)


def test_a_numpy_float_period_is_converted_to_a_float_as_it_was():
    """np.float64 takes a fast path (issue 11: it cost 0.3x one RNEA); the state is the same."""
    a, b = TSMCController(ARM), TSMCController(ARM)
    q, dq, qd, dqd, ddqd = arm_state(2)
    for dt in (np.float64(0.002), np.float64(1e-3)):
        np.testing.assert_array_equal(
            a.compute(q, dq, qd, dqd, ddqd, dt), b.compute(q, dq, qd, dqd, ddqd, float(dt))
        )
    assert type(a.state.t) is float and a.state.t == b.state.t
    for bad in (np.float64(0.0), np.float64(-1e-3), np.float64("nan"), np.float64("inf")):
        with pytest.raises(InvalidInputError, match="dt: expected a finite period > 0"):
            a.compute(q, dq, qd, dqd, ddqd, bad)


def test_string_period_is_an_invalid_input():
    with pytest.raises(InvalidInputError):
        TSMCController(ARM, dt="0.01")


# --- inputs of a step -------------------------------------------------------------------------

ARGS = ["q", "dq", "qd", "dqd", "ddqd"]


def nan_at_1(n):
    x = np.zeros(n)
    x[1] = np.nan
    return x


def inf_at_1(n):
    x = np.zeros(n)
    x[1] = -np.inf
    return x


BAD_INPUTS = [
    ("short", lambda n: np.zeros(n - 1), "expected shape (3,), got (2,)"),
    ("long", lambda n: np.zeros(n + 1), "expected shape (3,), got (4,)"),
    ("column", lambda n: np.zeros((n, 1)), "expected shape (3,), got (3, 1)"),
    ("scalar", lambda n: 0.0, "expected shape (3,), got ()"),
    ("nan", nan_at_1, "contains NaN or inf at index 1 (nan)"),
    ("nan_list", lambda n: [0.0, float("nan"), 0.0], "contains NaN or inf at index 1"),
    ("inf", inf_at_1, "contains NaN or inf at index 1 (-inf)"),
    ("string", lambda n: "abc", "expected a vector of 3 numbers, got 'abc'"),
    ("bytes", lambda n: b"abc", "expected a vector of 3 numbers"),
    ("strings", lambda n: ["a", "b", "c"], "expected real numbers, got an array of dtype <U1"),
    ("complex", lambda n: np.array([1j, 0, 0]), "expected real numbers, got an array of dtype"),
    ("bool", lambda n: np.ones(n, dtype=bool), "expected real numbers"),
    ("object", lambda n: np.array([1.0, None, 2.0], dtype=object), "expected real numbers"),
    ("ragged", lambda n: [[1.0, 2.0], [3.0]], "expected a vector of 3 numbers"),
]


@pytest.mark.parametrize(("kind", "make", "message"), BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS])
@pytest.mark.parametrize("argument", ARGS)
def test_bad_step_input_is_an_invalid_input_naming_the_argument(argument, kind, make, message):
    ctrl = TSMCController(ARM, "barrier")
    args = dict(zip(ARGS, arm_state(), strict=True))
    args[argument] = make(3)
    with pytest.raises(InvalidInputError) as info:
        ctrl.compute(**args)
    assert info.value.argument == argument
    assert str(info.value).startswith(f"{argument}: ")
    assert message in str(info.value)
    assert ctrl.state.steps == 0 and ctrl.state.t == 0.0


@pytest.mark.parametrize("argument", ["q", "qd"])
def test_missing_state_is_an_invalid_input(argument):
    args = dict(zip(ARGS, arm_state(), strict=True))
    args[argument] = None
    with pytest.raises(InvalidInputError, match=f"^{argument}: expected a vector of 3 numbers"):
        TSMCController(ARM).compute(**args)


def test_missing_velocity_without_an_estimator_of_it_says_which_would_provide_it():
    args = dict(zip(ARGS, arm_state(), strict=True))
    args["dq"] = None
    with pytest.raises(InvalidInputError, match=r"^dq: .*got None.*estimator='eso'"):
        TSMCController(ARM).compute(**args)


def test_configuration_of_velocity_size_is_refused_when_nq_differs_from_nv():
    kinova = robot("kinova")
    ctrl = TSMCController(kinova)
    with pytest.raises(InvalidInputError, match=r"^q: expected shape \(9,\), got \(6,\)"):
        ctrl.compute(np.zeros(6), np.zeros(6), kinova.neutral())
    with pytest.raises(InvalidInputError, match=r"^dq: expected shape \(6,\), got \(9,\)"):
        ctrl.compute(kinova.neutral(), np.zeros(9), kinova.neutral())


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_overflowing_input_names_the_argument_that_overflows():
    z = np.zeros(3)
    with pytest.raises(InvalidInputError) as info:
        TSMCController(ARM).compute(z, z, z, dqd=np.array([1e308, 1e308, 0.0]))
    assert info.value.argument == "dqd"


def test_list_tuple_int_and_float32_inputs_equal_the_float64_result():
    ints = ([0, 1, 0], (1, 0, -1), [0, 0, 1], [0, 0, 0], [1, 1, 1])
    floats = [np.array(x, dtype=float) for x in ints]
    expected = TSMCController(ARM, "theorem2").compute(*floats)
    for args in [
        ints,
        [np.array(x, dtype=np.int64) for x in ints],
        [np.array(x, dtype=np.float32) for x in ints],
    ]:
        np.testing.assert_array_equal(TSMCController(ARM, "theorem2").compute(*args), expected)


def test_missing_reference_velocity_and_acceleration_are_zero():
    q, dq, qd, _, _ = arm_state()
    z = np.zeros(3)
    np.testing.assert_array_equal(
        TSMCController(ARM).compute(q, dq, qd), TSMCController(ARM).compute(q, dq, qd, z, z)
    )


def mutation_setup(setup: str):
    if setup == "underactuated":
        rng = np.random.default_rng(2)
        states = [tuple(rng.uniform(-1, 1, (5, 2))) for _ in range(4)]
        return lambda: TSMCController(PENDULUM, "super_twisting", saturate=True, **UNDER), states
    states = [arm_state(seed, scale) for seed, scale in [(0, 1.0), (1, 0.01), (2, 3.0)]] * 2
    return lambda: TSMCController(ARM, "barrier", saturate=setup == "saturated"), states


@pytest.mark.parametrize("setup", ["full", "saturated", "underactuated"])
def test_inputs_are_never_mutated_and_outputs_never_aliased(setup):
    make, states = mutation_setup(setup)
    ctrl = make()
    outputs, copies = [], []
    for state in states:
        before = [x.copy() for x in state]
        out = ctrl.compute(*state)
        for x, y in zip(state, before, strict=True):
            np.testing.assert_array_equal(x, y)
        for previous in outputs:
            assert not np.shares_memory(out, previous)
        outputs.append(out)
        copies.append(out.copy())
    for out, copy in zip(outputs, copies, strict=True):
        np.testing.assert_array_equal(out, copy)  # later calls did not change earlier results


@pytest.mark.parametrize("setup", ["full", "saturated", "underactuated"])
def test_writing_into_a_result_does_not_affect_later_steps(setup):
    make, states = mutation_setup(setup)
    scribbled, clean = make(), make()
    for state in states:
        out = scribbled.compute(*state)
        np.testing.assert_array_equal(out, clean.compute(*state))
        out[:] = 1e9


def test_state_is_a_snapshot_that_the_caller_cannot_corrupt():
    ctrl = TSMCController(ARM, "barrier")
    ctrl.compute(*arm_state())
    snapshot = ctrl.state
    kept = dataclasses.replace(
        snapshot,
        **{
            f.name: getattr(snapshot, f.name).copy()
            for f in dataclasses.fields(snapshot)
            if isinstance(getattr(snapshot, f.name), np.ndarray)
        },
    )
    for name in ["s", "e", "v", "dhat", "switched", "switch_time", "guard_events", "saturated"]:
        value = getattr(snapshot, name)
        value[...] = True if value.dtype == bool else 7
    assert_states_equal(ctrl.state, kept)
    with pytest.raises(dataclasses.FrozenInstanceError):
        snapshot.t = 1.0  # type: ignore[misc]


def test_error_on_a_continuous_joint_is_the_wrapped_angle_difference():
    wheel = tsmc.load_robot(WHEEL)
    assert (wheel.nq, wheel.nv) == (2, 1)
    ctrl = TSMCController(wheel, "computed_torque", kp=1.0, kd=1.0)

    def angle(theta):
        return np.array([math.cos(theta), math.sin(theta)])

    tau = ctrl.compute(angle(3.0), np.zeros(1), angle(-3.0))
    e = 6.0 - 2 * math.pi  # 3 - (-3) wrapped into (-pi, pi]: -0.283
    assert ctrl.state.e[0] == pytest.approx(e, abs=1e-12)
    assert tau[0] == pytest.approx(-e, abs=1e-12)  # v = -kp e, M = 1


# --- reset ------------------------------------------------------------------------------------


def reset_sequence():
    """Big errors, nearly none (the barrier switches), big again (guard events), saturation.

    The last sample has a velocity error of 60 rad/s: its torque exceeds the 2000 N m limit.
    """
    seq = [arm_state(0, 1.0), arm_state(1, 0.5)]
    q, dq, *_ = arm_state(2)
    seq.append((q, dq, q + 1e-4, dq + 1e-4, np.zeros(3)))
    seq += [arm_state(3, 2.0), arm_state(4, 0.01)]
    q, _, qd, _, ddqd = arm_state(5, 1.0)
    seq.append((q, np.full(3, 30.0), qd, np.full(3, -30.0), ddqd))
    return seq, [1e-3, 2e-3, 1e-3, 5e-3, 1e-3, 1e-2]


def reset_controller(law: str) -> TSMCController:
    adaptive = law in {"theorem1", "theorem2", "theorem2_printed", "barrier", "barrier_tsmc"}
    gains = dict(psi=5.0, dhat0=0.5) if adaptive else {}
    return TSMCController(ARM, law, saturate=True, **gains)


@pytest.mark.parametrize("law", tsmc.LAWS)
def test_reset_returns_to_the_exact_fresh_state(law):
    seq, dts = reset_sequence()
    used = reset_controller(law)
    for state, dt in zip(seq, dts, strict=True):
        used.compute(*state, dt=dt)
    st = used.state
    assert st.steps == 6 and st.t == pytest.approx(sum(dts), rel=1e-12)
    if law.startswith("barrier"):
        assert st.switched.any() and st.guard_events.sum() > 0
    elif st.dhat is not None:
        assert np.all(st.dhat > 0.5)
    if law == "super_twisting":
        assert np.all(st.z != 0)
    assert st.saturated.any()
    used.reset()
    fresh = reset_controller(law)
    assert_states_equal(used.state, fresh.state)
    for state, dt in zip(seq, dts, strict=True):
        np.testing.assert_array_equal(used.compute(*state, dt=dt), fresh.compute(*state, dt=dt))
        assert_states_equal(used.state, fresh.state)


# --- saturation -------------------------------------------------------------------------------


def test_saturation_clips_at_the_effort_limit_and_reports_it():
    limited = TSMCController(XY_ROBOT, "smc", K=30.0, saturate=True)
    free = TSMCController(XY_ROBOT, "smc", K=30.0)
    z = np.zeros(2)
    q, dq = np.array([0.5, -0.5]), np.zeros(2)
    raw = free.compute(q, dq, z)
    # v = -K sgn(s) = (-30, 30); tau = (2 * -30, 30): x clipped to -3, y has no limit
    np.testing.assert_allclose(raw, [-60.0, 30.0], rtol=1e-12)
    np.testing.assert_array_equal(free.state.saturated, [False, False])
    out = limited.compute(q, dq, z)
    np.testing.assert_allclose(out, [-3.0, 30.0], rtol=1e-12)
    np.testing.assert_array_equal(limited.state.saturated, [True, False])
    np.testing.assert_allclose(limited.state.v, free.state.v, rtol=1e-12)  # v is unclipped
    small = TSMCController(XY_ROBOT, "smc", K=1.0, saturate=True)
    np.testing.assert_allclose(small.compute(q, dq, z), [-2.0, 1.0], rtol=1e-12)
    np.testing.assert_array_equal(small.state.saturated, [False, False])
    just = TSMCController(XY_ROBOT, "smc", K=1.6, saturate=True)  # tau_x = -3.2, just over
    np.testing.assert_allclose(just.compute(q, dq, z), [-3.0, 1.6], rtol=1e-12)
    np.testing.assert_array_equal(just.state.saturated, [True, False])
    limited.compute(q, dq, q)  # zero error: tau = 0
    np.testing.assert_array_equal(limited.state.saturated, [False, False])


def test_saturation_of_the_underactuated_input():
    ctrl = TSMCController(PENDULUM, "smc", K=500.0, saturate=True, **UNDER)
    free = TSMCController(PENDULUM, "smc", K=500.0, **UNDER)
    q, dq, qd = np.array([0.0, 0.5]), np.array([0.0, 1.0]), np.zeros(2)
    raw = free.compute(q, dq, qd)
    limit = PENDULUM.effort_limit[0]
    assert abs(raw[0]) > limit
    np.testing.assert_allclose(ctrl.compute(q, dq, qd), [np.sign(raw[0]) * limit], rtol=1e-15)
    np.testing.assert_array_equal(ctrl.state.saturated, [True])


def test_saturation_is_np_clip_to_the_bit_and_reads_the_limit_at_every_step():
    """The clip is min(|u|, limit) with u's sign (faster than np.clip): the same bits."""
    rng = np.random.default_rng(3)
    limited = TSMCController(ARM, "smc", K=30.0, saturate=True)
    free = TSMCController(ARM, "smc", K=30.0)
    limit = limited.effort_limit
    for _ in range(200):
        q, dq, qd = (rng.normal(0, rng.choice([1e-3, 1.0, 10.0]), 3) for _ in range(3))
        raw = free.compute(q, dq, qd)
        out = limited.compute(q, dq, qd)
        expected = np.clip(raw, -limit, limit)
        np.testing.assert_array_equal(out.view(np.int64), expected.view(np.int64))
        np.testing.assert_array_equal(limited.state.saturated, np.abs(raw) > limit)
    z = np.zeros(3)
    limited.effort_limit = np.full(3, 1e-3)  # a new limit applies from the next step on
    out = limited.compute(np.full(3, 0.5), z, z)
    np.testing.assert_array_equal(np.abs(out), np.full(3, 1e-3))


# --- printed_lambda -------------------------------------------------------------------------


@pytest.mark.parametrize("law", SLIDING_LAWS)
def test_printed_lambda_differs_by_m_lambda_dqd(law):
    """-lam dq instead of -lam (dq - dqd): v changes by -lam dqd, tau by -M lam dqd."""
    lam = np.array([2.0, 3.0, 4.0])
    q, dq, qd, dqd, ddqd = arm_state(7)
    erratum = TSMCController(ARM, law, lam=lam)
    printed = TSMCController(ARM, law, lam=lam, printed_lambda=True)
    a = erratum.compute(q, dq, qd, dqd, ddqd)
    b = printed.compute(q, dq, qd, dqd, ddqd)
    np.testing.assert_allclose(erratum.state.v - printed.state.v, lam * dqd, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a - b, mass_matrix(ARM, q) @ (lam * dqd), rtol=1e-9, atol=1e-8)
    np.testing.assert_array_equal(erratum.state.s, printed.state.s)
    c = TSMCController(ARM, law, lam=lam, printed_lambda=True).compute(q, dq, qd, np.zeros(3), ddqd)
    d = TSMCController(ARM, law, lam=lam).compute(q, dq, qd, np.zeros(3), ddqd)
    np.testing.assert_array_equal(c, d)  # with dqd = 0 both readings agree


# --- every law on every arm -------------------------------------------------------------------


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_every_law_gives_finite_torques_on_every_arm(law, name):
    rob = robot(name)
    ctrl = TSMCController(rob, law)
    rng = np.random.default_rng([tsmc.LAWS.index(law), ARMS.index(name)])
    for _ in range(3):
        q, qd = rob.random_configuration(rng), rob.random_configuration(rng)
        dq, dqd, ddqd = rng.uniform(-1, 1, (3, rob.nv))
        tau = ctrl.compute(q, dq, qd, dqd, ddqd)
        assert tau.shape == (rob.nv,) and tau.dtype == np.float64
        assert np.all(np.isfinite(tau))
        st = ctrl.state
        np.testing.assert_allclose(st.e, pin.difference(rob.model, qd, q), atol=1e-12)
        assert np.all(np.isfinite(st.s)) and np.all(np.isfinite(st.v))
        if st.dhat is not None:
            assert np.all(np.isfinite(st.dhat)) and np.all(st.dhat >= 0)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize("argument", ["q", "dq", "qd", "dqd", "ddqd"])
def test_one_overflowing_entry_names_its_argument_not_the_gains(argument):
    """A single 1e308 entry is blamed on its argument, on either backend (each_backend).

    Its |x| sums to a finite 1e308, yet the torque overflows; the blame test must allow for
    the sum of every argument's contribution (``* len(arrays)``), or it raises a misleading
    NumericalError ("gains or model too large?"). The other test uses two such entries.
    """
    inputs = dict.fromkeys(ARGS, np.zeros(3))
    inputs[argument] = np.array([0.0, 1e308, 0.0])
    ctrl = TSMCController(ARM, "barrier")
    with pytest.raises(InvalidInputError) as info:
        ctrl.compute(**inputs)
    assert info.value.argument == argument
    assert str(info.value).startswith(f"{argument}: values are finite but too large")
    assert ctrl.state.steps == 0


@pytest.mark.parametrize(
    ("option", "given", "taken"),
    [
        ("estimator", "TDE", "tde"),
        ("estimator", "none", None),
        ("discretization", "Implicit", "implicit"),
        ("coulomb_from", "Reference", "reference"),
        ("backend", "Python", "python"),
    ],
)
def test_option_values_are_taken_whatever_their_case(option, given, taken):
    """Issue 22: ``estimator="TDE"`` was refused, though it can only mean one thing."""
    controller = TSMCController(robot("unit"), "theorem2", **{option: given})
    assert getattr(controller, option) == taken


@pytest.mark.parametrize(
    ("option", "given", "hint"),
    [
        ("estimator", "tdee", "(did you mean 'tde'?)"),
        ("discretization", "implict", "(did you mean 'implicit'?)"),
        ("backend", "numbaa", "(did you mean 'numba'?)"),
    ],
)
def test_an_option_value_that_is_none_of_the_choices_names_the_nearest(option, given, hint):
    with pytest.raises(InvalidInputError, match=rf"^{option}: expected one of \[") as caught:
        TSMCController(robot("unit"), "theorem2", **{option: given})
    assert str(caught.value).endswith(f"got {given!r} {hint}")


def test_an_option_value_that_is_an_array_is_refused_naming_the_option():
    """Review of issue 22: ``value in choices`` asked numpy for an array's truth (ValueError)."""
    expected = r"^estimator: expected one of \[None, 'tde', 'eso'\]"
    with pytest.raises(InvalidInputError, match=expected):
        TSMCController(robot("unit"), "theorem2", estimator=np.array(["tde"]))
