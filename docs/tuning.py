"""Regenerate docs/tuning.md and its figures: gains found by Optuna (issue 28).

Run ``python docs/tuning.py`` (about 40 minutes on two cores; every tuning and held-out study
is kept in ``--work`` and resumed, so a second run only rewrites the page). Every number in
docs/tuning.md comes from this script; edit the prose here, not in the generated file.
``--quick`` runs a reduced set on short durations into a scratch directory
(``tests/test_docs.py`` runs it, so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np
from generating import g

import tsmc

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # benchmarks/, for the overhead

PAPER_D_HAT = [0.4338, 0.9665, 0.4142]
"""The final adaptation gains the paper reports for Example 1 (its Fig. 6)."""

THEOREM2 = {
    "lam": (2.0, 30.0),
    "mu": ("log", 0.01, 10.0),
    "eta": ("log", 1e-4, 1.0),
    "psi": ("log", 1e-3, 10.0),
    "m": [5, 7, 9],
    "n": [3, 5, 7],
}
"""theorem2's space (b stays 1: the only odd b below m/n for these exponents)."""
SPACES = {
    "theorem2": THEOREM2,
    "barrier": {**THEOREM2, "eps": ("log", 1e-3, 1.0)},
    "super_twisting": {"lam": (2.0, 30.0), "k1": ("log", 0.5, 200.0), "k2": ("log", 1.0, 2000.0)},
    "smc": {"lam": (2.0, 30.0), "K": ("log", 0.1, 300.0)},
}
PAPER_DRAWS = {"link_mass_scale": ("uniform", 0.8, 1.2)}
PANDA_DRAWS = {"link_mass_scale": ("uniform", 0.8, 1.2), "payload.mass": ("uniform", 0.0, 2.0)}
EXPLICIT = {"discretization": "explicit", "estimator": None}
IMPLICIT_TDE = {"discretization": "implicit", "estimator": "tde"}
HF_BOUND = 0.05
HELD_OUT = {"samples": 16, "seed": 1000}
"""Fresh draws the tunings never saw: another seed, twice as many."""


def tunings(quick: bool) -> dict[str, dict]:
    """Every tuning of the page: ``{key: tune's arguments}``."""
    trials = (lambda n: 4) if quick else (lambda n: n)
    samples, duration = (2, 1.0) if quick else (8, 4.0)
    constrained = {"constraints": {"hf_fraction": HF_BOUND, "failures": 0}}
    jobs = {
        "paper explicit": dict(scenario="paper-3dof", law="theorem2", trials=trials(200),
                               perturb=PAPER_DRAWS, **constrained, **EXPLICIT),
        "paper implicit + TDE": dict(scenario="paper-3dof", law="theorem2", trials=trials(100),
                                     perturb=PAPER_DRAWS, **constrained, **IMPLICIT_TDE),
    }  # fmt: skip
    for law in ("theorem2",) if quick else ("theorem2", "barrier", "super_twisting"):
        jobs[f"panda {law}"] = dict(scenario="panda-tracking", law=law, trials=trials(60),
                                    perturb=PANDA_DRAWS, **constrained, **EXPLICIT)  # fmt: skip
    for law in ("theorem2",) if quick else ("theorem2", "smc"):
        jobs[f"front {law}"] = dict(scenario="paper-3dof", law=law, trials=trials(60),
                                    objective=["max_error:p95", "hf_fraction:p95"],
                                    perturb=PAPER_DRAWS, samples=4 if not quick else 2,
                                    constraints={"failures": 0}, **EXPLICIT)  # fmt: skip
    for job in jobs.values():
        job.setdefault("samples", samples)
        job.update(space=SPACES[job["law"]], duration=duration, seed=0)
    return jobs


def run_tuning(key: str, job: dict, work: Path) -> tuple[tsmc.Tuning, float]:
    """The tuning (resumed from ``work``), and the seconds its trials took (from its journal)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tuning = tsmc.tune(**job, executor="processes", workers=2, out=work / _slug(key))
    return tuning, float(tuning.trials["seconds"].sum())


def held_out(job: dict, gains: dict, work: Path, name: str, quick: bool) -> dict:
    """p95 max|e|, p95 HF and the failures of ``gains`` on fresh draws (a kept study)."""
    samples = 2 if quick else HELD_OUT["samples"]
    options = {k: v for k, v in job.items() if k in ("discretization", "estimator")}
    grid = {k: [v] for k, v in {**options, **gains}.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = tsmc.sweep(job["scenario"], job["law"], grid=grid, samples=samples,
                           perturb=job["perturb"], seed=HELD_OUT["seed"],
                           duration=job["duration"], executor="processes", workers=2,
                           out=work / "held-out" / name)  # fmt: skip
    runs = study.runs
    ok = runs["status"] == "ok"
    return {
        "max_error": float(np.percentile(runs["max_error"][ok], 95)) if ok.any() else math.inf,
        "hf": float(np.percentile(runs["hf_fraction"][ok], 95)) if ok.any() else math.inf,
        "failures": int((~ok).sum()),
        "runs": len(runs),
    }


def final_dhat(law: str, gains: dict, options: dict, quick: bool) -> list[float] | None:
    """D̂ at the end of Example 1 (20 s, nominal) with ``gains``: the paper's Fig. 6."""
    sc = tsmc.scenario("paper-3dof")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = tsmc.simulate(sc, law, duration=2.0 if quick else sc.duration, **options, **gains)
    dhat = r.final_dhat()
    return None if dhat is None else [float(v) for v in dhat]


def default_gains(job: dict) -> dict:
    """The scenario's gains for the law (what `tsmc run` uses), the law's defaults beneath."""
    from tsmc.control.laws import make_gains

    base = make_gains(job["law"])
    names = [f for f in base.__dataclass_fields__]
    own = tsmc.scenario(job["scenario"]).gains_for(job["law"])
    return {name: own.get(name, getattr(base, name)) for name in names}


def _slug(key: str) -> str:
    return key.replace(" + ", "-").replace(" ", "-")


def main() -> None:
    """Run every tuning, its held-out studies, and write the page."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where tuning.md goes")
    parser.add_argument("--work", type=Path, default=HERE.parent / ".tuning-work",
                        help="where the tunings are kept (and resumed)")  # fmt: skip
    args = parser.parse_args()
    work = args.work if not args.quick else args.out / "work"
    jobs = tunings(args.quick)
    results = {}
    for key, job in jobs.items():
        tuning, seconds = run_tuning(key, job, work)
        entry = {"tuning": tuning, "seconds": seconds, "job": job}
        if len(tuning.objectives) == 1 and tuning.best is not None:
            defaults = default_gains(job)
            entry["held"] = {
                "default": held_out(job, defaults, work, f"{_slug(key)}-default", args.quick),
                "tuned": held_out(job, tuning.best, work, f"{_slug(key)}-tuned", args.quick),
            }
            entry["defaults"] = defaults
        results[key] = entry
        print(f"{key}: {len(tuning.trials)} trials, {seconds:.0f} s", flush=True)
    for key in ("paper explicit", "paper implicit + TDE"):
        entry = results[key]
        options = {k: v for k, v in entry["job"].items() if k in ("discretization", "estimator")}
        entry["dhat"] = {
            "default": final_dhat("theorem2", entry["defaults"], options, args.quick),
            "tuned": final_dhat("theorem2", entry["tuning"].best, options, args.quick),
        }
    overhead = _overhead(args.quick)
    figures = args.out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    for key, entry in results.items():
        kind = "pareto" if len(entry["tuning"].objectives) > 1 else "history"
        entry["tuning"].plot(kind).savefig(figures / f"tuning_{_slug(key)}.png", dpi=110)
    (args.out / "tuning.md").write_text(report(results, overhead, args.quick))
    print(f"wrote {args.out / 'tuning.md'}")


def _overhead(quick: bool):
    from benchmarks import studies

    if quick:
        return studies.tuning_overhead(trials=2, samples=2, duration=1.0, repeat=1)
    return studies.tuning_overhead(trials=6, samples=8, duration=4.0, repeat=3)


# --- the page -----------------------------------------------------------------------------


def report(results: dict, overhead, quick: bool) -> str:
    """The page, from the tunings' figures."""
    md = [
        "# Tuning: robust gains found by Optuna\n\n",
        "_Generated by `python docs/tuning.py`; edit the prose there._\n\n",
        METHOD,
        "\n## Targets\n\n",
        targets(results, overhead),
        "\n## Example 1: what tuning finds for `theorem2`\n\n",
        PAPER.format(hf=HF_BOUND, paper=PAPER_D_HAT),
        paper_table(results),
        paper_after(results),
        "\n## The panda with mismatch: three laws, tuned against their defaults\n\n",
        PANDA.format(hf=HF_BOUND),
        panda_table(results),
        panda_after(results),
        "\n## Accuracy against chattering: the Pareto front of the explicit laws\n\n",
        FRONT,
        front_tables(results),
        "\n## How long it took\n\n",
        timing_table(results, overhead),
        "\n## Gains in the table\n\n",
        gains_table(results),
    ]
    if quick:
        md.insert(2, "_(--quick: a reduced set on short runs; not the page's figures.)_\n\n")
    return "".join(md)


def _held(entry: dict, which: str) -> str:
    """``p95 max|e| / p95 HF`` on the held-out draws, and what breaks the constraints."""
    h = entry["held"][which]
    fail = f", {h['failures']} of {h['runs']} failed" if h["failures"] else ""
    bound = (entry["job"].get("constraints") or {}).get("hf_fraction")
    breaks = f" (HF > {bound:g})" if bound is not None and h["hf"] > bound else ""
    return f"{g(h['max_error'])} / {g(h['hf'])}{breaks}{fail}"


def _best_value(entry: dict) -> str:
    tuning = entry["tuning"]
    feasible = tuning.trials[tuning.trials["feasible"]]
    if not len(feasible):
        return "none feasible"
    return g(float(feasible[tuning.objectives[0]].min()))


def paper_table(results: dict) -> str:
    """Example 1's table: tuned and default gains, held out, and the final D̂."""
    lines = [
        "| form | tuned on its draws (p95 max\\|e\\| [rad]) | held out: defaults (p95 max\\|e\\| "
        "/ p95 HF) | held out: tuned | final D̂, defaults | final D̂, tuned |\n",
        "|---|---|---|---|---|---|\n",
    ]
    for key in ("paper explicit", "paper implicit + TDE"):
        e = results[key]
        lines.append(
            f"| {key.removeprefix('paper ')} | {_best_value(e)} | {_held(e, 'default')} | "
            f"{_held(e, 'tuned')} | {_vector(e['dhat']['default'])} | "
            f"{_vector(e['dhat']['tuned'])} |\n"
        )
    lines.append(_histories(results, "paper "))
    return "".join(lines)


def _histories(results: dict, prefix: str) -> str:
    """Links to the history figures of the tunings whose key starts with ``prefix``."""
    links = ", ".join(
        f"[{key.removeprefix(prefix)}](figures/tuning_{_slug(key)}.png)"
        for key in results
        if key.startswith(prefix)
    )
    return f"\nThe trials one by one: {links}.\n"


def _vector(values) -> str:
    return "—" if values is None else "[" + ", ".join(g(v, 3) for v in values) + "]"


def paper_after(results: dict) -> str:
    """Whether the paper's final D̂ is reached, in the runs' figures."""
    explicit = results["paper explicit"]
    d = explicit["dhat"]["tuned"]
    pairs = [] if d is None else list(zip(d, PAPER_D_HAT, strict=True))
    reached = bool(pairs) and all(0.5 <= v / p <= 2.0 for v, p in pairs)
    held = explicit["held"]["tuned"]
    margin = ""
    if held["hf"] > HF_BOUND:
        margin = (
            f"On the fresh draws the tuned explicit gains' p95 HF is {g(held['hf'])}, above the "
            f"{HF_BOUND:g} they were held to: the constrained optimum sits on the bound, and "
            "draws the tuning never saw cross it. Tune against a tighter bound than the one "
            "you need (or more draws). "
        )
    return (
        "\nThe defaults are the paper's gains too: its printed λ, μ, m, n with tsmc's choices "
        "for the rest are tsmc's defaults for `theorem2`. "
        + margin
        + "Is the paper's final D̂ reached? "
        + ("Within a factor of two on every joint: " if reached else "No: ")
        + f"the tuned explicit law ends Example 1 at D̂ = {_vector(d)} against the paper's "
        f"{_vector(PAPER_D_HAT)}. D̂ only grows (D̂' = ψ|s|^(m/n−1)), so its final value is "
        "the integral of the reaching phase and the residual |s|: it follows ψ, which the "
        "tuning chooses for accuracy, not to match a figure (docs/reproduction.md).\n"
    )


def panda_table(results: dict) -> str:
    """The panda's table: each law tuned against its defaults, held out."""
    lines = [
        "| law (explicit) | tuned on its draws | held out: defaults (p95 max\\|e\\| [rad] / p95 "
        "HF) | held out: tuned | held-out gain |\n|---|---|---|---|---|\n"
    ]
    for key, e in results.items():
        if not key.startswith("panda "):
            continue
        d, t = e["held"]["default"], e["held"]["tuned"]
        ratio = d["max_error"] / t["max_error"] if t["max_error"] > 0 else math.inf
        lines.append(
            f"| `{e['job']['law']}` | {_best_value(e)} | {_held(e, 'default')} | "
            f"{_held(e, 'tuned')} | {g(ratio, 3)}× |\n"
        )
    lines.append(_histories(results, "panda "))
    lines.append(
        "\nA default that breaks the HF bound (marked) is no point of comparison for gains held "
        "to it: its accuracy is bought with chattering. Where the defaults chatter the tuned "
        "gains are both smoother and more accurate; where they do not chatter much, the bound "
        "can cost accuracy (the held-out gain below 1×).\n"
    )
    return "".join(lines)


def panda_after(results: dict) -> str:
    """The 2× target on the held-out draws, in figures."""
    e = results.get("panda theorem2")
    if e is None:
        return ""
    d, t = e["held"]["default"], e["held"]["tuned"]
    ratio = d["max_error"] / t["max_error"]
    met = ratio >= 2.0 and t["hf"] <= HF_BOUND
    return (
        f"\nThe target — tuned gains reduce the held-out p95 max|e| of explicit `theorem2` "
        f"under HF ≤ {HF_BOUND:g} at least 2× against the default gains — is "
        f"{'met' if met else '**not met**'}: {g(ratio, 3)}× ({g(d['max_error'])} → "
        f"{g(t['max_error'])} rad, HF {g(t['hf'])}). The held-out draws are another seed and "
        "twice as many as the tuning's: the gains are not fitted to the draws they were found "
        "on (the two columns differ by what 16 fresh draws add to the tail).\n"
    )


def front_tables(results: dict) -> str:
    """Each front's points and their gains."""
    lines = []
    for key, e in results.items():
        if not key.startswith("front "):
            continue
        tuning = e["tuning"]
        a, b = tuning.objectives
        lines.append(
            f"\n**`{tuning.law}`** ({len(tuning.trials)} trials, {e['job']['samples']} draws; "
            f"[figure](figures/tuning_{_slug(key)}.png)): the front, p95 max\\|e\\| [rad] "
            "against p95 HF\n\n| p95 max\\|e\\| | p95 HF | gains |\n|---|---|---|\n"
        )
        names = [c for c in tuning.trials.columns if c not in ("trial", "feasible", "seconds")]
        names = [c for c in names if c not in (a, b)]
        for _, row in tuning.pareto.iterrows():
            gains = ", ".join(f"{n} = {g(float(row[n]), 3)}" for n in names)
            lines.append(f"| {g(row[a])} | {g(row[b])} | {gains} |\n")
    return "".join(lines) + FRONT_AFTER


def timing_table(results: dict, overhead) -> str:
    """How long each tuning took, and the tuning layer's overhead."""
    lines = [
        "On this machine's 2 cores (`executor=\"processes\", workers=2`), each tuning's "
        "trials (the sum of their wall times, from the journal):\n\n"
        "| tuning | trials × draws × simulated | wall [s] |\n|---|---|---|\n"
    ]
    for key, e in results.items():
        job = e["job"]
        lines.append(
            f"| {key} | {len(e['tuning'].trials)} × {job['samples']} × {job['duration']:g} s | "
            f"{e['seconds']:.0f} |\n"
        )
    per, one = overhead["per trial"], overhead["one sweep"]
    lines.append(
        "\nWhat the tuning costs beyond its runs (`benchmarks/studies.py`, `tuning_overhead`: "
        "6 trials of 8 draws of 4 s of paper-3dof on 2 workers, on disk, 3 rounds side by "
        f"side): over the same runs made as one sweep per trial, {per.cell()}× "
        f"({per.a_us / 1e6:.1f} s against {per.b_us / 1e6:.1f} s): the sampler, the journal and "
        f"the scoring cost next to nothing. Over one sweep of every trial's gains, {one.cell()}× "
        f"({one.a_us / 1e6:.1f} s against {one.b_us / 1e6:.1f} s): making the trials one at a "
        "time costs a pool forked per trial (about 0.1 s) and its workers' idle time while a "
        "trial's last runs finish (8 runs on 2 workers end when the slower worker does), which "
        "a model-based sampler cannot avoid without guessing trials ahead; the shorter the "
        "trial, the larger its share.\n"
    )
    return "".join(lines)


def gains_table(results: dict) -> str:
    """The defaults and the tuned gains of every single-objective tuning, and the edges hit."""
    lines = ["| tuning | defaults | tuned | at a range's edge |\n|---|---|---|---|\n"]
    for key, e in results.items():
        if "defaults" not in e:
            continue
        tuned = e["tuning"].best or {}
        edges = ", ".join(at_edge(tuned, e["job"]["space"])) or "—"
        lines.append(f"| {key} | {_gains(e['defaults'])} | {_gains(tuned)} | {edges} |\n")
    lines.append(EDGES)
    return "".join(lines)


def at_edge(gains: dict, space: dict) -> list[str]:
    """The tuned gains within 5 % of their range's end (on its scale): the range held them."""
    edges = []
    for name, spec in space.items():
        if isinstance(spec, list) or name not in gains:
            continue
        log = len(spec) == 3
        low, high = spec[1:] if log else spec
        value = float(gains[name])
        if log:
            low, high, value = math.log(low), math.log(high), math.log(value)
        where = (value - low) / (high - low)
        if where <= 0.05 or where >= 0.95:
            edges.append(f"{name} ({'low' if where <= 0.05 else 'high'})")
    return edges


def _gains(gains: dict) -> str:
    return ", ".join(
        f"{k} = {g(v, 3) if isinstance(v, float) else json.dumps(v)}" for k, v in gains.items()
    )


def targets(results: dict, overhead) -> str:
    """The issue's targets, each with what was measured."""
    lines = ["| target | measured | met |\n|---|---|---|\n"]
    e = results.get("panda theorem2")
    if e is not None:
        d, t = e["held"]["default"], e["held"]["tuned"]
        ratio = d["max_error"] / t["max_error"]
        met = ratio >= 2.0 and t["hf"] <= HF_BOUND
        lines.append(
            f"| the panda with mismatch: tuned explicit `theorem2` ≥ 2× lower held-out p95 "
            f"max\\|e\\| than the defaults under HF ≤ {HF_BOUND:g} | {g(ratio, 3)}×, HF "
            f"{g(t['hf'])} | {'yes' if met else '**no**'} |\n"
        )
    p = results["paper explicit"]
    job = p["job"]
    big = len(p["tuning"].trials) == 200 and job["samples"] == 8 and job["duration"] == 4.0
    lines.append(
        f"| 200 trials × 8 draws of 4 s of paper-3dof on 2 workers < 20 min | "
        f"{len(p['tuning'].trials)} × {job['samples']} × {job['duration']:g} s: "
        f"{p['seconds'] / 60:.1f} min | "
        f"{'yes' if big and p['seconds'] < 1200 else ('**no**' if big else '—')} |\n"
    )
    lines.append(
        "| a resumed tuning redoes no finished trial | tests/test_tune.py (resume; SIGINT to "
        "`tsmc tune`, then the rerun: the same trials and best as one run through) | yes |\n"
    )
    per, one = overhead["per trial"], overhead["one sweep"]
    lines.append(
        f"| the tuning layer's overhead over the same runs as a sweep ≤ 10 % | {per.cell()}× "
        f"over one sweep per trial ({one.cell()}× over one sweep of all: "
        f"[why](#how-long-it-took)) | {'yes' if per.median <= 1.10 else '**no**'} |\n"
    )
    return "".join(lines)


EDGES = """
A gain that ends at its range's edge was held there by the range, not chosen by the law's
behaviour: a wider range may do better (λ above all: the error falls as the surface steepens,
until the sampling or the drives stop it).
"""

METHOD = """\
`tsmc.tune(scenario, law, space, objective=..., constraints=..., samples=8, perturb=...,
trials=200)` asks Optuna (its TPE sampler; for several objectives, the same sampler's
multi-objective form) for gains, and runs each set as a small study (`tsmc.sweep`) of
`samples` draws of the mismatch — the **same** draws for every trial, so trials compare on the
same arms. A trial's score is a statistic of its study's table (default the 95th percentile
over the draws of the worst joint's max|e|; a failed draw scores inf); constraints bound other
statistics (here HF ≤ 0.05 and no failed draw). The space holds the law's own constraints by
construction: the odd exponents (m, n) are one choice among the pairs the law accepts, and every
range is checked at both ends against the law's validation, so no trial has an invalid gain.
Under `out/` live Optuna's journal, `tuning.json` (a resume must be the same call) and each
trial's study (`trials/<k>/`, a sweep's layout); trial k's sampler is seeded by (seed, k) and
sees only the finished trials, so a tuning interrupted (Ctrl-C, a crash) and resumed makes the
trials an uninterrupted one makes. `tsmc tune SPEC.toml` does the same from a file
(examples/studies/tune_theorem2.toml) and prints the best gains as TOML and as Python.

Every tuned gain set is then run again on **16 fresh draws** (another seed) with the default
gains beside it: the held-out columns below, the ones that say whether the tuning overfitted.
"""

PAPER = """\
Example 1 (paper-3dof, its disturbance), every link's mass and inertia drawn in ±20 %, 4 s
(the window t ≥ 2 s), `theorem2` explicit and implicit + TDE; tuned over λ, μ, η, ψ and the
exponents (m, n) under HF ≤ {hf:g} and no failed draw. The last two columns run the nominal
Example 1 for its 20 s and report D̂ at the end (the paper: {paper}).

"""

PANDA = """\
panda-tracking (its 1 kg payload and disturbance) with every link's mass drawn in ±20 % and a
payload of 0–2 kg, 4 s, each law **explicit without an estimator** (the form that needs its
gains most), tuned under HF ≤ {hf:g} and no failed draw; the defaults are panda-tracking's
gains (what `tsmc run` uses), the law's defaults beneath.

"""

FRONT = """\
The accuracy a law can buy with chattering, and the chattering it must accept for accuracy:
both objectives at once (p95 max|e| and p95 HF over 4 draws of paper-3dof), explicit, no
constraint but no failed draw. A point on the front is a set of gains no other trial beats on
both.
"""

FRONT_AFTER = """
Where a front is short, the law's accuracy and its smoothness hardly trade: the gains that
track best also chatter least, and the rest are dominated. Where it is long, choose on it.
"""


if __name__ == "__main__":
    main()
