"""``python -m sktactile reproduce --data DIR`` on your own recordings, from the command line.

One long recording cut into trials (``--split-seconds``), a sensor that is not the hand
(an F-Scan insole with its mask and section names), the audio left out (``--no-audio``),
windows too long for the trials, the messages of the command line (they name its options,
never a Python keyword), and the one rule for raw counts on every path. The exports are
written by the library's own writer; pytest turns every warning into an error, so a run
that passes printed no warning.
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from sktactile.__main__ import OPTION_NAMES, main
from sktactile.experiments import _studies
from sktactile.io import (
    load_recording,
    load_recordings,
    read_tekscan,
    tekscan_to_taxels,
    write_audio,
    write_tekscan,
)
from sktactile.preprocessing import TekscanSectioner

# the studies fit on the overlapping windows of one recording (tiny ones here): the ESN
# and the search say that their held-out errors cannot be kept apart (a warning the CLI
# shows; the tests run with warnings as errors)
pytestmark = [
    pytest.mark.filterwarnings("ignore:The .* training windows overlap:UserWarning"),
    pytest.mark.filterwarnings("ignore:The windows of X overlap:UserWarning"),
]

pytest.importorskip("soundfile")

RATE, SR = 100, 8000
ROWS, COLS = 12, 5
SECTIONS = ["heel", "midfoot", "forefoot", "toes"]
# the keywords a message of the loader or the study can name that are not plain words
# (``horizon=``, ``audio=`` and ``studies=`` are caught by the ``name=`` check)
KEYWORDS = ("newtons_per_count", "sensel_area", "audio_offset", "audio_rate", "tactile_rate",
            "frame_gaps", "shape_from", "nan_policy", "rate_tolerance", "split_seconds",
            "n_primer")


def _insole():
    """The cells of a 12 x 5 insole (True) on its grid: the corners are off the sensor."""
    r, c = np.mgrid[0:ROWS, 0:COLS]
    half_width = np.where(r < 4, 1.6, 2.6)  # a narrow heel, a wide forefoot
    return np.abs(c - 2) <= half_width - 0.5 * (r == ROWS - 1)


def _foot_mask():
    """Section label of each cell: heel, midfoot, forefoot, toes from the back; -1 off it."""
    rows = np.arange(ROWS)[:, None] * np.ones((1, COLS), int)
    labels = np.digitize(rows, [4, 7, 10])
    return np.where(_insole(), labels, -1)


def _steps(n_frames, seed):
    """kPa frames of a foot rolling from heel to toes, a step every 1.1 s ('B' off the sole)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / RATE
    phase = (t / 1.1 + rng.uniform()) % 1.0
    centre = 1.0 + 10.0 * phase  # the load moves from the heel (row 1) to the toes (row 11)
    r = np.arange(ROWS)[None, :, None]
    load = 80 * np.exp(-((r - centre[:, None, None]) ** 2) / 3.0) * np.sin(np.pi * phase)[
        :, None, None] + rng.uniform(0, 1, (n_frames, ROWS, COLS))
    return np.where(_insole(), load, np.nan)


def _write_foot(folder, name, n_frames=300, *, seed=0, audio=False, **kw):
    kw = {"row_spacing": 5.08, "units": "KPa", "end_marker": True, "seconds_per_frame": 0.01,
          "comments": "F-Scan insole, left foot", **kw}
    write_tekscan(Path(folder) / f"{name}.asf", _steps(n_frames, seed), **kw)
    if audio:
        sound = np.random.default_rng(seed).normal(size=n_frames * SR // RATE) * 0.1
        write_audio(Path(folder) / f"{name}.wav", sound.astype(np.float32), sample_rate=SR)


def _describe(folder):
    np.save(Path(folder) / "mask.npy", _foot_mask())
    (Path(folder) / "section_names.txt").write_text("\n".join(SECTIONS) + "\n")


def _run(folder, out, *options):
    return main(["reproduce", "--smoke", "--no-plot", "--data", str(folder), "--output",
                 str(out), *options])


def _assert_no_third_party_output(text):
    assert "warning" not in text.lower(), text
    assert not re.search(r"site-packages|sklearn|scikit-learn", text), text


# ----------------------------------------------------------------- one long recording
def test_split_seconds_cuts_a_recording_into_trials(tmp_path):
    frames = _steps(530, 0)
    write_tekscan(tmp_path / "walk.asf", frames, row_spacing=5.08, units="KPa")
    sound = np.zeros(530 * SR // RATE, np.float32)
    sound[int(3.37 * SR)] = 1.0  # heard at frame 337: part 3 (frames 300-449), frame 37
    write_audio(tmp_path / "walk.wav", sound, sample_rate=SR)
    data = load_recording(tmp_path / "walk.asf", tmp_path / "walk.wav", audio_offset=0.0,
                          split_seconds=1.5)
    assert data.trial_names == ["walk_part1", "walk_part2", "walk_part3"]
    assert data.tactile.shape == (3, 150, int(_insole().sum()))
    whole = load_recording(tmp_path / "walk.asf")
    np.testing.assert_array_equal(data.tactile[1], whole.tactile[0, 150:300])
    np.testing.assert_allclose(data.time_s, np.arange(150) / RATE)
    split = data.metadata[2]["split"]
    assert (split["first_frame"], split["n_parts"], split["dropped_frames"]) == (300, 3, 80)
    assert data.audio.shape == (3, 150 * SR // RATE)
    assert int(np.argmax(data.audio[2])) == 37 * SR // RATE and data.audio[:2].max() == 0
    # the folder loader cuts every recording alike
    folder = load_recordings(tmp_path, audio_offset=0.0, split_seconds=2.5)
    assert folder.trial_names == ["walk_part1", "walk_part2"]
    with pytest.raises(ValueError, match=r"walk.asf: 530 frames \(5.30 s at 100 Hz\), shorter "
                                         r"than one trial of split_seconds=6.0 \(600 frames\)"):
        load_recording(tmp_path / "walk.asf", split_seconds=6.0)
    # options are checked before any file is read
    with pytest.raises(ValueError, match=r"split_seconds must be a positive number \(s\), "
                                         r"got -1"):
        load_recording(tmp_path / "missing.asf", split_seconds=-1)


def test_cli_one_long_recording_is_backtested_or_split(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    _write_foot(data, "session", n_frames=900)
    _describe(data)
    # as it is: fitted on its first half, forecast from origins over the second half
    assert _run(data, tmp_path / "whole", "--n-primer", "50", "--horizon", "60") == 0
    captured = capsys.readouterr()
    _assert_no_third_party_output(captured.out + captured.err)
    results = json.loads((tmp_path / "whole" / "results.json").read_text())
    assert results["evaluation"] == {"kind": "backtest", "recording": "session",
                                     "first_origin": 450, "stride": 30, "n_origins": 14,
                                     "update": "none"}
    assert results["n_train_windows"] == 12 and results["n_test_windows"] == 14
    row = results["forecasting"]["esn_30_direct"]
    assert set(row["sections"]) == set(SECTIONS) and np.isfinite(row["cop_error_mm"])
    # cut into trials: the split by trial
    code = _run(data, tmp_path / "out", "--n-primer", "50", "--horizon", "60",
                "--split-seconds", "2.2")
    captured = capsys.readouterr()
    assert code == 0, captured.err
    _assert_no_third_party_output(captured.out + captured.err)
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["data"]["trials"] == [f"session_part{k}" for k in (1, 2, 3, 4)]
    assert results["data"]["lengths"] == [220] * 4
    assert [part["first_frame"] for part in results["data"]["split"]] == [0, 220, 440, 660]
    assert results["config"]["load_options"]["split_seconds"] == 2.2
    assert results["data"]["sections"] == SECTIONS
    row = results["forecasting"]["esn_30_direct"]
    assert set(row["sections"]) == set(SECTIONS) and np.isfinite(row["cop_error_mm"])
    # a length that leaves one trial says so
    assert _run(data, tmp_path / "out2", "--split-seconds", "6") == 2
    assert "--split-seconds cut the recording into one trial of 600 frames: give a shorter " \
           "length" in capsys.readouterr().err


# ------------------------------------------------------------ a sensor that is not the hand
def test_cli_two_fscan_exports_of_a_foot_sensor_tuned(tmp_path, capsys, monkeypatch):
    """Two trials: one trains (with a warning), so the tuning folds are purged blocks of its
    windows, or KFold where they are too few (no groups)."""
    data = tmp_path / "data"
    data.mkdir()
    for k in range(2):
        _write_foot(data, f"walk{k}", n_frames=330, seed=k)
    _describe(data)
    # the smoke run with a tiny tuning budget: the searches run (and split as they must)
    monkeypatch.setitem(_studies.CONFIGS["smoke"], "tune", {"n_particles": 2, "n_iter": 1})
    with pytest.warns(UserWarning, match="One trial trains, 1 test: .*--split-seconds"):
        code = _run(data, tmp_path / "out", "--n-primer", "50", "--horizon", "60")
    captured = capsys.readouterr()
    assert code == 0, captured.err
    _assert_no_third_party_output(captured.out + captured.err)
    # the searches report as they go: each iteration, then the best and the time taken
    assert re.search(r"\[PSOSearchCV\] iteration 1/1: 2 new candidates, .* s elapsed",
                     captured.out)
    assert re.search(r"\[PSOSearchCV\] done: 2 candidates, best score", captured.out)
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["esn_params_source"] == "PSOSearchCV"
    assert results["data"]["sections"] == SECTIONS
    assert results["data"]["n_taxels"] == int(_insole().sum())
    assert results["data"]["units"] == ["KPa", "KPa"]
    for row in results["forecasting"].values():
        assert set(row["sections"]) == set(SECTIONS)
        assert all(len(s["cop_by_step_mm"]) == 60 for s in row["sections"].values())


def test_tuning_passes_groups_only_to_a_splitter_that_uses_them():
    from sklearn.model_selection import GroupKFold, KFold, TimeSeriesSplit
    from sklearn.utils import Bunch

    # one trial: windows cut at stride 2 from one recording overlap 4 neighbours on each
    # side (10-step windows): purged folds in time order, 4 windows apart
    series = np.arange(60, dtype=float)[:, None]
    starts = np.arange(0, 50, 2)
    X = np.stack([series[s : s + 6] for s in starts])
    y = np.stack([series[s + 6 : s + 10] for s in starts])
    one = Bunch(X=X, y=y, groups=np.zeros(len(starts), int))
    cv, kw = _studies.trial_cv(one)
    assert isinstance(cv, TimeSeriesSplit) and cv.gap == 4 and kw == {}
    for train, test in cv.split(X):
        assert test.min() - train.max() > 4  # no fitted window shares a held-out sample
    # too few windows for the gap: KFold(2), whose overlap the search warns of
    few = Bunch(X=X[:12], y=y[:12], groups=np.zeros(12, int))
    cv, kw = _studies.trial_cv(few)
    assert isinstance(cv, KFold) and kw == {}
    groups = np.array([0, 0, 1, 1])
    cv, kw = _studies.trial_cv(Bunch(X=X[:4], y=y[:4], groups=groups))
    assert isinstance(cv, GroupKFold) and kw["groups"] is groups


# ----------------------------------------------------------------------------- no audio
def test_no_audio_leaves_the_audio_files_out(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    for k in range(2):
        _write_foot(data, f"walk{k}", seed=k, audio=k == 0)  # one trial lacks its audio
    write_audio(data / "notes.wav", np.zeros(100, np.float32), sample_rate=SR)
    with pytest.raises(ValueError, match=r"notes.wav: an audio file without a Tekscan export"
                                         r".* \(audio=False\)"):
        load_recordings(data)
    quiet = load_recordings(data, audio=False)
    assert quiet.audio is None and quiet.audio_rate is None
    assert [f["audio"] for f in quiet.filenames] == [None, None]
    assert _run(data, tmp_path / "out", "--n-primer", "50", "--horizon", "60") == 2
    assert "(--no-audio)" in capsys.readouterr().err
    with pytest.warns(UserWarning, match="One trial trains"):
        code = _run(data, tmp_path / "out", "--n-primer", "50", "--horizon", "60",
                    "--no-audio")
    assert code == 0, capsys.readouterr().err
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert "audio" not in results and results["data"]["audio_rate_hz"] is None


# ------------------------------------------------------------------- trials too short
@pytest.mark.parametrize("n_frames, options, message", [
    # one window per trial, so one training window: the fits need 2
    (100, ["--n-primer", "50", "--horizon", "50"],
     r"the 1 training trial\(s\) give 1 window\(s\) of --n-primer \+ --horizon = 50 \+ 50 "
     r"frames .*the models need at least 2 to learn from.*Lower --n-primer or --horizon"),
    (300, ["--n-primer", "3", "--horizon", "60"],
     r"too short for the ESNs: the direct ESN reads the last 4 frames .*--n-primer >= 4"),
    (300, ["--n-primer", "20", "--horizon", "20"],
     r"recursive one learns after a warm-up of 50 frames \(--n-primer \+ --horizon >= 52\)"),
    (300, ["--n-primer", "0", "--horizon", "60"],
     r"--n-primer must be a whole number of frames >= 1, got 0"),
    (100, ["--n-primer", "60", "--horizon", "60"],
     r"walk0.asf: 100 frames, shorter than one window of --n-primer \+ --horizon = 60 \+ 60"),
])
def test_cli_windows_too_long_for_the_trials(tmp_path, capsys, monkeypatch, n_frames,
                                             options, message):
    data = tmp_path / "data"
    data.mkdir()
    for k in range(2):
        _write_foot(data, f"walk{k}", n_frames=n_frames, seed=k)

    def no_work(*args, **kwargs):
        raise AssertionError("a model was tuned before the windows were checked")

    monkeypatch.setattr(_studies, "tune_esn", no_work)
    monkeypatch.setitem(_studies.CONFIGS["smoke"], "tune", {"n_particles": 2, "n_iter": 1})
    assert _run(data, tmp_path / "out", *options) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert not (tmp_path / "out" / "results.json").exists()


def test_audio_study_windows_and_fusion_folds(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    for k in range(2):
        _write_foot(data, f"walk{k}", n_frames=160, seed=k, audio=True)
    options = ["--audio-offset", "0", "--n-primer", "50", "--horizon", "50"]
    # 3 training windows: a fold of the fusion would fit the audio ESN on 1
    assert _run(data, tmp_path / "out", *options) == 2
    assert re.search(r"give 3 window\(s\) .* each fold of the audio-tactile fusion leaves 1 to "
                     r"learn from \(2 needed\)", capsys.readouterr().err)
    assert _run(data, tmp_path / "out", "--audio-offset", "0", "--n-primer", "50",
                "--horizon", "5") == 2
    assert re.search(r"too short for the audio study: .*--horizon >= 10.*\(--no-audio\)",
                     capsys.readouterr().err)


# ------------------------------------------------ the messages name the command line's options
def _trigger(folder, case):
    """Write a folder that makes ``case`` fail; return the extra options of the run."""
    _describe(folder)
    seeds = (0, 1)
    if case == "raw":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k, units="RAW")
    elif case == "negative_calibration":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k, units="RAW")
        return ["--newtons-per-count", "-0.007"]
    elif case == "calibrated":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k)
        return ["--newtons-per-count", "0.007"]
    elif case == "gaps":
        frames = _steps(300, 0)
        write_tekscan(folder / "walk0.asf", frames[np.r_[0:100, 103:300]], units="KPa",
                      row_spacing=5.08, frame_numbers=np.r_[1:101, 104:301],
                      header={"END_FRAME": 300})
        _write_foot(folder, "walk1", seed=1)
    elif case == "repeated":
        frames = _steps(300, 0)
        write_tekscan(folder / "walk0.asf", frames, units="KPa", row_spacing=5.08,
                      frame_numbers=np.r_[1:51, 50:300])
        _write_foot(folder, "walk1", seed=1)
        return ["--frame-gaps", "interpolate"]
    elif case == "rows":
        _write_foot(folder, "walk0", header={"ROWS": ROWS + 1})
        _write_foot(folder, "walk1", seed=1)
    elif case == "b_cells":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k)
        np.save(folder / "mask.npy", np.digitize(np.mgrid[0:ROWS, 0:COLS][0], [4, 7, 10]))
    elif case == "no_rate":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k, seconds_per_frame=None)
    elif case == "no_area":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k,
                        header={"SENSEL_AREA": None, "ROW_SPACING": None, "COL_SPACING": None})
    elif case == "rates":
        _write_foot(folder, "walk0")
        _write_foot(folder, "walk1", seed=1, seconds_per_frame=0.0101)
    elif case == "start_time":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k, audio=True)
        return ["--audio-offset", "files"]
    elif case == "missing_audio":
        _write_foot(folder, "walk0", audio=True)
        _write_foot(folder, "walk1", seed=1)
    elif case == "one_trial":
        _write_foot(folder, "walk0", n_frames=200)  # shorter than two windows of 110
    elif case == "studies":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k)
        return ["--studies", "table3"]
    elif case == "negative":
        frames = _steps(300, 0)
        frames[7, 5, 2] = -3.0
        write_tekscan(folder / "walk0.asf", frames, units="KPa", row_spacing=5.08)
        _write_foot(folder, "walk1", seed=1)
    elif case == "mask_names":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k)
        (folder / "section_names.txt").write_text("heel\ntoes\n")
    elif case == "mask_shape":
        for k in seeds:
            _write_foot(folder, f"walk{k}", seed=k)
        np.save(folder / "mask.npy", _foot_mask()[:-1])
    return []


@pytest.mark.parametrize("case, message", [
    ("raw", r"walk0.asf holds raw counts \(UNITS 'RAW'\): .*calibration, --newtons-per-count"),
    ("negative_calibration", r"--newtons-per-count must be a positive number"),
    ("calibrated", r"walk0.asf is calibrated .*--newtons-per-count applies to raw counts only"),
    ("gaps", r"walk0.asf: 3 frame\(s\) missing .*first: 3 after frame 100, line \d+.*"
             r"--frame-gaps interpolate .* or --frame-gaps keep"),
    ("repeated", r"walk0.asf: frames repeated or out of order .*remove them from the export, "
                 r"or pass --frame-gaps keep"),
    ("rows", r"walk0.asf: line 1: the header's ROWS 13 contradicts the data.*--shape-from data"),
    ("b_cells", r"walk0.asf: \d+ taxel\(s\) .* 'B' cells .*fix the mask \(-1 on those cells\) "
                r"or pass --nan-policy zero\. The mask is .*mask.npy"),
    ("no_rate", r"walk0.asf: no frame rate .*pass --tactile-rate"),
    ("no_area", r"walk0.asf is a pressure export .*add SENSEL_AREA to its header, or pass "
                r"--sensel-area"),
    ("rates", r"walk1.asf: 99.0099 frames/s, .* more than --rate-tolerance 0.001 apart"),
    ("start_time", r"walk0.asf: no start time in the file .*--audio-offset files cannot align "
                   r"the audio; pass --audio-offset in seconds"),
    ("missing_audio", r"walk1.asf: no audio file of the same name .*\(--no-audio\)"),
    ("one_trial", r"walk0.asf: one trial only, of 200 frames; .* at least two windows of "
                  r"--n-primer \+ --horizon = 50 \+ 60 = 110 frames: .*--split-seconds"),
    ("studies", r"--studies selects the simulated studies; on recordings \(--data\) .* "
                r"leave --studies out"),
    ("negative", r"walk0.asf: negative values \(first: -3 in frame 8, row 5, column 2\); .*"
                 r"fix the export"),
    ("mask_names", r"section_names.txt names 2 section\(s\), .*mask.npy has labels 0 \.\. 3"),
    ("mask_shape", r"mask.npy has shape \(11, 5\), the grid of .*walk0.asf is \(12, 5\)"),
])
def test_cli_messages_name_options(tmp_path, capsys, case, message):
    data = tmp_path / "data"
    data.mkdir()
    extra = _trigger(data, case)
    assert _run(data, tmp_path / "out", "--n-primer", "50", "--horizon", "60", *extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("sktactile reproduce --data: ")
    assert re.search(message, err), err
    # a setting is named by its option, never by the Python keyword
    for keyword in KEYWORDS:
        assert keyword not in err, (keyword, err)
    assert not re.search(r"\b[a-z_]+=", err), err


def test_the_python_api_names_its_keywords(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    _trigger(data, "gaps")
    with pytest.raises(ValueError, match=r"frame_gaps='interpolate' .* frame_gaps='keep'"):
        load_recordings(data)
    with pytest.raises(ValueError, match=r"rate_tolerance must be a number >= 0"):
        load_recordings(data, rate_tolerance=-1)


def test_every_named_keyword_is_an_option_of_the_command_line():
    """The keywords the messages spell (``spell("...")``) are all in the CLI's table."""
    root = Path(__file__).resolve().parents[1] / "sktactile"
    spelled = set()
    for path in [*root.glob("io/*.py"), *root.glob("experiments/*.py")]:
        spelled |= set(re.findall(r"spell\(['\"](\w+)['\"]", path.read_text()))
    assert {"newtons_per_count", "frame_gaps", "split_seconds", "audio"} <= spelled
    assert spelled <= set(OPTION_NAMES), spelled - set(OPTION_NAMES)


def test_cli_data_must_be_a_folder(tmp_path, capsys):
    assert _run(tmp_path / "nowhere", tmp_path / "out") == 2
    assert re.search(r"nowhere: not a folder; --data is the folder of your recordings",
                     capsys.readouterr().err)
    with pytest.raises(ValueError, match=r"nowhere: not a folder; folder is the folder"):
        load_recordings(tmp_path / "nowhere")


def test_options_of_data_need_data(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--smoke", "--split-seconds", "3"])
    assert exc.value.code == 2
    assert "--split-seconds: options of --data DIR" in capsys.readouterr().err


def test_help_lists_every_option_of_the_table(capsys):
    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    out = capsys.readouterr().out
    for option in OPTION_NAMES.values():
        assert option in out


# ---------------------------------------------------------------- one rule for raw counts
def test_raw_counts_need_a_calibration_on_every_path(tmp_path, capsys):
    """Counts read from a file become newtons only with the calibration you give."""
    counts = np.full((150, 2, 3), 100.0)
    write_tekscan(tmp_path / "raw.asf", counts, units="RAW")
    rec = read_tekscan(tmp_path / "raw.asf")
    from sktactile.io import layout_from_recording, tekscan_to_newtons

    layout = layout_from_recording(rec)
    # reader -> taxels: the units must be said, and newtons need the calibration
    with pytest.raises(ValueError, match=r"raw.asf holds raw counts .*never assumes"):
        tekscan_to_taxels(rec, layout)
    with pytest.raises(ValueError, match=r"holds raw counts .*newtons_per_count"):
        tekscan_to_taxels(rec, layout, units="newtons")
    with pytest.raises(ValueError, match=r"holds raw counts .*newtons_per_count"):
        tekscan_to_newtons(rec)
    newtons = tekscan_to_taxels(rec, layout, units="newtons", newtons_per_count=0.01)
    force = TekscanSectioner(layout, newtons_per_count=1.0).fit_transform(newtons)[:, 2]
    np.testing.assert_allclose(force, 6 * 100 * 0.01)
    native = tekscan_to_taxels(rec, layout, units="native")
    force = TekscanSectioner(layout, newtons_per_count=0.01).fit_transform(native)[:, 2]
    np.testing.assert_allclose(force, 6.0)
    # the loaders
    with pytest.raises(ValueError, match=r"raw.asf holds raw counts .*newtons_per_count"):
        load_recording(tmp_path / "raw.asf")
    data = load_recordings(tmp_path, newtons_per_count=0.01)
    np.testing.assert_allclose(data.tactile, 1.0)
    # the command line
    assert main(["reproduce", "--smoke", "--no-plot", "--data", str(tmp_path), "--output",
                 str(tmp_path / "out")]) == 2
    assert "holds raw counts (UNITS 'RAW'): converting them to newtons needs your sensor's " \
           "calibration, --newtons-per-count" in capsys.readouterr().err
    # the simulated skin's counts keep their definition (0.007 N per count), no warning
    sim = np.zeros((3, 1050), np.uint8)
    sim[:, 25] = 100
    assert TekscanSectioner().fit_transform(sim)[0, 2] == pytest.approx(0.7)
