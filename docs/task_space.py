"""Regenerate docs/task_space.md: the laws of the paper on a frame task (issue 27).

Run ``python docs/task_space.py`` (about three minutes on two cores). Every number in
docs/task_space.md comes from this script; edit the prose here, not in the generated file.
``--quick`` runs a reduced set on short durations into a scratch directory
(``tests/test_docs.py`` runs it, so that the script cannot rot).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
from generating import g, run_all

import tsmc
from tsmc.simulation.scenarios import ENCODER_17_BIT
from tsmc.simulation.trajectories import FrameCircle

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # benchmarks/, for the compute() ratios

FORMS = {
    "explicit": {"discretization": "explicit", "estimator": None},
    "implicit": {"discretization": "implicit", "estimator": None},
    "implicit + TDE": {"discretization": "implicit", "estimator": "tde"},
}
RATES = (500.0, 1000.0)
OBSERVERS = {
    "TDE (the measured velocity)": {"estimator": "tde"},
    **{f"ESO ω_o {w:g}": {"estimator": "eso", "eso_bandwidth": w} for w in (30, 60, 130, 250)},
    **{
        f"differentiator L {L:g}": {"estimator": None, "velocity_filter": "levant",
                                    "levant_lipschitz": L}
        for L in (20.0, 200.0)
    },
}  # fmt: skip
"""On encoders alone: what gives the step its velocity (and disturbance)."""
SHIFTS = (0.0, 0.1, 0.2, 0.25, 0.3)
"""How far out (+x, m) the circle of panda-cartesian is moved toward the workspace's edge."""
_JOB: dict = {}


class Approach:
    """The target from the hand's start to a circle's start (a quintic in 2 s), then the circle."""

    def __init__(self, start: pin.SE3, circle: FrameCircle, ramp: float = 2.0) -> None:
        self.start, self.circle, self.ramp = start, circle, ramp
        self.goal = circle(0.0)[0]

    def __call__(self, t: float):
        """The target at ``t``: on the approach, then on the circle."""
        if t >= self.ramp:
            return self.circle(t - self.ramp)
        s = t / self.ramp  # the quintic 10s³ − 15s⁴ + 6s⁵ and its derivatives
        h = s**3 * (10 - 15 * s + 6 * s * s)
        dh = 30 * s * s * (1 - s) ** 2 / self.ramp
        ddh = 60 * s * (1 - s) * (1 - 2 * s) / self.ramp**2
        delta = self.goal.translation - self.start.translation
        p = self.start.translation + h * delta
        zero = np.zeros(3)
        return pin.SE3(self.start.rotation, p), np.r_[dh * delta, zero], np.r_[ddh * delta, zero]


def shifted(shift: float) -> tsmc.Scenario:
    """panda-cartesian with its circle moved ``shift`` m out (+x), approached from the start."""
    sc = tsmc.scenario("panda-cartesian")
    circle = sc.reference
    moved = FrameCircle(
        center=np.add(circle.center, (shift, 0.0, 0.0)),
        radius=circle.radius,
        frequency=circle.frequency,
        rotation=circle.rotation,
    )
    start = tsmc.FrameTask(sc.robot, "panda_hand_tcp", kind="pose").placement(sc.q0)
    return sc.with_options(reference=Approach(start, moved), window_start=4.0)


def scenario_of(case: str) -> tsmc.Scenario:
    """A case by name: ``panda-cartesian``, ``encoders``, ``shift:<m>`` or ``<robot>:<kind>``.

    ``encoders``: panda-cartesian on 17-bit encoders, the velocity by difference;
    ``<robot>:<kind>``: tsmc.frame_tracking.
    """
    if case == "panda-cartesian":
        return tsmc.scenario(case)
    if case == "encoders":
        return tsmc.scenario("panda-cartesian").with_options(
            encoder_resolution=ENCODER_17_BIT, velocity="difference"
        )
    if case.startswith("shift:"):
        return shifted(float(case.split(":")[1]))
    robot, kind = case.split(":")
    return tsmc.frame_tracking(robot, kind=kind)


def run(job: tuple) -> dict:
    """One run: (case, law, controller options, duration, rate)."""
    case, law, options, duration, rate = job
    sc = scenario_of(case)
    if _JOB["quick"]:
        duration = min(duration, 2.5)
    sigma, damping = [math.inf], [0.0]
    controller = None
    if case.startswith("shift:"):  # the state of every step: the conditioning on the way
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", tsmc.TsmcWarning)
            controller = _controller(sc, law, options, rate)

        def watch(step: int, n: int) -> None:
            state = controller.state
            sigma[0] = min(sigma[0], state.sigma_min)
            damping[0] = max(damping[0], state.damping)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tsmc.TsmcWarning)
        if controller is None:
            r = tsmc.simulate(sc, law, duration=duration, control_rate=rate, **options)
        else:
            r = tsmc.simulate(sc, duration=duration, control_rate=rate, controller=controller,
                              progress=watch)  # fmt: skip
    out = {"status": r.status, "t_end": float(r.t[-1]) if len(r.t) else 0.0}
    start = min(r.window_start, 0.5 * r.t[-1]) if len(r.t) else 0.0
    if r.ok:
        out.update(
            path=r.path_error(start),
            angle=r.orientation_error(start),
            hf=float(r.hf_fraction_worst(start)),
            speed=float(np.abs(r.dq).max()),
            sigma=sigma[0],
            damping=damping[0],
        )
    return out


def _controller(sc: tsmc.Scenario, law: str, options: dict, rate: float):
    """The run's TaskSpaceController, built as simulate builds it (to watch its state)."""
    from tsmc.simulation.options import run_controller

    return run_controller(sc, law, None, 1.0 / rate, options)


def jobs(quick: bool) -> dict[str, dict]:
    """Every run of the page, by group."""
    laws = ["theorem2", "barrier", "computed_torque"] if quick else list(tsmc.LAWS)
    rates = (1000.0,) if quick else RATES
    shifts = SHIFTS[:2] if quick else SHIFTS
    tde = FORMS["implicit + TDE"]
    return {
        "grid": {
            (law, form, rate): ("panda-cartesian", law, options, 6.0, rate)
            for law in laws
            for form, options in FORMS.items()
            for rate in rates
        },
        "edge": {
            (shift, lam): (f"shift:{shift}", "theorem2", {**tde, "max_damping": lam}, 10.0, 1000.0)
            for lam in (0.5, 0.2)
            for shift in shifts
        },
        "sensing": {
            (case, law, name): (case, law, {"discretization": "implicit", **options}, 6.0, 1000.0)
            for case in ("panda-cartesian", "encoders")
            for law in ("theorem2", "barrier")
            for name, options in OBSERVERS.items()
            if not quick or name in ("TDE (the measured velocity)", "ESO ω_o 60")
        },
        "arms": {
            (robot, kind, law): (f"{robot}:{kind}", law, tde, 6.0, 1000.0)
            for robot in ("ur5", "kinova")
            for kind in ("position", "pose")
            for law in laws
        },
    }


def latency_table(quick: bool) -> dict:
    """TaskSpaceController.compute() over one rnea (benchmarks.latency.task_space)."""
    from benchmarks import latency

    number, repeat = (200, 3) if quick else (2000, 15)
    backend = "numba" if tsmc.control.step.available() else "python"
    table = latency.task_space(number=number, repeat=repeat, backend=backend)
    pieces = latency.task_space_pieces(number=number, repeat=repeat, backend=backend)
    return {"table": table, "pieces": pieces}, backend


def main() -> None:
    """Run every experiment and write the page."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where task_space.md goes")
    args = parser.parse_args()
    _JOB["quick"] = args.quick
    groups = jobs(args.quick)
    every = [job for group in groups.values() for job in group.values()]
    results = iter(run_all(run, every, os.cpu_count() or 1))
    out = {name: {key: next(results) for key in group} for name, group in groups.items()}
    latency, backend = latency_table(args.quick)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "task_space.md").write_text(report(out, latency, backend))
    print(f"wrote {args.out / 'task_space.md'}")


# --- the page -----------------------------------------------------------------------------


def cell(r: dict) -> str:
    """``path m / angle rad / HF``, or how the run ended."""
    if r["status"] != "ok":
        return f"diverged at {r['t_end']:.3g} s"
    angle = "" if not math.isfinite(r["angle"]) else f" / {g(r['angle'])}"
    return f"{g(r['path'])}{angle} / {g(r['hf'])}"


def report(out: dict, latency: dict, backend: str) -> str:
    """The page, from the runs' figures."""
    md = [
        "# Task space: the tool follows a path\n\n",
        "_Generated by `python docs/task_space.py`; edit the prose there._\n\n",
        METHOD,
        "\n## Targets\n\n",
        targets(out, latency),
        "\n## Every law on panda-cartesian\n\n",
        GRID_NOTES,
    ]
    rates = sorted({rate for _, _, rate in out["grid"]})
    laws = list(dict.fromkeys(law for law, _, _ in out["grid"]))
    for rate in rates:
        md.append(f"\n**{rate:g} Hz**: max\\|p − p_d\\| [m] / max angle [rad] / HF, t ≥ 2 s\n\n")
        md.append("| law | " + " | ".join(FORMS) + " |\n|---|" + "---|" * len(FORMS) + "\n")
        for law in laws:
            cells = " | ".join(cell(out["grid"][law, form, rate]) for form in FORMS)
            md.append(f"| `{law}` | {cells} |\n")
    md += ["\n## Near a singularity: the circle moved to the edge of the workspace\n\n", EDGE]
    md.append(
        "| λ_max | circle moved out [m] | smallest σ_min | largest damping λ | path error [m] / "
        "angle [rad] / HF (t ≥ 4 s) | max\\|q̇\\| [rad/s] |\n|---|---|---|---|---|---|\n"
    )
    for (shift, lam), r in out["edge"].items():
        ok = r["status"] == "ok"
        md.append(
            f"| {lam:g}{' (default)' if lam == 0.5 else ''} | {shift:g} | "
            f"{g(r.get('sigma'), 3) if ok else '—'} | "
            f"{g(r.get('damping'), 3) if ok else '—'} | {cell(r)} | "
            f"{g(r.get('speed'), 3) if ok else '—'} |\n"
        )
    md += [EDGE_AFTER, "\n## Two more arms: ur5 and kinova (`tsmc.frame_tracking`)\n\n", ARMS]
    md.append("| law | ur5 position | ur5 pose | kinova position | kinova pose |\n")
    md.append("|---|---|---|---|---|\n")
    md += rows(out["arms"], ("ur5", "kinova"), ("position", "pose"), lambda a, b, law: (a, b, law))
    md += ["\n## On encoders alone: the joint observer\n\n", SENSING]
    md.append(
        "| velocity from | theorem2, ideal sensors | theorem2, 17-bit encoders | barrier, ideal "
        "sensors | barrier, 17-bit encoders |\n|---|---|---|---|---|\n"
    )
    cases = ("panda-cartesian", "encoders")
    md += rows(out["sensing"], ("theorem2", "barrier"), cases, lambda a, b, n: (b, a, n), "{}")
    md += [sensing_after(out["sensing"])]
    md += ["\n## What it costs\n\n", cost_table(latency, backend)]
    md += ["\n## Limits and what is not yet\n\n", LIMITS]
    return "".join(md)


def rows(group: dict, outer: tuple, inner: tuple, key, label: str = "`{}`") -> list[str]:
    """A table's rows: one per run's last key, a cell per (outer, inner) pair, outer first."""
    lines = []
    for name in dict.fromkeys(k[-1] for k in group):
        cells = " | ".join(cell(group[key(a, b, name)]) for a in outer for b in inner)
        lines.append(f"| {label.format(name)} | {cells} |\n")
    return lines


def targets(out: dict, latency: dict) -> str:
    """The issue's targets, each with what was measured."""
    lines = ["| target | measured | met |\n|---|---|---|\n"]
    grid = out["grid"]
    for law in ("theorem2", "barrier"):
        r = grid.get((law, "implicit + TDE", 1000.0))
        if r is None:
            continue
        ok = r["status"] == "ok" and r["path"] <= 1e-5 and r["angle"] <= 1e-4 and r["hf"] <= 1e-3
        lines.append(
            f"| panda-cartesian, 1 kHz, `{law}` implicit + TDE: ≤ 1e-5 m and ≤ 1e-4 rad over "
            f"t ≥ 2 s, HF ≤ 1e-3 | {cell(r)} | {'yes' if ok else '**no**'} |\n"
        )
    default = [r for (_, lam), r in out["edge"].items() if lam == 0.5]
    speed = max(r.get("speed", math.inf) for r in default)
    bounded = all(r["status"] == "ok" for r in default) and speed < 10.0
    lines.append(
        "| near a singularity (the circle moved to and past the workspace's edge, default "
        "damping): no divergence, bounded joint velocities, the damping reported | "
        f"{'no run diverged' if all(r['status'] == 'ok' for r in default) else 'a run diverged'}"
        f"; max\\|q̇\\| {g(speed, 3)} rad/s; `state.damping` up to "
        f"{g(max(r.get('damping', 0.0) for r in default), 3)} | "
        f"{'yes' if bounded else '**no**'} |\n"
    )
    pose = [r.median for (_, kind), r in latency["table"].items() if kind == "pose"]
    lines.append(
        "| `compute()` for a pose task on the panda ≤ 6× one `pin.rnea` (numba) | "
        f"{min(pose):.0f}×{'' if round(min(pose)) == round(max(pose)) else f'–{max(pose):.0f}×'}"
        " | **no** |\n"
    )
    return "".join(lines) + TARGET_NOTES


def cost_table(latency: dict, backend: str) -> str:
    """compute() / rnea per law and task kind."""
    lines = [
        f"Backend `{backend}`, implicit + TDE, the panda's hand, median over rounds [10–90 %] of "
        "`TaskSpaceController.compute()` over one `pin.rnea` timed side by side "
        "(`benchmarks/latency.py`, `task_space`; `python -m benchmarks` runs it too).\n\n",
        "| law | position | pose |\n|---|---|---|\n",
    ]
    table = latency["table"]
    for law in dict.fromkeys(law for law, _ in table):
        lines.append(
            f"| `{law}` | {table[law, 'position'].cell()} | {table[law, 'pose'].cell()} |\n"
        )
    lines.append(PIECES)
    lines.append("| piece | / one rnea |\n|---|---|\n")
    pieces = latency["pieces"]
    for piece, r in pieces.items():
        lines.append(f"| {piece} | {r.cell()} |\n")
    parts = sum(r.median for piece, r in pieces.items() if piece != "the whole `compute()`")
    whole = pieces["the whole `compute()`"]
    lines.append(
        f"\nThe whole call took {whole.a_us:.0f} µs here (one rnea {whole.b_us:.1f} µs). The "
        f"pieces on their own add up to {parts:.0f}×, the call that runs them in sequence "
        f"costs {whole.median:.0f}×: "
    )
    return "".join(lines) + COST_NOTES


METHOD = """\
`tsmc.TaskSpaceController` runs the per-coordinate step of `tsmc.TSMCController` — every law
of the paper and the baselines, explicit or implicit, with time-delay estimation — on the
coordinates of a frame task (`tsmc.FrameTask`), in Pinocchio's `LOCAL_WORLD_ALIGNED`
convention (the frame's origin, the world's axes):

* **the error**: e = p − p_d for a position; for a pose, also log₃(R R_dᵀ) = R_d log₃(R_dᵀ R),
  the rotational part of log₆(X_d⁻¹X) in the world's axes (its translational part mixes in
  the rotation through V(θ)⁻¹; p − p_d is what `LOCAL_WORLD_ALIGNED` velocities differentiate
  exactly); ė = J q̇ − ẋ_d (exact for the position, to first order in the error for the
  rotation); s = ė + λe per coordinate;
* **the law's task acceleration** a_x = ẍ_d − λė − d̂ − w (TDE's d̂ from the last period);
* **the joints'** q̈ = J⁺(a_x − J̇q̇) + N q̈₀, resolved at the acceleration level as in Khatib's
  operational-space formulation (O. Khatib, "A unified approach for motion and force control
  of robot manipulators: the operational space formulation", IEEE J. Robotics and Automation
  3(1), 1987) but with the nominal model's inverse dynamics after it: one `pin.rnea`. J̇q̇ is
  Pinocchio's classical frame acceleration at q̈ = 0. J⁺ is the damped least-squares inverse
  (Y. Nakamura and H. Hanafusa, "Inverse kinematic solutions with singularity robustness for
  robot manipulator control", ASME J. Dyn. Syst. Meas. Control 108, 1986; C. W. Wampler,
  "Manipulator inverse kinematic solutions based on vector formulations and damped
  least-squares methods", IEEE Trans. SMC 16(1), 1986), with the damping of Maciejewski &
  Klein and Chiaverini: λ² = (1 − (σ_min/ε)²) λ_max² below ε, zero above — exact away from
  singularities. N is the projector on J's null space and q̈₀ a PD to a rest posture
  (`posture_kp`, `posture_kd`).
* Near a singularity the damped inverse realises a_x + Δa only: Δa goes back to the step as a
  held command (TDE's estimate and the adaptation do not wind up on an acceleration the arm
  cannot make). `state.sigma_min`, `state.damping`, `state.posture_error` report it.

Tests (`tests/test_task.py`, `tests/test_task_controller.py`, `tests/test_task_simulation.py`):
J and J̇q̇ against finite differences, the pose error against a hand-built rotation and
`pin.log6`; with a square J and no damping the controller equals the joint controller of a
Cartesian robot mapped through J to 1e-9 (five laws × three forms); the posture moves nothing
the task sees (J q̈ + J̇q̇ = a_x to 1e-9 at every sample); the recorded error is the frame's
against the reference.
"""

TARGET_NOTES = """
`compute()` is not within 6× one rnea: its pieces and what each costs are in "What it costs"
below (checking the target's rotation cost 6× alone until it was written out: now 2×).
"""

GRID_NOTES = """\
panda-cartesian: the panda's hand (fingers locked) on a circle of 0.1 m radius at 0.5 Hz in a
horizontal plane from the ready configuration, its orientation held, under a 1 kg payload the
controller does not know and panda-tracking's disturbance (~1 % of the effort limits); the
gains per task coordinate λ = 10 /s and the barrier's ε = 0.01. The circle starts moving at
0.31 m/s from rest: the first tenths of a second are a reaching transient (outside the window).
"""

EDGE = """\
panda-cartesian's circle moved out along x, toward the workspace's edge: the target goes in 2 s
from the hand's start to the moved circle's start (a quintic), then circles (the window starts
at 4 s). `theorem2`, implicit + TDE, 1 kHz, the damping's threshold 0.2 and λ_max the default
0.5 or 0.2.

"""

EDGE_AFTER = """
Where the circle passes close to full stretch, σ_min falls below the threshold, the damping
rises, and the tool lags its target by what the damping withholds: that is its cost, larger
with λ_max (at 0.2 m out, 1.4e-3 m with 0.5 against 1.5e-4 m with 0.2). Past the edge the
target is out of reach: with λ_max 0.5 the arm stretches toward it and its joints stay within a
few rad/s; with 0.2 it flips through the singularity at 140–150 rad/s, which is why the default
is 0.5 (the threshold stays 0.2: the ready configuration's σ_min 0.22 sees no damping, so
panda-cartesian keeps its 4e-7 m). Smaller still (0.05 or 0.1), the hand's position pulled
0.75 m beyond its reach whipped the joints at 75–300 rad/s (tests/test_task_controller.py).
"""

ARMS = """\
`tsmc.frame_tracking(robot, kind=...)`: the tool on a circle of 5 % of its distance from the
base (at most 0.05 m) in the horizontal plane, from the best-conditioned of 200 random
configurations, the URDF's friction on the plant (compensated with the Coulomb sign of
J⁺ẋ_d), implicit + TDE at 1 kHz. max\\|p − p_d\\| [m] / max angle [rad] / HF, t ≥ 2 s.

"""

SENSING = """\
A drive without a tachometer reports positions on an encoder's grid. The step cannot observe
the velocity on the task's coordinates (a redundant arm's joint velocity is not given by its
tool's), so with `estimator="eso"` or `velocity_filter="levant"` the observer runs per joint,
where the encoders are (`tsmc.control.estimators.JointObserver`): the ESO on q̈ = a + d_q, a
the joint acceleration asked of the inverse dynamics (and what a limit withheld, M⁻¹Δu; with a
delay the command in flight), or Levant's differentiator of q (L then bounds |q̈|). Its q̇̂ serves
every term that needs the velocity (ė = J q̇̂ − ẋ_d, J̇q̇, the inverse dynamics, the posture's
damping, the friction); the ESO's d̂_q is cancelled in the joint acceleration (q̈ ← q̈ − d̂_q), so
the task sees J d̂_q fed forward (`state.disturbance`; `state.joint_disturbance` is d̂_q) and the
posture the rest. The task error stays the forward kinematics of the encoders (tried at the
ESO's filtered q̂ instead: path errors within about 20 % either way, HF lower for `theorem2` at
ω_o 60, 0.25 against 0.40, the same for the barrier; not worth a second forward kinematics).

panda-cartesian as above, implicit, 1 kHz; ideal sensors, then the encoders of 17 bits a turn
(a count of 4.8e-5 rad) with the measured velocity their backward difference (0.048 rad/s a
count), 6 s. max\\|p − p_d\\|
[m] / max angle [rad] / HF, t ≥ 2 s.

"""


def sensing_after(runs: dict) -> str:
    """What the encoders' column says, in the runs' own figures."""

    def on(law: str, name: str) -> str:
        return cell(runs["encoders", law, name])

    tde = "TDE (the measured velocity)"
    if ("encoders", "barrier", "ESO ω_o 130") not in runs:  # (--quick)
        eso = on("barrier", "ESO ω_o 60")
        return f"\nOn the encoders: TDE {on('barrier', tde)}, ESO ω_o 60 {eso}.\n"
    return f"""
On the encoders TDE differentiates s once more, and s holds the difference's noise: `theorem2`
chatters ({on("theorem2", tde)}) and the barrier, whose gain grows with |s|, loses the tool
({on("barrier", tde)}). The ESO tracks, within 1e-4 m from ω_o 60 up,
its bandwidth trading accuracy against chattering as in joint space (docs/sensing.md): for
the barrier ω_o 60 gives
{on("barrier", "ESO ω_o 60")}, the default 130 {on("barrier", "ESO ω_o 130")}; `theorem2`, whose
reaching term is a sign, chatters more at each bandwidth. Levant's differentiator, model-free,
is not enough here: with L above the noise's ε/(1.1T²) ≈ 44 rad/s² its implicit form is the
backward difference (TDE's chattering again), below it lags the 0.5 Hz circle (L 20: the
barrier diverges).
"""


PIECES = """
Where the time of a pose task's call goes: each piece timed on its own against one rnea, side
by side (`benchmarks/latency.py`, `task_space_pieces`; `theorem2`):

"""

COST_NOTES = """\
a dozen crossings from Python into Pinocchio and NumPy (each a few hundred ns of binding, and
arrays allocated on the way) lose in sequence what a loop over one of them keeps warm. The
three Pinocchio calls for the kinematics and the one for the dynamics alone cost about 5× one
rnea: 6× leaves nothing for the error, the step, the inverse and the checks. Reaching it needs
the whole task path (error, step, inverse, dynamics) in one compiled kernel with Pinocchio's
kinematics called once, which is a project of its own. Until then the call is well inside a
1 kHz loop (its time per call above). The joint controller on the same arm costs 3.2× one
rnea (docs/benchmarks.md).
"""

LIMITS = """\
* Effort and rate limits are taken (`saturate=True`, `effort_limit=`, `rate_limit=`: on the
  joint torques, what they withhold, J M⁻¹Δu, back to the step;
  tests/test_task_simulation.py), and so is a computation delay (`delay=1` on panda-cartesian:
  1.9e-6 m and 2.2e-5 rad told, 6.4e-4 m chattering untold), and the observers (above).
  Not yet: `known_forces`, `viscous_from` other than measured, an underactuated map (each an
  error naming it).
* The light-wristed arms whose joint damping is faster than the period (z1, xarm7, talos_arm:
  docs/hardware.md) chatter in task space as they do in joint space.
* `compute()`'s cost (above).
"""


if __name__ == "__main__":
    main()
