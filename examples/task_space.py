"""The panda's hand on a circle: a sliding-mode law on the tool's pose, in your own loop.

Run: ``python examples/task_space.py [--law theorem2] [--seconds 4]``.

``tsmc.TaskSpaceController`` runs a law of the paper on a frame task (``tsmc.FrameTask``): the
tool's position or pose, in ``LOCAL_WORLD_ALIGNED`` (the tool's origin, the world's axes). Here
example-robot-data's panda, its fingers locked, holds its hand's orientation while the hand
follows a circle of 0.1 m radius at 0.5 Hz in a horizontal plane; the posture of the seventh
degree of freedom is held in the null space. The "robot" is Pinocchio's forward dynamics of the
same model with a 1 kg payload the controller does not know (``pin.aba``, semi-implicit Euler at
10 kHz, the torque held over each 1 ms period): replace it with your simulator or your driver.

It prints the tool's largest position and orientation error over t >= 2 s, and the smallest
singular value of J (how far from a singularity the arm stayed). Expected with the defaults
(implicit + TDE, 1 kHz): below 1e-5 m and 1e-4 rad. ``--encoders`` gives the controller the
positions alone, on a 17-bit grid, and no velocity: the joint ESO observes it
(``estimator="eso"``, ω_o 60 rad/s); expected below 1e-4 m and 1e-3 rad.
"""

import argparse
import math

import numpy as np
import pinocchio as pin

import tsmc

READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])


def main() -> None:
    """Run the circle and print the tool's errors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="theorem2", choices=list(tsmc.LAWS))
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument(
        "--encoders", action="store_true", help="17-bit positions only: the joint ESO"
    )
    args = parser.parse_args()

    robot = tsmc.load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
    task = tsmc.FrameTask(robot, kind="pose")  # the default frame: panda_hand_tcp
    sensing = {"estimator": "tde"}
    if args.encoders:  # no velocity measured: the ESO observes it, per joint
        sensing = {"estimator": "eso", "eso_bandwidth": 60.0}
    count = 2 * math.pi / 2**17  # one count of a 17-bit encoder [rad]
    controller = tsmc.TaskSpaceController(
        robot, task, args.law, discretization="implicit", dt=1e-3, **sensing
    )
    start = task.placement(READY)

    def target(t: float):
        """The pose on the circle, its spatial velocity and acceleration (linear, angular)."""
        w, r = 2 * math.pi * 0.5, 0.1
        c, s = math.cos(w * t), math.sin(w * t)
        pose = pin.SE3(start.rotation, start.translation + r * np.array([c - 1, s, 0.0]))
        velocity = np.array([-r * w * s, r * w * c, 0.0, 0.0, 0.0, 0.0])
        acceleration = np.array([-r * w * w * c, -r * w * w * s, 0.0, 0.0, 0.0, 0.0])
        return pose, velocity, acceleration

    # the stand-in robot: the same model with a 1 kg payload 0.1 m beyond the flange
    plant = robot.model.copy()
    joint = plant.getJointId("panda_joint7")
    payload = pin.Inertia(1.0, np.array([0.0, 0.0, 0.1]), np.zeros((3, 3)))
    plant.inertias[joint] = plant.inertias[joint] + payload
    data = plant.createData()

    q, dq = READY.copy(), np.zeros(robot.nv)
    worst, sigma = np.zeros(6), math.inf
    for k in range(round(args.seconds / 1e-3)):
        t = k * 1e-3
        if args.encoders:  # the joints' angles on the encoders' grid, no velocity
            tau = controller.compute(np.round(q / count) * count, None, *target(t))
        else:
            tau = controller.compute(q, dq, *target(t))  # the joint torques of this period
        sigma = min(sigma, controller.state.sigma_min)
        for _ in range(10):  # 1 ms of the robot, the torque held
            dq = dq + 1e-4 * pin.aba(plant, data, q, dq, tau)
            q = pin.integrate(plant, q, 1e-4 * dq)
        if t + 1e-3 >= 2.0:
            worst = np.maximum(worst, np.abs(task.error(q, target(t + 1e-3)[0])))
    how = "17-bit encoders and the joint ESO" if args.encoders else "TDE"
    print(f"{args.law}, implicit + {how}, 1 kHz, panda_hand_tcp on a 0.1 m circle at 0.5 Hz:")
    print(f"  max |position error| over t >= 2 s: {worst[:3].max():.2e} m")
    print(f"  max |orientation error| over t >= 2 s: {worst[3:].max():.2e} rad")
    print(f"  smallest singular value of J: {sigma:.3f}")


if __name__ == "__main__":
    main()
