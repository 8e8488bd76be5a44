"""Regenerate tests/data/runs_before_sensing.npz: runs with sensors, before issue 25.

Run from a checkout of 746af80 (the last commit before ``Scenario.velocity`` and the true
error in results): ``python tests/data/make_runs_before_sensing.py OUT.npz``. The cases (noisy
and quantised sensors, with a velocity sensor) are replayed by tests/test_sensing.py, which
asserts the same commands and the same measured error to the bit with ``velocity="sensor"``.
"""

from __future__ import annotations

import sys

import numpy as np

import tsmc

CASES = {
    "encoders-theorem2-implicit-tde": (
        "paper-3dof-encoders",
        "theorem2",
        {"discretization": "implicit", "estimator": "tde"},
    ),
    "noise-barrier": ("paper-3dof", "barrier", {}),
}
NOISE = {"noise-barrier": {"noise_q": 1e-4, "noise_dq": 1e-2, "seed": 5}}
DURATION = 0.3


def run(case: str) -> tsmc.SimulationResult:
    name, law, options = CASES[case]
    sc = tsmc.scenario(name).with_options(duration=DURATION, **NOISE.get(case, {}))
    return tsmc.simulate(sc, law, backend="python", **options)


if __name__ == "__main__":
    arrays = {}
    for case in CASES:
        result = run(case)
        arrays[f"{case}/u"], arrays[f"{case}/e"] = result.u, result.e
    np.savez_compressed(sys.argv[1], **arrays)
