"""The ``tsmc`` command: outputs of a run, argument errors, never overwriting, all-or-nothing."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tsmc
import tsmc.cli
import tsmc.cli.outputs
import tsmc.cli.simulating
from commands import cli
from processes import alive, children, default_sigint, running, started, takes_sigint, wait_until
from tsmc import LAWS, SCENARIOS, SimulationResult
from tsmc.cli import DEFAULT_SCENARIO, get_argument_parser, main

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURE_KINDS = ("tracking", "sliding", "control")  # and "adaptation" for laws that adapt
STABLE_KEYS = {"scenario", "control_rate_hz", "window_start_s", "laws"}
LAW_KEYS = {
    "rms_error",
    "max_error",
    "tv_per_s",
    "hf_fraction",
    "max_abs_u",
    "final_Dhat",
    "settle_time",
}
QUICK = ["--law", "smc", "--duration", "0.01", "--no-figures", "--no-snapshot"]


def assert_one_line_error(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(("tsmc run: error:", "tsmc snapshot: error:", "tsmc: error:")), err
    return lines[0]


def listing(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` (relative path -> content), directories as b"/"."""
    return {
        str(p.relative_to(directory)): (b"/" if p.is_dir() else p.read_bytes())
        for p in sorted(directory.rglob("*"))
    }


def clean(values):
    """Metric values as metrics.json holds them: floats, NaN as None."""
    if values is None:
        return None
    array = np.asarray(values, dtype=float)
    out = [None if not math.isfinite(v) else float(v) for v in array.ravel()]
    return out[0] if array.ndim == 0 else out


# --- tsmc run: what a run writes --------------------------------------------------------------

RUN_LAWS = ("barrier", "smc")  # an adaptive law (D̂) and one without adaptation


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """``tsmc run paper-3dof --law barrier smc --duration 2.5 --out DIR`` (past the window)."""
    out = tmp_path_factory.mktemp("run") / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(
            ["run", "paper-3dof", "--law", *RUN_LAWS, "--duration", "2.5", "--out", str(out)]
        )
    return code, out, stdout.getvalue(), stderr.getvalue()


def test_run_exits_zero_and_creates_the_requested_directory(paper_run):
    code, out, stdout, _ = paper_run
    assert code == 0
    assert out.is_dir()
    assert f"wrote {out}/" in stdout
    assert sorted(p.name for p in out.iterdir()) == [
        "figures",
        "metrics.json",
        "results",
        "snapshot.html",
    ]
    assert not any(".partial" in p.name for p in out.parent.iterdir())


def test_metrics_json_has_the_stable_keys_and_every_measure_per_law(paper_run):
    _, out, _, _ = paper_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) >= STABLE_KEYS
    assert metrics["scenario"] == "paper-3dof"
    assert metrics["control_rate_hz"] == 1000.0
    assert metrics["window_start_s"] == 2.0
    assert list(metrics["laws"]) == list(RUN_LAWS)
    for law, entry in metrics["laws"].items():
        assert set(entry) >= LAW_KEYS, law
        for key in ("rms_error", "max_error", "tv_per_s", "hf_fraction", "max_abs_u"):
            assert isinstance(entry[key], list) and len(entry[key]) == 3, (law, key)
            assert all(isinstance(v, float) for v in entry[key]), (law, key)  # past the window
        assert entry["settle_time"] is None or isinstance(entry["settle_time"], float)
    assert len(metrics["laws"]["barrier"]["final_Dhat"]) == 3
    assert metrics["laws"]["smc"]["final_Dhat"] is None  # no adaptation


def test_metrics_json_values_are_those_recomputed_from_the_saved_results(paper_run):
    _, out, _, _ = paper_run
    metrics = json.loads((out / "metrics.json").read_text())
    for law in RUN_LAWS:
        result = SimulationResult.from_npz(out / "results" / f"{law}.npz")
        assert result.law == law and result.scenario == "paper-3dof"
        assert result.t[-1] == pytest.approx(2.499)
        entry = metrics["laws"][law]
        assert entry["rms_error"] == clean(result.rms_error())
        assert entry["max_error"] == clean(result.max_error())
        assert entry["tv_per_s"] == clean(result.tv_per_s())
        assert entry["hf_fraction"] == clean(result.hf_fraction())
        assert entry["max_abs_u"] == clean(result.max_abs_u())
        assert entry["final_Dhat"] == clean(result.final_dhat())
        assert entry["settle_time"] == clean(result.settle_time())


def test_results_holds_one_npz_per_law(paper_run):
    _, out, _, _ = paper_run
    assert sorted(p.name for p in (out / "results").iterdir()) == sorted(
        f"{law}.npz" for law in RUN_LAWS
    )


def test_figures_are_three_pngs_per_law_adaptation_where_it_adapts_and_two_comparisons(
    paper_run,
):
    """No placeholder: a law without adaptation (smc) has no adaptation figure."""
    _, out, _, _ = paper_run
    expected = {f"{law}_{kind}.png" for law in RUN_LAWS for kind in FIGURE_KINDS}
    expected |= {"barrier_adaptation.png", "comparison.png", "comparison_errors.png"}
    figures = out / "figures"
    assert {p.name for p in figures.iterdir()} == expected
    for name in expected:
        assert (figures / name).read_bytes()[:8] == PNG_SIGNATURE, name


def test_snapshot_html_is_written_with_the_replay(paper_run):
    _, out, _, _ = paper_run
    html = (out / "snapshot.html").read_text()
    assert html.startswith("<!DOCTYPE html>")
    assert "tsmcCommand(" in html
    assert "law <b>barrier</b>" in html  # the featured law
    assert "snapshot.html: the replay of barrier)" in paper_run[2]


def test_replay_picks_the_law_the_snapshot_replays_and_the_command_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", "--law", "smc", "theorem2", "--replay", "theorem2", "--duration", "0.05"]
    code, stdout, err = cli([*argv, "--no-figures", "--out", str(out)], capsys)
    assert code == 0, err
    html = (out / "snapshot.html").read_text()
    assert "law <b>theorem2</b>" in html and "law <b>smc</b>" not in html
    assert "snapshot.html: the replay of theorem2)" in stdout


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--replay", "fuzzy"], "argument --replay: unknown law 'fuzzy'; choose from"),
        (["--replay", "barrier"], "'barrier' is not among the laws run (smc); add it to --law"),
        (["--replay", "smc", "--no-snapshot"], "argument --replay: not with --no-snapshot"),
    ],
    ids=["unknown law", "law not run", "no snapshot"],
)
def test_a_bad_replay_is_a_one_line_error_before_anything_runs(
    tmp_path, monkeypatch, capsys, extra, message
):
    def simulate_all(*args, **kwargs):
        raise AssertionError("nothing may run")

    monkeypatch.setattr(tsmc.cli.simulating, "simulate_all", simulate_all)
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(["run", "--law", "smc", *extra], capsys)
    assert code == 2
    assert message in assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []


def test_printed_table_has_one_row_per_law_in_order(paper_run):
    _, out, stdout, _ = paper_run
    lines = stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("law "))
    assert set(lines[header + 1]) == {"-"}
    rows = [line.split()[0] for line in lines[header + 2 :] if line and line.split()[0] in LAWS]
    assert rows == list(RUN_LAWS)
    start, end = lines[header].index("verdict"), lines[header].index("max|e|") - 4
    for i, law in enumerate(RUN_LAWS):  # the verdict column is each saved result's verdict
        result = SimulationResult.from_npz(out / "results" / f"{law}.npz")
        label = lines[header + 2 + i][start:end].strip()
        assert label == result.verdict_label() and label.startswith(result.verdict)


def test_metrics_json_records_verdicts_gains_options_and_units(paper_run):
    _, out, _, _ = paper_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["units"]["max_error"] == "rad" and metrics["units"]["max_abs_u"] == "N m"
    assert metrics["units"]["final_Dhat"] == "rad/s^2" and metrics["tracking_tol"] == 0.01
    assert metrics["units_per_joint"]["inputs"] == dict.fromkeys(
        ("joint1", "joint2", "joint3"), "N m"
    )
    for law in RUN_LAWS:
        result = SimulationResult.from_npz(out / "results" / f"{law}.npz")
        entry = metrics["laws"][law]
        assert entry["verdict"] == result.verdict and entry["tracking"] == result.tracking
        assert entry["verdict_text"] == result.verdict_text()
        # one HF fraction: the worst input's, as the table and a study's column give it
        assert entry["hf_fraction_worst"] == max(entry["hf_fraction"])
        assert entry["chattering"] == (entry["hf_fraction_worst"] > 0.1)
        assert entry["verdict_label"] == result.verdict_label()
        assert entry["within_limits"] is None  # the paper states no limits
        assert entry["gains"] == result.gains and entry["gains"]["lam"] > 0
        assert entry["controller_options"]["discretization"] == "explicit"


def test_output_directory_permissions_follow_the_umask(paper_run):
    _, out, _, _ = paper_run
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask


def test_no_figures_and_no_snapshot_write_only_metrics_and_results(tmp_path, capsys):
    out = tmp_path / "quick"
    code, stdout, _ = cli(["run", *QUICK, "--out", str(out)], capsys)
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results"]
    assert [p.name for p in (out / "results").iterdir()] == ["smc.npz"]
    assert "no figures" in stdout


def test_rate_and_duration_reach_the_simulation(tmp_path, capsys):
    out = tmp_path / "rate"
    code, _, _ = cli(
        ["run", *QUICK, "--rate", "250", "--duration", "0.02", "--out", str(out)], capsys
    )
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["control_rate_hz"] == 250.0
    result = SimulationResult.from_npz(out / "results" / "smc.npz")
    np.testing.assert_allclose(result.t, [0.0, 0.004, 0.008, 0.012, 0.016])


def test_run_shorter_than_the_window_is_measured_over_its_second_half(tmp_path, capsys):
    out = tmp_path / "short"
    argv = ["run", "--law", "smc", "--duration", "0.5", "--no-figures", "--no-snapshot"]
    code, stdout, _ = cli([*argv, "--out", str(out)], capsys)
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["window_start_s"] == 0.25  # paper-3dof's window starts at 2 s
    entry = metrics["laws"]["smc"]
    result = SimulationResult.from_npz(out / "results" / "smc.npz")
    assert result.window_start == 0.25
    assert entry["rms_error"] == clean(result.rms_error(0.25))
    assert all(isinstance(v, float) for v in entry["rms_error"])
    assert "metrics over t >= 0.25 s" in stdout


def test_run_on_a_robot_gives_its_default_tracking_scenario(tmp_path, capsys):
    out = tmp_path / "ur5"
    argv = ["run", "--robot", "ur5", "--law", "theorem2", "--duration", "0.5"]
    code, _, _ = cli([*argv, "--no-figures", "--no-snapshot", "--out", str(out)], capsys)
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "ur5-tracking"
    assert list(metrics["laws"]) == ["theorem2"]
    assert len(metrics["laws"]["theorem2"]["final_Dhat"]) == 6


# --- the default command ----------------------------------------------------------------------


def test_run_without_arguments_parses_to_the_defaults():
    args = get_argument_parser().parse_args(["run"])
    assert args.command == "run"
    assert args.scenario is None and args.law is None and args.robot is None
    assert args.out is None and args.duration is None and args.rate is None
    assert args.geometry == "auto"
    assert not (args.no_figures or args.no_snapshot or args.quiet)
    for option in ("discretization", "estimator", "tde_tau"):
        assert not hasattr(args, option), option  # absent: nothing passed to the controller


def test_no_command_parses_to_none_and_prints_the_help(capsys):
    assert get_argument_parser().parse_args([]).command is None
    code, stdout, _ = cli([], capsys)
    assert code == 2
    for command in ("run", "robots", "scenarios", "laws", "snapshot"):
        assert command in stdout


class _StopError(Exception):
    pass


def test_run_without_arguments_simulates_the_paper_example_with_every_law(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    seen = {}

    def record(sc, laws, duration, rate, quiet, options):
        seen.update(scenario=sc.name, laws=laws, duration=duration, rate=rate, options=options)
        raise _StopError

    monkeypatch.setattr(tsmc.cli.simulating, "simulate_all", record)
    with pytest.raises(_StopError):
        main(["run"])
    assert seen == {
        "scenario": DEFAULT_SCENARIO,
        "laws": list(LAWS),
        "duration": 20.0,
        "rate": 1000.0,
        "options": {},  # no controller option asked of the controller
    }
    assert DEFAULT_SCENARIO == "paper-3dof"
    assert list(tmp_path.iterdir()) == []  # the staging directory went with the failure


@pytest.mark.slow
def test_default_run_of_every_law_writes_every_output(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, stdout, _ = cli(["run", "--no-snapshot", "--duration", "2"], capsys)
    assert code == 0
    out = tmp_path / "tsmc-out"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tsmc-out"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "paper-3dof"
    assert list(metrics["laws"]) == list(LAWS)
    assert {p.name for p in (out / "results").iterdir()} == {f"{law}.npz" for law in LAWS}
    adaptive = [
        law
        for law in LAWS
        if SimulationResult.from_npz(out / "results" / f"{law}.npz").dhat is not None
    ]
    assert len(adaptive) == 5  # theorem1, theorem2, theorem2_printed and the two barriers
    figures = {p.name for p in (out / "figures").iterdir()}
    assert figures == {f"{law}_{kind}.png" for law in LAWS for kind in FIGURE_KINDS} | {
        f"{law}_adaptation.png" for law in adaptive
    } | {"comparison.png", "comparison_errors.png"}
    assert not (out / "snapshot.html").exists()
    rows = [line.split()[0] for line in stdout.splitlines() if line and line.split()[0] in LAWS]
    assert rows == list(LAWS)


# --- never overwrites -------------------------------------------------------------------------


@pytest.mark.parametrize("existing", ["directory", "file"])
def test_existing_out_is_refused_and_left_untouched(tmp_path, capsys, existing):
    out = tmp_path / "earlier"
    if existing == "directory":
        out.mkdir()
        (out / "metrics.json").write_text('{"from": "an earlier run"}')
    else:
        out.write_text("not a directory")
    before = listing(tmp_path)
    code, _, err = cli(["run", *QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert "already exists" in assert_one_line_error(err)
    assert listing(tmp_path) == before


def test_default_output_directory_is_never_reused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, stdout, _ = cli(["run", *QUICK], capsys)
    assert code == 0 and "instead" not in stdout
    first = listing(tmp_path / "tsmc-out")
    for n in (2, 3):
        code, stdout, _ = cli(["run", *QUICK], capsys)
        assert code == 0
        note = stdout.splitlines()[0]
        assert "tsmc-out exists" in note and f"tsmc-out-{n}" in note
        assert f"wrote tsmc-out-{n}/" in stdout
        assert (tmp_path / f"tsmc-out-{n}" / "metrics.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tsmc-out", "tsmc-out-2", "tsmc-out-3"]
    assert listing(tmp_path / "tsmc-out") == first


def test_existing_out_exits_two_as_a_process(tmp_path):
    (tmp_path / "out").mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "tsmc", "run", *QUICK, "--out", "out"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "already exists" in assert_one_line_error(proc.stderr)
    assert list((tmp_path / "out").iterdir()) == []


def test_default_directory_taken_meanwhile_moves_on_to_the_next_free_name(
    tmp_path, monkeypatch, capsys
):
    """Regression: a concurrent run taking tsmc-out used to end in a traceback."""
    monkeypatch.chdir(tmp_path)
    write = tsmc.cli.outputs.write_outputs

    def concurrent_run_finishes_first(directory, sc, results, args):
        write(directory, sc, results, args)
        (tmp_path / "tsmc-out").mkdir()
        (tmp_path / "tsmc-out" / "metrics.json").write_text("{}")

    monkeypatch.setattr(tsmc.cli.outputs, "write_outputs", concurrent_run_finishes_first)
    code, out, _ = cli(["run", *QUICK], capsys)
    assert code == 0
    assert (tmp_path / "tsmc-out" / "metrics.json").read_text() == "{}"  # theirs, untouched
    assert json.loads((tmp_path / "tsmc-out-2" / "metrics.json").read_text())["laws"]
    assert "created meanwhile by another run; writing to tsmc-out-2" in out
    assert not [p for p in tmp_path.iterdir() if ".partial" in p.name]


def test_explicit_directory_taken_meanwhile_is_a_one_line_error(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write = tsmc.cli.outputs.write_outputs
    target = tmp_path / "mine"

    def concurrent_run_finishes_first(directory, sc, results, args):
        write(directory, sc, results, args)
        target.mkdir()
        (target / "metrics.json").write_text("{}")

    monkeypatch.setattr(tsmc.cli.outputs, "write_outputs", concurrent_run_finishes_first)
    code, _, err = cli(["run", *QUICK, "--out", str(target)], capsys)
    assert code == 1
    assert "created by another process meanwhile" in assert_one_line_error(err)
    assert (target / "metrics.json").read_text() == "{}"
    assert not [p for p in tmp_path.iterdir() if ".partial" in p.name]


# --- interrupted or failed runs leave nothing -------------------------------------------------


def test_interrupt_during_simulation_exits_130_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    real = tsmc.cli.simulating.simulate

    def interrupted_on_the_barrier_law(sc, law, **kwargs):
        # (the laws may run in forked processes: decide by the law, not by a call count)
        if law == "barrier":
            raise KeyboardInterrupt
        return real(sc, law, **kwargs)

    monkeypatch.setattr(tsmc.cli.simulating, "simulate", interrupted_on_the_barrier_law)
    code, _, err = cli(["run", "--law", "smc", "barrier", "--duration", "0.05"], capsys)
    assert code == 130
    assert "interrupted" in err and "nothing written" in err
    assert list(tmp_path.iterdir()) == []


def test_interrupt_while_writing_exits_130_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    write = tsmc.cli.outputs.write_outputs
    written = []

    def interrupted_after_writing(directory, sc, results, args):
        write(directory, sc, results, args)
        written.extend(p.name for p in directory.iterdir())
        raise KeyboardInterrupt

    monkeypatch.setattr(tsmc.cli.outputs, "write_outputs", interrupted_after_writing)
    code, _, _ = cli(["run", *QUICK, "--out", str(tmp_path / "out")], capsys)
    assert code == 130
    assert sorted(written) == ["metrics.json", "results"]  # it had written everything
    assert list(tmp_path.iterdir()) == []


def test_exception_while_writing_propagates_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    def broken(directory, sc, results, args):
        (directory / "results").mkdir()
        (directory / "metrics.json").write_text("{}")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(tsmc.cli.outputs, "write_outputs", broken)
    with pytest.raises(RuntimeError, match="disk on fire"):
        main(["run", *QUICK, "--out", str(tmp_path / "out")])
    assert "nothing written" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_snapshot_error_while_writing_exits_one_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    """All or nothing, but for a replay's meshes; the table is printed before any writing."""
    import tsmc.snapshot

    def no_html(*args):
        raise tsmc.snapshot.SnapshotError("no room for the replay")

    monkeypatch.setattr(tsmc.snapshot, "_html", no_html)
    argv = ["run", "--law", "smc", "--duration", "0.01", "--no-figures"]
    code, stdout, err = cli([*argv, "--out", str(tmp_path / "out")], capsys)
    assert code == 1
    assert "tsmc: error: no room for the replay" in err.splitlines()
    assert any(line.startswith("smc ") for line in stdout.splitlines())  # the results shown
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc (Linux)")
@pytest.mark.parametrize("target", ["process", "group"])
def test_sigint_to_a_running_process_exits_130_and_leaves_nothing(tmp_path, target):
    """SIGINT while the laws run in worker processes: exit 130, no directory, no worker left.

    ``process``: SIGINT to tsmc alone (``kill -INT``, a supervisor, ``timeout -s INT``);
    ``group``: to its process group, as a terminal's Ctrl-C, which reaches the workers too.
    The laws here are 10^4 s long (12 to 25 minutes of work each on an idle machine): the run
    can end before the hang guard only by stopping them, however far they have got.

    Regression: SIGINT to tsmc alone waited for the laws being simulated, which never saw it,
    to finish (6 s for 20 s laws on an idle machine, over a minute on a busy one); SIGINT to
    the group could too (an interrupted worker can go on to a law already queued for it).

    Issue 23 (flaky under load): the signal went when tsmc had forked its workers, whatever
    they and tsmc were doing then, and the start had 180 s. It now waits, with no clock, for
    one state: tsmc past forking (SIGINT caught and not held in its main thread), every worker
    computing its law with SIGINT caught and not held; a worker is known by pid and start time.
    """
    workers = min(3, os.cpu_count() or 1)  # tsmc.cli.simulating.workers for three laws
    run = ["run", "--law", "barrier", "theorem2", "smc", "--duration", "10000", "--out", "out"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "tsmc", *run, "--no-figures", "--no-snapshot"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: the test can reach (and clean) it
        # SIGINT at its default, whatever the suite inherited: a shell's background job (`&`)
        # starts with SIGINT ignored, and Python keeps an ignored SIGINT ignored.
        preexec_fn=default_sigint,
    )
    pids: dict[int, int | None] = {}  # each worker: pid -> start time (its identity)
    try:
        wait_until(
            lambda: _laws_under_way(proc.pid, tmp_path, workers, pids),
            lambda: proc.poll() is None,
            "tsmc ended before its laws were under way",
        )
        if target == "process":
            proc.send_signal(signal.SIGINT)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        # The hang guard that tells stopped laws from finished ones: tsmc exits within
        # seconds once it stops them, and its laws take 12 minutes or more.
        _, err = proc.communicate(timeout=600)
        left = sorted(pid for pid, start in pids.items() if alive(pid, start))
    finally:
        if proc.poll() is None or any(alive(pid, start) for pid, start in pids.items()):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)  # tsmc and whatever it left running
            proc.communicate()
    assert proc.returncode == 130, err
    assert "tsmc: interrupted" in err.splitlines()
    assert list(tmp_path.iterdir()) == []
    assert left == [], "worker processes outlived tsmc"


def _laws_under_way(pid: int, cwd: Path, workers: int, found: dict[int, int | None]) -> bool:
    """Whether tsmc ``pid`` is inside its all-or-nothing block with its laws under way.

    Its staging directory exists, and it acts on SIGINT (past the fork of its workers, which
    holds the signal); with workers, ``workers`` of them are forked, each computing with
    SIGINT its own (the pool's initializer gives it back). ``found`` gets their identities.
    """
    if not any(cwd.glob(".out.partial-*")) or not takes_sigint(pid):
        return False
    if workers == 1:  # the laws run in tsmc itself
        return running(pid)
    pids = children(pid)
    found.update({p: started(p) for p in pids if p not in found})
    return len(pids) >= workers and all(takes_sigint(p) and running(p) for p in pids)


# --- controller options: --discretization, --estimator, --tde-tau -----------------------------

NEW_OPTIONS = ("discretization", "estimator", "tde_tau")
ALL_NEW = ["--discretization", "implicit", "--estimator", "tde", "--tde-tau", "0.005"]


def test_controller_options_parse_to_their_values():
    parser = get_argument_parser()
    args = parser.parse_args(["run", *ALL_NEW])
    assert (args.discretization, args.estimator, args.tde_tau) == ("implicit", "tde", 0.005)
    assert parser.parse_args(["run", "--estimator", "none"]).estimator is None
    assert parser.parse_args(["run", "--discretization", "explicit"]).discretization == "explicit"
    assert parser.parse_args(["run", "--tde-tau", "0"]).tde_tau == 0.0


def record_simulate(monkeypatch, log: Path) -> None:
    """Make the command's simulate log its keyword arguments to ``log`` (one JSON line a call).

    The run itself goes on with them. A file, not a list: the laws may run in forked processes.
    """
    real = tsmc.cli.simulating.simulate

    def recording(sc, law, **kwargs):
        logged = {k: v for k, v in kwargs.items() if k != "progress"}
        with log.open("a") as f:
            f.write(json.dumps({"law": law, **logged}) + "\n")
        return real(sc, law, **kwargs)

    monkeypatch.setattr(tsmc.cli.simulating, "simulate", recording)


def logged_calls(log: Path, preflight: bool = False) -> list[dict]:
    """The logged runs (``preflight``: the one-period checks made before them, instead)."""
    calls = (json.loads(line) for line in log.read_text().splitlines())
    return sorted((c for c in calls if (c["duration"] == 1e-3) == preflight), key=str)


DEFAULTS = {
    "discretization": "explicit",
    "estimator": None,
    "tde_tau": 0.0,
    "eso_bandwidth": None,
    "eso_order": None,
    "velocity_filter": None,
    "levant_lipschitz": None,
    "delay": 0,
    "rate_limit": None,  # (no input limited: None, not one None per input)
}
needs_controller_drives = pytest.mark.skipif(
    not {"delay", "rate_limit"} <= set(tsmc.simulation.controller_option_names()),
    reason="waits on TSMCController(delay=, rate_limit=) (issue 24, the controller's part)",
)
CONTROLLER_CASES = {
    "none given": ([], {}, "", DEFAULTS),
    "all": (
        ALL_NEW,
        {"discretization": "implicit", "estimator": "tde", "tde_tau": 0.005},
        ", implicit + TDE (tau 5 ms)",
        {**DEFAULTS, "discretization": "implicit", "estimator": "tde", "tde_tau": 0.005},
    ),
    "estimator none": (
        ["--estimator", "none"],
        {"estimator": None},
        ", no estimator",
        DEFAULTS,
    ),
    "discretization only": (
        ["--discretization", "implicit"],
        {"discretization": "implicit"},
        ", implicit",
        {**DEFAULTS, "discretization": "implicit"},
    ),
    "estimator and tau": (
        ["--estimator", "tde", "--tde-tau", "0.0015"],
        {"estimator": "tde", "tde_tau": 0.0015},
        ", TDE (tau 1.5 ms)",
        {**DEFAULTS, "estimator": "tde", "tde_tau": 0.0015},
    ),
    "eso": (
        ["--estimator", "eso", "--eso-bandwidth", "100", "--eso-order", "3"],
        {"estimator": "eso", "eso_bandwidth": 100.0, "eso_order": 3},
        ", ESO (order 3, 100 rad/s)",
        {**DEFAULTS, "estimator": "eso", "eso_bandwidth": [100.0] * 3, "eso_order": 3},
    ),
    "levant": (
        ["--velocity-filter", "levant", "--levant-lipschitz", "300"],
        {"velocity_filter": "levant", "levant_lipschitz": 300.0},
        ", levant differentiator",
        {**DEFAULTS, "velocity_filter": "levant", "levant_lipschitz": [300.0] * 3},
    ),
    "delay": (["--delay", "2"], {"delay": 2}, ", delay 2", {**DEFAULTS, "delay": 2}),
    "rate limit": (
        ["--rate-limit", "500"],
        {"rate_limit": 500.0},
        ", rate limit 500/s",
        {**DEFAULTS, "rate_limit": [500.0] * 3},
    ),
}
DRIVE_CASES = ("delay", "rate limit")  # (options of the controller of issue 24)


def test_a_tde_tau_without_the_estimator_is_an_error_naming_it(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = cli(["run", *QUICK, "--tde-tau", "0.005", "--out", str(out)], capsys)
    assert code == 1
    assert "tsmc: error: tde_tau: filters the TDE estimate: give estimator='tde' too" in err
    assert not out.exists()


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(case, marks=needs_controller_drives if case in DRIVE_CASES else ())
        for case in CONTROLLER_CASES
    ],
)
def test_controller_options_reach_simulate_only_when_given_and_are_reported(
    tmp_path, monkeypatch, capsys, case
):
    argv, passed, label, recorded = CONTROLLER_CASES[case]
    log = tmp_path / "calls.jsonl"
    record_simulate(monkeypatch, log)
    out = tmp_path / "out"
    code, stdout, err = cli(["run", *QUICK, *argv, "--out", str(out)], capsys)
    assert code == 0, err
    (call,) = logged_calls(log)
    assert call == {"law": "smc", "duration": 0.01, "control_rate": 1000.0, **passed}
    title = f"paper-3dof at 1000 Hz{label}; metrics over t >= 0.005 s (worst joint)"
    assert title in stdout.splitlines()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == recorded


@pytest.mark.parametrize("workers", [1, 2], ids=["in process", "in worker processes"])
def test_controller_options_reach_every_law_however_the_laws_run(
    tmp_path, monkeypatch, capsys, workers
):
    log = tmp_path / "calls.jsonl"
    record_simulate(monkeypatch, log)
    monkeypatch.setattr(tsmc.cli.simulating, "workers", lambda tasks: min(tasks, workers))
    argv = ["run", "--law", "smc", "theorem2", "--duration", "0.01", "--no-figures"]
    code, _, err = cli([*argv, "--no-snapshot", *ALL_NEW, "--out", str(tmp_path / "o")], capsys)
    assert code == 0, err
    options = {"discretization": "implicit", "estimator": "tde", "tde_tau": 0.005}
    assert logged_calls(log) == [
        {"law": law, "duration": 0.01, "control_rate": 1000.0, **options}
        for law in ("smc", "theorem2")
    ]
    # Before them, here, one period of each law with the same options: its warnings and errors
    # come before any long work.
    assert logged_calls(log, preflight=True) == [
        {"law": law, "duration": 1e-3, "control_rate": 1000.0, **options}
        for law in ("smc", "theorem2")
    ]


def use_controller(monkeypatch, cls: type) -> None:
    """Make simulate build ``cls`` and read its options, wherever tsmc.simulation looks it up.

    (Every module of tsmc.simulation that holds TSMCController: the loop and the options.)
    """
    holders = [
        module
        for name, module in list(sys.modules.items())
        if name.startswith("tsmc.simulation")
        and getattr(module, "TSMCController", None) is tsmc.TSMCController
    ]
    assert holders, "no module of tsmc.simulation holds TSMCController"
    for module in holders:
        monkeypatch.setattr(module, "TSMCController", cls)


class _ControllerWithOptions(tsmc.TSMCController):
    """A controller that takes (and exposes) the options, doing nothing with them."""

    def __init__(
        self,
        robot,
        law="barrier",
        *,
        known=None,
        actuated=None,
        outputs=None,
        dt=1e-3,
        discretization="explicit",
        estimator=None,
        tde_tau=0.0,
        **gains,
    ):
        super().__init__(
            robot, law, known=known, actuated=actuated, outputs=outputs, dt=dt, **gains
        )
        self.discretization, self.estimator, self.tde_tau = discretization, estimator, tde_tau


def test_controller_options_reach_a_controller_that_takes_them_and_its_results(
    tmp_path, monkeypatch, capsys
):
    use_controller(monkeypatch, _ControllerWithOptions)
    out = tmp_path / "out"
    code, _, err = cli(["run", *QUICK, *ALL_NEW, "--out", str(out)], capsys)
    assert code == 0, err
    options = {"discretization": "implicit", "estimator": "tde", "tde_tau": 0.005}
    result = SimulationResult.from_npz(out / "results" / "smc.npz")
    assert {k: result.controller_options[k] for k in NEW_OPTIONS} == options
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == {**DEFAULTS, **options}


class _ControllerWithoutOptions(tsmc.TSMCController):
    """A controller of before the options: only the keyword arguments simulate sets."""

    def __init__(
        self, robot, law="barrier", *, known=None, actuated=None, outputs=None, dt=1e-3, **gains
    ):
        super().__init__(
            robot, law, known=known, actuated=actuated, outputs=outputs, dt=dt, **gains
        )


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--discretization", "implicit"),
        ("--estimator", "tde"),
        ("--tde-tau", "0.005"),
        ("--delay", "1"),
        ("--rate-limit", "1000"),
    ],
)
def test_a_controller_option_the_controller_lacks_is_a_one_line_error(
    tmp_path, monkeypatch, capsys, flag, value
):
    monkeypatch.chdir(tmp_path)
    use_controller(monkeypatch, _ControllerWithoutOptions)
    name = flag[2:].replace("-", "_")
    code, stdout, err = cli(["run", *QUICK, flag, value], capsys)
    assert code == 2
    line = assert_one_line_error(err)
    assert f"argument {flag}:" in line and f"has no {name!r} option" in line
    assert stdout == ""
    assert list(tmp_path.iterdir()) == []  # nothing created


def test_discretization_runs_or_is_a_one_line_error_with_the_controller_as_it_is(tmp_path, capsys):
    """With tsmc's own controller: a run once it takes the option, a clear error before."""
    out = tmp_path / "out"
    code, _, err = cli(["run", *QUICK, "--discretization", "implicit", "--out", str(out)], capsys)
    if "discretization" in tsmc.simulation.controller_option_names():
        assert code == 0, err
        metrics = json.loads((out / "metrics.json").read_text())
        assert metrics["controller"]["discretization"] == "implicit"
    else:
        assert code == 2
        assert "has no 'discretization' option" in assert_one_line_error(err)
        assert not out.exists()


# --- the drives: --delay, --rate-limit, the du/limit column (issue 24) -----------------------


def table_cell(stdout: str, law: str, column: str) -> str:
    """The cell of ``law``'s row under ``column`` (as wide as the column's name, the limits')."""
    lines = stdout.splitlines()
    header = next(line for line in lines if line.startswith("law "))
    start = header.index(f" {column} ") + 1
    row = next(line for line in lines if line.split() and line.split()[0] == law)
    return row[start : start + len(column)].strip()


def test_the_table_has_a_du_limit_column_beside_u_limit_dashed_without_rate_limits(paper_run):
    _, out, stdout, _ = paper_run
    header = next(line for line in stdout.splitlines() if line.startswith("law "))
    assert header.split()[-4:] == ["u/limit", "du/limit", "final", "D^"]
    for law in RUN_LAWS:
        assert table_cell(stdout, law, "du/limit") == "-"  # paper-3dof: no rate limit
        assert table_cell(stdout, law, "u/limit") == "-"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["delay_periods"] == 0 and metrics["rate_limits"] == {}
    assert all(entry["rate_ratio"] == [None] * 3 for entry in metrics["laws"].values())
    assert metrics["units"]["rate_ratio"].startswith("1 (")
    assert metrics["units"]["rate_limit"] == "N m/s"


@needs_controller_drives
def test_delay_delays_the_plants_torque_and_reaches_the_controller_and_metrics_json(
    tmp_path, capsys
):
    out = tmp_path / "out"
    argv = ["run", "--law", "computed_torque", "--duration", "0.02", "--no-figures"]
    code, stdout, err = cli([*argv, "--no-snapshot", "--delay", "2", "--out", str(out)], capsys)
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["delay_periods"] == 2  # the plant's drives
    assert metrics["controller"]["delay"] == 2  # the controller's compensation
    result = SimulationResult.from_npz(out / "results" / "computed_torque.npz")
    assert result.delay == 2 and result.controller_options["delay"] == 2
    np.testing.assert_array_equal(result.tau[2:], result.u[:-2])  # u_k applied from t_{k+2}
    assert "paper-3dof at 1000 Hz, delay 2;" in stdout
    assert "the drives delay u by 2 period(s)" in stdout


@needs_controller_drives
def test_rate_limit_limits_the_plants_drives_and_the_verdict_judges_the_command(tmp_path, capsys):
    """A sign law's jumps on drives of 500 N m/s: the drives hold the band, the verdict judges."""
    out = tmp_path / "out"
    argv = ["run", "--law", "smc", "--duration", "0.02", "--no-figures", "--no-snapshot"]
    code, stdout, err = cli([*argv, "--rate-limit", "500", "--out", str(out)], capsys)
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rate_limits"] == dict.fromkeys(("joint1", "joint2", "joint3"), 500.0)
    assert metrics["controller"]["rate_limit"] == [500.0] * 3
    result = SimulationResult.from_npz(out / "results" / "smc.npz")
    assert result.rate_limit == (500.0,) * 3
    entry = metrics["laws"]["smc"]
    assert entry["rate_ratio"] == clean(result.rate_ratio())
    assert entry["within_limits"] == result.within_limits
    assert np.abs(np.diff(result.tau, axis=0)).max() <= 0.5 * (1 + 1e-12)  # 0.5 N m per period
    worst = np.nanmax(result.rate_ratio())
    assert table_cell(stdout, "smc", "du/limit") == f"{worst:.2g}"


def test_a_library_error_in_a_worker_process_is_a_one_line_error(tmp_path, monkeypatch, capsys):
    """Regression: a TsmcError raised in a worker did not unpickle (a broken pool, a traceback)."""

    def refusing(sc, law, **kwargs):
        raise tsmc.InvalidInputError("tde_tau", "refused on purpose")

    monkeypatch.setattr(tsmc.cli.simulating, "simulate", refusing)
    monkeypatch.setattr(tsmc.cli.simulating, "workers", lambda tasks: min(tasks, 2))
    argv = ["run", "--law", "smc", "theorem2", "--duration", "0.01", "--no-figures"]
    code, _, err = cli([*argv, "--no-snapshot", "--out", str(tmp_path / "out")], capsys)
    assert code == 1
    assert assert_one_line_error(err) == "tsmc: error: tde_tau: refused on purpose"
    assert list(tmp_path.iterdir()) == []


# --- bad arguments ----------------------------------------------------------------------------

BAD_ARGUMENTS = {
    "unknown scenario": (["run", "paper-4dof"], ["unknown scenario", *SCENARIOS]),
    "unknown law": (["run", "--law", "barrier", "pid"], ["unknown law", *LAWS]),
    "unknown robot": (["run", "--robot", "r2d2"], ["unknown robot", "ur5", "panda"]),
    "negative rate": (["run", "--rate", "-5"], ["--rate", "> 0"]),
    "zero rate": (["run", "--rate", "0"], ["--rate", "> 0"]),
    "NaN rate": (["run", "--rate", "nan"], ["--rate", "> 0"]),
    "infinite rate": (["run", "--rate", "inf"], ["--rate", "> 0"]),
    "word rate": (["run", "--rate", "fast"], ["--rate", "expected a number"]),
    "negative duration": (["run", "--duration", "-1"], ["--duration", "> 0"]),
    "zero duration": (["run", "--duration", "0"], ["--duration", "> 0"]),
    "negative armature": (["run", "--robot", "ur5", "--armature", "-1"], ["--armature", ">= 0"]),
    "scenario and robot": (["run", "paper-3dof", "--robot", "ur5"], ["SCENARIO or --robot"]),
    "armature without robot": (["run", "--armature", "0.1"], ["--armature", "only with --robot"]),
    "lock without robot": (["run", "--lock", "j"], ["--lock", "only with --robot"]),
    "lock without a value": (["run", "--robot", "ur5", "--lock", "j="], ["--lock", "JOINT=VALUE"]),
    "lock with a word": (["run", "--robot", "ur5", "--lock", "j=open"], ["--lock", "a number"]),
    "joint map without an MJCF": (["run", "--joint-map", "a=b"], ["--joint-map", "with --mjcf"]),
    "joint map without a target": (["run", "--joint-map", "a="], ["JOINT=MJCF_JOINT or 'order'"]),
    "missing MJCF": (["run", "--mjcf", "nowhere.xml"], ["--mjcf", "no such MJCF file"]),
    "MJCF on tsmc's plant": (
        [
            "run",
            "--mjcf",
            str(Path(__file__).parent / "data" / "mjcf" / "arm2_motors.xml"),
            "--plant",
            "pinocchio",
        ],
        ["--mjcf", "not --plant pinocchio"],
    ),
    "unknown ESO order": (["run", "--eso-order", "5"], ["--eso-order", "expected 3 or 4"]),
    "unknown geometry": (["run", "--geometry", "wire"], ["auto", "visual", "collision"]),
    "unknown command": (["fly"], ["run", "robots", "scenarios", "laws", "snapshot"]),
    "law without a name": (["run", "--law"], ["--law"]),
    "unknown discretization": (
        ["run", "--discretization", "trapezoid"],
        ["--discretization", "unknown discretization 'trapezoid'", "explicit, implicit"],
    ),
    "unknown estimator": (
        ["run", "--estimator", "kalman"],
        ["--estimator", "unknown estimator 'kalman'", "none, tde"],
    ),
    "negative tde tau": (["run", "--tde-tau", "-0.001"], ["--tde-tau", ">= 0"]),
    "NaN tde tau": (["run", "--tde-tau", "nan"], ["--tde-tau", ">= 0"]),
    "word tde tau": (["run", "--tde-tau", "short"], ["--tde-tau", "expected a number"]),
    "negative delay": (["run", "--delay", "-1"], ["--delay", "whole number >= 0", "'-1'"]),
    "fractional delay": (["run", "--delay", "1.5"], ["--delay", "whole number >= 0", "'1.5'"]),
    "word delay": (["run", "--delay", "one"], ["--delay", "whole number >= 0"]),
    "zero rate limit": (["run", "--rate-limit", "0"], ["--rate-limit", "> 0"]),
    "NaN rate limit": (["run", "--rate-limit", "nan"], ["--rate-limit", "> 0"]),
    "word rate limit": (["run", "--rate-limit", "fast"], ["--rate-limit", "expected a number"]),
}


@pytest.mark.parametrize("case", BAD_ARGUMENTS)
def test_bad_argument_is_a_one_line_error_with_exit_status_two(tmp_path, monkeypatch, capsys, case):
    monkeypatch.chdir(tmp_path)
    argv, expected = BAD_ARGUMENTS[case]
    code, stdout, err = cli(argv, capsys)
    assert code == 2
    line = assert_one_line_error(err)
    for text in expected:
        assert text in line, (text, line)
    assert stdout == ""
    assert list(tmp_path.iterdir()) == []  # nothing created


def test_out_under_a_regular_file_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "file").write_text("a regular file")
    code, _, err = cli(["run", *QUICK, "--out", str(tmp_path / "file" / "out")], capsys)
    assert code == 2
    assert "cannot write" in assert_one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_out_in_an_uncreatable_place_is_a_one_line_error(capsys):
    code, _, err = cli(["run", *QUICK, "--out", "/proc/tsmc_x/out"], capsys)
    assert code == 2
    assert "--out" in assert_one_line_error(err)


# --- listings, help, version ------------------------------------------------------------------


def test_robots_lists_the_arms_with_nq_and_nv(capsys):
    code, stdout, _ = cli(["robots"], capsys)
    assert code == 0
    rows = {}
    for line in stdout.splitlines()[1:]:
        name, nq, nv = line.split()[:3]
        rows[name] = (nq, nv)
    assert rows["mobayen2021_3dof"] == ("3", "3")
    assert rows["mobayen2021_pendulum"] == ("2", "2")
    assert rows["panda"] == ("9", "9")
    assert rows["kinova"] == ("9", "6")  # continuous joints: (cos, sin) each
    assert rows["ur5"] == ("6", "6")
    # Only robots load_robot refuses for a singular M (links without mass: example-robot-data's
    # bravo7_gripper) cannot load.
    refused = [line for line in stdout.splitlines() if "cannot load" in line]
    assert all("inertia matrix M is singular" in line for line in refused), refused
    from example_robot_data.robots_loader import ROBOTS

    for floating in ("talos", "anymal"):
        assert floating in ROBOTS  # example-robot-data has it ...
        assert floating not in rows  # ... but it has a floating base


def test_laws_lists_every_law_with_its_gains_defaults(capsys):
    code, stdout, _ = cli(["laws"], capsys)
    assert code == 0
    lines = stdout.splitlines()
    assert [line.split()[0] for line in lines[::2]] == list(LAWS)
    gains = dict(zip(LAWS, lines[1::2], strict=True))
    assert gains["theorem2"].split() == [
        "gains:",
        "lam=8",
        "mu=0.4",
        "eta=0.005",
        "m=5",
        "n=3",
        "b=1",
        "psi=0.3",
        "dhat0=0",
    ]  # the names --set takes, with Theorem2Gains' defaults
    assert gains["smc"].split() == ["gains:", "lam=8", "K=30"]


def test_scenarios_lists_every_scenario(capsys):
    code, stdout, _ = cli(["scenarios"], capsys)
    assert code == 0
    assert [line.split()[0] for line in stdout.splitlines()] == list(SCENARIOS)


def test_help_names_the_subcommands(capsys):
    code, stdout, _ = cli(["--help"], capsys)
    assert code == 0
    for command in ("run", "robots", "scenarios", "laws", "snapshot", "--version"):
        assert command in stdout


def test_run_locks_a_robots_joints_and_names_a_joint_it_lacks(tmp_path, capsys):
    mjcf = Path(__file__).parent / "data" / "mjcf" / "arm2_motors.xml"
    out = tmp_path / "out"
    argv = ["run", "--robot", str(mjcf), "--lock", "finger=0.01", *QUICK, "--out", str(out)]
    code, _, err = cli(argv, capsys)
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["laws"]["smc"]["max_error"] is not None
    result = tsmc.SimulationResult.from_npz(out / "results" / "smc.npz")
    assert result.output_names == ("shoulder", "elbow", "wrist")  # the finger is locked
    code, _, err = cli(["run", "--robot", str(mjcf), "--lock", "thumb", *QUICK], capsys)
    assert code == 1
    assert "tsmc: error: locked: the robot has no joint 'thumb'; its joints: shoulder" in err


def test_run_drives_a_robot_on_another_mjcf_its_joints_mapped_by_order(tmp_path, capsys):
    pytest.importorskip("mujoco")
    mjcf = Path(__file__).parent / "data" / "mjcf" / "robosuite_panda.xml"
    out = tmp_path / "out"
    fingers = ["--lock", "panda_finger_joint1", "--lock", "panda_finger_joint2"]
    argv = ["run", "--robot", "panda", *fingers, "--mjcf", str(mjcf), "--joint-map", "order"]
    code, _, err = cli([*argv, *QUICK, "--out", str(out)], capsys)
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["plant"] == f"mujoco:{mjcf}"
    assert any(d["quantity"] == "inertia" for d in metrics["model_check"]["differences"])
    # without the fingers locked, 9 joints do not map to robosuite's 7 by order
    code, _, err = cli(["run", "--robot", "panda", "--mjcf", str(mjcf), "--joint-map", "order",
                        *QUICK], capsys)  # fmt: skip
    assert code == 2
    assert "order maps 9 joints of panda to 7 of" in err


def test_run_help_names_the_options(capsys):
    code, stdout, _ = cli(["run", "--help"], capsys)
    assert code == 0
    for option in (
        "SCENARIO",
        "--law",
        "--robot",
        "--armature",
        "--out",
        "--duration",
        "--rate",
        "--discretization",
        "--estimator",
        "--tde-tau",
        "--eso-bandwidth",
        "--eso-order",
        "--velocity-filter",
        "--levant-lipschitz",
        "--lock",
        "--mjcf",
        "--joint-map",
        "--geometry",
        "--replay",
        "--no-snapshot",
        "--no-figures",
        "--quiet",
    ):
        assert option in stdout, option


def test_version_prints_the_package_version(capsys):
    code, stdout, _ = cli(["--version"], capsys)
    assert code == 0
    assert stdout.strip() == f"tsmc {tsmc.__version__}"


def test_python_m_tsmc_version_as_a_process():
    proc = subprocess.run(
        [sys.executable, "-m", "tsmc", "--version"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"tsmc {tsmc.__version__}"


# --- tsmc snapshot ----------------------------------------------------------------------------


def test_snapshot_command_writes_the_replay_of_a_saved_result(paper_run, tmp_path, capsys):
    _, out, _, _ = paper_run
    html = tmp_path / "replay" / "smc.html"
    argv = ["snapshot", str(out / "results" / "smc.npz"), "--out", str(html)]
    code, stdout, _ = cli([*argv, "--geometry", "collision"], capsys)
    assert code == 0
    assert stdout.startswith(f"wrote {html} (")
    text = html.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert "law <b>smc</b>" in text and "geometry: collision" in text
    assert sorted(p.name for p in html.parent.iterdir()) == ["smc.html"]  # no temp file


def test_snapshot_creates_missing_parent_directories(paper_run, tmp_path, capsys):
    _, out, _, _ = paper_run
    html = tmp_path / "a" / "b" / "c" / "smc.html"
    argv = ["snapshot", str(out / "results" / "smc.npz"), "--out", str(html)]
    code, stdout, err = cli([*argv, "--geometry", "skeleton"], capsys)
    assert code == 0, err
    assert html.read_text().startswith("<!DOCTYPE html>")
    assert stdout.rstrip().endswith("replay of smc")


@pytest.fixture
def relative_urdf_result(tmp_path, monkeypatch):
    """A result of a robot loaded from a relative URDF path, saved in tmp_path."""
    from robots import ONE_JOINT

    monkeypatch.chdir(tmp_path)
    (tmp_path / "robots").mkdir()
    Path("robots/arm.urdf").write_text(ONE_JOINT)
    sc = tsmc.robot_tracking("robots/arm.urdf")
    result = tsmc.simulate(sc, "theorem2", duration=0.05)
    return result.to_npz(tmp_path / "result.npz")


def test_snapshot_of_a_result_saved_from_a_relative_urdf_path_works_from_elsewhere(
    relative_urdf_result, tmp_path, monkeypatch, capsys
):
    """The result recorded the relative path: replayed from another directory, not found."""
    result = SimulationResult.from_npz(relative_urdf_result)
    assert result.robot_source == str(tmp_path / "robots" / "arm.urdf")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    code, _, err = cli(["snapshot", "../result.npz", "--out", "replay.html"], capsys)
    assert code == 0, err
    assert "law <b>theorem2</b>" in Path("replay.html").read_text()


def test_snapshot_robot_draws_a_result_whose_urdf_has_moved(relative_urdf_result, tmp_path, capsys):
    (tmp_path / "robots").rename(tmp_path / "moved")
    argv = ["snapshot", str(relative_urdf_result), "--out", str(tmp_path / "a.html")]
    code, _, err = cli(argv, capsys)
    assert code == 1
    assert "--robot" in assert_one_line_error(err)
    robot = str(tmp_path / "moved" / "arm.urdf")
    code, _, err = cli([*argv[:3], str(tmp_path / "b.html"), "--robot", robot], capsys)
    assert code == 0, err
    assert (tmp_path / "b.html").read_text().startswith("<!DOCTYPE html>")


def _not_npz(path: Path) -> None:
    path.write_text("t,q\n0,1\n")


def _npz_without_meta(path: Path) -> None:
    with path.open("wb") as f:
        np.savez(f, q=np.zeros(3))


@pytest.mark.parametrize(
    ("make", "message"),
    [(None, "no such file"), (_not_npz, "not a tsmc result"), (_npz_without_meta, "not a tsmc")],
    ids=["missing", "text file", "npz without metadata"],
)
def test_snapshot_of_a_missing_or_foreign_file_is_a_one_line_error(tmp_path, capsys, make, message):
    source = tmp_path / "result.npz"
    if make is not None:
        make(source)
    code, _, err = cli(["snapshot", str(source), "--out", str(tmp_path / "x.html")], capsys)
    assert code == 2
    assert message in assert_one_line_error(err)
    assert not (tmp_path / "x.html").exists()


def test_snapshot_of_a_truncated_npz_is_a_one_line_error(paper_run, tmp_path, capsys):
    _, out, _, _ = paper_run
    source = tmp_path / "truncated.npz"
    source.write_bytes((out / "results" / "smc.npz").read_bytes()[:300])
    code, _, err = cli(["snapshot", str(source), "--out", str(tmp_path / "x.html")], capsys)
    assert code == 2
    assert "not a tsmc result" in assert_one_line_error(err)


@pytest.mark.parametrize("existing", ["adir", "old.html"])
def test_snapshot_never_overwrites_an_existing_path(paper_run, tmp_path, capsys, existing):
    _, out, _, _ = paper_run
    target = tmp_path / existing
    if existing == "adir":
        target.mkdir()
    else:
        target.write_text("an earlier replay")
    argv = ["snapshot", str(out / "results" / "smc.npz"), "--out", str(target)]
    code, _, err = cli([*argv, "--geometry", "collision"], capsys)
    assert code == 2
    assert "already exists" in assert_one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == [existing]  # no temp file
    if existing == "old.html":
        assert target.read_text() == "an earlier replay"


def test_run_takes_a_urdf_file_of_ones_own_for_the_default_task(tmp_path, capsys):
    from robots import ONE_JOINT

    urdf = tmp_path / "mine.urdf"
    urdf.write_text(ONE_JOINT)
    out = tmp_path / "out"
    argv = ["run", "--robot", str(urdf), "--law", "theorem2", "--duration", "1"]
    code, stdout, err = cli([*argv, "--no-figures", "--no-snapshot", "--out", str(out)], capsys)
    assert code == 0, err
    assert "theorem2           tracking" in stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["laws"]["theorem2"]["status"] == "ok"
    assert max(metrics["laws"]["theorem2"]["max_error"]) < 0.01


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, "argument --robot: no such URDF file"),
        ("<robot name='x'><link name='a'/>", "tsmc: error: invalid URDF"),
    ],
    ids=["missing", "malformed"],
)
def test_a_bad_urdf_file_for_robot_is_a_one_line_error(tmp_path, capsys, text, message):
    urdf = tmp_path / "mine.urdf"
    if text is not None:
        urdf.write_text(text)
    out = tmp_path / "out"
    code, _, err = cli(["run", "--robot", str(urdf), "--out", str(out)], capsys)
    assert code in (1, 2)
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_a_diverged_run_says_where_and_when_under_the_table(tmp_path, capsys):
    """Regression: the joint and the time of a divergence were only in metrics.json."""
    out = tmp_path / "out"
    argv = ["run", "paper-pendulum", "--law", "barrier", "--duration", "2.5"]
    code, stdout, err = cli([*argv, "--no-figures", "--no-snapshot", "--out", str(out)], capsys)
    assert code == 0, err
    lines = stdout.splitlines()
    assert any(line.startswith("barrier            diverged") for line in lines)
    (note,) = [line for line in lines if line.startswith("barrier: ")]
    assert "diverged at t = 1.776 s: joint 'arm_joint'" in note  # 1.804 s with the spring unknown


# --- meshes: package folders, and a replay that cannot find them ------------------------------


def _ur5_urdf() -> Path:
    """example-robot-data's UR5 file, as a user would give its path (with its ``..``)."""
    from example_robot_data.robots_loader import getModelPath

    subpath = "ur_description/urdf/ur5_robot.urdf"
    return Path(getModelPath(subpath)) / subpath


def _drawn_meshes(html: str) -> list[str]:
    """The file type of each mesh snapshot.html draws the robot with ("stl", "dae")."""
    import base64
    import re

    import umsgpack

    found = []
    for payload in re.findall(r'tsmcCommand\("([A-Za-z0-9+/=]*)"\);', html):
        command = umsgpack.unpackb(base64.b64decode(payload))
        if command["type"] == "set_object" and command["path"].startswith("/meshcat/robot/"):
            geometry = command["object"]["geometries"][0]
            found += [geometry["format"]] if "format" in geometry else []
    return found


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("tsmc: warning:")]


def test_ur5_by_path_runs_and_its_replay_draws_its_meshes(tmp_path, capsys):
    """Regression (issue 22): the UR5 by path simulated, then its replay lost every result.

    Its meshes are package://example-robot-data/robots/...; the URDF's folder and its parent
    were the only package folders, so Pinocchio's ValueError ended the run: nothing written.
    """
    out = tmp_path / "x"
    argv = ["run", "--robot", str(_ur5_urdf()), "--law", "computed_torque", "--duration", "0.05"]
    code, _, err = cli([*argv, "--no-figures", "--out", str(out), "-q"], capsys)
    assert code == 0, err
    assert _warnings(err) == []
    assert json.loads((out / "metrics.json").read_text())["laws"]["computed_torque"]
    assert (out / "results" / "computed_torque.npz").is_file()
    html = (out / "snapshot.html").read_text()
    assert "geometry: collision" in html  # auto: the visual meshes are over the limit
    assert _drawn_meshes(html) == ["stl"] * 7
    skeleton = tmp_path / "skeleton.html"
    argv = ["snapshot", str(out / "results" / "computed_torque.npz"), "--out", str(skeleton)]
    assert cli([*argv, "--geometry", "skeleton"], capsys)[0] == 0
    assert (out / "snapshot.html").stat().st_size > skeleton.stat().st_size + 500_000


@pytest.fixture
def lost_mesh_urdf(tmp_path):
    """A URDF file whose visual, package://nowhere/mesh.stl, no package folder holds."""
    from robots import mesh_arm

    urdf = tmp_path / "arm" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text(mesh_arm("package://nowhere/mesh.stl"))
    return urdf


def test_a_mesh_that_cannot_be_found_costs_the_run_only_its_replays_meshes(
    lost_mesh_urdf, tmp_path, capsys
):
    """Regression (issue 22): a missing mesh crashed the run after it had simulated."""
    out = tmp_path / "out"
    argv = ["run", "--robot", str(lost_mesh_urdf), "--law", "computed_torque", "--duration"]
    code, stdout, err = cli([*argv, "0.05", "--no-figures", "--out", str(out)], capsys)
    assert code == 0, err
    assert "computed_torque" in stdout and stdout.splitlines()[-1].startswith(f"wrote {out}/")
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results", "snapshot.html"]
    assert "geometry: skeleton" in (out / "snapshot.html").read_text()
    (warning,) = _warnings(err)
    assert "package://nowhere/mesh.stl" in warning and "--package-dir" in warning
    # tsmc snapshot of its result: the same skeleton, the same warning
    html = tmp_path / "again.html"
    argv = ["snapshot", str(out / "results" / "computed_torque.npz"), "--out", str(html)]
    code, _, err = cli(argv, capsys)
    assert code == 0, err
    assert _warnings(err) == [warning]
    assert "geometry: skeleton" in html.read_text()


def test_package_dir_resolves_the_meshes_of_run_and_snapshot(lost_mesh_urdf, tmp_path, capsys):
    from robots import TETRAHEDRON_STL

    packages = tmp_path / "packages"
    (packages / "nowhere").mkdir(parents=True)
    (packages / "nowhere" / "mesh.stl").write_text(TETRAHEDRON_STL)
    out = tmp_path / "out"
    argv = ["run", "--robot", str(lost_mesh_urdf), "--law", "computed_torque", "--duration"]
    argv += ["0.05", "--no-figures", "--package-dir", str(tmp_path / "empty"), "-q"]
    (tmp_path / "empty").mkdir()
    code, _, err = cli([*argv, "--package-dir", str(packages), "--out", str(out)], capsys)
    assert code == 0, err
    assert _warnings(err) == []
    assert _drawn_meshes((out / "snapshot.html").read_text()) == ["stl"]
    for extra in ([], ["--robot", str(lost_mesh_urdf)]):
        html = tmp_path / f"snapshot{len(extra)}.html"
        argv = ["snapshot", str(out / "results" / "computed_torque.npz"), "--out", str(html)]
        code, _, err = cli([*argv, *extra, "--package-dir", str(packages)], capsys)
        assert code == 0, err
        assert _warnings(err) == []
        assert _drawn_meshes(html.read_text()) == ["stl"]


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["run", "--robot", "ur5", "--package-dir", "missing"], "no such folder: missing"),
        (["run", "--robot", "ur5", "--package-dir", "a.txt"], "not a folder: a.txt"),
        (["run", "--package-dir", "."], "only with --robot"),
        (["snapshot", "r.npz", "--out", "s.html", "--package-dir", "missing"], "no such folder"),
    ],
    ids=["run, missing", "run, a file", "run, no robot", "snapshot, missing"],
)
def test_a_bad_package_dir_is_a_one_line_error_naming_it(
    tmp_path, monkeypatch, capsys, argv, expected
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.txt").write_text("not a folder")
    (tmp_path / "r.npz").write_bytes(b"")
    code, stdout, err = cli(argv, capsys)
    assert code == 2
    line = assert_one_line_error(err)
    assert "argument --package-dir: " in line and expected in line
    assert stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "r.npz"]


def test_robot_given_a_folder_says_it_is_one_and_lists_its_urdf_files(tmp_path, capsys):
    from robots import ONE_JOINT

    package = tmp_path / "arm_description"
    (package / "urdf").mkdir(parents=True)
    for name in ("arm.urdf", "arm_gripper.urdf"):
        (package / "urdf" / name).write_text(ONE_JOINT)
    code, _, err = cli(["run", "--robot", str(package)], capsys)
    assert code == 2
    line = assert_one_line_error(err)
    assert f"argument --robot: {package} is a folder, not a URDF file" in line
    assert "urdf/arm.urdf, urdf/arm_gripper.urdf" in line
    code, _, err = cli(["run", "--robot", str(tmp_path / "arm_description" / "urdf") + "/"], capsys)
    assert "arm.urdf, arm_gripper.urdf" in assert_one_line_error(err)
    (tmp_path / "empty").mkdir()
    code, _, err = cli(["run", "--robot", str(tmp_path / "empty")], capsys)
    assert code == 2
    assert "is a folder, not a URDF file, and holds no .urdf file" in assert_one_line_error(err)


# --- --set: gains on the command line --------------------------------------------------------


def test_set_gives_a_gain_to_every_law_that_has_it_and_one_law_its_own(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", "--law", "theorem2", "smc", "--duration", "0.01", "--no-figures"]
    argv += ["--no-snapshot", "--set", "lam=5", "--set", "theorem2.eta=0.01"]
    argv += ["--set", "theorem2.mu=0.3,0.4,0.5", "--out", str(out)]
    code, _, err = cli(argv, capsys)
    assert code == 0, err
    laws = json.loads((out / "metrics.json").read_text())["laws"]
    theorem2, smc = laws["theorem2"]["gains"], laws["smc"]["gains"]
    assert theorem2["lam"] == 5 and smc["lam"] == 5  # both have λ
    assert theorem2["eta"] == 0.01 and "eta" not in smc
    assert theorem2["mu"] == [0.3, 0.4, 0.5]  # one per joint
    for law in ("theorem2", "smc"):  # what the run used, not only what metrics.json says
        result = SimulationResult.from_npz(out / "results" / f"{law}.npz")
        assert result.gains["lam"] == 5


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("eta=-0.01", "argument --set: theorem2: gain 'eta': must be > 0, got -0.01"),
        ("theorem2.m=4", "gain 'm': must be a positive odd integer, got 4"),
        ("theorem2.lam=1,2", "gain 'lam': has 2 values, expected 1 or 3"),
        ("smc.eta=1", "smc.eta: smc has no gain 'eta' (its gains: lam, K); theorem2 has it"),
        ("foo=1", "argument --set: foo: no law run has a gain 'foo'"),
        ("barrier.eps=0.1", "'barrier' is not among the laws run; add it to --law"),
        ("eta", "expected NAME=VALUE or LAW.NAME=VALUE"),
        ("eta=fast", "expected a number or numbers separated by commas after 'eta='"),
        ("Theorem2.eta=1", "unknown law 'Theorem2' (did you mean 'theorem2'?)"),
        ("m=1" + "0" * 400, "expected finite numbers after 'm='"),  # (beyond any float)
    ],
)
def test_a_bad_set_is_a_one_line_error_before_anything_runs(tmp_path, capsys, setting, message):
    out = tmp_path / "out"
    argv = ["run", "--law", "theorem2", "smc", "--duration", "0.01", "--set", setting]
    code, stdout, err = cli([*argv, "--out", str(out)], capsys)
    assert code == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    assert "paper-3dof at" not in stdout  # no table: nothing ran


@pytest.mark.parametrize(
    ("argv", "option", "value"),
    [
        (["--estimator", "TDE"], "estimator", "tde"),
        (["--estimator", "None"], "estimator", None),
        (["--discretization", "Implicit"], "discretization", "implicit"),
    ],
)
def test_option_values_that_differ_only_in_case_are_taken(tmp_path, capsys, argv, option, value):
    out = tmp_path / "out"
    code, _, err = cli(["run", *QUICK, *argv, "--out", str(out)], capsys)
    assert code == 0, err
    assert json.loads((out / "metrics.json").read_text())["controller"][option] == value


def test_a_law_name_in_the_wrong_case_is_refused_with_the_right_one(capsys):
    code, _, err = cli(["run", "--law", "Barrier"], capsys)
    assert code == 2 and "unknown law 'Barrier' (did you mean 'barrier'?)" in err


# --- signals: SIGTERM and SIGHUP stop a run as SIGINT does; no interrupt lost (issue 22) -------


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc (Linux)")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_or_sighup_to_a_run_stops_its_workers_writes_nothing_and_exits_128_plus_signum(
    tmp_path, signum
):
    """Issue 22: ``kill -TERM`` killed tsmc run at once (status -15), its law workers lived on.

    They ran their laws to the end, for minutes, with nobody to read their results. The
    signal now stops the run as SIGINT does: the workers (forked with the signal at its
    default, not with tsmc's handler) are stopped, nothing is written, and the status is
    128 + the signal's number (143, 129). The laws are 10^4 s long: only stopping them ends
    the run before the hang guard.
    """
    from processes import default_signals, disposition, ended

    workers = min(2, os.cpu_count() or 1)  # tsmc.cli.simulating.workers for two laws
    work = tmp_path / "cwd"
    work.mkdir()
    run = ["run", "--law", "barrier", "smc", "--duration", "10000", "--out", "out"]
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:  # (a file, not a pipe: workers left alive would hold a pipe)
        proc = subprocess.Popen(
            [sys.executable, "-m", "tsmc", *run, "--no-figures", "--no-snapshot"],
            cwd=work,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
            preexec_fn=default_signals,
        )
    pids: dict[int, int | None] = {}  # each worker: pid -> start time (its identity)

    def under_way() -> bool:
        # Inside the all-or-nothing block, past forking (the signal caught, not held), and
        # every worker past its start (the signal no longer held) and computing.
        if not any(work.glob(".out.partial-*")) or disposition(proc.pid, signum) != "caught":
            return False
        if workers == 1:
            return running(proc.pid)
        found = children(proc.pid)
        pids.update({p: started(p) for p in found if p not in pids})
        return len(found) >= workers and all(
            disposition(p, signum) not in (None, "blocked") and running(p) for p in found
        )

    try:
        wait_until(under_way, lambda: proc.poll() is None, "tsmc ended before its laws ran")
        taken = {disposition(p, signum) for p in pids}
        proc.send_signal(signum)
        proc.wait(timeout=600)  # (a hang guard: tsmc ends within seconds, its laws in hours)
        left = sorted(pid for pid, start in pids.items() if alive(pid, start))
        gone = all(ended(pid, start, guard=60) for pid, start in pids.items())
    finally:
        if proc.poll() is None or any(alive(pid, start) for pid, start in pids.items()):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)  # tsmc and whatever it left running
            proc.wait()
    err = log.read_text()
    assert proc.returncode == 128 + signum, err
    assert f"tsmc: stopped by {signal.Signals(signum).name}" in err.splitlines()
    assert "nothing written: out was not created" in err and "Traceback" not in err
    assert list(work.iterdir()) == []
    assert left == [] and gone, "worker processes outlived tsmc"
    assert taken <= {"default"}, "the workers took tsmc's own handler"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_python_drops_in_a_finalizer_still_stops_the_run(
    tmp_path, monkeypatch, capsys, signum
):
    """Issue 22: a SIGINT early in tsmc run (in its preflight) was ignored; the run completed.

    A law's first run compiles its step with numba, for seconds, and llvmlite frees its
    objects in ``__del__``: a KeyboardInterrupt raised there (by Python's handler, wherever
    the signal lands) is printed as "Exception ignored in ..." and dropped. tsmc now delivers
    such an interrupt again, once the finalizer is done. Here the handler raises inside a
    ``__del__``, and the preflight then waits for the interrupt that should follow.
    """
    import threading

    monkeypatch.chdir(tmp_path)

    def preflight_dropping_the_interrupt(sc, laws, rate, options):
        class Freed:
            def __del__(self):
                signal.getsignal(signum)(signum, None)  # the handler raises, in a finalizer

        Freed()  # (freed at once)
        threading.Event().wait(60)  # (a hang guard: the interrupt comes back within ms)

    monkeypatch.setattr(tsmc.cli.simulating, "preflight", preflight_dropping_the_interrupt)
    code, _, err = cli(["run", *QUICK, "--out", "out"], capsys)
    assert code == 128 + signum, err
    assert "Exception ignored" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_symlinked_urdf_keeps_its_own_folders_for_its_packages(tmp_path):
    """Review of issue 22: --robot resolved a symlink, losing the folders that hold its packages."""
    from robots import UNIT
    from tsmc.cli import arguments

    (tmp_path / "gen").mkdir()
    (tmp_path / "gen" / "arm.urdf").write_text(UNIT)
    link = tmp_path / "src" / "pkg" / "urdf" / "arm.urdf"
    link.parent.mkdir(parents=True)
    link.symlink_to(tmp_path / "gen" / "arm.urdf")
    assert arguments.robot(str(link)) == str(link)
    assert str(tmp_path / "src") in tsmc.load_robot(arguments.robot(str(link))).package_dirs
