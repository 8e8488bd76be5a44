"""Regenerate docs/discretization.md and its figures: the laws explicit, implicit, with TDE.

Run ``python docs/discretization.py`` (about five minutes on two cores). Every number and
figure in docs/discretization.md comes from this script; edit the prose here, not in the
generated file. ``--quick`` runs a reduced set on short durations into a scratch directory
(``tests/test_docs.py`` runs it, so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
from pathlib import Path

import numpy as np

import tsmc

HERE = Path(__file__).resolve().parent
RATES = (250.0, 500.0, 1000.0, 2000.0)
VARIANTS = {
    "explicit": {},
    "implicit": {"discretization": "implicit"},
    "implicit + TDE": {"discretization": "implicit", "estimator": "tde"},
}
SENSORS = {"clean": "paper-3dof", "17-bit encoders": "paper-3dof-encoders"}
TAUS = (0.0, 0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3)

# The targets: an independent prototype of the method on the paper's arm, 1 kHz.
PROTOTYPE = [
    ("theorem2, explicit", "paper-3dof", "theorem2", {}, {}, "[2.0e-3, 6.9e-3, 8.1e-3]",
     "0.08–0.16", "1.1e5"),
    ("theorem2, implicit", "paper-3dof", "theorem2", VARIANTS["implicit"], {},
     "[3.5e-3, 9.1e-3, 1.0e-2]", "≤ 5e-5", "1.3e3"),
    ("theorem2, implicit, η = 0.001", "paper-3dof", "theorem2", VARIANTS["implicit"],
     {"eta": 0.001}, "[1.6e-3, 2.4e-3, 2.4e-3]", "≤ 5e-5", "1.2e3"),
    ("theorem2, implicit + TDE", "paper-3dof", "theorem2", VARIANTS["implicit + TDE"], {},
     "[5.9e-6, 1.0e-5, 1.5e-5]", "≤ 6e-5", "1.3e3"),
    ("barrier, implicit + TDE, ε = 0.02", "paper-3dof", "barrier", VARIANTS["implicit + TDE"],
     {"eps": 0.02}, "[9.5e-5, 1.7e-4, 2.1e-4]", "≤ 5e-5", "1.3e3"),
    ("encoders: theorem2, explicit", "paper-3dof-encoders", "theorem2", {}, {},
     "[2.0e-3, 6.9e-3, 8.1e-3]", "0.10–0.20", "1.3e5"),
    ("encoders: barrier, implicit + TDE, τ = 5 ms, ε = 0.02", "paper-3dof-encoders", "barrier",
     {**VARIANTS["implicit + TDE"], "tde_tau": 5e-3}, {"eps": 0.02},
     "[4.6e-4, 7.4e-4, 7.5e-4]", "≤ 1.1e-3", "8e3"),
]  # fmt: skip


def g(value: float, digits: int = 2) -> str:
    """A number for a table cell."""
    return "—" if not math.isfinite(value) else f"{value:.{digits}g}"


def vec(values, digits: int = 2) -> str:
    """A per-joint vector for a table cell."""
    return "[" + ", ".join(f"{v:.{digits}g}" for v in np.asarray(values, dtype=float)) + "]"


_JOB: dict = {}


def run(job: tuple) -> tsmc.SimulationResult:
    """One closed-loop run: (scenario name, law, controller options, gains, rate)."""
    name, law, options, gains, rate = job
    sc = tsmc.scenario(name)
    sc = sc.with_options(controller_options={**sc.controller_options, **options})
    return tsmc.simulate(sc, law, control_rate=rate, duration=_JOB["duration"], **gains)


def hf_range(r: tsmc.SimulationResult) -> str:
    """The HF fraction of each joint's torque, as ``min–max``."""
    hf = r.hf_fraction()
    return f"{g(hf.min())}–{g(hf.max())}"


def run_all(jobs: list[tuple], workers: int) -> list[tsmc.SimulationResult]:
    """Every job, in forked processes when there are several cores."""
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [run(job) for job in jobs]
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        return pool.map(run, jobs, chunksize=1)


def main() -> None:
    """Run every experiment and write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where discretization.md goes")
    args = parser.parse_args()
    out = args.out
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    _JOB["duration"] = 3.0 if args.quick else None  # None: the scenario's 20 s
    laws = ("theorem2", "barrier", "smc") if args.quick else tsmc.LAWS
    rates = (500.0, 1000.0) if args.quick else RATES
    workers = os.cpu_count() or 1

    keys = [
        (SENSORS[sensor], law, variant, rate)
        for sensor in SENSORS
        for law in laws
        for variant in VARIANTS
        for rate in rates
    ]
    grid = [(name, law, VARIANTS[variant], {}, rate) for name, law, variant, rate in keys]
    targets = [(name, law, opts, gains, 1000.0) for _, name, law, opts, gains, *_ in PROTOTYPE]
    taus = [
        ("paper-3dof-encoders", law, {**VARIANTS["implicit + TDE"], "tde_tau": tau}, gains, 1000.0)
        for law, gains in (("barrier", {"eps": 0.02}), ("theorem2", {}))
        for tau in TAUS
    ]
    torque = [("paper-3dof", "theorem2", VARIANTS[v], {}, 1000.0) for v in VARIANTS]
    narrow_keys = [(variant, rate) for variant in VARIANTS for rate in rates]
    narrow = [("paper-3dof", "barrier", VARIANTS[v], {"eps": 0.1}, r) for v, r in narrow_keys]
    results = run_all(grid + targets + taus + torque + narrow, workers)
    grid_r = dict(zip(keys, results[: len(grid)], strict=True))
    target_r = results[len(grid) : len(grid) + len(targets)]
    tau_r = results[len(grid) + len(targets) : len(grid) + len(targets) + len(taus)]
    torque_r = results[len(grid) + len(targets) + len(taus) : -len(narrow)]
    barrier_r = {
        **{(0.2, v, r): grid_r[("paper-3dof", "barrier", v, r)] for v, r in narrow_keys},
        **{(0.1, v, r): x for (v, r), x in zip(narrow_keys, results[-len(narrow) :], strict=True)},
    }

    md: list[str] = [
        "# Discretization-aware sliding modes: implicit laws and time-delay estimation\n\n",
        "_Generated by `python docs/discretization.py`; edit the prose there._\n\n",
        INTRO,
        "## Every law, explicit, implicit and implicit + TDE\n\n",
        "Example 1 (`paper-3dof`: the disturbance, friction, gravity unknown to the controller; "
        f"{_JOB['duration'] or 20:g} s, default gains, the scenario's own controller options "
        "but for these); each cell is the worst joint's max |e| over t ≥ 2 s [rad] / the "
        "fraction of the control energy above 50 Hz, worst joint (as `tsmc run` and a study "
        "report it; above 0.1 the verdict says the command chatters). Barrier rows also "
        "give the guard events (samples with |s| ≥ ε after the "
        "switch, all joints).\n\n",
    ]
    for sensor, name in SENSORS.items():
        md.append(f"### {sensor} (`{name}`)\n\n")
        md.append("| law | discretization | " + " | ".join(f"{r:g} Hz" for r in rates) + " |\n")
        md.append("|---|---|" + "---|" * len(rates) + "\n")
        for law in laws:
            for variant in VARIANTS:
                cells = []
                for rate in rates:
                    r = grid_r[(name, law, variant, rate)]
                    if not r.ok:
                        cells.append("diverged")
                        continue
                    cell = f"{g(r.max_error().max())} / {g(r.hf_fraction_worst())}"
                    if r.guard_events is not None:
                        cell += f" ({int(r.guard_events.sum())} g.e.)"
                    cells.append(cell)
                md.append(f"| `{law}` | {variant} | " + " | ".join(cells) + " |\n")
        md.append("\n")
    md.append(GRID_NOTES)
    md.append(barrier_section(barrier_r, rates))

    md.append("## The targets, beside the prototype's numbers\n\n")
    md.append(
        "1 kHz, 20 s, metrics over t ≥ 2 s: max |e| per joint, the HF fraction's range over the "
        "joints, the TV averaged over them (the prototype's figures, from issue 10: an "
        "independent implementation of exactly this method).\n\n"
        "| run | max \\|e\\| [rad], tsmc | prototype | HF fraction, tsmc | prototype | "
        "TV [u/s], tsmc | prototype |\n|---|---|---|---|---|---|---|\n"
    )
    for (label, *_, e_p, hf_p, tv_p), r in zip(PROTOTYPE, target_r, strict=True):
        md.append(
            f"| {label} | {vec(r.max_error())} | {e_p} | {hf_range(r)} | {hf_p} | "
            f"{g(r.tv_per_s().mean())} | {tv_p} |\n"
        )
    md.append("\n" + TARGET_NOTES)

    md.append("## What the implicit method does not fix: measurement noise\n\n")
    md.append(NOISE_NOTES)
    md.append(
        "| law | τ [ms] | max \\|e\\| [rad] | HF fraction (range) | TV [u/s] (mean) |\n"
        "|---|---|---|---|---|\n"
    )
    for job, r in zip(taus, tau_r, strict=True):
        gains = ", ε = 0.02" if job[3] else ""
        md.append(
            f"| `{job[1]}`{gains} | {job[2]['tde_tau'] * 1e3:g} | {vec(r.max_error())} | "
            f"{hf_range(r)} | {g(r.tv_per_s().mean())} |\n"
        )
    md.append("\n![the trade-off of τ](figures/discretization_tau.png)\n\n")

    md.append("## The figures\n\n")
    md.append(FIGURE_NOTES)

    save_figures(grid_r, laws, tau_r, taus, torque_r, figures)
    (out / "discretization.md").write_text("".join(md))
    print(f"wrote {out / 'discretization.md'} and 3 figures")


def after_switch(r: tsmc.SimulationResult) -> tuple[float, float]:
    """The largest |s| after the barrier's switch, and the 99th percentile of |d| there.

    d is what explains each period on the nominal model, (s_{k+1} − s_k)/T + w_k, with
    w_k = D̂_psd sgn(s_k) the explicit `barrier` law's whole robust command after the switch
    (meaningful for explicit runs without TDE only); both the worst joint's.
    """
    T = 1.0 / r.control_rate
    s_max, d99 = 0.0, 0.0
    for i in range(r.s.shape[1]):
        on = r.switched[:-1, i]
        s = r.s[:, i]
        if not on.any():
            continue
        s_max = max(s_max, float(np.abs(s[1:][on]).max()))
        d = (s[1:] - s[:-1]) / T + r.dhat[:-1, i] * np.sign(s[:-1])
        d99 = max(d99, float(np.percentile(np.abs(d[on]), 99)))
    return s_max, d99


def barrier_section(runs: dict, rates) -> str:
    """The explicit barrier with its guard beside the implicit barrier, ε = 0.1 and 0.2."""
    lines = [BARRIER_NOTES]
    lines.append(
        "| ε | rate | largest stable \\|d\\| [rad/s²] | "
        + " | ".join(VARIANTS)
        + " |\n|---|---|---|"
        + "---|" * len(VARIANTS)
        + "\n"
    )
    for eps in (0.1, 0.2):
        for rate in rates:
            cells = []
            for variant in VARIANTS:
                r = runs[(eps, variant, rate)]
                if not r.ok:
                    cells.append("diverged")
                    continue
                cells.append(
                    f"{g(r.max_error().max())} / {g(r.hf_fraction_worst())} / "
                    f"{int(r.guard_events.sum())} / {g(after_switch(r)[0])}"
                )
            stable = math.sqrt(2 * eps * rate) - 1
            lines.append(f"| {eps:g} | {rate:g} Hz | {stable:.3g} | " + " | ".join(cells) + " |\n")
    low, high = min(rates), max(rates)
    mid = 1000.0 if 1000.0 in rates else high

    def of(variant: str) -> list[tsmc.SimulationResult]:
        return [r for (_, v, _), r in runs.items() if v == variant and r.ok]

    def error_range(variant: str) -> str:
        errors = [r.max_error().max() for r in of(variant)]
        return f"{g(min(errors))}–{g(max(errors))}"

    def events(variant: str, eps: float) -> str:
        return ", ".join(str(int(runs[(eps, variant, rate)].guard_events.sum())) for rate in rates)

    reference = runs[(0.2, "explicit", mid)]
    d99 = after_switch(reference)[1]
    T = 1.0 / reference.control_rate
    margin = math.sqrt(0.2 * T) - T / 2
    s_ratio = max(after_switch(r)[0] / eps for (eps, v, _), r in runs.items() if v == "explicit")
    hf_low = g(runs[(0.2, "explicit", low)].hf_fraction_worst())
    hf_mid = g(runs[(0.1, "explicit", mid)].hf_fraction_worst())
    hf_implicit = g(max(r.hf_fraction_worst() for r in of("implicit")))
    tde_events = sum(int(r.guard_events.sum()) for r in of("implicit + TDE"))
    lines.append(
        f"""
Each cell: the worst joint's max |e| over t ≥ 2 s [rad] / the HF fraction / the guard events
(all joints) / the largest |s| after the switch [rad/s]; λ = 8, so ε/λ = 0.0125 and 0.025 rad.
Example 1's disturbance after the switch reaches {d99:.3g} rad/s² (99th percentile, worst
joint, measured from the explicit run at ε = 0.2 and {mid:g} Hz as (s_{{k+1}} − s_k)/T + w_k),
so the explicit barrier's balance is stable only where the third column is above that; where
it is below only at the disturbance's peaks the balance is lost too briefly to matter, and the
guard keeps the band invariant up to √(4ε/T) − 1 in any case.

**Explicit, with the guard.** Where the condition fails, s oscillates about its balance and
reaches ε (the guard events), but the guard's gain of at most |s|/T brings it back to within a
period's disturbance of the surface: the largest |s| after the switch stays within
{g(s_ratio)} ε and the error within {error_range("explicit")} rad, near ε/λ, at every rate.
What the failure costs is chattering: an HF fraction of {hf_low} at {low:g} Hz (ε = 0.2) and
{hf_mid} at {mid:g} Hz (ε = 0.1).

**Implicit.** The implicit barrier never chatters (HF at most {hf_implicit}), but it plans on
the nominal model: its next s lies only about √(εT) − T/2 inside ε ({margin:.3g} rad/s at
ε = 0.2 and {mid:g} Hz), less than a period's disturbance T|d| ≈ {T * d99:.2g}, so it has guard
events at every rate ({events("implicit", 0.2)} at ε = 0.2 from {low:g} to {high:g} Hz, where
the explicit barrier has {events("explicit", 0.2)}) and an error of {error_range("implicit")}
rad. It removes the sampled instability at its root — its own command can never cross the
barrier — but not the disturbance the nominal model leaves out.

**Implicit + TDE.** With the disturbance estimated and fed forward the barrier holds only the
estimation residual: {tde_events} guard events in all these runs, and an error of
{error_range("implicit + TDE")} rad.

"""
    )
    return "".join(lines)


def save_figures(grid_r, laws, tau_r, taus, torque_r, figures: Path) -> None:
    """The accuracy–smoothness plot, the τ trade-off and theorem2's torque."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2), layout="constrained")
    markers = {"explicit": "o", "implicit": "s", "implicit + TDE": "^"}
    colors = {law: f"C{i}" for i, law in enumerate(laws)}
    axes = fig.subplots(1, 2)
    for ax, (sensor, name) in zip(axes, SENSORS.items(), strict=True):
        for law in laws:
            for variant, marker in markers.items():
                r = grid_r[(name, law, variant, 1000.0)]
                if not r.ok:
                    continue
                ax.loglog(
                    max(r.hf_fraction().max(), 1e-7),
                    r.max_error().max(),
                    marker,
                    color=colors[law],
                    label=law if variant == "explicit" and ax is axes[0] else None,
                    markersize=7,
                )
        ax.set_title(f"1 kHz, {sensor}: o explicit, ■ implicit, ▲ implicit + TDE", fontsize=9)
        ax.set_xlabel("HF fraction of u (worst joint; 1e-7 = none)")
        ax.set_ylabel("max |e| over t ≥ 2 s (worst joint) [rad]")
        ax.grid(True, which="both", alpha=0.3)
    fig.legend(loc="outside right center", fontsize=8)
    fig.savefig(figures / "discretization_accuracy_smoothness.png", dpi=110)

    fig = Figure(figsize=(10, 5.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for variant, r in zip(VARIANTS, torque_r, strict=True):
        window = (r.t >= 5.0) & (r.t < 6.0)
        for j, ax in enumerate(axes):
            ax.plot(r.t[window], r.u[window, j], label=variant, linewidth=0.8)
            ax.set_ylabel(f"u{j + 1} [N m]")
    axes[0].legend(fontsize=8, ncols=3)
    axes[0].set_title("theorem2 on Example 1 at 1 kHz: the torque over one second")
    axes[-1].set_xlabel("t [s]")
    fig.savefig(figures / "discretization_theorem2_torque.png", dpi=110)

    fig = Figure(figsize=(8, 3.8), layout="constrained")
    ax_e, ax_hf = fig.subplots(1, 2)
    for law in ("barrier", "theorem2"):
        rows = [(job[2]["tde_tau"], r) for job, r in zip(taus, tau_r, strict=True) if job[1] == law]
        tau_ms = [max(t * 1e3, 0.1) for t, _ in rows]
        ax_e.semilogy(tau_ms, [r.max_error().max() for _, r in rows], "o-", label=law)
        ax_hf.semilogy(tau_ms, [max(r.hf_fraction().max(), 1e-7) for _, r in rows], "o-")
    for ax, label in ((ax_e, "max |e| [rad]"), (ax_hf, "HF fraction")):
        ax.set_xscale("log")
        ax.set_xlabel("τ [ms] (0 drawn at 0.1)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    ax_e.legend(fontsize=8)
    fig.suptitle("implicit + TDE with 17-bit encoders: the filter's τ", fontsize=10)
    fig.savefig(figures / "discretization_tau.png", dpi=110)


INTRO = r"""
A controller runs at a rate. The paper's laws are continuous-time laws, and tsmc by
default applies them as a real controller would, sampled: the command of period k is the law at
the measured $s_k$, held for T (the *explicit*, forward-Euler reading). At a real controller's
rate that reading has two costs, both visible in [reproduction.md](reproduction.md): the sign
and power terms chatter (`theorem2` at 1 kHz: HF fraction 0.14, total variation 1e5 N m/s,
because $k\,\mathrm{sig}(s)^{1/3}$ has an infinite slope at s = 0), and the barrier law's
error has a floor near ε/λ. Smaller η buys accuracy with more chattering.

**The implicit method** (Acary and Brogliato, *Systems & Control Letters* 59, 2010; Huber,
Acary and Brogliato, *IEEE TAC* 61, 2016; Brogliato and Polyakov, "Digital implementation of
sliding-mode control via the implicit method: a tutorial", *IJRNC* 31, 2021) chooses the
command so that the *next* sample of s obeys the law. On the nominal model each law makes
$\dot s = -w + d$ over a period, w its robust part; the implicit law solves

$$x = \tilde s - T\,w(x), \qquad \tilde s = s_k, \qquad \operatorname{sgn}(0) = [-1, 1],$$

for $x = s_{k+1}$ and commands $w_k = (\tilde s - x)/T$. Each w is monotone, so there is exactly
one root (each piece's own, in `tsmc/control/pieces/`): the sign law becomes
$K\,\mathrm{sat}(\tilde s/(TK))$; the power rate plus sign term is a dead zone $|\tilde s| \le
T\hat D$ and otherwise $|x| + Tk|x|^r = |\tilde s| - T\hat D$ (a depressed cubic for r = 1/3,
solved by Cardano; safeguarded Newton for other r); the barrier after its switch, $w =
x/(\varepsilon - |x|)$, is the smaller root of $a^2 - (\varepsilon + T + |\tilde s|)a + |\tilde
s|\varepsilon = 0$, always in $[0, \varepsilon)$: the barrier's own command can never cross it;
the boundary layer is piecewise linear; computed torque has no sliding term (the option changes
nothing for it). Super-twisting is discretized backward in both s and its integral z (derived in
`tsmc/control/pieces/super_twisting.py`; the scheme of Brogliato, Polyakov and Efimov, *IEEE
TAC* 65, 2020, was not at hand to compare): it reaches the surface in one period, independently
of its gains, but the set-valued solve then resets z to $-\tilde s/T$, so without TDE |s| stays
at about $T|d|$ on the surface, where the explicit super-twisting with small gains keeps
$O(T^2)$ (and chatters with large ones). The adaptation of D̂ and the barrier's latch stay as
they are.

**Time-delay estimation** (Youcef-Toumi and Ito 1990; Jin et al., *IEEE TIE* 56(9), 2009)
estimates the lumped disturbance that explains the last period,
$\hat d_k = (s_k - s_{k-1})/T + r_{k-1}$ with $r_{k-1} = \hat d_{f,k-1} + w_{k-1}$ the whole
robust command of that period, optionally low-pass filtered ($\hat d_f \leftarrow a\hat d_f +
(1 - a)\hat d_k$, $a = e^{-T/\tau}$), and feeds it forward: $v = \ddot q_d - \lambda\dot e -
\hat d_f - w_k$. The sliding terms then only reject the estimation residual, of order
$T\dot d$, and the error becomes $O(T^2)$. It works with the explicit and the implicit law.

In tsmc: `TSMCController(..., discretization="implicit", estimator="tde", tde_tau=0.0)` (on
every law, both actuation kinds, both backends; `state.disturbance` is the estimate fed
forward), `tsmc.simulate(scenario, law, discretization=..., estimator=..., tde_tau=...)`, and
`tsmc run --discretization implicit --estimator tde --tde-tau S`. **When to choose implicit:**
on a real controller, at a rate you cannot raise, whenever the explicit law chatters; add TDE
when the disturbance is smooth and the sensors are good (or filtered with τ). The default stays
explicit: the paper as written.

"""

GRID_NOTES = r"""
**What the grid shows.** Implicit removes the sampled chattering of every sliding law at every
rate: the HF fraction of the chattering laws (0.04–0.6 for the power-rate laws, 0.9–0.98 for
the sign laws) becomes 1.3e-5 or less (clean sensors). The sign laws
(`theorem1`, `smc`) keep their accuracy (0.0024 rad at 1 kHz either way): their accuracy comes
from the gain K, not from the chattering. The power-rate laws lose some (`theorem2`: 0.008 →
0.010 rad at 1 kHz, 0.0092 → 0.019 at 250 Hz; the boundary layer 0.004 → 0.0063): the
explicit chattering of $k\,\mathrm{sig}(s)^{1/3}$ near s = 0 acts as extra gain; η buys it
back without chattering (next section). With TDE the error of the power-rate laws falls by
two to three orders of magnitude and is second order in T (`theorem2`: 2.3e-4, 5.9e-5,
1.5e-5, 3.8e-6 rad from 250 to 2000 Hz, a factor 4 per halving). The others level off: the
sign laws and the boundary layer at 1–3e-4 rad, reached at the plant's Coulomb friction
reversals, a step in the disturbance that TDE sees one period late and that the bounded gain
K then takes time to reject (`smc` with K = 300 instead of 30 reaches `theorem2`'s 1.5e-5);
super-twisting at 1.5e-5 from 1 kHz on; the barrier is first order (its gain near s = 0 is
only |s|/ε). Computed torque has no sliding term: implicit changes nothing for it, TDE turns its
0.28 rad (gravity unknown) into 2–3.4e-3.

The barrier's guard counts tell their own story; the next section puts the explicit barrier
and its guard beside the implicit barrier.

With 17-bit encoders and 1e-3 rad/s velocity noise, the explicit laws track as before, and the
implicit ones stay smooth at low rates but less so at high rates (`theorem2`: HF 1e-3 at
250 Hz, 1.8e-2 at 2 kHz; the sign laws up to 0.12): the noise on s, amplified by the law's gain
near s = 0 (1/T for the implicit sign law inside its layer), is what is left. TDE costs more:
it differentiates s (next section).

"""

TARGET_NOTES = r"""
tsmc's numbers agree with the prototype's to the digits it gives, within one unit of the last
digit (rounding: 8.05e-3 shows as 0.008 and 8.1e-3; the encoder run's draws), except the HF
fraction of the explicit law, 0.061–0.14 against 0.08–0.16 (0.092–0.19 against 0.10–0.20 with
encoders): the explicit law chatters, and the spectrum of a chattering signal moves with every
rounding of the command (the previous code's two backends already disagreed on it in the third
digit; see the CHANGELOG), and with the taper and window of the measure (tsmc: Hann-tapered,
mean removed, t ≥ 2 s, `tsmc.metrics`). Every target of the issue is met: implicit `theorem2`
has HF ≤ 1e-3 with max |e| 1.25× the explicit one (≤ 1.6×); with TDE, max |e| ≤ 5e-5 rad on
every joint; the barrier with TDE (ε = 0.02) 2.1e-4 rad (≤ 6e-4); with encoders and τ = 5 ms,
7.5e-4 rad (≤ 2e-3) and HF ≤ 1.1e-3 (≤ 5e-3).

"""

NOISE_NOTES = r"""
TDE differentiates the measured s: noise of standard deviation σ on s reaches the estimate as
about $\sqrt2\,\sigma/T$, which at 1 kHz turns the encoders' quantisation (4.8e-5 rad per
count) and the velocity noise (1e-3 rad/s) into an estimate noise of a few rad/s² that the
command feeds forward. The implicit method cannot remove it: it is in the measurement, not in
the sampling. The low-pass filter's τ trades it against accuracy — a larger τ smooths the
estimate but delays it by about τ, so the residual disturbance grows like $\tau\dot d$ (the
barrier with ε = 0.02: from τ = 0 to 20 ms the HF fraction falls a hundredfold and the error
grows sevenfold; `theorem2`'s own gain near s = 0 amplifies the noise more than its estimate
does, so τ helps it less):

"""

BARRIER_NOTES = r"""
## The barrier under sampling: the explicit guard beside the implicit barrier

After its switch the explicit barrier commands $w = \hat D_{psd}(s)\operatorname{sgn}(s)$,
$\hat D_{psd} = |s|/(\varepsilon - |s|)$, held for T. Against a constant d it balances at
$|s^*| = \varepsilon|d|/(1 + |d|)$, where the gain's slope is $(1 + |d|)^2/\varepsilon$, so the
sampled loop's multiplier there is $1 - T(1 + |d|)^2/\varepsilon$ and the balance is stable
only if

$$\varepsilon > \frac{T(1 + |d|)^2}{2}, \qquad |d| < \sqrt{2\varepsilon/T} - 1$$

(`tsmc/control/pieces/barrier.py`, errata E7,
`tests/test_barrier.py::test_sampled_barrier_equilibrium_is_stable_iff_eps_exceeds_t_one_plus_d_squared_over_two`).
Ovalle, González, Fridman and Haimovich (arXiv:2502.15201, 2025) show more generally that under
uniform sampling the continuous-time objective of barrier adaptation — |s| < ε against any
bounded disturbance — cannot be met, and relate the actuator capacity, the sampling period and
the barrier's width. Beyond the condition a sample can reach ε, where the barrier's formula is
singular or negative; tsmc's guard gives the gain at most |s|/T (and (1 − δ)/δ), so that one
period brings s at most to the surface on the nominal model, and with a constant d the band
stays invariant down to $\varepsilon > T(1 + |d|)^2/4$
(`tests/test_barrier.py::test_with_the_guard_the_band_is_invariant_down_to_half_the_stability_boundary`).
Earlier versions capped the gain at a fixed (1 − δ)/δ = 999: one capped step moved s by 999T,
1 rad/s at 1 kHz, 5–10 ε, and threw it across the band into a relay limit cycle. The previous
version of this page measured it: explicit, ε = 0.2, 0.19 rad of error and an HF fraction of 1
with 10350 guard events at 250 Hz, 0.031 rad with 672 at 500 Hz; with ε = 0.1 at 1 kHz |s|
reached 0.92 and the HF fraction 0.97 (CHANGELOG).

The implicit barrier solves for the next s instead, $x = \tilde s - T x/(\varepsilon - |x|)$,
whose root is always inside ε (`tests/test_implicit.py::test_implicit_barrier_is_never_crossed`):
stable at any T, without a guard. Example 1, the three discretizations side by side:

"""

FIGURE_NOTES = r"""
![accuracy against smoothness](figures/discretization_accuracy_smoothness.png)

Each point is a law at 1 kHz: explicit (circles) trade smoothness for accuracy along a line;
implicit (squares) moves every sliding law to the left (smooth) at about the same height;
implicit + TDE (triangles) moves them down by orders of magnitude.

![theorem2's torque, explicit and implicit](figures/discretization_theorem2_torque.png)

`theorem2`'s torque over one second: explicit, it chatters at the sampling rate; implicit,
the same law is a smooth signal; with TDE, the feedforward carries the disturbance.
"""


INTRO, GRID_NOTES, BARRIER_NOTES, TARGET_NOTES, NOISE_NOTES, FIGURE_NOTES = (
    text.lstrip("\n")
    for text in (INTRO, GRID_NOTES, BARRIER_NOTES, TARGET_NOTES, NOISE_NOTES, FIGURE_NOTES)
)


if __name__ == "__main__":
    main()
