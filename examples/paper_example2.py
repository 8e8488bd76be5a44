"""The paper's Example 2: the rotary inverted pendulum, as printed and in feasible variants.

Run: ``python examples/paper_example2.py [--duration 10]``. The literal case (track
0.5 sin t about upright from hanging) is not feasible and ends with a report; the variants
about the hanging position and about upright track. The arm is not controlled: its motion is
printed too.
"""

import argparse

import numpy as np

import tsmc


def main() -> None:
    """Run theorem2 on the three pendulum scenarios."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    for name in ("paper-pendulum", "paper-pendulum-hanging", "paper-pendulum-upright"):
        sc = tsmc.scenario(name)
        result = tsmc.simulate(sc, "theorem2", duration=args.duration)
        theta = result.q[:, 0]
        print(f"{name}: {result.status} — {result.message}")
        if result.ok:
            print(f"  max |alpha error| after 2 s: {np.max(result.max_error()):.4f} rad")
        print(
            f"  arm (uncontrolled): theta from {theta[0]:.2f} to {theta[-1]:.2f} rad; "
            f"singular steps: {int(result.singular.sum())}"
        )


if __name__ == "__main__":
    main()
