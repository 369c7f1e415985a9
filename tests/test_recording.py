"""Whole recordings: an export and its audio file, loaded and aligned (sktactile.io)."""

import subprocess
import sys

import numpy as np
import pytest

from sktactile.io import (
    RecordingAlignmentWarning,
    TekscanFrameWarning,
    load_recording,
    load_recordings,
    read_audio,
    write_audio,
    write_tekscan,
)
from sktactile.preprocessing import TekscanLayout, TekscanSectioner, make_windows

pytest.importorskip("soundfile")

RATE, SR = 100, 8000  # tactile frames/s, audio samples/s


def _trial(folder, name, *, n_frames=120, offset=0.25, click_frame=40, units="kPa",
           audio_rate=SR, header_time=True, audio=True, grid=(3, 4),
           seed=0):
    """A kPa export and a WAV whose click is heard at tactile frame ``click_frame``."""
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 50, (n_frames,) + grid).astype(float)
    frames[:, 0, 0] = np.nan
    header = {"TIME": "6:40:38.2PM"} if header_time else None
    write_tekscan(folder / f"{name}.asf", frames, row_spacing=5.0, col_spacing=4.0,
                  units=units, seconds_per_frame=1 / RATE, header=header)
    if audio:
        n = int(round((n_frames / RATE + offset + 0.5) * audio_rate))
        sound = np.zeros(n, np.float32)
        sound[int(round((offset + click_frame / RATE) * audio_rate))] = 1.0
        # the microphone started `offset` s before the first tactile frame (6:40:38.2 PM)
        t0 = 18 * 3600 + 40 * 60 + 38.2 - offset
        write_audio(folder / f"{name}.wav", sound, sample_rate=audio_rate, start_time=t0)
    return frames


def test_load_recording_aligns_audio_from_the_files(tmp_path):
    frames = _trial(tmp_path, "t0")
    data = load_recording(tmp_path / "t0.asf", tmp_path / "t0.wav")
    assert data.tactile.shape == (1, 120, 11) and data.tactile_units == "N"
    # kPa x 20 mm² -> N per sensel
    np.testing.assert_allclose(data.tactile[0, :, 0], frames[:, 0, 1] * 1e3 * 20e-6)
    assert data.audio.shape == (1, 120 * SR // RATE) and data.audio_rate == SR
    # the click is heard at frame 40
    assert int(np.argmax(data.audio[0])) == 40 * SR // RATE
    align = data.metadata[0]["alignment"]
    assert align["offset_source"] == "files" and align["offset_s"] == pytest.approx(0.25)
    assert align["audio_cut_before_s"] == pytest.approx(0.25)
    assert align["audio_cut_after_s"] == pytest.approx(0.5)
    assert data.tactile_rate == pytest.approx(RATE) and data.layout.section_names == ("sensor",)
    # the fields of fetch_bottle_rotation's Bunch are all there
    assert {"tactile", "tactile_rate", "audio", "audio_rate", "wrist_angle", "time_s",
            "layout", "material", "params", "DESCR"} <= set(data)
    np.testing.assert_allclose(data.time_s, np.arange(120) / RATE)


def test_given_offset_and_resampling(tmp_path):
    _trial(tmp_path, "t0", audio_rate=16000, header_time=False)
    with pytest.raises(ValueError, match=r"t0.asf: no start time in the file .*audio_offset"):
        load_recording(tmp_path / "t0.asf", tmp_path / "t0.wav")
    data = load_recording(tmp_path / "t0.asf", tmp_path / "t0.wav", audio_offset=0.25,
                          audio_rate=SR)
    align = data.metadata[0]["alignment"]
    assert align["audio_resampled"] and align["audio_file_rate_hz"] == 16000
    assert data.audio.shape == (1, 120 * SR // RATE)
    assert abs(int(np.argmax(data.audio[0])) - 40 * SR // RATE) <= 1


def test_audio_that_does_not_cover_the_touch_is_refused(tmp_path):
    _trial(tmp_path, "t0", offset=0.25)
    with pytest.raises(ValueError, match=r"t0.wav: the audio is shorter than the touch: it "
                                         r"covers 0.950 s .* lasts 1.200 s"):
        load_recording(tmp_path / "t0.asf", tmp_path / "t0.wav", audio_offset=1.0)
    with pytest.raises(ValueError, match=r"t0.wav: the audio starts 0.100 s after the first"):
        load_recording(tmp_path / "t0.asf", tmp_path / "t0.wav", audio_offset=-0.1)
    (tmp_path / "bad.wav").write_bytes(b"not audio")
    with pytest.raises(ValueError, match="bad.wav: not a readable audio file"):
        load_recording(tmp_path / "t0.asf", tmp_path / "bad.wav", audio_offset=0.0)


def test_raw_exports_need_the_calibration(tmp_path):
    frames = _trial(tmp_path, "raw", units="RAW", audio=False)
    with pytest.raises(ValueError, match=r"raw.asf holds raw counts .*newtons_per_count"):
        load_recording(tmp_path / "raw.asf")
    data = load_recording(tmp_path / "raw.asf", newtons_per_count=0.007)
    np.testing.assert_allclose(data.tactile[0, :, 0], frames[:, 0, 1] * 0.007)
    assert data.audio is None and data.audio_rate is None


def test_timestamp_drift_is_measured_and_reported(tmp_path):
    stamps = np.arange(200) * 0.0101  # 99.0 frames/s against a nominal 100
    write_tekscan(tmp_path / "d.asf", np.ones((200, 2, 2)), timestamps=stamps, units="kPa")
    with pytest.warns(RecordingAlignmentWarning, match=r"99.0099 frames/s, -9901 ppm off"):
        data = load_recording(tmp_path / "d.asf")
    assert data.tactile_rate == pytest.approx(1 / 0.0101)
    assert data.metadata[0]["alignment"]["tactile_drift_ppm"] == pytest.approx(-9900.99, abs=0.1)


def test_dropped_frames_raise_or_are_filled_in(tmp_path):
    frames = np.arange(5, dtype=float)[:, None, None] * np.ones((5, 1, 2))
    write_tekscan(tmp_path / "g.asf", frames[[0, 1, 3, 4]], frame_numbers=[1, 2, 4, 5],
                  units="N", header={"END_FRAME": 5})
    # the loader reports the gaps itself: an error, or one warning naming what it did
    with pytest.raises(ValueError, match=r"g.asf: 1 frame\(s\) missing and 0 repeated .*"
                                         r"\(first: 1 after frame 2, line \d+\).*"
                                         r"frame_gaps='interpolate'"):
        load_recording(tmp_path / "g.asf")
    with pytest.warns(TekscanFrameWarning, match=r"filled in by linear interpolation "
                                                 r"\(frame_gaps='interpolate'\)") as caught:
        filled = load_recording(tmp_path / "g.asf", frame_gaps="interpolate")
    assert len(caught) == 1
    np.testing.assert_allclose(filled.tactile[0, :, 0], [0, 1, 2, 3, 4])
    assert filled.metadata[0]["interpolated_frames"] == [2]
    with pytest.warns(TekscanFrameWarning, match=r"kept as read \(frame_gaps='keep'\)"):
        kept = load_recording(tmp_path / "g.asf", frame_gaps="keep")
    assert kept.tactile.shape == (1, 4, 2)


def test_folder_of_trials_of_different_lengths(tmp_path):
    for k, n in enumerate((120, 150, 120)):
        _trial(tmp_path, f"trial{k}", n_frames=n, seed=k)
    data = load_recordings(tmp_path)
    assert data.trial_names == ["trial0", "trial1", "trial2"]
    assert data.lengths.tolist() == [120, 150, 120]
    # nothing cropped or padded: lists of per-trial arrays
    assert [t.shape for t in data.tactile] == [(120, 11), (150, 11), (120, 11)]
    assert [a.shape for a in data.audio] == [(9600,), (12000,), (9600,)]
    channels = [TekscanSectioner(data.layout, newtons_per_count=data.newtons_per_count)
                .fit_transform(t) for t in data.tactile]
    w = make_windows(channels, n_primer=50, horizon=20, stride=10, audio=data.audio,
                     audio_rate=data.audio_rate, tactile_rate=data.tactile_rate)
    assert w.X.shape[1:] == (50, 3) and np.bincount(w.trial).tolist() == [6, 9, 6]
    # equal lengths stack into the dataset's 3-D array
    (tmp_path / "trial1.asf").unlink()
    (tmp_path / "trial1.wav").unlink()
    same = load_recordings(tmp_path)
    assert same.tactile.shape == (2, 120, 11) and same.audio.shape == (2, 9600)


def test_folder_with_a_mask_and_section_names(tmp_path):
    _trial(tmp_path, "a", audio=False)
    mask = np.array([[-1, 0, 0, 0], [1, 1, 1, 1], [1, 1, 1, 1]])
    np.save(tmp_path / "mask.npy", mask)
    (tmp_path / "section_names.txt").write_text("thumb\npalm\n")
    data = load_recordings(tmp_path)
    assert data.layout.section_names == ("thumb", "palm") and data.layout.n_taxels == 11


@pytest.mark.parametrize("case, message", [
    ("empty", r"no recordings \(Tekscan exports"),
    ("grid", r"trial1.asf: the recording's grid is \(4, 4\) .* layout's is \(3, 4\)"),
    ("missing_audio", r"trial1.asf: no audio file of the same name"),
    ("orphan_audio", r"extra.wav: an audio file without a Tekscan export"),
    ("rate", r"trial1.asf: 50.0000 frames/s, while .*trial0.asf has 100.0000"),
])
def test_folder_errors_name_the_file(tmp_path, case, message):
    if case != "empty":
        _trial(tmp_path, "trial0")
    if case == "grid":
        _trial(tmp_path, "trial1", grid=(4, 4))
    elif case == "missing_audio":
        _trial(tmp_path, "trial1", audio=False)
    elif case == "orphan_audio":
        _trial(tmp_path, "trial1")
        write_audio(tmp_path / "extra.wav", np.zeros(10, np.float32), sample_rate=SR)
    elif case == "rate":
        write_tekscan(tmp_path / "trial1.asf", np.ones((50, 3, 4)), units="kPa",
                      seconds_per_frame=0.02)
        write_audio(tmp_path / "trial1.wav", np.zeros(SR * 2, np.float32), sample_rate=SR)
    with pytest.raises(ValueError, match=message):
        load_recordings(tmp_path, audio_offset=0.25)


def test_explicit_layout_and_flac(tmp_path):
    _trial(tmp_path, "t", audio=False)
    write_audio(tmp_path / "t.flac", np.zeros(SR * 2, np.float32), sample_rate=SR)
    layout = TekscanLayout.from_mask(np.array([[-1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]),
                                     ["pad"], row_spacing_mm=5.0, col_spacing_mm=4.0)
    data = load_recordings(tmp_path, layout=layout, audio_offset=0.0)
    assert data.layout is layout and data.audio.shape == (1, 120 * SR // RATE)
    with pytest.raises(ValueError, match="FLAC files have none"):
        write_audio(tmp_path / "x.flac", np.zeros(4, np.float32), sample_rate=SR,
                    start_time=1.0)
    a = read_audio(tmp_path / "t.flac")
    assert a.start_time is None and a.file_rate == SR


def test_import_stays_light():
    code = ("import sys, sktactile, sktactile.io; "
            "print(sorted(m for m in ('librosa', 'soundfile', 'mujoco', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_metrics_on_a_custom_layout_say_to_pass_it(tmp_path):
    from sktactile.metrics import cop_error

    _trial(tmp_path, "t", audio=False)
    data = load_recording(tmp_path / "t.asf")
    channels = TekscanSectioner(data.layout, newtons_per_count=1.0).fit_transform(data.tactile)
    y, p = channels[:, 1:], channels[:, :-1]
    with pytest.raises(ValueError, match=r"Unknown section 'sensor'; the sections are "
                                         r"\['section0'\]\. .*pass the layout .*layout="):
        cop_error(y, p, sections="sensor")
    assert cop_error(y, p, sections="sensor", layout=data.layout) == cop_error(y, p)
