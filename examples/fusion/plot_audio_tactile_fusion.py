"""
=====================================================
Audio-tactile fusion against tactile-only forecasts
=====================================================

The microphone hears the content move before the skin feels all of it. The paper's
multimodal model (Section III-D) lets an audio ESN, which reads the Mel spectrogram of
the last 1.5 s of sound, predict the next 10 tactile steps, and blends that prediction
into the tactile ESN's open-loop rollout; the blend is fed back into the tactile
reservoir, so the correction carries over to the rest of the 3 s horizon.
:class:`~sktactile.fusion.WeightedFusion` implements it (see :ref:`fusion`). Here we
compare it with the tactile ESN alone on the simulated water trials.
"""

# %%
# Aligned windows
# ---------------
# :func:`~sktactile.fusion.make_audio_tactile_windows` cuts every trial into tactile
# primers and futures, and, for every window, the audio clip recorded during its primer
# (16 kHz, 1.5 s: 24000 samples). Both modalities travel in one
# :class:`~sktactile.fusion.AudioTactileWindows`, which can be indexed like an array.
import os

import matplotlib.pyplot as plt
import numpy as np
from sklearn.pipeline import make_pipeline

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import AudioESNForecaster, ESNRegressor
from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
from sktactile.metrics import cop_error, error_by_horizon, force_error
from sktactile.plotting import plot_error_by_horizon
from sktactile.preprocessing import MelSpectrogram, TekscanSectioner

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
if QUICK:
    data = fetch_bottle_rotation("water", quick=True)
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
channels = TekscanSectioner(data.layout).fit_transform(data.tactile)
w = make_audio_tactile_windows(channels, data.audio, audio_rate=data.audio_rate,
                               n_primer=150, horizon=300, stride=5 if QUICK else 10)
train = np.flatnonzero(w.trial < len(data.tactile) // 2)
test = np.flatnonzero(w.trial >= len(data.tactile) // 2)
print(w.X, "futures", w.y.shape)

# %%
# The two models
# --------------
# The tactile ESN is the one of the forecasting example. The audio model is a pipeline:
# 32 Mel bands in 0.1 s windows with 50 % overlap, then an
# :class:`~sktactile.esn.AudioESNForecaster` that predicts the palm's CoP x, CoP y and
# force (channels 0, 1, 2) for the next 10 steps in one shot. ``WeightedFusion`` fits
# both (as clones), then the 10 x 3 blend weights, step by step through the blended
# rollout.
tactile = ESNRegressor(200, spectral_radius=0.9, leak_rate=0.1, input_scaling=0.05,
                       alpha=10.0, noise=0.05, n_warmup=50, horizon=300, strategy="recursive",
                       target="absolute", random_state=0)
audio = make_pipeline(
    MelSpectrogram(sample_rate=data.audio_rate, window_length=0.1, overlap=0.5, n_mels=32),
    AudioESNForecaster(100, leak_rate=0.3, alpha=1.0, horizon=10, channels=(0, 1, 2),
                       random_state=0),
)
fusion = WeightedFusion(tactile, audio, dims=(0, 1, 2))
fusion.fit(w.X[train], w.y[train])
fused = fusion.predict(w.X[test])

tactile_only = ESNRegressor(**tactile.get_params()).fit(w.X.tactile[train], w.y[train])
alone = tactile_only.predict(w.X.tactile[test])
print("blend weights (rows: steps 1-10; columns: CoP x, CoP y, force):")
print(np.array2string(fusion.weights_, precision=2, suppress_small=True))

# %%
# Errors
# ------
# The palm's CoP and force errors over the first 100 ms (the steps the audio forecast
# covers) and over the whole 3 s.
y = w.y[test]
print(f"{'palm':<16}{'CoP 0.1 s':>11}{'force 0.1 s':>13}{'CoP 3 s':>10}{'force 3 s':>11}")
for name, pred in [("tactile only", alone), ("audio-tactile", fused)]:
    print(f"{name:<16}"
          f"{cop_error(y[:, :10], pred[:, :10], sections='palm'):>9.2f}mm"
          f"{force_error(y[:, :10], pred[:, :10], sections='palm'):>12.3f}N"
          f"{cop_error(y, pred, sections='palm'):>8.2f}mm"
          f"{force_error(y, pred, sections='palm'):>10.3f}N")

fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for ax, kind, unit in zip(axes, ["cop", "force"], ["CoP error (mm)", "force error (N)"],
                          strict=True):
    curves = {
        name: error_by_horizon(y[:, :50], pred[:, :50], kind=kind, sections="palm",
                               rate=100)
        for name, pred in [("tactile only", alone), ("audio-tactile", fused)]
    }
    plot_error_by_horizon(curves, ax=ax, ylabel=f"palm {unit}")
    ax.axvline(0.1, color="0.5", ls=":", lw=1)
axes[0].set_title("first 0.5 s; dotted: end of the audio forecast")
fig.tight_layout()

# %%
# Interpretation
# --------------
# The fitted weights say where the audio helps: a weight near 1 means the audio forecast
# replaces the tactile one for that step and channel, near 0 that it is ignored. On the
# simulated water the clearest gain is on the palm's force: the force column gets large
# weights and the fused force error over the first 100 ms is well below the tactile
# ESN's. The CoP changes less and not always for the better (compare the columns of the
# table): the sound of the sloshing says more about how hard the content hits than about
# where on the palm it sits. Only 10 of the 300 steps are blended, yet the blend is fed
# back into the reservoir, so its effect carries over to the rest of the rollout, for
# better or worse. The paper reports a clear gain on the CoP and little on the amplitude
# on its real recordings: how much each channel gains depends on what the sound of a
# content says about its motion, here that of a lumped simulation (see :ref:`datasets`
# for its limits). Only the audio recorded up to the prediction origin is used
# (``audio_steps=(0,)``), so this model can run live through
# :meth:`~sktactile.fusion.WeightedFusion.stream`.
