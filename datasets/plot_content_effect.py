"""Figure: the content's motion shows in the touch signals.

One re-grasp (the same trial seed: same placement, grasp torque and friction) simulated with
an empty bottle, a rigid 700 g fill, 700 g of water and 500 g of rice, over two rotations.
Panels: wrist angle; palm centre of pressure (x, across the palm); the palm CoP *beyond the
rigid fill of the same mass* (water - rigid), with the static prediction of the moving
mass's moment ``m g cos(angle) x / F_palm`` (the palm carrying all of it) and the water's
own displacement along the bottle; palm and finger forces; the palm's share of the hand's
force. It also prints the *moment budget* of the content's shift: which part of the moment
``m g cos(angle) x`` the palm's pressure carries (its CoP moving) and which part the
fingers' pressures carry (forces ``F_f`` at the fingers' positions ``x_f`` along the bottle:
index -43.5 mm, middle 0, ring +43.5 mm, thumb -30 mm), both beyond the rigid fill, and the
same budget from the simulator's contact forces, normal and shear (friction) parts. Writes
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
FINGER_X_M = np.array([-0.0435, 0.0, 0.0435, -0.030])  # index, middle, ring, thumb


def moments(ch):
    """Moments about the palm centre (N m) of the palm's and the fingers' pressures."""
    from sktactile.preprocessing import TekscanLayout

    layout = TekscanLayout.allegro()
    palm = layout.positions_mm[layout.section_index == 0]
    x0 = (palm[:, 0].max() + palm[:, 0].min()) / 2  # the palm's centre in its section frame
    forces = ch[:, 2::3]
    return forces[:, 0] * (ch[:, 0] - x0) / 1000, _fingers(ch) @ FINGER_X_M


def _fingers(ch):
    forces = ch[:, 2::3]
    return np.stack([forces[:, 1 + 3 * i : 4 + 3 * i].sum(1) for i in range(4)], axis=1)


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {}
    for m in MATERIALS:
        o = simulate_rotation_trial(m, SEED, n_rotations=2, period=3.0, amplitude_deg=60.0,
                                    contact_moments=True)
        runs[m] = dict(o, ch=TekscanSectioner().fit_transform(o["tactile"]))
    t = (np.arange(runs["rigid"]["ch"].shape[0]) + 1) / TACTILE_RATE
    skip = slice(50, None)  # the first half second: the rotation starting from rest
    rigid = runs["rigid"]["ch"]

    fig, ax = plt.subplots(6, 1, figsize=(8, 13), sharex=True)
    ax[0].plot(t, runs["rigid"]["wrist_angle"], color="k")
    for m in MATERIALS:
        ch = runs[m]["ch"]
        fingers = _fingers(ch).sum(1)
        ax[1].plot(t, ch[:, 0], label=m)
        ax[3].plot(t, ch[:, 2], label=m)
        ax[4].plot(t, fingers, label=m)
        ax[5].plot(t, ch[:, 2] / (ch[:, 2] + fingers), label=m)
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
        moment = moving * G * np.cos(np.deg2rad(o["wrist_angle"])) * o["content_x_mm"] / 1000
        (mp, mf), (mp0, mf0) = moments(o["ch"]), moments(rigid)
        palm_part = np.polyfit(moment[skip], (mp - mp0)[skip], 1)[0]
        finger_part = np.polyfit(moment[skip], (mf - mf0)[skip], 1)[0]
        print(f"{m:6s} moment budget (beyond the rigid fill, regression on m g cos(angle) x, "
              f"{np.ptp(moment[skip]):.2f} N m peak to peak): palm pressure {palm_part:.2f}, "
              f"finger pressures {finger_part:+.2f}; finger forces beyond the rigid fill "
              + ", ".join(f"{n} {np.ptp((fo - fr)[skip]):.1f} N"
                          for n, fo, fr in zip(("index", "middle", "ring", "thumb"),
                                               _fingers(o["ch"]).T, _fingers(rigid).T,
                                               strict=True))
              + " peak to peak")
        contact = o["contact_moments"] - runs["rigid"]["contact_moments"]
        parts = [np.polyfit(moment[skip], contact[skip, j], 1)[0] for j in range(4)]
        print(f"{m:6s} moment budget of the simulator's contact forces: palm normal "
              f"{parts[0]:.2f}, fingers normal {parts[1]:+.2f}, palm shear {parts[2]:+.2f}, "
              f"fingers shear {parts[3]:.2f} (sum {sum(parts):.2f})")
    labels = ["wrist (deg)", "palm CoP x (mm)", "CoP x beyond\nrigid fill (mm)",
              "palm force (N)", "finger force (N)", "palm share of\nhand force"]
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
