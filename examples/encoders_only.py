"""An arm with no velocity sensor: encoder counts in, torques out, in your own loop.

Run: ``python examples/encoders_only.py [--robot panda] [--seconds 2] [--rate 1000]``.

Most drives report the joint angle in whole encoder counts and no velocity (or the difference
of two counts). This loop is the shape of a controller for them: each tick it reads the
counts, calls ``compute(q_counts, None, qd, dqd, ddqd)`` — no velocity — and sends the
torques. The extended-state observer (``estimator="eso"``) estimates the error, its velocity
and the disturbance from the counts and the commands it sent. Beside it, for comparison, the
same law with time-delay estimation (low-passed at τ = 5 ms, its best here) fed the velocity
by difference of the counts, what a controller that needs q̇ gets from such a drive.

The "robot" is Pinocchio's forward dynamics of the same model with an unknown 1 kg payload
on the last link (replace ``read_counts``/``send_torques`` with your driver); the error
printed is the true one, the robot's angle against the reference, not the counts'. On the
panda at 1 kHz: the ESO 6.7e-4 rad with a torque that moves 390 N m/s on average; TDE on the
difference 8.3e-4 rad, its torque chattering at 5.7e4 N m/s, 150 times as much.
"""

import argparse

import numpy as np
import pinocchio as pin

import tsmc

COUNT = 2 * np.pi / 2**17  # a 17-bit encoder [rad]


def is_revolute(model: pin.Model, joint: int) -> bool:
    """Whether the model's joint ``joint`` is a revolute one (about any axis)."""
    return model.joints[joint].shortname().startswith("JointModelR")


class Robot:
    """Stand-in for the hardware: the model's dynamics with a payload the controller lacks."""

    def __init__(self, model: pin.Model, q0: np.ndarray, substeps: int = 10) -> None:
        self.model = model.copy()
        # the payload on the last revolute joint's body (a hand's fingers stay as they are)
        last = max(j for j in range(1, model.njoints) if is_revolute(model, j))
        self.model.inertias[last] = self.model.inertias[last] + pin.Inertia.FromSphere(1.0, 0.02)
        self.data = self.model.createData()
        self.q, self.dq, self.substeps = q0.copy(), np.zeros(model.nv), substeps

    def read_counts(self) -> np.ndarray:
        """The encoders: the angle rounded to whole counts."""
        return np.round(self.q / COUNT) * COUNT

    def send_torques(self, tau: np.ndarray, period: float) -> None:
        """Hold ``tau`` over one period (semi-implicit Euler substeps of the true dynamics)."""
        h = period / self.substeps
        for _ in range(self.substeps):
            ddq = pin.aba(self.model, self.data, self.q, self.dq, tau)
            self.dq = self.dq + h * ddq
            self.q = pin.integrate(self.model, self.q, h * self.dq)


def run(robot_name: str, seconds: float, rate: float, estimator: str) -> tuple[float, float]:
    """One loop: the largest true error over the last half [rad] and the torque's TV [N m/s]."""
    model = tsmc.load_robot(robot_name).model
    q0 = pin.neutral(model)
    arm = Robot(model, q0)
    dt = 1.0 / rate
    # TDE with its best low-pass on such sensors (docs/sensing.md; unfiltered it diverges)
    options = {"estimator": "eso"} if estimator == "eso" else {"estimator": "tde", "tde_tau": 5e-3}
    controller = tsmc.TSMCController(
        robot_name, "barrier", discretization="implicit", dt=dt, eps=0.02, **options
    )
    # 0.3 rad on every revolute joint (a gripper's fingers hold still)
    revolute = [is_revolute(model, j) for j in range(1, model.njoints)]
    amplitude, w = 0.3 * np.array(revolute, dtype=float), 2.0
    errors, tv = [], 0.0
    last_counts, last_tau = None, None
    for k in range(round(seconds * rate)):
        t = k * dt
        qd = q0 + amplitude * np.sin(w * t)
        dqd = amplitude * w * np.cos(w * t)
        ddqd = -amplitude * w * w * np.sin(w * t)
        counts = arm.read_counts()
        if estimator == "eso":
            tau = controller.compute(counts, None, qd, dqd, ddqd, dt)  # no velocity
        else:  # the velocity by difference of the counts, as such a drive reports it
            velocity = np.zeros(model.nv) if last_counts is None else (counts - last_counts) / dt
            tau = controller.compute(counts, velocity, qd, dqd, ddqd, dt)
        last_counts = counts
        if last_tau is not None and t >= seconds / 2:
            tv += np.abs(tau - last_tau).max()
        last_tau = tau
        arm.send_torques(tau, dt)
        if t >= seconds / 2:
            errors.append(np.abs(arm.q - qd).max())  # the true error, not the counts'
    return float(max(errors)), tv / (seconds / 2)


def main() -> None:
    """Both loops, side by side."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--rate", type=float, default=1000.0)
    args = parser.parse_args()
    print(f"{args.robot}, 17-bit encoders, no velocity sensor, {args.rate:g} Hz, 1 kg payload")
    for name, label in (("eso", "ESO on the counts alone"), ("tde", "TDE on their difference")):
        try:
            error, tv = run(args.robot, args.seconds, args.rate, name)
        except tsmc.TsmcError as exc:  # the arm's state went non-finite: it diverged
            print(f"{label:<26} diverged ({exc})")
            continue
        print(f"{label:<26} max|e| over the last half: {error:.2e} rad, torque TV {tv:.3g} N m/s")


if __name__ == "__main__":
    main()
