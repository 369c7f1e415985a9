import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sktactile.io import layout_from_recording, read_tekscan, tekscan_to_taxels, write_tekscan
from sktactile.io._tekscan import _parse
from sktactile.preprocessing import TekscanLayout, TekscanSectioner

# A hand-written I-Scan style export (CRLF, trailing commas on some lines, cm units).
SAMPLE = (
    "HARDWARE 3.0\r\n"
    "SOFTWARE I-Scan 7.51\r\n"
    "SENSOR_TYPE 4256E\r\n"
    "ROWS 2,,,\r\n"
    "COLS 3,,,\r\n"
    "ROW_SPACING 0.46 cm\r\n"
    "COL_SPACING 0.5 cm\r\n"
    "SENSEL_AREA 0.23 cm2\r\n"
    "NOISE_THRESHOLD 3\r\n"
    "SECONDS_PER_FRAME 0.02\r\n"
    "START_FRAME 5\r\n"
    "END_FRAME 6\r\n"
    "UNITS RAW\r\n"
    "MIRROR_ROW 0\r\n"
    "MIRROR_COL 1\r\n"
    "CALIBRATION_POINT_1 12.5\r\n"
    "COMMENTS: bottle, water\r\n"
    "ASCII_DATA @@\r\n"
    "\r\n"
    "Frame 5\r\n"
    "0,12,B,\r\n"
    "255,0,3\r\n"
    "\r\n"
    "Frame 6\r\n"
    "1,2,B\r\n"
    "4,5.5,6\r\n"
)


def _write_text(tmp_path, text, name="rec.asf"):
    p = tmp_path / name
    p.write_bytes(text.encode("latin-1"))
    return p


def test_read_hand_written_sample(tmp_path):
    rec = read_tekscan(_write_text(tmp_path, SAMPLE))
    assert rec.frames.shape == (2, 2, 3)
    np.testing.assert_array_equal(rec.frames[0], [[0, 12, np.nan], [255, 0, 3]])
    np.testing.assert_array_equal(rec.frames[1], [[1, 2, np.nan], [4, 5.5, 6]])
    np.testing.assert_allclose(rec.time, [0.0, 0.02])
    assert rec.frame_numbers.tolist() == [5, 6]
    assert rec.row_spacing == pytest.approx(4.6) and rec.col_spacing == pytest.approx(5.0)
    assert rec.sensel_area == pytest.approx(23.0)
    assert rec.units == "RAW"
    md = rec.metadata
    assert md["SENSOR_TYPE"] == "4256E" and md["MIRROR_COL_parsed"] == 1
    assert md["CALIBRATION_POINT_1"] == "12.5" and md["COMMENTS"] == "bottle, water"
    assert md["NOISE_THRESHOLD_parsed"] == 3.0


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda t: t.replace("4,5.5,6\r\n", ""), r"line 26: frame 6 is truncated: 1 of 2 rows"),
        (lambda t: t.replace("1,2,B", "1,2"), r"line 25: expected 3 comma-separated values, got 2"),
        (lambda t: t.replace("1,2,B", "1,x,B"), r"line 25: 'x' is neither a number nor 'B'"),
        (lambda t: t.replace("ROWS 2,,,\r\n", ""), r"line 17: the header .* has no ROWS"),
        (lambda t: t.replace("ASCII_DATA @@", "DATA"), r"line 1: not a Tekscan ASCII export"),
        (lambda t: t.replace("END_FRAME 6", "END_FRAME 7"), r"frames 5-7 \(3 frames\) .* holds 2"),
        (lambda t: t.replace("ROW_SPACING 0.46 cm", "ROW_SPACING 0.46 furlong"), "line 6: .*unit"),
        (lambda t: t.replace("COLS 3", "COLS three"), "line 5: COLS must be a number"),
        (lambda t: t.replace("Frame 6", "Frome 6"), r"line 24: expected a 'Frame N' line"),
        (lambda t: t.replace("1,2,B", "1,nan,B"), r"line 25: values must be finite"),
        (lambda t: t.split("Frame 5")[0], r"no 'Frame N' block"),
    ],
)
def test_malformed_files_name_the_line(tmp_path, mutate, message):
    with pytest.raises(ValueError, match=message):
        read_tekscan(_write_text(tmp_path, mutate(SAMPLE)))


def test_not_an_export(tmp_path):
    p = tmp_path / "x.bin"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="not a Tekscan ASCII export"):
        read_tekscan(p)


finite_or_b = st.one_of(
    st.integers(0, 255).map(float),
    st.floats(0, 1e4, allow_nan=False, allow_subnormal=False),
    st.just(np.nan),
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    shape=st.tuples(st.integers(1, 4), st.integers(1, 5), st.integers(1, 5)),
    data=st.data(),
    crlf=st.booleans(),
    commas=st.booleans(),
    start=st.integers(0, 1000),
    spf=st.sampled_from([0.01, 0.0125, 1 / 120]),
)
def test_property_write_read_round_trip(tmp_path, shape, data, crlf, commas, start, spf):
    values = data.draw(
        st.lists(finite_or_b, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))
    )
    frames = np.array(values).reshape(shape)
    path = tmp_path / "round.csv"
    write_tekscan(
        path,
        frames,
        row_spacing=4.6,
        col_spacing=2.5,
        seconds_per_frame=spf,
        start_frame=start,
        line_ending="\r\n" if crlf else "\n",
        trailing_commas=commas,
        header={"SENSOR_TYPE": "fuzz"},
    )
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frames)  # NaN == NaN here
    np.testing.assert_allclose(rec.time, np.arange(shape[0]) * spf)
    assert rec.frame_numbers.tolist() == list(range(start, start + shape[0]))
    assert rec.row_spacing == 4.6 and rec.col_spacing == 2.5
    assert rec.sensel_area == pytest.approx(4.6 * 2.5)
    assert rec.metadata["SENSOR_TYPE"] == "fuzz"


@settings(max_examples=150, deadline=None)
@given(
    cut=st.integers(0, len(SAMPLE)),
    junk=st.text(alphabet=st.characters(codec="latin-1"), max_size=12),
    where=st.integers(0, len(SAMPLE)),
)
def test_property_mutated_files_raise_value_error_or_parse(cut, junk, where):
    # truncations and insertions of junk anywhere either parse to a consistent recording or
    # raise a ValueError naming a line; never another exception
    for text in (SAMPLE[:cut], SAMPLE[:where] + junk + SAMPLE[where:]):
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        try:
            rec = _parse(lines)
        except ValueError as exc:
            assert "line " in str(exc)
            continue
        rows, cols = rec.metadata["ROWS_parsed"], rec.metadata["COLS_parsed"]
        assert rec.frames.shape[1:] == (rows, cols)
        assert rec.time.shape == rec.frame_numbers.shape == (rec.frames.shape[0],)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200))
def test_property_random_text_never_crashes(text):
    with pytest.raises(ValueError, match="line "):
        _parse(text.split("\n"))


def test_written_file_is_atomic_and_overwrites(tmp_path):
    p = tmp_path / "a.asf"
    write_tekscan(p, np.zeros((1, 1, 2)))
    write_tekscan(p, np.ones((1, 1, 2)))
    assert read_tekscan(p).frames.tolist() == [[[1.0, 1.0]]]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.asf"]  # no temp file left
    with pytest.raises(ValueError, match="n_frames, rows, cols"):
        write_tekscan(p, np.zeros((2, 2)))


def test_recording_into_layout_and_sectioner(tmp_path):
    # a 3 x 4 sensor with one B corner; two sections drawn with a mask
    frames = np.zeros((2, 3, 4))
    frames[:, 0, 3] = np.nan
    frames[0, 2, 1] = 10  # section b (rows 1-2, cols 0-3) at its row 1, col 1
    frames[1, 0, 0] = 20  # section a (row 0, cols 0-2) at col 0
    path = tmp_path / "r.asf"
    write_tekscan(path, frames, row_spacing=4.6, col_spacing=5.0)
    rec = read_tekscan(path)
    mask = np.array([[0, 0, 0, -1], [1, 1, 1, 1], [1, 1, 1, 1]])
    layout = layout_from_recording(rec, mask, ["a", "b"])
    taxels = tekscan_to_taxels(rec, layout)
    assert taxels.shape == (2, 11)
    out = TekscanSectioner(layout).fit_transform(taxels)
    np.testing.assert_allclose(out[0, 3:], [1.5 * 5.0, 1.5 * 4.6, 10 * 0.007])
    np.testing.assert_allclose(out[1, :3], [0.5 * 5.0, 0.5 * 4.6, 20 * 0.007])
    # a mask that puts a taxel on the B cell is refused, or zeroed on request
    bad = np.zeros((3, 4), dtype=int)
    bad_layout = layout_from_recording(rec, bad, ["all"])
    with pytest.raises(ValueError, match=r"1 taxel\(s\) .* 'B' cells .*\(0, 3\)"):
        tekscan_to_taxels(rec, bad_layout)
    assert np.all(np.isfinite(tekscan_to_taxels(rec, bad_layout, nan_policy="zero")))
    # the default mask: every non-B cell in one section
    whole = layout_from_recording(rec)
    assert whole.n_taxels == 11 and whole.section_names == ("sensor",)
    with pytest.raises(ValueError, match=r"grid is \(3, 4\)"):
        tekscan_to_taxels(rec, TekscanLayout.allegro())


def test_huge_header_sizes_fail_before_allocating():
    text = "ROWS 99999999999\nCOLS 99999999999\nASCII_DATA @@\nFrame 1\n1,2\n"
    with pytest.raises(ValueError, match="line 6: frame 1 is truncated: 1 of 99999999999 rows"):
        _parse(text.split("\n"))
    text = "ROWS 1\nCOLS 99999999999\nASCII_DATA @@\nFrame 1\n1,2\n"
    with pytest.raises(ValueError, match="line 5: expected 99999999999 comma-separated values"):
        _parse(text.split("\n"))


def test_csv_comma_header_variant_and_file_objects(tmp_path):
    import io

    text = (
        "ROWS,1,,,\nCOLS,2,,,\nROW_SPACING,0.46,cm,,\nCOL_SPACING,4.6,mm,,\n"
        "SECONDS_PER_FRAME,0.01,,,\nASCII_DATA @@,,,\nFrame 1,,,\n7,B,\n"
    )
    rec = read_tekscan(io.StringIO(text))
    assert rec.row_spacing == pytest.approx(4.6) and rec.col_spacing == pytest.approx(4.6)
    np.testing.assert_array_equal(rec.frames, [[[7.0, np.nan]]])
    again = read_tekscan(io.BytesIO(text.replace("\n", "\r\n").encode()))
    np.testing.assert_array_equal(again.frames, rec.frames)


@pytest.mark.slow
@settings(max_examples=3000, deadline=None)
@given(
    cut=st.integers(0, len(SAMPLE)),
    junk=st.text(alphabet=st.characters(codec="latin-1"), max_size=40),
    where=st.integers(0, len(SAMPLE)),
)
def test_property_mutated_files_long(cut, junk, where):
    test_property_mutated_files_raise_value_error_or_parse.hypothesis.inner_test(cut, junk, where)
