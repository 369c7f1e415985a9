"""
=======================================================
The simulated bottle dataset: four contents
=======================================================

:func:`~sktactile.datasets.fetch_bottle_rotation` simulates the paper's experiment with
MuJoCo: a hand wearing the Tekscan skin holds a bottle while the wrist swings it through
120 degrees every 3 s, and the content moves inside. The four contents of the paper,
water (700 g), slurry (750 g), rice (500 g) and gummies (450 g), are modelled by
equivalent mechanical models (a sloshing spring, an over-damped mass, a stick-slip mass,
soft sticky spheres; see :ref:`datasets` for the model and its limits).

This example draws the analogues of the paper's Fig. 4 (the centre of pressure and force
over a rotation, for each content) and Fig. 5 (what the contents sound like, here as Mel
spectrograms).
"""

# %%
# Generating the data
# -------------------
# Each material is generated once and cached under :func:`~sktactile.datasets.get_data_home`;
# the quick set has 2 trials of 2 rotations, the default set the paper's 4 trials of 10.
import os

import matplotlib.pyplot as plt
import numpy as np

from sktactile.datasets import MATERIALS, fetch_bottle_rotation
from sktactile.preprocessing import MelSpectrogram, TekscanSectioner

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
datasets = {
    m: fetch_bottle_rotation(m, quick=True) if QUICK
    else fetch_bottle_rotation(m, n_trials=4, n_rotations=4)
    for m in MATERIALS
}
first = datasets["water"]
print(f"tactile {first.tactile.shape} {first.tactile.dtype} at {first.tactile_rate} Hz, "
      f"audio {first.audio.shape} at {first.audio_rate} Hz")

# %%
# CoP and force over a rotation (Fig. 4)
# --------------------------------------
# The 39 channels of every frame are folded by rotation (300 frames of 3 s, starting with
# the wrist level and turning up): the line is the mean over all rotations of all trials,
# the band one standard deviation. We show the palm's CoP across the palm, its force, and
# the total force on the fingers.
sectioner = TekscanSectioner(first.layout)
period = int(round(3.0 * first.tactile_rate))
names = list(first.layout.feature_names())
finger_force = [i for i, n in enumerate(names) if n.endswith("_force") and n != "palm_force"]
panels = {
    "palm CoP x (mm)": lambda ch: ch[..., names.index("palm_cop_x")],
    "palm force (N)": lambda ch: ch[..., names.index("palm_force")],
    "finger force (N)": lambda ch: ch[..., finger_force].sum(axis=-1),
}
phase = np.arange(period) / first.tactile_rate
fig, axes = plt.subplots(len(panels), 1, figsize=(7, 7), sharex=True)
for k, (material, data) in enumerate(datasets.items()):
    channels = sectioner.fit_transform(data.tactile)
    n_rot = channels.shape[1] // period
    cycles = channels[:, : n_rot * period].reshape(-1, period, channels.shape[-1])
    for ax, (label, get) in zip(axes, panels.items(), strict=True):
        values = get(cycles)
        mean, std = values.mean(axis=0), values.std(axis=0)
        ax.plot(phase, mean, color=f"C{k}", label=material)
        ax.fill_between(phase, mean - std, mean + std, color=f"C{k}", alpha=0.2, lw=0)
        ax.set_ylabel(label)
angle = first.wrist_angle[0, :period]
twin = axes[0].twinx()
twin.plot(phase, angle, color="0.6", ls=":", lw=1)
twin.set_ylabel("wrist (deg, dotted)")
axes[0].legend(ncol=4, fontsize="small", loc="lower left")
axes[-1].set_xlabel("time in the rotation (s)")
fig.tight_layout()

# %%
# The sound of the contents (Fig. 5)
# ----------------------------------
# The microphone track is cut into 0.1 s windows with 50 % overlap and pooled into 32
# Mel bands (:class:`~sktactile.preprocessing.MelSpectrogram`, the audio ESN's input; the
# sample rate must be given, it is never guessed). Shown: the first rotation of the first
# trial of each content, and the mean spectrum over all its rotations.
mel = MelSpectrogram(sample_rate=first.audio_rate, window_length=0.1, overlap=0.5,
                     n_mels=32)
clip = int(3.0 * first.audio_rate)
fig, axes = plt.subplots(1, len(datasets) + 1, figsize=(12, 3.5),
                         gridspec_kw={"width_ratios": [1] * len(datasets) + [1.3]})
for k, (material, data) in enumerate(datasets.items()):
    n_rot = data.audio.shape[1] // clip
    clips = data.audio[:, : n_rot * clip].reshape(-1, clip)
    frames = mel.fit_transform(clips)  # (n_clips, n_frames, 32) in dB
    t_end = frames.shape[1] * mel.hop_length_ / first.audio_rate
    axes[k].imshow(frames[0].T, origin="lower", aspect="auto", cmap="magma",
                   extent=[0, t_end, 0, mel.n_mels], vmin=-70, vmax=0)
    axes[k].set(title=material, xlabel="time (s)")
    axes[-1].plot(np.arange(mel.n_mels), frames.mean(axis=(0, 1)), color=f"C{k}",
                  label=material)
axes[0].set_ylabel("Mel band")
axes[-1].set(xlabel="Mel band", ylabel="mean power (dB)", title="mean spectrum")
axes[-1].legend(fontsize="small")
fig.tight_layout()

# %%
# Interpretation
# --------------
# The wrist program is the same for all four contents, and so is the rough shape of the
# signals: the CoP swings across the palm with the rotation, and the palm's force rises
# and falls twice per rotation, largest when the hand is level. The contents change the
# details, as in the paper's Fig. 4: water overshoots and rings after each reversal, the
# over-damped slurry follows the wrist smoothly and late, rice sticks until the tilt
# passes its angle of repose and then slides across in one jump, and the sticky gummies
# move the CoP least. The sound tells the contents apart too: the motor's hum is common
# to all of them (the paper notes the same for its robot's noise), while the impacts and
# the sliding noise of each content change the level and shape of the spectrum. These
# differences are why the paper trains material-specific models, and why the audio can
# sharpen a tactile forecast.
