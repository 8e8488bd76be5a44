"""Task-space runs (issue 27, part 3): scenarios, simulate, metrics in m and rad, the CLI.

panda-cartesian tracks within the issue's bounds; frame_tracking makes a task any arm follows
(a planar one on its plane's axes); the recorded error is the frame's against the reference,
recomputed here from q; results keep their task through a file; the command line runs
``--frame`` and records it; bad input names itself.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsmc
from tsmc import InvalidInputError, simulate
from tsmc.cli import main
from tsmc.simulation import metrics


@pytest.fixture(scope="module")
def cartesian() -> tsmc.Scenario:
    return tsmc.scenario("panda-cartesian").with_options(duration=4.0)


@pytest.mark.filterwarnings("ignore:barrier. .s. reached eps")  # (TDE's residual: a few)
@pytest.mark.parametrize("law", ["theorem2", "barrier"])
def test_panda_cartesian_tracks_within_the_issues_bounds(cartesian, law):
    result = simulate(cartesian, law)
    assert result.ok and result.task == {"frame": "panda_hand_tcp", "kind": "pose", "axes": None}
    assert result.output_names == ("x", "y", "z", "rx", "ry", "rz")
    assert result.output_units == ("m",) * 3 + ("rad",) * 3
    assert result.path_error() < 1e-5  # measured 3.9e-7 m (theorem2), 5.0e-6 (barrier)
    assert result.orientation_error() < 1e-4  # 4.5e-6 rad, 5.6e-5
    assert result.hf_fraction_worst() < 1e-3
    assert result.within_limits


def test_limits_hold_the_joint_torques_and_the_tool_still_tracks(cartesian):
    limit = np.array([87.0, 87.0, 30.0, 87.0, 12.0, 12.0, 12.0])  # joint 3 binds at the start
    sc = cartesian.with_options(torque_limit=True)
    saturated = simulate(sc, "theorem2", saturate=True, effort_limit=limit)
    assert saturated.ok and saturated.within_limits
    assert np.all(np.abs(saturated.u) <= limit + 1e-9)  # commanded, not only applied
    assert np.abs(saturated.u[:, 2]).max() == pytest.approx(30.0)  # (it did bind)
    rated = simulate(sc, "theorem2", rate_limit=1000.0)
    assert np.abs(np.diff(rated.u, axis=0)).max() <= 1000.0 * 1e-3 * (1 + 1e-9)
    for result in (saturated, rated):  # no windup: the same accuracy once past the start
        assert result.path_error() < 1e-5 and result.orientation_error() < 1e-4


def test_a_delayed_drive_is_predicted_over_the_task_accelerations_in_flight(cartesian):
    sc = cartesian.with_options(delay=1)
    told = simulate(sc, "theorem2", delay=1)
    untold = simulate(sc, "theorem2")
    assert told.path_error() < 1e-5 and told.orientation_error() < 1e-4  # 1.9e-6 m, 2.2e-5 rad
    assert told.hf_fraction_worst() < 1e-3
    assert untold.path_error() > 100 * told.path_error()  # 6.4e-4 m, chattering (HF 1)


def test_the_recorded_error_is_the_frames_against_the_reference(cartesian):
    result = simulate(cartesian.with_options(duration=0.5), "theorem2")
    task = tsmc.FrameTask(cartesian.robot, "panda_hand_tcp", kind="pose")
    for k in range(0, len(result.t), 50):
        target, velocity, _ = cartesian.reference(result.t[k])
        np.testing.assert_allclose(result.e[k], task.error(result.q[k], target), atol=1e-12)
        np.testing.assert_allclose(result.dqd[k], velocity, atol=0)
    position = np.linalg.norm(result.e[result.t >= 0.2][:, :3], axis=1).max()
    assert result.path_error(window_start=0.2) == pytest.approx(position, rel=1e-12)


def test_a_task_result_keeps_its_task_through_a_file(cartesian, tmp_path):
    result = simulate(cartesian.with_options(duration=0.2), "theorem2")
    loaded = tsmc.SimulationResult.from_npz(result.to_npz(tmp_path / "run"))
    assert loaded.task == result.task and loaded.output_units == result.output_units
    np.testing.assert_array_equal(loaded.e, result.e)
    assert loaded.path_error(0.0) == result.path_error(0.0)


@pytest.mark.parametrize(
    ("robot", "kind", "axes"),
    [("ur5", "pose", None), ("kinova", "position", None), ("mobayen2021_3dof", "position", "xz")],
)
def test_frame_tracking_makes_a_task_the_arm_follows(robot, kind, axes):
    sc = tsmc.frame_tracking(robot, kind=kind).with_options(duration=3.0)
    assert sc.task_axes == axes and "σ_min" in sc.description
    result = simulate(sc, "theorem2")
    assert result.ok and result.path_error() < 1e-4  # measured 1e-8 (ur5) to 1.3e-6 (3-DOF)
    if axes:
        assert result.output_names == ("x", "z")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: tsmc.frame_tracking("mobayen2021_3dof", kind="pose"),
         r"^kind: a pose has 6 coordinates and mobayen2021_3dof 3 DoFs"),
        (lambda: tsmc.frame_tracking("ur5", radius=-0.1), r"^radius: expected a number > 0"),
        (lambda: tsmc.frame_tracking("ur5", "elbow"), r"^frame: ur5 has no frame 'elbow'"),
        (lambda: tsmc.frame_tracking("ur5", kind="orientation"), r"^kind: expected 'position'"),
    ],
)  # fmt: skip
def test_bad_frame_tracking_arguments_name_themselves(call, message):
    with pytest.raises(InvalidInputError, match=message):
        call()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda sc: {"reference": tsmc.robot_tracking(sc.robot).reference},
         r"^reference: a task scenario \(frame='panda_hand_tcp'\) takes t -> \(x_d, dx_d, "
         r"ddx_d\) with x_d a pose"),
        (lambda sc: {"reference": lambda t: (sc.reference(t)[0], [0, 0, 0], [0, 0, 0])},
         r"^reference: a task scenario's velocity and acceleration have 6 coordinates"),
        (lambda sc: {"task_kind": "orientation"}, r"^task_kind: expected 'position' or 'pose'"),
        (lambda sc: {"task_axes": "xw"}, r"^task_axes: expected distinct letters of 'xyz'"),
        (lambda sc: {"frame": "hand"}, r"^frame: panda has no frame 'hand'; its links: "),
    ],
)  # fmt: skip
def test_a_bad_task_scenario_is_an_error_before_the_run(cartesian, change, message):
    with pytest.raises(InvalidInputError, match=message):
        simulate(cartesian.with_options(duration=0.05, **change(cartesian)), "theorem2")


def test_a_task_scenario_drives_every_joint(cartesian):
    sc = cartesian.with_options(actuated=("panda_joint1",), outputs=("panda_joint1",))
    with pytest.raises(InvalidInputError, match=r"^actuated: a task scenario \(frame=\)"):
        simulate(sc, "theorem2")


def test_an_input_that_varies_by_rounding_alone_has_no_hf_fraction():
    t = np.arange(2000) * 1e-3
    moving = 20.0 * np.sin(2 * np.pi * t)
    still = 1e-13 * (-1.0) ** np.arange(2000)  # an unloaded wrist's torque: rounding
    hf = metrics.hf_fraction(t, np.column_stack([moving, still]))
    assert hf[0] < 1e-6 and np.isnan(hf[1])


def test_the_command_line_runs_a_frame_task_and_records_it(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", "--robot", "ur5", "--frame", "tool", "--task-kind", "pose", "--law",
            "theorem2", "--duration", "0.3", "--no-snapshot", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "worst coordinate of tool0's pose: m for x, y, z, rad for rx, ry, rz" in printed
    metrics_json = json.loads((out / "metrics.json").read_text())
    assert metrics_json["task"] == {"frame": "tool0", "kind": "pose", "axes": None}
    assert metrics_json["units"]["path_error"] == "m"
    assert metrics_json["laws"]["theorem2"]["path_error"] is not None
    assert (out / "figures" / "theorem2_path.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--frame", "tool"], "--frame: only with --robot"),
        (["run", "--robot", "ur5", "--task-kind", "pose"], "--task-kind: only with --frame"),
    ],
)
def test_frame_options_out_of_place_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_a_task_runs_replay_traces_the_target(cartesian, tmp_path):
    pytest.importorskip("meshcat")
    from tsmc.views.snapshot import write_snapshot

    result = simulate(cartesian.with_options(duration=0.3), "theorem2")
    page = write_snapshot(result, tmp_path / "replay.html", geometry="skeleton")
    assert page.stat().st_size > 10_000


# --- on encoders alone ------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore:barrier. .s. reached eps")  # (TDE's, chattering)
def test_on_17_bit_encoders_the_joint_eso_tracks_where_tde_chatters(cartesian):
    """Positions on a 17-bit grid, the velocity by difference (0.048 rad/s a count at 1 kHz)."""
    from tsmc.simulation.scenarios import ENCODER_17_BIT

    sc = cartesian.with_options(encoder_resolution=ENCODER_17_BIT, velocity="difference")
    eso = simulate(sc, "barrier", estimator="eso", eso_bandwidth=60.0)
    tde = simulate(sc, "barrier", estimator="tde")
    assert eso.ok and eso.path_error() < 1e-4  # measured 6.1e-5 m
    assert eso.orientation_error() < 1e-3  # 3.7e-4 rad
    assert eso.hf_fraction_worst() < 0.05  # 0.011
    assert tde.path_error() > 10 * eso.path_error()  # 1.2e-3 m
    assert tde.hf_fraction_worst() > 0.9  # (chattering: 1.0)


@pytest.mark.parametrize(
    ("changes", "options"),
    [
        ({"delay": 1}, {"delay": 1}),
        ({"torque_limit": True}, {"saturate": True, "effort_limit": [87, 87, 30, 87, 12, 12, 12]}),
        ({"torque_limit": True}, {"rate_limit": 1000.0}),
    ],
)  # fmt: skip
def test_the_joint_eso_keeps_track_under_a_delay_and_the_limits(cartesian, changes, options):
    result = simulate(cartesian.with_options(**changes), "theorem2", estimator="eso", **options)
    assert result.ok and result.within_limits
    assert result.path_error() < 1e-5  # measured 5.4e-6 m (delay), 3.3e-6 (limits)
    assert result.orientation_error() < 1e-4  # 3.3e-5 rad, 2.2e-5
    assert result.hf_fraction_worst() < 1e-3
