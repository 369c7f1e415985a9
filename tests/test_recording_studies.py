"""The studies on a folder of the user's recordings: ``reproduce --data DIR``."""

import json
import re

import numpy as np
import pytest

from sktactile.__main__ import main
from sktactile.experiments import reproduce
from sktactile.io import write_audio, write_tekscan

# the studies fit on the overlapping windows of one recording (tiny ones here): the ESN
# and the search say that their held-out errors cannot be kept apart (a warning the CLI
# shows; the tests run with warnings as errors)
pytestmark = [
    pytest.mark.filterwarnings("ignore:The .* training windows overlap:UserWarning"),
    pytest.mark.filterwarnings("ignore:The windows of X overlap:UserWarning"),
]

pytest.importorskip("soundfile")
pytest.importorskip("librosa")

RATE, SR = 100, 8000
MASK = np.array([[0, 0, 0, 1, 1, 1]] * 4)  # two sections side by side on a 4 x 6 grid
OPTIONS = {"n_primer": 50, "horizon": 60, "audio_offset": 0.0}


def _write_trials(folder, n_trials=4, n_frames=300, audio=True, seed=0):
    """kPa exports of a pressure blob swinging across the sheet, and its sound."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:4, 0:6]
    for k in range(n_trials):
        t = np.arange(n_frames) / RATE
        phase = rng.uniform(0, 2 * np.pi)
        x = 2.5 + 2.0 * np.sin(2 * np.pi * t / 1.5 + phase)
        frames = 40 * np.exp(-((cols[None] - x[:, None, None]) ** 2) / 2.0
                             - (rows[None] - 1.5) ** 2 / 4.0) + rng.uniform(0, 1, (n_frames, 4, 6))
        write_tekscan(folder / f"trial{k}.asf", frames, row_spacing=5.0, units="kPa",
                      seconds_per_frame=1 / RATE)
        if audio:
            n = n_frames * SR // RATE
            speed = np.abs(np.gradient(np.interp(np.arange(n) / SR, t, x)))
            sound = (rng.normal(size=n) * speed / speed.max() * 0.3).astype(np.float32)
            write_audio(folder / f"trial{k}.wav", sound, sample_rate=SR)
    np.save(folder / "mask.npy", MASK)
    (folder / "section_names.txt").write_text("left\nright\n")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    data = tmp_path_factory.mktemp("recordings")
    _write_trials(data)
    out = tmp_path_factory.mktemp("results")
    results = reproduce(str(out), mode="smoke", verbose=False, data=str(data),
                        data_options=OPTIONS)
    return out, results


def test_results_per_section_and_figures(study):
    out, results = study
    assert json.loads((out / "results.json").read_text()) == results
    assert results["data"]["sections"] == ["left", "right"]
    assert results["data"]["trials"] == ["trial0", "trial1", "trial2", "trial3"]
    assert results["config"]["source"] == "recordings"
    models = set(results["forecasting"])
    assert {"repeat_last", "linear_10ms", "esn_30", "mlp_30"} <= models
    for row in results["forecasting"].values():
        assert set(row["sections"]) == {"left", "right"}
        for sec in row["sections"].values():
            assert len(sec["cop_by_step_mm"]) == 60 and sec["cop_error_mm"] > 0
            assert sec["force_error_n"] >= 0
        # the summary is the mean over sections
        np.testing.assert_allclose(
            row["cop_error_mm"], np.mean([s["cop_error_mm"] for s in row["sections"].values()]))
    # the blob keeps swinging: the ESN beats holding the last frame on the CoP
    assert (results["forecasting"]["esn_30_direct"]["cop_error_mm"]
            < results["forecasting"]["repeat_last"]["cop_error_mm"])
    audio = results["audio"]
    assert {"tactile_only", "audio_tactile_delta"} <= set(audio)
    paired = audio["audio_tactile_delta"]["cop_vs_tactile"]
    lo, hi = paired["ci95"]
    assert lo <= paired["mean"] <= hi and paired["n_blocks"] == 2
    assert (out / "error_by_horizon.png").stat().st_size > 0
    assert (out / "section_errors.png").stat().st_size > 0


def test_one_recording_is_backtested(tmp_path):
    """One recording: fitted on its first half, forecast from origins over the second."""
    from sktactile.io import load_recordings
    from sktactile.preprocessing import TekscanSectioner

    data = tmp_path / "data"
    data.mkdir()
    _write_trials(data, n_trials=1, n_frames=600)
    results = reproduce(str(tmp_path / "out"), mode="smoke", verbose=False, data=str(data),
                        data_options=OPTIONS)
    stride, H = 30, 60  # the smoke run's stride, the horizon of OPTIONS
    origins = np.arange(300, 600 - H + 1, stride)
    assert results["evaluation"] == {"kind": "backtest", "recording": "trial0",
                                     "first_origin": 300, "stride": stride,
                                     "n_origins": origins.size, "update": "none"}
    assert results["n_test_windows"] == origins.size
    assert results["n_train_windows"] == len(range(0, 300 - 50 - H + 1, stride))
    assert "split_seconds" in results["audio"]["skipped"]
    models = set(results["forecasting"])
    assert {"repeat_last", "linear_10ms", "esn_30", "esn_30_direct", "mlp_30"} <= models
    for row in results["forecasting"].values():
        assert set(row["sections"]) == {"left", "right"}
        np.testing.assert_allclose(
            row["cop_error_mm"], np.mean([s["cop_error_mm"] for s in row["sections"].values()]))
    # persistence from each origin of the second half, by hand
    rec = load_recordings(data, audio_offset=0.0)
    channels = TekscanSectioner(rec.layout, newtons_per_count=rec.newtons_per_count
                                ).fit_transform(rec.tactile[0])
    truth = np.stack([channels[t : t + H] for t in origins])
    last = np.repeat(channels[origins - 1][:, None], H, axis=1)
    force = np.abs(truth - last)[..., 2::3]  # (origins, steps, sections)
    for k, name in enumerate(["left", "right"]):
        np.testing.assert_allclose(
            results["forecasting"]["repeat_last"]["sections"][name]["force_error_n"],
            force[..., k].mean())
    # the blob keeps swinging: the ESN beats holding the last frame on the CoP
    assert (results["forecasting"]["esn_30_direct"]["cop_error_mm"]
            < results["forecasting"]["repeat_last"]["cop_error_mm"])


def test_cli_on_recordings_without_audio(tmp_path, capsys):
    (tmp_path / "data").mkdir()
    _write_trials(tmp_path / "data", n_trials=2, audio=False)
    with pytest.warns(UserWarning, match="One trial trains"):
        code = main(["reproduce", "--smoke", "--no-plot", "--data", str(tmp_path / "data"),
                     "--output", str(tmp_path / "out"), "--n-primer", "50", "--horizon",
                     "60"])
    assert code in (0, None)
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert "audio" not in results and results["data"]["audio_rate_hz"] is None


@pytest.mark.parametrize("case, message", [
    ("empty", r"data: no recordings"),
    ("short_audio", r"trial1.wav: the audio is shorter than the touch"),
    ("layouts", r"trial1.asf: the recording's grid is \(5, 6\)"),
    ("short_trial", r"trial0.asf: 100 frames, shorter than one window of --n-primer \+ "
                    r"--horizon = 50 \+ 60 frames; .*lower --n-primer / --horizon"),
    ("one_trial", r"trial0.asf: one trial only, of 200 frames; .*--split-seconds"),
])
def test_cli_bad_input_names_the_file(tmp_path, capsys, case, message):
    folder = tmp_path / "data"
    folder.mkdir()
    if case != "empty":
        _write_trials(folder, n_trials=1 if case == "one_trial" else 2,
                      n_frames={"short_trial": 100, "one_trial": 200}.get(case, 300))
    if case == "short_audio":
        write_audio(folder / "trial1.wav", np.zeros(1000, np.float32), sample_rate=SR)
    if case == "layouts":
        write_tekscan(folder / "trial1.asf", np.ones((300, 5, 6)), units="kPa")
    code = main(["reproduce", "--smoke", "--no-plot", "--data", str(folder), "--output",
                 str(tmp_path / "out"), "--audio-offset", "0", "--n-primer", "50",
                 "--horizon", "60"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("sktactile reproduce --data: ")
    assert re.search(message, err), err
    assert not (tmp_path / "out" / "results.json").exists()


def test_studies_option_is_refused_with_data(tmp_path):
    with pytest.raises(ValueError, match="studies selects the simulated studies"):
        reproduce(str(tmp_path), data=str(tmp_path), studies=["table3"])


def test_cli_rejects_a_bad_audio_offset(tmp_path, capsys):
    from sktactile.__main__ import main

    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--data", str(tmp_path), "--audio-offset", "abc"])
    assert exc.value.code == 2
    assert "expected 'files' or a number of seconds, got 'abc'" in capsys.readouterr().err
