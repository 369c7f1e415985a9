"""
================================
A sensor that is not the hand
================================

The library knows one sensor by heart, the Tekscan skin of the Allegro hand. Any other
one, here an F-Scan insole, is described by two files beside its exports: ``mask.npy``
(the section of every cell of the grid) and ``section_names.txt``. This example writes
two walks as F-Scan exports (with the library's own writer, in a temporary folder: no
download), builds the mask from the grid, checks it, and runs the forecasting study of
``python -m sktactile reproduce --data FOLDER`` on the insole's four sections
(:ref:`describe_sensor`).
"""

# %%
# Two walks on an insole
# ----------------------
# An F-Scan insole has 60 x 21 cells of 5.08 mm; the cells outside the sole's outline
# are written ``B``. Each stance (0.65 s of a 1.1 s stride) rolls the load from the heel
# to the toes, with a heel strike and a push-off. The exports are in kPa with a
# ``COMMENTS:`` block and the final ``@@`` line, as F-Scan writes them; with real data
# they come from Tekscan's software.
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

from sktactile.experiments import reproduce
from sktactile.io import load_recordings, read_tekscan, write_tekscan
from sktactile.plotting import plot_pressure_map

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
RATE = 100  # frames per second
N_FRAMES = 600 if QUICK else 1800  # 6 s or 18 s of walking
folder = tempfile.mkdtemp(prefix="sktactile-insole-")
rows, cols = np.mgrid[0:60, 0:21]
outline = np.abs(cols - 10) <= np.interp(rows, [0, 8, 25, 45, 53, 59], [4, 6, 6, 9, 8.5, 6])
rng = np.random.default_rng(0)
for k in range(2):
    t = np.arange(N_FRAMES) / RATE
    stride = 1.1 + 0.05 * k  # the second walk is a little slower
    phase = (t / stride) % 1.0 / 0.65  # 0 -> 1 over the stance, > 1 in the swing
    stance = phase < 1.0
    centre = 6 + 48 * np.clip(phase, 0, 1)  # heel (row 6) to toes (row 54)
    # heel strike and push-off: two humps of load over the stance
    during = np.clip(phase, 0, 1)
    load = stance * np.sin(np.pi * during) ** 0.5 * (1 + 0.4 * np.cos(2 * np.pi * during))
    kpa = 180 * load[:, None, None] * np.exp(
        -((rows - centre[:, None, None]) ** 2) / 40 - (cols - 10 + 0.06 * (rows - 30)) ** 2 / 30)
    kpa += rng.uniform(0, 2, kpa.shape)
    write_tekscan(os.path.join(folder, f"walk{k}.asf"), np.where(outline, kpa, np.nan),
                  row_spacing=5.08, units="KPa", seconds_per_frame=1 / RATE,
                  end_marker=True, comments=f"F-Scan insole, left foot, walk {k}")
print(sorted(os.listdir(folder)))

# %%
# The mask, from the grid
# -----------------------
# The export's ``B`` cells give the outline; the sections are bands of rows along the
# foot: heel, midfoot, forefoot and toes. ``-1`` marks the cells that belong to no
# section (here: off the sole). Save the mask and the names beside the exports.
rec = read_tekscan(os.path.join(folder, "walk0.asf"))
on_sensor = ~np.isnan(rec.frames[0])
grid_rows = np.arange(rec.frames.shape[1])[:, None] * np.ones(rec.frames.shape[1:], int)
mask = np.where(on_sensor, np.digitize(grid_rows, [16, 30, 48]), -1)
names = ["heel", "midfoot", "forefoot", "toes"]
np.save(os.path.join(folder, "mask.npy"), mask)
with open(os.path.join(folder, "section_names.txt"), "w") as f:
    f.write("\n".join(names) + "\n")
print({name: int((mask == k).sum()) for k, name in enumerate(names)}, "cells;",
      int((mask < 0).sum()), "off the sole")

# %%
# Checking it
# -----------
# :func:`~sktactile.io.load_recordings` reads the folder with its mask and names, converts
# kPa to newtons per sensel (``SENSEL_AREA``), and every section gets its channels. Draw
# a frame of the stance on the layout: each section should light up where the foot
# presses it. The slip rule would need a section named ``palm`` (the surface an object
# rests on); the forecasting study needs no particular name.
data = load_recordings(folder)
print(data.layout, data.layout.section_names, data.tactile.shape)
fig, axes = plt.subplots(1, 3, figsize=(9, 5))
for ax, frame in zip(axes, (10, 35, 60), strict=True):
    plot_pressure_map(data.tactile[0, frame], data.layout, ax=ax, newtons_per_count=1.0,
                      labels=True, colorbar=False)
    ax.set_title(f"t = {frame / RATE:.2f} s")

# %%
# The forecasting study on the insole
# -----------------------------------
# The same run as ``python -m sktactile reproduce --data FOLDER`` (add ``--quick`` for
# the size used here): the first walk trains, the second tests; the ESN and the
# baselines forecast every section's centre of pressure and force. Windows of 1 s primer
# and 1 s forecast suit a stride of about a second.
out = tempfile.mkdtemp(prefix="sktactile-insole-results-")
results = reproduce(out, mode="smoke" if QUICK else "quick", verbose=False, plot=False,
                    data=folder, data_options={"n_primer": 60 if QUICK else 100,
                                               "horizon": 60 if QUICK else 100})
rows = results["forecasting"]
for model in ("repeat_last", "linear_10ms", "esn_30_direct"):
    per = rows[model]["sections"]
    print(f"{model:>14}: CoP " + ", ".join(f"{s} {per[s]['cop_error_mm']:4.1f}" for s in names)
          + f" mm; force {rows[model]['force_error_n']:5.2f} N (mean of the sections)")
fig, ax = plt.subplots(figsize=(7, 3))
for model in ("repeat_last", "linear_10ms", "esn_30_direct"):
    curve = np.mean([rows[model]["sections"][s]["force_by_step_n"] for s in names], axis=0)
    ax.plot(np.arange(1, curve.size + 1) / RATE, curve, label=model)
ax.set(xlabel="lead time (s)", ylabel="force error (N), mean of the sections")
ax.legend()

# %%
# Interpretation
# --------------
# Two small files were all the library needed to know about the insole: the mask, built
# from the grid's own outline and bands of rows, and the section names, which become the
# channel names and the keys of ``results.json``. Holding the last frame is a poor
# forecast of a foot that keeps rolling, and the ESN, which has heard the rhythm of the
# strides in its primer, anticipates the next heel strike. One long recording would be
# cut into trials with ``--split-seconds`` (``split_seconds=``); raw-count exports need
# ``--newtons-per-count`` (:ref:`raw_counts`).
