"""The paper's Example 1: the 3-DOF arm under the printed disturbance, every paper law.

Run: ``python examples/paper_example1.py [--duration 20] [--figures DIR]``. Simulates the
``paper-3dof`` scenario (gravity unknown to the controller, as in the paper), prints the
tracking error and chattering of each law of the paper, and optionally writes the figures
that correspond to the paper's Figs. 3-6.
"""

import argparse
from pathlib import Path

import numpy as np

import tsmc
from tsmc.plots import save_figures


def main() -> None:
    """Run every law of the paper on Example 1."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--figures", type=Path, help="write the figures of theorem2 here")
    args = parser.parse_args()
    sc = tsmc.scenario("paper-3dof")
    print(sc.description)
    print(f"{'law':18s} {'max|e| after 2 s [rad]':>24s} {'HF fraction':>12s}  final D^")
    for law in tsmc.PAPER_LAWS:
        result = tsmc.simulate(sc, law, duration=args.duration)
        dhat = result.final_dhat()
        print(
            f"{law:18s} {np.max(result.max_error()):24.4f} {result.hf_fraction_worst():12.2g}"
            f"  {np.round(dhat, 3) if dhat is not None else '-'}"
        )
        if args.figures and law == "theorem2":
            save_figures(result, args.figures)
    print("paper's final D^ (theorem 2): [0.4338, 0.9665, 0.4142]")


if __name__ == "__main__":
    main()
