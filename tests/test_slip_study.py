"""Tests of the slip-anticipation study (paper Section III-E, Table IV)."""

import json

import numpy as np
import pytest

from sktactile.control import SlipController, slip_margins
from sktactile.experiments import _slip
from sktactile.experiments._slip import (
    MOVING_MM,
    OUTCOMES,
    latest_catching_step,
    record_slip_training,
    run_slip_trial,
    slip_anticipation_study,
)
from sktactile.plotting import plot_slip_trial
from sktactile.preprocessing import TekscanSectioner

# Tests marked slow run the MuJoCo open-palm scene; the others check arguments before any
# simulation starts (the default run starts none: see conftest.py).


@pytest.fixture
def seed():
    return 7


# ---------------------------------------------------------------------------- one trial
@pytest.mark.slow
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
    assert tr["palm"][:, 2].max() > 0  # the palm channels are read from the frames
    moving = np.flatnonzero(tr["displacement_mm"] >= MOVING_MM)[0]
    assert tr["time_s"][moving] == pytest.approx(rec["moving_time_s"])
    assert np.isnan(tr["forecast_min_force_n"]).all()


@pytest.mark.slow
def test_closing_at_once_is_early_and_catches_the_bottle():
    rec = run_slip_trial(None, seed=3, close_at_step=0)
    assert rec["outcome"] == "early" and not rec["slipped"]
    assert rec["close_time_s"] == 0.0 and rec["phase_at_close"] == "first_tilt"
    assert rec["displacement_at_close_mm"] == 0.0


@pytest.mark.slow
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


@pytest.mark.slow
def test_plot_slip_trial():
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
@pytest.mark.slow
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


@pytest.mark.slow
def test_quick_study():
    res = slip_anticipation_study(quick=True, training="open", random_state=0)
    assert res["config"]["n_train"] == 6 and res["config"]["n_test_per_side"] == 1
    _check_study(res, 1, (10, 30, 50))
    # the lead is the free slip time minus the close command
    for row in res["slip"]:
        lead = row["lead_s"]
        if lead["n"]:
            assert lead["min"] <= lead["mean"] <= lead["max"]


@pytest.mark.slow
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


@pytest.mark.slow
def test_study_docstring_example():
    # the Examples of slip_anticipation_study, which the default run skips
    res = slip_anticipation_study(horizons_ms=(50,), n_train=2, n_test_per_side=1,
                                  training="open")
    assert [sorted(row) for row in res["slip"]][0][:6] == [
        "by_side", "early", "horizon_ms", "late", "lead_s", "no_close"]
    row = res["slip"][0]
    assert row["early"] + row["on_time"] + row["late"] + row["no_close"] == 2


@pytest.mark.slow
def test_trial_palm_channels_are_the_sectioners():
    # run_slip_trial reads the palm with TekscanSectioner: the trace equals sectioning the
    # frames the simulation returned
    from sktactile.datasets import OpenPalmSlipSimulation

    rec = run_slip_trial(None, seed=3, return_trace=True)
    sim = OpenPalmSlipSimulation("water", first_direction="thumb")
    frames = [sim.reset(seed=3)] + [sim.step() for _ in range(20)]
    palm = TekscanSectioner().fit_transform(np.asarray(frames))[:, :3]
    np.testing.assert_allclose(rec["trace"]["palm"][:21], palm)
