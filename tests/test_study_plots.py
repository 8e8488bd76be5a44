"""tsmc.plots, the figures of a study: what each draws, read back from its artists.

The tables are synthetic (the study itself is tested where it is built): three laws over a
2 × 3 grid of (eta, control_rate), four perturbation samples per cell, some runs failed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tsmc
from tsmc import plots

pd = pytest.importorskip("pandas")

LAWS = ("barrier", "smc", "super_twisting")
ETA = (0.1, 1.0)
RATE = (500.0, 1000.0, 2000.0)
SAMPLES = 4
PNG = b"\x89PNG\r\n\x1a\n"


def synthetic_runs(seed: int = 0, *, attrs: bool = True):
    """One row per run, like ``Study.runs``: errors spanning decades, a few failures.

    smc diverges in two runs and super_twisting errors in one; a failed run has no metrics
    (error) or finite but huge ones (diverged).
    """
    rng = np.random.default_rng(seed)
    rows = []
    for k, law in enumerate(LAWS):
        for eta in ETA:
            for rate in RATE:
                for sample in range(SAMPLES):
                    mass = 1.0 + 0.2 * rng.standard_normal()
                    error = 10.0 ** (-4 + k + np.log10(eta) - np.log10(rate / 500) + 0.3 * mass)
                    hf = 10.0 ** (-3 + k - 2 * rng.random())
                    rows.append(
                        {
                            "law": law,
                            "eta": eta,
                            "control_rate": rate,
                            "mass_scale": mass,
                            "sample": sample,
                            "seed": 100 + sample,
                            "status": "ok",
                            "message": "",
                            "verdict": "tracking" if error < 1e-2 else "not tracking",
                            "wall_time": 0.5,
                            "max_error": error,
                            "rms_error": error / 3,
                            "hf_fraction": hf,
                            "tv_per_s": 1e3 * hf,
                            "effort": 2.0,
                            "max_abs_u": 10.0,
                            "settle_time": 0.4,
                            "limit_ratio": 0.5,
                            "max_error.joint1": error,
                            "max_error.joint2": error / 2,
                        }
                    )
    frame = pd.DataFrame(rows)
    diverged = frame.index[(frame.law == "smc") & (frame.eta == 1.0) & (frame.control_rate == 500)]
    frame.loc[diverged[:2], ["status", "verdict", "max_error"]] = ["diverged", "diverged", 50.0]
    errored = frame.index[(frame.law == "super_twisting") & (frame.control_rate == 2000)][0]
    metrics = ["max_error", "rms_error", "hf_fraction", "tv_per_s", "effort", "max_abs_u"]
    frame.loc[errored, ["status", "verdict", "message"]] = ["error", None, "boom"]
    frame.loc[errored, metrics] = np.nan
    if attrs:
        frame.attrs["units"] = {"max_error": "rad", "control_rate": "Hz", "eta": "rad/s²"}
        frame.attrs["grid"] = ["eta", "control_rate"]
        frame.attrs["perturb"] = ["mass_scale"]
    return frame


@pytest.fixture(scope="module")
def runs():
    return synthetic_runs()


def by_gid(artists, prefix: str) -> dict[str, object]:
    """The artists whose gid starts with ``prefix``, by the rest of their gid."""
    return {
        a.get_gid()[len(prefix) :]: a for a in artists if (a.get_gid() or "").startswith(prefix)
    }


# --- the scatter ----------------------------------------------------------------------------


def test_scatter_draws_each_laws_ok_runs_at_their_values(runs):
    fig = plots.study_scatter(runs)
    (ax,) = fig.axes
    ok = by_gid(ax.collections, "ok:")
    assert set(ok) == set(LAWS)
    for law in LAWS:
        mine = runs[(runs.law == law) & (runs.status == "ok")]
        offsets = np.asarray(ok[law].get_offsets())
        assert len(offsets) == len(mine)
        expected = np.column_stack([mine.hf_fraction.clip(lower=plots.HF_FLOOR), mine.max_error])
        np.testing.assert_allclose(offsets, expected)


def test_scatter_shows_failed_runs_apart_and_counts_them_in_the_legend(runs):
    fig = plots.study_scatter(runs)
    (ax,) = fig.axes
    failed = by_gid(ax.collections, "failed:")
    # smc's diverged runs have a measure and are crosses; super_twisting's error has none
    assert set(failed) == {"smc"}
    np.testing.assert_allclose(np.asarray(failed["smc"].get_offsets())[:, 1], [50.0, 50.0])
    (legend,) = fig.legends
    texts = [t.get_text() for t in legend.get_texts()]
    assert texts == ["barrier: 24 ok", "smc: 22 ok, 2 failed", "super_twisting: 23 ok, 1 failed"]


def test_scatter_is_log_log_with_units_and_the_laws_colours_of_tsmc_run(runs):
    fig = plots.study_scatter(runs)
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_ylabel() == "max |e|, worst joint [rad]"
    assert ax.get_xlabel().startswith("HF fraction of u (energy above 50 Hz), worst joint [-]")
    styles = plots._law_styles(list(tsmc.LAWS))
    for law, collection in by_gid(ax.collections, "ok:").items():
        np.testing.assert_allclose(collection.get_edgecolor()[0][:3], styles[law][0][:3])


def test_scatter_fills_tracking_runs_and_leaves_the_others_open(runs):
    (ax,) = plots.study_scatter(runs).axes
    collection = by_gid(ax.collections, "ok:")["super_twisting"]
    mine = runs[(runs.law == "super_twisting") & (runs.status == "ok")]
    white = np.all(collection.get_facecolor()[:, :3] == 1.0, axis=1)
    np.testing.assert_array_equal(white, (mine.verdict != "tracking").to_numpy())
    assert white.any() and not white.all()


def test_scatter_of_total_variation_falls_back_to_the_units_table(runs):
    bare = runs.copy()
    bare.attrs = {}
    (ax,) = plots.study_scatter(bare, x="tv_per_s", y="rms_error").axes
    assert ax.get_xlabel() == "total variation of u per second, worst joint [N m/s]"
    assert ax.get_ylabel() == "RMS e, worst joint [rad]"


def test_units_from_the_table_win_over_the_built_in_ones(runs):
    prismatic = runs.copy()
    prismatic.attrs["units"] = {"max_error": "m"}
    (ax,) = plots.study_scatter(prismatic).axes
    assert ax.get_ylabel() == "max |e|, worst joint [m]"
    (ax,) = plots.study_scatter(prismatic, y="max_error.joint2").axes
    assert ax.get_ylabel() == "max |e|, joint2 [m]"


def test_a_study_a_dict_rows_or_an_arrow_table_are_accepted_as_well_as_a_dataframe(runs):
    class Study:
        pass

    study = Study()
    study.runs = runs
    tables = [study, runs.to_dict(orient="list"), runs.to_dict(orient="records")]
    pyarrow = pytest.importorskip("pyarrow")
    tables.append(pyarrow.Table.from_pandas(runs))
    for table in tables:
        (ax,) = plots.study_scatter(table).axes
        assert len(by_gid(ax.collections, "ok:")["barrier"].get_offsets()) == 24


def test_arrow_and_nullable_dtypes_give_the_same_figures(runs, tmp_path):
    """Comparisons on pyarrow strings are NA where a value is missing (the verdict of an error)."""
    pytest.importorskip("pyarrow")
    for backend in ("pyarrow", "numpy_nullable"):
        typed = runs.convert_dtypes(dtype_backend=backend)
        (ax,) = plots.study_scatter(typed).axes
        assert {law: len(c.get_offsets()) for law, c in by_gid(ax.collections, "ok:").items()} == {
            "barrier": 24,
            "smc": 22,
            "super_twisting": 23,
        }
        (ax,) = plots.study_boxplot(typed).axes
        assert by_gid(ax.texts, "failures:")["super_twisting"].get_text() == "1/24\nfailed"
        fig = plots.study_heatmap(typed, law="smc")
        assert set(by_gid(fig.axes[0].patches, "failed:")) == {"0:1"}  # (control_rate 500, eta 1)
        assert len(plots.study_figures(typed, tmp_path / backend)) == 6


# --- the box plot ---------------------------------------------------------------------------


def test_boxplot_has_one_box_per_law_at_its_median_with_its_failures(runs):
    fig = plots.study_boxplot(runs)
    (ax,) = fig.axes
    medians = by_gid(ax.lines, "median:")
    assert list(medians) == list(LAWS)
    ok = runs[runs.status == "ok"]
    for law, line in medians.items():
        expected = ok.loc[ok.law == law, "max_error"].dropna().median()
        assert line.get_ydata()[0] == pytest.approx(expected)
    failures = {k: t.get_text() for k, t in by_gid(ax.texts, "failures:").items()}
    assert failures == {
        "barrier": "0/24\nfailed",
        "smc": "2/24\nfailed",
        "super_twisting": "1/24\nfailed",
    }
    assert ax.get_yscale() == "log"
    assert ax.get_ylabel() == "max |e|, worst joint [rad]"
    assert [t.get_text() for t in ax.get_xticklabels()] == list(LAWS)


def test_boxplot_whiskers_reach_the_5th_and_95th_percentiles(runs):
    (ax,) = plots.study_boxplot(runs).axes
    data = runs.loc[(runs.law == "barrier") & (runs.status == "ok"), "max_error"]
    position = by_gid(ax.lines, "median:")["barrier"].get_xdata().mean()
    whisker_ends = sorted(
        {
            y
            for line in ax.lines
            if not line.get_gid()
            and line.get_linestyle() != "None"  # the points beyond
            and np.allclose(line.get_xdata(), position)
            for y in line.get_ydata()
        }
    )
    # each whisker runs from a quartile to the last run within its percentile
    assert whisker_ends[0] == data[data >= np.percentile(data, 5)].min()
    assert whisker_ends[-1] == data[data <= np.percentile(data, 95)].max()
    assert (data < whisker_ends[0]).sum() == (data > whisker_ends[-1]).sum() == 2


def test_boxplot_by_a_grid_axis_puts_the_laws_side_by_side_per_value(runs):
    fig = plots.study_boxplot(runs, "max_error", by="control_rate")
    (ax,) = fig.axes
    medians = by_gid(ax.lines, "median:")
    assert len(medians) == len(LAWS) * len(RATE)
    ok = runs[runs.status == "ok"]
    for rate in RATE:
        xs = []
        for law in LAWS:
            line = medians[f"{law}:{rate:g}"]
            cell = ok[(ok.law == law) & (ok.control_rate == rate)].max_error.dropna()
            assert line.get_ydata()[0] == pytest.approx(cell.median())
            xs.append(line.get_xdata().mean())
        assert xs == sorted(xs) and abs(np.mean(xs) - RATE.index(rate)) < 1e-9
    assert ax.get_xlabel() == "control_rate [Hz]"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["500", "1000", "2000"]
    assert by_gid(ax.texts, "failures:")["smc:500"].get_text() == "2/8\nfailed"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == list(LAWS)


def test_boxplot_of_a_law_whose_runs_all_failed_draws_no_box_but_says_so(runs):
    failed = runs.copy()
    failed.loc[failed.law == "smc", "status"] = "diverged"
    (ax,) = plots.study_boxplot(failed).axes
    assert set(by_gid(ax.lines, "median:")) == {"barrier", "super_twisting"}
    assert by_gid(ax.texts, "failures:")["smc"].get_text() == "24/24\nfailed"


# --- the heatmap ----------------------------------------------------------------------------


def test_heatmap_has_a_panel_per_law_whose_cells_are_the_medians(runs):
    fig = plots.study_heatmap(runs, "max_error", x="control_rate", y="eta")
    panels = [ax for ax in fig.axes if ax.get_title(loc="left") in LAWS]
    assert [ax.get_title(loc="left") for ax in panels] == list(LAWS)
    ok = runs[runs.status == "ok"]
    for ax in panels:
        law = ax.get_title(loc="left")
        expected = (
            ok[ok.law == law]
            .groupby(["eta", "control_rate"])
            .max_error.median()
            .unstack("control_rate")
            .reindex(index=list(ETA), columns=list(RATE))
            .to_numpy()
        )
        (mesh,) = ax.collections
        cells = np.ma.filled(np.ma.asarray(mesh.get_array(), float), np.nan)
        np.testing.assert_allclose(cells.reshape(len(ETA), len(RATE)), expected)
        numbers = [float(t.get_text().split("\n")[0]) for t in ax.texts]
        np.testing.assert_allclose(numbers, expected.ravel(), rtol=0.05)  # 2 significant
        assert ax.get_xlabel() == "control_rate [Hz]" and ax.get_ylabel() == "eta [rad/s²]"
        assert [t.get_text() for t in ax.get_xticklabels()] == ["500", "1000", "2000"]
        assert [t.get_text() for t in ax.get_yticklabels()] == ["0.1", "1"]
    colorbar = next(ax for ax in fig.axes if ax not in panels)
    assert colorbar.get_ylabel() == "median of max |e|, worst joint [rad]"
    assert colorbar.get_yscale() == "log"


def test_heatmap_frames_the_cells_with_failed_runs_and_counts_them(runs):
    fig = plots.study_heatmap(runs, x="control_rate", y="eta", law="smc")
    (ax, _colorbar) = fig.axes
    frames = by_gid(ax.patches, "failed:")
    # eta = 1 is row 1, control_rate = 500 column 0
    assert set(frames) == {"1:0"}
    assert ax.texts[3].get_text().endswith("\n2/4 failed")
    fig = plots.study_heatmap(runs, x="control_rate", y="eta", law="super_twisting")
    assert set(by_gid(fig.axes[0].patches, "failed:")) == {"0:2"}


def test_heatmap_statistic_and_default_axes(runs):
    fig = plots.study_heatmap(runs, law="barrier", statistic="max")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "eta [rad/s²]"  # the study's first grid axis across
    expected = (
        runs[runs.law == "barrier"].groupby(["control_rate", "eta"]).max_error.max().to_numpy()
    )
    np.testing.assert_allclose(np.ravel(ax.collections[0].get_array()), expected)


@pytest.mark.parametrize(
    ("kwargs", "argument", "match"),
    [
        ({"x": "gain", "y": "eta"}, "x", "'gain' is not a column of the runs; its metrics: max_"),
        ({"x": "eta", "y": "seed"}, "y", None),
        ({"x": "eta", "y": "eta"}, "y", "the same axis as x"),
        ({"x": "eta", "y": "control_rate", "law": "pid"}, "law", "no runs of 'pid'"),
        ({"x": "eta", "y": "control_rate", "statistic": "mode"}, "statistic", "choose from"),
        ({"metric": "gain", "x": "eta", "y": "control_rate"}, "metric", "not a column"),
    ],
)
def test_heatmap_errors_name_the_argument(runs, kwargs, argument, match):
    table = runs.assign(seed=7)  # one value
    with pytest.raises(tsmc.InvalidInputError, match=match) as error:
        plots.study_heatmap(table, **kwargs)
    assert error.value.argument == argument


def test_heatmap_axis_with_one_value_is_an_error_that_says_so(runs):
    with pytest.raises(tsmc.InvalidInputError, match=r"^x: column 'eta' has 1 value \(1\)"):
        plots.study_heatmap(runs[runs.eta == 1.0], x="eta", y="control_rate")


# --- bad tables -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "plot", [plots.study_scatter, plots.study_boxplot, plots.study_heatmap, plots.study_figures]
)
def test_an_empty_table_is_an_error_naming_runs(plot, runs, tmp_path):
    args = (tmp_path,) if plot is plots.study_figures else ()
    with pytest.raises(tsmc.InvalidInputError, match=r"^runs: the table has no runs") as error:
        plot(runs.iloc[:0], *args)
    assert error.value.argument == "runs"


def test_a_missing_or_non_numeric_metric_is_an_error_naming_the_argument(runs):
    with pytest.raises(tsmc.InvalidInputError, match=r"^y: 'max_err' is not a column"):
        plots.study_scatter(runs, y="max_err")
    with pytest.raises(tsmc.InvalidInputError, match=r"^metric: column 'message' holds no"):
        plots.study_boxplot(runs.assign(message="x"), "message")
    with pytest.raises(tsmc.InvalidInputError, match=r"^by: 'rate' is not a column"):
        plots.study_boxplot(runs, by="rate")
    with pytest.raises(tsmc.InvalidInputError, match=r"^runs: the table has no 'law' column"):
        plots.study_scatter(runs.drop(columns="law"))
    with pytest.raises(tsmc.InvalidInputError, match=r"^runs: the table has no 'max_error'"):
        plots.study_figures(runs.drop(columns="max_error"), "unused")


# --- the set of figures ---------------------------------------------------------------------


def test_study_figures_writes_scatter_boxplots_and_a_heatmap_per_law(runs, tmp_path):
    paths = plots.study_figures(runs, tmp_path / "figures")
    assert [p.name for p in paths] == [
        "study_scatter.png",
        "study_boxplot_eta.png",
        "study_boxplot_control_rate.png",
        "study_heatmap_barrier.png",
        "study_heatmap_smc.png",
        "study_heatmap_super_twisting.png",
    ]
    assert all(p.read_bytes()[:8] == PNG for p in paths)
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(p.name for p in paths)


def test_study_figures_of_a_one_axis_grid_has_no_heatmap(runs, tmp_path):
    one_axis = runs[runs.eta == 0.1]
    names = [p.name for p in plots.study_figures(one_axis, tmp_path)]
    assert names == ["study_scatter.png", "study_boxplot_control_rate.png"]
    names = [p.name for p in plots.study_figures(one_axis[one_axis.control_rate == 500], tmp_path)]
    assert names == ["study_scatter.png", "study_boxplot.png"]


def test_study_figures_without_attrs_takes_the_columns_that_are_not_the_studys_own(tmp_path):
    bare = synthetic_runs(attrs=False).drop(columns="mass_scale")
    names = [p.name for p in plots.study_figures(bare, tmp_path)]
    assert "study_heatmap_smc.png" in names and "study_boxplot_eta.png" in names


def test_every_figure_saves_to_its_path(runs, tmp_path):
    plots.study_scatter(runs, path=tmp_path / "a" / "scatter.png")
    plots.study_boxplot(runs, path=tmp_path / "box.png")
    plots.study_heatmap(runs, path=tmp_path / "heat.png")
    for name in ("a/scatter.png", "box.png", "heat.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG


def test_importing_plots_does_not_import_pandas():
    root = Path(__file__).resolve().parents[1]
    code = "import sys, tsmc.plots; print('pandas' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


def test_without_pandas_the_study_figures_name_the_extra(runs, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    with pytest.raises(tsmc.MissingExtraError, match=r"pin-tsmc\[sweep\]"):
        plots.study_scatter({"law": ["smc"]})
