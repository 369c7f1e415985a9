"""Timing of the MuJoCo bottle-rotation generator (issue 4).

Measures the quick set (2 trials x 2 rotations) and the default set of the paper
(4 trials x 10 rotations of 3 s) for the four contents, with the trials in parallel on all
cores, and the single-core real-time factor of each content (simulated seconds per wall
second, tactile skin and audio synthesis included).

Run: ``python benchmarks/bench_generator.py [--skip-default]``
"""

import argparse
import os
import time

from sktactile.datasets import MATERIALS, make_bottle_rotation


def _time(material, n_trials, n_rotations, n_jobs):
    t0 = time.perf_counter()
    make_bottle_rotation(material, n_trials=n_trials, n_rotations=n_rotations,
                         random_state=0, n_jobs=n_jobs)
    return time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-default", action="store_true",
                        help="skip the default 480 s dataset")
    args = parser.parse_args()
    n_jobs = os.cpu_count() or 1
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"cores: {n_jobs}, load average before the run: {load:.1f} (timings assume an idle "
          "machine)")
    # start joblib's worker processes and compile the scene once, outside the timings
    make_bottle_rotation("water", n_trials=n_jobs, n_rotations=1, period=0.2, random_state=0,
                         n_jobs=n_jobs)

    print("\nreal-time factor, one core (1 trial x 2 rotations of 3 s = 6 s simulated):")
    for m in MATERIALS:
        wall = _time(m, 1, 2, 1)
        print(f"  {m:8s} {6.0 / wall:6.1f} x real time ({wall:.2f} s)")

    total = 0.0
    print(f"\nquick set (2 trials x 2 rotations, n_jobs={n_jobs}):")
    for m in MATERIALS:
        wall = _time(m, 2, 2, n_jobs)
        total += wall
        print(f"  {m:8s} {wall:6.2f} s")
    print(f"  all four {total:6.2f} s (budget 60 s)")

    if not args.skip_default:
        total = 0.0
        print(f"\ndefault set (4 trials x 10 rotations x 3 s, n_jobs={n_jobs}):")
        for m in MATERIALS:
            wall = _time(m, 4, 10, n_jobs)
            total += wall
            print(f"  {m:8s} {wall:6.1f} s  ({120.0 / wall:5.1f} x real time on {n_jobs} cores)")
        print(f"  all four {total:6.1f} s for 480 simulated seconds (budget 600 s)")


if __name__ == "__main__":
    main()
