"""Throughput of TekscanSectioner.transform on one core, against a naive per-frame loop.

Usage::

    python benchmarks/bench_sectioner.py            # one hour of 100 Hz frames (360,000)
    python benchmarks/bench_sectioner.py --frames 50000 --repeat 5

Prints frames per second of the vectorised sectioner (BLAS limited to one thread), of a
naive per-frame, per-section Python loop measured in the same run on a subset of the same
frames, their ratio, and checks that both give the same channels.
"""

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from sktactile.preprocessing import TekscanLayout, TekscanSectioner


def naive_section(frames, layout, newtons_per_count=0.007):
    """Reference: one frame and one section at a time (what a straightforward port does)."""
    masks = [layout.section_index == k for k in range(layout.n_sections)]
    centers = layout.section_centers_mm()
    out = np.empty((frames.shape[0], 3 * layout.n_sections))
    for i, frame in enumerate(frames):
        for k, mask in enumerate(masks):
            counts = frame[mask].astype(float)
            total = counts.sum()
            if total > 0:
                cop = counts @ layout.positions_mm[mask] / total
            else:
                cop = centers[k]
            out[i, 3 * k : 3 * k + 2] = cop
            out[i, 3 * k + 2] = total * newtons_per_count
    return out


def make_frames(n_frames, seed=0):
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 256, size=(n_frames, 1050), dtype=np.uint8)
    frames[rng.random((n_frames, 1050)) < 0.7] = 0  # most taxels unloaded, as on a hand
    return frames


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--frames", type=int, default=360_000, help="frames (default: 1 h at 100 Hz)"
    )
    parser.add_argument("--naive-frames", type=int, default=2_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    frames = make_frames(args.frames)
    layout = TekscanLayout.allegro()
    sectioner = TekscanSectioner(layout).fit(frames[:1])
    with threadpool_limits(limits=1, user_api="blas"):
        sectioner.transform(frames[:1000])  # warm-up
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            out = sectioner.transform(frames)
            times.append(time.perf_counter() - t0)
        best = min(times)
        sub = frames[: args.naive_frames]
        t0 = time.perf_counter()
        ref = naive_section(sub, layout)
        naive = time.perf_counter() - t0
    np.testing.assert_allclose(out[: args.naive_frames], ref, rtol=1e-10, atol=1e-9)
    fps = args.frames / best
    naive_fps = args.naive_frames / naive
    print(f"frames: {args.frames} x 1050 taxels (uint8), one BLAS thread, best of {args.repeat}")
    print(f"vectorised TekscanSectioner: {fps:,.0f} frames/s ({best:.3f} s)")
    print(f"one hour at 100 Hz (360,000 frames): {360_000 / fps:.2f} s")
    print(f"naive per-frame loop ({args.naive_frames} frames): {naive_fps:,.0f} frames/s")
    print(f"speed-up: {fps / naive_fps:,.0f}x (outputs agree)")


if __name__ == "__main__":
    main()
