import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sktactile.io import (
    TekscanFrameWarning,
    layout_from_recording,
    read_tekscan,
    tekscan_to_newtons,
    tekscan_to_taxels,
    write_tekscan,
)
from sktactile.io._tekscan_export import _parse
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
        (lambda t: t.replace("END_FRAME 6", "END_FRAME 5"), r"line 24: frame 6 lies outside .* 5-5"),
        (lambda t: t.replace("ROW_SPACING 0.46 cm", "ROW_SPACING 0.46 furlong"), "line 6: .*unit"),
        (lambda t: t.replace("COLS 3", "COLS three"), "line 5: COLS must be a number"),
        (lambda t: t.replace("Frame 6", "Frome 6"), r"line 24: expected a 'Frame N' line"),
        (lambda t: t.replace("Frame 5\r\n", ""), r"line 20: expected a 'Frame N' line"),
        (lambda t: t.replace("ASCII_DATA @@\r\n", "ASCII_DATA @@\r\nROWS 3\r\n"),
         r"line 19: ROWS is given twice with different values: '2' \(line 4\) and '3'"),
        (lambda t: t.replace("Frame 6\r\n", "Frame 6, timestamp 0.02\r\n"),
         r"line 20: frame 5 has no timestamp"),
        (lambda t: t.replace("4,5.5,6", "4,5.5,6\r\n7,8,9"),
         r"line 27: frame 6 has 3 rows, 2 expected \(ROWS, line 4\)"),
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
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", TekscanFrameWarning)
                rec = _parse(lines)
        except ValueError as exc:
            assert "line " in str(exc)
            continue
        # a frame warning always comes with the frames it is about
        assert bool(caught) == bool(rec.frame_gaps or rec.repeated_frames)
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
    taxels = tekscan_to_taxels(rec, layout, units="native")  # the counts, as recorded
    assert taxels.shape == (2, 11)
    out = TekscanSectioner(layout, newtons_per_count=0.007).fit_transform(taxels)
    np.testing.assert_allclose(out[0, 3:], [1.5 * 5.0, 1.5 * 4.6, 10 * 0.007])
    np.testing.assert_allclose(out[1, :3], [0.5 * 5.0, 0.5 * 4.6, 20 * 0.007])
    # a mask that puts a taxel on the B cell is refused, or zeroed on request
    bad = np.zeros((3, 4), dtype=int)
    bad_layout = layout_from_recording(rec, bad, ["all"])
    with pytest.raises(ValueError, match=r"1 taxel\(s\) .* 'B' cells .*\(0, 3\).*"
                                         r"nan_policy='zero'"):
        tekscan_to_taxels(rec, bad_layout, units="native")
    assert np.all(np.isfinite(tekscan_to_taxels(rec, bad_layout, nan_policy="zero",
                                                units="native")))
    # the default mask: every non-B cell in one section
    whole = layout_from_recording(rec)
    assert whole.n_taxels == 11 and whole.section_names == ("sensor",)
    with pytest.raises(ValueError, match=r"grid is \(3, 4\)"):
        tekscan_to_taxels(rec.frames, TekscanLayout.allegro())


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


# --------------------------------------------------------------------------- export variants
# Every fixture below is written by write_tekscan from the format, in the variants
# Tekscan's programs write (no file copied from elsewhere).


def _fscan(tmp_path, rng, **kw):
    """An F-Scan style movie: 60 x 21 sensels, kPa, 0.508 cm spacing, COMMENTS, final @@."""
    frames = rng.randint(0, 400, (3, 60, 21)).astype(float)
    frames[:, :2, :3] = np.nan
    path = tmp_path / "walk.asf"
    kw = {"row_spacing": 5.08, "spacing_unit": "cm", "units": "KPa", "end_marker": True,
          "comments": "overground walk p10\nROWS 1 and 2 were taped", **kw}
    write_tekscan(path, frames, header={"DATA_TYPE": "MOVIE", "VERSION": "6.33"}, **kw)
    return path, frames


def test_fscan_export_with_comments_and_final_marker(tmp_path, rng):
    path, frames = _fscan(tmp_path, rng)
    text = path.read_text()
    assert text.rstrip().endswith("@@") and "COMMENTS:\noverground walk p10\nROWS 1 and" in text
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frames)
    np.testing.assert_allclose(rec.time, [0.0, 0.01, 0.02])
    # the free text is the comment, not keys: ROWS stays 60, no key "overground"
    assert rec.metadata["COMMENTS"] == "overground walk p10\nROWS 1 and 2 were taped"
    assert rec.metadata["ROWS_parsed"] == 60 and "overground" not in rec.metadata
    assert rec.row_spacing == pytest.approx(5.08) and rec.sensel_area == pytest.approx(25.8064)
    assert rec.units == "KPa" and rec.unit_kind == "pressure"
    assert rec.newtons_per_unit == pytest.approx(1e3 * 25.8064e-6)


def test_comment_block_ends_at_the_next_header_field(tmp_path):
    text = ("ROWS 1\nCOMMENTS:\nCOLS were cut\nROWS 9\nsome text\nCOLS 2\nUNITS psi\n"
            "ASCII_DATA @@\nFrame 1\n1,2\n")
    rec = read_tekscan(_write_text(tmp_path, text))
    # "COLS were cut" is not a COLS value, "ROWS 9" repeats a given key: both are text;
    # "COLS 2" is a well-formed field not given yet: it ends the comment
    assert rec.metadata["COMMENTS"] == "COLS were cut\nROWS 9\nsome text"
    assert rec.frames.shape == (1, 1, 2) and rec.units == "psi"
    stray = read_tekscan(_write_text(tmp_path, "ROWS 1\nCOLS 1\nnote by hand\nASCII_DATA @@\n"
                                               "Frame 1\n3\n"))
    assert stray.metadata["HEADER_TEXT"] == ["note by hand"]


def test_iscan_export_in_inches_with_raw_units(tmp_path, rng):
    frames = rng.randint(0, 256, (2, 44, 44)).astype(float)
    path = tmp_path / "iscan.csv"
    write_tekscan(path, frames, row_spacing=2.54, spacing_unit="inches", units="raw",
                  end_marker=True, trailing_commas=True, line_ending="\r\n",
                  header={"VERSION": "5.90I"})
    assert "ROW_SPACING 0.1 inches," in path.read_text()
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frames)
    assert rec.row_spacing == pytest.approx(2.54) and rec.sensel_area == pytest.approx(2.54**2)
    assert rec.units == "raw" and rec.unit_kind == "raw" and np.isnan(rec.newtons_per_unit)


def test_headerless_grip_csv(tmp_path, rng):
    frame = rng.randint(0, 30, (1, 5, 4)).astype(float)
    frame[0, 0, 0] = np.nan
    path = tmp_path / "grip.csv"
    write_tekscan(path, frame, style="grip")
    lines = path.read_text().splitlines()
    total = int(np.nansum(frame))
    assert lines[0] == f"Frame 1, 0,, 12/07/2013 6:40:38.2PM,,,Raw Sum=,,{total}"
    assert lines[-1] == "@@"
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frame)
    assert rec.headerless and rec.time.tolist() == [0.0] and rec.units is None
    assert rec.frame_info == [{"datetime": "12/07/2013 6:40:38.2PM", "Raw Sum": str(total)}]
    assert np.isnan(rec.row_spacing)


@pytest.mark.parametrize("style", ["comma", "space"])
def test_frame_timestamps_give_time_and_show_dropped_frames(tmp_path, style):
    frames = np.arange(4 * 2 * 2, dtype=float).reshape(4, 2, 2)
    path = tmp_path / "ts.asf"
    stamps = [10.0, 10.01, 10.02, 10.05]  # two frames lost between the last two
    write_tekscan(path, frames, timestamps=stamps, timestamp_style=style)
    first = path.read_text().split("ASCII_DATA @@\n")[1].splitlines()[0]
    assert first == ("Frame 1, timestamp 10.0" if style == "comma" else "Frame 1 timestamp 10.0")
    with pytest.warns(TekscanFrameWarning, match=r"2 frame\(s\) missing: 2 after frame 3"):
        rec = read_tekscan(path)
    np.testing.assert_allclose(rec.time, [0.0, 0.01, 0.02, 0.05], atol=1e-12)
    assert rec.time_source == "timestamps"
    assert rec.frame_gaps == [{"after_frame": 3, "missing": 2, "line": 23,
                               "source": "timestamps"}]


def test_dropped_and_repeated_frame_numbers_are_reported(tmp_path):
    frames = np.zeros((4, 1, 2))
    path = tmp_path / "gaps.asf"
    write_tekscan(path, frames, frame_numbers=[1, 2, 2, 5], header={"END_FRAME": 6})
    with pytest.warns(TekscanFrameWarning) as caught:
        rec = read_tekscan(path)
    message = str(caught[0].message)
    assert "3 frame(s) missing: 2 after frame 2" in message and "1 after frame 5" in message
    assert "frame 2 (repeated" in message
    np.testing.assert_allclose(rec.time, [0.0, 0.01, 0.01, 0.04])
    assert [(g["after_frame"], g["missing"], g["source"]) for g in rec.frame_gaps] == [
        (2, 2, "frame_numbers"), (5, 1, "header")]
    assert rec.repeated_frames[0]["frame"] == 2 and rec.repeated_frames[0]["kind"] == "repeated"


def test_keys_after_the_data_marker(tmp_path):
    frames = np.ones((2, 2, 3))
    path = tmp_path / "late.asf"
    write_tekscan(path, frames, keys_after_data=("END_FRAME", "SECONDS_PER_FRAME"),
                  seconds_per_frame=0.02)
    assert path.read_text().split("ASCII_DATA @@\n")[1].startswith("END_FRAME 2\n")
    rec = read_tekscan(path)
    assert rec.metadata["END_FRAME_parsed"] == 2
    np.testing.assert_allclose(rec.time, [0.0, 0.02])
    # a key after the data that contradicts the header is an error naming both lines
    text = path.read_text().replace("END_FRAME 2", "ROWS 3")
    with pytest.raises(ValueError, match=r"line 9: ROWS is given twice .* '2' \(line 1\)"):
        read_tekscan(_write_text(tmp_path, text))


def test_rows_cols_that_contradict_the_data(tmp_path):
    frames = np.ones((3, 2, 3))
    path = tmp_path / "wrong.asf"
    write_tekscan(path, frames, header={"ROWS": 4})
    with pytest.raises(ValueError, match=r"wrong.asf: line 1: the header's ROWS 4 contradicts "
                                         r"the data: every frame holds 2 rows"):
        read_tekscan(path)
    assert read_tekscan(path, shape_from="data").frames.shape == (3, 2, 3)
    write_tekscan(path, frames, header={"COLS": 5})
    with pytest.raises(ValueError, match=r"expected 5 comma-separated values, got 3; every row "
                                         r"has 3: the header's COLS 5 \(line 2\) contradicts"):
        read_tekscan(path)
    np.testing.assert_array_equal(read_tekscan(path, shape_from="data").frames, frames)
    with pytest.raises(ValueError, match="shape_from must be"):
        read_tekscan(path, shape_from="both")


# --------------------------------------------------------------------------- units
PRESSURES = [("kPa", 1e3), ("KPA", 1e3), ("MPa", 1e6), ("psi", 6894.757293168361),
             ("PSI", 6894.757293168361), ("mmHg", 133.322387415), ("N/cm2", 1e4),
             ("n/cm^2", 1e4), ("bar", 1e5), ("kg/cm2", 98066.5), ("Pa", 1.0)]


@pytest.mark.parametrize("units, pascals", PRESSURES)
def test_pressure_exports_convert_to_newtons_per_sensel(tmp_path, units, pascals):
    frames = np.array([[[1.0, 2.0], [np.nan, 4.0]]])
    path = tmp_path / "p.asf"
    write_tekscan(path, frames, row_spacing=5.0, col_spacing=4.0, units=units)
    rec = read_tekscan(path)
    assert rec.unit_kind == "pressure"
    np.testing.assert_allclose(tekscan_to_newtons(rec), frames * pascals * 20e-6)


def test_calibration_load_comes_out_in_newtons(tmp_path):
    # 75 kg (735.5 N) spread over 60 x 21 sensels of 0.258064 cm² as a kPa export
    area_mm2, n = 25.8064, 60 * 21
    kpa = 75 * 9.80665 / (n * area_mm2 * 1e-6) / 1e3
    path = tmp_path / "calibration.asf"
    frames = np.full((2, 60, 21), kpa)
    write_tekscan(path, frames, row_spacing=5.08, spacing_unit="cm", units="KPa")
    rec = read_tekscan(path)
    layout = layout_from_recording(rec)
    with pytest.raises(ValueError, match=r"in 'KPa' \(pressure\), not raw counts: pass "
                                         r'units="newtons"'):
        tekscan_to_taxels(rec, layout)
    taxels = tekscan_to_taxels(rec, layout, units="newtons")
    force = TekscanSectioner(layout, newtons_per_count=1.0).fit_transform(taxels)[:, 2]
    np.testing.assert_allclose(force, 75 * 9.80665)
    native = tekscan_to_taxels(rec, layout, units="native")
    np.testing.assert_allclose(native, kpa)


def test_raw_counts_need_a_calibration(tmp_path):
    path = tmp_path / "raw.asf"
    write_tekscan(path, np.full((1, 1, 2), 100.0), units="RAW")
    rec = read_tekscan(path)
    with pytest.raises(ValueError, match=r"raw.asf holds raw counts .*newtons_per_count"):
        tekscan_to_newtons(rec)
    np.testing.assert_allclose(tekscan_to_newtons(rec, newtons_per_count=0.007), 0.7)
    layout = layout_from_recording(rec)
    # the rule for raw counts read from a file: no calibration is assumed (not even the
    # sectioner's 0.007 N per count): the units are said, and newtons need the calibration
    with pytest.raises(ValueError, match=r"raw.asf holds raw counts \(UNITS 'RAW'\): .*"
                                         r"never assumes .*units=\"newtons\", "
                                         r"newtons_per_count=.*units=\"native\""):
        tekscan_to_taxels(rec, layout)
    np.testing.assert_allclose(tekscan_to_taxels(rec, layout, units="native"), [[100.0, 100.0]])
    # a bare array has no units: it is taken as it is
    np.testing.assert_allclose(tekscan_to_taxels(rec.frames, layout), [[100.0, 100.0]])
    with pytest.raises(ValueError, match=r"newtons_per_count must be > 0, got -1"):
        tekscan_to_newtons(rec, newtons_per_count=-1)
    np.testing.assert_allclose(
        tekscan_to_taxels(rec, layout, units="newtons", newtons_per_count=0.01), [[1.0, 1.0]])
    write_tekscan(path, np.ones((1, 1, 2)), units="kPa")
    with pytest.raises(ValueError, match="newtons_per_count applies to raw counts only"):
        tekscan_to_newtons(read_tekscan(path), newtons_per_count=0.007)
    write_tekscan(path, np.ones((1, 1, 2)), units="furlongs")
    with pytest.raises(ValueError, match="'furlongs', which is neither raw counts"):
        tekscan_to_newtons(read_tekscan(path))


# --------------------------------------------------------------------------- round trips
_COMMENT_LINES = st.sampled_from([
    "overground walk p10", "ROWS 1 and 2 were taped", "COLS: see notes", "ROWS 7",
    "units were kPa", "Frame 3 was noisy", "B,1,2", "subject 4, left foot",
])


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    shape=st.tuples(st.integers(1, 3), st.integers(1, 4), st.integers(1, 4)),
    data=st.data(),
    crlf=st.booleans(),
    commas=st.booleans(),
    end_marker=st.booleans(),
    comments=st.one_of(st.none(), st.lists(_COMMENT_LINES, min_size=1, max_size=4)),
    after=st.sets(st.sampled_from(["END_FRAME", "START_FRAME", "SECONDS_PER_FRAME", "UNITS"])),
    stamps=st.sampled_from([None, "comma", "space"]),
    unit=st.sampled_from(["mm", "cm", "inches"]),
    units=st.sampled_from(["RAW", "raw", "KPa", "kpa", "psi", "mmHg", "N/cm2"]),
)
def test_property_every_variant_round_trips(tmp_path, shape, data, crlf, commas, end_marker,
                                            comments, after, stamps, unit, units):
    values = data.draw(
        st.lists(finite_or_b, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))
    )
    frames = np.array(values).reshape(shape)
    timestamps = None if stamps is None else 3.5 + 0.0125 * np.arange(shape[0])
    path = tmp_path / "variant.asf"
    write_tekscan(
        path, frames, row_spacing=5.08, col_spacing=2.54, spacing_unit=unit, units=units,
        seconds_per_frame=0.0125, start_frame=7, timestamps=timestamps,
        timestamp_style=stamps or "comma", comments=None if comments is None else
        "\n".join(comments), keys_after_data=tuple(sorted(after)), end_marker=end_marker,
        line_ending="\r\n" if crlf else "\n", trailing_commas=commas,
    )
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frames)
    np.testing.assert_allclose(rec.time, 0.0125 * np.arange(shape[0]), atol=1e-12)
    assert rec.time_source == ("frame_numbers" if stamps is None else "timestamps")
    assert rec.frame_numbers.tolist() == list(range(7, 7 + shape[0]))
    assert rec.row_spacing == pytest.approx(5.08) and rec.col_spacing == pytest.approx(2.54)
    assert rec.units == units and rec.frame_gaps == [] and rec.repeated_frames == []
    assert rec.metadata.get("COMMENTS") == (None if comments is None else "\n".join(comments))


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    shape=st.tuples(st.integers(1, 5), st.integers(1, 6)),
    data=st.data(),
    crlf=st.booleans(),
)
def test_property_grip_round_trip(tmp_path, shape, data, crlf):
    values = data.draw(st.lists(finite_or_b, min_size=int(np.prod(shape)),
                                max_size=int(np.prod(shape))))
    frame = np.array(values).reshape((1,) + shape)
    path = tmp_path / "grip.csv"
    write_tekscan(path, frame, style="grip", line_ending="\r\n" if crlf else "\n")
    rec = read_tekscan(path)
    np.testing.assert_array_equal(rec.frames, frame)
    assert rec.headerless and rec.time.tolist() == [0.0]


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(steps=st.lists(st.integers(0, 3), min_size=1, max_size=6), stamps=st.booleans())
def test_property_gaps_and_repeats_are_counted(tmp_path, steps, stamps):
    # frame numbers advance by 0 (repeat), 1 (regular) or more (dropped frames)
    numbers = np.concatenate([[1], 1 + np.cumsum(steps)])
    frames = np.zeros((numbers.size, 1, 1))
    path = tmp_path / "g.asf"
    write_tekscan(path, frames, frame_numbers=numbers, seconds_per_frame=0.01,
                  timestamps=0.01 * (numbers - 1) if stamps else None,
                  header={"END_FRAME": int(numbers[-1])})
    irregular = any(s != 1 for s in steps)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TekscanFrameWarning)
        rec = read_tekscan(path)
    assert bool(caught) == irregular
    assert sum(g["missing"] for g in rec.frame_gaps) == sum(s - 1 for s in steps if s > 1)
    assert len(rec.repeated_frames) == sum(s == 0 for s in steps)
    np.testing.assert_allclose(rec.time, 0.01 * (numbers - 1), atol=1e-12)


def test_fast_parse_matches_the_line_by_line_rules(tmp_path, rng):
    # spaces around values, integers and decimals, B cells: the vectorised parse gives
    # exactly the values float() gives
    rows = ["  1.5, 2 ,B", "1e2,-0,.25"]
    text = "ROWS 2\nCOLS 3\nASCII_DATA @@\nFrame 1\n" + "\n".join(rows) + "\n"
    rec = read_tekscan(_write_text(tmp_path, text))
    np.testing.assert_array_equal(rec.frames[0], [[1.5, 2.0, np.nan], [100.0, 0.0, 0.25]])
    for bad, message in (("1,1e999,B", "values must be finite"), ("1,,B", "'' is neither"),
                         ("1,2B,B", "'2B' is neither"), ("1,inf,B", "values must be finite")):
        with pytest.raises(ValueError, match=f"line 6: {message}"):
            read_tekscan(_write_text(tmp_path, text.replace("1e2,-0,.25", bad)))


def test_written_spacings_and_area_carry_no_binary_rounding(tmp_path):
    path = tmp_path / "grip.asf"
    write_tekscan(path, np.ones((2, 3, 4)), row_spacing=4.6, units="KPa")
    header = path.read_text().splitlines()
    assert "SENSEL_AREA 21.16 mm2" in header and "ROW_SPACING 4.6 mm" in header
    assert read_tekscan(path).sensel_area == pytest.approx(21.16, rel=1e-12)
