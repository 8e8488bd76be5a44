"""Regenerate docs/hardware.md: the controller on real drives — delay, limits, windup, friction.

Run ``python docs/hardware.py`` (about ten minutes on two cores). Every number in
docs/hardware.md comes from this script; edit the prose here, not in the generated file.
``--quick`` runs a reduced set on short durations into a scratch directory
(``tests/test_docs.py`` runs it, so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import math
import os
import warnings
from pathlib import Path

import numpy as np
from generating import cell, g, run_all

import tsmc

HERE = Path(__file__).resolve().parent
IMPLICIT_TDE = {"discretization": "implicit", "estimator": "tde"}
UNAWARE = {"delay": 0, "rate_limit": None, "saturate": False}  # a controller told of no drives
PAPER_RATE = 2e4  # N m/s on the paper's arm: 20 N m per 1 ms period (its torques are ~700 N m)
_JOB: dict = {}


def scenario_of(source: str) -> tsmc.Scenario:
    """``paper-3dof`` (a named scenario), or ``robot:NAME[:initial error]`` (its default task)."""
    if not source.startswith("robot:"):
        return tsmc.scenario(source)
    _, name, *error = source.split(":")
    return tsmc.robot_tracking(name, initial_error=float(error[0]) if error else 0.0)


def run(job: tuple) -> dict:
    """One run: (source, law, controller options, scenario fields, duration, rate) → figures."""
    source, law, options, fields, duration, rate = job
    sc = scenario_of(source)
    sc = sc.with_options(controller_options={**sc.controller_options, **options}, **fields)
    if _JOB["quick"]:
        duration = min(duration or sc.duration, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tsmc.TsmcWarning)
        r = tsmc.simulate(sc, law, duration=duration, control_rate=rate)
    start = min(r.window_start, 0.5 * r.t[-1]) if len(r.t) else 0.0
    out = {"status": r.status, "message": r.message, "t_end": float(r.t[-1]) if len(r.t) else 0}
    if r.ok:
        limit = np.asarray(r.input_limit, dtype=float)
        clipped = np.abs(r.u) >= limit * (1 - 1e-12) if limit.size else np.zeros_like(r.u, bool)
        far = np.abs(r.e).max(axis=1) > 0.01
        out.update(
            max_e=float(r.max_error(start).max()),
            worst=r.output_names[int(np.argmax(r.max_error(start)))],
            hf=float(r.hf_fraction_worst(start)),
            u_ratio=float(np.nanmax(r.limit_ratio())) if limit.size else math.nan,
            du_ratio=float(np.nanmax(r.rate_ratio())) if len(r.rate_limit) else math.nan,
            peak_rate=float(np.abs(np.diff(r.u, axis=0)).max() * r.control_rate),
            held=int(clipped.any(axis=1).sum()),
            settled=_settled(r.t, far),
            verdict=r.verdict_label(),
            guards=int(np.sum(r.guard_events)) if r.guard_events is not None else 0,
        )
    return out


def _settled(t: np.ndarray, far: np.ndarray) -> float:
    """The first time after which the error stays within 0.01 rad (nan: it never does)."""
    if not far.any():
        return 0.0
    last = int(np.nonzero(far)[0].max())
    return float(t[last + 1]) if last + 1 < len(t) else math.nan


def row(label: str, r: dict, *extra: str) -> str:
    """A table row: the label, then max|e| [rad], HF, peak rate, the verdict, extras."""
    if r["status"] != "ok":
        return f"| {label} | diverged at {r['t_end']:.3g} s |" + " |" * (3 + len(extra)) + "\n"
    cells = [g(r["max_e"]), g(r["hf"]), g(r["peak_rate"]), r["verdict"], *extra]
    return f"| {label} | " + " | ".join(cells) + " |\n"


# --- the experiments ------------------------------------------------------------------------


def delay_jobs() -> dict[str, tuple]:
    """The paper's arm with one period of delay, uncompensated and compensated."""
    jobs = {}
    for rate in (500.0, 1000.0):
        jobs[f"explicit theorem2, uncompensated, {rate:g} Hz"] = (
            "paper-3dof",
            "theorem2",
            {},
            {"delay": 1},
            20.0,
            rate,
        )
        jobs[f"implicit + TDE, uncompensated (delay=0), {rate:g} Hz"] = (
            "paper-3dof",
            "theorem2",
            IMPLICIT_TDE,
            {"delay": 1},
            20.0,
            rate,
        )
        jobs[f"implicit + TDE, delay=1, {rate:g} Hz"] = (
            "paper-3dof",
            "theorem2",
            {**IMPLICIT_TDE, "delay": 1},
            {"delay": 1},
            20.0,
            rate,
        )
        jobs[f"explicit theorem2, delay=1, {rate:g} Hz"] = (
            "paper-3dof",
            "theorem2",
            {"delay": 1},
            {"delay": 1},
            20.0,
            rate,
        )
    for tau in (0.0, 0.5e-3, 1e-3, 2e-3):
        jobs[f"implicit + TDE, delay=1, τ = {tau * 1e3:g} ms, 1000 Hz"] = (
            "paper-3dof", "theorem2", {**IMPLICIT_TDE, "delay": 1, "tde_tau": tau},
            {"delay": 1}, 20.0, 1000.0,
        )  # fmt: skip
    return jobs


def panda_jobs() -> dict[str, tuple]:
    """panda-tracking with one period of delay; then panda-hardware, the controller told or not."""
    jobs = {
        "implicit + TDE, uncompensated (delay=0)": (
            "panda-tracking",
            "theorem2",
            IMPLICIT_TDE,
            {"delay": 1},
            None,
            None,
        ),
    }
    for tau in (0.0, 0.5e-3, 1e-3, 2e-3, 5e-3):
        jobs[f"implicit + TDE, delay=1, τ = {tau * 1e3:g} ms"] = (
            "panda-tracking", "theorem2", {**IMPLICIT_TDE, "delay": 1, "tde_tau": tau},
            {"delay": 1}, None, None,
        )  # fmt: skip
    return jobs


def rate_jobs() -> dict[str, tuple]:
    """panda-hardware: controllers that know Franka's drives and the paper's laws that do not."""
    explicit = {"discretization": "explicit", "estimator": None}
    told_nothing = {**explicit, **UNAWARE}
    cases = {
        "explicit theorem2, told nothing": ("theorem2", told_nothing),
        "explicit barrier, told nothing": ("barrier", told_nothing),
        "explicit theorem2, within the limits": ("theorem2", explicit),
        "implicit + TDE theorem2 (the scenario)": ("theorem2", {}),
        "implicit + TDE barrier (the scenario, ε = 0.02)": ("barrier", {}),
        "implicit + TDE super_twisting": ("super_twisting", {}),
    }
    return {
        label: ("panda-hardware", law, options, {}, None, None)
        for label, (law, options) in cases.items()
    }


def windup_jobs() -> dict[str, tuple]:
    """ur5 0.3 rad off the reference, its drives clipped, the controller told or not."""
    ur5 = "robot:ur5:0.3"
    return {
        f"{name}{', saturate=True' if sat else ''}": (
            ur5,
            "theorem2",
            {**options, "saturate": sat},
            {},
            2.0,
            None,
        )
        for name, options in (("explicit", {}), ("implicit + TDE", IMPLICIT_TDE))
        for sat in (False, True)
    }


FRICTION_VARIANTS = {
    "viscous_from='measured' (default)": {"viscous_from": "measured"},
    "viscous_from='auto'": {"viscous_from": "auto"},
    "viscous_from='reference'": {"viscous_from": "reference"},
}


def friction_jobs() -> dict[tuple, tuple]:
    """z1 and xarm7, their default task, the plant's friction on or off, the URDF's compensated."""
    jobs = {}
    for name, duration in (("z1", 10.0), ("xarm7", 5.0)):
        for friction in (True, False):
            for law, options in (("theorem2", IMPLICIT_TDE), ("theorem2", {})):
                kind = "implicit + TDE" if options else "explicit"
                for variant, extra in FRICTION_VARIANTS.items():
                    jobs[(name, friction, kind, variant)] = (
                        f"robot:{name}", law, {**options, **extra}, {"friction": friction},
                        duration, None,
                    )  # fmt: skip
                jobs[(name, friction, kind, "known without friction")] = (
                    f"robot:{name}", law, options,
                    {"friction": friction, "known": frozenset({"gravity", "coriolis"})},
                    duration, None,
                )  # fmt: skip
    return jobs


def barrier_jobs() -> dict[float, tuple]:
    """The barrier on panda-hardware for ε from panda-tracking's 0.3 down."""
    return {
        eps: ("panda-hardware", "barrier", {}, {"gains": _eps_gains(eps)}, None, None)
        for eps in (0.3, 0.1, 0.05, 0.02, 0.01, 0.005, 0.003, 0.002, 0.001)
    }  # fmt: skip


def _eps_gains(eps: float) -> dict:
    gains = dict(tsmc.scenario("panda-hardware").gains)
    return {**gains, "barrier": {"eps": eps}}


GRID_LAWS = tsmc.LAWS


def grid_jobs(laws, rates) -> dict[tuple, tuple]:
    """Every law × delay 0/1/2 × rate-limited or not × rate, on paper-3dof and panda-hardware.

    The controller is implicit + TDE and told the drives (the delay, the rate limit); on
    paper-3dof the rate limit is PAPER_RATE, on panda-hardware Franka's.
    """
    jobs = {}
    for source in ("paper-3dof", "panda-hardware"):
        for law in laws:
            for delay in (0, 1, 2):
                for limited in (False, True):
                    for rate in rates:
                        if source == "paper-3dof":
                            limit = PAPER_RATE if limited else None
                        else:
                            limit = tsmc.simulation.scenarios.PANDA_RATE_LIMIT if limited else None
                        options = {**IMPLICIT_TDE, "delay": delay, "rate_limit": limit}
                        fields = {"delay": delay, "rate_limit": limit}
                        jobs[(source, law, delay, limited, rate)] = (
                            source,
                            law,
                            options,
                            fields,
                            5.0,
                            rate,
                        )
    return jobs


def main() -> None:
    """Run every experiment and write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where hardware.md goes")
    args = parser.parse_args()
    _JOB["quick"] = args.quick
    laws = ("theorem2", "barrier") if args.quick else GRID_LAWS
    rates = (1000.0,) if args.quick else (500.0, 1000.0)
    groups = {
        "delay": delay_jobs(),
        "panda": panda_jobs(),
        "rate": rate_jobs(),
        "windup": windup_jobs(),
        "friction": friction_jobs(),
        "barrier": barrier_jobs(),
        "grid": grid_jobs(laws, rates),
    }
    if args.quick:
        groups["friction"] = dict(list(groups["friction"].items())[:4])
    jobs = [job for group in groups.values() for job in group.values()]
    results = iter(run_all(run, jobs, os.cpu_count() or 1))
    out = {name: {key: next(results) for key in group} for name, group in groups.items()}
    (args.out / "hardware.md").write_text(report(out, laws, rates))


COLUMNS = " | max\\|e\\| [rad] | HF | max\\|Δu\\|/T [N m/s] | verdict |"


def report(out: dict, laws, rates) -> str:
    """The page, from the runs' figures."""
    md = [
        "# On real drives: delay, torque and rate limits, windup, "
        "friction the model gets wrong\n\n",
        "_Generated by `python docs/hardware.py`; edit the prose there._\n\n",
        INTRO,
        "\n## One period of computation delay\n\n",
        DELAY_NOTES,
        "| paper-3dof, theorem2, `Scenario.delay = 1`" + COLUMNS + "\n",
        "|---|---|---|---|---|\n",
        *(row(label, r) for label, r in out["delay"].items()),
        "\n",
        PANDA_NOTES,
        "| panda-tracking, theorem2, `Scenario.delay = 1`" + COLUMNS + "\n",
        "|---|---|---|---|---|\n",
        *(row(label, r) for label, r in out["panda"].items()),
        "\n## Torque-rate limits: panda-hardware\n\n",
        RATE_NOTES,
        "| panda-hardware" + COLUMNS + " du/limit |\n",
        "|---|---|---|---|---|---|\n",
        *(row(label, r, g(r.get("du_ratio", math.nan), 3)) for label, r in out["rate"].items()),
        "\n",
        BARRIER_NOTES,
        "| ε" + COLUMNS + " guard events |\n",
        "|---|---|---|---|---|---|\n",
        *(row(f"{eps:g}", r, str(r.get("guards", ""))) for eps, r in out["barrier"].items()),
        "\n## Effort limits and windup: ur5 started 0.3 rad off\n\n",
        WINDUP_NOTES,
        "| ur5, theorem2 | peak u/limit | samples at a limit | within 0.01 rad from [s] "
        "| max\\|e\\| over t ≥ 1 s [rad] |\n",
        "|---|---|---|---|---|\n",
    ]
    for label, r in out["windup"].items():
        if r["status"] != "ok":
            md.append(f"| {label} | diverged at {r['t_end']:.3g} s | | | |\n")
            continue
        md.append(
            f"| {label} | {g(r['u_ratio'], 3)} | {r['held']} | {g(r['settled'], 3)} | "
            f"{g(r['max_e'])} |\n"
        )
    md += ["\n## Friction the model gets wrong: z1 and xarm7\n\n", FRICTION_NOTES]
    friction = out["friction"]
    variants = [*FRICTION_VARIANTS, "known without friction"]
    for name in ("z1", "xarm7"):
        md.append(f"\n**{name}**, theorem2, max\\|e\\| [rad] / HF (worst joint):\n\n")
        md.append("| compensation | " + " | ".join(
            f"{kind}, plant friction {'on' if f else 'off'}"
            for f in (True, False) for kind in ("implicit + TDE", "explicit")
        ) + " |\n")  # fmt: skip
        md.append("|---|---|---|---|---|\n")
        for variant in variants:
            cells = []
            for f in (True, False):
                for kind in ("implicit + TDE", "explicit"):
                    r = friction.get((name, f, kind, variant))
                    cells.append("" if r is None else cell(r))
            md.append(f"| {variant} | " + " | ".join(cells) + " |\n")
    md += ["\n", FRICTION_AFTER, "\n## Every law × delay × rate limit\n\n", GRID_NOTES]
    grid = out["grid"]
    for source in ("paper-3dof", "panda-hardware"):
        md.append(f"\n**{source}**, max\\|e\\| [rad] / HF:\n\n")
        heads = [
            f"d = {d}{', limited' if lim else ''}, {rate:g} Hz"
            for d in (0, 1, 2)
            for lim in (False, True)
            for rate in rates
        ]
        md.append("| law | " + " | ".join(heads) + " |\n")
        md.append("|---|" + "---|" * len(heads) + "\n")
        for law in laws:
            cells = [
                cell(grid[(source, law, d, lim, rate)])
                for d in (0, 1, 2)
                for lim in (False, True)
                for rate in rates
            ]
            md.append(f"| `{law}` | " + " | ".join(cells) + " |\n")
    md.append("\n" + GRID_AFTER)
    return "".join(md)


INTRO = r"""
A real arm's drives do four things to a command that a simulation on an ideal actuator does
not: they apply it a period or more after the sample it was computed from, they refuse or clip
a torque beyond the effort limit, they limit its rate (Franka's FCI rejects more than
1000 N m/s per joint), and their friction is not what the URDF says. This page measures each
on tsmc's plant, before (a controller told nothing) and after (told, `TSMCController(delay=,
rate_limit=, saturate=True)` and `viscous_from=`). The drives are
`tsmc/simulation/drives.py` (`Scenario.delay`, `Scenario.rate_limit`, `Scenario.torque_limit`);
the controller's side is `tsmc/control/limits.py` and the prediction in
`tsmc/control/step.py`.

**Conventions.** With `delay = d`, the command computed from the sample at t_k is applied over
[t_{k+d}, t_{k+d+1}). Before the first command arrives, the drives apply the controller's
holding torque at the initial state (`holding_torque(q0, dq0)`: zero acceleration on the
nominal model, what held the arm before the controller started); the controller assumes the
same, and its first command's rate limit counts from it. A command within both limits is what
the drives apply (`result.u` = `result.tau` at every sample on panda-hardware).

**How the controller compensates a delay.** It keeps the robust part r = d̂ + w of the d
commands in flight and solves its law at the s they will leave,
s̃ = s_k + T Σ_j (d̂ − r_j) on the nominal model (ṡ = d̂ − r), explicit or implicit; TDE
compares the last period's motion with the command that was *applied* over it (d periods
old), not the one just computed. With a delay the estimate enters the prediction d times and
the law answers the prediction within a period, so the two can feed each other: the estimate
is low-passed by default with τ = d·T (`tsmc.control.limits.default_tau`; the sweeps below).

**How it keeps within limits.** `finish()` clips every command into
[max(−L, u_{k−1} − R T), min(L, u_{k−1} + R T)]; where an input is held, the step is told what
was applied: TDE's r becomes the applied one (r − M⁻¹Δu), and D̂'s adaptation,
super-twisting's z and the barrier's latch stop for that output (conditional integration).
`state.saturated` and `state.rate_limited` say which inputs were held.
""".lstrip("\n")

DELAY_NOTES = r"""
Example 1 (`paper-3dof`), 20 s; each row its own controller. The issue that asked for this
reported 2.4e-5 rad and HF 0.015 for the uncompensated implicit + TDE law, measured with a loop
of its own: we could not reproduce it. With tsmc's drives it diverges (below), and so does the
same controller on the commit the issue names (e29fc2e) and on f766d00 with the command
delayed by a wrapper around `compute()` (diverged at 0.641 s, both) or with the *sample*
delayed instead (0.532 s). What diverges is TDE: it compares the last period's motion with a
command that has not yet been applied.

""".lstrip("\n")

PANDA_NOTES = r"""
On the panda the estimate and the prediction feed each other: unfiltered (τ = 0) the
compensated law chatters; a low-pass of one period removes it at the smallest cost in lag.
τ = d·T is the default because it is the shortest that keeps panda-hardware smooth; the
paper's arm pays for every τ in accuracy (the τ rows of the table above).

""".lstrip("\n")

RATE_NOTES = r"""
`panda-hardware` is panda-tracking (its sinusoid, the 1 kg payload and the disturbance) on
Franka's drives: 1 kHz, one period of delay, 87 N m on joints 1–4 and 12 N m on joints 5–7,
1000 N m/s on the seven arm joints (Franka's published joint torque and torque-rate limits,
FCI documentation, "Robot and interface specifications"). "Told nothing" is the paper's law
as printed (explicit, no delay, no limits): its commands are beyond the rate limit, which its
verdict names (`du/limit`); the drives clip them and it chatters. The controllers told the
limits command exactly what the drives apply (du/limit ≤ 1, up to rounding at 1e-15).

""".lstrip("\n")

BARRIER_NOTES = r"""
**The barrier on panda-hardware.** After its switch the barrier's gain is about |s|/ε: it
vanishes at s = 0, so its error under TDE's residual grows with ε (panda-tracking, no drives:
2.2e-3 rad at ε = 0.3). On rate-limited drives a large ε (0.3, 0.1) is a limit cycle: once
switched, the implicit barrier asks for the s inside ε within a period, which the drives
cannot deliver at 1 N m per period, |s| passes ε (the guard events), and the next demand is
larger. The target of 1e-4 rad is reached from ε = 0.003 down (9.5e-5 rad) and lost at 0.001
(diverged); but at ε = 0.003 the barrier tracks only at this scenario's exact drives — with no
delay, two periods or at 500 Hz it falls into the same cycle (62 rad, diverged, 61 rad). The
scenario keeps ε = 0.02 (4.2e-4 rad), the middle of the range that tracks; the grid below
shows where even it cycles. A barrier that knows the rate limit in its implicit solve (the
set of commands the drives can reach next period) is what would fix it: not built.

""".lstrip("\n")

WINDUP_NOTES = r"""
ur5 default task started 0.3 rad off the reference, the plant clipping at the URDF's effort
limits. Without `saturate=True` the controller does not know the limit: implicit + TDE
commands many times the limit (TDE takes the clipped part of its own command for a
disturbance and integrates it: windup). With it, every command is within the limit, and the
implicit + TDE law is held no longer than the explicit one and settles no later.

""".lstrip("\n")

FRICTION_NOTES = r"""
The default task of each arm, with the plant's friction on (the URDF's, which the controller
compensates) or off (a plant without the friction the controller compensates: the xarm7 MJCF
of another package has dampings of 0.01–0.1 N m s/rad where the URDF says 2–10). Both arms
have joints whose damping's time constant M_jj/F_d is below two periods at 1 kHz (z1: joint6
761 µs, the gripper 320 µs; xarm7: joint7 70 µs), which the controller now names before the
run and the verdict names after it (`result.friction_dominated`).

""".lstrip("\n")

FRICTION_AFTER = r"""
What the numbers say:

* **Why it diverged.** A damping compensated from the measured velocity, F_d q̇_k, on a plant
  that does not have it is a negative damping of rate F_d/M_jj. TDE sees it as a disturbance
  and cancels it a period late, leaving (F_d T/M_jj)·(the change of q̇ over a period): above
  F_d T/M_jj ≈ 1 that residual is larger than the motion it corrects, and implicit + TDE
  diverges within a few periods (z1's gripper: 3.1). The explicit laws have no estimate; the
  negative damping outruns their sliding surface wherever F_d/M_jj > λ (z1's joints 4 and 5:
  19 and 45 s⁻¹ against λ = 10), and they diverge in about a second.
* **What the controller does.** `viscous_from="auto"` feeds the damping forward from q̇_d on the
  friction-dominated joints (F_d T/M_jj ≥ 0.5): a bounded error instead of a negative damping.
  On the z1 it removes implicit + TDE's divergence; on the xarm7 it only delays it, since the
  xarm7's other joints (F_d/M_jj of 57–460 s⁻¹) carry most of the wrong compensation; from q̇_d
  on every joint (`"reference"`) the xarm7 runs, at 0.57 rad and chattering.
* **What it costs.** When the friction is right, the measured form is the more accurate (z1
  and xarm7: `auto` 2.6× and 2× the error of `measured`): the sampled compensation is not
  "wrong even when F_d is right" here, and `measured` stays the default. The exact
  zero-order-hold model of the damping (q̇_{k+1} = a q̇_k + …, a = e^{−F_d T/M}), tried in a
  prototype, helped the explicit laws with friction on and destabilised TDE and the
  friction-off case: not shipped.
* **The targets.** z1 with the friction off and compensated: no compensation of the URDF's
  friction meets "implicit + TDE ≤ 1e-3 rad, HF ≤ 0.05" — the Coulomb feedforward on joints
  whose plant has none keeps the gripper chattering; only leaving the friction to the law
  (`known` without `"friction"`) does, by far, at 2.6× (z1, and chattering at HF 0.4) and 3×
  (xarm7) the error when the friction is there.
  xarm7 with its friction: no variant reaches 0.01 rad (best `measured`); the wrist is a
  1.4e-4 kg m² link behind 2 N m s/rad, whose velocity relaxes 14 times per period — at 1 kHz
  no torque command can place it better than the period allows. If you do not trust a
  friction-dominated joint's damping, do not compensate it: `known={"gravity", "coriolis"}`
  with implicit + TDE, which estimates the friction as a disturbance.
""".lstrip("\n")

GRID_NOTES = r"""
Implicit + TDE, the controller told the delay d and, where limited, the rate limit (paper-3dof:
2e4 N m/s, 20 N m per period; panda-hardware: Franka's 1000 N m/s), default τ = d·T; 5 s,
metrics over the scenario's window. A delay costs accuracy as the disturbance is estimated d
periods later (paper-3dof, `theorem2`, 1 kHz: 1.4e-5, 3.4e-5, 8.4e-5 rad at d = 0, 1, 2).

""".lstrip("\n")

GRID_AFTER = r"""
What the limits cost:

* **panda-hardware** (which starts on its reference): the smooth laws (`theorem2`,
  `continuous`, `super_twisting`, `theorem2_printed`, `computed_torque`) are unchanged by
  Franka's rate limit at every delay and rate; implicit + TDE `theorem2` at d = 1, 1 kHz,
  limited (the scenario) tracks at 2.5e-5 rad over this window with HF ~1e-12 and every command
  within both limits — the target. The laws whose implicit form answers with a large gain near
  s = 0 (`smc`, `boundary_layer`, `barrier_tsmc`, and `barrier` at some settings) are
  rate-limited into a cycle.
* **paper-3dof** starts 5 rad off its reference: rate-limited at 20 N m per period, the reaching
  phase asks for two thousand N m within a few periods. Held at the band for hundreds of
  periods, every implicit law but `super_twisting` (whose reaching is the gentlest) overshoots
  into a limit cycle of tens of radians, `theorem2` at 1 kHz diverges; with d ≥ 1 and at 500 Hz
  likewise. Conditional integration stops the windup of D̂, z and TDE, but not this: a law solved
  as if the next command were free (implicit, deadbeat on s over a period) and a drive that
  can move it by 20 N m are a rate-saturated loop. Shape the reference (start on it, or reach it
  slowly) or lower the gains when the drives are rate-limited; a law that takes the reachable
  commands into its solve is future work.
"""

if __name__ == "__main__":
    main()
