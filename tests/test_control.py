"""Tests of the real-time slip rule and controller (no simulator needed)."""

import subprocess
import sys

import numpy as np
import pytest

from sktactile.control import SlipController, slip_margins, slip_rule
from sktactile.preprocessing import TekscanLayout


# ---------------------------------------------------------------------------- the rule
def test_slip_margins_hand_computed():
    # the Allegro palm outline is the rectangle [0, 110.4] x [0, 92] mm
    force, edge = slip_margins([[10.0, 50.0, 6.0], [108.4, 46.0, 0.5], [55.2, 3.0, 2.0]])
    np.testing.assert_allclose(force, [6.0, 0.5, 2.0])
    np.testing.assert_allclose(edge, [10.0, 2.0, 3.0])


def test_slip_rule_thresholds_are_strict():
    palm = np.array([
        [55.2, 46.0, 8.0],   # centre, loaded: no slip
        [55.2, 46.0, 1.0],   # exactly 1 N: not under 1 N
        [55.2, 46.0, 0.99],  # under 1 N
        [5.0, 46.0, 8.0],    # exactly 5 mm from the thumb-side edge: not closer
        [4.9, 46.0, 8.0],    # closer than 5 mm
        [55.2, 87.5, 8.0],   # 4.5 mm from the finger-side edge
    ])
    assert slip_rule(palm).tolist() == [False, False, True, False, True, True]
    # looser thresholds fire earlier
    assert slip_rule(palm, force_threshold_n=9.0).all()
    assert slip_rule(palm[:2], edge_threshold_mm=50.0).tolist() == [True, True]


def test_slip_rule_reads_the_palm_out_of_39_channels():
    channels = np.zeros((2, 39))
    channels[:, 3:] = 99.0  # finger sections: never looked at
    channels[0, :3] = [55.2, 46.0, 8.0]
    channels[1, :3] = [107.0, 46.0, 8.0]
    assert slip_rule(channels).tolist() == [False, True]


def test_slip_rule_errors():
    with pytest.raises(ValueError, match="palm's 3 channels"):
        slip_rule(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="force_threshold_n must be a positive"):
        slip_rule([55.2, 46.0, 8.0], force_threshold_n=0)
    with pytest.raises(TypeError, match="layout must be a TekscanLayout"):
        slip_rule([55.2, 46.0, 8.0], layout="allegro")


# ---------------------------------------------------------------------------- controller
class _Stream:
    def __init__(self, forecast_fn, horizon):
        self.forecast_fn, self.horizon, self.n = forecast_fn, horizon, 0

    def update(self, frame):
        self.n += 1
        return self.forecast_fn(np.asarray(frame), self.horizon)


class _Forecaster:
    """Linear extrapolation of the force by ``slope`` N per step (a stand-in for an ESN)."""

    n_features_in_ = 3

    def __init__(self, slope):
        self.slope = slope
        self.horizons = []

    def stream(self, horizon):
        self.horizons.append(horizon)

        def forecast(frame, h):
            out = np.repeat(frame[None], h, axis=0)
            out[:, 2] += self.slope * np.arange(1, h + 1)
            return out

        return _Stream(forecast, horizon)


def test_controller_without_prediction_uses_the_measured_frame():
    c = SlipController()
    assert [c.update([55.2, 46.0, f]) for f in (8.0, 3.0, 1.2, 0.8)] == [False] * 3 + [True]
    assert c.n_seen == 4 and c.last_forecast is None


def test_controller_waits_for_the_librarys_primer_by_default():
    """The default washout is the library's 150-frame primer (make_windows' default)."""
    import inspect

    from sktactile.preprocessing import make_windows

    c = SlipController(_Forecaster(slope=-1.0), horizon=3)
    assert c.n_primer == 150 == inspect.signature(make_windows).parameters["n_primer"].default
    assert not any(c.update([55.2, 46.0, 3.5]) for _ in range(149))
    assert c.update([55.2, 46.0, 3.5]) is True  # frame 150: the forecast is used


def test_controller_fires_on_the_forecast_after_the_primer():
    fc = _Forecaster(slope=-1.0)  # the force is forecast to fall by 1 N a step
    c = SlipController(fc, horizon=3, n_primer=2)
    assert fc.horizons == [3]
    # frame 1: 3.5 N forecast to reach 0.5 N in 3 steps, but the primer is not complete
    assert c.update([55.2, 46.0, 3.5]) is False
    assert c.last_forecast is None
    # frame 2: same forecast, now used
    assert c.update([55.2, 46.0, 3.5]) is True
    np.testing.assert_allclose(c.last_forecast[:, 2], [2.5, 1.5, 0.5])
    # a horizon of 2 only reaches 1.5 N: no closing
    c2 = SlipController(fc, horizon=2, n_primer=0)
    assert c2.update([55.2, 46.0, 3.5]) is False
    c2.reset()
    assert c2.n_seen == 0


def test_controller_errors():
    with pytest.raises(ValueError, match="horizon must be a positive number of frames"):
        SlipController(_Forecaster(0.0))
    with pytest.raises(TypeError, match="stream"):
        SlipController(object(), horizon=1)
    wide = _Forecaster(0.0)
    wide.n_features_in_ = 39
    with pytest.raises(ValueError, match="palm's 3 channels"):
        SlipController(wide, horizon=1)
    with pytest.raises(ValueError, match="n_primer"):
        SlipController(n_primer=-1)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        SlipController().update(np.zeros(39))


def test_controller_layout_needs_a_palm():
    strip = TekscanLayout.strip(4)
    with pytest.raises(ValueError, match="no 'palm' section"):
        SlipController(layout=strip)
    with pytest.raises(ValueError, match="no 'palm' section"):
        slip_rule([1.0, 1.0, 2.0], layout=strip)


def test_old_names_in_experiments_are_the_control_objects():
    from sktactile import control, experiments, plotting

    assert experiments.SlipController is control.SlipController
    assert experiments.slip_rule is control.slip_rule
    assert experiments.plot_slip_trial is plotting.plot_slip_trial
    assert "SlipController" not in experiments.__all__


def test_control_imports_no_simulator_and_no_plotting():
    code = ("import sys, sktactile.control; "
            "print([m for m in ('mujoco', 'matplotlib', 'torch', 'librosa') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("with_interval", [False, True])
def test_forecast_margins_by_the_kernel_are_numpys(with_interval, monkeypatch):
    from sktactile import control

    rng = np.random.default_rng(0)
    palm = np.c_[rng.uniform(-10, 120, 500), rng.uniform(-10, 120, 500),
                 rng.uniform(0, 8, 500)]  # CoPs inside and outside the outline
    palm[5, 0], palm[7, 2] = np.nan, np.nan
    interval = None
    if with_interval:
        interval = np.stack([palm - rng.uniform(0, 10, palm.shape),
                             palm + rng.uniform(0, 10, palm.shape)], axis=-1)
        interval[9, 0, 1], interval[11, 2, 0] = np.inf, np.nan
    fast = control.slip_margins(palm, interval=interval)  # 500 steps: the kernel
    monkeypatch.setattr(control, "_KERNEL_MIN_STEPS", 10**9)
    slow = control.slip_margins(palm, interval=interval)  # NumPy
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
