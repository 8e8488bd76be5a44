"""Regenerate docs/models.md: models from the MuJoCo world, on a third-party MJCF of an arm.

Run ``python docs/models.py`` (about a minute on two cores; MuJoCo needed: ``pip install
'pin-tsmc[mujoco]'``). Every number in docs/models.md comes from this script; edit the prose
here, not in the generated file. ``--quick`` runs a reduced set on short durations into a
scratch directory (``tests/test_docs.py`` runs it, so that the script cannot rot).

The third-party MJCFs are robosuite 1.5.2's panda and xarm7, cut to their kinematics,
inertias, joints and actuators in tests/data/mjcf/ (MIT; see the files' headers).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from generating import cell, g, run_all

import tsmc

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "tests" / "data" / "mjcf"
PANDA = DATA / "robosuite_panda.xml"
XARM7 = DATA / "robosuite_xarm7.xml"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
BY_ORDER = {f"panda_joint{i}": f"joint{i}" for i in range(1, 8)}
FORMS = {
    "explicit": {"discretization": "explicit"},
    "implicit": {"discretization": "implicit"},
    "implicit + TDE": {"discretization": "implicit", "estimator": "tde"},
}
_JOB: dict = {}


def erd_panda() -> tsmc.Robot:
    """example-robot-data's panda with its fingers locked: the controller's model."""
    return tsmc.load_robot("panda", locked=list(FINGERS))


def scenario_of(case: str) -> tsmc.Scenario:
    """The scenario of a case of the page.

    ``panda``: ERD's panda (fingers locked) on robosuite's; ``mjcf``/``twin``: robosuite's
    panda as its own model, or its URDF of equal parameters; ``xarm7``: ERD's xarm7 on
    robosuite's; ``xarm7-mjcf``: robosuite's xarm7 as its own model.
    """
    if case == "panda":
        sc = tsmc.robot_tracking(erd_panda())
        return sc.with_options(plant="mujoco", mjcf=str(PANDA), joint_map=BY_ORDER)
    if case == "mjcf":
        return tsmc.robot_tracking(tsmc.load_robot(PANDA)).with_options(plant="mujoco")
    if case == "twin":
        robot = tsmc.load_robot(PANDA)
        twin = tsmc.load_robot(_JOB["twin"], armature=robot.armature)
        return tsmc.robot_tracking(twin).with_options(plant="mujoco")
    if case == "xarm7":
        sc = tsmc.robot_tracking(tsmc.load_robot("xarm7"))
        return sc.with_options(plant="mujoco", mjcf=str(XARM7))
    if case == "xarm7-mjcf":
        return tsmc.robot_tracking(tsmc.load_robot(XARM7)).with_options(plant="mujoco")
    raise ValueError(case)


def run(job: tuple) -> dict:
    """One run: (case, law, controller options, scenario fields, duration)."""
    case, law, options, fields, duration = job
    sc = scenario_of(case)
    options = {**sc.controller_options, **options}
    sc = sc.with_options(controller_options=options, **fields)
    if _JOB["quick"]:
        duration = min(duration, 2.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", tsmc.TsmcWarning)
        r = tsmc.simulate(sc, law, duration=duration)
    out = {"status": r.status, "t_end": float(r.t[-1]) if len(r.t) else 0.0}
    if r.ok:
        start = min(r.window_start, 0.5 * r.t[-1])
        limits = np.minimum(sc.robot.effort_limit, _plant_limits(case))
        out.update(
            max_e=float(r.max_error(start).max()),
            rms=float(r.rms_error(start).max()),
            hf=float(r.hf_fraction(window_start=start).max()),
            effort=float((np.abs(r.u).max(axis=0) / limits).max()),  # (commanded)
        )
    return out


def _plant_limits(case: str) -> np.ndarray:
    if case in ("panda", "mjcf", "twin"):
        return tsmc.load_robot(PANDA).effort_limit
    return tsmc.load_robot(XARM7).effort_limit


XARM7_CASES = {
    "the URDF's friction, compensated (default)": ("xarm7", {}, {}),
    "viscous_from='reference'": ("xarm7", {"viscous_from": "reference"}, {}),
    "friction left to the law (known: gravity, coriolis)": (
        "xarm7", {}, {"known": frozenset({"gravity", "coriolis"})},
    ),
    "robosuite's MJCF as the model, its friction compensated": ("xarm7-mjcf", {}, {}),
    "robosuite's MJCF as the model, friction left to the law": (
        "xarm7-mjcf", {}, {"known": frozenset({"gravity", "coriolis"})},
    ),
}  # fmt: skip


def told_the_limits() -> dict:
    """The controller clips its command at the smaller of the model's and the plant's limits."""
    limits = np.minimum(erd_panda().effort_limit, tsmc.load_robot(PANDA).effort_limit)
    return {"saturate": True, "effort_limit": [float(x) for x in limits]}


def jobs(quick: bool) -> dict[str, dict]:
    """Every run of the page, by group: the worked example, the twin, the xarm7."""
    laws = ["theorem2", "barrier", "computed_torque"] if quick else list(tsmc.LAWS)
    duration = 6.0
    tde = FORMS["implicit + TDE"]
    limits = told_the_limits()
    return {
        "panda": {
            (law, form): ("panda", law, {**options, **limits}, {}, duration)
            for law in laws
            for form, options in FORMS.items()
        },
        "untold": {"theorem2": ("panda", "theorem2", tde, {}, duration)},
        "twin": {
            (law, case): (case, law, FORMS["explicit"], {}, duration)
            for law in laws
            for case in ("mjcf", "twin")
        },
        "xarm7": {
            name: (case, "theorem2", {**tde, **options}, fields, duration)
            for name, (case, options, fields) in XARM7_CASES.items()
        },
    }


def main() -> None:
    """Run every experiment and write the page."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs, scratch output")
    parser.add_argument("--out", type=Path, default=HERE, help="where models.md goes")
    args = parser.parse_args()
    _JOB["quick"] = args.quick
    with tempfile.TemporaryDirectory() as scratch:
        twin = Path(scratch) / "robosuite_panda.urdf"
        twin.write_text(tsmc.load_robot(PANDA).to_urdf())
        _JOB["twin"] = str(twin)
        groups = jobs(args.quick)
        every = [job for group in groups.values() for job in group.values()]
        results = iter(run_all(run, every, os.cpu_count() or 1))
        out = {name: {key: next(results) for key in group} for name, group in groups.items()}
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "models.md").write_text(report(out))
    print(f"wrote {args.out / 'models.md'}")


# --- the page -----------------------------------------------------------------------------


def report(out: dict) -> str:
    """The page, from the runs' figures."""
    md = [
        "# Models from the MuJoCo world: MJCF robots, locked joints, the model–plant check\n\n",
        "_Generated by `python docs/models.py`; edit the prose there._\n\n",
        INTRO,
        "\n## Targets\n\n",
        targets(out),
        "\n## Loading an MJCF\n\n",
        LOADING,
        read_table(),
        "\n## Locking a gripper, and mapping joints\n\n",
        LOCKING,
        "```text\n" + mapping_error() + "\n```\n\n",
        MAPPING_NOTES,
        "\n## The plant's actuators\n\n",
        MOTORS,
        "\n## The model–plant check, and how to read it\n\n",
        CHECK,
        "```text\n" + check_table() + "\n```\n\n",
        READING,
        "\n## A worked example: robosuite's panda against example-robot-data's\n\n",
        EXAMPLE,
        laws_table(out["panda"]),
        example_notes(out),
        "\n## The same MJCF as model and plant, against its URDF\n\n",
        TWIN,
        twin_table(out["twin"]),
        "\n## A damping the plant does not have: robosuite's xarm7\n\n",
        XARM7_NOTES,
        "```text\n" + xarm7_warning() + "\n```\n\n",
        xarm7_table(out["xarm7"]),
        XARM7_AFTER,
        "\n## What is not modelled\n\n",
        LIMITS,
    ]
    return "".join(md)


def targets(out: dict) -> str:
    """The issue's targets, each with what was measured."""
    panda = out["panda"]["theorem2", "implicit + TDE"]
    lines = ["| target | measured | met |\n|---|---|---|\n"]
    ok = panda["status"] == "ok" and panda["max_e"] <= 1e-4 and panda["effort"] <= 1 + 1e-9
    lines.append(
        "| robosuite's panda as the plant, ERD's panda with the fingers locked as the model, "
        "1 kHz, `theorem2` implicit + TDE: ≤ 1e-4 rad within the effort limits | "
        f"{cell(panda)}, commanded max\\|τ\\|/limit {g(panda.get('effort'))} | "
        f"{'yes' if ok else '**no**'} |\n"
    )
    worst = _twin_worst(out["twin"])
    lines.append(
        "| the same MJCF as model and plant against its URDF of equal parameters: every law "
        f"within 1 % | largest relative difference of max\\|e\\| or RMS: {g(worst)} | "
        f"{'yes' if worst <= 0.01 else '**no**'} |\n"
    )
    danger = [d for d in xarm7_check().dangers]
    named = [(d.joint, d.quantity) for d in danger]
    lines.append(
        "| robosuite's xarm7 under the URDF's damping: the check names the wrist's damping "
        f"before the run | dangers: {', '.join(f'{j} {q}' for j, q in named) or 'none'} | "
        f"{'yes' if named == [('joint7', 'damping')] else '**no**'} |\n"
    )
    return "".join(lines)


def read_table() -> str:
    """What tsmc read from robosuite's panda, per joint."""
    robot = tsmc.load_robot(PANDA)
    lines = [
        "| joint | damping [N m s/rad] | frictionloss [N m] | armature [kg m²] | range [rad] | "
        "effort limit [N m] |\n|---|---|---|---|---|---|\n"
    ]
    for i, name in enumerate(robot.model.names[1:]):
        lines.append(
            f"| {name} | {robot.damping[i]:g} | {robot.friction[i]:g} | {robot.armature[i]:g} | "
            f"[{robot.lower_limits[i]:g}, {robot.upper_limits[i]:g}] | "
            f"{robot.effort_limit[i]:g} |\n"
        )
    return "".join(lines) + "\n"


def mapping_error() -> str:
    """The error of an MJCF plant whose joints are named otherwise, as a user sees it."""
    sc = tsmc.robot_tracking(erd_panda()).with_options(
        plant="mujoco", mjcf=str(PANDA), duration=0.01
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tsmc.simulate(sc, "theorem2")
    except tsmc.InvalidInputError as exc:
        return f"InvalidInputError: {exc}"
    return "(no error: the joints mapped by name)"


def check_table() -> str:
    """compare_models of ERD's panda (fingers locked) and robosuite's, as printed."""
    return tsmc.compare_models(erd_panda(), PANDA, joint_map=BY_ORDER).table()


def xarm7_check() -> tsmc.ModelComparison:
    """compare_models of ERD's xarm7 and robosuite's."""
    return tsmc.compare_models(
        tsmc.load_robot("xarm7"), XARM7, compensated=True, configurations=None
    )


def xarm7_warning() -> str:
    """The warning simulate gives before the xarm7 run, as a user sees it."""
    sc = scenario_of("xarm7").with_options(duration=0.02)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tsmc.simulate(sc, "theorem2", discretization="implicit", estimator="tde")
    return "\n".join(f"TsmcWarning: {w.message}" for w in caught if "model-plant" in str(w.message))


def laws_table(runs: dict) -> str:
    """Every law × explicit, implicit, implicit + TDE on the worked example."""
    laws = list(dict.fromkeys(law for law, _ in runs))
    lines = [
        "max\\|e\\| over t ≥ 2 s [rad] / HF, then the largest commanded \\|τ\\| over the "
        "smaller of the two effort limits (1: at the limit):\n\n",
        "| law | " + " | ".join(FORMS) + " |\n|---|" + "---|" * len(FORMS) + "\n",
    ]
    for law in laws:
        cells = []
        for form in FORMS:
            r = runs[law, form]
            cells.append(cell(r) + (f", τ {g(r['effort'])}" if r["status"] == "ok" else ""))
        lines.append(f"| `{law}` | " + " | ".join(cells) + " |\n")
    return "".join(lines) + "\n"


def _twin_worst(runs: dict) -> float:
    worst = 0.0
    for law in dict.fromkeys(law for law, _ in runs):
        a, b = runs[law, "mjcf"], runs[law, "twin"]
        if a["status"] != "ok" or b["status"] != "ok":
            return float("inf")
        for key in ("max_e", "rms"):
            worst = max(worst, abs(a[key] - b[key]) / max(a[key], b[key]))
    return worst


def twin_table(runs: dict) -> str:
    """Every law on the MJCF and on its URDF, side by side."""
    lines = [
        "| law (explicit, 1 kHz) | MJCF: max\\|e\\| / HF | its URDF: max\\|e\\| / HF | "
        "relative difference of max\\|e\\| |\n|---|---|---|---|\n"
    ]
    for law in dict.fromkeys(law for law, _ in runs):
        a, b = runs[law, "mjcf"], runs[law, "twin"]
        both = a["status"] == b["status"] == "ok"
        rel = abs(a["max_e"] - b["max_e"]) / max(a["max_e"], b["max_e"]) if both else None
        lines.append(f"| `{law}` | {cell(a)} | {cell(b)} | {g(rel)} |\n")
    return "".join(lines) + "\n"


def xarm7_table(runs: dict) -> str:
    """The xarm7 runs, one per way of treating the friction."""
    lines = [
        "`theorem2`, implicit + TDE, 1 kHz, the xarm7's default task on robosuite's MJCF:\n\n",
        "| the controller's model | max\\|e\\| [rad] / HF |\n|---|---|\n",
    ]
    for name, r in runs.items():
        lines.append(f"| {name} | {cell(r)} |\n")
    return "".join(lines) + "\n"


def example_notes(out: dict) -> str:
    """What the worked example shows, with its numbers."""
    untold = out["untold"]["theorem2"]
    told = out["panda"]["theorem2", "implicit + TDE"]
    return f"""\
With TDE, the implicit laws track this arm — whose links weigh up to four times what the model
says, whose wrist inertias are ten to a hundred times the model's — to the 1e-5 rad they reach
on a nominal panda: TDE measures the difference each period. Without an estimate, the
terminal and sliding laws hold errors of 2e-3 to 2e-2 rad, the explicit sign-like ones
chattering (HF near 1); computed torque, the adaptive switching `theorem1` and super-twisting,
with the gains that suit the nominal panda, hold errors of tenths of a radian or more.

**Tell the controller the limits.** Not told (`saturate` off), `theorem2` implicit + TDE
commands {g(untold.get("effort"))}× joint 5's limit in its first periods (TDE's first estimate
of a mismatch this large is a step), which the plant clips; told, the command stays within
it ({g(told.get("effort"))}×), TDE and the adaptation see the clipped torque (no windup), and
the error is the same ({g(untold.get("max_e"))} rad untold, {g(told.get("max_e"))} told).
"""


INTRO = """\
Many arms come as an MJCF (MuJoCo's XML): robot-learning frameworks ship the Panda, iiwa,
UR5e, xArm7, Jaco, Kinova Gen3 and Sawyer inside their pip packages. This page shows how tsmc
takes one as the controller's model or as the plant, how it locks a gripper the controller
should not drive, how it maps joints whose names differ, and what it checks before a run whose
model and plant are not the same robot — on robosuite 1.5.2's panda and xarm7 (cut to their
kinematics, inertias, joints and actuators in `tests/data/mjcf/`, MIT) against
example-robot-data's (ERD) URDFs of the same arms.
"""

LOADING = """\
```python
import tsmc
robot = tsmc.load_robot("tests/data/mjcf/robosuite_panda.xml")   # recognised by <mujoco>
```

Pinocchio's MJCF parser (`pin.buildModelFromMJCF`) builds the model; its M(q), gravity and
nonlinear effects equal MuJoCo's own (`mj_fullM`, `qfrc_bias`) to 1e-9 at random states,
armature included (`tests/test_mjcf.py`). What tsmc reads from the file per joint: `damping`
(viscous, `Robot.damping`), `frictionloss` (Coulomb, `Robot.friction`), `armature`, `range`
(a slide joint's in meters whatever `<compiler angle>` says: Pinocchio 4.1 converts it as an
angle, tsmc converts it back) and the effort limit of its `<motor>`: max\\|ctrlrange\\| ×
\\|gear\\|, capped by max\\|forcerange\\| × \\|gear\\| (MuJoCo clamps the actuator's force before
the gear) and by the joint's `actuatorfrcrange`. A joint without a limited motor has no limit
(inf). What robosuite's panda says:

"""

LOCKING = """\
ERD's panda has 9 DoFs: seven arm joints and two fingers. To drive the arm alone, lock them:

```python
model = tsmc.load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
# or locked={"panda_finger_joint1": 0.02}: a value per joint (default: the neutral one)
```

The model is Pinocchio's reduced one (`pin.buildReducedModel`): its M and nonlinear effects
are the full model's sub-blocks with the fingers held at their values (`tests/test_mjcf.py`).
tsmc's plant uses the same reduced model; a MuJoCo plant whose model still has the fingers
holds them with a joint equality of time constant 2 ms (MuJoCo's default 20 ms let the panda's
fingers wander 7e-4 m under random 20 N m torques on the arm; 2 ms holds them within 2.2e-5 m).
`robot.locked` says which joints are locked and where; from the command line, `tsmc run
--robot panda --lock panda_finger_joint1 --lock panda_finger_joint2=0.01`.

**Mapping joints.** robosuite names the panda's joints `joint1` … `joint7`, ERD
`panda_joint1` … `panda_joint7`. Run with the MJCF as the plant without a map, and the error
gives the map by order:

"""

MAPPING_NOTES = """\
so `Scenario(..., plant="mujoco", mjcf="robosuite_panda.xml", joint_map={"panda_joint1":
"joint1", ...})`. Every joint of the controller's model must map to a hinge or slide joint of
the plant, and every joint of the plant must be mapped or locked; a continuous joint (cos, sin
in Pinocchio) maps to a hinge angle.

**The other way round.** `robot.to_urdf()` writes a URDF of any loaded model, an MJCF's
included (joints, inertias, ranges, effort limits, damping and Coulomb friction; URDF has no
armature, so `load_robot(robot.to_urdf(), armature=robot.armature)` is the same model, M and
nle to rounding: `tests/test_third_party_mjcf.py`) — for tools that read URDFs only.
"""

MOTORS = """\
A user's MJCF usually drives each joint with a `<motor>`, and the torque it expects is
`gear × ctrl`. On a joint that has one, the MuJoCo plant sends the controller's torque through
it (`ctrl = τ / (gear · gain)`, held over the control period) and clamps it where MuJoCo
clamps the motor, so the torque a result reports is the one MuJoCo applied; a joint without a
motor gets `qfrc_applied`, as a URDF's plant does. Moved through its motors or through
`qfrc_applied`, the arm follows the same path to 1e-12 (`tests/test_mjcf_actuators.py`).

* A **position or velocity servo** (or an integrated-velocity one, a damper, a general
  actuator with a bias) on a joint the controller drives is an error naming the actuator and
  the joint: it would fight the controller, and switching it off silently would not be the
  user's model. So are a motor through a tendon that moves controlled joints and two motors
  on one joint.
* An actuator that moves **no controlled joint** — a locked gripper's, on its fingers or
  through a tendon that only moves them — is switched off (`plant.motors.switched_off` names
  it).
"""

CHECK = """\
Before every run whose model and plant are not the same model (another MJCF, another URDF, a
`mass_scale`, `link_mass_scale`, payload, friction off …), `tsmc.simulate` compares them
where it matters to the controller, per joint, along the reference; the same comparison is
`tsmc.compare_models(model, plant, joint_map=...)`. On robosuite's panda against ERD's
(fingers locked):

"""

READING = """\
How to read it:

* **inertia**: the largest difference of that joint's row of M(q) over the configurations
  (the neutral one and five random ones by default; along the reference in `simulate`),
  relative to the row's largest entry. The check reports a difference above 1 %
  (`tolerance`). robosuite's links are 3, 3, 2, 2, 2, 1.5 and 0.5 kg with diagonal inertias of
  0.05–0.3 kg m² where ERD's weigh 4.97, 0.65, 3.23, 3.59, 1.23, 1.67, 1.47 kg with
  inertias of 1e-3–1e-2: the wrist's rows differ by several times their size.
* **gravity**: the largest difference of the joint's gravity torque, relative to its largest
  value (at least 1 N m). Joint 1's axis is vertical: no gravity torque in either.
* **damping**, **coulomb**, **armature**, **effort_limit**: the two values, model → plant.
* **danger**: a difference that is more than a mismatch for the laws to absorb. The one the
  check knows is a viscous damping the controller compensates (`known` includes friction, the
  default) that the plant lacks: the compensation F_d q̇ on the measured velocity is then a
  negative damping of (c_model − c_plant) T / M_jj per period, and from 0.5 up
  (`tsmc.robots.comparison.DANGER_RATIO`) the run diverges within a few periods. `simulate`
  warns of each danger once, before the run (`tsmc run` prints it), and records the whole
  comparison in `result.model_check` and metrics.json.

Here nothing is dangerous: the plant's damping (0.1, 0.01) is larger than the model's
(0.003), so the compensation under-does it and the laws absorb the rest.
"""

EXAMPLE = """\
The plant is robosuite's panda in MuJoCo (its motors, their ctrlrange ±80 N m on joints 1–5
and ±12 N m on 6–7), the model ERD's panda with the fingers locked (its effort limits 87 and
12 N m), the default tracking task (`tsmc.robot_tracking`: sinusoids about the panda's
lighter configuration, within half of each effort limit), 1 kHz, 6 s, every law with its
default gains, the controller told the smaller of the two limits:

```python
plant = "tests/data/mjcf/robosuite_panda.xml"
limits = np.minimum(model.effort_limit, tsmc.load_robot(plant).effort_limit)
sc = tsmc.robot_tracking(model).with_options(
    plant="mujoco", mjcf=plant, joint_map={f"panda_joint{i}": f"joint{i}" for i in range(1, 8)},
    controller_options={"coulomb_from": "reference", "saturate": True, "effort_limit": limits},
)
tsmc.simulate(sc, "theorem2", discretization="implicit", estimator="tde")
```

"""

TWIN = """\
`tsmc.load_robot(PANDA)` as both model and plant (MuJoCo steps the MJCF through its motors)
against `load_robot(robot.to_urdf(), armature=robot.armature)` as both (MuJoCo compiles the
URDF and applies `qfrc_applied`): the two Pinocchio models agree to 1e-13 in M and nle, and
`compare_models` finds them the same. Every law, explicit, the default task, 6 s:

"""

XARM7_NOTES = """\
robosuite's xarm7 has the URDF's masses and inertias, but joint dampings of 0.1 and 0.01
N m s/rad where ERD's URDF says 10, 10, 5, 5, 5, 2, 2 (both have 1 N m of Coulomb friction).
With ERD's xarm7 as the model, the controller compensates a damping the plant does not have:
on joint 7 (M_77 ≈ 0.14 g m²) that is a negative damping of 14 per period. The check says so
before the run:

"""

XARM7_AFTER = """\
The run with the URDF's friction compensated diverges in a few periods, as the check says.
Not compensating the damping from the measured velocity (`viscous_from="reference"` feeds it
forward from q̇_d) or not at all (`known` without `friction`) keeps it bounded; the
best is to let the law and TDE take the friction the plant has. robosuite's MJCF as its own
model has no danger, but compensating its 1 N m of Coulomb friction on a joint this light
from the measured velocity's sign still costs accuracy (docs/hardware.md, friction-dominated
joints): left to the law it tracks best.
"""

LIMITS = """\
* A **ball or free joint** is an error (tsmc controls fixed-base arms of one-DoF joints);
  **tendons and equality constraints** in a model MJCF are a `tsmc.MJCFWarning` naming them:
  Pinocchio's model does not have them, so the controller does not know them (in a MuJoCo
  plant they act).
* The check's copy of an MJCF plant carries the scenario's `mass_scale`, `link_mass_scale`
  and payload as MuJoCo's plant does (the link scales and the payload's joint named through
  the `joint_map`): its M and gravity equal MuJoCo's to 1e-9
  (`tests/test_third_party_mjcf.py`). What it compares is the dynamics Pinocchio models;
  contacts, tendons and equality constraints of the plant are not in it.
* Contacts are off in the plant, and joint limits unless `Scenario.joint_limits`.
"""


if __name__ == "__main__":
    main()
