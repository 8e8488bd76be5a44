"""tsmc.plots: what each figure draws — units, scales, bands, limits, window, verdicts."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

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


def panels(fig, kind: str) -> list:
    """The panels of one kind (``q``, ``error``, ``whole``, ``window``, ``spectrum``), by gid."""
    return [ax for ax in fig.axes if (ax.get_gid() or "").startswith(f"{kind}:")]


def panel(fig, kind: str, name: str):
    (ax,) = [ax for ax in fig.axes if ax.get_gid() == f"{kind}:{name}"]
    return ax


def vertical_lines(ax) -> list[float]:
    """The x of every vertical line across an axes (axvline: y from 0 to 1 in axes units)."""
    return [
        line.get_xdata()[0]
        for line in ax.get_lines()
        if list(line.get_ydata()) == [0, 1] and line.get_xdata()[0] == line.get_xdata()[1]
    ]


# --- units ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("plot", "kind", "revolute", "prismatic", "x_label"),
    [
        (plots.plot_tracking, "q", "q [rad]", "q [m]", None),  # (its error is below it)
        (plots.plot_tracking, "error", "|e| [rad]", "|e| [m]", "time [s]"),
        (plots.plot_sliding, None, "s [rad/s]", "s [m/s]", "time [s]"),
        (plots.plot_adaptation, None, "D̂ [rad/s²]", "D̂ [m/s²]", "time [s]"),
        (plots.plot_control, "whole", "u [N m]", "u [N]", "time [s]"),
        (plots.plot_control, "spectrum", "|U(f)| [N m]", "|U(f)| [N]", "frequency [Hz]"),
    ],
)
def test_every_axis_is_labelled_with_its_joints_unit(
    barrier_run, xy_run, plot, kind, revolute, prismatic, x_label
):
    assert xy_run.output_units == ("m", "m") and xy_run.input_units == ("N", "N")
    for result, label in ((barrier_run, revolute), (xy_run, prismatic)):
        fig = plot(result)
        axes = fig.axes if kind is None else panels(fig, kind)
        assert len(axes) == len(result.output_names)
        assert [ax.get_ylabel() for ax in axes] == [label] * len(axes)
        if x_label is not None:
            assert axes[-1].get_xlabel().startswith(x_label)


def test_panda_fingers_are_metres_and_newtons_and_the_arm_radians_and_newton_metres():
    result = simulate(scenario("panda-tracking"), "computed_torque", duration=0.05)
    tracking = plots.plot_tracking(result)
    control = plots.plot_control(result)
    assert [ax.get_ylabel() for ax in panels(tracking, "q")] == ["q [rad]"] * 7 + ["q [m]"] * 2
    assert [ax.get_ylabel() for ax in panels(tracking, "error")] == (
        ["|e| [rad]"] * 7 + ["|e| [m]"] * 2
    )
    assert [ax.get_ylabel() for ax in panels(control, "whole")] == ["u [N m]"] * 7 + ["u [N]"] * 2


def test_long_joint_names_are_row_titles_and_no_label_runs_into_another(barrier_run):
    """A joint's name was part of its y label: the panda's long names overlapped."""
    long_names = tuple(f"a_rather_long_joint_name_number_{i}" for i in range(3))
    result = dataclasses.replace(barrier_run, output_names=long_names, input_names=long_names)
    for plot in (plots.plot_tracking, plots.plot_sliding, plots.plot_control):
        fig = plot(result)
        FigureCanvasAgg(fig).draw()
        renderer = fig.canvas.get_renderer()
        first_column = [ax for ax in fig.axes if ax.get_subplotspec().colspan.start == 0]
        titled = [ax.get_title(loc="left") for ax in first_column if ax.get_title(loc="left")]
        assert titled == list(long_names)
        for ax in fig.axes:  # a row's name and a column's heading
            titles = [
                child.get_window_extent(renderer)
                for child in ax.get_children()
                if isinstance(child, Text)
                and child.get_text()
                and child.get_text() in (ax.get_title(loc="left"), ax.get_title(loc="right"))
            ]
            for a, b in itertools.combinations(titles, 2):
                assert not a.overlaps(b)
        for column in range(fig.axes[0].get_gridspec().ncols):
            axes = [ax for ax in fig.axes if ax.get_subplotspec().colspan.start == column]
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
    x_axis, y_axis = panels(plots.plot_control(xy_run), "whole")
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
    ("plot", "kinds"),
    [
        (plots.plot_tracking, ("q", "error")),
        (plots.plot_sliding, None),
        (plots.plot_control, ("whole",)),  # the window's panel starts at it
        (plots.plot_adaptation, None),
    ],
)
def test_every_time_axis_shades_the_time_before_the_metric_window(barrier_run, plot, kinds):
    fig = plot(barrier_run)
    axes = fig.axes if kinds is None else [ax for kind in kinds for ax in panels(fig, kind)]
    assert len(axes) == len(barrier_run.output_names) * (1 if kinds is None else len(kinds))
    for ax in axes:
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
    assert barrier_run.verdict_text() in " ".join(title.split())  # (wrapped to the width)


def test_title_of_a_diverged_run_says_where(smc_run):
    diverged = dataclasses.replace(
        smc_run, status="diverged", message="diverged at t = 1.2 s: joint 'joint2'"
    )
    title = " ".join(suptitle(plots.plot_tracking(diverged)).split())
    assert "diverged: diverged at t = 1.2 s: joint 'joint2'" in title


def test_a_long_title_is_wrapped_and_no_text_runs_off_the_figure(smc_run):
    """A verdict that grows (chattering, limits, guard events, a message) ran off the figure."""
    message = "diverged at t = 1.2 s: " + ", ".join(
        f"joint{i} faster than 100 rad/s" for i in range(6)
    )
    early = simulate(scenario("paper-3dof"), "smc", duration=0.3)  # no sample in the window
    runs = [dataclasses.replace(r, status="diverged", message=message) for r in (smc_run, early)]
    for diverged, plot in itertools.product(
        runs, (plots.plot_tracking, plots.plot_sliding, plots.plot_control)
    ):
        fig = plot(diverged)
        FigureCanvasAgg(fig).draw()
        renderer = fig.canvas.get_renderer()
        assert message in " ".join(fig.get_suptitle().split())
        page = fig.bbox.padded(1.0)  # [px] (a pixel of rounding)
        # what is drawn: each axes with its labels, titles and texts, the legend, the title
        drawn = [
            (ax.get_gid() or ax.get_title(loc="left"), ax.get_tightbbox(renderer))
            for ax in fig.axes
        ]
        drawn += [("legend", legend.get_window_extent(renderer)) for legend in fig.legends]
        drawn += [(text.get_text(), text.get_window_extent(renderer)) for text in fig.texts]
        for what, box in drawn:
            inside = page.x0 <= box.x0 and box.x1 <= page.x1
            assert inside and page.y0 <= box.y0 and box.y1 <= page.y1, what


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
        # x: the HF fraction of the worst joint, as the table gives it
        assert x == pytest.approx(max(np.max(result.hf_fraction()), plots.HF_FLOOR))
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


# --- what the full-scale panels hide: the error, the steady state, the spectrum, the clipping


def test_tracking_draws_each_outputs_error_on_a_log_scale_with_the_tolerance(barrier_run, xy_run):
    """Full-scale q over q_d hid an error of mrad: each output's |e| is drawn below it."""
    for result in (barrier_run, xy_run):
        fig = plots.plot_tracking(result)
        for i, name in enumerate(result.output_names):
            q_axis, error_axis = panel(fig, "q", name), panel(fig, "error", name)
            # the full-scale panel stays: q over q_d
            j = result.output_q_indices[i]
            q_lines = {line.get_label(): line.get_ydata() for line in q_axis.get_lines()}
            np.testing.assert_array_equal(q_lines["actual"], result.q[:, j])
            np.testing.assert_array_equal(q_lines["reference"], result.qd[:, j])
            # below it, |e| on a log scale against the tracking tolerance
            assert error_axis.get_yscale() == "log"
            assert horizontal_lines(error_axis) == [result.tracking_tol]
            (error,) = [line for line in error_axis.get_lines() if len(line.get_xdata()) > 2]
            np.testing.assert_allclose(error.get_ydata(), np.maximum(np.abs(result.e[:, i]), 1e-15))
            low, high = error_axis.get_ylim()
            window = np.abs(result.e[result.t >= result.window_start, i])
            assert low < np.percentile(window, 50) and high > result.tracking_tol


def test_control_zooms_on_the_metric_window_with_the_windows_y_range(barrier_run):
    """The initial spike set the scale of u: the steady state's chattering was a smear."""
    fig = plots.plot_control(barrier_run)
    inside = barrier_run.t >= barrier_run.window_start
    for i, name in enumerate(barrier_run.input_names):
        ax = panel(fig, "window", name)
        u_window = barrier_run.u[inside, i]
        assert ax.get_xlim()[0] == barrier_run.window_start
        low, high = ax.get_ylim()
        assert low <= u_window.min() and high >= u_window.max()
        # set by the window: a margin of its range, not the transient's peak
        assert high - low < 1.2 * np.ptp(u_window)
        assert np.abs(barrier_run.u[:, i]).max() > max(abs(low), abs(high))
        (line,) = ax.get_lines()
        np.testing.assert_array_equal(line.get_ydata(), u_window)


@pytest.fixture(scope="module")
def clipped_run():
    """The xy robot, its plant clipping x at 3 N (y has no limit): 0.4 s, 400 samples."""
    sc = robot_tracking(robot("xy")).with_options(torque_limit=True)
    return dataclasses.replace(simulate(sc, "computed_torque", duration=0.4), window_start=0.2)


def test_control_draws_the_applied_torque_where_the_plant_clipped_it(clipped_run, smc_run):
    assert np.abs(clipped_run.u[:, 0]).max() > 3.0  # x asked for more than its limit
    assert np.abs(clipped_run.tau[:, 0]).max() == pytest.approx(3.0)
    np.testing.assert_array_equal(clipped_run.tau[:, 1], clipped_run.u[:, 1])  # y: no limit
    fig = plots.plot_control(clipped_run)
    for i, name in enumerate(clipped_run.input_names):
        applied = [
            line
            for line in panel(fig, "whole", name).get_lines()
            if line.get_label().startswith("applied")
        ]
        if i == 0:
            (line,) = applied
            np.testing.assert_array_equal(line.get_ydata(), clipped_run.tau[:, 0])
            assert "clips" in line.get_label()
        else:
            assert applied == []  # where u is what the plant applied, one line
    # the window's panel shows both too
    assert len(panel(fig, "window", "x").get_lines()) >= 2
    # no clipping, no applied line
    np.testing.assert_array_equal(smc_run.tau, smc_run.u)
    for ax in panels(plots.plot_control(smc_run), "whole"):
        assert not [line for line in ax.get_lines() if line.get_label().startswith("applied")]


def sines(result, amplitudes: dict[float, float]):
    """``result`` with every input's u a sum of sines: frequency [Hz] -> amplitude."""
    u = sum(a * np.sin(2 * np.pi * f * result.t) for f, a in amplitudes.items())
    return dataclasses.replace(result, u=np.repeat(u[:, None], result.u.shape[1], axis=1))


def test_control_draws_the_spectrum_of_u_with_the_hf_cutoff(clipped_run):
    """The spectrum over the window, log scale, the 50 Hz cutoff of the HF fraction marked."""
    result = sines(clipped_run, {20.0: 2.0, 200.0: 0.5})  # 200 samples in the window: 0.2 s
    fig = plots.plot_control(result)
    for i, name in enumerate(result.input_names):
        ax = panel(fig, "spectrum", name)
        assert ax.get_yscale() == "log"
        assert vertical_lines(ax) == [50.0]
        assert f"HF fraction {result.hf_fraction()[i]:.2g}" in ax.get_title(loc="left")
        assert "50 Hz" in ax.get_title(loc="left")
        (line,) = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
        f, amplitude = line.get_xdata(), line.get_ydata()
        # each sine peaks at its frequency, at about its amplitude (Hann: within a bin)
        for frequency, a in ((20.0, 2.0), (200.0, 0.5)):
            near = np.abs(f - frequency) <= 5.0
            assert amplitude[near].max() == pytest.approx(a, rel=0.05)
        # the HF fraction is this spectrum's energy above 50 Hz
        power = amplitude**2
        assert power[f > 50].sum() / power.sum() == pytest.approx(result.hf_fraction()[i], rel=1e-6)


# --- the comparison's labels: measured on the drawn figure ------------------------------------

_CLUSTER_LAWS = (
    "continuous", "theorem1", "theorem2", "theorem2_printed", "barrier",
    "barrier_tsmc", "computed_torque", "smc", "boundary_layer", "super_twisting",
)  # fmt: skip


def at_point(result, hf: float, error: float):
    """``result`` moved to (HF fraction, max |e|) of the comparison: u a slow and a fast sine."""
    fast = np.sqrt(hf / (1 - hf))  # energy fast / (slow + fast) = hf
    u = np.sin(2 * np.pi * 4 * result.t) + fast * np.sin(2 * np.pi * 200 * result.t)
    return dataclasses.replace(
        result, e=np.full_like(result.e, error), u=np.repeat(u[:, None], result.u.shape[1], axis=1)
    )


_LAYOUTS = {
    # the default run's points (`tsmc run`, paper-3dof): four laws within 15 pt
    "default run": {
        "continuous": (0.0733, 0.00861),
        "theorem1": (0.969, 0.00243),
        "theorem2": (0.0922, 0.00805),
        "theorem2_printed": (0.0645, 0.00804),
        "barrier": (5.67e-06, 0.0237),
        "barrier_tsmc": (0.0715, 0.00793),
        "computed_torque": (2.18e-06, 0.281),
        "smc": (0.911, 0.00241),
        "boundary_layer": (2.9e-06, 0.00397),
        "super_twisting": (9.39e-05, 0.00992),
    },
    "ten near": {
        law: (0.07 * (1 + 0.05 * k), 0.008 * (1 + 0.03 * (k % 3)))
        for k, law in enumerate(_CLUSTER_LAWS)
    },
    "ten at one point": {law: (0.07, 0.008) for law in _CLUSTER_LAWS},
}


@pytest.mark.parametrize("layout", list(_LAYOUTS))
def test_comparison_labels_cover_no_label_point_or_line_as_drawn(smc_run, layout):
    """The labels collided: placed on estimated sizes, leader lines ignored.

    Measured on the drawn figure: no two texts overlap; no law's name comes within 2 pt of a
    marker or the tolerance's line; no leader line crosses another text; all in the axes.
    """
    results = {law: at_point(smc_run, *point) for law, point in _LAYOUTS[layout].items()}
    fig = plots.plot_comparison(results)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    (ax,) = fig.axes
    frame = ax.get_window_extent(renderer)
    # the text's own box (an annotation's window extent includes its leader line)
    texts = {text.get_text(): Text.get_window_extent(text, renderer) for text in ax.texts}
    assert set(results) < set(texts)
    for (a, box_a), (b, box_b) in itertools.combinations(texts.items(), 2):
        assert not box_a.overlaps(box_b), (a, b)
    lines = [line.get_window_extent(renderer) for line in ax.get_lines()]  # markers, tolerance
    margin = 2 * fig.dpi / 72
    for law in results:
        box = texts[law]
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 <= frame.y1
        assert not any(box.padded(margin).overlaps(line) for line in lines), law
    for text in ax.texts:
        if getattr(text, "arrow_patch", None) is None:
            continue
        leader = text.arrow_patch.get_path().transformed(text.arrow_patch.get_transform())
        for other, box in texts.items():
            if other != text.get_text():
                assert not leader.intersects_bbox(box, filled=False), (text.get_text(), other)


def test_the_error_panels_show_the_tolerance_of_a_run_that_never_comes_near_it(smc_run):
    """Review of issue 22: the log axis started at a third of the smallest |e|, above it."""
    far = dataclasses.replace(smc_run, tracking_tol=1e-6)
    fig = plots.plot_tracking(far)
    FigureCanvasAgg(fig).draw()
    for ax in panels(fig, "error"):
        assert ax.get_ylim()[0] <= 1e-6 <= ax.get_ylim()[1]
