"""Gain tuning (issue 28, first part): the space by construction, bad input named, resume.

Every trial is a small study through the real study path (tsmc.sweep), on paper-3dof's short
runs here; a resumed tuning makes the same trials as an uninterrupted one with the same seed.
"""

from __future__ import annotations

import warnings

import pytest

from tsmc import StudySpecError
from tsmc.studies.tune import Tuning, parse_space, tune

optuna = pytest.importorskip("optuna")
pytest.importorskip("pandas")

SPACE = {"eta": ("log", 1e-3, 1e-1), "lam": (2.0, 20.0), "m": [5, 7, 9], "n": [3, 5, 7]}
RUN = {
    "samples": 2,
    "perturb": {"mass_scale": ("uniform", 0.8, 1.2)},
    "executor": "serial",
    "duration": 1.0,
    "constraints": {"hf_fraction": 0.05},
}


def run(out, trials):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return tune("paper-3dof", "theorem2", SPACE, trials=trials, out=out, **RUN)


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


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"objective": "max_eror"}, r"objective: unknown metric 'max_eror'; the study's metrics"),
        ({"objective": "max_error:p99"}, r"objective: unknown statistic 'p99'"),
        ({"constraints": {"hf_fracton": 0.1}}, r"constraints\.hf_fracton: unknown metric"),
        ({"constraints": {"failures": -1}}, r"constraints\.failures: expected a count >= 0"),
        ({"trials": 0}, r"trials: expected a count >= 1"),
    ],
)  # fmt: skip
def test_a_bad_objective_constraint_or_count_is_named(options, message):
    with pytest.raises(StudySpecError, match=message):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, executor="serial", **options)


def test_a_resumed_tuning_makes_the_trials_an_uninterrupted_one_makes(tmp_path):
    first = run(tmp_path / "a", 3)
    assert len(first.trials) == 3
    resumed = run(tmp_path / "a", 5)  # the three kept, two more made
    whole = run(tmp_path / "b", 5)
    assert resumed.trials.equals(whole.trials)
    assert resumed.best == whole.best == Tuning.load(tmp_path / "a").best
    assert len(list((tmp_path / "a" / "trials").iterdir())) == 5


def test_the_best_trial_meets_the_constraints(tmp_path):
    tuning = run(tmp_path / "c", 5)
    best = tuning.trials[tuning.trials["feasible"]].sort_values("max_error:p95").iloc[0]
    assert tuning.best == {name: best[name] for name in ("eta", "lam", "m", "n")}
    assert not tuning.trials["feasible"].all()  # (one trial broke hf <= 0.05: not the best)


def test_a_directory_of_another_tuning_is_refused(tmp_path):
    run(tmp_path / "d", 1)
    with pytest.raises(StudySpecError, match=r"out: .* holds another tuning"):
        tune("paper-3dof", "theorem2", {"lam": (2.0, 20.0)}, trials=1, out=tmp_path / "d",
             **RUN)  # fmt: skip
