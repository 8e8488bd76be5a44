"""Regenerate docs/sensing.md and its figures: the controller on real sensors.

Run ``python docs/sensing.py`` (about five minutes on two cores). Every number in
docs/sensing.md comes from this script; edit the prose here, not in the generated file.
``--quick`` runs a reduced set on short durations into a scratch directory
(``tests/test_docs.py`` runs it, so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

import numpy as np
from generating import cell, g, run_all

import tsmc
from tsmc.simulation.scenarios import ENCODER_17_BIT

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # benchmarks/, for the compute() ratios

ESTIMATORS = {
    "none": {"estimator": None},
    "TDE, τ = 0": {"estimator": "tde", "tde_tau": 0.0},
    "TDE, τ = 1 ms": {"estimator": "tde", "tde_tau": 1e-3},
    "TDE, τ = 5 ms": {"estimator": "tde", "tde_tau": 5e-3},
    "TDE, τ = 20 ms": {"estimator": "tde", "tde_tau": 20e-3},
    "ESO-3, ω = 60": {"estimator": "eso", "eso_order": 3, "eso_bandwidth": 60.0},
    "ESO-3, ω = 130": {"estimator": "eso", "eso_order": 3, "eso_bandwidth": 130.0},
    "ESO-3, ω = 200": {"estimator": "eso", "eso_order": 3, "eso_bandwidth": 200.0},
    "ESO-4, ω = 60": {"estimator": "eso", "eso_bandwidth": 60.0},
    "ESO-4, ω = 130 (default)": {"estimator": "eso", "eso_bandwidth": 130.0},
    "ESO-4, ω = 200": {"estimator": "eso", "eso_bandwidth": 200.0},
    "Levant, L = 200 (default)": {"estimator": None, "velocity_filter": "levant"},
}
"""The estimators compared, each with the implicit law (ω_o in rad/s, L in rad/s²)."""

FAMILIES = {
    "TDE (τ = 0, 1, 5, 20 ms)": [k for k in ESTIMATORS if k.startswith("TDE")],
    "ESO-3 (ω = 60, 130, 200)": [k for k in ESTIMATORS if k.startswith("ESO-3")],
    "ESO-4 (ω = 60, 130, 200)": [k for k in ESTIMATORS if k.startswith("ESO-4")],
    "none": ["none"],
    "Levant": ["Levant, L = 200 (default)"],
}
"""The curves of the accuracy–smoothness plot: one per estimator, along its parameter."""

SENSORS = {
    "clean": {},
    "17-bit encoders + velocity sensor (σ = 1e-3)": {
        "encoder_resolution": ENCODER_17_BIT, "noise_dq": 1e-3, "seed": 0,
    },
    "17-bit encoders, velocity by difference": {
        "encoder_resolution": ENCODER_17_BIT, "velocity": "difference", "seed": 0,
    },
}  # fmt: skip
ROBOTS = {"paper-3dof": 10.0, "panda-tracking": 6.0}  # scenario: duration [s]
LAWS = {"barrier": {"eps": 0.02}, "theorem2": {}}
RATES = (500.0, 1000.0, 2000.0)
_JOB: dict = {}


def scenario_of(source: str) -> tsmc.Scenario:
    """A named scenario, or ``robot:NAME[:ARMATURE]`` (its default task)."""
    if source.startswith("robot:"):
        _, name, *armature = source.split(":")
        robot = tsmc.load_robot(name, armature=float(armature[0]) if armature else None)
        return tsmc.robot_tracking(robot)
    return tsmc.scenario(source)


def run(job: tuple) -> dict:
    """One run: (source, law, law gains, controller options, scenario fields, duration, rate)."""
    source, law, law_gains, options, fields, duration, rate = job
    sc = scenario_of(source)
    gains = {**sc.gains, law: {**sc.gains.get(law, {}), **law_gains}}
    options = {**sc.controller_options, "discretization": "implicit", **options}
    sc = sc.with_options(gains=gains, controller_options=options, **fields)
    if _JOB["quick"]:
        duration = min(duration, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tsmc.TsmcWarning)
        r = tsmc.simulate(sc, law, duration=duration, control_rate=rate)
    start = min(r.window_start, 0.5 * r.t[-1]) if len(r.t) else 0.0
    out = {"status": r.status, "t_end": float(r.t[-1]) if len(r.t) else 0.0}
    if r.ok:
        hf = r.hf_fraction(window_start=start)
        out.update(
            max_e=float(r.max_error(start).max()),
            hf=float(hf.max()),
            hf_joints=[float(x) for x in hf],
            measured=float(np.abs(r.e_measured - r.e)[r.t >= start].max()),
            guards=int(np.sum(r.guard_events)) if r.guard_events is not None else 0,
        )
    return out


# --- the experiments ------------------------------------------------------------------------


def grid_jobs(robots, estimators, rates) -> dict[tuple, tuple]:
    """Every estimator × sensors × rate × law on each robot."""
    return {
        (robot, law, name, sensor, rate): (
            robot, law, LAWS[law], ESTIMATORS[name], SENSORS[sensor], duration, rate,
        )
        for robot, duration in robots.items()
        for law in LAWS
        for name in estimators
        for sensor in SENSORS
        for rate in rates
    }  # fmt: skip


PER_JOINT = (50.0, 50.0, 50.0, 40.0, 50.0, 50.0, 80.0, 50.0, 50.0)
"""A per-joint ω_o on the panda: lower on joint4 (the noisiest torque), higher on joint7."""


def panda_jobs() -> dict[tuple, tuple]:
    """panda-tracking on positions alone: the barrier's ε and the ESO's ω_o, about the target."""
    difference = SENSORS["17-bit encoders, velocity by difference"]
    settings = [(eps, w) for eps in (0.02, 0.05) for w in (40.0, 48.0, 50.0, 60.0, 80.0)]
    settings.append((0.02, PER_JOINT))
    return {
        (eps, w): (
            "panda-tracking", "barrier", {"eps": eps}, {"estimator": "eso", "eso_bandwidth": w},
            difference, 6.0, 1000.0,
        )
        for eps, w in settings
    }  # fmt: skip


def front_jobs() -> dict[float, tuple]:
    """paper-3dof-encoders, barrier: the fourth-order ESO about TDE τ = 5 ms's HF."""
    encoders = SENSORS["17-bit encoders + velocity sensor (σ = 1e-3)"]
    return {
        w: (
            "paper-3dof", "barrier", LAWS["barrier"], {"estimator": "eso", "eso_bandwidth": w},
            encoders, 10.0, 1000.0,
        )
        for w in (140.0, 145.0, 150.0, 160.0)
    }  # fmt: skip


def z1_jobs() -> dict[tuple, tuple]:
    """The z1's default task, nominal: does an estimator add chattering where none is needed?

    With 0.01 kg m² of rotor inertia per joint (the issue's case: ``--armature 0.01``), and as
    its URDF has it (friction-dominated joints: the gripper's M/F_d is 320 µs).
    """
    cases = {
        "implicit alone": {"estimator": None},
        "implicit + TDE": {"estimator": "tde"},
        "implicit + ESO (default)": {"estimator": "eso"},
        "implicit + ESO, ω = 60": {"estimator": "eso", "eso_bandwidth": 60.0},
    }
    return {
        (model, name, rate): (source, "theorem2", {}, options, {}, 5.0, rate)
        for model, source in (("armature 0.01", "robot:z1:0.01"), ("its URDF", "robot:z1"))
        for name, options in cases.items()
        for rate in (250.0, 1000.0)
    }


def latency_table(quick: bool) -> dict:
    """compute() over one pin.rnea on the panda per estimator (benchmarks.latency.sensing)."""
    from benchmarks import latency

    number, repeat = (200, 3) if quick else (2000, 15)
    backend = "numba" if tsmc.control.step.available() else "python"
    return latency.sensing(number=number, repeat=repeat, backend=backend), backend


def main() -> None:
    """Run every experiment and write the report and its figures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where sensing.md goes")
    args = parser.parse_args()
    _JOB["quick"] = args.quick
    estimators = (
        ["none", "TDE, τ = 0", "ESO-4, ω = 130 (default)", "Levant, L = 200 (default)"]
        if args.quick
        else list(ESTIMATORS)
    )
    rates = (1000.0,) if args.quick else RATES
    groups = {
        "grid": grid_jobs(ROBOTS, estimators, rates),
        "panda": panda_jobs(),
        "front": front_jobs(),
        "z1": z1_jobs(),
    }
    if args.quick:
        groups["panda"] = dict(list(groups["panda"].items())[:2])
        groups["z1"] = dict(list(groups["z1"].items())[:2])
        groups["front"] = dict(list(groups["front"].items())[:1])
    jobs = [job for group in groups.values() for job in group.values()]
    results = iter(run_all(run, jobs, os.cpu_count() or 1))
    out = {name: {key: next(results) for key in group} for name, group in groups.items()}
    latency, backend = latency_table(args.quick)
    figures = args.out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    (args.out / "sensing.md").write_text(report(out, estimators, rates, latency, backend))
    save_figures(out["grid"], estimators, figures)
    print(f"wrote {args.out / 'sensing.md'} and {len(LAWS)} figures")


def report(out: dict, estimators, rates, latency: dict, backend: str) -> str:
    """The page, from the runs' figures."""
    grid = out["grid"]
    md = [
        "# On real sensors: encoders, a velocity by difference, and what estimates d\n\n",
        "_Generated by `python docs/sensing.py`; edit the prose there._\n\n",
        INTRO,
        "\n## Targets\n\n",
        targets(out, rates, latency),
        "\n## Every estimator on every sensor (1 kHz)\n\n",
        GRID_NOTES,
    ]
    for robot in ROBOTS:
        for law in LAWS:
            what = f"`{law}`" + (" (ε = 0.02)" if law == "barrier" else "")
            md.append(f"\n**{robot}**, {what}, implicit: max\\|e\\| [rad] / HF\n\n")
            md.append("| estimator | " + " | ".join(SENSORS) + " |\n")
            md.append("|---|" + "---|" * len(SENSORS) + "\n")
            for name in estimators:
                cells = " | ".join(cell(grid[robot, law, name, s, 1000.0]) for s in SENSORS)
                md.append(f"| {name} | {cells} |\n")
    if len(rates) > 1:
        md += ["\n## The control rate, on positions alone\n\n", RATE_NOTES]
        sensor = "17-bit encoders, velocity by difference"
        for robot in ROBOTS:
            for law in LAWS:
                md.append(f"\n**{robot}**, `{law}`, {sensor}: max\\|e\\| [rad] / HF\n\n")
                md.append("| estimator | " + " | ".join(f"{r:g} Hz" for r in rates) + " |\n")
                md.append("|---|" + "---|" * len(rates) + "\n")
                for name in estimators:
                    cells = " | ".join(cell(grid[robot, law, name, sensor, r]) for r in rates)
                    md.append(f"| {name} | {cells} |\n")
    md += ["\n## The accuracy–smoothness front\n\n", FRONT_NOTES]
    for law in LAWS:
        md.append(f"\n![the front of each estimator, {law}](figures/sensing_front_{law}.png)\n")
    md += ["\n## The panda on positions alone\n\n", PANDA_NOTES]
    md.append("| barrier ε | ESO-4 ω_o [rad/s] | max\\|e\\| [rad] | HF |\n|---|---|---|---|\n")
    for (eps, w), r in out["panda"].items():
        ok = r["status"] == "ok"
        width = f"{w:g}" if isinstance(w, float) else "per joint: " + ", ".join(f"{x:g}" for x in w)
        md.append(
            f"| {eps:g} | {width} | {g(r['max_e']) if ok else 'diverged'} | "
            f"{g(r['hf']) if ok else '—'} |\n"
        )
    md += ["\n## Where nothing needs estimating: the z1, nominal\n\n", Z1_NOTES]
    md.append("| z1, theorem2, default task | model | rate | max\\|e\\| [rad] | HF |\n")
    md.append("|---|---|---|---|---|\n")
    for (model, name, rate), r in out["z1"].items():
        md.append(f"| {name} | {model} | {rate:g} Hz | {cell(r).replace(' / ', ' | ')} |\n")
    md += ["\n## What it costs: compute() on the panda\n\n", cost_table(latency, backend)]
    md += ["\n## What none of them fixes\n\n", LIMITS]
    return "".join(md)


def targets(out: dict, rates, latency: dict) -> str:
    """The issue's targets, each with what was measured."""
    grid = out["grid"]
    diff, enc = (
        "17-bit encoders, velocity by difference",
        "17-bit encoders + velocity sensor (σ = 1e-3)",
    )
    lines = ["| target | measured | met |\n|---|---|---|\n"]

    def add(text: str, r: dict, ok: bool) -> None:
        lines.append(f"| {text} | {cell(r)} | {'yes' if ok else '**no**'} |\n")

    def within(r: dict, e: float, hf: float) -> bool:
        return r["status"] == "ok" and r["max_e"] <= e and r["hf"] <= hf

    eso = "ESO-4, ω = 130 (default)"
    for rate in (1000.0, 2000.0):
        if rate in rates:
            r = grid["paper-3dof", "barrier", eso, diff, rate]
            add(f"paper-3dof-positions, barrier ε = 0.02 + ESO, {rate:g} Hz: ≤ 1e-3 rad at HF ≤ "
                "1e-3", r, within(r, 1e-3, 1e-3))  # fmt: skip
    best = grid.get(("paper-3dof", "barrier", "TDE, τ = 5 ms", enc, 1000.0))
    if best is not None and best["status"] == "ok":
        # the ESO at TDE's HF or below: the most accurate of its settings that are that smooth
        smooth = [
            r for r in [*out["front"].values(), grid["paper-3dof", "barrier", eso, enc, 1000.0]]
            if r["status"] == "ok" and r["hf"] <= best["hf"]
        ]  # fmt: skip
        r = min(smooth, key=lambda r: r["max_e"]) if smooth else {"status": "none", "t_end": 0}
        add(
            f"paper-3dof-encoders, barrier: the ESO no worse than TDE τ = 5 ms ({cell(best)}) at "
            "equal HF (its best ω_o at that HF or below)", r,
            r["status"] == "ok" and r["max_e"] <= best["max_e"],
        )  # fmt: skip
    r = grid["panda-tracking", "barrier", eso, diff, 1000.0]
    add("panda-tracking, positions alone, barrier ε = 0.02 + ESO (default ω): ≤ 1e-3 rad, HF ≤ "
        "1e-3", r, within(r, 1e-3, 1e-3))  # fmt: skip
    panda = [r for r in out["panda"].values() if within(r, 1e-3, 1e-3)]
    lines.append(
        "| the same, the best ω_o and ε of the panda sweep below | "
        + (
            f"{len(panda)} of {len(out['panda'])} settings within both"
            if panda
            else "none within both"
        )
        + f" | {'yes' if panda else '**no**'} |\n"
    )
    z1 = out["z1"]
    for rate in (250.0, 1000.0):
        alone = z1.get(("armature 0.01", "implicit alone", rate))
        with_eso = z1.get(("armature 0.01", "implicit + ESO (default)", rate))
        if alone and with_eso and alone["status"] == with_eso["status"] == "ok":
            ok = with_eso["hf"] <= 2 * max(alone["hf"], 1e-12)
            verdict = "yes" if ok else "**no**"
            lines.append(
                f"| z1 nominal (armature 0.01), {rate:g} Hz: no chattering added (HF within 2× of "
                f"implicit alone, {g(alone['hf'])}) | HF {g(with_eso['hf'])} | {verdict} |\n"
            )
    eso_costs = [r.median for (_, name, _), r in latency.items() if "ESO" in name]
    worst = max(eso_costs)
    lines.append(
        f"| compute() with the ESO ≤ 4.5× one pin.rnea on the panda (numba) | at most "
        f"{worst:.2f}× (the cost table below) | {'yes' if worst <= 4.5 else '**no**'} |\n"
    )
    return "".join(lines) + TARGET_NOTES


def cost_table(latency: dict, backend: str) -> str:
    """compute() / rnea per estimator and call form."""
    lines = [
        f"Backend `{backend}`, the implicit law, median over rounds [10–90 %] of compute() over "
        "one `pin.rnea` timed side by side in this script's run (`benchmarks/latency.py`, "
        "`sensing`, which `python -m benchmarks` also runs). `q, None`: no velocity given.\n\n",
        "| estimator | call | `theorem2` | `barrier` |\n|---|---|---|---|\n",
    ]
    for name in dict.fromkeys(k[1] for k in latency):
        for form in ("q, dq", "q, None"):
            if ("theorem2", name, form) in latency:
                t2, barrier = latency["theorem2", name, form], latency["barrier", name, form]
                lines.append(f"| {name} | `{form}` | {t2.cell()} | {barrier.cell()} |\n")
    return "".join(lines) + COST_NOTES


def save_figures(grid: dict, estimators, figures: Path) -> None:
    """Per law: worst max|e| against HF at 1 kHz, one curve per estimator, per robot × sensors."""
    from matplotlib.figure import Figure

    for law in LAWS:
        fig = Figure(figsize=(13, 7.5), layout="constrained")
        axes = fig.subplots(len(ROBOTS), len(SENSORS))
        for row, robot in zip(axes, ROBOTS, strict=True):
            for ax, sensor in zip(row, SENSORS, strict=True):
                for i, (family, names) in enumerate(FAMILIES.items()):
                    points = [
                        (max(r["hf"], 1e-7), r["max_e"])
                        for name in names
                        if name in estimators
                        and (r := grid[robot, law, name, sensor, 1000.0])["status"] == "ok"
                    ]
                    if points:
                        x, y = zip(*points, strict=True)
                        ax.loglog(x, y, "o-", color=f"C{i}", label=family, markersize=5)
                short = {0: "clean", 1: "encoders + velocity sensor", 2: "by difference"}
                ax.set_title(f"{robot}, {short[list(SENSORS).index(sensor)]}", fontsize=9)
                ax.set_xlabel("HF fraction of u (worst joint; 1e-7 = none)", fontsize=8)
                ax.set_ylabel("max |e| over t ≥ 2 s [rad]", fontsize=8)
                ax.grid(True, which="both", alpha=0.3)
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside right center", fontsize=8)
        fig.suptitle(f"{law}{' ε = 0.02' if law == 'barrier' else ''}, implicit, 1 kHz: "
                     "each estimator along its parameter", fontsize=10)  # fmt: skip
        fig.savefig(figures / f"sensing_front_{law}.png", dpi=100)


INTRO = """\
A drive reports its joint's angle from an encoder, in whole counts (2π/2¹⁷ = 4.8e-5 rad for a
17-bit one), and most report the velocity as the difference of two readings one period apart
(`Scenario.velocity = "difference"`): one count per period is 0.048 rad/s at 1 kHz and 0.096
at 2 kHz. A controller that needs a clean q̇, and whose disturbance estimate differentiates s
once more (TDE: d̂ = (s_k − s_{k−1})/T + r), turns that into torque noise of order
count/T² — the faster it runs, the worse. This page measures every estimator tsmc has on
three sets of sensors, at three rates, on the paper's arm and the panda.

**The estimators** (`tsmc/control/estimators.py`, all inside the compiled step):

* **TDE** (`estimator="tde"`, `tde_tau=` its low-pass filter): exact to O(T²) on clean
  sensors, no tuning; it needs the measured velocity.
* **The extended-state observer** (`estimator="eso"`, `eso_bandwidth=` ω_o, `eso_order=`):
  per output, the error's double integrator ë = a + d with the commanded error acceleration
  a = v − q̈_d known (the command *applied*: held by a limit or in flight with a delay),
  observed from the measured error alone. States (e, ė, d) — order 3 — or (e, ė, d, ḋ) —
  order 4, a ramp disturbance. The exact discrete model, in current-estimator form (the
  sample corrects its own prediction before the command), with every pole of the
  estimation error at e^{−ω_o T}: stable for any ω_o T, its gains in closed form
  (`eso_gains`). The law uses ê and ė̂ in s and in its known terms, the actuation its
  velocity, and d̂ is fed forward as TDE's is. It needs no velocity:
  `controller.compute(q, None, qd, ...)`.
* **Levant's robust exact differentiator** (`velocity_filter="levant"`,
  `levant_lipschitz=` L ≥ |ë|): model-free, implicitly discretized (Mojallizadeh et al.,
  IJRNC 2021), feeding ė̂ to s; the error stays the measured one.

**Conventions.** Every run is the implicit law (`discretization="implicit"`), `barrier` with
ε = 0.02 or `theorem2`, each scenario's other gains. **max\\|e\\|** is the worst joint's
largest *true* error over t ≥ 2 s — the plant's q against q_d, not what the encoder or the
observer reports (`result.e`; the measured and estimated errors are `result.e_measured` and
`result.e_estimated`). **HF** is the worst joint's fraction of the torque's power above
50 Hz (chattering above 0.01). paper-3dof is 10 s of Example 1; panda-tracking is 6 s of its
task, payload and disturbance. The sensors: *clean* (the state as it is); *encoders* (17-bit
counts and a velocity sensor with white noise σ = 1e-3 rad/s, the scenario
paper-3dof-encoders); *by difference* (17-bit counts, the velocity their difference over one
period, no velocity sensor: the scenario paper-3dof-positions).
"""

TARGET_NOTES = """
What the misses are:

* **paper-3dof-encoders (a velocity sensor with σ = 1e-3).** TDE low-passed at τ = 5 ms uses
  that sensor, whose noise is twenty times below a difference's; the ESO ignores it and works
  from the counts alone. At equal HF it is about a fifth less accurate than tsmc's own TDE
  (the issue quotes TDE at 7.5e-4 rad, HF 1.1e-3, which the ESO matches; tsmc's TDE measures
  6.7e-4 at 1.0e-3 here). An observer that also takes the velocity measurement (a Kalman
  filter of the same model, its noise from the encoder's resolution and the sensor's σ) is
  what would close it: not built.
* **panda-tracking on positions alone with the default ω_o.** 130 rad/s is the paper's arm's
  best; on the panda it is accurate (1.3e-4 rad) but not smooth (HF 0.083). Its own front
  (the sweep below) passes the target only with an ω_o per joint.

The prototype the issue quotes measured, on paper-3dof-positions at 1 kHz, the fourth-order ESO
at ω_o = 150: barrier 7.6e-4 / HF 1.2e-3 and theorem2 2.3e-4 / 0.056; tsmc's at ω_o = 150
measures 7.1e-4 / 1.2e-3 and 2.3e-4 / 0.054, and the third order at ω_o = 100 4.1e-3 / 6.3e-5
(prototype 5.0e-3 / 1.1e-4). The default ω_o = 130 is where the barrier meets both bounds at
1 and 2 kHz with the widest margin.
"""

GRID_NOTES = """\
One table per robot and law; a cell is max\\|e\\| [rad] / HF. What to read in them:

* **Clean sensors: TDE is the better choice.** Its estimate is exact to O(T²) and needs no
  tuning; an ESO's is a filter of bandwidth ω_o, which lags a moving disturbance. On clean
  sensors TDE (τ = 0) is more accurate than the default ESO at the same negligible HF: 5.7×
  (paper-3dof, barrier), 23× (paper-3dof, `theorem2`), 4.7× (panda, `theorem2`); only on the
  panda's barrier are they level (1.1×), and there an ESO of ω_o = 200 passes it.
* **With a velocity sensor (σ = 1e-3) TDE's 1/T differentiation starts to chatter**; its
  low-pass filter trades that for lag. On the paper's arm the two fronts meet: the barrier
  with TDE τ = 5 ms and the ESO are within 15 % of each other at equal HF, and on `theorem2`
  TDE low-passed stays ahead (it uses the velocity sensor, the ESO does not). On the panda,
  whose inertia turns the estimate's noise into larger torques, the ESO's front is far below
  TDE's (barrier: the ESO at ω_o = 60 holds 6.3e-4 rad at HF 2.7e-3 where TDE's smoothest,
  τ = 20 ms, has 1.2e-3 at 0.032).
* **On a velocity by difference** TDE (every τ; τ = 0 diverges with the barrier), no
  estimator and the differentiator all chatter (HF 0.5–1); the ESO does not need the
  velocity at all, and its figures are those of the encoders' column.
* `theorem2`'s power term |s|^{m/n} has an infinite slope at s = 0: it amplifies whatever
  noise the estimate leaves near the surface, so its HF is higher than the barrier's at
  every ω_o; its accuracy is better.
"""

RATE_NOTES = """\
Today's TDE gets worse as the controller gets faster (one count per period is a larger
velocity at 2 kHz); the ESO's figures, at equal ω_o, do not: its poles are at e^{−ω_o T}, so
the same ω_o is the same filter whatever T, and the noise it passes is set by ω_o, not 1/T.
"""

FRONT_NOTES = """\
Each estimator's front, at 1 kHz: worst max\\|e\\| against HF, one curve per estimator along
its parameter (TDE's τ, the ESOs' ω_o; none and the differentiator are single points). Lower
left is better. On clean sensors every run is smooth (HF ≤ 1e-5) and TDE's curve is the lowest
on the paper's arm. By difference, TDE's curve sits
at HF 0.7–1 whatever τ, and the ESOs' lie two to three decades to the left of it; with a
velocity sensor on the paper's arm they meet TDE's low-passed curve. The fourth order's curve
lies below the third's: the ramp in its model removes the lag a third-order observer has on a
moving disturbance, for the same noise.
"""

PANDA_NOTES = """\
The panda carries its task's payload and disturbance and is heavier than the paper's arm:
the torque noise an estimate's noise makes is M(q) times larger, and one ω_o for every joint
has to serve both its most disturbed joint (joint7's error) and its noisiest torque
(joint4's HF). With the velocity by difference, the barrier with the fourth-order ESO swept
about the target (≤ 1e-3 rad at HF ≤ 1e-3): a single ω_o only grazes it (ε = 0.02: 1.0e-3 at
HF 9.7e-4 at ω_o = 48); an ω_o per joint (`eso_bandwidth=[...]`, lower on joint4, higher on
joint7) meets it with margin.
"""

Z1_NOTES = """\
The z1's default task is nominal (the model is the plant): there is nothing to estimate, and
TDE's 1/T differentiation adds chattering the law alone does not have. The issue's case is
the z1 with 0.01 kg m² of rotor inertia per joint (`load_robot("z1", armature=0.01)`,
`tsmc run --robot z1 --armature 0.01`); without it, the z1's URDF has friction-dominated
joints (the gripper's M/F_d is 320 µs, docs/hardware.md), where the viscous compensation
F_d·q̇ is taken at the *estimated* velocity, whose lag the damping amplifies:
"""

COST_NOTES = """
The ESO adds a few multiplications per output and one `exp` (its gains from ω_o T, computed per
step so that a varying `dt` is exact); the differentiator one `sqrt`. Both are well within the
issue's 4.5× one rnea.
"""

LIMITS = """\
* **Lag or noise, not both.** Every estimator here is a filter of the encoder's counts with
  a bandwidth (TDE's 1/τ, the ESO's ω_o): the quantisation noise it passes grows with the
  bandwidth, the lag it adds to a moving disturbance shrinks with it. The front each one
  reaches is that trade; the ESO moves it, no setting escapes it. 2e-4 rad at HF 1e-3 (the
  issue's "goal beyond") is not reached on paper-3dof by difference: the fourth-order ESO's
  front passes 4.4e-4 rad at HF 5e-3 (ω_o = 200) and 9e-4 at HF 6e-4 (ω_o = 130). A finer
  encoder, or a velocity sensor fused in the observer (a Kalman filter of the same model with
  both measurements), is what would move it further.
* **A model-free differentiator cannot beat √(L ε).** Levant's differentiator with L large
  enough for the reaching transient (paper-3dof's 5-rad start needs about 80 rad/s²) puts the
  encoder's count steps inside its sliding set, where its implicit step *is* the backward
  difference: on these arms it is the difference, and chatters as much. The ESO wins because
  it knows the command.
* **Friction-dominated joints.** Where the damping's time constant is below two periods (the
  z1 as its URDF has it), the ESO's velocity carries its lag into F_d·q̇̂, and the ESO does
  worse than TDE, which compensates from the measured velocity (the z1 table above): such a
  joint wants `viscous_from="reference"` or an armature in its model, whatever the estimator.
* **The quantisation error itself.** The true error cannot be held below a fraction of a count
  (4.8e-5 rad) by any estimator: the readings do not resolve it.
* **Model error in the ESO's input.** The ESO takes the commanded acceleration as applied on
  the nominal model; what the model gets wrong (payload, friction) is the d it estimates, and
  reaches the law with the observer's lag — as TDE's does with its one-period delay.
"""


if __name__ == "__main__":
    main()
