"""Figure: the content's motion shows in the touch signals.

Palm centre of pressure (x, across the palm) and palm / finger forces over two rotations
for an empty bottle, a rigid 700 g fill and 700 g of water. Writes
``datasets/content_effect.png`` and prints the CoP swings.
"""

from pathlib import Path

import numpy as np

from sktactile.datasets import make_bottle_rotation
from sktactile.preprocessing import TekscanSectioner


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for material in ("empty", "rigid", "water", "rice"):
        d = make_bottle_rotation(material, n_trials=1, n_rotations=2, random_state=0)
        ch = TekscanSectioner().fit_transform(d.tactile[0])
        t = d.time_s
        ax[0].plot(t, d.wrist_angle[0], label=material)
        ax[1].plot(t, ch[:, 0], label=material)
        ax[2].plot(t, ch[:, 2])
        ax[3].plot(t, ch[:, 5::3].sum(1))
        swing = np.ptp(ch[50:, 0])
        print(f"{material:6s} palm CoP x swing {swing:5.1f} mm, palm force "
              f"{ch[50:, 2].mean():5.1f} N, fingers {ch[50:, 5::3].sum(1).mean():5.1f} N")
    for a, label in zip(ax, ["wrist (deg)", "palm CoP x (mm)", "palm force (N)",
                             "finger force (N)"], strict=True):
        a.set_ylabel(label)
    ax[1].legend(ncol=4)
    ax[-1].set_xlabel("time (s)")
    out = Path(__file__).with_name("content_effect.png")
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
