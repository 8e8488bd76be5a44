"""``python -m benchmarks [--quick] [--write-docs]``: run every benchmark and print the tables."""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

import numpy as np
import pinocchio as pin

import tsmc
import tsmc.step

from . import engines, imports, latency, loop, scaling, simulation, studies

DOCS = Path(__file__).resolve().parents[1] / "docs"
BEGIN, END = "<!-- begin: python -m benchmarks --write-docs -->", "<!-- end -->"


def machine() -> str:
    """One line describing where the numbers were taken."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy "
        f"{np.__version__}, pinocchio {pin.__version__}, tsmc {tsmc.__version__}"
    )


def load() -> str:
    """The 1-minute load average (other processes share the cores), or ``?``."""
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:
        return "?"


def numba_version() -> str:
    """``, numba X`` if numba is installed, else nothing."""
    if not tsmc.step.available():
        return ""
    import numba

    return f", numba {numba.__version__}"


def main() -> None:
    """Run the benchmarks; print markdown tables (and write docs/benchmarks.md if asked)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="few repetitions (smoke test)")
    parser.add_argument("--write-docs", action="store_true", help="write docs/benchmarks.md")
    args = parser.parse_args()
    number, repeat = (200, 3) if args.quick else (2000, 15)
    robots = ["panda", "mobayen2021_3dof"] if args.quick else latency.ROBOTS
    laws = ["theorem2", "barrier"] if args.quick else list(tsmc.LAWS)

    backends = ["numba", "python"] if tsmc.step.available() else ["python"]
    out = [f"Machine: {machine()}{numba_version()}; load average {load()} at the start", ""]
    imp, python = imports.import_ratio(repeat=5 if args.quick else 31)
    out.append("### import tsmc / import pinocchio, numpy (fresh interpreters, median [10–90 %])")
    out.append("")
    out.append("| ratio | import tsmc [ms] | import pinocchio, numpy [ms] | python -c pass [ms] |")
    out.append("|---|---|---|---|")
    out.append(
        f"| {imp.cell()} | {imp.a_us / 1e3:.0f} | {imp.b_us / 1e3:.0f} | {python / 1e3:.0f} |"
    )
    out.append("")
    for backend in backends:
        fa = latency.fully_actuated(robots, laws, number, repeat, backend)
        out.append(
            f"### compute() / one pin.rnea, fully actuated, backend `{backend}` (median [10–90 %])"
        )
        out.append("")
        out.append("| law | " + " | ".join(robots) + " |")
        out.append("|---" * (len(robots) + 1) + "|")
        for law in laws:
            out.append(f"| `{law}` | " + " | ".join(fa[r][law].cell() for r in robots) + " |")
        rnea = " | ".join(f"{fa[r][laws[0]].b_us:.2f}" for r in robots)
        out.append(f"| rnea [µs] | {rnea} |")
        out.append("")
    forms = latency.call_forms(
        number=400 if args.quick else 4000, repeat=3 if args.quick else 21, backend=backends[0]
    )
    out.append(
        f"### compute() / one pin.rnea on the panda, by form of the call, backend `{backends[0]}` "
        "(median [10–90 %])"
    )
    out.append("")
    out.append("| form of the call | `theorem2` | `barrier` | compute [µs] | rnea [µs] |")
    out.append("|---|---|---|---|---|")
    for form in latency.CALL_FORMS:
        t2, barrier = forms["theorem2", form], forms["barrier", form]
        out.append(f"| {form} | {t2.cell()} | {barrier.cell()} | {t2.a_us:.2f} | {t2.b_us:.2f} |")
    out.append("")
    ticks = loop.in_loop(ticks=20 if args.quick else 300, rounds=1 if args.quick else 5)
    out.append(
        "### compute() inside a 1 kHz loop on the panda (`theorem2`, backend "
        f"`{tsmc.TSMCController('panda', 'theorem2').backend}`; the call alone, µs)"
    )
    out.append("")
    out.append("| between two calls | median [10–90 %] | p99 | / back to back |")
    out.append("|---|---|---|---|")
    tight = next(iter(ticks.values()))[0]
    for name, (median, p10, p90, p99) in ticks.items():
        out.append(
            f"| {name} | {median:.1f} [{p10:.1f}–{p90:.1f}] | {p99:.0f} | {median / tight:.1f} |"
        )
    out.append("")
    disc = latency.discretized(number=number, repeat=repeat, backends=backends)
    out.append("### compute() / one pin.rnea on the panda, by discretization (median [10–90 %])")
    out.append("")
    out.append("| law | discretization | " + " | ".join(f"`{b}`" for b in backends) + " |")
    out.append("|---|---|" + "---|" * len(backends))
    for law in ("theorem2", "barrier"):
        for name in latency.DISCRETIZATIONS:
            cells = " | ".join(disc[law, name, b].cell() for b in backends)
            out.append(f"| `{law}` | {name} | {cells} |")
    out.append("")
    held = latency.drives(number=number, repeat=repeat, backend=backends[0])
    out.append(
        "### compute() / one pin.rnea on the panda on real drives: implicit + TDE with effort "
        f"limits, a rate limit and a delay (issue 24), backend `{backends[0]}` (median [10–90 %])"
    )
    out.append("")
    out.append("| options | `theorem2` | `barrier` | held at a limit every call: `theorem2` |")
    out.append("|---|---|---|---|")
    for name in latency.DRIVES:
        t2, barrier, worst = (
            held[law, name, h]
            for law, h in (("theorem2", False), ("barrier", False), ("theorem2", True))
        )
        limited = name != next(iter(latency.DRIVES))
        out.append(
            f"| {name} | {t2.cell()} | {barrier.cell()} | {worst.cell() if limited else '—'} |"
        )
    out.append("")
    sensing = latency.sensing(number=number, repeat=repeat, backend=backends[0])
    out.append(
        "### compute() / one pin.rnea on the panda with each estimator (issue 25): the implicit "
        f"law, backend `{backends[0]}` (median [10–90 %]); `q, None`: no velocity given"
    )
    out.append("")
    out.append("| estimator | call | `theorem2` | `barrier` |")
    out.append("|---|---|---|---|")
    for name in latency.SENSING:
        for form in ("q, dq", "q, None"):
            if ("theorem2", name, form) in sensing:
                t2, barrier = sensing["theorem2", name, form], sensing["barrier", name, form]
                out.append(f"| {name} | `{form}` | {t2.cell()} | {barrier.cell()} |")
    out.append("")
    task = latency.task_space(number=number, repeat=repeat, backend=backends[0])
    out.append(
        "### TaskSpaceController.compute() / one pin.rnea on the panda (issue 27): implicit + "
        f"TDE, the hand's position or pose, backend `{backends[0]}` (median [10–90 %]; the "
        "issue's target for a pose task: 6x)"
    )
    out.append("")
    out.append("| law | position | pose |")
    out.append("|---|---|---|")
    for law in dict.fromkeys(law for law, _ in task):
        out.append(f"| `{law}` | {task[law, 'position'].cell()} | {task[law, 'pose'].cell()} |")
    out.append("")
    out.append("Each piece of the pose task's call on its own, / one pin.rnea (`theorem2`):")
    out.append("")
    out.append("| piece | ratio |")
    out.append("|---|---|")
    pieces = latency.task_space_pieces(number=number, repeat=repeat, backend=backends[0])
    for piece, r in pieces.items():
        out.append(f"| {piece} | {r.cell()} |")
    out.append("")
    ua = latency.underactuated(laws, number, repeat)
    out.append("### compute() / one pin.rnea, underactuated pendulum (PFL) (median [10–90 %])")
    out.append("")
    out.append("| law | ratio | compute [µs] |")
    out.append("|---|---|---|")
    for law, r in ua.items():
        out.append(f"| `{law}` | {r.cell()} | {r.a_us:.1f} |")
    out.append("")
    sim = simulation.per_period(steps=300 if args.quick else 2000, repeat=3 if args.quick else 7)
    out.append(
        "### simulate() per control period / bare RK4 loop (theorem2, 1 substep, backend "
        f"`{backends[0]}` in both, median [10–90 %])"
    )
    out.append("")
    out.append("| scenario | ratio | simulate [µs/period] | bare [µs/period] |")
    out.append("|---|---|---|---|")
    for name, r in sim.items():
        out.append(f"| {name} | {r.cell()} | {r.a_us:.1f} | {r.b_us:.1f} |")
    out.append("")
    over = simulation.over_dynamics(
        backends=backends, steps=300 if args.quick else 2000, repeat=3 if args.quick else 7
    )
    out.append(
        "### simulate() per control period / compute() + 4 pin.aba (theorem2, 1 substep, "
        "median [10–90 %])"
    )
    out.append("")
    out.append("| scenario | backend | ratio | simulate [µs/period] | compute + 4 aba [µs] |")
    out.append("|---|---|---|---|---|")
    for (name, backend), r in over.items():
        out.append(f"| {name} | `{backend}` | {r.cell()} | {r.a_us:.1f} | {r.b_us:.1f} |")
    out.append("")
    if engines.available():
        out += engines.table(
            engines.mujoco_over_pinocchio(
                number=100 if args.quick else 500, repeat=3 if args.quick else 9
            )
        )
    if studies.available():
        runs, lengths = (4, (0.2, 0.5)) if args.quick else (16, (0.5, 2.0))
        out += studies.table(
            {
                d: studies.overhead(runs=runs, duration=d, repeat=1 if args.quick else 7)
                for d in lengths
            },
            studies.scaling(runs=runs, duration=lengths[-1], repeat=1 if args.quick else 5),
            studies.memory(sizes=(2, 4) if args.quick else (8, 32)),
            runs,
            lengths[-1],
        )
        if studies.tuning_available():
            trials, samples, length = (3, 2, 1.0) if args.quick else (6, 8, 4.0)
            ratios = studies.tuning_overhead(trials=trials, samples=samples, duration=length,
                                             repeat=1 if args.quick else 3)  # fmt: skip
            out += [
                f"### Tuning: `tsmc.tune` over the same {trials} × {samples} runs made as "
                f"sweeps (paper-3dof, {length:g} s each, 2 workers, on disk; issue 28's target: "
                "at most 1.1× over one sweep per trial)",
                "",
                "| against | ratio | tune [s] | sweeps [s] |",
                "|---|---|---|---|",
            ]
            for name, r in ratios.items():
                out.append(f"| {name} | {r.cell()} | {r.a_us / 1e6:.1f} | {r.b_us / 1e6:.1f} |")
            out.append("")
    sizes = (2, 8, 16) if args.quick else (2, 4, 6, 8, 12, 16, 20, 25, 30)
    laws2 = ("theorem2", "barrier")
    rows = scaling.grow(sizes, laws2, 200 if args.quick else 2000, backends)
    columns = [(law, b) for law in laws2 for b in backends]
    out.append("### Growth with the number of joints (best of 5 per robot, side by side)")
    out.append("")
    out.append(
        "| robot | nv | rnea [µs] | "
        + " | ".join(f"{law} {b} / rnea" for law, b in columns)
        + " | "
        + " | ".join(f"theorem2 {b} − rnea [µs]" for b in backends)
        + " |"
    )
    out.append("|---" * (3 + len(columns) + len(backends)) + "|")
    for name, nv, rnea, costs in rows:
        out.append(
            f"| {name} | {nv} | {rnea:.2f} | "
            + " | ".join(f"{costs[c] / rnea:.2f}" for c in columns)
            + " | "
            + " | ".join(f"{costs['theorem2', b] - rnea:.2f}" for b in backends)
            + " |"
        )
    out[0] += f", {load()} at the end."
    text = "\n".join(out)
    print(text)
    if args.write_docs:
        scaling.plot(rows, DOCS / "figures" / "benchmark_scaling.png")
        page = DOCS / "benchmarks.md"
        before, rest = page.read_text().split(BEGIN, 1)
        _, after = rest.split(END, 1)
        page.write_text(f"{before}{BEGIN}\n{text}\n{END}{after}")
        print(f"wrote the tables of {page}")


if __name__ == "__main__":
    main()
