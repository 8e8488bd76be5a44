"""Tune a law's gains for an arm with mismatch, then check them on draws the tuning never saw.

Run: ``python examples/tune_gains.py [--trials 40] [--law theorem2]`` (extra
``pin-tsmc[tune]``: ``python -m pip install "pin-tsmc[tune]"``).

``tsmc.tune`` asks Optuna for gains and runs each set as a small study: the same eight draws of
the panda's link masses (±20 %) for every trial, so that trials compare on the same arms. It
minimises the 95th percentile over the draws of the worst joint's max|e| under a chattering
bound (HF ≤ 0.05), for the explicit law without an estimator (the form that needs its gains
most). Then the tuned gains and panda-tracking's defaults run on sixteen fresh draws (another
seed): the held-out numbers are what to trust. The best gains come out ready to pass to
``tsmc.TSMCController``.

Expected with the defaults (40 trials, under a minute on two cores): the defaults chatter
(held-out HF near 1) at about 0.17 rad; the tuned gains keep HF within the bound at 2.5e-2
rad, 7 times better (60 trials in docs/tuning.md: 37 times).
"""

import argparse
import warnings

import numpy as np

import tsmc

SPACE = {
    "lam": (2.0, 30.0),  # a range
    "eta": ("log", 1e-4, 1.0),  # a range on a log scale
    "mu": ("log", 0.01, 10.0),
    "psi": ("log", 1e-3, 10.0),
    "m": [5, 7, 9],  # values: offered only in the (m, n) pairs the law accepts (m > n)
    "n": [3, 5, 7],
}
DRAWS = {"link_mass_scale": ("uniform", 0.8, 1.2)}
EXPLICIT = {"discretization": "explicit", "estimator": None}


def held_out(law: str, gains: dict, duration: float) -> tuple[float, float]:
    """p95 max|e| [rad] and p95 HF of ``gains`` on 16 fresh draws."""
    study = tsmc.sweep("panda-tracking", law, grid={k: [v] for k, v in gains.items()},
                       samples=16, perturb=DRAWS, seed=1000, duration=duration)  # fmt: skip
    runs = study.runs
    return np.percentile(runs["max_error"], 95), np.percentile(runs["hf_fraction"], 95)


def main() -> None:
    """Tune, then compare on held-out draws."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="theorem2", choices=["theorem2", "barrier"])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--duration", type=float, default=4.0)
    args = parser.parse_args()

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (each run's warnings are in its study's rows)
        tuning = tsmc.tune(
            "panda-tracking", args.law, SPACE,
            objective="max_error:p95", constraints={"hf_fraction": 0.05, "failures": 0},
            samples=8, perturb=DRAWS, trials=args.trials, duration=args.duration, **EXPLICIT,
        )  # fmt: skip
        if tuning.best is None:
            print("no trial met the constraints: more trials, or a looser bound")
            return
        defaults = tsmc.scenario("panda-tracking").gains_for(args.law)
        before = held_out(args.law, {**EXPLICIT, **defaults}, args.duration)
        after = held_out(args.law, {**EXPLICIT, **tuning.best}, args.duration)
    print(f"{args.law}, explicit, panda-tracking with ±20 % link masses, {args.trials} trials:")
    print(f"  held out, defaults: p95 max|e| {before[0]:.2e} rad, p95 HF {before[1]:.3f}")
    print(f"  held out, tuned:    p95 max|e| {after[0]:.2e} rad, p95 HF {after[1]:.3f}")
    print(f"  tuned / defaults:   {after[0] / before[0]:.3f}")
    gains = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                      for k, v in tuning.best.items())  # fmt: skip
    print(f"  tsmc.TSMCController(robot, {args.law!r}, {gains})")


if __name__ == "__main__":
    main()
