"""Studies (tsmc.sweep): the same table whatever runs it, resumable, reproducible, checked."""

from __future__ import annotations

import contextlib
import importlib.util
import multiprocessing
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")

import tsmc  # noqa: E402
from processes import alive, children, started, wait_until  # noqa: E402
from robots import robot  # noqa: E402
from tsmc import (  # noqa: E402
    MissingExtraError,
    Study,
    StudyDirectoryError,
    StudySpecError,
    load_spec,
    sweep,
)
from tsmc.studies import draws, executors, sample_seed  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
needs_dask = pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="needs dask.distributed (the sweep extra)",
)
SMALL = {
    "grid": {"eta": [0.005, 0.01]},
    "samples": 2,
    "perturb": {"mass_scale": ("uniform", 0.8, 1.2), "noise_dq": ("normal+", 0.0, 1e-3)},
    "duration": 0.3,
}
LAWS = ["theorem2", "smc"]


def same_rows(a: Study, b: Study) -> None:
    pd.testing.assert_frame_equal(
        a.runs.drop(columns="wall_time"), b.runs.drop(columns="wall_time")
    )


@pytest.fixture(scope="module")
def serial() -> Study:
    return sweep("paper-3dof", LAWS, executor="serial", **SMALL)


def test_a_study_has_one_row_per_law_grid_point_and_sample_in_canonical_order(serial):
    runs = serial.runs
    assert len(runs) == 2 * 2 * 2
    assert list(runs[["law", "point", "sample"]].itertuples(index=False, name=None)) == [
        (law, p, s) for law in LAWS for p in range(2) for s in range(2)
    ]
    assert (runs["status"] == "ok").all()
    for name in ("max_error", "rms_error", "hf_fraction", "tv_per_s", "effort", "max_abs_u"):
        per_joint = runs[[f"{name}.joint{i}" for i in (1, 2, 3)]].to_numpy()
        assert np.array_equal(runs[name].to_numpy(), per_joint.max(axis=1))  # the worst joint
    # smc has no eta: not applied, and its rows say so (and the summary)
    assert set(runs.loc[runs.law == "smc", "not_applied"]) == {"eta"}
    assert set(runs.loc[runs.law == "theorem2", "not_applied"]) == {""}
    summary = serial.summary()
    assert list(summary[["law", "eta"]].itertuples(index=False, name=None)) == [
        ("theorem2", 0.005),
        ("theorem2", 0.01),
        ("smc", 0.005),
        ("smc", 0.01),
    ]
    assert list(summary.not_applied) == ["", "", "eta", "eta"]
    assert (summary.failure_rate == 0).all() and (summary.p5 <= summary["median"]).all()


@pytest.mark.parametrize("executor", ["processes", pytest.param("dask", marks=needs_dask)])
def test_every_executor_gives_the_same_rows_to_the_bit(serial, executor):
    same_rows(serial, sweep("paper-3dof", LAWS, executor=executor, workers=2, **SMALL))


def test_the_draws_are_paired_across_laws_and_grid_points_and_differ_between_samples(serial):
    runs = serial.runs
    for name in ("mass_scale", "noise_dq", "seed"):
        by_sample = runs.groupby("sample")[name].nunique()
        assert (by_sample == 1).all()  # the same value for every law and grid point
        assert (
            runs.loc[runs["sample"] == 0, name].iloc[0]
            != runs.loc[runs["sample"] == 1, name].iloc[0]
        )
    assert list(runs.loc[runs.point == 0, "seed"][:2]) == [sample_seed(0, 0), sample_seed(0, 1)]


def test_draws_are_a_function_of_seed_and_sample_alone():
    perturb = dict(SMALL["perturb"])
    assert draws(perturb, 7, 3) == draws(perturb, 7, 3)
    assert draws(perturb, 7, 3) != draws(perturb, 8, 3)
    # another name beside it leaves a name's draws as they were
    more = {**perturb, "noise_q": ("uniform", 0.0, 1e-3)}
    assert draws(more, 7, 3)["mass_scale"] == draws(perturb, 7, 3)["mass_scale"]


def test_the_distributions_are_respected():
    perturb = {
        "mass_scale": ("uniform", 0.8, 1.2),
        "noise_dq": ("normal+", 0.0, 1e-3),
        "noise_q": ("normal", 1.0, 0.1),
        "control_rate": ("loguniform", 100.0, 10000.0),
        "discretization": ("choice", ["explicit", "implicit"]),
    }
    drawn = pd.DataFrame([draws(perturb, 0, i) for i in range(2000)])
    assert drawn.mass_scale.between(0.8, 1.2).all()
    assert abs(drawn.mass_scale.mean() - 1.0) < 0.01
    assert (drawn.noise_dq >= 0).all() and abs(
        drawn.noise_dq.mean() - 1e-3 * np.sqrt(2 / np.pi)
    ) < 5e-5
    assert abs(drawn.noise_q.mean() - 1.0) < 0.01 and abs(drawn.noise_q.std() - 0.1) < 0.01
    assert drawn.control_rate.between(100, 10000).all()
    assert abs(np.log10(drawn.control_rate).mean() - 3.0) < 0.05  # uniform in log
    assert set(drawn.discretization) == {"explicit", "implicit"}


def test_link_masses_are_drawn_per_body_independently_one_column_each():
    bodies = ("link1", "link2", "link3")
    drawn = pd.DataFrame(
        [
            draws({"link_mass_scale": ("uniform", 0.8, 1.2)}, 0, i, bodies)["link_mass_scale"]
            for i in range(2000)
        ]
    )
    assert list(drawn.columns) == list(bodies)
    assert drawn.stack().between(0.8, 1.2).all()
    correlation = np.corrcoef(drawn.to_numpy().T)
    assert np.abs(correlation[np.triu_indices(3, 1)]).max() < 0.1
    study = sweep(
        "paper-3dof",
        "theorem2",
        samples=2,
        perturb={"link_mass_scale": ("uniform", 0.8, 1.2)},
        duration=0.05,
        executor="serial",
    )
    columns = [f"link_mass_scale.{b}" for b in bodies]
    assert set(columns) <= set(study.runs.columns)
    assert study.runs.loc[0, columns].nunique() == 3


# A grid whose points run ok, diverge, and raise as they run (a duration shorter than one
# control period: simulate refuses it, the controller's checks do not see it): 2 x 2 points.
MIXED = {"duration": [0.05, 1e-6], "K": [30.0, 1e6]}


def test_a_diverging_run_and_a_raising_run_are_rows_not_the_end_of_the_study():
    study = sweep("paper-3dof", "smc", grid=MIXED, executor="serial")
    assert list(study.runs.status) == ["ok", "diverged", "error", "error"]
    assert "diverged at t" in study.runs.message[1]
    assert study.runs.message[2].startswith("InvalidInputError: duration: 1e-06 s is shorter")
    assert np.isnan(study.runs.max_error[2])
    summary = study.summary()
    assert list(summary.failures) == [0, 1, 1, 1]


def test_the_failures_are_grouped_by_status_and_message_numbers_aside():
    study = sweep("paper-3dof", "smc", grid=MIXED, samples=2, executor="serial")
    failures = study.failures()
    assert failures["status"].tolist() == ["error", "diverged"]  # what tsmc could not make first
    assert failures["runs"].tolist() == [4, 2] and failures["laws"].tolist() == ["smc", "smc"]
    assert failures["message"][0] == study.runs.message[4]
    assert failures["examples"][0] == [("smc", 2, 0), ("smc", 3, 0)]  # one run per point
    assert failures["examples"][1] == [("smc", 1, 0)]
    assert len(sweep("paper-3dof", "smc", grid={"K": [30.0]}, duration=0.05).failures()) == 0


@pytest.mark.parametrize(
    ("laws", "kwargs", "field", "fragments"),
    [
        (  # the case: eta < 0 in the grid was two rows of status error, silently
            ["theorem2", "smc"],
            {"grid": {"eta": [-0.01, 0.005]}},
            "grid.eta",
            ["law 'theorem2' at grid point 0 (eta = -0.01)", "gain 'eta': must be > 0"],
        ),
        (  # a gain valid alone, not with the others (m > n, the power rate's check)
            "barrier",
            {"grid": {"m": [3, 7], "n": [5]}},
            "grid.m",
            ["law 'barrier' at grid point 0 (m = 3, n = 5)", "must be > n"],
        ),
        (  # a drawn gain: the sample and its draw named
            "theorem2",
            {"perturb": {"psi": ("uniform", -1.0, -0.5)}, "samples": 3},
            "perturb.psi",
            ["at grid point 0, sample 0 (psi = -", "drawn)", "2 other run(s) refused so"],
        ),
        (  # a controller option the controller refuses in this combination
            "theorem2",
            {"grid": {"tde_tau": [0.0, 0.01]}},
            "grid.tde_tau",
            ["grid point 1 (tde_tau = 0.01)", "give estimator='tde' too"],
        ),
        (  # an option the law has no use for
            ["smc", "computed_torque"],
            {"grid": {"printed_lambda": [False, True]}},
            "grid.printed_lambda",
            ["law 'computed_torque' at grid point 1 (printed_lambda = True)", "no λ term"],
        ),
    ],
)
def test_a_gain_or_option_a_law_refuses_fails_the_study_before_any_run(
    tmp_path, laws, kwargs, field, fragments
):
    """Issue 22: a bad gain in a grid was a row of status ``error``, and the study went on.

    The law's own checks (those the controller makes when built) now run on every grid
    point before any run: the error names the law, the point and its values, and the gain
    with what it expects; nothing is written.
    """
    out = tmp_path / "study"
    with pytest.raises(StudySpecError) as info:
        sweep("paper-3dof", laws, duration=0.05, executor="processes", out=out, **kwargs)
    assert info.value.field == field
    for fragment in fragments:
        assert fragment in str(info.value)
    assert isinstance(info.value.__cause__, tsmc.TsmcError)  # the controller's own error
    assert not out.exists()


def _raising_disturbance(t, q, dq):
    raise RuntimeError("a disturbance that raises")


def test_an_exception_inside_a_worker_is_a_row_with_its_message():
    sc = tsmc.scenario("paper-3dof").with_options(disturbance=_raising_disturbance)
    study = sweep(sc, LAWS, samples=2, duration=0.05, executor="processes", workers=2)
    assert set(study.runs.status) == {"error"}
    assert set(study.runs.message) == {"RuntimeError: a disturbance that raises"}


# --- resume ----------------------------------------------------------------------------------


def test_an_interrupted_study_resumes_without_redoing_its_finished_runs(tmp_path):
    out = tmp_path / "study"
    kw = {**SMALL, "samples": 3, "executor": "serial", "out": out}

    def stop_after_five(done, total, failures):
        if done >= 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep("paper-3dof", LAWS, progress=stop_after_five, **kw)
    before = Study.load(out).runs
    assert len(before) == 5  # flushed on the way out
    seen = []
    study = sweep("paper-3dof", LAWS, progress=lambda *a: seen.append(a), **kw)
    assert seen[0] == (5, 12, 0) and seen[-1] == (12, 12, 0)
    runs = study.runs
    assert len(runs) == 12 and not runs.duplicated(["law", "point", "sample"]).any()
    kept = runs.merge(before, on=["law", "point", "sample"], suffixes=("", "_before"))
    assert len(kept) == 5
    assert (kept.wall_time == kept.wall_time_before).all()  # the same rows, not new runs
    assert (out / "runs.parquet").is_file() and (out / "summary.csv").is_file()
    assert list((out / "parts").iterdir()) == []
    same_rows(sweep("paper-3dof", LAWS, executor="serial", **{**SMALL, "samples": 3}), study)


def test_the_progress_failure_count_is_every_run_not_ok_resumed_or_made(tmp_path):
    """Issue 23: the failure count given to the progress bar after a resume, and its kinds.

    It must count the failed runs found in out= (a resume) and every status that is not
    ``ok`` (``diverged`` and ``error`` here; ``crashed``: the next test), so that the bar's
    last count is the study's runs not ok.
    """
    out = tmp_path / "study"
    kw = {"grid": MIXED, "samples": 2, "executor": "serial", "out": out}
    # statuses: ok, diverged (2 each), error (4)

    def stop_after_three(done, total, failures):
        if done >= 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep("paper-3dof", "smc", progress=stop_after_three, **kw)
    before = Study.load(out).runs
    assert before["status"].tolist() == ["ok", "ok", "diverged"]
    seen = []
    study = sweep("paper-3dof", "smc", progress=lambda *a: seen.append(a), **kw)
    assert seen[0] == (3, 8, 1)  # resumed: the diverged run found in out= is a failure
    assert seen[-1] == (8, 8, int((study.runs.status != "ok").sum()))
    assert seen[-1][2] == 6 and set(study.runs.status) == {"ok", "diverged", "error"}


def test_the_progress_failure_count_counts_a_crashed_run(tmp_path, monkeypatch):
    """Issue 23: a run that kills its worker (``crashed``) is a failure on the progress bar."""
    import multiprocessing

    marked, _ = _marking(tmp_path, kill={("smc", 0, 1)})
    monkeypatch.setattr(executors, "_execute", marked)  # (the forked workers inherit it)
    seen = []
    study = sweep(
        "paper-3dof",
        "smc",
        grid={"K": [30.0, 1e6]},
        samples=2,
        duration=0.05,
        executor="processes",
        workers=2,
        out=tmp_path / "study",
        progress=lambda *a: seen.append(a),
    )
    assert multiprocessing.active_children() == []
    assert study.runs["status"].tolist() == ["ok", "crashed", "diverged", "diverged"]
    assert seen[-1] == (4, 4, int((study.runs.status != "ok").sum())) == (4, 4, 3)


def test_a_crash_that_left_runs_parquet_and_its_rows_as_a_part_loads_and_resumes_once(tmp_path):
    """Issue 23: duplicate rows when a crash leaves both ``runs.parquet`` and part files.

    A study killed while consolidating (``runs.parquet`` written, its part files not all
    removed yet) holds each row twice: it must load, and the same call consolidate, once each.
    """
    out = tmp_path / "study"
    kw = {"grid": {"K": [30.0, 1e6]}, "samples": 2, "duration": 0.05, "executor": "serial"}
    first = sweep("paper-3dof", "smc", out=out, **kw)
    shutil.copy(out / "runs.parquet", out / "parts" / "part-000000.parquet")
    loaded = Study.load(out).runs
    assert len(loaded) == 4 and not loaded.duplicated(["law", "point", "sample"]).any()
    pd.testing.assert_frame_equal(loaded, first.runs)
    again = sweep("paper-3dof", "smc", out=out, **kw)  # nothing to make: consolidated
    pd.testing.assert_frame_equal(again.runs, first.runs)
    written = pd.read_parquet(out / "runs.parquet")
    assert len(written) == 4 and not written.duplicated(["law", "point", "sample"]).any()
    assert list((out / "parts").iterdir()) == []


KILLED = """
import sys, time
import tsmc, tsmc.studies.store
tsmc.studies.store._FLUSH_ROWS = 1  # a part file per finished chunk
tsmc.sweep("paper-3dof", ["theorem2", "smc"], grid={{"eta": [0.005, 0.01, 0.02]}}, samples=4,
           duration=0.3, executor="processes", workers=2, out={out!r})
"""


def test_a_killed_study_loses_nothing_it_flushed_and_resumes(tmp_path):
    out = tmp_path / "study"
    script = tmp_path / "study.py"
    script.write_text(KILLED.format(out=str(out)))
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    process = subprocess.Popen([sys.executable, str(script)], env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "parts").glob("part-*.parquet"))) < 2:
            assert process.poll() is None, "the study ended before it was killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)  # the study and its workers, at once
        process.wait(30)
    flushed = Study.load(out).runs
    assert 0 < len(flushed) < 24
    study = sweep(
        "paper-3dof",
        LAWS,
        grid={"eta": [0.005, 0.01, 0.02]},
        samples=4,
        duration=0.3,
        executor="serial",
        out=out,
    )
    assert len(study.runs) == 24 and not study.runs.duplicated(["law", "point", "sample"]).any()
    kept = study.runs.merge(flushed, on=["law", "point", "sample"], suffixes=("", "_before"))
    assert len(kept) == len(flushed) and (kept.wall_time == kept.wall_time_before).all()


def test_time_series_are_kept_only_when_asked(tmp_path):
    study = sweep(
        "paper-3dof",
        "smc",
        samples=2,
        duration=0.05,
        executor="serial",
        out=tmp_path / "a",
        keep="npz",
    )
    files = sorted(p.name for p in (tmp_path / "a" / "series").iterdir())
    assert files == ["smc-p0-s0.npz", "smc-p0-s1.npz"]
    result = tsmc.SimulationResult.from_npz(tmp_path / "a" / "series" / files[1])
    assert float(np.max(np.abs(result.e[result.t >= 0.025]).max(axis=0))) == study.runs.max_error[1]
    sweep("paper-3dof", "smc", duration=0.05, executor="serial", out=tmp_path / "b")
    assert not (tmp_path / "b" / "series").exists()


# --- bad specs -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field", "fragment"),
    [
        ({"grid": {"etaa": [1.0]}}, "grid.etaa", "unknown name 'etaa'; a name is a gain ("),
        ({"grid": {"eta": []}}, "grid.eta", "an empty list"),
        ({"grid": {"K": [1.0]}}, "grid.K", "a gain of none of the laws studied"),
        ({"grid": {"seed": [1, 2]}}, "grid.seed", "cannot be varied"),
        (
            {"perturb": {"mass_scale": ("uniform", 1.2, 0.8)}},
            "perturb.mass_scale",
            "low 1.2 > high 0.8",
        ),
        ({"perturb": {"noise_q": ("normal", 0.0, -1.0)}}, "perturb.noise_q", "is < 0"),
        (
            {"perturb": {"noise_q": ("gauss", 0.0, 1.0)}},
            "perturb.noise_q",
            "unknown distribution 'gauss'",
        ),
        (
            {"perturb": {"control_rate": ("loguniform", 0.0, 1.0)}},
            "perturb.control_rate",
            "0 < low",
        ),
        (
            {"grid": {"mass_scale": [1.0]}, "perturb": {"mass_scale": ("uniform", 0.8, 1.2)}},
            "perturb.mass_scale",
            "in the grid too",
        ),
        ({"samples": 0}, "samples", ">= 1"),
        ({"keep": "npz"}, "keep", "needs an out= directory"),
        ({"executor": "threads"}, "executor", "expected one of serial, processes, dask"),
        # Values that cannot run (a scalar payload.position was a raw TypeError, a misspelt
        # option an error per run):
        ({"grid": {"payload.position": [0.1]}}, "grid.payload.position", "expected a position"),
        ({"grid": {"payload.position": [[0, 0]]}}, "grid.payload.position", "[x, y, z]"),
        (
            {"perturb": {"payload.position": ("uniform", 0.0, 0.1)}},
            "perturb.payload.position",
            "uniform draws a number",
        ),
        ({"grid": {"estimator": ["ted"]}}, "grid.estimator", "unknown estimator 'ted'"),
        (
            {"perturb": {"discretization": ("choice", ["explicit", "implict"])}},
            "perturb.discretization",
            "unknown discretization 'implict'",
        ),
        ({"executor": "foo://bar"}, "executor", "not a dask scheduler address"),
        ({"grid": {"tde_tau": [-0.001]}}, "grid.tde_tau", "expected a time >= 0"),
        ({"grid": {"backend": ["numbaa"]}}, "grid.backend", "unknown backend 'numbaa'"),
    ],
)
def test_bad_specs_are_refused_before_anything_runs_naming_the_field(kwargs, field, fragment):
    with pytest.raises(StudySpecError) as info:
        sweep("paper-3dof", "theorem2", **{"duration": 0.01, "executor": "serial", **kwargs})
    assert info.value.field == field
    assert fragment in str(info.value)


def test_an_out_directory_of_another_study_or_of_something_else_is_refused(tmp_path):
    sweep("paper-3dof", "smc", duration=0.02, executor="serial", out=tmp_path / "s")
    with pytest.raises(StudySpecError, match="duration: differs from the study already") as info:
        sweep("paper-3dof", "smc", duration=0.03, executor="serial", out=tmp_path / "s")
    assert info.value.source == tmp_path / "s" / "spec.json"
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(StudyDirectoryError, match="holds no study"):
        sweep("paper-3dof", "smc", duration=0.02, executor="serial", out=tmp_path / "other")
    with pytest.raises(StudyDirectoryError):
        Study.load(tmp_path / "other")


@needs_dask
def test_a_scenario_dask_cannot_receive_is_refused_before_the_study_starts():
    lock = threading.Lock()

    def disturbance(t, q, dq):
        with lock:
            return np.zeros(3)

    sc = tsmc.scenario("paper-3dof").with_options(disturbance=disturbance)
    with pytest.raises(StudySpecError, match="scenario: cannot be sent to dask workers"):
        sweep(sc, "smc", duration=0.01, executor="dask")


def test_the_sweep_extra_missing_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingExtraError, match=r"pin-tsmc\[sweep\]") as info:
        sweep("paper-3dof", "smc", duration=0.01, executor="serial")
    assert info.value.extra == "sweep"


# --- TOML specs ------------------------------------------------------------------------------


def test_a_toml_spec_gives_the_sweeps_arguments(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(
        textwrap.dedent(
            """
            scenario = "paper-3dof"
            laws = ["theorem2", "smc"]
            samples = 2
            seed = 3
            duration = 0.05

            [grid]
            eta = [0.005, 0.01]

            [perturb]
            mass_scale = ["uniform", 0.8, 1.2]
            link_mass_scale = ["normal+", 1.0, 0.1]
            """
        )
    )
    spec = load_spec(path)
    assert spec == {
        "scenario": "paper-3dof",
        "laws": ["theorem2", "smc"],
        "samples": 2,
        "seed": 3,
        "duration": 0.05,
        "grid": {"eta": [0.005, 0.01]},
        "perturb": {"mass_scale": ("uniform", 0.8, 1.2), "link_mass_scale": ("normal+", 1.0, 0.1)},
    }
    assert len(sweep(**spec, executor="serial").runs) == 8


@pytest.mark.parametrize(
    ("text", "field", "fragment"),
    [
        ('scenario = "paper-3dof"\nlaws = "smc"\nsample = 2\n', "sample", "unknown key"),
        ('scenario = "paper-3dof"\nlaws = "smc"\nsamples = "2"\n', "samples", "wrong type"),
        ('scenario = "paper-3dof"\n', "laws", "missing"),
        (
            'scenario = "paper-3dof"\nlaws = "smc"\n[perturb]\nmass_scale = ["uniform", 2, 1]\n',
            "perturb.mass_scale",
            "low 2 > high 1",
        ),
        ('scenario = "paper-3dof"\nlaws = "smc"\n[grid]\nfoo = [1]\n', "grid.foo", "unknown name"),
        ("scenario = \n", "file", "not TOML"),
    ],
)
def test_a_bad_toml_spec_is_an_error_naming_the_field_and_the_file(tmp_path, text, field, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(StudySpecError) as info:
        load_spec(path)
    assert info.value.field == field and info.value.source == path
    assert fragment in str(info.value) and str(path) in str(info.value)


# --- a real dask cluster -----------------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _closure_scenario():
    scale = 0.5  # a closure: reaches the workers by cloudpickle

    def disturbance(t, q, dq):
        return -scale * tsmc.scenarios.paper_disturbance(t) * np.ones(3)

    return tsmc.scenario("paper-3dof").with_options(disturbance=disturbance)


@needs_dask
def test_a_scheduler_and_two_workers_started_by_hand_give_the_same_rows():
    from dask.distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    common = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--host", "127.0.0.1"]
    processes = [subprocess.Popen([*scheduler, "--port", str(port), "--no-dashboard"], **common)]
    try:
        for _ in range(2):
            processes.append(
                subprocess.Popen(
                    [*worker, "--nthreads", "1", "--no-dashboard", "--no-nanny"], **common
                )
            )
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            sc = _closure_scenario()
            by_hand = sweep(sc, LAWS, executor=client, **SMALL)
            assert client.status == "running"  # the user's client, left open
        same_rows(sweep(sc, LAWS, executor="serial", **SMALL), by_hand)
        same_rows(
            sweep("paper-3dof", LAWS, executor="serial", **SMALL),
            sweep("paper-3dof", LAWS, executor=address, **SMALL),
        )
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)
    assert all(p.poll() is not None for p in processes)
    import psutil

    left = [
        p.info
        for p in psutil.process_iter(["pid", "cmdline"])
        if address in " ".join(p.info["cmdline"] or ())
    ]
    left += [
        p.info
        for p in psutil.process_iter(["pid", "cmdline"])
        if f"--port {port}" in " ".join(p.info["cmdline"] or ())
    ]
    assert left == []


def test_a_toml_spec_may_name_a_robot_for_its_default_tracking_task(tmp_path):
    (tmp_path / "study.toml").write_text(
        'robot = "ur5"\nlaws = "computed_torque"\nduration = 0.05\n'
    )
    spec = load_spec(tmp_path / "study.toml")
    sc = spec["scenario"]
    assert isinstance(sc, tsmc.Scenario) and sc.name == "ur5-tracking"
    study = sweep(**spec, executor="serial")
    assert study.runs["status"].tolist() == ["ok"]
    assert list(study.runs.filter(like="max_error.").columns) == [
        f"max_error.{j}" for j in tsmc.load_robot("ur5").model.names[1:]
    ]


def test_a_toml_robot_file_is_relative_to_the_spec_and_a_missing_one_is_named(tmp_path):
    (tmp_path / "study.toml").write_text('robot = "arm.urdf"\nlaws = "smc"\n')
    with pytest.raises(StudySpecError, match=r"no URDF file .*arm\.urdf") as info:
        load_spec(tmp_path / "study.toml")
    assert info.value.field == "robot"
    (tmp_path / "both.toml").write_text('robot = "ur5"\nscenario = "paper-3dof"\nlaws = "smc"\n')
    with pytest.raises(StudySpecError, match="not both"):
        load_spec(tmp_path / "both.toml")


def test_a_toml_estimator_none_is_no_estimator(tmp_path):
    (tmp_path / "study.toml").write_text(
        'scenario = "paper-3dof"\nlaws = "theorem2"\nduration = 0.05\n'
        '[grid]\ndiscretization = ["implicit"]\nestimator = ["none", "tde"]\n'
    )
    spec = load_spec(tmp_path / "study.toml")
    assert spec["grid"]["estimator"] == [None, "tde"]
    runs = sweep(**spec, executor="serial").runs
    assert runs["status"].tolist() == ["ok", "ok"]
    assert runs["estimator"].isna().tolist() == [True, False]


def test_a_studys_table_tells_the_figures_its_grid_its_draws_and_their_units(tmp_path):
    study = sweep(
        "paper-3dof",
        ["smc", "theorem2"],
        grid={"control_rate": [500.0, 1000.0]},
        perturb={"link_mass_scale": ("uniform", 0.9, 1.1), "payload.mass": ("uniform", 0, 1)},
        samples=2,
        duration=0.05,
        executor="serial",
    )
    attrs = study.runs.attrs
    assert attrs["grid"] == ["control_rate"]
    assert attrs["perturb"] == [
        "link_mass_scale.link1", "link_mass_scale.link2", "link_mass_scale.link3", "payload.mass"
    ]  # fmt: skip
    assert attrs["units"]["control_rate"] == "Hz" and attrs["units"]["payload.mass"] == "kg"
    paths = study.figures(tmp_path / "figures")
    assert sorted(p.name for p in paths) == ["study_boxplot_control_rate.png", "study_scatter.png"]


def test_runs_parquet_gives_the_unit_of_every_measure_column_each_joint_its_own(tmp_path):
    """Issue 22: runs.parquet's attrs gave the grid's units only, none of the measures'."""
    from tsmc.studies.table import column_units, metric_units

    out = tmp_path / "study"
    kw = {"grid": {"eta": [0.005]}, "duration": 0.05, "executor": "serial", "out": out}
    sweep("paper-3dof", "theorem2", **kw)
    runs = pd.read_parquet(out / "runs.parquet")
    units = runs.attrs["units"]
    measures = [c for c in runs.columns if c.partition(".")[0] in tsmc.studies.METRICS]
    assert set(measures) <= set(units) and "max_error.joint2" in measures
    assert units["max_error"] == units["rms_error.joint1"] == "rad"  # as metrics.json's
    assert units["max_abs_u.joint3"] == "N m" and units["tv_per_s"] == "N m/s"
    assert units["final_Dhat.joint1"] == "rad/s^2" and units["settle_time"] == "s"
    assert units["hf_fraction"] == units["hf_fraction.joint1"] == units["limit_ratio"] == "1"
    assert Study.load(out).runs.attrs["units"] == units  # read back, as written
    # Stopped after its last run, before consolidating: the part files give the units.
    again = tmp_path / "again"

    def stop_at_the_end(done, total, failures):
        if done == total:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep("paper-3dof", "theorem2", **{**kw, "out": again}, progress=stop_at_the_end)
    assert Study.load(again).runs.attrs["units"] == units
    sweep("paper-3dof", "theorem2", **{**kw, "out": again})  # made nothing: all resumed
    assert pd.read_parquet(again / "runs.parquet").attrs["units"] == units
    # A prismatic robot: metres and newtons, in every column (memory, no directory).
    sc = tsmc.robot_tracking(robot("xy"), 0.05)
    study = sweep(sc, "smc", executor="serial")
    units = study.runs.attrs["units"]
    assert units["max_error.x"] == units["max_error"] == "m" and units["effort.y"] == "(N)^2 s"
    # Joints of both kinds: the worst joint's column is "per joint", each joint its own.
    mixed = SimpleNamespace(
        output_names=("j", "x"), output_units=("rad", "m"), input_names=("j", "x"),
        input_units=("N m", "N"), input_unit="N m",
    )  # fmt: skip
    columns = column_units(mixed)
    assert metric_units(mixed)["max_error"] == columns["max_error"] == "per joint"
    assert (columns["max_error.j"], columns["max_error.x"]) == ("rad", "m")
    assert (columns["max_abs_u.j"], columns["tv_per_s.x"]) == ("N m", "N/s")
    assert columns["final_Dhat.x"] == "m/s^2"


def test_a_studys_rows_have_the_rate_ratio_beside_the_limit_ratio_with_its_unit():
    """Issue 24: a run's rate ratio per input and its worst, in the table as in the result."""
    import math

    sc = tsmc.scenario("paper-3dof").with_options(rate_limit=(500.0, 500.0, math.inf))
    runs = sweep(sc, "smc", duration=0.05, executor="serial").runs
    result = tsmc.simulate(sc, "smc", duration=0.05)
    ratio = result.rate_ratio()
    assert ratio[0] > 1 and math.isnan(ratio[2])  # a sign law's jumps beyond 0.5 N m a period
    row = runs.iloc[0]
    assert row["rate_ratio.joint1"] == ratio[0] and row["rate_ratio.joint2"] == ratio[1]
    assert math.isnan(row["rate_ratio.joint3"]) and row["rate_ratio"] == np.nanmax(ratio)
    assert bool(row["within_limits"]) is False and result.within_limits is False
    columns = list(runs.columns)
    assert columns.index("rate_ratio") == columns.index("limit_ratio.joint3") + 1
    units = runs.attrs["units"]
    assert units["rate_ratio"] == units["rate_ratio.joint2"] == "1"


def test_forked_workers_end_on_sigterm_and_sighup_whatever_handler_the_parent_set():
    """Issue 22: workers inherited the parent's SIGTERM handler and lived on when stopped.

    A Python handler in a worker raises inside its job (the pool sends that back as the job's
    result) and the worker goes on to the next; a worker must take both signals at their
    default, hold none of them, and keep what the parent ignores ignored.
    """
    from tsmc.studies.pool import in_parallel

    def raising(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, raising), signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        [(_, seen)] = list(in_parallel(_worker_signals, [0], workers=1))
    finally:
        signal.signal(signal.SIGTERM, previous[0])
        signal.signal(signal.SIGHUP, previous[1])
    assert seen == (signal.SIG_DFL, signal.SIG_IGN, set())


def _worker_signals(_):
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    held = blocked & {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    return signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGHUP), held


def test_a_finished_study_keeps_its_rows_and_no_time_series():
    import gc

    def results() -> int:  # (other tests' fixtures may hold some: count the difference)
        gc.collect()
        # type(), not isinstance(): isinstance asks a dead weakref.proxy among the objects for
        # its __class__, which raises ReferenceError (seen once in CI, from another test's).
        return sum(type(o) is tsmc.SimulationResult for o in gc.get_objects())

    before = results()
    study = sweep("paper-3dof", "smc", samples=6, duration=0.05, executor="serial")
    assert results() <= before  # every run's result was reduced to its row and let go
    assert len(study.runs) == 6


# --- review findings: each test names the bug it guards against ------------------------------


def test_a_study_in_which_no_run_succeeds_is_consolidated_with_nan_statistics(tmp_path):
    """Every run failing left no max_error column: summary() raised, nothing consolidated."""
    out = tmp_path / "study"
    kw = {"grid": {"duration": [1e-6]}, "samples": 2, "executor": "serial"}  # (too short)
    study = sweep("paper-3dof", "smc", out=out, **kw)
    assert (out / "runs.parquet").is_file() and (out / "summary.csv").is_file()
    summary = study.summary()
    assert summary[["runs", "failures", "n"]].values.tolist() == [[2, 2, 0]]
    assert summary[["median", "p5", "p95"]].isna().all(axis=None)
    assert study.runs["max_error"].dtype == np.float64 and study.runs["max_error"].isna().all()
    assert len(sweep("paper-3dof", "smc", out=out, **kw).runs) == 2  # and it resumes
    in_memory = sweep("paper-3dof", "smc", **kw)
    assert in_memory.summary("hf_fraction")["failures"].tolist() == [2]
    with pytest.raises(StudySpecError, match="metric: no column 'max_eror'"):
        study.summary("max_eror")  # an unknown metric is still an error


def test_a_study_directory_with_only_its_spec_has_an_empty_summary(tmp_path):
    """Study.load(out).summary() of a directory whose study had not written a row raised."""
    out = tmp_path / "study"

    def stop(done, total, failures):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(
            "paper-3dof",
            "smc",
            grid={"K": [5.0]},
            duration=0.05,
            executor="serial",
            out=out,
            progress=stop,
        )
    summary = Study.load(out).summary()
    assert len(summary) == 0 and {"runs", "n", "median"} <= set(summary.columns)


def _marking(tmp_path, kill=(), kill_once=()):
    """A _execute that leaves a file per finished run and kills its process at given keys."""
    execute = executors._execute
    marks = tmp_path / "marks"
    marks.mkdir()

    def marked(run, sc):
        key = "-".join(map(str, run.key))
        if run.key in kill:
            os._exit(3)
        if run.key in kill_once and not (tmp_path / f"killed-{key}").exists():
            (tmp_path / f"killed-{key}").touch()
            os._exit(3)
        row = execute(run, sc)
        with open(marks / f"{key}-{os.getpid()}-{time.monotonic_ns()}", "w"):
            pass
        return row

    return marked, marks


def test_an_interrupted_processes_study_keeps_every_run_that_had_finished(tmp_path, monkeypatch):
    """Rows came back per chunk of 32: Ctrl-C lost every run finished inside unfinished chunks.

    Issue 23 (flaky under load): the interrupt came 0.3 s after the first row, when a worker
    could be between a run's mark and its row, and needed three runs done by then. Now runs
    from sample 6 on hold their worker (without a mark), and the interrupt comes, at the
    first row, once both workers hold: every run before is finished and its row sent, five of
    them not yet consumed by the study.
    """
    import multiprocessing

    marked, marks = _marking(tmp_path)
    held = tmp_path / "held"
    held.mkdir()

    def holding(run, sc):
        if run.sample >= 6:  # a worker stops here, until the study stops it
            (held / f"{run.sample}-{os.getpid()}").touch()
            threading.Event().wait()
        return marked(run, sc)

    monkeypatch.setattr(executors, "_execute", holding)  # (the forked workers inherit it)
    out = tmp_path / "study"
    before = children(os.getpid())
    workers: dict[int, int | None] = {}  # pid -> start time (its identity)

    def interrupt(done, total, failures):
        if done == 0:
            return
        pids = children(os.getpid()) - before
        workers.update({pid: started(pid) for pid in pids})
        wait_until(
            lambda: len(list(held.iterdir())) == 2,
            lambda: sum(alive(pid, start) for pid, start in workers.items()) == 2,
            "a worker died before the study was interrupted",
        )
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(
            "paper-3dof",
            "smc",
            samples=16,
            duration=0.05,
            executor="processes",
            workers=2,
            out=out,
            progress=interrupt,
        )
    assert multiprocessing.active_children() == []
    assert len(workers) == 2 and not any(alive(pid, start) for pid, start in workers.items())
    kept = Study.load(out).runs
    assert len(list(marks.iterdir())) == 6  # finished: samples 0 to 5, one consumed
    assert kept["sample"].tolist() == list(range(6))  # every finished run, and no other


def test_a_run_that_kills_its_worker_is_a_crashed_row_and_the_study_goes_on(tmp_path, monkeypatch):
    """A worker's death failed the study (and every resume): nothing of its chunks was kept."""
    import multiprocessing

    marked, marks = _marking(tmp_path, kill={("smc", 0, 5)}, kill_once={("smc", 0, 9)})
    monkeypatch.setattr(executors, "_execute", marked)
    out = tmp_path / "study"
    study = sweep(
        "paper-3dof", "smc", samples=16, duration=0.05, executor="processes", workers=2, out=out
    )
    assert multiprocessing.active_children() == []
    runs = study.runs
    assert len(runs) == 16 and not runs.duplicated(["law", "point", "sample"]).any()
    assert runs.loc[5, "status"] == "crashed" and "killed the worker" in runs.loc[5, "message"]
    assert np.isnan(runs.loc[5, "max_error"])
    assert (runs.drop(index=5)["status"] == "ok").all()  # killed once, then made: ok
    made = {tuple(p.name.split("-")[:3]) for p in marks.iterdir()}
    assert made == {("smc", "0", str(i)) for i in range(16)} - {("smc", "0", "5")}
    assert study.summary()["failures"].tolist() == [1]
    again = sweep(
        "paper-3dof", "smc", samples=16, duration=0.05, executor="processes", workers=2, out=out
    )
    pd.testing.assert_frame_equal(again.runs, runs)  # resumed: the crashed row is a row


def test_the_fingerprint_sees_partial_arguments_bound_method_state_and_slots():
    """functools.partial, bound methods and __slots__ objects were fingerprinted by name only."""
    import functools

    from tsmc.studies import fingerprint

    base = tsmc.scenario("paper-3dof")

    def push(t, q, dq, amplitude=1.0):
        return amplitude * np.ones_like(q)

    class Push:
        def __init__(self, a):
            self.a = a

        def __call__(self, t, q, dq):
            return self.a * np.ones_like(q)

    class Slotted(Push):
        __slots__ = ("b",)

        def __init__(self, b):
            self.b = b

    def print_of(disturbance):
        return fingerprint(base.with_options(disturbance=disturbance))

    assert print_of(functools.partial(push, amplitude=1.0)) != print_of(
        functools.partial(push, amplitude=50.0)
    )
    assert print_of(functools.partial(push, amplitude=1.0)) == print_of(
        functools.partial(push, amplitude=1.0)
    )
    assert print_of(Push(1.0).__call__) != print_of(Push(50.0).__call__)
    assert print_of(Slotted(1.0)) != print_of(Slotted(2.0))


def test_a_scenario_that_cannot_be_fingerprinted_runs_but_cannot_go_to_out(tmp_path):
    """An object neither known nor picklable was fingerprinted by its class: resumes mixed."""
    lock = threading.Lock()

    def disturbance(t, q, dq):
        with lock:
            return np.zeros(3)

    sc = tsmc.scenario("paper-3dof").with_options(disturbance=disturbance)
    assert len(sweep(sc, "smc", duration=0.02, executor="serial").runs) == 1
    with pytest.raises(StudySpecError, match="scenario: cannot be fingerprinted") as info:
        sweep(sc, "smc", duration=0.02, executor="serial", out=tmp_path / "s")
    assert "does not pickle" in str(info.value) and not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("name", "values", "cells"),
    [
        ("encoder_resolution", [0.001, [0.001, 0.002, 0.001]], ["0.001", "[0.001, 0.002, 0.001]"]),
        ("mass_scale", [1.0, "x"], ["1.0", '"x"']),
    ],
)
def test_a_grid_mixing_value_types_is_one_json_text_column(tmp_path, name, values, cells):
    """A grid of a number and a list (or text) crashed the part write with a raw ArrowInvalid."""
    study = sweep(
        "paper-3dof",
        "smc",
        grid={name: values},
        duration=0.02,
        executor="serial",
        out=tmp_path / "s",
    )
    assert study.runs[name].tolist() == cells
    assert study.runs["status"].tolist()[0] == "ok"


def test_a_table_parquet_cannot_hold_is_a_study_error_naming_the_column(tmp_path):
    """A failed Parquet write was a raw pyarrow traceback."""
    from tsmc import StudyError
    from tsmc.studies.store import _atomic_parquet

    frame = pd.DataFrame({"fine": [1.0, 2.0], "mixed": [1.0, [1, 2]]})
    with pytest.raises(StudyError, match="column mixed does not make one Parquet column"):
        _atomic_parquet(frame, tmp_path / "part.parquet")
    assert list(tmp_path.iterdir()) == []


def test_the_summary_says_how_many_values_its_statistics_use_and_checks_its_arguments(serial):
    """NaN values of ok runs were dropped silently; by=[] and a text metric raised raw errors."""
    runs = serial.runs.copy()
    runs.loc[[0, 1], "max_error"] = [np.nan, np.inf]  # as a reaching_time never reached
    study = Study(runs, serial.spec)
    summary = study.summary("max_error")
    assert summary["n"].tolist() == [0, 2, 2, 2] and summary["failures"].tolist() == [0] * 4
    assert np.isnan(summary["median"][0])
    assert study.summary()["tracking"].tolist() == [
        int((g["verdict"] == "tracking").sum()) for _, g in runs.groupby(["law", "eta"], sort=False)
    ]
    with pytest.raises(StudySpecError) as info:
        study.summary(by=[])
    assert info.value.field == "by"
    with pytest.raises(StudySpecError, match="'status' is not a numeric column") as info:
        study.summary("status")
    assert info.value.field == "metric"


def test_a_second_sweep_on_a_directory_being_written_is_refused(tmp_path):
    """Two sweeps on one out= wrote each other's part files."""
    import fcntl

    out = tmp_path / "study"
    kw = {"duration": 0.02, "executor": "serial", "out": out}
    sweep("paper-3dof", "smc", **kw)
    with open(out / ".lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a sweep under way holds it
        with pytest.raises(StudyDirectoryError, match="another sweep is writing to it"):
            sweep("paper-3dof", "smc", **kw)
    assert len(sweep("paper-3dof", "smc", **kw).runs) == 1  # released: fine again


def test_a_directory_whose_rows_are_not_the_studys_runs_is_not_consolidated(tmp_path):
    """A consolidated table with other runs than the study's was finished silently."""
    from tsmc import StudyError

    out = tmp_path / "study"
    kw = {"samples": 2, "duration": 0.02, "executor": "serial", "out": out}
    sweep("paper-3dof", "smc", **kw)
    stray = pd.read_parquet(out / "runs.parquet").iloc[:1].assign(sample=7)
    stray.to_parquet(out / "parts" / "part-000000.parquet", index=False)
    with pytest.raises(StudyError, match="3 distinct runs after the study, 2 expected"):
        sweep("paper-3dof", "smc", **kw)
    assert (out / "parts" / "part-000000.parquet").is_file()  # nothing removed


def test_kept_time_series_of_laws_whose_names_sanitise_alike_do_not_collide():
    """Law names were sanitised into file names that two names could share."""
    from tsmc.studies.store import _file_key

    assert _file_key(("smc", 0, 1)) == "smc-p0-s1"
    assert _file_key(("my/law", 0, 1)) != _file_key(("my_law", 0, 1))
    assert _file_key(("my/law", 0, 1)) != _file_key(("my law", 0, 1))


def test_a_toml_spec_with_bare_dotted_keys_means_the_dotted_names(tmp_path):
    """payload.mass = [...] unquoted under [grid] was a nested table: an unknown name."""
    path = tmp_path / "study.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = "smc"\nduration = 0.02\n'
        '[grid]\npayload.mass = [0.0, 0.5]\n[perturb]\n"payload.position" = '
        '["choice", [[0.0, 0.0, 0.1]]]\n'
    )
    spec = load_spec(path)
    assert spec["grid"] == {"payload.mass": [0.0, 0.5]}
    assert list(spec["perturb"]) == ["payload.position"]
    assert sweep(**spec, executor="serial").runs["payload.mass"].tolist() == [0.0, 0.5]


def test_a_toml_choice_of_estimators_turns_none_into_no_estimator(tmp_path):
    """'none' inside a TOML choice stayed the text 'none': every such run an error."""
    path = tmp_path / "study.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = "theorem2"\nduration = 0.02\nsamples = 6\n'
        '[grid]\ndiscretization = ["implicit"]\n'
        '[perturb]\nestimator = ["choice", ["none", "tde"]]\n'
    )
    spec = load_spec(path)
    assert spec["perturb"]["estimator"] == ("choice", [None, "tde"])
    runs = sweep(**spec, executor="serial").runs
    assert set(runs["status"]) == {"ok"} and runs["estimator"].isna().any()


@needs_dask
def test_an_unreachable_scheduler_is_a_spec_error_and_writes_nothing(tmp_path):
    """A closed scheduler port was a raw OSError traceback, after out= had been written."""
    import dask
    import distributed  # noqa: F401  (its defaults first: set() alone would drop them on exit)

    port = _free_port()  # (closed again: nothing listens there)
    address = f"tcp://127.0.0.1:{port}"
    timeout = dask.config.set({"distributed.comm.timeouts.connect": "1s"})
    with (
        timeout,
        pytest.raises(StudySpecError, match=f"cannot reach a dask scheduler at {address}") as info,
    ):
        sweep("paper-3dof", "smc", duration=0.01, executor=address, out=tmp_path / "s")
    assert info.value.field == "executor" and not (tmp_path / "s").exists()


def _children() -> list:
    """This process's children but multiprocessing's resource tracker (it lives as long as we)."""
    import psutil

    left = []
    for process in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            if "resource_tracker" not in " ".join(process.cmdline()):
                left.append(process)
    return left


@needs_dask
def test_a_dask_worker_dying_once_does_not_end_the_study(tmp_path):
    """The scenario was scattered: one worker's death cancelled the whole study."""
    flag = tmp_path / "crashed-once"

    def crash_once(t, q, dq):
        if not flag.exists():
            flag.touch()
            os._exit(7)
        return 0.0 * q

    sc = tsmc.scenario("paper-3dof").with_options(disturbance=crash_once)
    study = sweep(sc, "smc", samples=4, duration=0.02, executor="dask", workers=1)
    assert flag.exists() and study.runs["status"].tolist() == ["ok"] * 4
    deadline = time.monotonic() + 30
    while _children() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _children() == []


@needs_dask
def test_a_run_that_kills_every_dask_worker_is_a_crashed_row(tmp_path):
    """A task that killed its workers again and again failed the study on every resume."""
    import dask
    import distributed  # noqa: F401  (its defaults first: set() alone would drop them on exit)

    def crash(t, q, dq):
        os._exit(7)

    sc = tsmc.scenario("paper-3dof").with_options(disturbance=crash)
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        study = sweep(
            sc, "smc", samples=2, duration=0.02, executor="dask", workers=1, out=tmp_path / "s"
        )
    assert study.runs["status"].tolist() == ["crashed"] * 2
    assert "killed every dask worker" in study.runs["message"][0]
    deadline = time.monotonic() + 30
    while _children() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _children() == []


def test_a_grid_over_the_plant_runs_the_same_draws_on_both_engines():
    pytest.importorskip("mujoco")
    study = sweep(
        "paper-3dof",
        "computed_torque",
        grid={"plant": ["pinocchio", "mujoco"]},
        perturb={"mass_scale": ("uniform", 0.9, 1.1)},
        samples=2,
        duration=1.0,
        executor="serial",
    )
    runs = study.runs.set_index(["plant", "sample"])
    assert set(study.runs["status"]) == {"ok"}
    pin_, mj = runs.loc["pinocchio"], runs.loc["mujoco"]
    assert (pin_["mass_scale"] == mj["mass_scale"]).all()  # the same draws on both engines
    assert (pin_["max_error"] != mj["max_error"]).all()  # two engines, not one run twice
    # ... that agree as docs/engines.md says (computed torque within 2 % per joint).
    assert np.allclose(mj["max_error"], pin_["max_error"], rtol=0.02)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "studies"
EXAMPLE_SPECS = sorted(p for p in EXAMPLES.glob("*.toml") if not p.name.startswith("tune_"))
"""The study specs (``tune_*.toml`` are tunings': tests/test_tune.py runs them)."""


@pytest.mark.parametrize("path", EXAMPLE_SPECS, ids=lambda p: p.name)
def test_every_example_spec_loads_and_runs_its_first_runs(path, tmp_path):
    spec = load_spec(path)
    spec.update(samples=1, duration=0.02)
    laws = spec["laws"] if isinstance(spec["laws"], list) else [spec["laws"]]
    spec["laws"] = laws[:1]
    spec["grid"] = {k: v[:1] for k, v in spec.get("grid", {}).items()}
    study = sweep(**spec, executor="serial")
    assert study.runs["status"].tolist() == ["ok"], study.runs["message"].tolist()


def test_the_example_specs_are_found():
    assert {p.name for p in EXAMPLE_SPECS} >= {"quick.toml", "robustness.toml", "gains.toml"}


def _slow_square(x):
    import time

    time.sleep(0.05)
    return x * x


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_during_the_pools_wait_is_raised_once_the_wait_has_let_go(monkeypatch, signum):
    """Regression (issue 22): a SIGTERM to ``tsmc sweep`` hung it, once in a few dozen.

    The signal's exception was raised inside ``concurrent.futures.wait`` while it held its
    futures' locks (``_AcquireFutures.__enter__``, a loop of acquires); the pool's manager
    thread then waited on a lock nobody would release, and so did the shutdown. Here the
    signal comes inside the wait; its exception must come out only after the wait returned,
    and the pool stops as on any interrupt.
    """
    from tsmc.cli.stopping import Stop, Terminated
    from tsmc.studies import pool

    real_wait, returned = pool.wait, []

    def wait_with_a_signal(*args, **kwargs):
        signal.raise_signal(signum)  # (its handler runs here, inside the wait)
        done = real_wait(*args, **kwargs)
        returned.append(True)
        return done

    monkeypatch.setattr(pool, "wait", wait_with_a_signal)
    expected = KeyboardInterrupt if signum == signal.SIGINT else Terminated
    with Stop().installed(), pytest.raises(expected):
        for _ in pool.in_parallel(_slow_square, list(range(8)), workers=2):
            pass
    assert returned == [True]  # the wait returned before the exception was raised
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert not pool._DEFERRAL.depth and pool._DEFERRAL.pending is None
    assert multiprocessing.active_children() == []


def test_an_option_value_in_another_case_is_the_controllers_in_the_grid_and_the_draws():
    """Issue 22: ``estimator = ["TDE"]`` was refused, though TSMCController takes it."""
    study = sweep(
        "paper-3dof",
        "smc",
        grid={"estimator": ["TDE", None]},
        perturb={"discretization": ("choice", ["Implicit"])},
        samples=1,
        duration=0.01,
        executor="serial",
    )
    assert study.runs["estimator"].iloc[0] == "tde" and pd.isna(study.runs["estimator"].iloc[1])
    assert set(study.runs["discretization"]) == {"implicit"}
    assert set(study.runs["status"]) == {"ok"}
    with pytest.raises(StudySpecError, match=r"^grid.estimator: unknown estimator 'kalman'"):
        sweep("paper-3dof", "smc", grid={"estimator": ["kalman"]}, samples=1, duration=0.01)


def _die(_):
    os._exit(3)


def test_a_signal_that_comes_as_the_workers_die_is_not_lost(monkeypatch):
    """Review of issue 22: a SIGTERM to the process group kills the workers too.

    The wait then saw a broken pool, the interrupt recorded meanwhile was dropped with it, and
    ``tsmc sweep`` made new workers and finished the study (exit 0). The interrupt must come
    out, caused by the broken pool.
    """
    from concurrent.futures.process import BrokenProcessPool

    from tsmc.studies import pool

    real_wait, sent = pool.wait, []

    def wait_then_a_signal(fs, *args, **kwargs):
        done, pending = real_wait(fs, *args, **kwargs)
        if done and not sent:  # the workers are dead; the signal comes with it
            sent.append(True)
            signal.raise_signal(signal.SIGINT)
        return done, pending

    monkeypatch.setattr(pool, "wait", wait_then_a_signal)
    with pytest.raises(KeyboardInterrupt) as info:
        for _ in pool.in_parallel(_die, [0, 1], workers=2):
            pass
    assert sent and isinstance(info.value.__cause__, BrokenProcessPool)
    assert not pool._DEFERRAL.depth and pool._DEFERRAL.pending is None
    assert multiprocessing.active_children() == []


def test_a_pool_waiting_in_another_thread_defers_none_of_the_main_threads_interrupts():
    """Review of issue 22: the deferral was one global; a Ctrl-C went to another thread's pool."""
    from tsmc.studies import pool

    seen = []

    def other():
        with pool._Deferred():
            seen.append(pool._DEFERRAL.depth)

    thread = threading.Thread(target=other)
    thread.start()
    thread.join()
    assert seen == [0]
