"""Figure: the content's motion shows in the touch signals.

One re-grasp (the same trial seed: same placement, grasp torque and friction) simulated with
an empty bottle, a rigid 700 g fill, 700 g of water and 500 g of rice, over two rotations.
Panels: wrist angle; palm centre of pressure (x, across the palm); the palm CoP *beyond the
rigid fill of the same mass* (water - rigid), with the static prediction of the moving
mass's moment ``m g cos(angle) x / F_palm`` (the palm carrying all of it) and the water's
own displacement along the bottle; palm and finger forces. Writes
``datasets/content_effect.png`` and prints the numbers quoted in ``datasets/README.md``.

Run: ``python datasets/plot_content_effect.py``
"""

from pathlib import Path

import numpy as np

from sktactile.datasets._contents import G, get_content
from sktactile.datasets._simulation import TACTILE_RATE, simulate_rotation_trial
from sktactile.preprocessing import TekscanSectioner

SEED = 5
MATERIALS = ("empty", "rigid", "water", "rice")


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {}
    for m in MATERIALS:
        o = simulate_rotation_trial(m, SEED, n_rotations=2, period=3.0, amplitude_deg=60.0)
        runs[m] = dict(o, ch=TekscanSectioner().fit_transform(o["tactile"]))
    t = (np.arange(runs["rigid"]["ch"].shape[0]) + 1) / TACTILE_RATE
    skip = slice(50, None)  # the first half second: the rotation starting from rest
    rigid = runs["rigid"]["ch"]

    fig, ax = plt.subplots(5, 1, figsize=(8, 11), sharex=True)
    ax[0].plot(t, runs["rigid"]["wrist_angle"], color="k")
    for m in MATERIALS:
        ch = runs[m]["ch"]
        fingers = ch[:, 5::3].sum(1)
        ax[1].plot(t, ch[:, 0], label=m)
        ax[3].plot(t, ch[:, 2], label=m)
        ax[4].plot(t, fingers, label=m)
        share = ch[skip, 2] / (ch[skip, 2] + fingers[skip])
        print(f"{m:6s} palm CoP x swing {np.ptp(ch[skip, 0]):5.1f} mm, palm force "
              f"{ch[skip, 2].mean():5.1f} N, fingers {fingers[skip].mean():5.1f} N, palm share "
              f"{share.mean():.3f} +- {share.std():.3f}")
    for m, color in (("water", "C2"), ("rice", "C3")):
        o = runs[m]
        diff = o["ch"][:, 0] - rigid[:, 0]
        moving = get_content(m).moving_mass_kg
        full_palm = moving * G * np.cos(np.deg2rad(o["wrist_angle"])) * o["content_x_mm"] / (
            rigid[:, 2])
        ax[2].plot(t, diff, color=color, label=f"{m} - rigid")
        ax[2].plot(t, full_palm, color=color, ls="--", lw=1,
                   label=f"{m}: m g cos(angle) x / F_palm")
        slope = np.polyfit(full_palm[skip], diff[skip], 1)[0]
        corr = np.corrcoef(full_palm[skip], diff[skip])[0, 1]
        print(f"{m:6s} content travel {np.ptp(o['content_x_mm'][skip]):5.1f} mm; palm CoP beyond "
              f"the rigid fill {np.ptp(diff[skip]):5.1f} mm peak to peak "
              f"(rms {diff[skip].std():4.1f} mm); vs the static moment: r = {corr:.2f}, "
              f"palm's share of it {slope:.2f}")
    labels = ["wrist (deg)", "palm CoP x (mm)", "CoP x beyond\nrigid fill (mm)",
              "palm force (N)", "finger force (N)"]
    for a, label in zip(ax, labels, strict=True):
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    ax[1].legend(ncol=4, fontsize=8)
    ax[2].legend(ncol=2, fontsize=7)
    ax[-1].set_xlabel("time (s)")
    ax[0].set_title("Same re-grasp, four fills: the content's own motion moves the palm CoP")
    out = Path(__file__).with_name("content_effect.png")
    fig.tight_layout()
    tmp = out.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=80)
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
