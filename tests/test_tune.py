"""Gain tuning (issue 28): tsmc.tune and tsmc tune.

On a synthetic study whose metric is a known function of the gain (computed torque on a unit
double integrator under a constant push: the error held is d/k_p, the first command k_p e₀),
the tuner finds the constrained optimum, the same on serial and processes. The space holds the
law's constraints by construction; a resumed tuning (after a SIGINT to the command, too) makes
the trials an uninterrupted one makes; bad input names itself; without optuna, the extra is
named.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import re
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import tsmc
from commands import cli
from processes import default_sigint, wait_until
from robots import robot
from tsmc import MissingExtraError, StudySpecError
from tsmc.studies import tuning as tune_module
from tsmc.studies.tuning import Tuning, parse_space, tune

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

needs_tune = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("optuna", "pandas", "pyarrow")),
    reason="needs the tune extra (optuna, pandas, pyarrow)",
)

SPACE = {"eta": ("log", 1e-3, 1e-1), "lam": (2.0, 20.0), "m": [5, 7, 9], "n": [3, 5, 7]}
RUN = {
    "samples": 2,
    "perturb": {"mass_scale": ("uniform", 0.8, 1.2)},
    "executor": "serial",
    "duration": 1.0,
    "constraints": {"hf_fraction": 0.05},
}
SPEC = """\
scenario = "paper-3dof"
law = "theorem2"
samples = 2
trials = {trials}
duration = {duration}

[space]
lam = ["uniform", 2.0, 20.0]
eta = ["log", 1e-3, 1e-1]
m = [5, 7, 9]
n = [3, 5, 7]

[constraints]
hf_fraction = 0.05

[perturb]
mass_scale = ["uniform", 0.8, 1.2]

[options]
discretization = "implicit"
"""


def run(out, trials):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return tune("paper-3dof", "theorem2", SPACE, trials=trials, out=out, **RUN)


def same(a, b) -> bool:
    """The same trials: every column but their wall times."""
    return a.drop(columns="seconds").equals(b.drop(columns="seconds"))


# --- a known optimum --------------------------------------------------------------------------

PUSH, START, U_MAX = 0.2, 0.5, 10.0


def _hold(t):
    return np.zeros(1), np.zeros(1), np.zeros(1)


def _push(t, q, dq):
    return np.array([PUSH])


def synthetic() -> tsmc.Scenario:
    """ë = −k_p e − k_d ė + d from e₀: max|e| over t ≥ 4 s is d/k_p, peak |u| is k_p e₀.

    (With k_d = 9, critically damped near the optimum k_p = 20, what is left of the transient
    by t = 4 s is 2e-5 of d/k_p; by 3 s it was 4e-3.)
    """
    return tsmc.Scenario("synthetic", robot("unit"), reference=_hold, q0=np.array([START]),
                         disturbance=_push, duration=5.0, window_start=4.0,
                         control_rate=500.0)  # fmt: skip


@needs_tune
@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_tune_finds_a_known_constrained_optimum(executor):
    """The least d/k_p with k_p e₀ <= U: k_p* = U/e₀ = 20, on the constraint's edge."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tuning = tune(synthetic(), "computed_torque", {"kp": ("log", 1.0, 100.0)},
                      objective="max_error:max", constraints={"peak_abs_u:max": U_MAX},
                      samples=1, trials=30, executor=executor, workers=2, kd=9.0)  # fmt: skip
    kp = tuning.best["kp"]
    assert 0.95 * U_MAX / START <= kp <= U_MAX / START  # measured 19.27 in 30 trials
    best = tuning.trials.set_index("kp").loc[kp]
    assert best["max_error:max"] == pytest.approx(PUSH / kp, rel=1e-3)  # the known function
    runs = tuning.runs
    assert runs[runs["kp"] == kp]["peak_abs_u"].max() <= U_MAX  # the best meets its constraint
    assert tuning.best == {"kd": 9.0, "kp": kp} and tuning.options == {}  # (every gain)
    above = tuning.trials[tuning.trials["kp"] > U_MAX / START]
    assert len(above) and not above["feasible"].any()  # (better, but breaking the bound)


@needs_tune
def test_serial_and_processes_tune_the_same():
    bests = []
    for executor in ("serial", "processes"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bests.append(tune(synthetic(), "computed_torque", {"kp": ("log", 1.0, 100.0)},
                              objective="max_error:max", samples=2, trials=6,
                              executor=executor, workers=2, kd=10.0).trials)  # fmt: skip
    assert same(bests[0], bests[1])


# --- the space, the objective, bad input ------------------------------------------------------


def test_the_lists_are_offered_as_the_combinations_the_law_accepts():
    space = parse_space("theorem2", SPACE)
    pairs = {(c["m"], c["n"]) for c in space.combinations}
    assert pairs == {(m, n) for m in (5, 7, 9) for n in (3, 5, 7) if m > n and 1 + 1 - m / n > 0}
    assert [d.name for d in space.ranges] == ["eta", "lam"] and space.ranges[0].log


@pytest.mark.parametrize(
    ("space", "message"),
    [
        ({"etta": (0.1, 1.0)}, r"space\.etta: 'theorem2' has no such gain; its gains: "),
        ({"eta": (0.1, 0.1)}, r"space\.eta: an empty range: low 0.1 is not below high 0.1"),
        ({"eta": (-1.0, 1.0)}, r"space\.eta: the range \[-1.0, 1.0\] leaves 'theorem2'"),
        ({"eta": ("lin", 0.1, 1.0)}, r"space\.eta: expected \(low, high\)"),
        ({"eta": ("log", 0.0, 1.0)}, r"space\.eta: a log range needs low > 0"),
        ({"m": []}, r"space\.m: an empty list of values"),
        ({"m": [3], "n": [5]}, r"space\.m: no combination of the values of m, n is valid"),
        ({}, r"space: expected \{gain"),
    ],
)  # fmt: skip
def test_a_bad_space_is_an_error_that_names_the_gain(space, message):
    with pytest.raises(StudySpecError, match=message):
        parse_space("theorem2", space)


@needs_tune
@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"objective": "max_eror"}, r"objective: unknown metric 'max_eror'; the study's metrics"),
        ({"objective": "max_error:p99"}, r"objective: unknown statistic 'p99'"),
        ({"constraints": {"hf_fracton": 0.1}}, r"constraints\.hf_fracton: unknown metric"),
        ({"constraints": {"failures": -1}}, r"constraints\.failures: expected a count >= 0"),
        ({"trials": 0}, r"trials: expected a count >= 1"),
        ({"lam": 3.0}, r"lam: given in space and as a fixed option"),
    ],
)  # fmt: skip
def test_a_bad_objective_constraint_or_count_is_named(options, message):
    with pytest.raises(StudySpecError, match=message):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, executor="serial", **options)


def test_without_optuna_the_tune_extra_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)  # (import optuna raises ImportError)
    with pytest.raises(MissingExtraError, match=r"pin-tsmc\[tune\]"):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, executor="serial")


# --- resume -----------------------------------------------------------------------------------


@needs_tune
def test_a_resumed_tuning_makes_the_trials_an_uninterrupted_one_makes(tmp_path):
    first = run(tmp_path / "a", 3)
    assert len(first.trials) == 3
    resumed = run(tmp_path / "a", 5)  # the three kept, two more made
    whole = run(tmp_path / "b", 5)
    assert same(resumed.trials, whole.trials)
    assert resumed.best == whole.best == Tuning.load(tmp_path / "a").best
    assert sorted(p.name for p in (tmp_path / "a" / "trials").iterdir()) == [
        f"{k:05d}" for k in range(5)
    ]
    assert len(resumed.runs) == 5 * 2 and set(resumed.runs["trial"]) == set(range(5))


@needs_tune
def test_the_best_trial_meets_the_constraints(tmp_path):
    tuning = run(tmp_path / "c", 5)
    best = tuning.trials[tuning.trials["feasible"]].sort_values("max_error:p95").iloc[0]
    tuned = {name: best[name] for name in ("eta", "lam", "m", "n")}
    paper = tsmc.scenario("paper-3dof").gains_for("theorem2")  # the rest: the scenario's
    assert tuning.best == {**paper, **tuned}
    assert not tuning.trials["feasible"].all()  # (a trial broke hf <= 0.05: not the best)


@needs_tune
def test_a_directory_of_another_tuning_is_refused(tmp_path):
    run(tmp_path / "d", 1)
    with pytest.raises(StudySpecError, match=r"out: .* holds another tuning"):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, trials=1, out=tmp_path / "d",
             **RUN)  # fmt: skip


@needs_tune
def test_a_tuning_of_two_objectives_has_a_front_and_draws_it(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tuning = tune("paper-3dof", "theorem2", SPACE, objective=["max_error", "hf_fraction"],
                      trials=6, **{**RUN, "constraints": None})  # fmt: skip
    front = tuning.pareto[tuning.objectives].to_numpy()
    for row in front:  # no trial dominates a point of the front
        values = tuning.trials[tuning.objectives].to_numpy()
        assert not np.any(np.all(values <= row, axis=1) & np.any(values < row, axis=1))
    written = tuning.figures(tmp_path / "figures")
    assert sorted(p.name for p in written) == ["history.png", "importance.png", "pareto.png"]
    with pytest.raises(StudySpecError, match="kind: expected one of history, pareto"):
        tuning.plot("front")


# --- the command ------------------------------------------------------------------------------


@needs_tune
def test_tsmc_tune_prints_the_best_gains_as_toml_and_python(tmp_path, capsys):
    spec = tmp_path / "t.toml"
    spec.write_text(SPEC.format(trials=3, duration=1.0))
    out = tmp_path / "tuned"
    code, stdout, _ = cli(["tune", str(spec), "--out", str(out), "--executor", "serial"],
                          capsys)  # fmt: skip
    assert code == 0, stdout
    tuning = Tuning.load(out)
    assert 'discretization = "implicit"' in stdout and f"lam = {tuning.best['lam']!r}" in stdout
    assert "tsmc.TSMCController(robot, 'theorem2', discretization='implicit', lam=" in stdout
    assert tuning.options == {"discretization": "implicit"} and tuning.best["b"] == 1
    assert "3 trials (0 resumed)" in stdout
    assert (out / "figures" / "history.png").is_file()
    code, stdout, _ = cli(["tune", str(spec), "--out", str(out), "--trials", "4", "-q",
                           "--executor", "serial"], capsys)  # fmt: skip
    assert code == 0 and "4 trials (3 resumed)" in stdout


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('law = "theorem2"\nscenario = "paper-3dof"\nspace = {lam = [1, 2]}\nspex = 1\n',
         r"t\.toml: spex: unknown key; the keys of a tuning"),
        ('scenario = "paper-3dof"\nspace = {lam = [1, 2]}\n', r"t\.toml: law: missing"),
        ('law = "theorem2"\nspace = {lam = [1, 2]}\n', r"t\.toml: scenario: missing"),
        ('law = 3\nscenario = "paper-3dof"\nspace = {}\n', r"t\.toml: law: wrong type: int"),
    ],
)  # fmt: skip
def test_a_bad_tuning_spec_is_a_one_line_error_naming_the_file_and_key(tmp_path, capsys, text,
                                                                       message):  # fmt: skip
    spec = tmp_path / "t.toml"
    spec.write_text(text)
    code, _, err = cli(["tune", str(spec), "--out", str(tmp_path / "o")], capsys)
    assert code == 1 and err.count("\n") == 1, err
    assert re.search(message, err), err


@needs_tune
def test_a_bad_space_in_a_spec_names_the_file(tmp_path, capsys):
    spec = tmp_path / "t.toml"
    spec.write_text('law = "theorem2"\nscenario = "paper-3dof"\n[space]\netta = [1.0, 2.0]\n')
    code, _, err = cli(["tune", str(spec), "--out", str(tmp_path / "o")], capsys)
    assert code == 1 and "t.toml: space.etta: 'theorem2' has no such gain" in err


@pytest.mark.slow
@needs_tune
def test_sigint_to_tsmc_tune_keeps_the_trials_and_the_rerun_ends_as_an_uninterrupted_one(
    tmp_path, capsys
):
    spec = tmp_path / "t.toml"
    spec.write_text(SPEC.format(trials=10, duration=3.0))
    out = tmp_path / "tuned"
    proc = subprocess.Popen(
        [sys.executable, "-m", "tsmc", "tune", str(spec), "--out", str(out), "--workers", "2",
         "-q", "--no-figures"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, preexec_fn=default_sigint,
    )  # fmt: skip
    try:  # on a state, not a clock: two trials made (or tsmc ended first)
        wait_until(lambda: (out / "trials" / "00002").is_dir(), lambda: proc.poll() is None,
                   "the tuning never reached its third trial")  # fmt: skip
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, err
    kept = Tuning.load(out).trials
    assert 2 <= len(kept) < 10
    code, stdout, _ = cli(["tune", str(spec), "--out", str(out), "--workers", "2", "-q",
                           "--no-figures"], capsys)  # fmt: skip
    assert code == 0 and f"10 trials ({len(kept)} resumed)" in stdout
    whole = tmp_path / "whole"
    code, _, _ = cli(["tune", str(spec), "--out", str(whole), "--workers", "2", "-q",
                      "--no-figures"], capsys)  # fmt: skip
    assert code == 0
    assert same(Tuning.load(out).trials, Tuning.load(whole).trials)
    assert Tuning.load(out).best == Tuning.load(whole).best


def test_the_default_objective_is_the_95th_percentile_of_the_worst_max_error():
    assert tune_module.DEFAULT_OBJECTIVE == "max_error:p95"
    pd = pytest.importorskip("pandas")

    runs = pd.DataFrame({"status": ["ok"] * 20, "max_error": np.arange(20.0)})
    assert tune_module._reduce(runs, "max_error", "p95") == pytest.approx(18.05)
    runs.loc[3, "status"] = "diverged"
    assert tune_module._reduce(runs, "max_error", "p95") == np.inf  # a failed draw: inf


@needs_tune
def test_tsmc_tune_with_no_feasible_trial_exits_1_and_keeps_the_trials(tmp_path, capsys):
    spec = tmp_path / "t.toml"
    spec.write_text(SPEC.format(trials=2, duration=1.0).replace("hf_fraction = 0.05",
                                                                "hf_fraction = -1.0"))  # fmt: skip
    out = tmp_path / "tuned"
    code, _, err = cli(["tune", str(spec), "--out", str(out), "--executor", "serial", "-q"],
                       capsys)  # fmt: skip
    assert code == 1 and "tsmc: error: no trial met the constraints" in err
    tuning = Tuning.load(out)
    assert tuning.best is None and len(tuning.trials) == 2 and not tuning.trials["feasible"].any()


@needs_tune
def test_law_constraints_never_make_an_invalid_gain_trial():
    """Exponents listed with every odd value: only the combinations the law accepts are tried."""
    from tsmc.control.laws import make_gains

    space = {"lam": (2.0, 20.0), "m": [3, 5, 7, 9], "n": [3, 5, 7, 9], "b": [1, 3]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tuning = tune("paper-3dof", "theorem2", space, trials=12, **RUN)
    assert len(tuning.trials) == 12  # every trial finished (none failed on a gain)
    for _, row in tuning.trials.iterrows():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # (b = 3: valid, asymptotic reaching, a warning)
            make_gains("theorem2", lam=row["lam"], m=row["m"], n=row["n"], b=row["b"])
        assert row["m"] > row["n"] and row["b"] + 1 - row["m"] / row["n"] > 0


@needs_tune
@pytest.mark.slow
def test_a_tuning_on_a_local_dask_cluster_makes_the_trials_serial_makes():
    runs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for executor in ("serial", "dask"):
            runs.append(tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, trials=3,
                             samples=2, duration=0.5, executor=executor, workers=1))  # fmt: skip
    assert same(runs[0].trials, runs[1].trials)


@needs_tune
@pytest.mark.parametrize(
    "path", sorted((EXAMPLES / "studies").glob("tune_*.toml")), ids=lambda p: p.name
)
def test_every_example_tuning_spec_loads_and_runs_a_trial(path, tmp_path):
    from tsmc.studies.specfile import load_tuning_spec

    spec = load_tuning_spec(path)
    spec.update(samples=1, trials=1, duration=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tuning = tune(**spec, executor="serial", out=tmp_path / "t")
    assert len(tuning.trials) == 1 and set(tuning.runs["status"]) == {"ok"}


@needs_tune
@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"samples": 0}, r"samples"),
        ({"perturb": {"mass_scale": ("uniformm", 0.8, 1.2)}}, r"perturb\.mass_scale"),
        ({"discretization": "implict"}, r"discretization"),
        ({"executor": "thread"}, r"executor: expected one of"),
    ],
)  # fmt: skip
def test_what_a_trial_would_refuse_is_named_before_anything_is_written(tmp_path, options,
                                                                       message):  # fmt: skip
    out = tmp_path / "t"
    with pytest.raises(StudySpecError, match=message):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, **{"executor": "serial", **options},
             trials=1, out=out)  # fmt: skip
    assert not out.exists()
