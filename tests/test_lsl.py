"""The live forecast over Lab Streaming Layer, with a real outlet and inlet on loopback."""

import threading
import time
import uuid

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sktactile.esn import ESNRegressor

pylsl = pytest.importorskip("pylsl")

from sktactile.lsl import LSLServer  # noqa: E402

C, H = 39, 10


@pytest.fixture(scope="module")
def model():
    from sktactile.datasets._synthetic import make_quasi_periodic

    trials = make_quasi_periodic(3, 400, n_channels=C, rate=100, period=1.0, random_state=0)
    trials = trials - trials.min() + 5.0  # forces (every third channel) above the slip line
    X = np.stack([t[s : s + 40] for t in trials for s in range(0, 340, 20)])
    y = np.stack([t[s + 40 : s + 40 + H] for t in trials for s in range(0, 340, 20)])
    groups = np.repeat(np.arange(3), 17)
    return ESNRegressor(20, horizon=H, random_state=0).fit(X, y, groups=groups), trials[0]


def _name():
    return f"sktactile-test-{uuid.uuid4().hex[:8]}"


def _outlet(name, n_channels=C, rate=100.0):
    info = pylsl.StreamInfo(name, "Tactile", n_channels, rate, pylsl.cf_double64, name + "-src")
    return pylsl.StreamOutlet(info)


def _inlet(name):
    found = pylsl.resolve_byprop("name", name, minimum=1, timeout=10)
    assert found, f"the server's stream {name!r} was not found"
    inlet = pylsl.StreamInlet(found[0], max_buflen=60)
    inlet.open_stream(timeout=10)
    return inlet


def _pull(inlet, n, timeout=10.0):
    got, stamps = [], []
    end = time.monotonic() + timeout
    while len(got) < n and time.monotonic() < end:
        chunk, ts = inlet.pull_chunk(timeout=0.2)
        got += chunk
        stamps += ts
    return np.asarray(got), np.asarray(stamps)


def _start(server, **run):
    thread = threading.Thread(target=server.run, kwargs=run, daemon=True)
    thread.start()
    return thread


def test_serves_the_streams_forecasts_with_the_inputs_timestamps(model, capsys):
    esn, frames = model
    name = _name()
    outlet = _outlet(name)
    server = LSLServer(esn, name, interval=True, slip=True)
    thread = _start(server, duration=30)
    inlet = _inlet(name + "-forecast")
    time.sleep(0.3)
    sent = frames[:60].copy()
    sent[25, 4] = np.nan  # held at the last value: counted, forecast all the same
    t0 = pylsl.local_clock()
    stamps = t0 - (60 - np.arange(60)) / 100.0  # increasing, up to now
    for frame, ts in zip(sent, stamps, strict=True):
        outlet.push_sample(frame, ts)
    outlet.push_sample(frames[60], stamps[10])  # out of order: dropped
    got, got_ts = _pull(inlet, 60)
    server.stop()
    thread.join(10)
    assert got.shape == (60, 3 * H * C + 1)
    assert_allclose(got_ts, stamps, atol=1e-6)  # the input's timestamps
    # the forecasts are the stream's on the same frames (the NaN held at its last value)
    reference = esn.stream()
    held = sent.copy()
    held[25, 4] = held[24, 4]
    expected = [reference.update(f, return_interval=True) for f in held]
    forecasts = np.array([f.ravel() for f, _ in expected])
    assert_allclose(got[:, : H * C], forecasts.astype(np.float32), rtol=1e-6, atol=1e-5)
    lower = np.array([i[..., 0].ravel() for _, i in expected])
    assert_allclose(got[:, H * C : 2 * H * C], lower.astype(np.float32), rtol=1e-6, atol=1e-5)
    assert set(np.unique(got[:, -1])) <= {0.0, 1.0}
    s = server.stats
    assert (s["frames_in"], s["forecasts_out"]) == (61, 60)
    assert (s["held_nan"], s["dropped_out_of_order"], s["reconnects"]) == (1, 1, 0)
    assert s["latency_ms"]["p50"] > 0
    out = capsys.readouterr().out
    assert "frames in 61, forecasts out 60, frames dropped 1" in out
    assert "latency (input timestamp to forecast) median" in out


def test_survives_the_outlet_restarting(model, capsys):
    esn, frames = model
    name = _name()
    outlet = _outlet(name)
    server = LSLServer(esn, name)
    thread = _start(server, duration=40)
    inlet = _inlet(name + "-forecast")
    time.sleep(0.3)
    for frame in frames[:30]:
        outlet.push_sample(frame)
    first, _ = _pull(inlet, 30)
    del outlet  # the sensor goes away ...
    time.sleep(1.5)
    outlet = _outlet(name)  # ... and comes back
    end = time.monotonic() + 20
    while server.stats["reconnects"] == 0 and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.5)
    t_back = time.monotonic()
    for frame in frames[100:130]:
        outlet.push_sample(frame)
    second, _ = _pull(inlet, 30)
    latency_back = time.monotonic() - t_back
    server.stop()
    thread.join(10)
    assert len(first) == 30 and len(second) == 30
    assert server.stats["reconnects"] == 1
    assert latency_back < 2.0  # the first forecasts within 2 s of the restart
    # after the reconnect the state starts over: a fresh stream on the frames since
    fresh = esn.stream()
    expected = np.array([fresh.update(f).ravel() for f in frames[100:130]])
    assert_allclose(second, expected.astype(np.float32), rtol=1e-6, atol=1e-5)
    out = capsys.readouterr().out
    assert f"input {name!r} lost" in out and "back (reconnect 1)" in out


def test_refuses_a_stream_of_other_channels_or_rate(model):
    esn, _ = model
    name = _name()
    outlet = _outlet(name, n_channels=1050)  # noqa: F841 (kept alive for the resolve)
    with pytest.raises(ValueError, match=r"has 1050 channels; the model reads 39 per frame "
                                         r"\(raw taxels need the model as a pipeline"):
        LSLServer(esn, name, verbose=False).run(duration=5)
    other = _name()
    outlet2 = _outlet(other, rate=1000.0)  # noqa: F841
    with pytest.raises(ValueError, match=r"runs at 1000 Hz; the model was fitted at "
                                         r"rate_hz=100 Hz"):
        LSLServer(esn, other, rate_hz=100, verbose=False).run(duration=5)
    with pytest.raises(ValueError, match="No Lab Streaming Layer stream named"):
        LSLServer(esn, _name(), resolve_timeout=0.5, verbose=False).run(duration=2)


def test_serve_command(model, tmp_path, capsys):
    from sktactile.__main__ import main
    from sktactile.io import save_model

    esn, frames = model
    path = save_model(esn, tmp_path / "esn.skops")
    name = _name()
    outlet = _outlet(name)

    def push():
        time.sleep(1.5)
        for frame in frames[:20]:
            outlet.push_sample(frame)
            time.sleep(0.01)

    pusher = threading.Thread(target=push, daemon=True)
    pusher.start()
    assert main(["serve", str(path), "--input", name, "--duration", "4"]) == 0
    pusher.join(5)
    out = capsys.readouterr().out
    assert f"input {name!r}: 39 channels at 100 Hz" in out
    assert "frames in 20, forecasts out 20" in out
    assert main(["serve", str(tmp_path / "missing.skops"), "--input", name]) == 2
    assert "No model file" in capsys.readouterr().err
