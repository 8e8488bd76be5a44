"""``tsmc sweep SPEC.toml``: a study from the command line, its files, its resume, its errors."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from processes import alive, children, default_sigint
from tsmc.cli import main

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


def cli(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SPEC)
    return path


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


def test_sweep_run_again_resumes_and_makes_no_run_twice(spec, tmp_path, capsys):
    out = tmp_path / "study"
    assert cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)[0] == 0
    first = pd.read_parquet(out / "runs.parquet")
    code, stdout, _ = cli(["sweep", str(spec), "--out", str(out), "-q"], capsys)
    assert code == 0 and "12 runs, all 12 from an earlier call" in stdout
    again = pd.read_parquet(out / "runs.parquet")
    pd.testing.assert_frame_equal(first, again)  # wall times too: nothing was made again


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
    try:
        deadline = time.monotonic() + 180  # a hang guard, not a speed limit
        while not any((out / "parts").glob("part-*.parquet")):
            pids |= children(proc.pid)
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the study never wrote a part file"
            time.sleep(0.05)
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
