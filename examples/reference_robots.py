"""Load the paper's two reference robots and print their inertia matrix M(q) at q = 0.

Run: ``python examples/reference_robots.py``. The same :func:`tsmc.load_robot` call takes a
URDF path, a URDF string, an example-robot-data name (``"panda"``) or a ``pin.Model``.
"""

import numpy as np
import pinocchio as pin

import tsmc


def main() -> None:
    """Print both reference robots and their M(0)."""
    np.set_printoptions(precision=4, suppress=True)
    for name in tsmc.REFERENCE_ROBOTS:
        robot = tsmc.load_robot(name)
        q = robot.neutral()
        M = pin.crba(robot.model, robot.data(), q)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        print(robot)
        print(f"  viscous {robot.damping}, Coulomb {robot.friction}, effort {robot.effort_limit}")
        print(f"  M(q = 0) [kg m²] =\n{M}\n")


if __name__ == "__main__":
    main()
