"""From v to torques: tau = M v + n_k (fully actuated), u = H^-1 (v - g) (underactuated).

* Fully actuated: against a robot whose M and n are known by hand, against pin.rnea at zero
  tracking error (where every law must reduce to the feedforward exactly), and against the
  sum M v + C dq + g + friction of separate Pinocchio algorithms for every choice of ``known``.
* Underactuated (the shipped rotary pendulum, arm actuated, pendulum controlled): the
  commanded pendulum acceleration is realised exactly by the forward dynamics (pin.aba), and
  near the singularity (pendulum horizontal, H = 0) the damped inverse stays finite and bounded.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import robot
from tsmc import ActuationError, InvalidInputError, TSMCController, UnknownJointError

# Prismatic x (carriage, 1.5 kg), then prismatic z (slider, 0.5 kg): M = diag(2, 0.5), no
# Coriolis, gravity (-9.81 along z) needs +0.5 * 9.81 N on the z joint only.
XZ_ROBOT = robot("xz")
ALL_KNOWN = [
    set(c) for r in range(4) for c in itertools.combinations(["coriolis", "gravity", "friction"], r)
]

ARM = robot("mobayen2021_3dof")
PANDA = robot("panda")
PENDULUM = robot("mobayen2021_pendulum")
UNDER = dict(actuated=["arm_joint"], outputs=["pendulum_joint"])


def friction(robot: tsmc.Robot, dq: np.ndarray) -> np.ndarray:
    return robot.damping * dq + robot.friction * np.sign(dq)


def mass_matrix(robot: tsmc.Robot, q: np.ndarray) -> np.ndarray:
    M = pin.crba(robot.model, robot.data(), q)
    return np.triu(M) + np.triu(M, 1).T


@pytest.mark.parametrize("known", ALL_KNOWN, ids=lambda k: "+".join(sorted(k)) or "none")
def test_known_terms_on_a_hand_computable_robot(known):
    ctrl = TSMCController(XZ_ROBOT, "computed_torque", known=known, kp=4.0, kd=3.0)
    q, dq = np.array([0.3, -0.2]), np.array([-0.5, 0.7])
    qd, dqd, ddqd = np.array([0.1, 0.1]), np.array([0.5, 0.2]), np.array([1.0, -2.0])
    tau = ctrl.compute(q, dq, qd, dqd, ddqd)
    # v = ddqd - kd (dq - dqd) - kp (q - qd) = (1 + 3 - 0.8, -2 - 1.5 + 1.2) = (3.2, -2.3)
    v = np.array([3.2, -2.3])
    expected = np.array([2.0, 0.5]) * v
    if "gravity" in known:
        expected += [0.0, 0.5 * 9.81]
    if "friction" in known:
        expected += [0.4 * -0.5 - 0.25, 0.1 * 0.7 + 0.05]
    np.testing.assert_allclose(ctrl.state.v, v, rtol=1e-12)
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("known", ALL_KNOWN, ids=lambda k: "+".join(sorted(k)) or "none")
def test_torque_is_m_v_plus_the_known_terms_on_the_reference_arm(known):
    model, data = ARM.model, ARM.data()
    rng = np.random.default_rng(11)
    ctrl = TSMCController(ARM, "smc", known=known)
    for _ in range(3):
        q, qd = ARM.random_configuration(rng), ARM.random_configuration(rng)
        dq, dqd, ddqd = rng.uniform(-1, 1, (3, 3))
        tau = ctrl.compute(q, dq, qd, dqd, ddqd)
        g = pin.computeGeneralizedGravity(model, data, q)
        coriolis = pin.nonLinearEffects(model, data, q, dq) - g
        expected = mass_matrix(ARM, q) @ ctrl.state.v
        expected += ("coriolis" in known) * coriolis + ("gravity" in known) * g
        expected += ("friction" in known) * friction(ARM, dq)
        np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-9)


def test_unknown_gravity_leaves_the_robots_own_model_untouched():
    before = ARM.model.gravity.linear.copy()
    TSMCController(ARM, known={"coriolis", "friction"})
    np.testing.assert_array_equal(ARM.model.gravity.linear, before)
    np.testing.assert_array_equal(before, [0.0, 0.0, -9.81])


@pytest.mark.parametrize("robot", [ARM, PANDA], ids=["mobayen2021_3dof", "panda"])
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_zero_tracking_error_gives_the_inverse_dynamics_of_the_reference(law, robot):
    model = robot.model
    no_gravity = model.copy()
    no_gravity.gravity = pin.Motion.Zero()
    rng = np.random.default_rng(5)
    for _ in range(2):
        q = robot.random_configuration(rng)
        dq = rng.uniform(-1, 1, robot.nv)
        ddqd = rng.uniform(-2, 2, robot.nv)
        fric = friction(robot, dq)
        full = TSMCController(robot, law).compute(q, dq, q, dq, ddqd)
        expected = pin.rnea(model, model.createData(), q, dq, ddqd) + fric
        np.testing.assert_allclose(full, expected, rtol=1e-12, atol=1e-9)
        paper = TSMCController(robot, law, known={"coriolis", "friction"}).compute(
            q, dq, q, dq, ddqd
        )
        expected = pin.rnea(no_gravity, no_gravity.createData(), q, dq, ddqd) + fric
        np.testing.assert_allclose(paper, expected, rtol=1e-12, atol=1e-9)
        inertia_only = TSMCController(robot, law, known=set()).compute(q, dq, q, dq, ddqd)
        np.testing.assert_allclose(
            inertia_only, mass_matrix(robot, q) @ ddqd, rtol=1e-12, atol=1e-9
        )


@pytest.mark.parametrize(
    ("known", "fragment"),
    [
        ({"inertia"}, "unknown term(s) ['inertia']"),
        ({"gravity", "mass", "coriolis"}, "unknown term(s) ['mass']"),
        (3, "expected a set drawn from"),
        ("Gravity", "unknown term(s) ['Gravity']"),
    ],
)
def test_invalid_known_term_is_an_invalid_input(known, fragment):
    with pytest.raises(InvalidInputError) as info:
        TSMCController(ARM, known=known)
    assert info.value.argument == "known"
    assert fragment in str(info.value)
    assert "coriolis" in str(info.value) and "friction" in str(info.value)


def test_known_as_a_single_string_means_that_one_term():
    q, dq = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.1, 0.2])
    a = TSMCController(ARM, known="gravity").compute(q, dq, q, dq)
    b = TSMCController(ARM, known={"gravity"}).compute(q, dq, q, dq)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(
        a, pin.computeGeneralizedGravity(ARM.model, ARM.data(), q), rtol=1e-12
    )


# --- underactuated: the rotary pendulum -------------------------------------------------------


def pendulum_states(rng: np.random.Generator, count: int):
    for _ in range(count):
        q = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(-1.2, 1.2)])
        qd = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(-0.5, 0.5)])
        dq, dqd, ddqd = rng.uniform(-2, 2, (3, 2))
        yield q, dq, qd, dqd, ddqd


@pytest.mark.parametrize("law", tsmc.LAWS)
def test_pendulum_acceleration_commanded_is_realised_by_forward_dynamics(law):
    """With Coriolis and gravity known, on a plant without friction, aba's alpha'' is v."""
    model, data = PENDULUM.model, PENDULUM.data()
    ctrl = TSMCController(PENDULUM, law, known={"coriolis", "gravity"}, **UNDER)
    for q, dq, qd, dqd, ddqd in pendulum_states(np.random.default_rng(21), 4):
        u = ctrl.compute(q, dq, qd, dqd, ddqd)
        assert u.shape == (1,)
        tau = ctrl.generalized_force(u)
        np.testing.assert_array_equal(tau, [u[0], 0.0])
        ddq = pin.aba(model, data, q, dq, tau)
        np.testing.assert_allclose(ddq[1], ctrl.state.v[0], rtol=1e-10, atol=1e-9)
        assert not ctrl.state.singular
        assert ctrl.state.e.shape == ctrl.state.s.shape == ctrl.state.v.shape == (1,)
        assert ctrl.state.e[0] == pytest.approx(q[1] - qd[1], rel=1e-12)
    assert ctrl.state.singular_events == 0


@pytest.mark.parametrize("law", ["barrier", "theorem2", "super_twisting"])
def test_pendulum_with_known_friction_is_realised_on_a_plant_with_that_friction(law):
    model, data = PENDULUM.model, PENDULUM.data()
    ctrl = TSMCController(PENDULUM, law, **UNDER)  # known: all, friction included
    for q, dq, qd, dqd, ddqd in pendulum_states(np.random.default_rng(22), 4):
        u = ctrl.compute(q, dq, qd, dqd, ddqd)
        plant_tau = ctrl.generalized_force(u) - friction(PENDULUM, dq)
        ddq = pin.aba(model, data, q, dq, plant_tau)
        np.testing.assert_allclose(ddq[1], ctrl.state.v[0], rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("known", ALL_KNOWN, ids=lambda k: "+".join(sorted(k)) or "none")
def test_pendulum_input_is_h_inverse_of_v_minus_g_for_every_choice_of_known(known):
    """The input is (v + (M^-1 n_k)[pendulum]) / (M^-1)[pendulum, arm], n_k the known part."""
    model, data = PENDULUM.model, PENDULUM.data()
    ctrl = TSMCController(PENDULUM, "theorem2", known=known, **UNDER)
    for q, dq, qd, dqd, ddqd in pendulum_states(np.random.default_rng(23), 3):
        u = ctrl.compute(q, dq, qd, dqd, ddqd)
        g = pin.computeGeneralizedGravity(model, data, q)
        n_k = ("coriolis" in known) * (pin.nonLinearEffects(model, data, q, dq) - g)
        n_k = n_k + ("gravity" in known) * g + ("friction" in known) * friction(PENDULUM, dq)
        Minv = np.linalg.inv(mass_matrix(PENDULUM, q))
        expected = (ctrl.state.v[0] + (Minv @ n_k)[1]) / Minv[1, 0]
        assert u[0] == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_pendulum_input_ignores_the_reference_of_the_unactuated_arm():
    ctrl = TSMCController(PENDULUM, "theorem2", **UNDER)
    other = TSMCController(PENDULUM, "theorem2", **UNDER)
    q, dq = np.array([0.4, 0.3]), np.array([0.5, -0.2])
    a = ctrl.compute(q, dq, np.array([0.0, 0.1]), np.array([0.0, 0.2]), np.array([0.0, 1.0]))
    b = other.compute(q, dq, np.array([2.0, 0.1]), np.array([-3.0, 0.2]), np.array([9.0, 1.0]))
    np.testing.assert_array_equal(a, b)


def h_of(alpha: float) -> float:
    """H = C M^-1 S^T = (M^-1)[pendulum, arm] at pendulum angle alpha (arm angle irrelevant)."""
    M = mass_matrix(PENDULUM, np.array([0.0, alpha]))
    return float(np.linalg.inv(M)[1, 0])


def alpha_where_h_is(target: float) -> float:
    """The alpha in (0, pi/2) where |H| = target, by bisection (|H| falls to 0 at pi/2)."""
    lo, hi = 0.0, math.pi / 2
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if abs(h_of(mid)) > target else (lo, mid)
    return 0.5 * (lo + hi)


def pendulum_rhs(q, dq, v: float) -> float:
    """The v - g of the pendulum, g = -(M^-1 n)[pendulum], n = Coriolis + gravity + friction."""
    model, data = PENDULUM.model, PENDULUM.data()
    n = pin.rnea(model, data, q, dq, np.zeros(2)) + friction(PENDULUM, dq)
    return v + float((np.linalg.inv(mass_matrix(PENDULUM, q)) @ n)[1])


H0 = abs(h_of(0.0))
TOL = 0.01 * H0  # the default threshold: 1 % of |H| at the neutral configuration


def test_default_singular_threshold_is_one_percent_of_h_at_neutral():
    dq, qd = np.array([0.3, 0.2]), np.zeros(2)
    ctrl = TSMCController(PENDULUM, "smc", **UNDER)
    ctrl.compute(np.array([0.0, alpha_where_h_is(1.01 * TOL)]), dq, qd)
    assert not ctrl.state.singular
    ctrl.compute(np.array([0.0, alpha_where_h_is(0.99 * TOL)]), dq, qd)
    assert ctrl.state.singular and ctrl.state.singular_events == 1
    custom = TSMCController(PENDULUM, "smc", singular_tol=0.5 * H0, **UNDER)
    custom.compute(np.array([0.0, alpha_where_h_is(0.4 * H0)]), dq, qd)
    assert custom.state.singular


@pytest.mark.parametrize("alpha", [math.pi / 2, -math.pi / 2])
def test_horizontal_pendulum_is_singular_finite_and_counted(alpha):
    ctrl = TSMCController(PENDULUM, "barrier", **UNDER)
    for k in range(3):
        u = ctrl.compute(np.array([0.2, alpha]), np.array([0.5, -0.3]), np.zeros(2))
        assert np.isfinite(u).all() and abs(u[0]) < 1e-6  # H ~ 1e-17: the damped inverse ~ 0
        assert ctrl.state.singular and ctrl.state.singular_events == k + 1
    ctrl.compute(np.array([0.2, 0.3]), np.array([0.5, -0.3]), np.zeros(2))
    assert not ctrl.state.singular and ctrl.state.singular_events == 3
    ctrl.reset()
    assert not ctrl.state.singular and ctrl.state.singular_events == 0


@pytest.mark.parametrize("fraction", [0.9, 0.5, 0.1, 1e-3])
def test_near_singular_input_is_the_damped_least_squares_inverse(fraction):
    """rho^2 = (1 - (sigma/tol)^2) tol^2 gives sigma^2 + rho^2 = tol^2: u = H (v - g) / tol^2."""
    alpha = alpha_where_h_is(fraction * TOL)
    q, dq = np.array([0.7, alpha]), np.array([0.4, -0.6])
    ctrl = TSMCController(PENDULUM, "smc", **UNDER)
    u = ctrl.compute(q, dq, np.zeros(2))
    assert ctrl.state.singular
    rhs = pendulum_rhs(q, dq, ctrl.state.v[0])
    assert u[0] == pytest.approx(h_of(alpha) * rhs / TOL**2, rel=1e-6)
    assert abs(u[0]) <= abs(rhs) / TOL


def test_damped_inverse_is_continuous_across_the_threshold():
    dq = np.array([0.4, -0.6])
    u = []
    for fraction in (1 + 1e-7, 1 - 1e-7):
        q = np.array([0.7, alpha_where_h_is(fraction * TOL)])
        ctrl = TSMCController(PENDULUM, "smc", **UNDER)
        u.append(ctrl.compute(q, dq, np.zeros(2))[0])
        assert ctrl.state.singular == (fraction < 1)
    assert u[1] == pytest.approx(u[0], rel=1e-5)


def test_near_singular_input_obeys_the_documented_one_over_tol_bound():
    """Regression: the docstring once claimed ||v - g|| / (2 tol); the gain is sigma / tol^2."""
    alpha = alpha_where_h_is(0.9 * TOL)
    q, dq = np.array([0.7, alpha]), np.array([0.4, -0.6])
    ctrl = TSMCController(PENDULUM, "smc", **UNDER)
    u = ctrl.compute(q, dq, np.zeros(2))
    rhs = abs(pendulum_rhs(q, dq, ctrl.state.v[0]))
    assert abs(u[0]) <= rhs / TOL
    assert abs(u[0]) == pytest.approx(0.9 * rhs / TOL, rel=1e-6)  # σ/tol² at σ = 0.9 tol


def test_near_singular_inputs_stay_bounded_on_a_sweep_through_horizontal():
    ctrl = TSMCController(PENDULUM, "barrier", **UNDER)
    dq = np.array([0.4, -0.6])
    for alpha in np.linspace(math.pi / 2 - 0.05, math.pi / 2 + 0.05, 101):
        q = np.array([0.7, alpha])
        u = ctrl.compute(q, dq, np.zeros(2))
        assert np.isfinite(u).all()
        assert abs(u[0]) <= abs(pendulum_rhs(q, dq, ctrl.state.v[0])) / TOL * (1 + 1e-9)
    assert ctrl.state.singular_events > 0


# --- actuation set-up errors ------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [dict(actuated=["arm_joint"]), dict(outputs=["pendulum_joint"])],
)
def test_actuated_and_outputs_go_together(kwargs):
    with pytest.raises(ActuationError, match="actuated and outputs go together"):
        TSMCController(PENDULUM, **kwargs)


@pytest.mark.parametrize("argument", ["actuated", "outputs"])
def test_unknown_joint_name_lists_the_robots_joints(argument):
    kwargs = dict(UNDER)
    kwargs[argument] = ["elbow"]
    with pytest.raises(UnknownJointError) as info:
        TSMCController(PENDULUM, **kwargs)
    assert info.value.name == "elbow"
    assert info.value.available == ("arm_joint", "pendulum_joint")
    assert str(info.value) == (
        f"{argument}: the robot has no joint 'elbow'; its joints: arm_joint, pendulum_joint"
    )


@pytest.mark.parametrize(
    ("actuated", "outputs", "fragment"),
    [
        (["arm_joint"], ["arm_joint", "pendulum_joint"], "outputs have 2 DoF(s) but actuated 1"),
        (["arm_joint", "arm_joint"], ["pendulum_joint"], "a joint is listed twice"),
        ([], [], "expected at least one joint name"),
    ],
)
def test_actuation_map_must_be_square_and_well_formed(actuated, outputs, fragment):
    with pytest.raises(ActuationError) as info:
        TSMCController(PENDULUM, actuated=actuated, outputs=outputs)
    assert fragment in str(info.value).replace("actuated joints", "actuated")


def test_underactuated_gains_have_one_value_per_output():
    with pytest.raises(tsmc.InvalidGainError, match=r"has 2 values, expected 1 \(one output\)$"):
        TSMCController(PENDULUM, "smc", lam=[1.0, 2.0], **UNDER)


# --- underactuated with two outputs: the SVD and damped-least-squares branch --------------------

CHAIN = robot("chain4")  # j1, j2 actuated; j3, j4 controlled (tests/robots.py)
ACT, OUT = [0, 1], [2, 3]  # velocity indices of j1 j2 and of j3 j4
CHAIN_UNDER = dict(actuated=["j1", "j2"], outputs=["j3", "j4"])
KP, KD = 9.0, 5.0


def chain_case(seed: int):
    """A state and a reference, and the computed-torque command v on the outputs, by hand."""
    rng = np.random.default_rng(seed)
    q, qd = rng.uniform(-1.2, 1.2, (2, 4))
    dq, dqd, ddqd = rng.uniform(-1.5, 1.5, (3, 4))
    v = ddqd[OUT] - KD * (dq - dqd)[OUT] - KP * (q - qd)[OUT]
    return q, dq, qd, dqd, ddqd, v


def chain_map(q, dq, v):
    """H = C M^-1 S^T and v - g = v + C M^-1 n, n = rnea(q, dq, 0) + URDF friction (all known)."""
    Minv = np.linalg.inv(mass_matrix(CHAIN, q))
    n = pin.rnea(CHAIN.model, CHAIN.data(), q, dq, np.zeros(4)) + friction(CHAIN, dq)
    return Minv[np.ix_(OUT, ACT)], v + (Minv @ n)[OUT]


def chain_output_acceleration(q, dq, u):
    """The plant's (j3, j4) accelerations under S^T u, with the URDF friction, by pin.aba."""
    tau = np.zeros(4)
    tau[ACT] = u
    return pin.aba(CHAIN.model, CHAIN.data(), q, dq, tau - friction(CHAIN, dq))[OUT]


def chain_h(q) -> np.ndarray:
    """H = C M^-1 S^T at q, from CRBA and a dense inverse."""
    return np.linalg.inv(mass_matrix(CHAIN, q))[np.ix_(OUT, ACT)]


# The default threshold: 1 % of the smallest singular value of H at the neutral configuration.
CHAIN_TOL = 0.01 * np.linalg.svd(chain_h(np.zeros(4)), compute_uv=False)[-1]


@pytest.mark.parametrize("seed", [31, 32, 33])
def test_two_output_input_is_h_inverse_of_v_minus_g_and_realised_by_forward_dynamics(seed):
    """Well-conditioned (sigma_min of H far above the default threshold): exact inversion."""
    q, dq, qd, dqd, ddqd, v = chain_case(seed)
    H, rhs = chain_map(q, dq, v)
    assert np.linalg.svd(H, compute_uv=False)[-1] > 10 * CHAIN_TOL
    ctrl = TSMCController(CHAIN, "computed_torque", kp=KP, kd=KD, **CHAIN_UNDER)
    u = ctrl.compute(q, dq, qd, dqd, ddqd)
    assert u.shape == (2,)
    np.testing.assert_allclose(ctrl.state.v, v, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(u, np.linalg.solve(H, rhs), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(chain_output_acceleration(q, dq, u), v, rtol=1e-9, atol=1e-8)
    assert not ctrl.state.singular and ctrl.state.singular_events == 0


def chain_q_where_det_h_is_near_zero(signed_sigma: float) -> np.ndarray:
    """A configuration (0, -0.2, x, 0.4) whose H has sgn(det H) sigma_min = signed_sigma.

    By bisection on x: det H changes sign between x = -0.6 and -0.55 (H is singular there;
    sigma_max ~ 25), and sgn(det H) sigma_min rises monotonically from -0.05 at x = -0.6 to
    +0.3 at x = -0.3. The two signs of det H give the SVD's U and V of both orientations.
    """

    def at(x: float) -> np.ndarray:
        return np.array([0.0, -0.2, x, 0.4])

    def signed_sigma_min(x: float) -> float:
        H = chain_h(at(x))
        return math.copysign(np.linalg.svd(H, compute_uv=False)[-1], np.linalg.det(H))

    lo, hi = -0.6, -0.3
    assert signed_sigma_min(lo) < signed_sigma < signed_sigma_min(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if signed_sigma_min(mid) < signed_sigma else (lo, mid)
    return at(0.5 * (lo + hi))


@pytest.mark.parametrize("det_sign", [1.0, -1.0], ids=["det-positive", "det-negative"])
@pytest.mark.parametrize("ratio", [0.9, 0.3, 0.01])
def test_two_output_near_singular_input_is_the_damped_inverse_along_the_weak_direction(
    ratio, det_sign
):
    """sigma_min = ratio * tol (default tol): u = V diag(sigma / (sigma^2 + rho^2)) U^T (v - g).

    With rho^2 = (1 - (sigma_min/tol)^2) tol^2 = tol^2 - sigma_min^2, the gain along the weak
    direction is sigma_min / tol^2, and the plant (pin.aba) realises only the fraction
    sigma^2 / (sigma^2 + rho^2) of each singular component of v - g: (sigma_min/tol)^2 of the
    weak one, nearly all of the strong one.
    """
    q = chain_q_where_det_h_is_near_zero(det_sign * ratio * CHAIN_TOL)
    _, dq, qd, dqd, ddqd, _ = chain_case(36)
    v = ddqd[OUT] - KD * (dq - dqd)[OUT] - KP * (q - qd)[OUT]
    H, rhs = chain_map(q, dq, v)
    Us, sigma, Vt = np.linalg.svd(H)
    assert sigma[-1] == pytest.approx(ratio * CHAIN_TOL, rel=1e-9) and sigma[0] > 20.0
    ctrl = TSMCController(CHAIN, "computed_torque", kp=KP, kd=KD, **CHAIN_UNDER)
    u = ctrl.compute(q, dq, qd, dqd, ddqd)
    assert ctrl.state.singular and ctrl.state.singular_events == 1
    rho2 = CHAIN_TOL**2 - sigma[-1] ** 2
    np.testing.assert_allclose(
        u, Vt.T @ (sigma / (sigma**2 + rho2) * (Us.T @ rhs)), rtol=1e-8, atol=1e-12
    )
    weak_in, weak_out = Us[:, -1] @ rhs, Vt[-1] @ u
    assert weak_out == pytest.approx(sigma[-1] / CHAIN_TOL**2 * weak_in, rel=1e-8)
    assert np.linalg.norm(u) <= np.linalg.norm(rhs) / CHAIN_TOL
    # What the plant does with it: the drift g plus H u, singular component by component.
    drift = chain_output_acceleration(q, dq, np.zeros(2))
    realised = Us.T @ (chain_output_acceleration(q, dq, u) - drift)
    np.testing.assert_allclose(
        realised, sigma**2 / (sigma**2 + rho2) * (Us.T @ rhs), rtol=1e-7, atol=1e-9
    )
    assert realised[-1] == pytest.approx(ratio**2 * weak_in, rel=1e-7)
    assert realised[0] == pytest.approx(Us[:, 0] @ rhs, rel=1e-6)


def test_two_output_damped_inverse_is_continuous_across_the_threshold():
    q, dq, qd, dqd, ddqd, _ = chain_case(35)
    H, _ = chain_map(q, dq, np.zeros(2))
    sigma_min = np.linalg.svd(H, compute_uv=False)[-1]
    u = []
    for tol in (sigma_min * (1 - 1e-9), sigma_min * (1 + 1e-9)):
        ctrl = TSMCController(
            CHAIN, "computed_torque", kp=KP, kd=KD, singular_tol=tol, **CHAIN_UNDER
        )
        u.append(ctrl.compute(q, dq, qd, dqd, ddqd))
        assert ctrl.state.singular == (tol > sigma_min)
    np.testing.assert_allclose(u[1], u[0], rtol=1e-6)


def test_three_output_damped_inverse_uses_both_singular_bases_the_right_way_round():
    """A 3 x 3 H (j1-j3 actuated, j2-j4 controlled), damped by a threshold above sigma_min.

    numpy's SVD of a 2 x 2 matrix always returns a symmetric U (a reflection), so with two
    outputs U and U^T cannot be told apart; with three they can (and V against V^T too).
    """
    act, out = [0, 1, 2], [1, 2, 3]
    q, dq, qd, dqd, ddqd, _ = chain_case(32)
    Minv = np.linalg.inv(mass_matrix(CHAIN, q))
    n = pin.rnea(CHAIN.model, CHAIN.data(), q, dq, np.zeros(4)) + friction(CHAIN, dq)
    v = ddqd[out] - KD * (dq - dqd)[out] - KP * (q - qd)[out]
    H, rhs = Minv[np.ix_(out, act)], v + (Minv @ n)[out]
    Us, sigma, Vt = np.linalg.svd(H)
    assert np.abs(Us - Us.T).max() > 0.5 and np.abs(Vt - Vt.T).max() > 0.5
    tol = 3.0 * sigma[-1]
    assert sigma[1] > tol
    ctrl = TSMCController(
        CHAIN,
        "computed_torque",
        kp=KP,
        kd=KD,
        singular_tol=tol,
        actuated=["j1", "j2", "j3"],
        outputs=["j2", "j3", "j4"],
    )
    u = ctrl.compute(q, dq, qd, dqd, ddqd)
    assert ctrl.state.singular
    rho2 = tol**2 - sigma[-1] ** 2
    np.testing.assert_allclose(
        u, Vt.T @ (sigma / (sigma**2 + rho2) * (Us.T @ rhs)), rtol=1e-9, atol=1e-12
    )
    tau = np.zeros(4)
    tau[act] = u
    ddq = pin.aba(CHAIN.model, CHAIN.data(), q, dq, tau - friction(CHAIN, dq))
    drift = pin.aba(CHAIN.model, CHAIN.data(), q, dq, -friction(CHAIN, dq))
    realised = Us.T @ (ddq - drift)[out]
    np.testing.assert_allclose(
        realised, sigma**2 / (sigma**2 + rho2) * (Us.T @ rhs), rtol=1e-8, atol=1e-9
    )


# --- a singular M: no M⁻¹, no H ----------------------------------------------------------------


def test_an_underactuated_controller_refuses_a_singular_model_instead_of_numpys_error():
    """Regression: with a massless link, H at the neutral configuration was numpy's LinAlgError.

    (The SVD of a NaN matrix: pin.computeMinverse of a singular M is NaN.)
    """
    model = pin.buildModelFromUrdf(str(Path(__file__).parent / "data" / "arm3_massless_wrist.urdf"))
    with pytest.warns(tsmc.TsmcWarning, match="Loaded anyway"):
        robot = tsmc.load_robot(model, allow_singular=True)
    with pytest.raises(tsmc.SingularInertiaError, match="needs M⁻¹") as info:
        TSMCController(robot, "theorem2", actuated=["shoulder"], outputs=["wrist_joint"])
    assert info.value.joints == ("wrist_joint",)
    fully = TSMCController(robot, "theorem2")  # needs no M⁻¹: it runs (see load_robot)
    assert np.all(np.isfinite(fully.compute(np.zeros(3), np.zeros(3), np.full(3, 0.1))))


def test_an_m_singular_at_the_state_is_a_clear_error_from_the_underactuated_step():
    """M singular at the measured state: a SingularInertiaError, not a NaN or NumericalError.

    (The controller's pendulum rod is made massless after construction, standing in for a
    model regular at the neutral configuration and singular elsewhere.)
    """
    ctrl = TSMCController(PENDULUM, "theorem2", **UNDER)
    ctrl.compute(np.array([0.0, 0.1]), np.zeros(2), np.zeros(2))
    before = ctrl.state
    rod = pin.Inertia(ctrl.actuation.model.inertias[2])  # a copy
    ctrl.actuation.model.inertias[2] = pin.Inertia.Zero()
    with pytest.raises(tsmc.SingularInertiaError, match=r"controller: .* at q") as info:
        ctrl.compute(np.array([0.0, 0.1]), np.zeros(2), np.zeros(2))
    assert info.value.joints == ("pendulum_joint",)
    assert ctrl.state.steps == before.steps  # nothing advanced
    ctrl.actuation.model.inertias[2] = rod
    assert np.all(np.isfinite(ctrl.compute(np.array([0.0, 0.1]), np.zeros(2), np.zeros(2))))
