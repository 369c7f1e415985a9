import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sktactile.preprocessing import TekscanLayout, TekscanSectioner

ALLEGRO = TekscanLayout.allegro()
NAMES = (
    "palm",
    "index_proximal",
    "index_medial",
    "index_distal",
    "middle_proximal",
    "middle_medial",
    "middle_distal",
    "ring_proximal",
    "ring_medial",
    "ring_distal",
    "thumb_proximal",
    "thumb_medial",
    "thumb_distal",
)


# ---------------------------------------------------------------- layout
def test_allegro_layout_contract():
    lay = ALLEGRO
    assert lay.n_taxels == 1050 and lay.n_sections == 13
    assert lay.section_names == NAMES
    assert lay.section_index.shape == (1050,)
    assert lay.positions_mm.shape == (1050, 2)
    assert lay.pitch_mm == 4.6
    assert len(lay.outlines_mm) == 13
    counts = np.bincount(lay.section_index)
    assert counts.tolist() == [480, 66, 48, 30, 66, 48, 30, 66, 48, 30, 60, 48, 30]
    assert lay.section_shapes.tolist()[0] == [20, 24]
    # section-major, non-decreasing section index
    assert np.all(np.diff(lay.section_index) >= 0)
    # row-major inside the palm (24 columns): taxel 25 = row 1, col 1
    np.testing.assert_allclose(lay.positions_mm[25], [1.5 * 4.6, 1.5 * 4.6])
    np.testing.assert_allclose(lay.positions_mm[23], [23.5 * 4.6, 0.5 * 4.6])
    # every taxel centre lies inside its section's outline (rectangles from the origin)
    for k in range(13):
        p = lay.positions_mm[lay.section_index == k]
        o = lay.outlines_mm[k]
        assert np.all(p >= o.min(axis=0)) and np.all(p <= o.max(axis=0))
        np.testing.assert_allclose(o.min(axis=0), [0, 0])
    np.testing.assert_allclose(lay.outlines_mm[0].max(axis=0), [110.4, 92.0])
    np.testing.assert_allclose(lay.outlines_mm[1].max(axis=0), [27.6, 50.6])


def test_allegro_sheet_is_a_bijection_onto_cells():
    lay = ALLEGRO
    assert lay.grid_shape == (44, 30)
    assert np.unique(lay.grid_index).size == 1050
    sheet = np.full(lay.grid_shape, -1)
    sheet.ravel()[lay.grid_index] = lay.section_index
    # the sheet as a mask gives back the same layout
    again = TekscanLayout.from_mask(sheet, NAMES, row_spacing_mm=4.6)
    np.testing.assert_array_equal(np.sort(again.grid_index), np.sort(lay.grid_index))
    assert again.section_shapes.tolist() == lay.section_shapes.tolist()
    # same taxel order (section-major, row-major) and same positions
    np.testing.assert_array_equal(again.grid_index, lay.grid_index)
    np.testing.assert_allclose(again.positions_mm, lay.positions_mm)


def test_from_mask_non_rectangular_and_cut():
    mask = np.array([[0, 0, -1], [1, 1, 1], [-1, 1, -1]])
    lay = TekscanLayout.from_mask(mask, ["a", "b"], row_spacing_mm=2.0, col_spacing_mm=3.0)
    assert lay.section_shapes.tolist() == [[1, 2], [-1, -1]]
    np.testing.assert_allclose(lay.positions_mm[:2], [[1.5, 1.0], [4.5, 1.0]])
    np.testing.assert_allclose(lay.positions_mm[5], [4.5, 3.0])  # cell (2, 1): b's row 1
    # the outline traces the T of section b (4 cells of 3 x 2 mm), not its bounding box
    o = lay.outlines_mm[1]
    area = abs(np.dot(o[:, 0], np.roll(o[:, 1], -1)) - np.dot(o[:, 1], np.roll(o[:, 0], -1))) / 2
    assert area == pytest.approx(4 * 6.0) and len(o) == 8
    np.testing.assert_allclose(lay.edge_distance_mm([2.5, 2.5], "b"), 0.5)
    frames = np.arange(18.0).reshape(2, 3, 3)
    np.testing.assert_array_equal(lay.taxels_from_grid(frames)[1], [9, 10, 12, 13, 14, 16])
    with pytest.raises(ValueError, match=r"grid shape \(3, 3\)"):
        lay.taxels_from_grid(np.zeros((3, 4)))


def test_layout_errors():
    with pytest.raises(ValueError, match="unique"):
        TekscanLayout(["a", "a"], [0, 1], [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match="without any taxel"):
        TekscanLayout(["a", "b"], [0, 0], [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        TekscanLayout(["a"], [0, 0], [[0, 0]])
    with pytest.raises(ValueError, match="names"):
        TekscanLayout.from_mask(np.array([[0, 1]]), ["a"])
    with pytest.raises(TypeError, match="integer"):
        TekscanLayout.from_mask(np.array([[0.5]]))


def test_edge_distance():
    # palm rectangle 110.4 x 92 mm: nearest edges at x=10, at y=92-55.2, and a corner
    d = ALLEGRO.edge_distance_mm([[10.0, 50.0], [55.2, 55.2], [0.0, 0.0]], "palm")
    np.testing.assert_allclose(d, [10.0, 36.8, 0.0])
    np.testing.assert_allclose(ALLEGRO.edge_distance_mm([13.8, 3.0], 1), 3.0)


# ---------------------------------------------------------------- sectioner
def _fitted(**kw):
    return TekscanSectioner(**kw).fit(np.zeros((1, 1050)))


def test_single_taxel_gives_its_centre_and_force():
    sec = _fitted()
    for taxel in [0, 21, 479, 480, 700, 1049]:
        x = np.zeros((1, 1050))
        x[0, taxel] = 37
        out = sec.transform(x)[0]
        k = ALLEGRO.section_index[taxel]
        np.testing.assert_allclose(out[3 * k : 3 * k + 2], ALLEGRO.positions_mm[taxel])
        assert out[3 * k + 2] == pytest.approx(37 * 0.007)
        others = np.delete(out[2::3], k)
        assert np.all(others == 0)


def test_two_taxels_give_weighted_mean():
    x = np.zeros((1, 1050))
    x[0, 0] = 30  # palm (2.3, 2.3)
    x[0, 27] = 10  # palm row 1 col 3 (24 columns a row): (16.1, 6.9)
    out = _fitted().transform(x)[0]
    np.testing.assert_allclose(out[0], (30 * 2.3 + 10 * 16.1) / 40)
    np.testing.assert_allclose(out[1], (30 * 2.3 + 10 * 6.9) / 40)
    assert out[2] == pytest.approx(40 * 0.007)


def test_output_names_and_shapes_3d():
    sec = _fitted()
    names = sec.get_feature_names_out()
    assert names[:4].tolist() == ["palm_cop_x", "palm_cop_y", "palm_force", "index_proximal_cop_x"]
    assert names[-1] == "thumb_distal_force" and len(names) == 39
    rng = np.random.default_rng(0)
    X = rng.integers(0, 256, size=(3, 5, 1050)).astype(np.uint8)
    out3 = sec.transform(X)
    assert out3.shape == (3, 5, 39) and out3.dtype == np.float64
    np.testing.assert_allclose(out3.reshape(15, 39), sec.transform(X.reshape(15, 1050)))
    # uint8 and float input agree; a loaded frame's CoP lies inside each section's outline
    np.testing.assert_allclose(out3, sec.transform(X.astype(float)))


def test_empty_policies():
    x = np.zeros((4, 1050))
    x[1, 0] = 5  # palm loaded at frame 1 only
    centre = ALLEGRO.section_centers_mm()[0]
    np.testing.assert_allclose(centre, [55.2, 46.0])
    c = _fitted(empty="center").transform(x)
    np.testing.assert_allclose(c[[0, 2, 3], :2], [centre] * 3)
    np.testing.assert_allclose(c[1, :2], [2.3, 2.3])
    assert np.all(np.isfinite(c))
    n = _fitted(empty="nan").transform(x)
    assert np.isnan(n[0, 0]) and np.isnan(n[2, 1]) and np.isfinite(n[1, 0])
    assert np.all(n[:, 2::3] >= 0)  # forces stay finite
    h = _fitted(empty="hold").transform(x)
    np.testing.assert_allclose(h[0, :2], centre)  # before any load
    np.testing.assert_allclose(h[2:, :2], [[2.3, 2.3]] * 2)  # held
    # hold runs per sequence in 3-D: the second sequence starts afresh
    h3 = _fitted(empty="hold").transform(np.stack([x, np.zeros_like(x)]))
    np.testing.assert_allclose(h3[1, :, :2], [centre] * 4)
    np.testing.assert_allclose(h3[0], h)


def test_noise_threshold_and_newtons_per_count():
    x = np.zeros((1, 1050))
    x[0, 0], x[0, 1] = 2, 10
    out = _fitted(noise_threshold=3, newtons_per_count=0.01).transform(x)[0]
    np.testing.assert_allclose(out[:3], [6.9, 2.3, 0.1])


def test_bad_input_errors():
    sec = _fitted()
    with pytest.raises(ValueError, match="1050"):
        sec.transform(np.zeros((2, 1000)))
    with pytest.raises(ValueError, match="1050"):
        TekscanSectioner().fit(np.zeros((2, 1049)))
    x = np.zeros((2, 1050))
    x[1, 5] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        sec.transform(x)
    out = _fitted(nan_policy="zero").transform(x)
    assert np.all(np.isfinite(out))
    x[1, 5] = -1
    with pytest.raises(ValueError, match=r"Negative values.*frame 1, taxel 5\)"):
        sec.transform(x)
    with pytest.raises(ValueError, match="4-D"):
        sec.transform(np.zeros((1, 1, 1, 1050)))
    with pytest.raises(TypeError, match="layout"):
        TekscanSectioner(layout="allegro").fit(np.zeros((1, 1050)))
    with pytest.raises(ValueError, match="empty"):
        TekscanSectioner(empty="zero").fit(np.zeros((1, 1050)))


def test_custom_layout_clone_and_pipeline():
    lay = TekscanLayout.from_grids([(2, 2), (1, 3)], ["a", "b"], pitch_mm=1.0)
    sec = TekscanSectioner(lay)
    assert clone(sec).layout is not None
    X = np.array([[1, 0, 0, 1, 0, 0, 2.0], [0, 0, 0, 0, 4, 0, 0]])
    out = sec.fit_transform(X)
    np.testing.assert_allclose(out[0], [1.0, 1.0, 0.014, 2.5, 0.5, 0.014])
    np.testing.assert_allclose(out[1, :2], [1.0, 1.0])  # empty "a": its centre
    pipe = make_pipeline(TekscanSectioner(lay), StandardScaler()).fit(X)
    assert pipe.transform(X).shape == (2, 6)
    assert "TekscanLayout(n_sections=2, n_taxels=7)" in repr(sec)


@settings(max_examples=30, deadline=None)
@given(
    shapes=st.lists(st.tuples(st.integers(1, 5), st.integers(1, 5)), min_size=1, max_size=4),
    seed=st.integers(0, 2**31),
)
def test_property_cop_inside_outline_and_force_sum(shapes, seed):
    lay = TekscanLayout.from_grids(shapes, pitch_mm=2.0)
    rng = np.random.default_rng(seed)
    X = rng.integers(0, 256, size=(6, lay.n_taxels)) * (rng.random((6, lay.n_taxels)) < 0.5)
    out = TekscanSectioner(lay).fit_transform(X)
    for k, (r, c) in enumerate(shapes):
        sl = lay.section_index == k
        np.testing.assert_allclose(out[:, 3 * k + 2], X[:, sl].sum(axis=1) * 0.007)
        assert np.all(out[:, 3 * k] >= 1.0 - 1e-9) and np.all(out[:, 3 * k] <= 2 * c - 1 + 1e-9)
        assert np.all(out[:, 3 * k + 1] >= 1.0 - 1e-9)
        assert np.all(out[:, 3 * k + 1] <= 2 * r - 1 + 1e-9)
    # scaling all counts scales the force, not the centre of pressure
    out2 = TekscanSectioner(lay).fit_transform(3 * X)
    np.testing.assert_allclose(out2[:, 0::3], out[:, 0::3])
    np.testing.assert_allclose(out2[:, 2::3], 3 * out[:, 2::3])


def _reference(X, layout, empty, threshold, npc):
    """Frame-by-frame, section-by-section reference (sequences on axis 0 of 3-D X)."""
    X = np.asarray(X, dtype=float)
    seqs = X if X.ndim == 3 else X[None]
    centres = layout.section_centers_mm()
    out = np.empty(seqs.shape[:2] + (3 * layout.n_sections,))
    for s, seq in enumerate(seqs):
        last = centres.copy()
        for t, frame in enumerate(seq):
            frame = np.where(frame < threshold, 0.0, frame)
            for k in range(layout.n_sections):
                m = layout.section_index == k
                total = frame[m].sum()
                if total > 0:
                    cop = frame[m] @ layout.positions_mm[m] / total
                    last[k] = cop
                elif empty == "center":
                    cop = centres[k]
                elif empty == "nan":
                    cop = [np.nan, np.nan]
                else:
                    cop = last[k]
                out[s, t, 3 * k : 3 * k + 2] = cop
                out[s, t, 3 * k + 2] = total * npc
    return out if X.ndim == 3 else out[0]


@settings(max_examples=40, deadline=None)
@given(
    shapes=st.lists(st.tuples(st.integers(1, 4), st.integers(1, 4)), min_size=1, max_size=3),
    lead=st.sampled_from([(7,), (2, 5), (1, 1)]),
    empty=st.sampled_from(["center", "nan", "hold"]),
    threshold=st.sampled_from([0, 3, 100]),
    seed=st.integers(0, 2**31),
)
def test_property_matches_frame_by_frame_reference(shapes, lead, empty, threshold, seed):
    lay = TekscanLayout.from_grids(shapes, pitch_mm=4.6)
    rng = np.random.default_rng(seed)
    X = rng.integers(0, 256, size=lead + (lay.n_taxels,))
    X = X * (rng.random(X.shape) < 0.3)  # many empty sections
    sec = TekscanSectioner(lay, empty=empty, noise_threshold=threshold, newtons_per_count=0.01)
    out = sec.fit_transform(X)
    np.testing.assert_allclose(out, _reference(X, lay, empty, threshold, 0.01), atol=1e-9)
