"""Tests of sktactile.plotting: what is drawn where, and the errors on bad input."""

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")  # the backend is Agg for every test (conftest.py)
import matplotlib.pyplot as plt  # noqa: E402

from sktactile.metrics import error_by_horizon  # noqa: E402
from sktactile.plotting import (  # noqa: E402
    plot_error_by_horizon,
    plot_forecast,
    plot_pressure_map,
    section_to_sheet,
)
from sktactile.preprocessing import TekscanLayout  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _cop_markers(ax):
    found = [c for c in ax.collections if c.get_label() == "centre of pressure"]
    return found[0].get_offsets() if found else np.zeros((0, 2))


def test_import_does_not_import_matplotlib():
    code = "import sys, sktactile.plotting; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _cell(layout, taxel):
    """(row, col) of a taxel on the layout's sheet."""
    return divmod(int(layout.grid_index[taxel]), layout.grid_shape[1])


def test_pressure_map_places_taxels_on_the_allegro_sheet():
    layout = TekscanLayout.allegro()
    first_index = int(np.flatnonzero(layout.section_index == 1)[0])
    frame = np.zeros(1050)
    frame[0] = 200  # first palm taxel
    frame[first_index] = 100  # first index_proximal taxel
    ax = plot_pressure_map(frame, layout, colorbar=False)
    image = np.asarray(ax.images[0].get_array().filled(np.nan))
    assert image.shape == layout.grid_shape
    assert image[_cell(layout, 0)] == pytest.approx(200 * 0.007)
    assert image[_cell(layout, first_index)] == pytest.approx(100 * 0.007)
    # every sheet cell that holds no taxel is blank
    assert np.isnan(image).sum() == image.size - 1050
    assert np.nansum(image) == pytest.approx(300 * 0.007)
    assert ax.images[0].get_clim() == pytest.approx((0.0, 1.4))
    # one CoP marker per loaded section, each on its single loaded taxel's cell
    expected = [_cell(layout, t)[::-1] for t in (0, first_index)]
    np.testing.assert_allclose(_cop_markers(ax), expected, atol=1e-9)


def test_pressure_map_cop_markers_by_hand():
    # two sections on a 4 x 9 sheet, 2 mm pitch:
    # "a" is 2 x 3 taxels with taxel (0, 0) on cell (0, 0), "b" is 3 x 2 on cell (1, 5)
    layout = TekscanLayout.from_grids(
        [(2, 3), (3, 2)], ["a", "b"], pitch_mm=2.0, grid_shape=(4, 9),
        grid_origins=[(0, 0), (1, 5)],
    )
    frame = np.zeros(12)
    # a: 3 counts at taxel (0, 0) (x = 1 mm) and 1 at (0, 2) (x = 5 mm):
    # CoP x = (3 * 1 + 1 * 5) / 4 = 2 mm = half-way from column 0 to column 1
    frame[0], frame[2] = 3, 1
    # b: equal load on its taxels (2, 0) and (2, 1): CoP between columns 5 and 6, row 3
    frame[6 + 4], frame[6 + 5] = 5, 5
    ax = plot_pressure_map(frame, layout, colorbar=False)
    np.testing.assert_allclose(_cop_markers(ax), [[0.5, 0.0], [5.5, 3.0]], atol=1e-9)
    # the larger force gets the larger marker (sizes 30 + 120 * F / F_max)
    sizes = [c for c in ax.collections if c.get_label() == "centre of pressure"][0].get_sizes()
    np.testing.assert_allclose(sizes, [30 + 120 * 4 / 10, 150])


def test_pressure_map_empty_frame_has_no_marker_and_a_valid_scale():
    ax = plot_pressure_map(np.zeros(1050), colorbar=False, outlines=False)
    assert len(_cop_markers(ax)) == 0
    assert ax.images[0].get_clim() == (0.0, 1.0)
    assert len(ax.lines) == 0


def test_pressure_map_draws_one_outline_per_section_and_labels():
    layout = TekscanLayout.allegro()
    ax = plot_pressure_map(np.zeros(1050), layout, colorbar=False, labels=True)
    assert len(ax.lines) == 13
    assert {t.get_text() for t in ax.texts} >= {"palm", "thumb\ndistal"}
    # the palm is a rectangle of cells: its outline is that rectangle's border
    rows, cols = np.divmod(layout.grid_index[layout.section_index == 0], layout.grid_shape[1])
    palm = ax.lines[0].get_xydata()
    assert palm[:, 0].min() == cols.min() - 0.5 and palm[:, 0].max() == cols.max() + 0.5
    assert palm[:, 1].min() == rows.min() - 0.5 and palm[:, 1].max() == rows.max() + 0.5
    assert len(np.unique(palm, axis=0)) == 4


def test_pressure_map_layout_without_sheet_draws_sections_side_by_side():
    layout = TekscanLayout.from_grids([(2, 3), (1, 2)], ["a", "b"], pitch_mm=1.0)
    frame = np.array([0, 0, 0, 0, 0, 4.0, 2.0, 2.0])
    ax = plot_pressure_map(frame, layout, colorbar=False, newtons_per_count=1.0)
    image = np.asarray(ax.images[0].get_array().filled(np.nan))
    # section a: columns 0-2, gap at column 3, section b: columns 4-5 on row 0
    assert image.shape == (2, 6)
    assert image[1, 2] == 4.0 and image[0, 4] == 2.0 and image[0, 5] == 2.0
    assert np.isnan(image[:, 3]).all() and np.isnan(image[1, 4:]).all()
    # a: CoP at taxel (1, 2); b: halfway between its two taxels
    np.testing.assert_allclose(_cop_markers(ax), [[2.0, 1.0], [4.5, 0.0]], atol=1e-9)


def test_section_to_sheet_strip_and_errors():
    layout = TekscanLayout.strip(4, pitch_mm=2.0)  # taxel x at 1, 3, 5, 7 mm
    np.testing.assert_allclose(section_to_sheet(layout, [[1.0, 1.0], [4.0, 1.0]], 0),
                               [[0.0, 0.0], [1.5, 0.0]], atol=1e-9)
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 2\)"):
        section_to_sheet(layout, [1.0, 2.0, 3.0], 0)
    with pytest.raises(ValueError, match="outside"):
        section_to_sheet(layout, [1.0, 1.0], 3)


@pytest.mark.parametrize(
    "frame, message",
    [
        (np.zeros(1049), r"shape \(n_taxels,\) = \(1050,\)"),
        (np.zeros((2, 1050)), "one frame"),
        (np.full(1050, -1.0), "finite counts >= 0"),
    ],
)
def test_pressure_map_rejects_bad_frames(frame, message):
    with pytest.raises(ValueError, match=message):
        plot_pressure_map(frame)


def test_pressure_map_rejects_bad_layout():
    with pytest.raises(TypeError, match="TekscanLayout"):
        plot_pressure_map(np.zeros(1050), layout="allegro")


def test_plot_forecast_time_axis_and_channel_by_name():
    primer = np.arange(8.0).reshape(4, 2)
    future = np.arange(6.0).reshape(3, 2) + 100
    forecast = future + 1
    ax = plot_forecast(
        primer, future, forecast, channel="b_force", feature_names=["a", "b_force"],
        rate=2.0, baselines={"linear": future - 1},
    )
    primer_line, truth, pred, linear = ax.lines[:4]
    assert primer_line.get_xdata().tolist() == [-1.5, -1.0, -0.5, 0.0]
    assert truth.get_xdata().tolist() == [0.5, 1.0, 1.5]
    assert primer_line.get_ydata().tolist() == [1.0, 3.0, 5.0, 7.0]
    assert pred.get_ydata().tolist() == [102.0, 104.0, 106.0]
    assert linear.get_ydata().tolist() == [100.0, 102.0, 104.0]
    assert ax.get_ylabel() == "b_force"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "primer", "truth", "forecast", "linear"
    ]


def test_plot_forecast_errors():
    p, f = np.zeros((4, 2)), np.zeros((3, 2))
    with pytest.raises(ValueError, match="one window, not a batch"):
        plot_forecast(p[None], f[None], f[None])
    with pytest.raises(ValueError, match="must match future"):
        plot_forecast(p, f, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="pass feature_names"):
        plot_forecast(p, f, f, channel="palm_force")
    with pytest.raises(ValueError, match=r"index in \[0, 1\]"):
        plot_forecast(p, f, f, channel=2)
    with pytest.raises(ValueError, match="positive number"):
        plot_forecast(p, f, f, rate=0)
    with pytest.raises(ValueError, match="baseline 'bad'"):
        plot_forecast(p, f, f, baselines={"bad": np.zeros((3, 1))})


def test_plot_error_by_horizon_mean_and_band():
    y_true = np.zeros((2, 3, 3))
    y_pred = np.zeros((2, 3, 3))
    y_pred[:, :, 2] = [[0.0, 1.0, 2.0], [0.0, 3.0, 2.0]]
    curve = error_by_horizon(y_true, y_pred, kind="force", rate=100)
    ax = plot_error_by_horizon({"esn": curve, "zero": curve}, ylabel="force error (N)")
    assert len(ax.lines) == 2
    assert ax.lines[0].get_ydata().tolist() == [0.0, 2.0, 2.0]
    assert ax.get_xlabel() == "lead time (s)"
    assert ax.get_ylabel() == "force error (N)"
    band = ax.collections[0].get_paths()[0].vertices
    # mean +- std at step 2 (0.02 s) is 2 +- 1
    at = np.isclose(band[:, 0], 0.02)
    assert sorted(set(np.round(band[at, 1], 9))) == [1.0, 3.0]


def test_plot_error_by_horizon_single_curve_steps_and_errors():
    curve = error_by_horizon(np.zeros((1, 2, 3)), np.ones((1, 2, 3)), kind="cop")
    ax = plot_error_by_horizon(curve, band=False)
    assert ax.lines[0].get_xdata().tolist() == [1.0, 2.0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [np.sqrt(2)] * 2)
    assert ax.get_xlabel() == "forecast step" and ax.get_legend() is None
    timed = error_by_horizon(np.zeros((1, 2, 3)), np.ones((1, 2, 3)), rate=10)
    with pytest.raises(ValueError, match="with and without time_s"):
        plot_error_by_horizon({"a": curve, "b": timed})
    with pytest.raises(TypeError, match="error_by_horizon"):
        plot_error_by_horizon([1, 2, 3])


def test_pressure_map_on_a_recorded_grid_with_an_l_shaped_section():
    # an L-shaped section "a" and a one-cell section "b" on a 3 x 3 grid, 2 mm spacing
    mask = np.array([[0, -1, 1], [0, -1, -1], [0, 0, -1]])
    layout = TekscanLayout.from_mask(mask, ["a", "b"], row_spacing_mm=2.0)
    frame = np.zeros(layout.n_taxels)
    frame[layout.section_index == 0] = [0, 0, 1, 1]  # cells (2, 0) and (2, 1)
    frame[layout.section_index == 1] = 10
    ax = plot_pressure_map(frame, layout, colorbar=False, newtons_per_count=1.0)
    image = np.asarray(ax.images[0].get_array().filled(np.nan))
    assert np.isnan(image).sum() == 4 and image[0, 2] == 10 and image[2, 1] == 1
    np.testing.assert_allclose(_cop_markers(ax), [[0.5, 2.0], [2.0, 0.0]], atol=1e-9)
    # the L's outline has 6 corners, the single cell's 4
    assert [len(np.unique(line.get_xydata(), axis=0)) for line in ax.lines] == [6, 4]


def test_helpers_draw_on_the_given_axes():
    fig, axes = plt.subplots(1, 3)
    curve = error_by_horizon(np.zeros((1, 2, 3)), np.ones((1, 2, 3)))
    assert plot_pressure_map(np.zeros(1050), ax=axes[0], colorbar=False) is axes[0]
    assert plot_forecast(np.zeros((2, 3)), np.ones((2, 3)), np.ones((2, 3)), ax=axes[1]) is axes[1]
    assert plot_error_by_horizon(curve, ax=axes[2]) is axes[2]
    assert plt.get_fignums() == [fig.number]  # nothing drawn elsewhere
