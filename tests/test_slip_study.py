"""Tests of the slip-anticipation study (paper Section III-E, Table IV)."""

import json

import numpy as np
import pytest

from sktactile.experiments import _slip
from sktactile.experiments._slip import (
    MOVING_MM,
    OUTCOMES,
    SlipController,
    _PalmReader,
    latest_catching_step,
    plot_slip_trial,
    record_slip_training,
    run_slip_trial,
    slip_anticipation_study,
    slip_margins,
    slip_rule,
)
from sktactile.preprocessing import TekscanLayout, TekscanSectioner

pytest.importorskip("mujoco")


@pytest.fixture
def seed():
    return 7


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


def test_palm_reader_matches_the_sectioner(seed):
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 256, size=(5, 1050)).astype(np.uint8)
    frames[1] = 0  # an empty palm
    frames[2, :480] = 0
    frames[2, 25] = 100  # one palm taxel: CoP at its centre (6.9, 6.9) mm, 0.7 N
    ref = TekscanSectioner().fit_transform(frames)[:, :3]
    read = _PalmReader(TekscanLayout.allegro())
    got = np.array([read(f) for f in frames])
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(got[2], [6.9, 6.9, 0.7])
    with pytest.raises(ValueError, match=r"shape \(1050,\)"):
        read(np.zeros(39))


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


# ---------------------------------------------------------------------------- one trial
def test_free_trial_slips_during_the_second_tilt():
    rec = run_slip_trial(None, first_direction="ring", seed=3, return_trace=True)
    assert rec["outcome"] == "late" and rec["slipped"]
    assert rec["close_time_s"] is None and rec["horizon_ms"] == 0
    # the second tilt starts at 2 s of the 5 s program; the bottle moves before it falls
    assert 2.0 < rec["moving_time_s"] < rec["slip_time_s"] < 5.0
    tr = rec["trace"]
    n = tr["time_s"].shape[0]
    assert tr["palm"].shape == (n, 3) and n >= 501  # one frame per 10 ms up to 5 s
    np.testing.assert_allclose(np.diff(tr["time_s"]), 0.01, atol=1e-9)
    assert tr["time_s"][0] == 0.0 and tr["time_s"][-1] >= 5.0 - 1e-9
    np.testing.assert_allclose(tr["edge_mm"], slip_margins(tr["palm"])[1])
    moving = np.flatnonzero(tr["displacement_mm"] >= MOVING_MM)[0]
    assert tr["time_s"][moving] == pytest.approx(rec["moving_time_s"])
    assert np.isnan(tr["forecast_min_force_n"]).all()


def test_closing_at_once_is_early_and_catches_the_bottle():
    rec = run_slip_trial(None, seed=3, close_at_step=0)
    assert rec["outcome"] == "early" and not rec["slipped"]
    assert rec["close_time_s"] == 0.0 and rec["phase_at_close"] == "first_tilt"
    assert rec["displacement_at_close_mm"] == 0.0


def test_the_measured_rule_fires_before_the_slip_but_too_late():
    """Without prediction the rule fires shortly before the slip; the fingers need longer."""
    free = run_slip_trial(None, seed=3)
    ref = run_slip_trial(SlipController(), seed=3)
    assert ref["outcome"] == "late"
    lead = free["slip_time_s"] - ref["close_time_s"]
    assert 0.0 < lead < 0.35  # under the fingers' closing time
    last = latest_catching_step(seed=3)
    assert last is not None and last * 0.01 < ref["close_time_s"]
    # the bisection is right at its boundary
    assert not run_slip_trial(None, seed=3, close_at_step=last)["slipped"]
    assert run_slip_trial(None, seed=3, close_at_step=last + 1)["slipped"]


def test_run_slip_trial_errors():
    with pytest.raises(ValueError, match="first_direction must be one of"):
        run_slip_trial(None, first_direction="left")
    with pytest.raises(ValueError, match="must not set 'hold_bottle'"):
        run_slip_trial(None, simulation_params={"hold_bottle": True})
    with pytest.raises(TypeError, match="SlipController"):
        run_slip_trial(object())


def test_plot_slip_trial():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec = run_slip_trial(SlipController(), seed=3, return_trace=True)
    axes = plot_slip_trial(rec)
    force_line = axes[0].lines[0]
    np.testing.assert_allclose(force_line.get_ydata(), rec["trace"]["palm"][:, 2])
    # the close command is drawn where it happened
    xs = [line.get_xdata()[0] for line in axes[1].lines[3:]]
    assert rec["close_time_s"] in xs
    assert "late" in axes[0].get_title()
    with pytest.raises(ValueError, match="return_trace=True"):
        plot_slip_trial({k: v for k, v in rec.items() if k != "trace"})
    with pytest.raises(ValueError, match="2 Axes"):
        plot_slip_trial(rec, axes=[axes[0]])
    plt.close("all")


# ---------------------------------------------------------------------------- training
def test_open_training_recordings_end_before_the_slip(seed):
    recs, finger_max = record_slip_training(2, training="open", random_state=seed)
    assert len(recs) == 2
    # the open hand's fingers carry nothing: the palm's channels hold the whole signal
    assert finger_max == 0.0
    for x in recs:
        assert x.shape[1] == 3 and 300 < x.shape[0] < 501
        assert x[:, 2].min() > 0  # the bottle still lies on the palm in every frame kept
    with pytest.raises(ValueError, match="training must be one of"):
        record_slip_training(1, training="strapped")
    with pytest.raises(ValueError, match="seeds must hold"):
        record_slip_training(2, seeds=[1])


def test_study_refuses_held_recordings_without_palm_load(monkeypatch):
    empty = [np.tile([55.2, 46.0, 0.0], (501, 1))]
    monkeypatch.setattr(_slip, "record_slip_training", lambda *a, **k: (empty, 0.0))
    with pytest.raises(ValueError, match="carry no palm load"):
        slip_anticipation_study(n_train=1, n_test_per_side=1, training="held")


# ---------------------------------------------------------------------------- the study
def _check_study(res, n_per_side, horizons):
    assert [row["horizon_ms"] for row in res["slip"]] == list(horizons)
    rows = [*res["slip"], res["no_prediction"]]
    for row in rows:
        assert sum(row[k] for k in OUTCOMES) == 2 * n_per_side
        for side in ("thumb", "ring"):
            assert sum(row["by_side"][side][k] for k in OUTCOMES) == n_per_side
            assert sum(row["by_side"][s]["late"] for s in ("thumb", "ring")) == row["late"]
    assert len(res["trials"]) == 2 * n_per_side * (1 + len(horizons))
    # training and test trials are distinct simulations
    test = res["config"]["test_seeds"]["thumb"] + res["config"]["test_seeds"]["ring"]
    assert not set(test) & set(res["config"]["train_seeds"])
    # paired design: every controller sees the same measured frames until it first closes,
    # and a forecasting controller also checks the measured frame, so it never closes
    # later than the reference
    ref = {(r["first_direction"], r["seed"]): r for r in res["trials"] if r["horizon_ms"] == 0}
    for r in res["trials"]:
        key = (r["first_direction"], r["seed"])
        assert key in ref
        if ref[key]["close_step"] is not None:
            assert r["close_step"] is not None
            assert r["close_step"] <= ref[key]["close_step"]
    json.dumps(res)  # plain data


def test_quick_study():
    res = slip_anticipation_study(quick=True, training="open", random_state=0)
    assert res["config"]["n_train"] == 6 and res["config"]["n_test_per_side"] == 1
    _check_study(res, 1, (10, 30, 50))
    # the lead is the free slip time minus the close command
    for row in res["slip"]:
        lead = row["lead_s"]
        if lead["n"]:
            assert lead["min"] <= lead["mean"] <= lead["max"]


def test_study_is_deterministic():
    kw = {"horizons_ms": (20,), "n_train": 2, "n_test_per_side": 1, "training": "open",
          "random_state": 3}
    a, b = slip_anticipation_study(**kw), slip_anticipation_study(**kw)
    assert a == b


def test_study_errors():
    with pytest.raises(ValueError, match="whole number of 10 ms"):
        slip_anticipation_study(horizons_ms=(15,))
    with pytest.raises(ValueError, match="positive numbers of ms"):
        slip_anticipation_study(horizons_ms=(0,))
    with pytest.raises(ValueError, match="n_train must be a positive integer"):
        slip_anticipation_study(n_train=0)
    with pytest.raises(ValueError, match="training must be one of"):
        slip_anticipation_study(training="glued")


@pytest.mark.slow
def test_full_study():
    res = slip_anticipation_study(training="open", diagnose=True, random_state=0)
    _check_study(res, 5, (10, 30, 50))
    for side in ("thumb", "ring"):
        assert len(res["required_lead_s"][side]) == 5
