"""The live forecast over Lab Streaming Layer on the loopback: frames lost, latency, restart.

Run: ``pip install -e ".[lsl]" && python benchmarks/bench_lsl.py`` (about 2.5 minutes;
``--seconds S`` per rate, 60 by default).

The model is the README's forecaster on sectioned channels (``ESNRegressor(30,
horizon=300)`` fitted on the water quick set, 39 channels); an outlet in this process
plays a held-out trial's channels in a loop at 100 Hz and then at 1 kHz, each sample
stamped with the LSL clock when pushed, while :class:`sktactile.lsl.LSLServer` serves in
a thread and an inlet here receives the forecasts. Printed per rate: frames pushed,
forecasts received (none lost: equal), and the latency from the push to the forecast's
arrival here (median, 90th, 99th percentile, ms); then the outlet is closed and opened
again, and the time from its restart to the first forecast received is printed.
"""

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid

import numpy as np


def _fit():
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.esn import ESNRegressor
    from sktactile.preprocessing import TekscanSectioner, make_windows

    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    channels = TekscanSectioner().fit_transform(data.tactile)
    w = make_windows(channels[:3], n_primer=150, horizon=300, stride=10)
    esn = ESNRegressor(30, horizon=300, random_state=0).fit(w.X, w.y, groups=w.groups)
    return esn, channels[3]


def _outlet(pylsl, name, frames, rate):
    """The sensor's outlet: one sample a frame of ``frames``' channels at ``rate``."""
    info = pylsl.StreamInfo(name, "Tactile", frames.shape[1], rate, pylsl.cf_double64,
                            name + "-src")
    outlet = pylsl.StreamOutlet(info)
    return outlet


def _receive(pylsl, inlet, stop, got):
    """Collect (input timestamp, arrival time) of every forecast until ``stop`` (into a
    float32 buffer: no Python float per value)."""
    buffer = np.empty((256, inlet.channel_count), dtype=np.float32)
    while not stop.is_set():
        # what has arrived, polled every 0.2 ms (a chunk pull with a timeout would wait
        # for a full chunk)
        _, stamps = inlet.pull_chunk(timeout=0.0, max_samples=256, dest_obj=buffer)
        if not stamps:
            time.sleep(2e-4)
            continue
        now = pylsl.local_clock()
        got.extend((t, now) for t in stamps)


def _run_rate(pylsl, model_path, frames, rate, seconds):
    name = f"bench-lsl-{uuid.uuid4().hex[:6]}"
    outlet = _outlet(pylsl, name, frames, rate)
    # the server in its own process, as `python -m sktactile serve` runs beside a robot
    server = subprocess.Popen(
        [sys.executable, "-m", "sktactile", "serve", model_path, "--input", name,
         "--rate", f"{rate:g}", "--duration", f"{seconds + 25:g}"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    found = pylsl.resolve_byprop("name", name + "-forecast", minimum=1, timeout=30)
    inlet = pylsl.StreamInlet(found[0], max_buflen=360)
    inlet.open_stream(timeout=10)
    time.sleep(0.5)
    stop, got = threading.Event(), []
    receiver = threading.Thread(target=_receive, args=(pylsl, inlet, stop, got), daemon=True)
    receiver.start()
    n = int(seconds * rate)
    period = 1.0 / rate
    t0 = time.perf_counter()
    for i in range(n):
        target = t0 + i * period
        wait = target - time.perf_counter()
        if wait > 2e-4:
            time.sleep(wait - 1e-4)
        while time.perf_counter() < target:
            pass
        outlet.push_sample(frames[i % len(frames)], pylsl.local_clock())
    time.sleep(1.0)
    received = len(got)
    lat = np.array([(arrive - sent) * 1e3 for sent, arrive in got])
    # restart: the outlet goes away and comes back under the same name
    del outlet
    time.sleep(1.0)
    outlet = _outlet(pylsl, name, frames, rate)
    restart = time.perf_counter()
    before = len(got)
    first = None
    i = 0
    while first is None and time.perf_counter() - restart < 10:
        outlet.push_sample(frames[i % len(frames)], pylsl.local_clock())
        i += 1
        time.sleep(period)
        if len(got) > before:
            first = time.perf_counter() - restart
    stop.set()
    receiver.join(5)
    server.send_signal(signal.SIGINT)  # Ctrl-C: the server prints its summary
    summary = server.communicate(timeout=30)[0].strip().splitlines()
    return n, received, lat, first, summary[-1] if summary else ""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    from sktactile.io import save_model
    from sktactile.utils import import_optional_dependency

    pylsl = import_optional_dependency("pylsl", purpose="the LSL benchmark")
    esn, frames = _fit()
    print(f"LSL loopback, {args.seconds:g} s per rate; README's forecaster (39 channels, "
          "300-step forecast) served by `python -m sktactile serve` in its own process")
    print(f"{'rate':>7s} {'pushed':>8s} {'received':>9s} {'lost':>5s} {'p50 ms':>8s} "
          f"{'p90 ms':>8s} {'p99 ms':>8s} {'restart->first forecast':>24s}")
    with tempfile.TemporaryDirectory() as tmp:
        model_path = save_model(esn, os.path.join(tmp, "esn.skops"))
        for rate in (100.0, 1000.0):
            pushed, received, lat, first, summary = _run_rate(pylsl, model_path, frames,
                                                              rate, args.seconds)
            p50, p90, p99 = np.percentile(lat, [50, 90, 99]) if lat.size else (np.nan,) * 3
            first_s = "none in 10 s" if first is None else f"{first:.2f} s"
            print(f"{rate:6.0f}  {pushed:8d} {received:9d} {pushed - received:5d} "
                  f"{p50:8.3f} {p90:8.3f} {p99:8.3f} {first_s:>24s}")
            print(f"        server: {summary.removeprefix('[sktactile serve] ')}")


if __name__ == "__main__":
    main()
