"""``tsmc sweep SPEC.toml``: a study from the command line, its files, its resume, its errors."""

from __future__ import annotations

import contextlib
import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from commands import cli
from processes import (
    alive,
    children,
    default_sigint,
    default_signals,
    descendants,
    ended,
    started,
    wait_until,
)

try:
    import pandas as pd
except ImportError:  # without the sweep extra: the tests that run a study skip
    pd = None

needs_sweep = pytest.mark.skipif(
    pd is None or importlib.util.find_spec("pyarrow") is None,
    reason="a study needs the sweep extra (pandas, pyarrow)",
)
needs_dask = pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="needs dask.distributed (the sweep extra)",
)

SPEC = textwrap.dedent(
    """
    scenario = "paper-3dof"
    laws = ["theorem2", "smc"]
    samples = 3
    seed = 1
    duration = 0.1

    [grid]
    control_rate = [500.0, 1000.0]

    [perturb]
    mass_scale = ["uniform", 0.8, 1.2]
    """
)


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SPEC)
    return path


@needs_sweep
def test_sweep_writes_the_runs_the_summary_the_spec_and_figures_and_prints_a_table(
    spec, tmp_path, capsys
):
    out = tmp_path / "study"
    code, stdout, _ = cli(["sweep", str(spec), "--out", str(out), "--workers", "2"], capsys)
    assert code == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 2 * 2 * 3  # laws x rates x samples
    assert set(runs["status"]) == {"ok"}
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 4 and {"median", "p5", "p95", "failure_rate"} <= set(summary)
    assert (out / "spec.json").is_file()
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "study_boxplot_control_rate.png",
        "study_scatter.png",
    ]
    table = [line.split() for line in stdout.splitlines() if line.startswith(("theorem2", "smc"))]
    assert [row[:3] for row in table] == [
        ["theorem2", "500", "3"],
        ["theorem2", "1000", "3"],
        ["smc", "500", "3"],
        ["smc", "1000", "3"],
    ]
    # The table's medians are the runs' own.
    medians = runs.groupby(["law", "control_rate"], sort=False)["max_error"].median()
    assert table[0][5] == f"{medians['theorem2', 500.0]:.3g}"
    assert "finished 12 runs (0 not ok)" in stdout


@needs_sweep
def test_sweep_run_again_resumes_and_makes_no_run_twice(spec, tmp_path, capsys):
    out = tmp_path / "study"
    assert cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)[0] == 0
    first = pd.read_parquet(out / "runs.parquet")
    code, stdout, _ = cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)
    assert code == 0 and "12 runs, all 12 from an earlier call" in stdout
    again = pd.read_parquet(out / "runs.parquet")
    pd.testing.assert_frame_equal(first, again)  # wall times too: nothing was made again


@needs_sweep
def test_sweep_of_a_changed_spec_in_the_same_directory_is_a_one_line_error(spec, tmp_path, capsys):
    out = tmp_path / "study"
    assert cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)[0] == 0
    spec.write_text(SPEC.replace("samples = 3", "samples = 4"))
    code, _, err = cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)
    assert code == 1
    assert err.count("\n") == 1 and err.startswith("tsmc: error:") and "samples" in err


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('scenario = "paper-3dof"\nlaws = "smc"\nsamples = 0\n', "samples"),
        ('scenario = "paper-3dof"\nlaws = "nope"\n', "laws"),
        ('scenario = "paper-3dof"\nlaws = "smc"\n[grid]\neta = []\n', "grid.eta"),
    ],
)
def test_sweep_of_a_bad_spec_is_a_one_line_error_naming_the_field(tmp_path, capsys, text, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code, _, err = cli(["sweep", str(path), "--out", str(tmp_path / "s")], capsys)
    assert code == 1
    assert err.count("\n") == 1 and err.startswith("tsmc: error:") and fragment in err
    assert not (tmp_path / "s").exists()  # nothing ran, nothing was written


def test_sweep_of_a_missing_spec_file_is_a_one_line_error(tmp_path, capsys):
    code, _, err = cli(["sweep", str(tmp_path / "none.toml")], capsys)
    assert code == 1 and err.count("\n") == 1 and "none.toml" in err


def test_sweep_takes_workers_or_a_scheduler_not_both(spec, capsys):
    code, _, err = cli(["sweep", str(spec), "--workers", "2", "--scheduler", "tcp://x:1"], capsys)
    assert code == 2 and "not allowed with argument" in err


@pytest.mark.slow
@needs_sweep
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc (Linux)")
def test_sigint_to_a_sweep_exits_130_keeps_what_finished_and_the_rerun_completes_it(
    tmp_path, capsys
):
    spec = tmp_path / "long.toml"
    spec.write_text(
        'scenario = "paper-3dof"\nlaws = ["theorem2", "smc"]\nsamples = 400\nduration = 1.0\n'
    )
    out = tmp_path / "study"
    proc = subprocess.Popen(
        [sys.executable, "-m", "tsmc", "sweep", str(spec), "--out", str(out), "--workers", "2"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=default_sigint,
    )
    pids: set[int] = set()

    def wrote_a_part() -> bool:
        pids.update(children(proc.pid))
        return any((out / "parts").glob("part-*.parquet"))

    try:
        # On a state, not a clock: the study has written a part file (or tsmc ended first).
        wait_until(wrote_a_part, lambda: proc.poll() is None, "the study never wrote a part file")
        pids |= children(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        left = sorted(pid for pid in pids if alive(pid))
    finally:
        if proc.poll() is None or any(alive(pid) for pid in pids):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, err
    assert "tsmc: interrupted" in err.splitlines()
    assert left == [], "worker processes outlived tsmc"
    kept = pd.concat([pd.read_parquet(p) for p in sorted((out / "parts").glob("part-*"))])
    assert 0 < len(kept) < 800
    code, stdout, _ = cli(["sweep", str(spec), "--out", str(out), "-q", "--no-figures"], capsys)
    assert code == 0 and f"({len(kept)} from an earlier call" in stdout
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 800 and not runs.duplicated(["law", "point", "sample"]).any()
    again = runs.set_index(["law", "sample"]).loc[
        list(zip(kept["law"], kept["sample"], strict=True))
    ]
    assert again["wall_time"].tolist() == kept["wall_time"].tolist()  # not made again


@needs_sweep
def test_sweep_of_a_study_whose_every_run_fails_writes_its_files(tmp_path, capsys):
    """No run succeeding was "tsmc: error: metric: no column 'max_error'", on every rerun.

    (Each run raises as it runs: a duration shorter than one control period. The study is
    written, and the exit status says that its runs raised.)
    """
    path = tmp_path / "allbad.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = ["smc"]\nsamples = 2\n[grid]\nduration = [1e-6]\n'
    )
    out = tmp_path / "o"
    for _ in range(2):
        code, stdout, err = cli(["sweep", str(path), "--out", str(out), "--no-figures"], capsys)
        assert code == 1, err
        assert "tsmc: error: 2 of 2 runs raised or crashed" in err
    assert "2 runs, all 2 from an earlier call" in stdout
    assert (out / "runs.parquet").is_file()
    assert pd.read_csv(out / "summary.csv")[["runs", "failures", "n"]].values.tolist() == [
        [2, 2, 0]
    ]
    assert [line.split()[:4] for line in stdout.splitlines() if line.startswith("smc")] == [
        ["smc", "2", "2", "0"]
    ]


@needs_sweep
def test_sweep_table_shows_a_none_estimator_and_counts_its_tracking_runs(tmp_path, capsys):
    """nunique() dropped None (the estimator column vanished) and None's tracking count was 0."""
    from tsmc import Study
    from tsmc.cli import _study_table

    path = tmp_path / "est.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = ["theorem2"]\nduration = 0.05\nsamples = 3\n'
        '[grid]\ndiscretization = ["implicit"]\nestimator = ["none", "tde"]\n'
    )
    out = tmp_path / "o"
    code, stdout, err = cli(["sweep", str(path), "--out", str(out), "--no-figures"], capsys)
    assert code == 0, err
    header = next(line.split() for line in stdout.splitlines() if line.startswith("law"))
    assert header[:5] == ["law", "estimator", "runs", "not", "ok"]
    assert [line.split()[1] for line in stdout.splitlines() if line.startswith("theorem2")] == [
        "none",
        "tde",
    ]
    study = Study.load(out)  # (0.05 s runs do not track: say some did)
    runs = study.runs.assign(verdict=["tracking", "tracking", "x", "tracking", "x", "x"])
    table = _study_table(Study(runs, study.spec)).splitlines()[2:]
    assert [row.split()[:5] for row in table] == [
        ["theorem2", "none", "3", "0", "2"],
        ["theorem2", "tde", "3", "0", "1"],
    ]


@needs_sweep
@needs_dask
@pytest.mark.parametrize("address", ["tcp://127.0.0.1:{port}", "foo://bar"])
def test_sweep_with_a_wrong_scheduler_is_a_one_line_error_and_writes_nothing(
    spec, tmp_path, capsys, address
):
    """A closed port was a raw OSError traceback, foo://bar a raw ValueError; out= written."""
    import dask
    import distributed  # noqa: F401  (its defaults first: set() alone would drop them on exit)

    from test_study import _free_port

    address = address.format(port=_free_port())
    out = tmp_path / "o"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code, _, err = cli(["sweep", str(spec), "--out", str(out), "--scheduler", address], capsys)
    assert code == 1
    assert err.count("\n") == 1 and err.startswith("tsmc: error: executor:") and address in err
    assert not out.exists()


def test_sweep_workers_size_the_local_dask_cluster_but_not_a_scheduler(spec, capsys, monkeypatch):
    """--workers was exclusive with --executor: a local dask cluster could not be sized."""
    import tsmc.studies

    calls = []

    def fake_sweep(**kwargs):
        calls.append(kwargs)
        raise KeyboardInterrupt  # (no need to run it)

    monkeypatch.setattr(tsmc.studies, "sweep", fake_sweep)
    code, _, _ = cli(["sweep", str(spec), "--executor", "dask", "--workers", "3", "-q"], capsys)
    assert code == 130 and calls[0]["executor"] == "dask" and calls[0]["workers"] == 3
    code, _, err = cli(["sweep", str(spec), "--scheduler", "tcp://x:1", "--workers", "2"], capsys)
    assert code == 2 and "argument --workers: not allowed with argument --scheduler" in err


@needs_sweep
def test_sweep_progress_bar_counts_every_run_not_ok_after_a_resume(tmp_path, capsys, monkeypatch):
    """Issue 23: the failure count given to the progress bar after a resume, and its kinds.

    The bar's last count must be the study's runs not ok: those found in out= (a resume) and
    every status that is not ``ok`` (``diverged``, ``error``) among those made.
    """
    from tsmc.cli import sweep as command

    path = tmp_path / "bad.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = ["smc"]\nsamples = 2\n[grid]\n'
        "duration = [0.05, 1e-6]\nK = [30.0, 1e6]\n"  # ok, diverged: 2 runs each; error: 4
    )
    out = tmp_path / "o"
    argv = ["sweep", str(path), "--out", str(out), "--executor", "serial", "--no-figures"]
    report = command._Progress.__call__
    seen, stop = [], [3]

    def recorded(self, done, total, failures):
        report(self, done, total, failures)
        seen.append((done, total, failures, self.bar.postfix))
        if stop and done >= stop[0]:
            raise KeyboardInterrupt

    monkeypatch.setattr(command._Progress, "__call__", recorded)
    assert cli(argv, capsys)[0] == 130
    stop.clear()
    seen.clear()
    code, _, err = cli(argv, capsys)
    assert code == 1, err  # (runs raised)
    runs = pd.read_parquet(out / "runs.parquet")
    failed = int((runs["status"] != "ok").sum())
    assert seen[0] == (3, 8, 1, "failed=1")  # resumed: one diverged run in out= already
    assert seen[-1] == (8, 8, failed, f"failed={failed}") and failed == 6


@needs_sweep
def test_sweep_of_a_gain_a_law_refuses_is_a_one_line_error_before_any_run(tmp_path, capsys):
    """Issue 22: ``eta = [-0.01, 0.005]`` exited 0, its runs "not ok" and the table NaN.

    The reason was only in runs.parquet's message column. The law's own checks now refuse
    the grid point before any run: one line naming the law, the point and the gain.
    """
    path = tmp_path / "eta.toml"
    path.write_text(
        'scenario = "paper-3dof"\nlaws = ["theorem2", "smc"]\nduration = 0.05\n'
        "[grid]\neta = [-0.01, 0.005]\n"
    )
    code, stdout, err = cli(["sweep", str(path), "--out", str(tmp_path / "s")], capsys)
    assert code == 1 and stdout == ""
    assert err.count("\n") == 1 and err.startswith(
        "tsmc: error: grid.eta: law 'theorem2' at grid point 0 (eta = -0.01): gain 'eta': "
        "must be > 0, got -0.01"
    )
    assert not (tmp_path / "s").exists()  # nothing ran, nothing was written


@needs_sweep
@pytest.mark.parametrize(
    ("grid", "status", "listed", "finished"),
    [
        (  # a law diverging at some gains: a result of the study, not a failure of tsmc
            "duration = [0.05]\nK = [30.0, 1e6]\n",
            0,
            ["runs not ok: 1 of 2", "  diverged, 1 run(s) of smc: diverged at t = "],
            "finished 2 runs (1 not ok: 1 diverged)",
        ),
        (  # runs that raise: the study is written, and the status says they raised
            "duration = [0.05, 1e-6]\nK = [30.0, 1e6]\n",
            1,
            [
                "runs not ok: 3 of 4",
                "  error, 2 run(s) of smc: InvalidInputError: duration: 1e-06 s is shorter",
                "      e.g. smc point 2 (duration = 1e-06, K = 30) sample 0; smc point 3 "
                "(duration = 1e-06, K = 1e+06) sample 0",
                "  diverged, 1 run(s) of smc: diverged at t = ",
            ],
            "finished 4 runs (3 not ok: 1 diverged, 2 error)",
        ),
    ],
    ids=["diverged", "raised"],
)
def test_sweep_lists_the_runs_not_ok_by_message_and_exits_1_if_runs_raised(
    tmp_path, capsys, grid, status, listed, finished
):
    """Issue 22: runs that raised were "not ok" in the table, exit status 0, no reason shown."""
    path = tmp_path / "mixed.toml"
    path.write_text(f'scenario = "paper-3dof"\nlaws = ["smc"]\n[grid]\n{grid}')
    argv = ["sweep", str(path), "--out", str(tmp_path / "o"), "--no-figures", "--executor"]
    code, stdout, err = cli([*argv, "serial"], capsys)
    assert code == status, err
    lines = stdout.splitlines()
    start = lines.index(listed[0])
    for i, text in enumerate(listed):
        assert lines[start + i].startswith(text), lines
    assert finished in stdout
    errors = [line for line in err.splitlines() if line.startswith("tsmc: error:")]
    if status:
        assert errors == [
            "tsmc: error: 2 of 4 runs raised or crashed (kept in runs.parquet, status and "
            "message); the most frequent, 2 runs: InvalidInputError: duration: 1e-06 s is "
            "shorter than one control period (0.001 s)"
        ]
    else:
        assert errors == []


@pytest.mark.slow
@needs_sweep
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc (Linux)")
@pytest.mark.parametrize(
    ("executor", "signum"),
    [
        ("processes", signal.SIGTERM),
        ("processes", signal.SIGHUP),
        pytest.param("dask", signal.SIGTERM, marks=needs_dask),
        ("serial", signal.SIGTERM),
    ],
    ids=["processes-SIGTERM", "processes-SIGHUP", "dask-SIGTERM", "serial-SIGTERM"],
)
def test_sigterm_or_sighup_to_a_sweep_stops_its_workers_and_keeps_what_finished(
    tmp_path, capsys, monkeypatch, executor, signum
):
    """Issue 22: ``kill -TERM`` left a sweep's two forked workers running for minutes.

    The parent died at once (status -15) and its workers went on with their runs. A SIGTERM
    or SIGHUP now stops the study as SIGINT does: every process it started ends (the fork
    pool's workers, the local dask cluster's), the runs finished are kept (the same command
    resumes them), and the status is 128 + the signal's number.
    """
    from tsmc.cli import sweep as command

    spec = tmp_path / "long.toml"
    spec.write_text(
        'scenario = "paper-3dof"\nlaws = ["theorem2", "smc"]\nsamples = 400\nduration = 1.0\n'
    )
    out = tmp_path / "study"
    argv = ["sweep", str(spec), "--out", str(out), "--executor", executor, "--no-figures"]
    workers = ["--workers", "2"] if executor != "serial" else []
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:  # (a file, not a pipe: workers left alive would hold a pipe)
        proc = subprocess.Popen(
            [sys.executable, "-m", "tsmc", *argv, *workers],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
            preexec_fn=default_signals,
        )
    pids: dict[int, int | None] = {}  # every process below tsmc: pid -> start time

    def wrote_a_part() -> bool:
        pids.update({p: started(p) for p in descendants(proc.pid) if p not in pids})
        return any((out / "parts").glob("part-*.parquet"))

    try:
        # On a state, not a clock: the study has written a part file (or tsmc ended first).
        wait_until(wrote_a_part, lambda: proc.poll() is None, "the study never wrote a part file")
        wrote_a_part()
        proc.send_signal(signum)
        proc.wait(timeout=600)  # (a hang guard: tsmc ends within seconds)
        left_at_exit = sorted(pid for pid, start in pids.items() if alive(pid, start))
        left = sorted(pid for pid, start in pids.items() if not ended(pid, start, guard=60))
    finally:
        if proc.poll() is None or any(alive(pid, start) for pid, start in pids.items()):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    err = log.read_text()
    assert proc.returncode == 128 + signum, err
    assert f"tsmc: stopped by {signal.Signals(signum).name}" in err.splitlines()
    assert "Traceback" not in err
    if executor == "processes":
        assert len(pids) == 2 and left_at_exit == [], "worker processes outlived tsmc"
    elif executor == "dask":
        assert len(pids) >= 2  # its nannies and their workers
    assert left == [], "processes of the study outlived tsmc"
    kept = pd.concat([pd.read_parquet(p) for p in sorted((out / "parts").glob("part-*"))])
    assert 0 < len(kept) < 800 and not kept.duplicated(["law", "point", "sample"]).any()
    # Resumable: the same command finds them (and is stopped at once, here).
    resumed = []

    def first_report(self, done, total, failures):
        resumed.append(done)
        raise KeyboardInterrupt

    monkeypatch.setattr(command._Progress, "__call__", first_report)
    assert cli([*argv[:-3], "--executor", "serial", "-q"], capsys)[0] == 130
    assert resumed == [len(kept)]
