"""Quick start: a terminal sliding mode controller on an example-robot-data arm.

Run: ``python examples/quickstart.py``. Loads the Franka Panda, builds the paper's barrier
law (Remark 3) with default gains, and computes the joint torques for a measured state and a
reference — the call you make in your own control loop.
"""

import numpy as np

import tsmc


def main() -> None:
    """Print the torques of one control step on the panda."""
    robot = tsmc.load_robot("panda")
    controller = tsmc.TSMCController(robot.model)  # law="barrier", default gains
    q = robot.neutral()
    qd = q.copy()
    qd[:7] += 0.05  # the reference is 0.05 rad away on every arm joint
    dq = np.zeros(robot.nv)
    tau = controller.compute(q, dq, qd)
    np.set_printoptions(precision=3, suppress=True)
    print(f"{robot.name}: nq={robot.nq}, nv={robot.nv}, law={controller.law_name}")
    print("tau [N m] =", tau)
    print("s =", controller.state.s)


if __name__ == "__main__":
    main()
