"""Reading speed of read_tekscan on one core, against numpy.loadtxt and the previous parser.

Usage::

    python benchmarks/bench_read_tekscan.py               # a 100 MB F-Scan style export
    python benchmarks/bench_read_tekscan.py --mb 20 --repeat 3

Writes an F-Scan style movie (60 x 21 sensels, kPa, ``B`` cells, ``COMMENTS``, a final
``@@``) of about ``--mb`` megabytes with :func:`sktactile.io.write_tekscan`, then times, in
the same run and on the same frames:

- ``read_tekscan`` (the whole file: header, frame lines, values, checks);
- ``numpy.loadtxt`` on a plain CSV holding only the same values (``nan`` for ``B``): the
  speed of numpy's C parser on the numbers alone, without any of the format's structure;
- the previous line-by-line parser (``float()`` per value), taken from git history
  (commit ``397404b``) when git is available.

Prints MB per minute of each, the ratios, and checks that all give the same frames. BLAS
and the process are single-threaded here (the parsers are).
"""

import argparse
import os
import subprocess
import tempfile
import time
import types

import numpy as np
from threadpoolctl import threadpool_limits

from sktactile.io import read_tekscan, write_tekscan

PREVIOUS = "397404b"  # the parser before the variants (per-value float() loop)


def make_export(folder, mb, seed=0):
    rng = np.random.default_rng(seed)
    per_frame = 60 * 21 * 3.2  # bytes of one frame's rows, about
    n_frames = max(1, int(mb * 1e6 / per_frame))
    frames = rng.integers(0, 400, (n_frames, 60, 21)).astype(float)
    frames[:, rng.random((60, 21)) < 0.1] = np.nan
    path = os.path.join(folder, "fscan.asf")
    write_tekscan(path, frames, row_spacing=5.08, spacing_unit="cm", units="KPa",
                  comments="overground walk p10", end_marker=True)
    plain = os.path.join(folder, "values.csv")
    with open(plain, "w") as f:
        for frame in frames:
            np.savetxt(f, frame, fmt="%.0f", delimiter=",")
    return path, plain, frames


def previous_parser():
    """The previous read_tekscan, from git history (None without git)."""
    try:
        source = subprocess.run(
            ["git", "show", f"{PREVIOUS}:sktactile/io/_tekscan.py"], capture_output=True,
            text=True, check=True, cwd=os.path.dirname(os.path.abspath(__file__)),
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    module = types.ModuleType("previous_tekscan")
    exec(compile(source, "previous_tekscan.py", "exec"), module.__dict__)
    return module


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=100.0, help="export size (MB)")
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder, threadpool_limits(1):
        path, plain, frames = make_export(folder, args.mb)
        size = os.path.getsize(path) / 1e6
        print(f"export: {path}: {size:.1f} MB, {frames.shape[0]} frames of 60 x 21")

        def rate(seconds):
            return size / seconds * 60

        t_new, rec = best_of(lambda: read_tekscan(path), args.repeat)
        np.testing.assert_array_equal(rec.frames, frames)
        print(f"read_tekscan        {t_new:7.2f} s  {rate(t_new):8.0f} MB/min")
        t_np, values = best_of(lambda: np.loadtxt(plain, delimiter=","), args.repeat)
        np.testing.assert_array_equal(values.reshape(frames.shape), frames)
        print(f"numpy.loadtxt       {t_np:7.2f} s  {rate(t_np):8.0f} MB/min  (the values "
              f"alone; read_tekscan runs at {t_np / t_new:.2f}x its speed)")
        old = previous_parser()
        if old is None:
            print("previous parser: git history not available, skipped")
        else:
            # the previous parser stops at the final '@@' line: time it on the file without
            t_old, prev = best_of(lambda: old._parse(open(path).read().split("\n")[:-2]),
                                  args.repeat)
            np.testing.assert_array_equal(prev.frames, frames)
            print(f"previous parser     {t_old:7.2f} s  {rate(t_old):8.0f} MB/min  "
                  f"(read_tekscan is {t_old / t_new:.1f}x faster)")
        ok = rate(t_new) >= 100
        print(f"target >= 100 MB/min on one core: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
