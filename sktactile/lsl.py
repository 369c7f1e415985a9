"""A live forecast over Lab Streaming Layer: sensor frames in, forecasts out.

:func:`serve` (and ``python -m sktactile serve MODEL --input NAME [--output NAME]``)
resolves the input stream by name, checks its channel count (and, when given, its rate)
against the model before the first frame, feeds every sample to the model's
``stream()``, and publishes each forecast (flattened ``horizon * n_outputs``; with
``interval=True`` the lower and upper bounds after it; with ``slip=True`` one last value,
1.0 where the slip rule fires) on the output stream with the input sample's timestamp.
It survives the input outlet going away and coming back (it resolves it again, says so,
and resets the forecaster's state, whose frames no longer follow on), frames with NaN
(``nan_policy``) and timestamps out of order (dropped); on exit it reports the frames
in, forecasts out, frames dropped and the latency percentiles (from the input sample's
timestamp to the forecast's publication, on the LSL clock).

Needs ``pylsl`` (``pip install "sktactile[lsl]"``; its wheel carries liblsl).
"""

import time

import numpy as np

from sktactile.utils import import_optional_dependency

__all__ = ["LSLServer", "serve"]

_NAN_POLICIES = ("hold", "drop")
# Latencies kept for the percentiles: the last this many forecasts (8 MB; a server at
# 1 kHz for a day would otherwise keep 86 million).
_LATENCIES_KEPT = 1_000_000


def _pylsl():
    return import_optional_dependency("pylsl", purpose="Lab Streaming Layer streams")


def _lost_error(pylsl):
    """pylsl's LostError (``pylsl.util`` in 1.16 - 1.18, re-exported in some)."""
    error = getattr(pylsl, "LostError", None)
    if error is None:
        from pylsl.util import LostError as error
    return error


def _n_inputs(model):
    n = getattr(model, "n_features_in_", None)
    if n is None:  # a pipeline delegates to its first step
        steps = getattr(model, "steps", None)
        n = getattr(steps[0][1], "n_features_in_", None) if steps else None
    if n is None:
        raise ValueError(f"{type(model).__name__} is not fitted (no n_features_in_).")
    return int(n)


class LSLServer:
    """Serve a fitted forecaster (or pipeline) on a Lab Streaming Layer stream.

    Parameters
    ----------
    model : estimator, Pipeline, str or os.PathLike
        A fitted model with ``stream()`` (an ESN forecaster, a
        :class:`sktactile.pipeline.Pipeline` ending in one), or the path of one saved by
        :func:`sktactile.io.save_model` (joblib or skops).
    input : str
        Name of the input LSL stream (one sample a frame, the model's input channels).
    output : str, default=None
        Name of the output stream; None: ``input + "-forecast"``.
    rate_hz : float, default=None
        The frame rate the model was fitted at: the input's nominal rate must match it
        (within 1 %). None: not checked (the rate is reported).
    interval : bool, default=False
        Publish the interval's lower and upper bounds after the forecast (the model's
        calibrated interval at ``coverage``).
    coverage : float, default=0.9
        Coverage of the intervals (and of the slip rule's interval).
    slip : bool, default=False
        Publish the slip rule's decision (1.0 or 0.0) as the last value: the paper's
        rule (:func:`sktactile.control.slip_rule`) on the forecast palm channels (and
        their interval with ``interval=True``).
    nan_policy : {"hold", "drop"}, default="hold"
        A frame with NaN: ``"hold"`` replaces each NaN by the channel's last finite
        value (0 before one) and forecasts; ``"drop"`` skips the frame (no forecast).
        Either way the frame is counted.
    resolve_timeout : float, default=10.0
        Seconds to wait for the input stream at the start.
    verbose : bool, default=True
        Print what happens (the stream found, lost, back) and the summary at the end.

    Attributes
    ----------
    stats : dict
        ``frames_in``, ``forecasts_out``, ``dropped_nan``, ``held_nan``,
        ``dropped_out_of_order``, ``reconnects``, and ``latency_ms``: the median, 90th
        and 99th percentiles (of the last million forecasts).
    """

    def __init__(self, model, input, *, output=None, rate_hz=None, interval=False,
                 coverage=0.9, slip=False, nan_policy="hold", resolve_timeout=10.0,
                 verbose=True):
        if nan_policy not in _NAN_POLICIES:
            raise ValueError(f"nan_policy must be one of {_NAN_POLICIES}; got {nan_policy!r}.")
        if isinstance(model, (str, bytes)) or hasattr(model, "__fspath__"):
            from sktactile.io import load_model

            model = load_model(model)
        if not callable(getattr(model, "stream", None)):
            raise ValueError(
                f"{type(model).__name__} has no stream(): serve a fitted forecaster with a "
                "stream (an ESNRegressor with a horizon, WeightedFusion needs audio too) or "
                "a sktactile.pipeline.Pipeline ending in one."
            )
        self.model = model
        self.input = input
        self.output = f"{input}-forecast" if output is None else output
        self.rate_hz = rate_hz
        self.interval = bool(interval)
        self.coverage = coverage
        self.slip = bool(slip)
        self.nan_policy = nan_policy
        self.resolve_timeout = float(resolve_timeout)
        self.verbose = verbose
        self.n_inputs = _n_inputs(model)
        self._stream = model.stream(coverage=coverage)
        if self.interval and getattr(self._stream, "coverage", None) is None:
            raise ValueError(
                f"interval=True: {type(model).__name__} has no interval calibration; refit "
                "it with futures y long enough to calibrate, or serve without intervals."
            )
        self.horizon = int(self._stream.horizon)
        probe = self._forecast(np.zeros(self.n_inputs))  # the output's width
        self._stream.reset()
        self.n_outputs = probe.size
        self._stop = False
        self.stats = {"frames_in": 0, "forecasts_out": 0, "dropped_nan": 0, "held_nan": 0,
                      "dropped_out_of_order": 0, "reconnects": 0}
        self._latency = np.empty(_LATENCIES_KEPT)  # a ring: the last forecasts'

    # ------------------------------------------------------------------ the model
    def _forecast(self, frame):
        if self.interval:
            forecast, interval = self._stream.update(frame, return_interval=True)
            parts = [forecast.ravel(), interval[..., 0].ravel(), interval[..., 1].ravel()]
        else:
            forecast, interval = self._stream.update(frame), None
            parts = [forecast.ravel()]
        if self.slip:
            from sktactile.control import slip_rule

            fires = slip_rule(forecast, interval=interval).any()
            parts.append(np.array([1.0 if fires else 0.0]))
        return np.concatenate(parts)

    def _say(self, message):
        if self.verbose:
            print(f"[sktactile serve] {message}", flush=True)

    # ------------------------------------------------------------------ LSL
    def _resolve(self, timeout):
        pylsl = _pylsl()
        found = pylsl.resolve_byprop("name", self.input, minimum=1, timeout=timeout)
        if not found:
            return None
        info = found[0]
        if info.channel_count() != self.n_inputs:
            raise ValueError(
                f"The LSL stream {self.input!r} has {info.channel_count()} channels; the "
                f"model reads {self.n_inputs} per frame"
                + (" (raw taxels need the model as a pipeline with its TekscanSectioner)"
                   if info.channel_count() > self.n_inputs else "") + "."
            )
        rate = info.nominal_srate()
        if self.rate_hz is not None and not abs(rate - self.rate_hz) <= 0.01 * self.rate_hz:
            raise ValueError(
                f"The LSL stream {self.input!r} runs at {rate:g} Hz; the model was fitted "
                f"at rate_hz={self.rate_hz:g} Hz (its forecast steps are frames of that "
                "rate): resample the input, or refit."
            )
        # no clock-sync post-processing (its first estimate holds the first samples back
        # about half a second): the timestamps are published as the input stamped them,
        # and the latency is measured with the clock offset estimated here once
        inlet = pylsl.StreamInlet(info, max_buflen=60, recover=False)
        inlet.open_stream(timeout=timeout)
        self._clock_offset = inlet.time_correction(timeout=max(timeout, 1.0))
        return inlet, info

    def _make_outlet(self, info):
        pylsl = _pylsl()
        out = pylsl.StreamInfo(self.output, "Forecast", self.n_outputs, info.nominal_srate(),
                               pylsl.cf_float32, f"{self.output}-{info.source_id()}")
        desc = out.desc()
        desc.append_child_value("horizon", str(self.horizon))
        desc.append_child_value("layout", "forecast (horizon x outputs, step-major)"
                                + (", lower, upper" if self.interval else "")
                                + (", slip" if self.slip else ""))
        desc.append_child_value("input", self.input)
        return pylsl.StreamOutlet(out)

    def stop(self):
        """Ask :meth:`run` to return after the sample at hand (from another thread)."""
        self._stop = True

    def run(self, duration=None, max_frames=None):
        """Serve until :meth:`stop`, ``duration`` seconds or ``max_frames`` frames.

        Parameters
        ----------
        duration : float, default=None
            Seconds to serve; None: until stopped (Ctrl-C in the command).
        max_frames : int, default=None
            Frames to take; None: no limit.

        Returns
        -------
        stats : dict
            See the ``stats`` attribute.
        """
        pylsl = _pylsl()
        found = self._resolve(self.resolve_timeout)
        if found is None:
            raise ValueError(
                f"No Lab Streaming Layer stream named {self.input!r} found in "
                f"{self.resolve_timeout:g} s: is its outlet running (on this network)?"
            )
        inlet, info = found
        rate = info.nominal_srate()
        self._say(f"input {self.input!r}: {info.channel_count()} channels at {rate:g} Hz"
                  + ("" if self.rate_hz is not None else " (rate not checked: pass rate_hz)")
                  + f"; publishing {self.output!r}: {self.n_outputs} values per frame")
        outlet = self._make_outlet(info)
        buffer = np.empty((1, self.n_outputs), dtype=np.float32)
        lost_error = _lost_error(pylsl)
        held = np.zeros(self.n_inputs)
        last_ts = -np.inf
        start = time.monotonic()
        try:
            while not self._stop:
                if duration is not None and time.monotonic() - start >= duration:
                    break
                if max_frames is not None and self.stats["frames_in"] >= max_frames:
                    break
                try:
                    sample, ts = inlet.pull_sample(timeout=0.05)
                except lost_error:  # the outlet went away (its connection closed)
                    inlet, last_ts = self._reconnect(inlet, start, duration), -np.inf
                    if inlet is None:
                        break
                    continue
                if sample is None:  # no frame yet: silence is not a loss
                    continue
                self.stats["frames_in"] += 1
                if ts <= last_ts:
                    self.stats["dropped_out_of_order"] += 1
                    continue
                last_ts = ts
                frame = np.asarray(sample, dtype=np.float64)
                bad = ~np.isfinite(frame)
                if bad.any():
                    if self.nan_policy == "drop":
                        self.stats["dropped_nan"] += 1
                        continue
                    self.stats["held_nan"] += 1
                    frame = np.where(bad, held, frame)
                held = frame
                # one sample as a chunk: pylsl hands a contiguous float32 array to liblsl
                # as it is (push_sample converts each of the thousands of values)
                np.copyto(buffer[0], self._forecast(frame), casting="same_kind")
                outlet.push_chunk(buffer, ts)
                self._latency[self.stats["forecasts_out"] % _LATENCIES_KEPT] = (
                    pylsl.local_clock() - (ts + self._clock_offset))
                self.stats["forecasts_out"] += 1
        except KeyboardInterrupt:
            pass
        finally:
            del outlet
        return self._finish()

    def _reconnect(self, inlet, start, duration):
        """Resolve the input again by name after it was lost (its outlet closed, e.g. the
        sensor's program restarted); None when time ran out."""
        self._say(f"input {self.input!r} lost; resolving it again by name")
        del inlet
        pylsl = _pylsl()
        transient = (_lost_error(pylsl), TimeoutError, RuntimeError)
        while not self._stop:
            if duration is not None and time.monotonic() - start >= duration:
                return None
            try:  # the resolver may still list the outlet that went away
                found = self._resolve(0.5)
            except transient:
                time.sleep(0.1)
                continue
            if found is not None:
                self.stats["reconnects"] += 1
                self._stream.reset()  # the frames no longer follow on: a fresh state
                self._say(f"input {self.input!r} back (reconnect {self.stats['reconnects']}); "
                          "the forecaster's state was reset: its forecasts need a primer's "
                          "worth of frames again")
                return found[0]
        return None

    def _finish(self):
        lat = self._latency[: min(self.stats["forecasts_out"], _LATENCIES_KEPT)] * 1e3
        pct = (np.percentile(lat, [50, 90, 99]) if lat.size else np.full(3, np.nan))
        self.stats["latency_ms"] = {"p50": float(pct[0]), "p90": float(pct[1]),
                                    "p99": float(pct[2])}
        s = self.stats
        dropped = s["dropped_nan"] + s["dropped_out_of_order"]
        self._say(
            f"frames in {s['frames_in']}, forecasts out {s['forecasts_out']}, frames dropped "
            f"{dropped} ({s['dropped_nan']} with NaN, {s['dropped_out_of_order']} out of "
            f"order; {s['held_nan']} with NaN held), reconnects {s['reconnects']}; latency "
            f"(input timestamp to forecast) median {pct[0]:.3f} ms, p90 {pct[1]:.3f} ms, "
            f"p99 {pct[2]:.3f} ms"
        )
        return self.stats


def serve(model, input, *, output=None, duration=None, max_frames=None, **params):
    """Serve a fitted forecaster on a Lab Streaming Layer stream; return the counts.

    Parameters
    ----------
    model : estimator, Pipeline, str or os.PathLike
        The model, or the path of a saved one (see :class:`LSLServer`).
    input : str
        Name of the input stream.
    output : str, default=None
        Name of the output stream (``input + "-forecast"``).
    duration : float, default=None
        Seconds to serve; None: until interrupted.
    max_frames : int, default=None
        Frames to take; None: no limit.
    **params : dict
        The other parameters of :class:`LSLServer` (``rate_hz``, ``interval``,
        ``coverage``, ``slip``, ``nan_policy``, ``resolve_timeout``, ``verbose``).

    Returns
    -------
    stats : dict
        Frames in, forecasts out, frames dropped, reconnects, latency percentiles.
    """
    return LSLServer(model, input, output=output, **params).run(duration, max_frames)
