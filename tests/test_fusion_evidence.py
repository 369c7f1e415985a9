"""Evidence of issue 6 on the simulated dataset (quick reproduction data).

The delta-target fusion lowers the palm CoP error against the tactile ESN for every
content, and the sound itself lowers the force error beyond a control hearing noise.
(The CoP gain is matched by that control: see ``docs/results.rst``.)
"""

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("librosa")

from sktactile.experiments import _studies  # noqa: E402


@pytest.mark.slow
def test_audio_lowers_palm_errors_for_every_content(tmp_path):
    # the quick reproduction's data and tuning: PSO on the water training trials only
    cfg = _studies.CONFIGS["quick"]
    water, _ = _studies.load_channels("water", cfg, data_home=str(tmp_path))
    train, _ = _studies.split_windows(water, cfg)
    params, _ = _studies.tune_esn(train, cfg)
    out = _studies.audio_study(cfg, params, data_home=str(tmp_path))
    for material, row in out["per_material"].items():
        tactile = row["tactile_only"]["cop_error_mm"]
        fused = row["audio_tactile_delta"]["cop_error_mm"]
        assert fused < tactile, (material, fused, tactile)
        assert row["audio_tactile_delta"]["weights_mean"] > 0.1  # the audio is used
        # what the sound itself adds: the same model hearing white noise (the control)
        # gets the CoP gain of the delta blend too, but not the force gain
        control = row["delta_noise_control"]["force_error_n"]
        assert row["audio_tactile_delta"]["force_error_n"] < control, material
