r"""The named scenarios: the paper's two examples as printed, their feasible variants, and arms.

``scenario(name)`` builds one; :data:`SCENARIOS` lists them. Each is a
:class:`tsmc.Scenario`, so any field can be changed with ``.with_options(...)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, TsmcWarning, UnknownScenarioError, warn
from ..robots.forces import JointSpring
from ..robots.reference import PAPER_PENDULUM
from ..robots.robot import Robot, load_robot
from .dofs import dof_name
from .scenario import Payload, Scenario
from .trajectories import JointSinusoid

__all__ = [
    "SCENARIOS",
    "UnknownScenarioError",
    "paper_disturbance",
    "robot_tracking",
    "scenario",
]


def paper_disturbance(t: float) -> float:
    r"""Example 1's disturbance torque [N m].

    .. math:: \tau_1(t) = 10(1 + \cos(0.5\pi t) + \sin 2t + \sin 1.5t + \sin 0.5\pi t)
    """
    return 10.0 * (
        1.0
        + math.cos(0.5 * math.pi * t)
        + math.sin(2 * t)
        + math.sin(1.5 * t)
        + math.sin(0.5 * math.pi * t)
    )


# Example 1's controller gains: μ, m, n, λ as printed; b, η, ψ, ε not printed (our choices,
# see docs/reproduction.md for the sensitivity to them).
PAPER_3DOF_GAINS = {
    "*": {"lam": 8.0, "mu": 0.4, "eta": 0.005, "m": 5, "n": 3, "b": 1, "psi": 0.3, "eps": 0.2},
    "theorem1": {"psi": 3.0},
    "smc": {"K": 30.0},
    "boundary_layer": {"K": 30.0},
}


def _paper_3dof() -> Scenario:
    robot = load_robot("mobayen2021_3dof")
    ones = np.ones(3)

    def disturbance(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        # Eq. 41 has +T0 on the left-hand side: on the plant it acts as -T0.
        return -paper_disturbance(t) * ones

    return Scenario(
        name="paper-3dof",
        robot=robot,
        reference=JointSinusoid(
            robot.model, np.array([1.0, -3.0, 0.0]), np.array([2.0, 2.0, 8.0]), 1.0
        ),
        q0=np.array([-2.0, -1.0, 5.0]),
        dq0=np.zeros(3),
        duration=20.0,
        known=frozenset({"coriolis", "friction"}),
        gains=PAPER_3DOF_GAINS,
        disturbance=disturbance,
        rated_limits=False,  # the paper states no actuator limits (the URDF's are placeholders)
        description=(
            "Example 1 of Mobayen et al. (2021) as printed: the 3-DOF arm with f_d = f_s = 5, "
            "the disturbance tau1(t) on every joint, q(0) = [-2, -1, 5], "
            "q_d = [2 sin t + 1, 2 sin t - 3, 8 sin t], gravity unknown to the controller."
        ),
    )


# A 17-bit absolute encoder: 2^17 counts per turn.
ENCODER_17_BIT = 2 * math.pi / 2**17


def _paper_3dof_encoders() -> Scenario:
    return _paper_3dof().with_options(
        name="paper-3dof-encoders",
        encoder_resolution=ENCODER_17_BIT,
        noise_dq=1e-3,
        seed=0,
        description=(
            "Example 1 (paper-3dof) measured as on a real arm: 17-bit encoders "
            "(2 pi / 2^17 = 4.8e-5 rad per count) quantise the measured angles, and the "
            "measured velocities carry white noise of 1e-3 rad/s (seed 0)."
        ),
    )


def _paper_3dof_positions() -> Scenario:
    return _paper_3dof().with_options(
        name="paper-3dof-positions",
        encoder_resolution=ENCODER_17_BIT,
        velocity="difference",
        seed=0,
        gains={**PAPER_3DOF_GAINS, "barrier": {"eps": 0.02}},
        controller_options={"discretization": "implicit", "estimator": "eso"},
        description=(
            "Example 1 (paper-3dof) on an arm with no velocity sensor: 17-bit encoders "
            "(4.8e-5 rad per count) and the velocity by difference of the readings over one "
            "period, as most drives report it (one count per period is 0.048 rad/s at 1 kHz). "
            "The controller estimates the velocity and the disturbance from the positions "
            "(implicit + ESO); the barrier's eps is 0.02 (docs/sensing.md)."
        ),
    )


# Eq. 42's stated x0 = [alpha, alpha_dot, theta, theta_dot] = [pi, -1, -4, 2],
# as q = [theta, alpha] and dq.
_PAPER_X0_Q = (-4.0, math.pi)
_PAPER_X0_DQ = (2.0, -1.0)
_PENDULUM_JOINTS = {"actuated": ("arm_joint",), "outputs": ("pendulum_joint",)}
# The paper gives no gains for Example 2: Example 1's mu, eta, m, n, b, psi; lam and eps ours.
_PENDULUM_GAINS = {"*": {"lam": 8.0, "mu": 0.4, "eta": 0.005, "psi": 0.3, "eps": 0.1}}


def _pendulum(
    name: str,
    center: float,
    amplitude: float,
    q0: tuple[float, float],
    dq0: tuple[float, float],
    description: str,
) -> Scenario:
    """Example 2's pendulum: alpha tracks ``center + amplitude sin t`` from ``(q0, dq0)``."""
    robot = load_robot("mobayen2021_pendulum")
    p = PAPER_PENDULUM
    spring = np.array([p.H_p, 0.0])  # eq. 42's H_p θ on the arm
    return Scenario(
        name=name,
        robot=robot,
        reference=JointSinusoid(
            robot.model, np.array([0.0, center]), np.array([0.0, amplitude]), 1.0
        ),
        q0=np.array(q0, dtype=float),
        dq0=np.array(dq0, dtype=float),
        duration=10.0,
        known=frozenset({"coriolis", "gravity", "friction"}),
        gains=_PENDULUM_GAINS,
        # The paper's controller knows eq. 42 whole, the arm spring included.
        controller_options={"known_forces": JointSpring(spring)},
        stiffness=spring,
        input_gain=np.array([p.I_p]),
        input_unit="V",
        rated_limits=False,  # the paper states no input limit (the URDF's is a placeholder)
        window_start=2.0,
        settle_tol=0.02,
        description=description,
        **_PENDULUM_JOINTS,
    )


def _paper_pendulum() -> Scenario:
    return _pendulum(
        "paper-pendulum",
        0.0,
        0.5,
        _PAPER_X0_Q,
        _PAPER_X0_DQ,
        "Example 2 as printed: alpha tracks 0.5 sin t about alpha = 0 (upright in eq. 42's "
        "convention) from alpha(0) = pi (hanging). Not feasible: see docs/reproduction.md.",
    )


def _pendulum_hanging() -> Scenario:
    return _pendulum(
        "paper-pendulum-hanging",
        math.pi,
        0.5,
        _PAPER_X0_Q,
        _PAPER_X0_DQ,
        "Example 2, feasible: alpha tracks pi + 0.5 sin t about the hanging position, from "
        "the paper's initial state.",
    )


def _pendulum_upright() -> Scenario:
    return _pendulum(
        "paper-pendulum-upright",
        0.0,
        0.05,
        (-4.0, 0.1),
        (0.0, 0.0),
        "Example 2, feasible: alpha tracks 0.05 sin t about upright, from rest at "
        "theta = -4, alpha = 0.1 (with the paper's theta_dot(0) = 2 the arm's zero dynamics "
        "escape even at this amplitude).",
    )


# A sinusoidal disturbance of about 1 % of each joint's effort limit [N m], W_i sin(2t + i)
# on arm joint i, none on the fingers; as W_i cos(i) sin 2t + W_i sin(i) cos 2t, so that a
# call is two scalar sines and two array operations (it runs at every integrator stage).
_PANDA_WOBBLE = np.r_[[1.0, 1.0, 1.0, 1.0, 0.15, 0.15, 0.15], 0.0, 0.0]
_PANDA_WOBBLE_SIN = _PANDA_WOBBLE * np.cos(np.arange(9))
_PANDA_WOBBLE_COS = _PANDA_WOBBLE * np.sin(np.arange(9))


def _panda_tracking() -> Scenario:
    robot = load_robot("panda")
    center = robot.neutral()
    center[:7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
    amplitude = np.zeros(robot.nv)
    amplitude[:7] = [0.4, 0.3, 0.4, 0.3, 0.5, 0.3, 0.5]
    omega = np.full(robot.nv, 1.0)
    omega[:7] = [1.0, 0.8, 1.2, 0.9, 1.5, 1.1, 1.3]
    rng = np.random.default_rng(3)
    phase = rng.uniform(0, 2 * math.pi, robot.nv)
    center[7:] = 0.02  # fingers half open, held

    def disturbance(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        tau = _PANDA_WOBBLE_SIN * math.sin(2.0 * t)
        tau += _PANDA_WOBBLE_COS * math.cos(2.0 * t)
        return tau

    reference = JointSinusoid(robot.model, center, amplitude, omega, phase)
    return Scenario(
        name="panda-tracking",
        robot=robot,
        reference=reference,
        q0=reference(0.0)[0] + np.r_[0.1, -0.1, 0.1, 0.1, -0.1, 0.1, 0.1, 0.0, 0.0],
        duration=10.0,
        # mu = 0.2 keeps every law's first reaching steps within the wrist's 12 N m (0.4: 1.3x
        # on panda_joint6); implicit + TDE is the discretization that tracks at 1 kHz: the
        # explicit laws chatter on the light wrist (HF 0.9) and lose 0.03-0.08 rad in bursts.
        gains={"*": {"lam": 10.0, "mu": 0.2, "eps": 0.3, "psi": 1.0}},
        controller_options={"discretization": "implicit", "estimator": "tde"},
        disturbance=disturbance,
        payload=Payload(1.0, "panda_joint7", (0.0, 0.0, 0.1)),
        description=(
            "A joint-space sinusoid on the Franka Panda under its URDF friction, a 1 kg payload "
            "the controller does not know, and a sinusoidal disturbance of ~1 % of the effort "
            "limits: Remark 2's model-generic case. Controlled implicit + TDE (every law tracks "
            "within the limits); --discretization explicit --estimator none for the laws as "
            "the paper samples them (they chatter on the light wrist and do not track)."
        ),
    )


# Franka's published limits (FCI documentation, "Robot and interface specifications"): joint
# torque 87 N m on joints 1-4 and 12 N m on joints 5-7 (the URDF's effort limits), torque rate
# 1000 N m/s on every joint (1 N m per 1 ms period: the FCI rejects a command beyond it). The
# two finger joints are the gripper's, which the FCI does not rate-limit: inf.
PANDA_RATE_LIMIT = (*(1000.0,) * 7, math.inf, math.inf)
"""The panda's torque-rate limit per joint [N m/s] (``panda-hardware``): Franka's, fingers none."""


def _panda_hardware() -> Scenario:
    rate = np.array(PANDA_RATE_LIMIT)
    tracking = _panda_tracking()
    return tracking.with_options(
        name="panda-hardware",
        control_rate=1000.0,
        delay=1,
        torque_limit=True,
        rate_limit=rate,
        # The barrier's gain vanishes at s = 0 (about |s|/ε after its switch), so its error
        # under TDE's residual grows with ε: ε = 0.3 (panda-tracking's, 2.2e-3 rad there) is
        # a limit cycle of rate-limited demands here (58 rad); from 0.05 to 0.002 it tracks
        # (1e-3 to 7.6e-5 rad), 0.001 cycles. 0.02 (4.2e-4 rad) is the middle of that range:
        # at 0.003 (9.5e-5) it cycles with no delay, two periods or at 500 Hz (docs/hardware.md).
        gains={**tracking.gains, "barrier": {"eps": 0.02}},
        controller_options={
            "discretization": "implicit",
            "estimator": "tde",
            "delay": 1,
            "rate_limit": rate.copy(),
            "saturate": True,
        },
        description=(
            "panda-tracking (the same sinusoid, 1 kg payload and disturbance) on drives as "
            "Franka's: at 1 kHz, one period of computation delay (the torque computed from "
            "the sample at t_k is applied from t_k+1), torques clipped at the effort limits "
            "(87 N m on joints 1-4, 12 N m on joints 5-7) and their rate at 1000 N m/s on the "
            "7 arm joints (none on the fingers): Franka's published joint torque and "
            "torque-rate limits (FCI documentation, 'Robot and interface specifications'). "
            "The controller (implicit + TDE) compensates the delay and keeps its commands "
            "within both limits (delay=1, rate_limit, saturate=True)."
        ),
    )


def robot_tracking(
    robot: str | Robot,
    duration: float = 10.0,
    *,
    initial_error: float = 0.0,
    effort_share: float = 0.5,
) -> Scenario:
    """A default tracking task for any fixed-base robot: a joint-space sinusoid within its limits.

    Each joint swings by up to 0.3 rad (a quarter of its range if that is smaller) about the
    middle of its range (about 0 for continuous or very wide joints) or, if gravity loads it
    less there, about the neutral configuration, at a frequency of its
    own between 0.6 and 1.4 rad/s. The plant has the URDF's friction and clips the actuator
    torques at the URDF's effort limits, as real drives do; the controller knows the whole
    model (Coriolis, gravity, friction), with Coulomb friction fed forward from the reference
    velocity, and the law's default gains with λ = 10.

    The task respects the robot's effort limits rather than the paper's gains being tuned to
    it: the run starts on the reference (no reaching transient, whose torque the paper's
    reaching gains scale with the initial error, not with the robot), and a joint whose
    reference would need more than ``effort_share`` of its effort limit (inverse dynamics
    with the URDF friction, over one period of the slowest joint) swings less, down to being
    held still; the rest of the limit is left for the feedback. What was chosen is in the
    scenario's description. A joint that cannot even be held within its limit is warned
    about (:class:`tsmc.TsmcWarning`).

    Args:
        robot: anything :func:`tsmc.load_robot` accepts.
        duration: simulated time [s].
        initial_error: start this far off the reference on every swinging joint [rad, or m
            for a prismatic joint] (a reaching phase; its torque is not checked).
        effort_share: the share of each effort limit the reference may use, in (0, 1].
    """
    if not (isinstance(effort_share, int | float) and 0 < effort_share <= 1):
        raise InvalidInputError("effort_share", f"expected a share in (0, 1], got {effort_share!r}")
    if not (isinstance(initial_error, int | float) and math.isfinite(initial_error)):
        raise InvalidInputError("initial_error", f"expected a finite number, got {initial_error!r}")
    robot = load_robot(robot)
    model = robot.model
    center = robot.neutral()
    amplitude = np.zeros(robot.nv)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        iq, iv = joint.idx_q, joint.idx_v
        if joint.nq == joint.nv:
            lo = model.lowerPositionLimit[iq : iq + joint.nq]
            hi = model.upperPositionLimit[iq : iq + joint.nq]
            with np.errstate(invalid="ignore", over="ignore"):  # (an unlimited joint: ±inf)
                wide = ~np.isfinite(hi - lo) | (hi - lo > 2 * math.pi)
                center[iq : iq + joint.nq] = np.where(wide, 0.0, (lo + hi) / 2)
                amplitude[iv : iv + joint.nv] = np.where(wide, 0.3, np.minimum(0.3, (hi - lo) / 4))
        else:
            amplitude[iv : iv + joint.nv] = 0.3
    middle = center
    center = _lighter_center(robot, middle, amplitude)
    about = "mid-range" if center is middle else "the neutral configuration (less gravity load)"
    omega = np.linspace(0.6, 1.4, robot.nv)
    full = amplitude.copy()
    amplitude, need = _within_effort(robot, center, amplitude, omega, effort_share)
    reference = JointSinusoid(model, center, amplitude, omega)
    q0 = pin.integrate(model, reference(0.0)[0], np.where(amplitude > 0, initial_error, 0.0))
    reduced = [
        f"{dof_name(model, i)} {amplitude[i]:.2g} of {full[i]:.2g}"
        for i in range(robot.nv)
        if amplitude[i] < full[i]
    ]
    chosen = (
        f"A default joint-space tracking task on {robot.name}: sinusoids of up to 0.3 rad "
        f"about {about}, "
        + (f"{initial_error:g} initial error" if initial_error else "starting on the reference")
        + ", URDF friction, model fully known, torques clipped at the effort limits. "
    )
    if robot.effort_limit.size and np.any(np.isfinite(need)):
        chosen += f"The reference uses at most {effort_share:.0%} of each effort limit" + (
            f" (amplitudes reduced: {', '.join(reduced)})." if reduced else "."
        )
    return Scenario(
        name=f"{robot.name}-tracking",
        robot=robot,
        reference=reference,
        q0=q0,
        duration=duration,
        gains={"*": {"lam": 10.0}},
        # Sampled sgn(q̇) chatters at velocity reversals on light joints: feed Coulomb
        # friction forward from the reference (see TSMCController's coulomb_from).
        controller_options={"coulomb_from": "reference"},
        torque_limit=True,
        description=chosen,
    )


def _lighter_center(robot: Robot, middle: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
    """Mid-range, or the neutral configuration if gravity loads it less.

    The load is the largest gravity torque over the effort limit; an arm whose mid-range
    posture holds its links out horizontally (the Talos arm) hangs at neutral instead. The
    neutral centre is moved inside each joint's range by its amplitude, so that the swing
    stays within the limits (the panda's joint 4 has its neutral 0 outside [-3.07, -0.07]).
    """
    model = robot.model
    limit = robot.effort_limit
    limited = np.isfinite(limit) & (limit > 0)
    if not limited.any():
        return middle
    neutral = robot.neutral()
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != joint.nv:  # a continuous joint has no range
            continue
        iq, iv = joint.idx_q, joint.idx_v
        lo = model.lowerPositionLimit[iq : iq + joint.nq] + amplitude[iv : iv + joint.nv]
        hi = model.upperPositionLimit[iq : iq + joint.nq] - amplitude[iv : iv + joint.nv]
        mid = middle[iq : iq + joint.nq]
        neutral[iq : iq + joint.nq] = np.where(
            lo <= hi, np.clip(neutral[iq : iq + joint.nq], lo, hi), mid
        )
    data = model.createData()

    def load(q: np.ndarray) -> float:
        gravity = np.abs(pin.computeGeneralizedGravity(model, data, q))
        return float(np.max(gravity[limited] / limit[limited]))

    return neutral if load(neutral) < load(middle) else middle


def _within_effort(
    robot: Robot, center: np.ndarray, amplitude: np.ndarray, omega: np.ndarray, share: float
) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes (shrunk where needed) whose reference needs at most ``share`` of each limit.

    Returns the amplitudes and, per joint, the largest torque the reference then needs over
    its limit (NaN for joints without a limit). A joint over its share swings 0.7 times less
    per round, and is held still once below 1 % of its amplitude.
    """
    model = robot.model
    data = model.createData()
    limit = robot.effort_limit
    limited = np.isfinite(limit) & (limit > 0)
    period = 2 * math.pi / float(np.min(omega))
    times = np.linspace(0.0, period, 97)
    amplitude = amplitude.copy()
    floor = 0.01 * amplitude
    for _ in range(30):
        reference = JointSinusoid(model, center, amplitude, omega)
        need = np.zeros(robot.nv)
        for t in times:
            qd, dqd, ddqd = reference(float(t))
            tau = pin.rnea(model, data, qd, dqd, ddqd) + robot.damping * dqd
            tau += robot.friction * np.sign(dqd)
            np.maximum(need, np.abs(tau), out=need)
        over = limited & (need > share * np.where(limited, limit, 1.0)) & (amplitude > 0)
        if not over.any():
            break
        amplitude[over] *= 0.7
        amplitude[over & (amplitude < floor)] = 0.0
    ratio = np.where(limited, need / np.where(limited, limit, 1.0), np.nan)
    held = limited & (ratio > 1.0)
    if held.any():
        names = ", ".join(
            f"{dof_name(model, i)} ({need[i]:.3g} of {limit[i]:.3g})" for i in np.flatnonzero(held)
        )
        warn(
            f"{robot.name} cannot hold its posture within its effort limits while the others "
            f"swing: {names} [N m or N]; the default task will not be within the limits",
            TsmcWarning,
        )
    return amplitude, ratio


SCENARIOS: dict[str, Callable[[], Scenario]] = {
    "paper-3dof": _paper_3dof,
    "paper-3dof-encoders": _paper_3dof_encoders,
    "paper-3dof-positions": _paper_3dof_positions,
    "paper-pendulum": _paper_pendulum,
    "paper-pendulum-hanging": _pendulum_hanging,
    "paper-pendulum-upright": _pendulum_upright,
    "panda-tracking": _panda_tracking,
    "panda-hardware": _panda_hardware,
    "panda-cartesian": lambda: _task_scenarios().panda_cartesian(),
}
"""Every named scenario, by name: a function that builds it."""


def _task_scenarios():
    """:mod:`tsmc.simulation.task_scenarios` (imported when used: it imports this module)."""
    from . import task_scenarios

    return task_scenarios


def scenario(name: str) -> Scenario:
    """The scenario called ``name`` (see :data:`SCENARIOS`).

    Raises:
        UnknownScenarioError: no such scenario (the message lists them).
    """
    build = SCENARIOS.get(name)
    if build is None:
        raise UnknownScenarioError(name, SCENARIOS)
    return build()
