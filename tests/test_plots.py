"""tsmc.plots: what each figure draws — units, scales, bands, limits, window, verdicts."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

import tsmc
from robots import robot
from tsmc import plots, scenario, simulate
from tsmc.scenarios import robot_tracking
from tsmc.views.labels import _label_box, _overlap, _place_labels


@pytest.fixture(scope="module")
def barrier_run():
    """Example 1 under the barrier law, past the metric window (2 s): ε = 0.2, not rated."""
    return simulate(scenario("paper-3dof"), "barrier", duration=2.5)


@pytest.fixture(scope="module")
def smc_run():
    """Example 1 under the first-order SMC baseline: no adaptation, no barrier."""
    return simulate(scenario("paper-3dof"), "smc", duration=2.5)


@pytest.fixture(scope="module")
def xy_run():
    """Two prismatic joints, x with a rated 3 N effort limit and y without one."""
    return simulate(robot_tracking(robot("xy")), "barrier", duration=2.5)


def horizontal_lines(ax) -> list[float]:
    """The y of every horizontal line across an axes (axhline: x from 0 to 1 in axes units)."""
    return [
        line.get_ydata()[0]
        for line in ax.get_lines()
        if list(line.get_xdata()) == [0, 1] and line.get_ydata()[0] == line.get_ydata()[1]
    ]


def suptitle(fig) -> str:
    return fig.get_suptitle()


# --- units ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("plot", "revolute", "prismatic"),
    [
        (plots.plot_tracking, "q [rad]", "q [m]"),
        (plots.plot_sliding, "s [rad/s]", "s [m/s]"),
        (plots.plot_adaptation, "D̂ [rad/s²]", "D̂ [m/s²]"),
        (plots.plot_control, "u [N m]", "u [N]"),
    ],
)
def test_every_axis_is_labelled_with_its_joints_unit(
    barrier_run, xy_run, plot, revolute, prismatic
):
    assert xy_run.output_units == ("m", "m") and xy_run.input_units == ("N", "N")
    for result, label in ((barrier_run, revolute), (xy_run, prismatic)):
        fig = plot(result)
        axes = [ax for ax in fig.axes if ax.get_ylabel()]
        assert [ax.get_ylabel() for ax in axes] == [label] * len(axes)
        assert axes[-1].get_xlabel() == "time [s]"


def test_panda_fingers_are_metres_and_newtons_and_the_arm_radians_and_newton_metres():
    result = simulate(scenario("panda-tracking"), "computed_torque", duration=0.05)
    tracking = [ax.get_ylabel() for ax in plots.plot_tracking(result).axes]
    control = [ax.get_ylabel() for ax in plots.plot_control(result).axes]
    assert tracking == ["q [rad]"] * 7 + ["q [m]"] * 2
    assert control == ["u [N m]"] * 7 + ["u [N]"] * 2


def test_long_joint_names_are_row_titles_and_no_label_runs_into_another(barrier_run):
    """A joint's name was part of its y label: the panda's long names overlapped."""
    long_names = tuple(f"a_rather_long_joint_name_number_{i}" for i in range(3))
    result = dataclasses.replace(barrier_run, output_names=long_names, input_names=long_names)
    for plot in (plots.plot_tracking, plots.plot_sliding, plots.plot_control):
        fig = plot(result)
        FigureCanvasAgg(fig).draw()
        renderer = fig.canvas.get_renderer()
        axes = fig.axes
        assert [ax.get_title(loc="left") for ax in axes] == list(long_names)
        boxes = [ax.yaxis.label.get_window_extent(renderer) for ax in axes]
        for ax, box in zip(axes, boxes, strict=True):
            assert box.height <= ax.get_window_extent(renderer).height
        for upper, lower in itertools.pairwise(boxes):
            assert not upper.overlaps(lower)


# --- the sliding variables ------------------------------------------------------------------


def test_sliding_variables_are_on_a_symmetric_log_scale(barrier_run, smc_run):
    for result in (barrier_run, smc_run):
        for ax in plots.plot_sliding(result).axes:
            assert ax.get_yscale() == "symlog"
            linthresh = ax.yaxis.get_transform().linthresh
            # linear only within a decade below the typical |s| of the window
            assert 0 < linthresh <= np.percentile(np.abs(result.s[result.t >= 2.0]), 50)


def test_barrier_laws_show_their_band_at_plus_and_minus_epsilon(barrier_run):
    eps = barrier_run.gains["eps"]
    assert eps == 0.2
    for ax in plots.plot_sliding(barrier_run).axes:
        lines = horizontal_lines(ax)
        assert eps in lines and -eps in lines
        # the band is on the logarithmic part of the axis
        assert ax.yaxis.get_transform().linthresh <= eps / 10


def test_per_joint_epsilon_gives_each_row_its_band():
    result = simulate(scenario("paper-3dof"), "barrier_tsmc", duration=0.3, eps=[0.1, 0.2, 0.4])
    for ax, eps in zip(plots.plot_sliding(result).axes, [0.1, 0.2, 0.4], strict=True):
        assert {eps, -eps} <= set(horizontal_lines(ax))


def test_laws_without_a_barrier_have_no_band(smc_run):
    for ax in plots.plot_sliding(smc_run).axes:
        assert horizontal_lines(ax) == [0.0]  # only the zero line


# --- control inputs and their limits --------------------------------------------------------


def test_control_draws_the_rated_effort_limit_where_there_is_one(xy_run):
    assert xy_run.input_limit == (3.0, np.inf)
    x_axis, y_axis = plots.plot_control(xy_run).axes
    assert sorted(horizontal_lines(x_axis)) == [-3.0, 3.0]
    low, high = x_axis.get_ylim()
    assert low < -3.0 and high > 3.0  # the limits are in view
    assert horizontal_lines(y_axis) == []  # y has no limit


def test_control_draws_no_limit_where_the_scenario_rates_none(barrier_run):
    assert barrier_run.input_limit == ()  # the paper's URDF limits are placeholders
    for ax in plots.plot_control(barrier_run).axes:
        assert horizontal_lines(ax) == []


# --- the metric window, the verdict ---------------------------------------------------------


@pytest.mark.parametrize(
    "plot", [plots.plot_tracking, plots.plot_sliding, plots.plot_control, plots.plot_adaptation]
)
def test_every_time_axis_shades_the_time_before_the_metric_window(barrier_run, plot):
    for ax in plot(barrier_run).axes:
        spans = [p for p in ax.patches if "metric window" in p.get_label()]
        assert len(spans) == 1
        span = spans[0]
        assert span.get_x() == pytest.approx(0.0)
        assert span.get_x() + span.get_width() == pytest.approx(2.0)


@pytest.mark.parametrize(
    "plot", [plots.plot_tracking, plots.plot_sliding, plots.plot_control, plots.plot_adaptation]
)
def test_titles_show_the_verdict(barrier_run, plot):
    title = suptitle(plot(barrier_run))
    assert barrier_run.verdict == "not tracking"
    assert title.startswith("paper-3dof, barrier: ")
    assert barrier_run.verdict_text() in title


def test_title_of_a_diverged_run_says_where(smc_run):
    diverged = dataclasses.replace(
        smc_run, status="diverged", message="diverged at t = 1.2 s: joint 'joint2'"
    )
    assert "diverged: diverged at t = 1.2 s: joint 'joint2'" in suptitle(
        plots.plot_tracking(diverged)
    )


# --- no placeholder figures -----------------------------------------------------------------


def test_save_figures_writes_no_adaptation_figure_for_a_law_without_adaptation(
    barrier_run, smc_run, tmp_path
):
    assert smc_run.dhat is None
    names = {p.name for p in plots.save_figures(smc_run, tmp_path, "smc")}
    assert names == {"smc_tracking.png", "smc_sliding.png", "smc_control.png"}
    names = {p.name for p in plots.save_figures(barrier_run, tmp_path, "barrier")}
    assert names == {f"barrier_{k}.png" for k in ("tracking", "sliding", "control", "adaptation")}
    assert {p.name for p in tmp_path.iterdir()} == {
        f"{law}_{k}.png" for law in ("smc", "barrier") for k in ("tracking", "sliding", "control")
    } | {"barrier_adaptation.png"}


def test_adaptation_plot_of_a_law_without_adaptation_is_an_error(smc_run):
    with pytest.raises(tsmc.InvalidInputError, match="'smc' has no adaptive gain"):
        plots.plot_adaptation(smc_run)


def test_adaptation_marks_each_joints_barrier_switch(barrier_run):
    for i, ax in enumerate(plots.plot_adaptation(barrier_run).axes):
        switch = barrier_run.t[np.argmax(barrier_run.switched[:, i])]
        vertical = [line.get_xdata()[0] for line in ax.get_lines() if "switch" in line.get_label()]
        assert vertical == [switch]


# --- the comparisons ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def several(barrier_run, smc_run):
    return {"barrier": barrier_run, "smc": smc_run}


def _points(ax) -> dict[str, tuple[float, float]]:
    """The labelled points of the scatter: law -> (x, y) of its annotation's point."""
    return {text.get_text(): text.xy for text in ax.texts if text.get_text() in ("barrier", "smc")}


def test_comparison_is_a_log_log_scatter_of_one_labelled_point_per_law(several):
    fig = plots.plot_comparison(several)
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    points = _points(ax)
    assert set(points) == set(several)
    for law, result in several.items():
        x, y = points[law]
        assert x == pytest.approx(max(np.mean(result.hf_fraction()), plots.HF_FLOOR))
        assert y == pytest.approx(np.max(result.max_error()))
        # the marker is there, at the label's point
        markers = [
            line.get_xydata()[0]
            for line in ax.get_lines()
            if len(line.get_xdata()) == 1 and line.get_marker() not in ("None", None)
        ]
        assert any(np.allclose(m, (x, y)) for m in markers)
    assert "[rad]" in ax.get_ylabel() and "t ≥ 2 s" in ax.get_ylabel()
    assert "HF fraction" in ax.get_xlabel()
    assert first_tolerance_line(ax) == several["barrier"].tracking_tol


def first_tolerance_line(ax) -> float:
    (y,) = horizontal_lines(ax)
    return y


def test_comparison_fills_tracking_laws_and_leaves_the_others_open(several):
    (ax,) = plots.plot_comparison(several).axes
    faces = {
        tuple(np.round(line.get_xydata()[0], 12)): line.get_markerfacecolor()
        for line in ax.get_lines()
        if len(line.get_xdata()) == 1
    }
    points = _points(ax)
    assert several["smc"].tracking and not several["barrier"].tracking
    assert faces[tuple(np.round(points["barrier"], 12))] == "white"
    assert faces[tuple(np.round(points["smc"], 12))] != "white"


def test_comparison_names_a_diverged_law_instead_of_drawing_it(several):
    diverged = dataclasses.replace(several["smc"], status="diverged")
    (ax,) = plots.plot_comparison({"barrier": several["barrier"], "smc": diverged}).axes
    assert set(_points(ax)) == {"barrier"}
    assert "smc (diverged)" in ax.get_title(loc="left")


def test_comparison_labels_do_not_overlap_even_when_points_coincide():
    points = [(100.0, 100.0)] * 4 + [(104.0, 101.0)]
    labels = ["theorem2", "theorem2_printed", "barrier_tsmc", "continuous", "smc"]
    offsets = _place_labels(points, labels, (500.0, 400.0))
    boxes = [
        _label_box(x, y, offset, 0.6 * 8 * len(label) + 2, 11)
        for (x, y), offset, label in zip(points, offsets, labels, strict=True)
    ]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not _overlap(a, b), (a, b)


def test_errors_has_one_log_panel_per_law_titled_by_its_verdict(several):
    fig = plots.plot_errors(several)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title(loc="left") for ax in panels] == ["barrier: not tracking", "smc: tracking"]
    for ax, result in zip(panels, several.values(), strict=True):
        assert ax.get_yscale() == "log"
        assert ax.get_xlabel() == "time [s]"
        assert result.tracking_tol in horizontal_lines(ax)
        lines = [line for line in ax.get_lines() if line.get_label().startswith("joint")]
        assert [line.get_label() for line in lines] == list(result.output_names)
        np.testing.assert_allclose(lines[1].get_ydata(), np.maximum(np.abs(result.e[:, 1]), 1e-15))
    assert panels[0].get_ylabel() == "|e| [rad]"


def test_save_comparison_writes_the_scatter_and_the_errors(several, tmp_path):
    paths = plots.save_comparison(several, tmp_path / "figures")
    assert [p.name for p in paths] == ["comparison.png", "comparison_errors.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
