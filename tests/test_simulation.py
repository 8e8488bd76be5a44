"""tsmc.simulate and its plant: the physics against closed forms, sampling, options, export.

The plant (``tsmc.simulation.plants.rk4.RK4Plant``, internal but the thing under test) is
checked against solutions derived by hand: viscous decay, Coulomb deceleration, a constant
force, a linear spring and a small-amplitude pendulum. ``simulate`` is then tied to that
plant step by step (zero-order hold), and every scenario option (friction, disturbance, model
mismatch, noise, saturation, divergence, export, bad arguments) is shown to do what it says.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
import tsmc.step
from robots import ONE_JOINT, TWO_LINK_CONTINUOUS
from robots import TWO_LINK_VERTICAL as TWO_LINK
from tsmc import InvalidInputError, Payload, Scenario, SimulationResult, TsmcError, simulate
from tsmc.simulation.plants.rk4 import RK4Plant

G = 9.81


def one_joint(
    inertia: float = 0.1,
    *,
    damping: float = 0.0,
    friction: float = 0.0,
    axis: str = "0 0 1",
    com: str = "0 0 0",
    mass: float = 1.0,
    effort: float = 100.0,
    name: str = "j1",
) -> tsmc.Robot:
    """One revolute joint; about z (along gravity) it feels no gravity torque.

    With the centre of mass on the axis the joint's inertia is ``inertia``; with it at
    distance l the pivot inertia is ``inertia + mass l²``.
    """
    return tsmc.load_robot(
        f"""<?xml version="1.0"?>
<robot name="one_joint">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="{com}"/><mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
  </link>
  <joint name="{name}" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="{axis}"/>
    <limit lower="-100" upper="100" effort="{effort}" velocity="50"/>
    <dynamics damping="{damping}" friction="{friction}"/>
  </joint>
</robot>"""
    )


def plant_of(robot: tsmc.Robot, **options) -> RK4Plant:
    return RK4Plant(Scenario("plant", robot, **options), robot, np.arange(robot.nv))


def free_run(plant: RK4Plant, q0, dq0, duration: float, dt: float, substeps: int = 1):
    """Integrate the plant with zero actuator torque; the states at t = dt, 2 dt, ..."""
    q, dq = np.array(q0, dtype=float), np.array(dq0, dtype=float)
    zero = np.zeros(plant.model.nv)
    qs, dqs = [], []
    for k in range(round(duration / dt)):
        q, dq = plant.rk4(k * dt, q, dq, zero, dt, substeps)
        qs.append(q.copy())
        dqs.append(dq.copy())
    t = dt * np.arange(1, len(qs) + 1)
    return t, np.array(qs), np.array(dqs)


def hold_zero(t: float):
    return np.zeros(1), np.zeros(1), np.zeros(1)


# --- friction on the plant ----------------------------------------------------------------


def test_viscous_friction_decays_velocity_as_exp_of_minus_c_t_over_i():
    I, c, w0 = 0.1, 0.3, 2.0
    t, q, dq = free_run(plant_of(one_joint(I, damping=c)), [0.0], [w0], 1.0, 1e-3)
    a = c / I
    np.testing.assert_allclose(dq[:, 0], w0 * np.exp(-a * t), rtol=1e-10)
    np.testing.assert_allclose(q[:, 0], w0 / a * (1 - np.exp(-a * t)), rtol=1e-10, atol=1e-14)


def test_coulomb_friction_decelerates_at_f_over_i_then_holds_velocity_near_zero():
    I, f, w0, dt = 0.1, 0.5, 2.0013, 1e-3
    t, q, dq = free_run(plant_of(one_joint(I, friction=f)), [0.0], [w0], 1.0, dt)
    decel = f / I
    t_stop = w0 / decel  # 0.40026 s
    sliding = t < t_stop - dt
    # Constant deceleration: RK4 is exact for it.
    np.testing.assert_allclose(dq[sliding, 0], w0 - decel * t[sliding], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        q[sliding, 0], w0 * t[sliding] - 0.5 * decel * t[sliding] ** 2, rtol=0, atol=1e-12
    )
    # After the stop, sgn(0) = 0 and explicit stages straddling 0 leave at most one step's
    # worth of deceleration: |dq| <= (f/I) h. It never reverses into a new slide.
    stopped = t > t_stop + dt
    assert np.all(np.abs(dq[stopped, 0]) <= decel * dt)
    q_stop = w0 * t_stop - 0.5 * decel * t_stop**2
    assert np.all(np.abs(q[stopped, 0] - q_stop) < 2e-3)


def test_a_joint_stopped_by_coulomb_friction_stays_where_it_stopped():
    I, f, w0, dt = 0.1, 0.5, 2.0013, 1e-3
    t, q, dq = free_run(plant_of(one_joint(I, friction=f)), [0.0], [w0], 1.0, dt)
    t_stop = w0 * I / f
    q_stop = w0 * t_stop - 0.5 * (f / I) * t_stop**2
    stopped = t > t_stop + dt
    assert np.all(np.abs(dq[stopped, 0]) < 1e-9)
    assert np.all(np.abs(q[stopped, 0] - q_stop) < 1e-6)


BACKENDS = ["python", "numba"] if tsmc.step.available() else ["python"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_joint_that_stops_inside_a_step_keeps_the_motion_of_that_step(backend):
    """From 1e-4 rad/s, ONE_JOINT slides 5.0e-8 rad and stops inside its first 1 ms step.

    Gap (issue 23): the stiction step keeps the RK4 motion of the step in which a joint
    stops; only a joint at rest through the whole step is held where it was. Holding on
    q̇_new = 0 alone (a mutant no test killed) threw that step's motion away: q = 0.

    tests/robots.py's ONE_JOINT: I = 2, F_d = 0.3, F_s = 0.2. Sliding, I q̈ = −F_s − F_d q̇:
    q̇(t) = (w0 + F_s/F_d) e^{−F_d t/I} − F_s/F_d stops at t_s = (I/F_d) ln(1 + F_d w0/F_s)
    (0.99993 ms), having slid q_s = (I/F_d) (w0 − (F_s/F_d) ln(1 + F_d w0/F_s)) (Coulomb
    alone, a constant deceleration F_s/I over t_s: w0² I / (2 F_s) = 5e-8 rad).
    """
    I, damping, coulomb, w0, dt = 2.0, 0.3, 0.2, 1e-4, 1e-3
    rob = tsmc.load_robot(ONE_JOINT)
    assert (rob.damping.tolist(), rob.friction.tolist()) == ([damping], [coulomb])
    t_stop = I / damping * math.log1p(damping * w0 / coulomb)
    q_stop = I / damping * (w0 - coulomb / damping * math.log1p(damping * w0 / coulomb))
    assert 0.99 * dt < t_stop < dt  # inside the first step
    assert q_stop == pytest.approx(w0**2 * I / (2 * coulomb), rel=1e-4)
    plant = RK4Plant(Scenario("stop", rob), rob, np.arange(1), backend=backend)
    q, dq = plant.rk4(0.0, np.zeros(1), np.array([w0]), np.zeros(1), dt, 1)
    assert dq[0] == 0.0  # stuck: no load to break it away
    assert q[0] == pytest.approx(q_stop, rel=1e-7)  # RK4: 5.6e-9 relative, q̇ nearly linear
    for k in range(1, 4):  # then held where it stopped
        q_next, dq = plant.rk4(k * dt, q, dq, np.zeros(1), dt, 1)
        assert q_next[0] == q[0] and dq[0] == 0.0


def test_friction_option_false_removes_urdf_friction_from_the_plant():
    I, c, w0 = 0.1, 0.3, 2.0
    t, q, dq = free_run(
        plant_of(one_joint(I, damping=c, friction=0.4), friction=False), [0.0], [w0], 0.5, 1e-3
    )
    np.testing.assert_allclose(dq[:, 0], w0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[:, 0], w0 * t, rtol=1e-12)


def test_plant_friction_is_what_the_controller_compensates_in_closed_loop():
    """Computed torque that knows the URDF friction makes ë + kd ė + kp e = 0 exactly.

    With kp = 64, kd = 16 (critical damping at 8 rad/s), e(0) = 0.1 and ė(0) = 0, the
    solution is e(t) = 0.1 (1 + 8t) e^{-8t}, so the joint moves one way only (sgn(q̇)
    constant). Without plant friction the same controller over-compensates.
    """
    robot = one_joint(0.1, damping=0.5, friction=0.2)
    sc = Scenario("ct", robot, reference=hold_zero, q0=np.array([0.1]), duration=1.0)
    with_friction = simulate(sc, "computed_torque")
    without = simulate(sc.with_options(friction=False), "computed_torque")
    t = with_friction.t
    expected = 0.1 * (1 + 8 * t) * np.exp(-8 * t)
    # Measured 6.7e-5 (the 1 ms zero-order hold); without plant friction 4.8e-2.
    assert np.abs(with_friction.e[:, 0] - expected).max() < 3e-4
    assert np.abs(without.e[:, 0] - expected).max() > 0.02


# --- disturbance ----------------------------------------------------------------------------


def test_constant_disturbance_on_a_free_joint_gives_a_parabola():
    I, d, q0, w0 = 0.2, 0.6, 0.3, -0.5

    def disturbance(t, q, dq):
        return np.array([d])

    plant = plant_of(one_joint(I), disturbance=disturbance)
    t, q, dq = free_run(plant, [q0], [w0], 1.0, 1e-2)
    np.testing.assert_allclose(q[:, 0], q0 + w0 * t + 0.5 * (d / I) * t**2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dq[:, 0], w0 + (d / I) * t, rtol=0, atol=1e-12)


def test_disturbance_is_called_with_t_q_dq_at_every_rk4_stage_time():
    calls = []

    def recording(t, q, dq):
        calls.append((t, q.copy(), dq.copy()))
        return np.zeros(1)

    robot = one_joint(0.1)
    dt, substeps, n = 1e-3, 2, 5
    sc = Scenario(
        "rec",
        robot,
        q0=np.array([0.2]),
        dq0=np.array([1.0]),
        disturbance=recording,
        reference=hold_zero,
        duration=n * dt,
        substeps=substeps,
    )
    simulate(sc, "computed_torque")
    h = dt / substeps
    expected = [
        k * dt + i * h + offset
        for k in range(n)
        for i in range(substeps)
        for offset in (0.0, 0.5 * h, 0.5 * h, h)
    ]
    times = np.array([c[0] for c in calls])
    np.testing.assert_allclose(times, expected, rtol=0, atol=1e-15)
    assert any(math.isclose(x, 2 * dt + h / 2, abs_tol=1e-15) for x in times)
    # The first stage sees the initial state; the second the midpoint prediction q + h/2 dq.
    np.testing.assert_array_equal(calls[0][1], [0.2])
    np.testing.assert_array_equal(calls[0][2], [1.0])
    assert calls[1][1][0] == pytest.approx(0.2 + 0.5 * h * 1.0, abs=1e-15)
    assert all(c[1].shape == (1,) and c[2].shape == (1,) for c in calls)


def _constant_disturbance_scenario(d_over_i: float) -> Scenario:
    I = 0.1

    def disturbance(t, q, dq):
        return np.array([d_over_i * I])

    return Scenario(
        "const-d",
        one_joint(I),
        q0=np.array([0.05]),
        reference=hold_zero,
        disturbance=disturbance,
        duration=3.0,
    )


def test_continuous_law_settles_at_the_analytic_equilibrium_of_a_constant_disturbance():
    """Hold q = 0 against q̈ = v + d/I with v = -λė - k sig(s)^r.

    At rest ė = 0, s = λe and k|s|^r = d/I: e = (d/(I k))^{1/r} / λ with the scenario-free
    defaults λ = 8, k = μn/(ηm) = 0.4·3/(0.005·5) = 48, r = b + 1 - m/n = 1/3.
    """
    d_over_i, lam, k, r = 10.0, 8.0, 48.0, 1.0 / 3.0
    expected = (d_over_i / k) ** (1 / r) / lam  # 1.1303e-3 rad
    result = simulate(_constant_disturbance_scenario(d_over_i), "continuous")
    assert result.ok
    assert result.e[-1, 0] == pytest.approx(expected, rel=1e-6)
    undisturbed = simulate(_constant_disturbance_scenario(0.0), "continuous")
    assert undisturbed.max_error(2.0)[0] < 1e-2 * expected


def test_barrier_law_balances_a_constant_disturbance_with_its_psd_gain():
    """Eq. (34): v = -λė - |s|/(ε - |s|) sgn(s); at rest |s|/(ε - |s|) = d/I.

    So s = ε (d/I) / (1 + d/I) and e = s/λ: 0.2·10/11/8 = 0.022727 rad; the final D̂ reported
    is that barrier gain, d/I = 10.
    """
    d_over_i, eps, lam = 10.0, 0.2, 8.0
    result = simulate(_constant_disturbance_scenario(d_over_i), "barrier")
    assert result.ok
    assert result.e[-1, 0] == pytest.approx(eps * d_over_i / (1 + d_over_i) / lam, rel=1e-6)
    assert result.final_dhat()[0] == pytest.approx(d_over_i, rel=1e-6)


@pytest.mark.parametrize("law", ["smc", "theorem2"])
def test_constant_disturbance_leaves_a_bounded_error_larger_than_without(law):
    # smc: the sampled sign switching keeps s within about (K + d/I) dt, so |e| <= (K + d/I)
    # dt / λ = 5e-3 (measured 2.5e-3; undisturbed it chatters at 6.25e-4). theorem2: about
    # the continuous law's equilibrium, 1.12e-3 (D̂ adapts slowly); undisturbed 6e-9.
    d_over_i, K, lam, dt = 10.0, 30.0, 8.0, 1e-3
    disturbed = simulate(_constant_disturbance_scenario(d_over_i), law)
    undisturbed = simulate(_constant_disturbance_scenario(0.0), law)
    assert disturbed.ok and undisturbed.ok
    bound = (K + d_over_i) * dt / lam
    assert 5e-4 < disturbed.max_error(2.0)[0] < bound
    assert undisturbed.max_error(2.0)[0] < 0.5 * disturbed.max_error(2.0)[0]


# --- integration accuracy ---------------------------------------------------------------------


def test_rk4_error_on_a_linear_spring_shrinks_sixteenfold_per_halved_step():
    # I q̈ = -K q: q = q0 cos ωt, ω = √(K/I). Error in the phase plane (q, q̇/ω), max over t.
    I, K, q0, dt = 0.1, 4.0, 0.3, 0.05
    w = math.sqrt(K / I)
    plant = plant_of(one_joint(I), stiffness=np.array([K]))
    errors = []
    for substeps in (1, 2, 4):
        t, q, dq = free_run(plant, [q0], [0.0], 2.0, dt, substeps)
        exact_q, exact_dq = q0 * np.cos(w * t), -q0 * w * np.sin(w * t)
        errors.append(np.hypot(q[:, 0] - exact_q, (dq[:, 0] - exact_dq) / w).max())
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert errors[0] < 1e-3  # ωh = 0.32
    for ratio in ratios:
        assert 14.0 < ratio < 18.0


def test_small_pendulum_swings_at_the_frequency_of_its_urdf_parameters():
    """A pendulum, (I_c + m l²) q̈ = -m g l sin q, swings at its period of amplitude θ0.

    ω0 = √(m g l / (I_c + m l²)), and to second order ω = ω0 (1 - θ0²/16) (Lindstedt).
    The third harmonic (θ0³/192 ≈ 5e-9 rad) is what is left.
    """
    m, l, Ic, theta0 = 1.0, 0.5, 0.01, 0.01
    robot = one_joint(Ic, axis="0 1 0", com=f"0 0 {-l}", mass=m)
    w0 = math.sqrt(m * G * l / (Ic + m * l**2))
    w = w0 * (1 - theta0**2 / 16)
    t, q, _ = free_run(plant_of(robot), [theta0], [0.0], 2.0, 1e-3, 1)
    np.testing.assert_allclose(q[:, 0], theta0 * np.cos(w * t), rtol=0, atol=2e-8)
    # The linear-period solution is off by the amplitude correction, ~3.6e-7 at 2 s.
    assert np.abs(q[:, 0] - theta0 * np.cos(w0 * t)).max() > 1e-7


# --- sampled data ---------------------------------------------------------------------------


def test_samples_are_at_k_over_rate_and_number_duration_times_rate():
    sc = tsmc.scenario("paper-3dof")
    result = simulate(sc, "theorem2", duration=0.5, control_rate=400.0)
    assert len(result.t) == 200
    np.testing.assert_allclose(np.diff(result.t), 1 / 400.0, rtol=1e-12)
    assert result.t[0] == 0.0
    assert result.control_rate == 400.0
    for name in ("q", "dq", "qd", "e", "s", "v", "u", "tau", "dhat", "singular"):
        assert len(getattr(result, name)) == 200, name


def test_each_period_is_one_rk4_run_of_the_plant_with_the_recorded_torque_held():
    """Zero-order hold: q[k+1] is exactly the plant integrated from q[k] with tau[k] constant.

    And u[k] is what a fresh controller outputs for the state and reference of row k.
    """
    sc = tsmc.scenario("paper-3dof").with_options(substeps=3)
    result = simulate(sc, "theorem2", duration=0.2)
    robot = sc.robot
    plant = RK4Plant(sc, robot, np.arange(robot.nv))
    dt = 1 / result.control_rate
    for k in range(len(result.t) - 1):
        q, dq = plant.rk4(result.t[k], result.q[k], result.dq[k], result.tau[k], dt, 3)
        np.testing.assert_allclose(q, result.q[k + 1], rtol=0, atol=1e-13)
        np.testing.assert_allclose(dq, result.dq[k + 1], rtol=0, atol=1e-12)
    controller = tsmc.TSMCController(robot, "theorem2", known=sc.known, **sc.gains_for("theorem2"))
    for k in range(len(result.t)):
        u = controller.compute(
            result.q[k], result.dq[k], result.qd[k], result.dqd[k], result.ddqd[k], dt
        )
        np.testing.assert_allclose(u, result.u[k], rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(result.tau, result.u)  # no input gain, no limit


def test_sampled_continuous_law_chatters_in_the_predicted_period_two_cycle():
    """Eq. (7) is continuous, but k sig(s)^(1/3) has infinite slope at s = 0: sampled, it chatters.

    Holding q = 0 on an exact model with the input held over dt: a_k = -λė_k - k sig(s_k)^r,
    e, ė integrate a_k exactly, so s_{k+1} = (1 - λ²dt²/2) s_k - c sig(s_k)^r (with ė ≈ s near
    e = 0), c = (dt + λdt²/2) k. s = 0 repels (slope -∞); the cycle ±s* with
    s*^(1-r) (2 - λ²dt²/2) = c attracts (slope ≈ 1 - 2r = 1/3). With k = 48, r = 1/3,
    λ = 8, dt = 1 ms: s* = 3.740e-3 rad/s and |u| = I (λ s* + k s*^r) = 0.748 N m, switching
    sign every sample, while e (decaying from 6e-9 rad at 2 s) barely moves.
    """
    I, lam, k, r, dt = 0.1, 8.0, 48.0, 1.0 / 3.0, 1e-3
    c = (dt + lam * dt**2 / 2) * k
    s_star = (c / (2 - lam**2 * dt**2 / 2)) ** (1 / (1 - r))
    u_star = I * (lam * s_star + k * s_star**r)
    sc = Scenario("hold", one_joint(I), q0=np.array([0.05]), reference=hold_zero, duration=2.5)
    result = simulate(sc, "continuous")
    late = result.t >= 2.0
    s, u = result.s[late, 0], result.u[late, 0]
    np.testing.assert_allclose(np.abs(s), s_star, rtol=1e-3)
    np.testing.assert_allclose(np.abs(u), u_star, rtol=1e-3)
    assert np.all(s[1:] * s[:-1] < 0)  # a sign change every sample
    assert result.hf_fraction()[0] > 0.99
    assert result.max_error()[0] < 1e-7


def test_substeps_refine_the_plant_but_not_the_control_period():
    sc = tsmc.scenario("paper-3dof")
    coarse = simulate(sc, "theorem2", duration=0.3, substeps=1)
    fine = simulate(sc, "theorem2", duration=0.3, substeps=4)
    assert len(coarse.t) == len(fine.t) == 300
    assert fine.info["substeps"] == 4
    gap = np.abs(coarse.q - fine.q).max()
    # Measured 1.05e-5 rad (Coulomb friction's sign switches limit the RK4 order): the
    # 1 ms step is accurate, but the substeps are really used.
    assert 0 < gap < 1e-4


# --- model mismatch -------------------------------------------------------------------------


def test_mass_scale_scales_the_plants_inertia_not_the_controllers():
    robot = tsmc.load_robot(TWO_LINK)
    plant = plant_of(robot, mass_scale=1.5)
    q = np.array([0.3, -0.7])
    m_nominal = pin.crba(robot.model, robot.data(), q)
    m_plant = pin.crba(plant.model, plant.model.createData(), q)
    np.testing.assert_allclose(m_plant, 1.5 * m_nominal, rtol=1e-12)
    assert pin.computeTotalMass(plant.model) == pytest.approx(1.5 * 3.0)
    assert pin.computeTotalMass(robot.model) == pytest.approx(3.0)


def test_payload_adds_its_mass_and_m_l_squared_to_the_plant_only():
    robot = one_joint(0.1)
    plant = plant_of(robot, payload=Payload(0.5, "j1", (0.4, 0.0, 0.0)))
    m_plant = pin.crba(plant.model, plant.model.createData(), np.zeros(1))
    assert m_plant[0, 0] == pytest.approx(0.1 + 0.5 * 0.4**2, rel=1e-12)
    assert pin.computeTotalMass(plant.model) == pytest.approx(1.5)
    assert pin.computeTotalMass(robot.model) == pytest.approx(1.0)
    # joint=None: the last joint.
    two = tsmc.load_robot(TWO_LINK)
    last = plant_of(two, payload=Payload(2.0))
    assert last.model.inertias[2].mass == pytest.approx(3.0)
    assert last.model.inertias[1].mass == pytest.approx(2.0)


@pytest.mark.parametrize(
    "option", [{"mass_scale": 1.5}, {"payload": Payload(5.0, "joint3", (0.2, 0.0, 0.0))}]
)
def test_model_mismatch_changes_the_closed_loop_run(option):
    sc = tsmc.scenario("paper-3dof")
    nominal = simulate(sc, "theorem2", duration=1.0)
    mismatched = simulate(sc.with_options(**option), "theorem2", duration=1.0)
    assert mismatched.ok
    assert np.abs(mismatched.q - nominal.q).max() > 1e-4
    assert np.abs(mismatched.u - nominal.u).max() > 1.0


def test_bad_mass_scale_and_payload_joint_are_refused():
    sc = tsmc.scenario("paper-3dof")
    with pytest.raises(InvalidInputError, match="mass_scale: must be > 0") as info:
        simulate(sc.with_options(mass_scale=0.0), "theorem2", duration=0.01)
    assert info.value.argument == "mass_scale"
    with pytest.raises(InvalidInputError, match="no joint 'nope'") as info:
        simulate(sc.with_options(payload=Payload(1.0, "nope")), "theorem2", duration=0.01)
    assert info.value.argument == "payload"


# --- sensor noise ---------------------------------------------------------------------------


def test_noise_with_a_seed_is_reproducible_and_another_seed_differs():
    sc = tsmc.scenario("paper-3dof").with_options(noise_q=1e-3, noise_dq=1e-2, seed=7)
    a = simulate(sc, "theorem2", duration=0.3)
    b = simulate(sc, "theorem2", duration=0.3)
    c = simulate(sc.with_options(seed=8), "theorem2", duration=0.3)
    for name in ("q", "dq", "e", "u"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert np.abs(a.u - c.u).max() > 1.0
    assert a.info["noise"] == [1e-3, 1e-2]


@pytest.mark.parametrize("name", ["noise_q", "noise_dq"])
@pytest.mark.parametrize("value", [-1e-3, math.nan, "loud"])
def test_a_noise_that_is_no_standard_deviation_is_refused_naming_it(name, value):
    """Regression: a negative noise_q reached numpy as "ValueError: scale < 0" (a study's row)."""
    sc = tsmc.scenario("paper-3dof").with_options(**{name: value})
    with pytest.raises(tsmc.InvalidInputError, match=rf"^{name}: expected a standard deviation"):
        simulate(sc, "smc", duration=0.01)


def test_position_noise_reaches_the_controller_not_the_plant():
    sigma = 1e-3
    sc = tsmc.scenario("paper-3dof").with_options(noise_q=sigma, seed=1)
    result = simulate(sc, "theorem2", duration=1.0)
    np.testing.assert_array_equal(result.e, result.q - result.qd)  # the metrics' error: true
    seen_minus_true = result.e_measured - (result.q - result.qd)  # = the measurement noise
    assert np.abs(seen_minus_true.mean(axis=0)).max() < 0.2 * sigma
    np.testing.assert_allclose(seen_minus_true.std(axis=0), sigma, rtol=0.15)
    # White noise has a second difference of std √6 σ; the true state is smooth: after the
    # transient its second difference is far below (measured 2.6e-5 = 0.026 σ).
    np.testing.assert_allclose(
        np.diff(seen_minus_true, 2, axis=0).std(axis=0), math.sqrt(6) * sigma, rtol=0.15
    )
    after = result.t[2:] >= 0.5
    assert np.abs(np.diff(result.q, 2, axis=0)[after]).max() < 0.1 * sigma


def test_velocity_noise_changes_the_run_but_not_the_measured_position():
    sc = tsmc.scenario("paper-3dof")
    noisy = simulate(sc.with_options(noise_dq=0.05, seed=3), "theorem2", duration=0.3)
    clean = simulate(sc, "theorem2", duration=0.3)
    np.testing.assert_array_equal(noisy.e, noisy.q - noisy.qd)
    np.testing.assert_array_equal(noisy.e_measured, noisy.q - noisy.qd)
    assert np.abs(noisy.u - clean.u).max() > 1.0


# --- encoders -------------------------------------------------------------------------------


def quantised(values, res):
    """``round(v / res) * res`` element by element, in plain Python (the encoder's reading)."""
    res = np.broadcast_to(np.asarray(res, dtype=float), np.shape(values)[-1:])
    rows = np.atleast_2d(values)
    return np.array([[round(v / r) * r for v, r in zip(row, res, strict=True)] for row in rows])


@pytest.mark.parametrize("res", [0.01, (0.01, 0.02, 0.05)], ids=["scalar", "per joint"])
def test_encoders_quantise_what_the_controller_sees_to_whole_counts(res):
    sc = tsmc.scenario("paper-3dof").with_options(encoder_resolution=res)
    result = simulate(sc, "theorem2", duration=0.5)
    # e_measured is q_measured - qd (a vector-space robot): the reading of the true q minus qd.
    np.testing.assert_array_equal(result.e_measured, quantised(result.q, res) - result.qd)
    rounding = result.e_measured - (result.q - result.qd)
    half = np.broadcast_to(np.asarray(res), (3,)) / 2
    assert np.all(np.abs(rounding) <= half + 1e-12)
    assert np.all(np.abs(rounding).max(axis=0) > half / 2)  # it did quantise every joint
    assert result.encoder_resolution == res
    assert result.info["encoder_resolution"] == (list(res) if isinstance(res, tuple) else res)


def test_encoders_round_the_noisy_angle_noise_first_then_quantisation():
    sigma_q, sigma_dq, res, seed = 3e-3, 2e-2, 0.01, 4
    sc = tsmc.scenario("paper-3dof").with_options(
        noise_q=sigma_q, noise_dq=sigma_dq, encoder_resolution=res, seed=seed
    )
    result = simulate(sc, "theorem2", duration=0.3)
    # The same draws as the simulation, per step: the q noise, then the dq noise.
    rng = np.random.default_rng(seed)
    noise = []
    for _ in result.t:
        noise.append(rng.normal(0.0, sigma_q, 3))
        rng.normal(0.0, sigma_dq, 3)
    noisy = result.q + np.array(noise)
    np.testing.assert_array_equal(result.e_measured, quantised(noisy, res) - result.qd)
    # Noise added after the quantiser would leave the readings off the grid.
    counts = (result.e_measured + result.qd) / res
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)


def test_noise_free_readings_of_17_bit_encoders_lie_on_the_encoder_grid():
    res = 2 * math.pi / 2**17
    sc = tsmc.scenario("paper-3dof").with_options(encoder_resolution=res)
    result = simulate(sc, "theorem2", duration=0.5)
    counts = (result.e_measured + result.qd) / res  # the measured q, in counts
    # |q| < 10 rad is < 2.1e5 counts: the float error of e + qd is ~1e-10 count.
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    true_counts = result.q / res
    assert np.abs(true_counts - np.round(true_counts)).max() > 0.4  # the true q is not


def test_encoders_on_a_continuous_joint_quantise_its_angle():
    res = 0.01
    robot = tsmc.load_robot(TWO_LINK_CONTINUOUS)
    model = robot.model
    assert (robot.nq, robot.nv) == (3, 2)  # j1 revolute q[0]; j2 continuous (cos, sin) q[1:3]
    q0 = pin.integrate(model, pin.neutral(model), np.array([0.3, 2.9]))
    reference = tsmc.JointSinusoid(model, q0, np.array([0.2, 0.5]), 2.0)
    sc = Scenario(
        "continuous",
        robot,
        reference=reference,
        q0=q0,
        duration=0.5,
        encoder_resolution=res,
    )
    result = simulate(sc, "theorem2")
    assert result.ok, result.message
    measured = np.array(
        [pin.integrate(model, qd, e) for qd, e in zip(result.qd, result.e_measured, strict=True)]
    )
    angle = np.arctan2(measured[:, 2], measured[:, 1])
    true_angle = np.arctan2(result.q[:, 2], result.q[:, 1])
    np.testing.assert_allclose(measured[:, 0] / res, np.round(measured[:, 0] / res), atol=1e-9)
    np.testing.assert_allclose(angle / res, np.round(angle / res), atol=1e-9)
    np.testing.assert_allclose(angle, np.round(true_angle / res) * res, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(measured[:, 1], measured[:, 2]), 1.0, atol=1e-12)
    assert np.abs(angle - true_angle).max() > res / 4
    assert np.abs(true_angle).max() > math.pi - 0.3  # the elbow swings through ±π


@pytest.mark.parametrize("res", [0.01, (0.01, 0.003)], ids=["scalar", "per joint"])
def test_encoders_beside_a_continuous_joint_read_a_revolute_q_as_its_counts_times_res(res):
    """The encoder reading of a revolute joint next to a continuous one is round(q/res)·res.

    Gap (issue 23): on a robot with revolute and continuous joints the revolute reading was
    only checked to lie on the grid, which the count itself, round(q/res), does too (a
    mutant no test killed). The continuous joint's (cos θ, sin θ) reads as that of
    θ = atan2(sin, cos) rounded to whole counts of its own resolution.
    """
    from tsmc.simulation.sensors import Encoders

    model = tsmc.load_robot(TWO_LINK_CONTINUOUS).model  # j1 revolute q[0]; j2 (cos, sin)
    r1, r2 = np.broadcast_to(np.asarray(res, float), (2,))
    encoders = Encoders(model, res)
    rng = np.random.default_rng(11)
    angles = np.column_stack((rng.uniform(-2, 2, 40), rng.uniform(-math.pi, math.pi, 40)))
    angles[:2, 1] = math.pi - 1e-4, -math.pi + 1e-4  # both sides of the wrap
    for angle in angles:
        q = pin.integrate(model, pin.neutral(model), angle)
        before = q.copy()
        measured = encoders(q)
        np.testing.assert_array_equal(q, before)  # the plant's state is not changed
        assert measured[0] == round(q[0] / r1) * r1
        theta = round(math.atan2(q[2], q[1]) / r2) * r2
        assert (measured[1], measured[2]) == (math.cos(theta), math.sin(theta))
        assert abs(measured[0] - q[0]) <= r1 / 2 + 1e-15
        wrapped = math.remainder(math.atan2(measured[2], measured[1]) - angle[1], 2 * math.pi)
        assert abs(wrapped) <= r2 / 2 + 1e-12


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (0.0, "> 0"),
        (-1e-3, "> 0"),
        (float("nan"), "finite"),
        (float("inf"), "finite"),
        ((0.01, -0.01, 0.01), "> 0"),
        ((0.01, 0.01), "one value per joint (3), got shape (2,)"),
        (np.full((1, 3), 0.01), "one value per joint (3)"),
        ("fine", "rad per count, got 'fine'"),
    ],
)
def test_a_bad_encoder_resolution_is_refused_naming_it(value, fragment):
    sc = tsmc.scenario("paper-3dof").with_options(encoder_resolution=value, duration=0.01)
    with pytest.raises(InvalidInputError, match=re.escape(fragment)) as info:
        simulate(sc, "theorem2")
    assert info.value.argument == "encoder_resolution"
    assert str(info.value).startswith("encoder_resolution: ")


def test_encoders_on_a_joint_of_several_dofs_are_refused_naming_the_joint():
    model = pin.Model()
    hinge = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge")
    model.appendBodyToJoint(hinge, pin.Inertia.FromBox(1.0, 0.1, 0.1, 0.5), pin.SE3.Identity())
    offset = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))
    ball = model.addJoint(hinge, pin.JointModelSpherical(), offset, "ball")
    model.appendBodyToJoint(ball, pin.Inertia.FromBox(1.0, 0.1, 0.1, 0.5), pin.SE3.Identity())
    sc = Scenario("ball", tsmc.load_robot(model), duration=0.01)
    assert simulate(sc, "theorem2").ok  # the robot itself is fine
    with pytest.raises(InvalidInputError, match="joint 'ball' has 3 DoFs") as info:
        simulate(sc.with_options(encoder_resolution=0.01), "theorem2")
    assert info.value.argument == "encoder_resolution"


def test_a_run_without_encoders_records_none():
    result = simulate(tsmc.scenario("paper-3dof"), "theorem2", duration=0.01)
    assert result.encoder_resolution is None and result.info["encoder_resolution"] is None


# --- torque saturation ----------------------------------------------------------------------


def test_torque_limit_clips_the_applied_torque_at_the_urdf_effort():
    # Computed torque from e = 1 rad asks I kp e = 0.1·64 = 6.4 N m; the joint has 1 N m.
    robot = one_joint(0.1, effort=1.0)
    sc = Scenario("sat", robot, q0=np.array([1.0]), reference=hold_zero, duration=0.5)
    limited = simulate(sc.with_options(torque_limit=True), "computed_torque")
    free = simulate(sc, "computed_torque")
    assert np.abs(limited.tau).max() == pytest.approx(1.0, abs=1e-12)
    assert np.abs(limited.u).max() > 5.0  # the controller asked for more
    np.testing.assert_array_equal(limited.tau, np.clip(limited.u, -1.0, 1.0))
    assert np.abs(free.tau).max() == pytest.approx(6.4, rel=1e-9)
    assert limited.info["torque_limit"] is True
    # Clipped, the joint is slower to come back.
    assert limited.max_error(0.2)[0] > free.max_error(0.2)[0]


def test_torque_limit_keeps_every_paper_arm_torque_within_its_effort():
    sc = tsmc.scenario("paper-3dof").with_options(torque_limit=True)
    result = simulate(sc, "continuous", duration=1.0)
    limit = sc.robot.effort_limit
    assert np.all(np.abs(result.tau) <= limit + 1e-9)
    assert np.any(np.isclose(np.abs(result.tau), limit))  # it did bite (the first transient)


# --- divergence -----------------------------------------------------------------------------


def _diverged_time(message: str) -> float:
    match = re.search(r"t = ([0-9.eE+-]+) s", message)
    assert match, message
    return float(match.group(1))


def _assert_cleanly_truncated(result: SimulationResult) -> None:
    n = len(result.t)
    assert n > 0
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if isinstance(value, np.ndarray) and f.name != "guard_events":
            assert len(value) == n, f.name
            if value.dtype != bool:
                assert np.all(np.isfinite(value)), f.name


def test_exceeding_max_speed_stops_the_run_with_a_message_naming_joint_and_time():
    sc = tsmc.scenario("paper-3dof").with_options(max_speed=0.5)
    result = simulate(sc, "theorem2", duration=2.0)
    assert result.status == "diverged" and not result.ok
    assert "joint 'joint" in result.message
    _assert_cleanly_truncated(result)
    assert len(result.t) < 2000
    t_stop = _diverged_time(result.message)
    assert t_stop == pytest.approx(result.t[-1] + 1e-3, abs=1e-6)
    assert np.all(np.abs(result.dq) <= 0.5)  # the offending state is not recorded


def test_a_nan_disturbance_ends_the_run_as_diverged_without_raising():
    def disturbance(t, q, dq):
        return np.full(1, np.nan if t > 0.0104 else 0.0)

    sc = Scenario(
        "nan",
        one_joint(0.1, name="wrist"),
        reference=hold_zero,
        disturbance=disturbance,
        duration=1.0,
    )
    result = simulate(sc, "theorem2")
    assert result.status == "diverged"
    assert "'wrist'" in result.message and "t = 0.011 s" in result.message
    assert len(result.t) == 11  # rows 0..10; step 10 produced the NaN
    _assert_cleanly_truncated(result)


def test_a_destabilising_disturbance_diverges_before_the_end():
    # +1e4 q positive feedback: e^{316 t}, far beyond anything the law can hold.
    def disturbance(t, q, dq):
        return 1e4 * q

    sc = Scenario(
        "unstable",
        one_joint(0.1),
        q0=np.array([0.01]),
        reference=hold_zero,
        disturbance=disturbance,
        duration=2.0,
    )
    result = simulate(sc, "theorem2")
    assert result.status == "diverged"
    assert "joint 'j1'" in result.message
    assert result.t[-1] < 1.0
    _assert_cleanly_truncated(result)
    summary = result.summary()
    json.dumps(summary, allow_nan=False)
    assert summary["rms_error"] == [None]  # the metric window (from 2 s) is empty


class _RefusingController(tsmc.TSMCController):
    """Refuses the state from its 6th step on, as a controller may on a bad state."""

    def compute(self, *args, **kwargs):
        if self._steps >= 5:
            raise TsmcError("refused on purpose")
        return super().compute(*args, **kwargs)


def test_a_controller_error_ends_the_run_as_diverged_with_its_message():
    robot = one_joint(0.1)
    sc = Scenario("refuse", robot, reference=hold_zero, duration=1.0)
    result = simulate(sc, controller=_RefusingController(robot, "theorem2"))
    assert result.status == "diverged"
    assert "controller refused the state at t = 0.005 s" in result.message
    assert "refused on purpose" in result.message


def test_a_controller_error_keeps_the_steps_simulated_before_it():
    robot = one_joint(0.1)
    sc = Scenario("refuse", robot, reference=hold_zero, duration=1.0)
    result = simulate(sc, controller=_RefusingController(robot, "theorem2"))
    assert len(result.t) == 5
    np.testing.assert_allclose(result.t, np.arange(5) * 1e-3)


# --- controller options ---------------------------------------------------------------------


def unset_drive_options(n_inputs: int) -> dict:
    """What a result records of a controller's drive options left unset, if it has them.

    ``delay`` 0 and ``rate_limit`` inf per input, recorded as None (JSON has no inf); a
    controller without these options (before issue 24) records neither.
    """
    names = tsmc.simulation.controller_option_names()
    recorded = {"delay": 0} if "delay" in names else {}
    if "rate_limit" in names:
        recorded["rate_limit"] = [None] * n_inputs
    if "viscous_from" in names:
        recorded["viscous_from"] = "measured"
    for name in ("eso_bandwidth", "eso_order", "velocity_filter", "levant_lipschitz"):
        if name in names:  # (issue 25: None without the ESO or the differentiator)
            recorded[name] = None
    return recorded


def test_controller_option_names_are_the_keyword_options_simulate_does_not_set():
    names = tsmc.simulation.controller_option_names()
    assert {"saturate", "printed_lambda", "singular_tol", "coulomb_from", "backend"} <= set(names)
    assert not {"known", "actuated", "outputs", "dt", "robot", "law", "gains"} & set(names)


def test_controller_options_reach_the_controller_and_are_recorded():
    sc = tsmc.scenario("paper-3dof")
    options = {"coulomb_from": "reference", "saturate": True, "backend": "python"}
    result = simulate(sc, "theorem2", duration=0.3, **options)
    # The same run through a controller built by hand with those options.
    built = tsmc.TSMCController(
        sc.robot, "theorem2", known=sc.known, **options, **sc.gains_for("theorem2")
    )
    by_hand = simulate(sc, controller=built, duration=0.3)
    np.testing.assert_array_equal(result.u, by_hand.u)
    default = simulate(sc, "theorem2", duration=0.3)
    assert np.abs(result.u - default.u).max() > 1.0  # the options changed the run
    recorded = {
        **options,
        "discretization": "explicit",
        "estimator": None,
        "tde_tau": 0.0,
        "known_forces": None,
        **unset_drive_options(3),
    }
    assert result.controller_options == recorded
    assert result.info["controller_options"] == recorded
    assert default.controller_options["coulomb_from"] == "measured"
    assert default.controller_options["saturate"] is False
    assert default.controller_options["backend"] in ("python", "numba")  # "auto", resolved


def test_saturate_option_clips_the_controller_output_at_the_effort_limit():
    # Computed torque from e = 1 rad asks I kp e = 0.1·64 = 6.4 N m; the joint has 1 N m.
    sc = Scenario("sat", one_joint(0.1, effort=1.0), q0=np.array([1.0]), reference=hold_zero)
    clipped = simulate(sc, "computed_torque", duration=0.05, saturate=True)
    free = simulate(sc, "computed_torque", duration=0.05)
    assert free.u[0, 0] == pytest.approx(-6.4, rel=1e-9)
    assert clipped.u[0, 0] == -1.0 and np.abs(clipped.u).max() == 1.0
    assert clipped.controller_options["saturate"] is True


def test_options_given_to_simulate_override_the_scenarios():
    plain = tsmc.scenario("paper-3dof")
    sc = plain.with_options(controller_options={"coulomb_from": "reference"})
    from_scenario = simulate(sc, "theorem2", duration=0.3)
    overridden = simulate(sc, "theorem2", duration=0.3, coulomb_from="measured")
    assert from_scenario.controller_options["coulomb_from"] == "reference"
    assert overridden.controller_options["coulomb_from"] == "measured"
    np.testing.assert_array_equal(overridden.u, simulate(plain, "theorem2", duration=0.3).u)
    assert np.abs(from_scenario.u - overridden.u).max() > 1.0


def test_options_are_read_from_the_controllers_signature(monkeypatch):
    """A keyword option the controller gains is passed on with no list to update."""

    class Later(tsmc.TSMCController):
        def __init__(self, robot, law="barrier", *, discretization="explicit", **kwargs):
            super().__init__(robot, law, **kwargs)
            self.discretization = discretization

    monkeypatch.setattr(tsmc.simulation.options, "TSMCController", Later)
    assert tsmc.simulation.controller_option_names() == ("discretization",)
    result = simulate(tsmc.scenario("paper-3dof"), "theorem2", duration=0.01, discretization="x")
    assert result.controller_options["discretization"] == "x"


@pytest.mark.parametrize("law", ["theorem2", "object"])
def test_an_unknown_option_is_an_error_naming_it(law):
    sc = tsmc.scenario("paper-3dof").with_options(duration=0.01)
    if law == "object":
        law = tsmc.SlidingModeLaw(lam=8.0, reaching=tsmc.Sign(30.0))
    with pytest.raises(tsmc.InvalidGainError, match="'discretisation'") as info:
        simulate(sc, law, discretisation="implicit")
    assert info.value.gain == "discretisation"
    assert "TSMCController has no such option (its options: saturate" in str(info.value)


def test_a_gain_of_another_law_is_still_an_invalid_gain_naming_it():
    sc = tsmc.scenario("paper-3dof").with_options(duration=0.01)
    with pytest.raises(tsmc.InvalidGainError, match="law 'theorem2' has no such gain") as info:
        simulate(sc, "theorem2", K=30.0)  # smc's
    assert info.value.gain == "K"
    assert simulate(sc, "theorem2", lam=4.0).gains["lam"] == 4.0  # its own gain goes through


@pytest.mark.parametrize(
    ("name", "value", "why"),
    [
        ("dt", 0.01, "give control_rate= instead"),
        ("known", {"gravity"}, "Scenario.known"),
        ("actuated", ("joint1",), "Scenario.actuated"),
        ("outputs", ("joint1",), "Scenario.outputs"),
    ],
)
def test_an_option_simulate_sets_itself_is_refused_naming_it(name, value, why):
    sc = tsmc.scenario("paper-3dof").with_options(duration=0.01)
    with pytest.raises(InvalidInputError, match=re.escape(why)) as info:
        simulate(sc, "theorem2", **{name: value})
    assert info.value.argument == name
    with pytest.raises(InvalidInputError, match=f"'{name}' is not an option here") as info:
        simulate(sc.with_options(controller_options={name: value}), "theorem2")
    assert info.value.argument == "controller_options"


def test_options_or_gains_beside_a_built_controller_are_refused():
    sc = tsmc.scenario("paper-3dof").with_options(duration=0.01)
    controller = tsmc.TSMCController(sc.robot, "theorem2", known=sc.known)
    with pytest.raises(InvalidInputError, match="already built") as info:
        simulate(sc, controller=controller, saturate=True)
    assert info.value.argument == "saturate"
    with pytest.raises(tsmc.InvalidGainError, match="already built") as info:
        simulate(sc, controller=controller, lam=3.0)
    assert info.value.gain == "lam"
    with pytest.raises(InvalidInputError, match="control_rate") as info:
        simulate(sc, controller=controller, dt=0.01)
    assert info.value.argument == "dt"


# --- export ---------------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["barrier", "computed_torque"])
def test_npz_round_trip_restores_every_array_and_all_metadata(tmp_path, law):
    sc = tsmc.scenario("paper-3dof").with_options(payload=Payload(1.0, "joint3"))
    result = simulate(sc, law, duration=0.3)
    path = result.to_npz(tmp_path / "run.npz")
    loaded = SimulationResult.from_npz(path)
    for f in dataclasses.fields(SimulationResult):
        original, restored = getattr(result, f.name), getattr(loaded, f.name)
        if isinstance(original, np.ndarray):
            assert restored.dtype == original.dtype, f.name
            np.testing.assert_array_equal(restored, original, err_msg=f.name)
        else:
            assert restored == original, f.name
            assert type(restored) is type(original), f.name
    if law == "barrier":
        assert loaded.dhat is not None and loaded.switched.dtype == bool
        assert loaded.guard_events is not None
    else:
        assert loaded.dhat is None and loaded.switched is None and loaded.guard_events is None
    assert loaded.summary() == result.summary()


def test_npz_round_trip_keeps_the_controller_options_and_encoder_resolution(tmp_path):
    sc = tsmc.scenario("paper-3dof").with_options(encoder_resolution=(0.01, 0.02, 0.05))
    result = simulate(sc, "theorem2", duration=0.05, coulomb_from="reference", backend="python")
    loaded = SimulationResult.from_npz(result.to_npz(tmp_path / "run.npz"))
    assert loaded.encoder_resolution == (0.01, 0.02, 0.05)
    assert type(loaded.encoder_resolution) is tuple
    assert loaded.controller_options == {
        "coulomb_from": "reference",
        "saturate": False,
        "backend": "python",
        "discretization": "explicit",
        "estimator": None,
        "tde_tau": 0.0,
        "known_forces": None,
        **unset_drive_options(3),
    }
    assert loaded.info == result.info


def test_npz_of_an_earlier_version_loads_with_no_options_and_no_encoders(tmp_path):
    result = simulate(tsmc.scenario("paper-3dof"), "theorem2", duration=0.05, saturate=True)
    path = result.to_npz(tmp_path / "run.npz")
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    meta = json.loads(str(arrays.pop("meta")))
    assert meta["controller_options"]["saturate"] is True
    del meta["controller_options"], meta["encoder_resolution"]  # as tsmc wrote them before
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
    loaded = SimulationResult.from_npz(path)
    assert loaded.controller_options == {} and loaded.encoder_resolution is None
    np.testing.assert_array_equal(loaded.u, result.u)


def test_csv_has_a_header_and_one_row_per_sample(tmp_path):
    sc = tsmc.scenario("paper-3dof")
    result = simulate(sc, "theorem2", duration=0.25)
    path = result.to_csv(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    outputs = ("joint1", "joint2", "joint3")
    expected_header = (
        ["t"]
        + [f"q[{i}]" for i in range(3)]
        + [f"qd[{i}]" for i in range(3)]
        + [f"{name}[{n}]" for name in ("e", "s", "v", "dhat") for n in outputs]
        + [f"u[{n}]" for n in outputs]
    )
    assert result.output_names == outputs
    assert header == expected_header
    assert len(lines) == 1 + 250
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (250, len(header))
    np.testing.assert_allclose(data[:, 0], result.t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, 1:4], result.q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, -3:], result.u, rtol=1e-9, atol=1e-9)


def test_summary_is_json_with_nan_as_null():
    sc = tsmc.scenario("paper-3dof")
    result = simulate(sc, "theorem2", duration=1.0)  # shorter than the 2 s window start
    summary = result.summary()
    text = json.dumps(summary, allow_nan=False)
    back = json.loads(text)
    assert back["status"] == "ok"
    assert back["rms_error"] == [None, None, None]
    assert back["tv_per_s"] == [None, None, None]
    assert back["peak_abs_u"] == pytest.approx(result.peak_abs_u().tolist())
    assert back["final_Dhat"] == pytest.approx(result.final_dhat().tolist())
    assert back["singular_steps"] == 0
    assert back["guard_events"] is None
    windowed = simulate(sc, "theorem2", duration=2.5).summary()
    assert all(isinstance(x, float) for x in windowed["rms_error"])


# --- bad arguments --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "argument", "fragment"),
    [
        ({"duration": 0.0}, "duration", "expected a time > 0"),
        ({"duration": -1.0}, "duration", "got -1.0"),
        ({"duration": float("nan")}, "duration", "got nan"),
        ({"duration": float("inf")}, "duration", "got inf"),
        ({"control_rate": 0.0}, "control_rate", "expected a rate > 0 in Hz"),
        ({"control_rate": -100.0}, "control_rate", "got -100.0"),
        ({"control_rate": float("nan")}, "control_rate", "got nan"),
        ({"substeps": 0}, "substeps", "expected an integer >= 1, got 0"),
        ({"substeps": -2}, "substeps", "got -2"),
        ({"substeps": 1.5}, "substeps", "expected an integer >= 1, got 1.5"),
    ],
)
def test_bad_run_arguments_raise_invalid_input_naming_the_argument(kwargs, argument, fragment):
    sc = Scenario("bad", one_joint(0.1), duration=0.01)
    with pytest.raises(InvalidInputError, match=re.escape(fragment)) as info:
        simulate(sc, "theorem2", **kwargs)
    assert info.value.argument == argument
    assert str(info.value).startswith(f"{argument}: ")


@pytest.mark.parametrize(
    ("field", "value", "shapes"),
    [("q0", np.zeros(2), ("(1,)", "(2,)")), ("dq0", np.zeros(3), ("(1,)", "(3,)"))],
)
def test_initial_state_of_the_wrong_shape_is_refused_naming_it(field, value, shapes):
    sc = Scenario("bad", one_joint(0.1), duration=0.01, **{field: value})
    with pytest.raises(InvalidInputError) as info:
        simulate(sc, "theorem2")
    assert field in info.value.argument.split("/")
    for shape in shapes:
        assert shape in str(info.value)


def test_a_spring_on_a_robot_with_continuous_joints_is_refused():
    sc = Scenario("bad", "kinova", stiffness=np.ones(6), duration=0.01)
    with pytest.raises(InvalidInputError, match="without continuous joints") as info:
        simulate(sc, "theorem2")
    assert info.value.argument == "stiffness"


# --- a robot with continuous joints ---------------------------------------------------------


def test_kinova_with_continuous_joints_tracks_a_sinusoid_across_the_angle_wrap():
    robot = tsmc.load_robot("kinova")
    assert robot.nq == 9 and robot.nv == 6
    center = robot.neutral()
    # Mid-range for the bounded joints; continuous joints centred at 3 rad so that the
    # ±0.4 rad sinusoid crosses ±π (where cos/sin wraps).
    angles = np.array([3.0, 3.14, 3.14, 3.0, 3.14, 3.0])
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        theta = angles[joint.idx_v]
        if joint.nq == 2:
            center[joint.idx_q : joint.idx_q + 2] = (math.cos(theta), math.sin(theta))
        else:
            center[joint.idx_q] = theta
    reference = tsmc.JointSinusoid(robot.model, center, np.full(6, 0.4), 1.5)
    offset = np.full(6, 0.05)
    sc = Scenario(
        "kinova",
        robot,
        reference=reference,
        q0=pin.integrate(robot.model, reference(0.0)[0], offset),
        payload=Payload(0.5),
        duration=1.5,
        window_start=1.0,
    )
    result = simulate(sc, "theorem2")
    assert result.ok, result.message
    assert result.q.shape == (1500, 9) and result.e.shape == (1500, 6)
    np.testing.assert_allclose(np.abs(result.e[0]), 0.05, rtol=1e-9)  # e = q ⊖ qd, not q - qd
    # Measured max |e| over [1, 1.5] s: 5e-5 rad; the crossing of π is in the window.
    assert result.max_error().max() < 1e-3
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        if joint.nq == 2:
            cs = result.q[:, joint.idx_q : joint.idx_q + 2]
            np.testing.assert_allclose(np.hypot(cs[:, 0], cs[:, 1]), 1.0, atol=1e-9)
    angle1 = np.arctan2(result.q[:, 1], result.q[:, 0])
    assert angle1.max() > 3.0 and angle1.min() < -3.0  # joint 1 did wrap


# --- stiction under a load ----------------------------------------------------------------------


def loaded_run(plant: RK4Plant, q0, tau_act, steps: int, dt: float = 1e-3):
    """Integrate the plant from rest under the constant actuator torque ``tau_act``."""
    q, dq = np.array(q0, dtype=float), np.zeros(plant.model.nv)
    tau_act = np.asarray(tau_act, dtype=float)
    qs, dqs = [], []
    for k in range(steps):
        q, dq = plant.rk4(k * dt, q, dq, tau_act, dt, 1)
        qs.append(q.copy())
        dqs.append(dq.copy())
    return dt * np.arange(1, steps + 1), np.array(qs), np.array(dqs)


def load_on(how: str, inertia: float, load: float):
    """A joint of the given inertia, F_s = 0.5, at rest under ``load`` [N m]; (plant, q0, tau)."""
    if how == "gravity":
        # A pendulum about y, centre of mass l = 0.2 m out at angle q0 (axis -y, so that
        # gravity pulls q down: torque -m g l cos q0), its pivot inertia I_c + m l² = inertia.
        mass, l = 1.0, 0.2
        q0 = math.acos(load / (mass * G * l))
        robot = one_joint(inertia - mass * l**2, friction=0.5, axis="0 -1 0", com=f"{l} 0 0")
        return plant_of(robot), [q0], [0.0]
    robot = one_joint(inertia, friction=0.5)
    if how == "actuator":
        return plant_of(robot), [0.3], [load]
    return plant_of(robot, disturbance=lambda t, q, dq: np.array([load])), [0.3], [0.0]


LOADS = ["actuator", "disturbance", "gravity"]


@pytest.mark.parametrize("how", LOADS)
@pytest.mark.parametrize("inertia", [0.25, 4.0])
def test_a_joint_at_rest_under_a_load_below_its_stiction_keeps_zero_velocity_exactly(inertia, how):
    """|M_ii q̈| = 0.9 F_s: Coulomb friction holds it, q̇ = 0 and q unchanged, exactly.

    Regression: the held joint's q crept (0.9 µrad a step at I = 0.25), integrated from the
    RK4 stage velocities, which a load builds up because the first stage sees sgn(0) = 0.
    Also guards what a mutation run found unguarded: a zero-crossing test ``q̇_new q̇ < 0``
    (a joint exactly at rest never counts as crossing, so is never held) and a hold test on
    |q̈| instead of |M_ii q̈| (wrong for every inertia but 1).
    """
    plant, q0, tau = load_on(how, inertia, 0.9 * 0.5)
    M = pin.crba(plant.model, plant.data, np.array(q0))
    assert M[0, 0] == pytest.approx(inertia, rel=1e-12)
    _, q, dq = loaded_run(plant, q0, tau, 200)
    np.testing.assert_array_equal(dq, 0.0)
    np.testing.assert_array_equal(q, np.full_like(q, q0[0]))


@pytest.mark.parametrize("how", LOADS)
@pytest.mark.parametrize("inertia", [0.25, 4.0])
def test_a_joint_at_rest_under_a_load_above_its_stiction_breaks_away_at_the_net_rate(inertia, how):
    """|M_ii q̈| = 1.1 F_s: it slides, and once moving accelerates at (load - F_s)/I."""
    load = 1.1 * 0.5
    plant, q0, tau = load_on(how, inertia, load)
    t, _, dq = loaded_run(plant, q0, tau, 50)
    sign = -1.0 if how == "gravity" else 1.0  # gravity pulls the pendulum towards -q
    assert np.all(sign * dq[:, 0] > 0)
    if how != "gravity":  # a constant net force from the second step on: RK4 is exact
        np.testing.assert_allclose(
            dq[1:, 0] - dq[0, 0], (load - 0.5) / inertia * (t[1:] - t[0]), rtol=1e-9
        )
    else:  # the gravity torque changes with q; over the first 50 ms it is nearly constant
        assert -dq[-1, 0] == pytest.approx((load - 0.5) / inertia * t[-1], rel=0.05)


# --- substeps for stiff joints ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("inertia", "damping", "stiffness", "expected"),
    [
        (1e-3, 3.5, None, 2),  # dt c/I = 3.5: 1 step would put h λ past RK4's limit of 2.785
        (1e-3, 6.4, None, 4),  # dt c/I = 6.4: 3 steps give h λ = 2.13 > 2
        (2e-4, 4.2, None, 11),  # dt c/I = 21
        (0.1, 0.3, None, 1),  # not stiff: one step
        (1e-3, 0.0, 1e4, 2),  # a spring: ω = sqrt(K/I) = 3162 rad/s, dt ω = 3.16
    ],
)
def test_stable_substeps_is_the_fewest_rk4_steps_with_h_lambda_at_most_two(
    inertia, damping, stiffness, expected
):
    """The count is the smallest n with (dt/n) λ_max <= 2, and RK4 at that step is stable."""
    from tsmc.simulation.plants.steps import stable_substeps

    dt = 1e-3
    options = {} if stiffness is None else {"stiffness": np.array([stiffness])}
    plant = plant_of(one_joint(inertia, damping=damping), **options)
    rate = damping / inertia if stiffness is None else math.sqrt(stiffness / inertia)
    fewest = next(n for n in range(1, 100) if dt / n * rate <= 2.0)
    assert fewest == expected
    assert stable_substeps(plant, np.zeros(1), dt) == expected
    if stiffness is None:
        # A free decay at that count shrinks |q̇| every period (at one step fewer, the stiff
        # cases grow: RK4's amplification at h λ = 3.5 is 2.7).
        _, _, dq = free_run(plant, [0.0], [1.0], 0.02, dt, expected)
        assert np.all(np.diff(np.abs(np.concatenate([[1.0], dq[:, 0]]))) < 0)


MASSLESS_WRIST = Path(__file__).resolve().parent / "data" / "arm3_massless_wrist.urdf"


@pytest.mark.parametrize("substeps", [None, 2])
def test_a_singular_plant_is_a_clear_error_not_numpys(substeps):
    """Regression: simulate died with numpy's bare LinAlgError (stable_substeps inverted M).

    With ``substeps`` given (no inversion) it ran into NaN from pin.aba instead.
    """
    with pytest.warns(tsmc.TsmcWarning, match="Loaded anyway"):
        robot = tsmc.load_robot(MASSLESS_WRIST, allow_singular=True)
    sc = tsmc.robot_tracking(robot, duration=0.1)
    with pytest.raises(tsmc.SingularInertiaError, match=r"^the plant: .* singular at q0") as info:
        simulate(sc, "theorem2", substeps=substeps)
    assert info.value.joints == ("wrist_joint",) and info.value.links == ("wrist",)
    assert "simulate cannot integrate it" in str(info.value)


def test_a_payload_on_a_massless_link_gives_a_plant_simulate_can_run():
    """Only the plant's M matters to simulate: here a payload gives the wrist inertia."""
    with pytest.warns(tsmc.TsmcWarning):
        robot = tsmc.load_robot(MASSLESS_WRIST, allow_singular=True)
    sc = tsmc.robot_tracking(robot, duration=0.05).with_options(
        payload=Payload(0.2, "wrist_joint", (0.0, 0.0, 0.05))
    )
    result = simulate(sc, "theorem2")
    assert result.ok
    # The controller's model gives the wrist no inertia and no weight: only its URDF damping.
    np.testing.assert_allclose(result.tau[:, 2], 0.1 * result.dq[:, 2], rtol=1e-12, atol=1e-15)


@pytest.fixture(scope="module")
def short_result() -> SimulationResult:
    return simulate(tsmc.scenario("paper-3dof"), "smc", duration=0.05)


@pytest.mark.parametrize("writer", ["to_npz", "to_csv"])
def test_a_result_file_is_never_overwritten_unless_asked(tmp_path, short_result, writer):
    """Regression: to_npz and to_csv replaced an existing file silently (the CLI never does)."""
    path = tmp_path / ("run.npz" if writer == "to_npz" else "run.csv")
    path.write_text("an earlier run")
    with pytest.raises(tsmc.ResultFileError, match="exists: pass overwrite=True") as info:
        getattr(short_result, writer)(path)
    assert info.value.path == path and path.read_text() == "an earlier run"
    assert getattr(short_result, writer)(path, overwrite=True) == path
    assert path.read_text() != "an earlier run" if writer == "to_csv" else path.stat().st_size > 100


def test_to_npz_returns_the_file_it_wrote_with_the_suffix_numpy_adds(tmp_path, short_result):
    """Regression: to_npz('run') wrote run.npz and returned run, a file that does not exist."""
    path = short_result.to_npz(tmp_path / "run")
    assert path == tmp_path / "run.npz" and path.is_file()
    with pytest.raises(tsmc.ResultFileError, match="exists"):
        short_result.to_npz(tmp_path / "run")  # the same file, named without its suffix


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such file"),
        (b"not a zip file at all", "not a result saved by SimulationResult.to_npz"),
    ],
    ids=["missing", "corrupt"],
)
def test_reading_a_missing_or_corrupt_result_is_a_tsmc_error(tmp_path, content, message):
    path = tmp_path / "run.npz"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(tsmc.ResultFileError, match=message):
        SimulationResult.from_npz(path)


def test_writing_a_result_where_it_cannot_be_written_is_a_tsmc_error(tmp_path, short_result):
    with pytest.raises(tsmc.ResultFileError, match="cannot write"):
        short_result.to_csv(tmp_path / "missing" / "run.csv")


def test_a_joint_whose_damping_is_faster_than_the_period_warns_and_armature_silences_it():
    """docs/guarantees.md, the plant: I/c = 1e-4 s is shorter than the 1 ms period."""
    stiff = one_joint(1e-3, damping=10.0)
    with pytest.warns(tsmc.TsmcWarning, match=r"j1 \(100 µs\).*armature"):
        simulate(Scenario("stiff", stiff, duration=0.01, window_start=0.0), "computed_torque")
    fixed = tsmc.load_robot(stiff.urdf, armature=[0.1])  # I/c = 0.01 s
    with warnings.catch_warnings():
        warnings.simplefilter("error", tsmc.TsmcWarning)
        simulate(Scenario("fixed", fixed, duration=0.01, window_start=0.0), "computed_torque")


def test_an_empty_metric_window_is_said_before_the_run_not_found_as_nan_after():
    sc = tsmc.scenario("paper-3dof")  # window_start 2 s
    with pytest.warns(tsmc.TsmcWarning, match=r"window_start = 2 s is not before the run's end "
                                              r"\(1 s\): the metric window is empty"):  # fmt: skip
        short = simulate(sc, "smc", duration=1.0)
    assert np.isnan(short.max_error()).all()  # (what the warning says: no sample)
    with warnings.catch_warnings():
        warnings.simplefilter("error", tsmc.TsmcWarning)
        simulate(sc.with_options(window_start=0.5), "smc", duration=1.0)  # a window: silent
