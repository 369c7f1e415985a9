"""The reproduction command: a smoke-sized run writes a complete results.json."""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco")

from sktactile.experiments import (
    _studies,  # noqa: E402
    reproduce,  # noqa: E402
)

# the studies fit on the overlapping windows of one recording (tiny ones here): the ESN
# and the search say that their held-out errors cannot be kept apart (a warning the CLI
# shows; the tests run with warnings as errors)
pytestmark = [
    pytest.mark.filterwarnings("ignore:The .* training windows overlap:UserWarning"),
    pytest.mark.filterwarnings("ignore:The windows of X overlap:UserWarning"),
]

ERROR_KEYS = {"cop_error_mm", "cop_error_std", "force_error_n", "force_error_std"}


@pytest.fixture(scope="module")
def smoke_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    home = tmp_path_factory.mktemp("data")
    results = reproduce(str(out), mode="smoke", verbose=False, data_home=str(home),
                        studies=["table3", "materials", "frequency", "audio", "slip"])
    return out, home, results


@pytest.mark.slow  # the smoke run simulates its data
def test_results_json_schema(smoke_results):
    out, _, results = smoke_results
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk == results
    models = {row["model"] for row in results["table3"]}
    assert {"linear_10ms", "esn_30", "mlp_1", "mlp_30"} <= models
    for row in results["table3"]:
        assert ERROR_KEYS <= set(row) and isinstance(row["n_weights"], int)
        assert row["cop_error_mm"] > 0 and row["force_error_n"] > 0
    # weights are counted from the fitted models
    rows = {row["model"]: row for row in results["table3"]}
    assert rows["linear_10ms"]["n_weights"] == 2
    assert rows["esn_30"]["n_weights"] == (1 + 30 + 39) * 39
    assert rows["mlp_1"]["n_weights"] == (150 * 39 + 1) + 2 * 300 * 39
    assert set(results["materials"]) == set(_studies.MATERIALS)
    for per in results["materials"].values():
        assert set(per) == {"specific", "generalized", "subset"}
        for kind in per.values():
            assert {"cop_error_mm", "force_error_n"} <= set(kind)
    assert {"tactile_only", "audio_tactile", "per_material"} <= set(results["audio"])
    assert set(results["audio"]["per_material"]) == set(_studies.MATERIALS)
    for row in results["audio"]["per_material"].values():
        assert set(row["first_audio_steps"]) == {"repeat_last", "tactile_only", "audio"}
        for name in ("audio_tactile", "audio_tactile_delta", "audio_tactile_offline",
                     "delta_noise_control"):
            paired = row[name]["cop_vs_tactile"]
            # the paired mean is the difference of the reported means (same windows)
            np.testing.assert_allclose(
                paired["mean"],
                row[name]["cop_error_mm"] - row["tactile_only"]["cop_error_mm"], atol=1e-9)
            lo, hi = paired["ci95"]
            # smoke data: the windows (450 steps) of the 1 test trial (600 steps) all start
            # in its first rotation, one block
            assert lo <= hi and paired["n_blocks"] == 1
    freq = results["frequency"]
    assert set(freq["per_period"]) == {f"{p:g}" for p in _studies.CONFIGS["smoke"]["periods"]}
    assert [freq["per_period"][k]["subset"]["seen"] for k in ("2.5", "3", "3.5")] == [
        True, False, True]
    assert [row["horizon_ms"] for row in results["slip"]] == [10, 30, 50]
    for row in results["slip"]:
        counts = [row["early"], row["on_time"], row["late"], row["no_close"]]
        assert all(isinstance(c, int) for c in counts) and sum(counts) == 2  # 1 trial a side
    assert results["config"]["mode"] == "smoke" and results["versions"]["numpy"]
    assert (out / "fig9_materials.png").stat().st_size > 1000


@pytest.mark.slow  # the smoke run simulates its data
def test_reported_esn_error_recomputes(smoke_results):
    # the reported ESN row is the palm error of the 30-unit ESN on the test trials
    _, home, results = smoke_results
    cfg = _studies.CONFIGS["smoke"]
    channels, _ = _studies.load_channels("water", cfg, data_home=str(home))
    train, test = _studies.split_windows(channels, cfg)
    esn = _studies.make_esn(results["config"]["esn_params"]).fit(train.X, train.y)
    expected = _studies.palm_errors(test.y, esn.predict(test.X))
    row = next(r for r in results["table3"] if r["model"] == "esn_30")
    for key, value in expected.items():
        assert row[key] == pytest.approx(value, rel=1e-9)
    assert np.isfinite(list(expected.values())).all()


def test_cli_rejects_unknown_study():
    proc = subprocess.run(
        [sys.executable, "-m", "sktactile", "reproduce", "--smoke", "--studies", "nope"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2 and "invalid choice: 'nope'" in proc.stderr


@pytest.mark.slow  # the smoke run simulates its data
def test_tune_audio(smoke_results):
    from sktactile.esn import AudioESNForecaster
    from sktactile.fusion import make_audio_tactile_windows
    from sktactile.preprocessing import MelSpectrogram

    _, home, _ = smoke_results
    cfg = _studies.CONFIGS["smoke"]
    channels, bunch = _studies.load_channels("water", cfg, data_home=str(home))
    train = make_audio_tactile_windows(channels, bunch.audio, audio_rate=bunch.audio_rate,
                                       n_primer=150, horizon=300, stride=30)
    mel = MelSpectrogram(sample_rate=bunch.audio_rate, window_length=0.1, overlap=0.5,
                         n_mels=32)
    default = _studies.tune_audio(train, mel, cfg)  # no tuning budget: the defaults
    assert isinstance(default, AudioESNForecaster)
    assert default.get_params() == AudioESNForecaster(
        n_reservoir=100, horizon=10, channels=(0, 1, 2), random_state=0).get_params()
    budget = dict(cfg, tune={"n_particles": 3, "n_iter": 2})
    tuned = [_studies.tune_audio(train, mel, budget, audio_target="delta") for _ in range(2)]
    assert tuned[0].get_params() == tuned[1].get_params()  # deterministic
    p = tuned[0].get_params()
    assert 1e-6 <= p["alpha"] <= 1e4 and len(p["input_scaling"]) == 4
    assert 0.01 <= p["spectral_radius"] <= 1.0 and p["alpha"] != default.alpha


@pytest.mark.parametrize("strategy", ["recursive", "direct"])
def test_tune_esn_searches_the_space_of_its_strategy(monkeypatch, strategy):
    """Each ESN of the reproduction is tuned over the space of its own strategy (without
    the connectivity); the direct one keeps alpha="auto" and reads no more frames than its
    primers hold; integer settings come back as integers."""
    import sktactile.model_selection as ms
    from sktactile.datasets._synthetic import make_quasi_periodic
    from sktactile.preprocessing import make_windows

    seen = []

    class Recording(ms.PSOSearchCV):
        def __init__(self, estimator, param_distributions, **kw):
            seen.append((estimator, dict(param_distributions)))
            super().__init__(estimator, param_distributions, **kw)

    monkeypatch.setattr(ms, "PSOSearchCV", Recording)
    trials = make_quasi_periodic(2, 120, random_state=0)  # (2, 120, 39)
    # the recursive ESN learns after its n_warmup=50 steps
    n_primer = 6 if strategy == "direct" else 60
    train = make_windows(trials, n_primer=n_primer, horizon=10, stride=8)
    cfg = dict(_studies.CONFIGS["smoke"], tune={"n_particles": 2, "n_iter": 1})
    best, history = _studies.tune_esn(train, cfg, strategy=strategy, horizon=10)
    (esn, space), = seen
    expected = ms.tactile_esn_space(strategy=strategy)
    del expected["connectivity"]
    if strategy == "direct":
        expected["n_readout_frames"] = (1, 6)  # capped at the primer's 6 frames
    assert space == expected and esn.strategy == strategy
    assert esn.alpha == "auto" if strategy == "direct" else "alpha" in space
    assert set(best) == set(space) and len(history) == 2
    assert all(type(v) is (int if isinstance(space[k][0], int) else float)
               for k, v in best.items())


def test_without_torch_the_lstm_rows_are_skipped_with_a_message(
        tmp_path, monkeypatch, capsys, stand_in_simulator):
    """``.[all]`` leaves torch out: Table III then runs without its LSTM rows and says so;
    LSTMForecaster.fit names the extra to install."""
    from sktactile.baselines import LSTMForecaster

    monkeypatch.setitem(sys.modules, "torch", None)  # import torch raises ImportError
    cfg = dict(_studies.CONFIGS["smoke"], stride=150)  # a few windows: every row, fast
    rows = _studies.table3_study(cfg, _studies.DEFAULT_ESN_PARAMS, data_home=str(tmp_path))
    models = [row["model"] for row in rows]
    assert "mlp_30" in models and not any(m.startswith("lstm") for m in models)
    assert ("torch is not installed: the LSTM rows are skipped (pip install "
            "'sktactile[torch]')") in capsys.readouterr().out
    X = np.zeros((4, 10, 3))
    with pytest.raises(ImportError, match=r"'torch' is required for LSTMForecaster.fit but "
                                          r"is not installed: .*sktactile\[torch\]"):
        LSTMForecaster(4, horizon=5).fit(X, X)


def test_paired_difference():
    # two blocks of two windows: block means -1 and +2, the mean over windows 0.5
    a = np.array([1.0, 1.0, 5.0, 3.0])
    b = np.array([2.0, 2.0, 2.0, 2.0])
    out = _studies.paired_difference(a, b, np.array([7, 7, 9, 9]), n_boot=500)
    assert out["mean"] == 0.5 and out["blocks_lower"] == 1 and out["n_blocks"] == 2
    # resampling two blocks: means of (-1, -1), (-1, 2), (2, 2) -> the interval's ends
    assert out["ci95"] == [-1.0, 2.0]
    rng = np.random.default_rng(0)
    same = _studies.paired_difference(rng.normal(size=400), rng.normal(size=400),
                               np.repeat(np.arange(40), 10))
    assert same["ci95"][0] < 0 < same["ci95"][1]  # no difference: the interval holds 0
    shifted = _studies.paired_difference(rng.normal(size=400) - 1, rng.normal(size=400),
                                  np.repeat(np.arange(40), 10))
    assert shifted["ci95"][1] < 0 and shifted["blocks_lower"] >= 35
