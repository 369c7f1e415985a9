"""
================================================================
Reading a Tekscan export and forecasting from it
================================================================

Your own data come as Tekscan ASCII movie exports (``.asf`` / ``.csv`` from I-Scan or
Grip): a header, then one grid of values per frame, ``B`` for cells outside the sensor.
This example goes from such files to a forecast: it writes two exports (from simulated
trials, since no recording ships with the library), reads them with
:func:`~sktactile.io.read_tekscan`, tells the library which grid cell belongs to which
hand section, and runs the forecasting pipeline on them.
"""

# %%
# Writing two exports
# -------------------
# Each simulated trial is laid out on a sensor sheet (the Allegro layout's flattened
# drawing) with NaN outside the sections, and written with
# :func:`~sktactile.io.write_tekscan` (``B`` for NaN, 4.6 mm spacing, 100 frames per
# second). With a real sensor these files come from Tekscan's software.
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np
from sklearn.pipeline import Pipeline

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.io import layout_from_recording, read_tekscan, tekscan_to_taxels, write_tekscan
from sktactile.metrics import cop_error
from sktactile.plotting import plot_forecast, plot_pressure_map
from sktactile.preprocessing import TekscanLayout, TekscanSectioner, make_windows

sim = fetch_bottle_rotation("water", quick=True)
sheet_layout = TekscanLayout.allegro()
folder = tempfile.mkdtemp(prefix="sktactile-tekscan-")
paths = []
for k, trial in enumerate(sim.tactile):
    sheet = np.full((len(trial),) + sheet_layout.grid_shape, np.nan)
    sheet.reshape(len(trial), -1)[:, sheet_layout.grid_index] = trial
    path = os.path.join(folder, f"water_trial{k}.asf")
    write_tekscan(path, sheet, row_spacing=4.6, seconds_per_frame=0.01, units="RAW")
    paths.append(path)
with open(paths[0]) as f:
    print("".join(f.readlines()[:12]))

# %%
# Reading them
# ------------
# :func:`~sktactile.io.read_tekscan` returns the frames ``(n_frames, rows, cols)`` with
# NaN at the ``B`` cells, the time of each frame, the spacings in mm and every header
# field.
recordings = [read_tekscan(p) for p in paths]
rec = recordings[0]
print(f"frames {rec.frames.shape}, {rec.units}, spacing {rec.row_spacing} x "
      f"{rec.col_spacing} mm, {rec.time[1] - rec.time[0]:.2f} s per frame, "
      f"{int(np.isnan(rec.frames[0]).sum())} cells outside the sensor")

# %%
# Cells to sections
# -----------------
# The file knows the grid, not the hand. A mask of the grid's shape gives each cell its
# section (``-1`` for none); :func:`~sktactile.io.layout_from_recording` builds the
# layout from it and the recording's spacings, and :func:`~sktactile.io.tekscan_to_taxels`
# cuts every frame into the layout's taxel vector. For a real hand, paint the mask once
# (e.g. from a frame where each section is pressed in turn) and save it with your data.
# The file holds raw counts, which no function converts with an assumed calibration
# (:ref:`raw_counts`): ``units="native"`` keeps them as counts, and the sectioner below is
# given the calibration of the skin that made them, the simulated skin's 0.007 N per
# count.
mask = np.full(rec.frames.shape[1:], -1)
mask.flat[sheet_layout.grid_index] = sheet_layout.section_index
layout = layout_from_recording(rec, mask, section_names=sheet_layout.section_names)
taxels = np.stack([tekscan_to_taxels(r, layout, units="native") for r in recordings])
SIMULATED_SKIN = 0.007  # N per count: the calibration of the counts written above
print(f"layout: {layout}; taxels {taxels.shape}; same as the simulated counts: "
      f"{np.array_equal(taxels, sim.tactile)}")
plot_pressure_map(taxels[1, 150], layout)
plt.title("trial 1, frame 150, read from its export")

# %%
# Forecasting
# -----------
# From here on the data are like any other: the pipeline of the forecasting example
# (sectioner with this layout, then the ESN) is trained on the first recording and
# forecasts 3 s ahead on the second.
channels = TekscanSectioner(layout, newtons_per_count=SIMULATED_SKIN).fit_transform(taxels)
raw = make_windows(taxels, n_primer=150, horizon=300, stride=10)
sec = make_windows(channels, n_primer=150, horizon=300, stride=10)
train, test = raw.trial == 0, raw.trial == 1
pipe = Pipeline([
    ("sectioner", TekscanSectioner(layout, newtons_per_count=SIMULATED_SKIN)),
    ("esn", ESNRegressor(200, spectral_radius=0.9, leak_rate=0.1, input_scaling=0.05,
                         alpha=10.0, noise=0.05, n_warmup=50, horizon=300,
                         random_state=0)),
])
pipe.fit(raw.X[train], sec.y[train])
forecast = pipe.predict(raw.X[test])
hold = np.repeat(sec.X[test][:, -1:], 300, axis=1)
print(f"palm CoP error over 3 s: ESN {cop_error(sec.y[test], forecast, sections='palm'):.1f}"
      f" mm, holding the last frame {cop_error(sec.y[test], hold, sections='palm'):.1f} mm")

names = pipe.named_steps["sectioner"].get_feature_names_out()
plot_forecast(sec.X[test][0], sec.y[test][0], forecast[0], channel="palm_cop_x",
              feature_names=names, rate=1 / (rec.time[1] - rec.time[0]))

# %%
# Interpretation
# --------------
# Reading an export gives back exactly the counts that were written (the check above),
# and a layout built from a mask on the recorded grid is all the library needs to know
# about your hand: from the taxel vectors on, recordings and simulated data go through
# the same pipeline. Check two things on real exports: ``rec.units`` says how to reach
# newtons (raw counts with your sensor's calibration, ``newtons_per_count``; a pressure
# export, e.g. kPa, with ``tekscan_to_taxels(rec, layout, units="newtons")`` and the
# sectioner's ``newtons_per_count=1.0``: :ref:`raw_counts`), and ``rec.frame_gaps``
# should be empty, since the ESN counts frames, not seconds (:ref:`tekscan_recordings`;
# the example "Your own recordings" loads exports with their audio files).
