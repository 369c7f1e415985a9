"""
==========================================================
Tekscan sectioning: pressure on the hand, CoP per section
==========================================================

The Tekscan skin of the Allegro hand has 1050 taxels in 13 sections: the palm and the
three phalanges of each finger and of the thumb. A frame is a vector of 1050 raw counts
(0-255, 0.007 N each). :class:`~sktactile.preprocessing.TekscanSectioner` reduces it to
the centre of pressure (CoP, mm in the section's frame) and the total force (N) of every
section: 39 channels, the signals the ESN forecasts.

This example draws frames of the simulated bottle-rotation data on the hand layout with
:func:`~sktactile.plotting.plot_pressure_map`, marks the CoP of each section, and checks
the sectioner's numbers by hand.
"""

# %%
# The layout
# ----------
# :meth:`~sktactile.preprocessing.TekscanLayout.allegro` assigns every taxel to a section
# and gives its position in the section's frame. It also carries a flattened drawing of
# the skin (a sheet of cells), on which the frames are drawn.
import matplotlib.pyplot as plt
import numpy as np

from sktactile.datasets import fetch_bottle_rotation
from sktactile.plotting import plot_pressure_map
from sktactile.preprocessing import TekscanLayout, TekscanSectioner

layout = TekscanLayout.allegro()
print(layout, "sections:", ", ".join(layout.section_names))
ax = plot_pressure_map(np.zeros(layout.n_taxels), layout, labels=True, colorbar=False)
ax.set_title("Allegro layout: 13 sections")

# %%
# Frames of the bottle rotation
# -----------------------------
# The simulated dataset (:func:`~sktactile.datasets.fetch_bottle_rotation`, generated
# once with MuJoCo and cached; the quick set is two trials of two rotations) holds the
# raw counts of every frame. We draw the frames where the wrist is at either end of its
# swing: the water has run to one side of the bottle, and the palm's CoP with it.
data = fetch_bottle_rotation("water", quick=True)
angle = data.wrist_angle[0]
frames = {
    f"wrist at {angle[k]:+.0f} deg": data.tactile[0, k]
    for k in (int(np.argmin(angle)), int(np.argmax(angle)))
}
top = max(f.max() for f in frames.values()) * 0.007
fig, axes = plt.subplots(1, 2, figsize=(9, 5), sharey=True)
for ax, (title, frame) in zip(axes, frames.items(), strict=True):
    plot_pressure_map(frame, layout, ax=ax, vmax=top, colorbar=ax is axes[-1])
    ax.set_title(title)
fig.tight_layout()

# %%
# The 39 channels
# ---------------
# The sectioner computes, for every section :math:`S`, the force
# :math:`F_S = 0.007 \sum_{i \in S} c_i` and the CoP
# :math:`\sum_{i \in S} c_i p_i / \sum_{i \in S} c_i` from the counts :math:`c_i` and the
# taxel positions :math:`p_i`. It works on whole trials at once: ``(n_trials, n_frames,
# 1050)`` counts become ``(n_trials, n_frames, 39)`` channels.
sectioner = TekscanSectioner(layout)
channels = sectioner.fit_transform(data.tactile)
names = sectioner.get_feature_names_out()
print("channels:", channels.shape, "first names:", list(names[:6]))

k = int(np.argmax(angle))
counts = data.tactile[0, k].astype(float)
palm = layout.section_index == 0
by_hand_force = 0.007 * counts[palm].sum()
by_hand_cop = counts[palm] @ layout.positions_mm[palm] / counts[palm].sum()
print(f"palm at frame {k}: sectioner {channels[0, k, :3].round(3)}, by hand "
      f"{np.r_[by_hand_cop, by_hand_force].round(3)}")

# %%
# The palm over a rotation
# ------------------------
# Over the trial the palm's CoP follows the wrist: the content slides along the bottle,
# which lies across the palm, and runs into the bottle's end after each reversal (the
# spikes). The force on the palm is largest when the hand is level and drops towards both
# ends of the swing, where the fingers take part of the weight: it oscillates twice per
# rotation.
t = data.time_s
fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
axes[0].plot(t, angle, color="0.3")
axes[0].set_ylabel("wrist (deg)")
for ax, c in zip(axes[1:], ("palm_cop_x", "palm_force"), strict=True):
    ax.plot(t, channels[0, :, list(names).index(c)], color="C0")
    ax.set_ylabel(c + (" (mm)" if "cop" in c else " (N)"))
axes[-1].set_xlabel("time (s)")
fig.tight_layout()

# %%
# Interpretation
# --------------
# Each frame becomes three numbers per section, computed by one matrix product per block
# of frames; the hand computation above gives the same values. The pressure maps show why
# the CoP is a good summary for this task: the content's weight shifts the pressure
# across the palm as the wrist turns, and the CoP moves with it, by several centimetres
# over a swing. Sections that carry no load report their centre (``empty="center"``), a
# finite constant that the ESN can consume, while their force channel says 0 N.
