"""Every script in examples/ runs and prints what its docstring promises (so none can rot)."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script: str, *args: str) -> str:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_every_example_is_covered_by_a_test():
    tested = {"quickstart.py", "paper_example1.py", "paper_example2.py", "realtime_loop.py"}
    tested |= {"reference_robots.py", "custom_law.py", "mujoco_plant.py", "encoders_only.py"}
    tested |= {"task_space.py", "tune_gains.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_reference_robots_example_prints_both_inertia_matrices():
    out = run("reference_robots.py")
    assert "Robot 'mobayen2021_3dof': nq=3, nv=3" in out
    assert "[[95.53 49.02 13.51]" in out  # b11, b12, b13 of Appendix 1 at q = 0
    assert "[[3.291 0.237]" in out  # A_p and C_p of eq. 42 at alpha = 0


def test_quickstart_prints_the_torques_quoted_in_the_readme():
    out = run("quickstart.py")
    readme = (EXAMPLES.parent / "README.md").read_text()
    line = next(x for x in out.splitlines() if x.startswith("tau [N m] ="))
    assert line in readme
    assert "panda: nq=9, nv=9, law=barrier" in out


def test_paper_example1_reports_every_paper_law_with_bounded_error(tmp_path):
    out = run("paper_example1.py", "--duration", "3", "--figures", str(tmp_path))
    rows = {line.split()[0]: line for line in out.splitlines() if line.split()}
    for law in ["continuous", "theorem1", "theorem2", "theorem2_printed", "barrier"]:
        assert float(rows[law].split()[1]) < 0.03, rows[law]
    assert len(list(tmp_path.glob("*.png"))) == 4


def test_paper_example2_reports_the_infeasible_case_and_tracks_the_variants():
    out = run("paper_example2.py", "--duration", "3")
    assert re.search(r"^paper-pendulum: diverged", out, re.M)
    assert re.search(r"^paper-pendulum-hanging: ok", out, re.M)
    assert re.search(r"^paper-pendulum-upright: ok", out, re.M)
    errors = [float(x) for x in re.findall(r"max \|alpha error\| after 2 s: ([0-9.]+)", out)]
    assert len(errors) == 2 and max(errors) < 0.05


@pytest.mark.parametrize("urdf", [None, "mobayen2021_3dof"])
def test_realtime_loop_runs_at_its_rate_and_tracks(urdf, tmp_path):
    """On the loop's own clock (--clock ticks), so that a busy machine changes nothing.

    Regression: on the wall clock, a busy 2-core machine made the loop miss ticks, and the
    heavy arm, integrated over the long late periods, was not tracked (max |e| 1.5 rad).
    """
    # The heavy 3-DOF arm starts 0.6 rad/s off its reference and saturates at first.
    seconds = 2.0 if urdf else 0.5
    args = ["--seconds", str(seconds), "--rate", "500", "--clock", "ticks"]
    if urdf:
        path = tmp_path / "arm.urdf"
        path.write_text((EXAMPLES.parent / "urdf" / f"{urdf}.urdf").read_text())
        args += ["--urdf", str(path)]
    out = run("realtime_loop.py", *args)
    assert f"{round(500 * seconds)} ticks in {seconds:g} s (target 500 Hz, ticks clock)" in out
    assert f"late ticks: 0 of {round(500 * seconds)}" in out
    # Measured 0.0014 rad (the arm) and 0.0004 rad (the default two-link URDF).
    assert float(re.search(r"max \|e\| over the last half: ([0-9.]+)", out).group(1)) < 0.05


def test_encoders_only_example_tracks_on_counts_alone_where_tde_chatters():
    out = run("encoders_only.py", "--seconds", "1")
    found = dict(
        (name, (float(e), float(tv)))
        for name, e, tv in re.findall(
            r"^(ESO|TDE) on .*max\|e\| over the last half: ([0-9.e+-]+) rad, torque TV "
            r"([0-9.e+-]+) N m/s", out, re.M
        )
    )  # fmt: skip
    assert set(found) == {"ESO", "TDE"}, out
    assert found["ESO"][0] < 2e-3  # measured 6.7e-4 rad over 2 s
    assert found["TDE"][1] > 20 * found["ESO"][1]  # its torque chatters (150x over 2 s)


def test_custom_law_example_runs_a_reaching_term_of_ones_own_compiled_and_tracks():
    out = run("custom_law.py")
    backend = "numba" if importlib.util.find_spec("numba") else "python"
    assert f"law 'tanh' on backend '{backend}'" in out
    found = re.findall(r"^(\S+)\s+(explicit|implicit)\s+ok: max\|e\| = ([0-9.]+) rad", out, re.M)
    rows = {(law, how): float(e) for law, how, e in found}
    assert set(rows) == {(law, how) for law in ("tanh", "boundary_layer")
                         for how in ("explicit", "implicit")}  # fmt: skip
    for how in ("explicit", "implicit"):
        # tanh(s/φ) < sat(s/φ) inside the layer: a little more error than the baseline
        assert rows["boundary_layer", how] < rows["tanh", how] < 2 * rows["boundary_layer", how]
    # Its own implicit root: 0.0072 rad measured (4.18 rad when a kernel without a root fell
    # into the sign law's root, before the pieces carried their kernels).
    assert rows["tanh", "implicit"] < 0.01


def test_realtime_loop_on_the_wall_clock_never_runs_ahead_of_its_rate():
    """Tick k waits until k / rate: at most rate * seconds ticks, however idle the machine.

    How many fewer, and how well it tracks, depends on how busy the machine is: not asserted.
    """
    for wait in ("sleep", "spin"):
        out = run("realtime_loop.py", "--seconds", "0.3", "--rate", "200", "--wait", wait)
        title = r"(\d+) ticks in 0.3 s \(target 200 Hz, wall clock\), waiting by (\w+)"
        found = re.search(title, out)
        ticks = int(found.group(1))
        assert 1 <= ticks <= 60 and found.group(2) == wait
        assert re.search(rf"late ticks: \d+ of {ticks}$", out, re.M)
        assert re.search(r"max \|e\| over the last half: [0-9.]+ rad", out)
        # What it measures, each on its own (issue 11): the call alone, the same call back to
        # back, the tick's whole work, the period.
        spread = r"median [0-9.]+ us, p99 [0-9.]+ us, max [0-9.]+ us$"
        assert re.search(r"^compute\(\) \((numba|python)\): " + spread, out, re.M)
        assert re.search(r"^compute\(\) in a tight loop: " + spread, out, re.M)
        assert re.search(r"^whole tick: " + spread, out, re.M)
        period = r"^period 5000 us: off by median [0-9.]+ us, max [0-9.]+ us$"
        assert ticks == 1 or re.search(period, out, re.M)


def test_mujoco_example_compares_the_engines_and_tracks_in_its_own_loop():
    pytest.importorskip("mujoco")  # the example runs on the optional extra pin-tsmc[mujoco]
    out = run("mujoco_plant.py")
    apart = float(re.search(r"engines apart by at most ([0-9.]+)% per joint", out).group(1))
    assert 0.0 < apart < 5.0  # issue 12's agreement on the paper's arm
    samples, error = re.search(
        r"panda in your own MuJoCo loop: (\d+) control samples in 2 s, max\|e\| over "
        r"\[1, 2\] s = ([0-9.e+-]+) rad",
        out,
    ).groups()
    assert int(samples) == 2001 and float(error) < 1e-3


def test_task_space_example_tracks_the_circle_within_the_bounds_it_promises():
    out = run("task_space.py", "--seconds", "3")
    position = float(re.search(r"position error\| over t >= 2 s: (\S+) m", out).group(1))
    orientation = float(re.search(r"orientation error\| over t >= 2 s: (\S+) rad", out).group(1))
    assert position < 1e-5 and orientation < 1e-4  # measured 7.0e-6 m, 2.6e-6 rad


def test_task_space_example_on_encoders_alone_tracks_within_its_looser_bounds():
    out = run("task_space.py", "--seconds", "3", "--encoders")
    position = float(re.search(r"position error\| over t >= 2 s: (\S+) m", out).group(1))
    orientation = float(re.search(r"orientation error\| over t >= 2 s: (\S+) rad", out).group(1))
    assert position < 1e-4 and orientation < 1e-3  # measured 2.3e-5 m, 8.1e-5 rad


def test_tune_gains_example_beats_the_chattering_defaults_on_held_out_draws():
    pytest.importorskip("optuna")
    pytest.importorskip("pyarrow")
    out = run("tune_gains.py", "--trials", "20", "--duration", "3")
    before = re.search(r"defaults: p95 max\|e\| (\S+) rad, p95 HF (\S+)", out)
    after = re.search(r"tuned: +p95 max\|e\| (\S+) rad, p95 HF (\S+)", out)
    assert float(before.group(2)) > 0.5  # the defaults chatter (measured 0.995)
    assert float(after.group(2)) < 0.1  # tuned under HF <= 0.05 (0.019 on the fresh draws)
    assert float(after.group(1)) < float(before.group(1))  # 8.9e-2 against 0.17 rad
    assert "tsmc.TSMCController(robot, 'theorem2', lam=" in out
