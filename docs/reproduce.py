"""Regenerate docs/reproduction.md and its figures from the scenarios.

Run ``python docs/reproduce.py`` (about two minutes on one core). Every number and figure in
docs/reproduction.md comes from this script; edit the prose here, not in the generated file.
``--quick`` runs everything on short durations into a scratch directory (used by the tests,
so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import tsmc
from tsmc import plots
from tsmc.scenarios import PAPER_3DOF_GAINS

HERE = Path(__file__).resolve().parent
PAPER_DHAT = [0.4338, 0.9665, 0.4142]


def fmt(values, digits: int = 3) -> str:
    """Numbers (or a list of them) for a table cell."""
    if values is None:
        return "—"
    array = np.atleast_1d(np.asarray(values, dtype=float))
    cells = ["—" if not math.isfinite(v) else f"{v:.{digits}g}" for v in array]
    return cells[0] if len(cells) == 1 else "[" + ", ".join(cells) + "]"


def verdict(r: tsmc.SimulationResult) -> str:
    """The run's verdict, with the barrier's guard events if it had any."""
    events = 0 if r.guard_events is None else int(np.sum(r.guard_events))
    return r.verdict + (f", {events} guard events" if events else "")


def after_switch(r: tsmc.SimulationResult) -> tuple[list[float], list[float]]:
    """Per output, the 99th percentile of |d| after the barrier's switch and of |s| >= ε.

    d is what explains each period: (s_{k+1} − s_k)/T + D̂_psd sgn(s_k) (the `barrier` law's
    whole robust command after the switch); the second list is the fraction of samples with
    |s| >= ε (guard events) after it.
    """
    T, eps = 1.0 / r.control_rate, np.broadcast_to(r.gains["eps"], (r.s.shape[1],))
    d99, outside = [], []
    for i in range(r.s.shape[1]):
        on = r.switched[:-1, i]
        s = r.s[:, i]
        d = (s[1:] - s[:-1]) / T + r.dhat[:-1, i] * np.sign(s[:-1])
        d99.append(float(np.percentile(np.abs(d[on]), 99)) if on.any() else math.nan)
        outside.append(float(np.mean(np.abs(s[1:][on]) >= eps[i])) if on.any() else math.nan)
    return d99, outside


def law_row(law: str, r: tsmc.SimulationResult) -> str:
    """One table row of the measures of a run."""
    return (
        f"| `{law}` | {verdict(r)} | {fmt(r.rms_error())} | {fmt(r.max_error())} | "
        f"{fmt(r.settle_time())} | {fmt(r.hf_fraction_worst(), 2)} | "
        f"{fmt(np.max(r.tv_per_s()))} | {fmt(r.peak_abs_u())} | {fmt(r.final_dhat())} |"
    )


HEADER = (
    "| law | verdict | RMS e [rad] | max e [rad] | settle [s] | HF fraction | TV [u/s] | "
    "peak abs u | final D̂ |\n|---|---|---|---|---|---|---|---|---|"
)


def controller_for(sc: tsmc.Scenario, law: str, **options) -> tsmc.TSMCController:
    """The scenario's controller for ``law``, with extra constructor options."""
    gains = {**sc.gains_for(law), **options.pop("gains", {})}
    return tsmc.TSMCController(
        sc.robot,
        law,
        known=sc.known,
        actuated=sc.actuated,
        outputs=sc.outputs,
        dt=1.0 / sc.control_rate,
        **options,
        **gains,
    )


def main() -> None:
    """Run every experiment and write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where reproduction.md goes")
    args = parser.parse_args()
    scale = 0.15 if args.quick else 1.0
    out = args.out
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    md: list[str] = []

    def duration(sc: tsmc.Scenario) -> float:
        return max(3.0, sc.duration * scale)

    # --- Example 1 --------------------------------------------------------------------------
    sc = tsmc.scenario("paper-3dof")
    d1 = duration(sc)
    results = {law: tsmc.simulate(sc, law, duration=d1) for law in tsmc.LAWS}
    for law in ("theorem2", "barrier"):
        plots.save_figures(results[law], figures, f"paper-3dof_{law}")
    plots.save_comparison(results, figures, "paper-3dof_comparison")
    t2 = results["theorem2"]

    printed = {}
    for law in ("continuous", "theorem2", "barrier"):
        printed[law] = tsmc.simulate(
            sc, controller=controller_for(sc, law, printed_lambda=True), duration=d1
        )

    sensitivity = []
    for name, values, law in (
        ("eta", (0.0025, 0.005, 0.01), "theorem2"),
        ("psi", (0.1, 0.3, 1.0), "theorem2"),
        ("eps", (0.1, 0.2, 0.4), "barrier"),
    ):
        for value in values:
            r = tsmc.simulate(sc, law, duration=d1, **{name: value})
            sensitivity.append((name, value, law, r))

    weak = {  # eq. 24 as printed against corrected, with a twenty times weaker terminal term
        law: tsmc.simulate(sc, law, duration=d1, eta=0.1, psi=1.0)
        for law in ("theorem2", "theorem2_printed")
    }

    rates = []
    for rate in (1000.0, 2000.0, 5000.0):
        r = tsmc.simulate(sc, "theorem2", control_rate=rate, duration=min(d1, 8.0))
        rates.append((rate, r))

    # --- Example 2 --------------------------------------------------------------------------
    pendulum = {}
    for name in ("paper-pendulum", "paper-pendulum-hanging", "paper-pendulum-upright"):
        psc = tsmc.scenario(name)
        pendulum[name] = {
            law: tsmc.simulate(psc, law, duration=duration(psc)) for law in tsmc.PAPER_LAWS
        }
    # The same runs with the arm spring unknown to the controller (tsmc before known_forces).
    unknown_spring = {}
    for name in ("paper-pendulum-hanging", "paper-pendulum-upright"):
        psc = tsmc.scenario(name).with_options(controller_options={})
        unknown_spring[name] = {
            law: tsmc.simulate(psc, law, duration=duration(psc)) for law in tsmc.PAPER_LAWS
        }
    for name in ("paper-pendulum-hanging", "paper-pendulum-upright"):
        plots.save_figures(pendulum[name]["theorem2"], figures, f"{name}_theorem2")
    literal = pendulum["paper-pendulum"]["theorem2"]
    plots.save_figures(literal, figures, "paper-pendulum_theorem2")

    # --- the report -------------------------------------------------------------------------
    k = 0.4 * 3 / (0.005 * 5)
    limit_cycle = (k * 1e-3 / 2) ** 1.5
    md.append(
        f"""# Reproducing the paper's examples

Every number and figure here is produced by `python docs/reproduce.py` from the scenarios in
`tsmc/simulation/scenarios.py` (tsmc {tsmc.__version__}). Runs are sampled-data: the controller
at {sc.control_rate:g} Hz with zero-order hold, the plant integrated by RK4 (see
`tsmc/simulation/loop.py`). Metrics (definitions in `tsmc/simulation/metrics.py`) are over the
window t ≥ {sc.window_start:g} s unless stated; "settle" is the time after which |e| stays below the
scenario's tolerance (0.01 rad for Example 1, 0.02 rad for Example 2) on every joint;
"HF fraction" is the fraction of the energy of u above 50 Hz (worst joint; above 0.1 the
command chatters, `tsmc.metrics.CHATTERING_HF`); "TV" the total variation of u per second
(worst joint, as `tsmc run`'s table gives both); "peak abs u" covers the whole run,
transient included.

## Example 1: the 3-DOF arm (`paper-3dof`)

As printed: the shipped arm with f_d = f_s = 5, the disturbance τ1(t) on every joint,
q(0) = [−2, −1, 5], q_d = [2 sin t + 1, 2 sin t − 3, 8 sin t], {d1:g} s, gravity
unknown to the controller (`known={{"coriolis", "friction"}}`, the paper's split
d = −B0⁻¹(T0 + G0)); q̇(0) = 0 is ours (the paper gives no q̇(0);
`tests/test_scenarios.py::test_paper_3dof_has_example_1s_initial_state_reference_and_disturbance`).
Verdicts: "tracking" if
max |e| ≤ {t2.tracking_tol:g} rad over the window (`SimulationResult.verdict`), with the
barrier's guard events (samples with |s| ≥ ε after its switch) where there are any. Gains:
μ = 0.4, m = 5, n = 3, λ = 8 as printed; b = 1, η = 0.005,
ψ = 0.3, ε = 0.2 (not printed; Theorem 1: ψ = 3; `smc` and `boundary_layer`: K = 30) —
`PAPER_3DOF_GAINS` = `{PAPER_3DOF_GAINS}`.

### Every law side by side

{HEADER}
"""
        + "\n".join(law_row(law, r) for law, r in results.items())
        + f"""

![paper-3dof, theorem2: joint tracking (Fig. 3)](figures/paper-3dof_theorem2_tracking.png)

Figures 3–6 of the paper, regenerated for `theorem2` (eq. 24 with the robust term
D̂ sgn(s), as its proof needs): [tracking](figures/paper-3dof_theorem2_tracking.png),
[sliding surfaces](figures/paper-3dof_theorem2_sliding.png),
[control torques](figures/paper-3dof_theorem2_control.png),
[adaptation gains](figures/paper-3dof_theorem2_adaptation.png); the same for `barrier`:
[tracking](figures/paper-3dof_barrier_tracking.png),
[sliding](figures/paper-3dof_barrier_sliding.png),
[control](figures/paper-3dof_barrier_control.png),
[gains](figures/paper-3dof_barrier_adaptation.png); and every law side by side:
[accuracy against smoothness](figures/paper-3dof_comparison.png),
[tracking errors](figures/paper-3dof_comparison_errors.png).

What the table shows:

* **The continuous laws track to well under 0.01 rad after about a second** (`continuous`,
  `theorem2`, `theorem2_printed`, `barrier_tsmc`: settle {fmt(t2.settle_time())} s for
  `theorem2`), with a small fraction of the control energy above 50 Hz, against
  {fmt(results["smc"].hf_fraction_worst(), 2)} for `smc` and
  {fmt(results["theorem1"].hf_fraction_worst(), 2)} for `theorem1` (sign-based laws).
* **The barrier law's error tends to about ε/λ** = {0.2 / 8:g} rad, the level it stays
  below while |s| < ε holds: its max error is {fmt(results["barrier"].max_error())} rad, with
  {barrier_events(results["barrier"])}. After the switch, eq. 34 keeps only D̂_psd sgn(s), whose
  gain is large only near |s| = ε; against a disturbance of tens of rad/s² (gravity is part of
  d here) s settles close to ε, at ε|d|/(1 + |d|), so e ≈ ε/λ (errata E7). `barrier_tsmc` (the
  other reading of eq. 31, keeping the terminal term) settles far closer to the surface and
  does not have this floor: its final barrier gains {fmt(results["barrier_tsmc"].final_dhat())}
  against {fmt(results["barrier"].final_dhat())}.
* **Computed torque** (PD, gravity unknown like every law here) has no robust term and keeps
  an error of a tenth of a radian: gravity is the disturbance the sliding laws reject.
* **Chattering of the "continuous" law under sampling.** The terminal term k sig(s)^r with
  r = 1/3 < 1 has an infinite slope at s = 0. Sampled at period T, the map
  s ← s − T k |s|^(1/3) sgn(s) has a 2-cycle at |s| = (kT/2)^(3/2) = {limit_cycle:.2g} rad/s
  (k = μn/(ηm) = {k:g}), where u oscillates by about ±M k (kT/2)^(1/2). It shows as bursts in
  the control torque wherever the disturbance crosses zero (see the control figure). It
  shrinks with the control rate:

| control rate [Hz] | RMS e [rad] | HF fraction | max abs u (window) |
|---|---|---|---|
"""
        + "\n".join(
            f"| {rate:g} | {fmt(r.rms_error())} | {fmt(r.hf_fraction(), 2)} | "
            f"{fmt(r.max_abs_u())} |"
            for rate, r in rates
        )
        + f"""

The paper's claim that the law "has no high-frequency oscillations" holds in continuous time;
at a real controller's rate, r < 1 trades chattering for finite-time reaching.

### The final adaptation gains

The paper reports D̂ = {PAPER_DHAT} at the end of its run. Ours (`theorem2`, {d1:g} s):
{fmt(t2.final_dhat(), 4)}. Same order of magnitude, not the same values, and they cannot be:
the paper does not give ψ, η or b, nor D̂(0) or its integration scheme, and D̂ only grows
(D̂' = ψ|s|^(m/n−1) ≥ 0), so its final value is the integral of |s|^(2/3) over the reaching
phase and the residual chattering — a function of exactly those missing choices and of the
sampling. Note also that D̂ stays far below the disturbance it is meant to bound
(d includes gravity, tens of rad/s²): in this example the terminal term does the work and
D̂ sgn(s) is a small addition, contrary to the paper's reading of D̂ as an estimate of D.

### What the errata change

The printed −λẋ in eqs. 7, 17, 24, 34 (see [errata](errata.md)) instead of −λė leaves
λq̇_d in ṡ, a disturbance of amplitude λ·|q̇_d| = 8 × [2, 2, 8] rad/s² that the robust terms
must reject:

| law | RMS e, λė (corrected) | RMS e, λq̇ (printed) | max e, printed |
|---|---|---|---|
"""
        + "\n".join(
            f"| `{law}` | {fmt(results[law].rms_error())} | {fmt(r.rms_error())} | "
            f"{fmt(r.max_error())} |"
            for law, r in printed.items()
        )
        + f"""

Eq. 24 as printed (`theorem2_printed`: robust term −D̂, no sgn) against the form its proof
needs (`theorem2`: −D̂ sgn(s)): RMS {fmt(results["theorem2_printed"].rms_error())} vs
{fmt(t2.rms_error())} rad. The difference is small here only because D̂ stays small
(final {fmt(results["theorem2_printed"].final_dhat())}): the printed term is a constant
push in one direction whatever the sign of s, a bias the terminal term must then cancel.
With a terminal term twenty times weaker (η = 0.1, ψ = 1: k = 2.4) the bias is not small:
both laws must first grow D̂ past the disturbance; the corrected one then holds the arm (its
error over the last 2 s), the printed one keeps pushing one way and never stops growing D̂
(errata E3,
`tests/test_paper_claims.py::test_printed_eq24_loses_example_1_where_the_corrected_law_recovers`):

| law, η = 0.1, ψ = 1 | verdict | max e [rad] | max e, last 2 s [rad] | final D̂ |
|---|---|---|---|---|
"""
        + "\n".join(
            f"| `{law}` | {verdict(r)} | {fmt(r.max_error())} | "
            f"{fmt(r.max_error(r.t[-1] - 2.0))} | {fmt(r.final_dhat())} |"
            for law, r in weak.items()
        )
        + """

### Sensitivity to the gains the paper does not print

b must be an odd integer with b < m/n = 5/3 for finite-time reaching, so b = 1 is the only
choice (errata E10). For the others, one gain varied at a time around the defaults:

| gain | value | law | RMS e [rad] | max e [rad] | HF fraction | final D̂ | guard events |
|---|---|---|---|---|---|---|---|
"""
        + "\n".join(
            f"| {name} | {value:g} | `{law}` | {fmt(r.rms_error())} | {fmt(r.max_error())} | "
            f"{fmt(r.hf_fraction_worst(), 2)} | {fmt(r.final_dhat())} | "
            f"{fmt(r.guard_events) if r.guard_events is not None else '—'} |"
            for name, value, law, r in sensitivity
        )
        + """

η enters only through k = μn/(ηm): halving η doubles k, which shrinks the steady error
and grows the sampled chattering (above). ψ changes D̂'s growth and little else. ε sets the
barrier law's error level almost proportionally (e ≈ ε/λ), and at a given rate it also
decides whether the sampled barrier holds at all: after its switch, held for T, the barrier's
balance is stable only while ε > T(1 + |d|)²/2, i.e. |d| < √(2ε/T) − 1
(`tsmc/control/pieces/barrier.py`, errata E7,
`tests/test_barrier.py::test_sampled_barrier_equilibrium_is_stable_iff_eps_exceeds_t_one_plus_d_squared_over_two`).
At 1 kHz:

"""
        + "| ε | largest stable \\|d\\| [rad/s²] | \\|d\\| after the switch, 99th percentile "
        + "[rad/s²] | guard events | samples with \\|s\\| ≥ ε | max e [rad] | HF fraction |\n"
        + "|---|---|---|---|---|---|---|\n"
        + "\n".join(
            f"| {value:g} | {math.sqrt(2 * value * sc.control_rate) - 1:.3g} | "
            f"{fmt(after_switch(r)[0])} | {fmt(r.guard_events)} | "
            f"{fmt(after_switch(r)[1], 2)} | {fmt(r.max_error())} | "
            f"{fmt(r.hf_fraction_worst(), 2)} |"
            for name, value, law, r in sensitivity
            if name == "eps"
        )
        + """

Where the disturbance after the switch exceeds what ε holds (the guard events), s oscillates
about its balance and reaches ε; tsmc's guard then gives the barrier a gain of at most |s|/T,
which brings s back to within a period's disturbance of the surface instead of throwing it
across the band
(`tests/test_barrier.py::test_with_the_guard_the_band_is_invariant_down_to_half_the_stability_boundary`),
so the error stays near ε/λ but the command chatters (the HF fraction). The
fixed cap (1 − δ)/δ = 999 of earlier versions threw s across the whole band: at ε = 0.1,
|s| reached 0.92 and the HF fraction 0.97 (CHANGELOG). The implicit barrier, and what
time-delay estimation adds, are in [discretization.md](discretization.md).

## Example 2: the rotary pendulum

The shipped pendulum (eq. 42; α = 0 upright) with the arm spring H_p θ, the input gain I_p
(u in volts), the arm viscous and Coulomb friction and the pendulum damping in the plant; the
controller outputs α (the pendulum) through the arm (partial feedback linearisation,
`tsmc.actuation`). Like the paper's, it knows eq. 42 whole: Coriolis, gravity and friction
from the URDF, and the spring, which a URDF cannot carry, as a known generalized force
(`controller_options={"known_forces": tsmc.JointSpring([H_p, 0])}`). Eq. 42 has no
disturbance, so the controller's model is the plant's: what it leaves is the transient and
the sampling. The arm is not controlled: its motion is the zero dynamics of the output α.
The paper gives no gains for this example; we use Example 1's μ, η, m, n, b, ψ with λ = 8
and ε = 0.1.

### As printed (`paper-pendulum`): not feasible

"""
    )
    md.append(
        f"""The task tracks 0.5 sin t about α = 0 (upright in eq. 42's convention) from
α(0) = π (hanging), θ(0) = −4, α̇(0) = −1, θ̇(0) = 2. For every paper law the run ends with
a report, not a crash — `theorem2`: **{literal.status}**: {literal.message}; singular steps:
{int(literal.singular.sum())}. Two facts make it infeasible, each enough on its own:

* **The actuation map is singular on the way.** H = C M⁻¹ Sᵀ ∝ cos α: the arm can only
  accelerate the pendulum through the C_p cos α coupling, which vanishes with the pendulum
  horizontal. Going from α = π to α ≈ 0 crosses α = ±π/2, where no arm torque moves α; near
  it the required torque grows without bound (tsmc inverts H by damped least squares there and
  flags the steps, so u stays finite, but the output cannot follow).
* **Even with perfect tracking about upright, the arm's zero dynamics escape** for this
  amplitude from the stated θ̇(0) = 2: with α ≡ α_d, the pendulum's equation gives
  θ̈ = (D_p sin α − B_p α̈ + ½ B_p sin 2α θ̇² − E_p α̇) / (C_p cos α), whose θ̇² term feeds back
  on the arm speed.

| law | verdict | message |
|---|---|---|
"""
        + "\n".join(
            f"| `{law}` | {r.verdict} | {r.message} |"
            for law, r in pendulum["paper-pendulum"].items()
        )
        + """

### Feasible: about the hanging position (`paper-pendulum-hanging`)

α tracks π + 0.5 sin t from the paper's initial state.

"""
        + HEADER
        + "\n"
        + "\n".join(law_row(law, r) for law, r in pendulum["paper-pendulum-hanging"].items())
        + _barrier_line(pendulum["paper-pendulum-hanging"]["barrier"])
        + _arm_line(pendulum["paper-pendulum-hanging"]["theorem2"])
        + """

![paper-pendulum-hanging, theorem2: tracking (Fig. 8)](
figures/paper-pendulum-hanging_theorem2_tracking.png)

Figures 8–11, regenerated for `theorem2` about the hanging position:
[angles](figures/paper-pendulum-hanging_theorem2_tracking.png),
[sliding surface](figures/paper-pendulum-hanging_theorem2_sliding.png),
[input voltage](figures/paper-pendulum-hanging_theorem2_control.png),
[adaptation gain](figures/paper-pendulum-hanging_theorem2_adaptation.png).

### Feasible: a small amplitude about upright (`paper-pendulum-upright`)

α tracks 0.05 sin t about upright, from rest at θ = −4, α = 0.1.

"""
        + HEADER
        + "\n"
        + "\n".join(law_row(law, r) for law, r in pendulum["paper-pendulum-upright"].items())
        + _barrier_line(pendulum["paper-pendulum-upright"]["barrier"])
        + _arm_line(pendulum["paper-pendulum-upright"]["theorem2"])
        + """

Figures for `theorem2` about upright:
[angles](figures/paper-pendulum-upright_theorem2_tracking.png),
[sliding surface](figures/paper-pendulum-upright_theorem2_sliding.png),
[input voltage](figures/paper-pendulum-upright_theorem2_control.png),
[adaptation gain](figures/paper-pendulum-upright_theorem2_adaptation.png).

### What knowing the spring changes

The same runs with the spring unknown to the controller (`controller_options={}`: what tsmc's
pendulum scenarios did before `known_forces`), max |e| over t ≥ 2 s [rad]:

| law | hanging, spring known | hanging, unknown | upright, spring known | upright, unknown |
|---|---|---|---|---|
"""
        + "\n".join(
            f"| `{law}` | {_max_e(pendulum['paper-pendulum-hanging'][law])} | "
            f"{_max_e(unknown_spring['paper-pendulum-hanging'][law])} | "
            f"{_max_e(pendulum['paper-pendulum-upright'][law])} | "
            f"{_max_e(unknown_spring['paper-pendulum-upright'][law])} |"
            for law in tsmc.PAPER_LAWS
        )
        + f"""

Unknown, the spring is the whole disturbance: the uncontrolled arm winds up (under `theorem2`
about the hanging position, θ reaches
{unknown_spring["paper-pendulum-hanging"]["theorem2"].q[:, 0].max():.3g} rad), so H_p θ grows
to tens of N m on the arm and reaches α through the coupling; the error grows with it.
"""
        + _barrier_line(
            unknown_spring["paper-pendulum-hanging"]["barrier"],
            "With the spring unknown, `barrier` about the hanging position",
        ).lstrip("\n")
        + f"""

Known:

* **The continuous laws** (`continuous`, `theorem2`, `barrier_tsmc`) track at the floor that
  their sampled terminal term leaves: s cycles at about (kT/2)^(3/2) = {limit_cycle:.2g} rad/s,
  which moves e by about T/2 of that, {1e-3 * limit_cycle / 2:.1g} rad; about the hanging
  position e stays about 1e-6 while the arm turns steadily (t = 2–4 s, 8–10 s) and reaches
  1e-5 while it slows down and reverses (t = 4–8 s). With no disturbance left to reject,
  what u has beyond the model's own input is mostly that sampled cycle, hence their HF
  fraction (0.03 hanging, 0.5 upright) and a TV of a few thousand V/s.
* **`theorem1`** has only D̂ sgn(s) to drive s, and D̂ starts at 0 and grows as ψ|s|: it
  reaches the surface after about 3 s (settle), so over t ≥ 2 s its error is the end of its
  reaching phase.
* **`barrier`** keeps, after its switch, only D̂_psd sgn(s) = s/(ε − |s|), a gain that
  vanishes at s = 0: what the sampling and the arm's reversals leave decays exponentially
  (at about 1/ε), not in finite time (its largest error about the hanging position comes just
  after the arm's second reversal).

An independent closed loop of eq. 42 written out by hand (numpy, no Pinocchio, no tsmc:
`tests/test_scenarios.py::test_paper_pendulum_hanging_matches_an_independent_closed_loop_of_eq42`)
gives the same `theorem2` error about the hanging position, sample by sample, with the spring
known and with it unknown.

The arm still winds up with the spring known (θ to
{pendulum["paper-pendulum-hanging"]["theorem2"].q[:, 0].max():.3g} rad about the hanging
position, past the URDF's ±4π range): that is the price of controlling α alone. A real Furuta
controller also regulates the arm (a second output, or an energy-based swing-up followed by a
stabiliser); the paper's single-output design does not.
"""
    )
    (out / "reproduction.md").write_text("".join(md))
    print(f"wrote {out / 'reproduction.md'} and {len(list(figures.glob('*.png')))} figures")


def barrier_events(r: tsmc.SimulationResult) -> str:
    """The guard events of a barrier run, for a sentence."""
    events = r.guard_events
    return "no guard event" if not np.any(events) else f"guard events {fmt(events)}"


def _barrier_line(r: tsmc.SimulationResult, who: str = "`barrier`") -> str:
    """What the barrier's guard did in a pendulum run, against its sampled condition."""
    eps = float(np.ravel(r.gains["eps"])[0])
    stable = math.sqrt(2 * eps * r.control_rate) - 1  # ε > T(1 + |d|)²/2
    invariant = math.sqrt(4 * eps * r.control_rate) - 1  # ε > T(1 + |d|)²/4, with the guard
    d99, outside = after_switch(r)
    d = max(d99)
    held = f"the disturbance after its switch (99th percentile {fmt(d99)} rad/s²) " + (
        f"is below the {stable:.3g} rad/s² for which ε = {eps:g} holds its balance at "
        f"{r.control_rate:g} Hz"
        if d < stable
        else f"exceeds the {stable:.3g} rad/s² for which ε = {eps:g} holds its balance at "
        f"{r.control_rate:g} Hz"
    )
    hf = float(r.hf_fraction_worst())
    if not np.any(r.guard_events):
        if d < stable:
            cycle = ""
        elif hf < 0.01:
            cycle = (
                f" at its peaks only, too briefly for an oscillation to grow (HF fraction "
                f"{fmt(hf, 2)})"
            )
        else:
            cycle = (
                f", so s cycles inside the band (HF fraction {fmt(hf, 2)}), which the guard "
                f"keeps invariant up to about {invariant:.3g} rad/s²"
            )
        return f"\n\n{who} holds its band, no guard event: {held}{cycle} (errata E7)."
    events = ", ".join(str(int(n)) for n in r.guard_events)
    return (
        f"\n\n{who} is {r.verdict} by its error, but its guard acts: {events} "
        f"guard events, |s| ≥ ε on {fmt(100 * np.asarray(outside), 2)} % of the samples after "
        f"its switch, HF fraction {fmt(hf, 2)}, final gain {fmt(r.final_dhat())}: {held}, and "
        f"beyond about {invariant:.3g} rad/s² s leaves the band, so the command chatters "
        "(errata E7)."
    )


def _max_e(r: tsmc.SimulationResult) -> str:
    """The max |e| of a run for a table cell, or its status if it did not finish."""
    return fmt(r.max_error()) if r.ok else r.status


def _arm_line(r: tsmc.SimulationResult) -> str:
    theta = r.q[:, 0]
    return (
        f"\n\nThe arm (not controlled) under `theorem2`: θ from {theta[0]:.3g} to "
        f"{theta[-1]:.3g} rad, range [{theta.min():.3g}, {theta.max():.3g}] rad over the run; "
        f"final arm speed {r.dq[-1, 0]:.3g} rad/s."
    )


if __name__ == "__main__":
    main()
