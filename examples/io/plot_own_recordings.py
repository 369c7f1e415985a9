"""
=====================
Your own recordings
=====================

From the files a Tekscan system and a microphone write to a forecast: this example writes
a small folder of trials (a pressure export and a WAV file per trial, as your recording
session would leave them), loads it with :func:`~sktactile.io.load_recordings`, sections
the sensor, fits an echo state network on half of the trials and forecasts the others.
The same folder runs through all the studies with
``python -m sktactile reproduce --data FOLDER``.
"""

# %%
# A folder of trials
# ------------------
# Each trial is an F-Scan style export in kPa (``UNITS KPa``, 5 mm sensels, a comment
# under ``COMMENTS:``, the final ``@@`` line) of a pressure spot that swings left and
# right across a 6 x 8 sheet, and a WAV file from a microphone started 0.2 s before the
# sensor, whose noise follows the spot's speed. The Broadcast Wave ``bext`` chunk of the
# WAV and the export's ``TIME`` field hold each file's start time, so the loader can
# align them. With real data, these files come from Tekscan's software and your sound
# recorder.
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

from sktactile.esn import ESNRegressor
from sktactile.io import load_recordings, write_audio, write_tekscan
from sktactile.metrics import cop_error
from sktactile.plotting import plot_forecast
from sktactile.preprocessing import TekscanSectioner, make_windows

RATE, SR = 100, 8000  # frames per second, audio samples per second
folder = tempfile.mkdtemp(prefix="sktactile-recordings-")
rng = np.random.default_rng(0)
rows, cols = np.mgrid[0:6, 0:8]
for k in range(4):
    n_frames = 600 + 50 * k  # trials of different lengths
    t = np.arange(n_frames) / RATE
    x = 3.5 + 2.5 * np.sin(2 * np.pi * t / 2.0 + rng.uniform(0, 2 * np.pi))
    kpa = 60 * np.exp(-((cols - x[:, None, None]) ** 2) / 2 - (rows - 2.5) ** 2 / 3)
    kpa += rng.uniform(0, 2, kpa.shape)
    kpa[:, 0, 0] = np.nan  # a cell outside the sensor outline ('B')
    write_tekscan(os.path.join(folder, f"trial{k}.asf"), kpa, row_spacing=5.0,
                  units="KPa", seconds_per_frame=1 / RATE, end_marker=True,
                  comments=f"swing trial {k}", header={"TIME": "10:00:00.000"})
    lead = 0.2  # the microphone started first
    n = int((n_frames / RATE + lead + 0.3) * SR)
    speed = np.abs(np.gradient(np.interp(np.arange(n) / SR - lead, t, x)))
    sound = rng.normal(size=n) * (0.02 + 0.3 * speed / speed.max())
    write_audio(os.path.join(folder, f"trial{k}.wav"), sound.astype(np.float32),
                sample_rate=SR, start_time=10 * 3600 - lead)
# which cell belongs to which section: left and right halves of the sheet, -1 for the
# cell outside the sensor
mask = np.where(cols < 4, 0, 1)
mask[0, 0] = -1
np.save(os.path.join(folder, "mask.npy"), mask)
with open(os.path.join(folder, "section_names.txt"), "w") as f:
    f.write("left\nright\n")
print(sorted(os.listdir(folder)))

# %%
# Loading
# -------
# :func:`~sktactile.io.load_recordings` reads every export, converts the pressures to
# newtons per sensel with the export's ``SENSEL_AREA`` (raw counts would need your
# calibration, ``newtons_per_count=``), cuts the sheet into the sections of
# ``mask.npy``, and aligns each WAV on its export from the start times in the files.
# The trials keep their lengths: ``tactile`` is then a list of arrays.
data = load_recordings(folder)
align = data.metadata[0]["alignment"]
print(f"{len(data.trial_names)} trials of {data.lengths.tolist()} frames at "
      f"{data.tactile_rate:g} Hz, {data.layout.n_taxels} taxels in "
      f"{data.layout.section_names}; tactile in {data.tactile_units}")
print(f"audio at {data.audio_rate:g} Hz, offset {align['offset_s']:.3f} s "
      f"({align['offset_source']}), {align['audio_cut_after_s']:.2f} s cut after the touch")

# %%
# Sectioning
# ----------
# The tactile values are newtons already, so the sectioner is told so
# (``newtons_per_count=1.0``, which ``data.newtons_per_count`` holds); it returns each
# section's centre of pressure (mm) and total force (N).
sectioner = TekscanSectioner(data.layout, newtons_per_count=data.newtons_per_count)
channels = [sectioner.fit_transform(trial) for trial in data.tactile]
names = sectioner.get_feature_names_out()
fig, ax = plt.subplots(figsize=(7, 2.5))
ax.plot(np.arange(len(channels[0])) / data.tactile_rate, channels[0][:, 0], label=names[0])
ax.plot(np.arange(len(channels[0])) / data.tactile_rate, channels[0][:, 3], label=names[3])
ax.set(xlabel="time (s)", ylabel="CoP x (mm)")
ax.legend()

# %%
# Fitting and forecasting
# -----------------------
# Windows of 1.5 s primers and 3 s futures are cut from every trial (whatever its
# length); the first two trials train the ESN, the last two test it.
w = make_windows(channels, n_primer=150, horizon=300, stride=10)
train, test = w.trial < 2, w.trial >= 2
esn = ESNRegressor(100, spectral_radius=0.9, leak_rate=0.2, input_scaling=0.1, alpha=1.0,
                   n_warmup=50, horizon=300, random_state=0)
esn.fit(w.X[train], w.y[train])
forecast = esn.predict(w.X[test])
hold = np.repeat(w.X[test][:, -1:], 300, axis=1)
for sec in data.layout.section_names:
    print(f"{sec:>5} CoP error over 3 s: ESN "
          f"{cop_error(w.y[test], forecast, sections=sec, layout=data.layout):.2f} mm, "
          f"holding the last frame "
          f"{cop_error(w.y[test], hold, sections=sec, layout=data.layout):.2f} mm")
plot_forecast(w.X[test][0], w.y[test][0], forecast[0], channel="left_cop_x",
              feature_names=names, rate=data.tactile_rate)

# %%
# Interpretation
# --------------
# The loader has done the three things real recordings need: physical units (kPa times
# the sensel area; never the raw-count default on pressures), one clock for touch and
# sound (the WAV's first 0.2 s, recorded before the sensor started, are cut), and
# trials kept at their own lengths. From there on the data go through the same
# estimators as the simulated ones; note ``layout=`` in the metrics, which tells them
# the names of your sections. ``python -m sktactile reproduce --data FOLDER`` runs the
# forecasting comparison and the audio study on such a folder and writes
# ``results.json`` and figures (:ref:`tekscan_recordings`).
