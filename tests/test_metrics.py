import numpy as np
import pytest
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.model_selection import GroupKFold, cross_val_score

from sktactile.metrics import (
    cop_error,
    error_by_horizon,
    force_error,
    forecast_mse,
    get_scorer,
    neg_cop_error_scorer,
    neg_force_error_scorer,
)
from sktactile.preprocessing import TekscanLayout


def _pair():
    # 2 windows, 2 steps, 2 sections (6 channels)
    y_true = np.zeros((2, 2, 6))
    y_pred = np.zeros((2, 2, 6))
    y_pred[0, 0, 0:3] = [3.0, 4.0, 1.0]  # section 0: CoP off by 5 mm, force by 1 N
    y_pred[1, 1, 3:6] = [0.0, 6.0, -2.0]  # section 1: CoP off by 6 mm, force by 2 N
    return y_true, y_pred


def test_cop_and_force_hand_computed():
    y_true, y_pred = _pair()
    assert cop_error(y_true, y_pred) == pytest.approx(11 / 8)
    assert force_error(y_true, y_pred) == pytest.approx(3 / 8)
    np.testing.assert_allclose(cop_error(y_true, y_pred, reduce="section"), [5 / 4, 6 / 4])
    np.testing.assert_allclose(cop_error(y_true, y_pred, reduce="horizon"), [5 / 4, 6 / 4])
    np.testing.assert_allclose(force_error(y_true, y_pred, reduce="horizon"), [1 / 4, 2 / 4])
    none = cop_error(y_true, y_pred, reduce="none")
    assert none.shape == (2, 2, 2) and none[0, 0, 0] == 5 and none[1, 1, 1] == 6
    assert cop_error(y_true, y_pred, sections=[1]) == pytest.approx(6 / 4)
    # a single section's three channels (palm only)
    assert cop_error(y_true[..., :3], y_pred[..., :3]) == pytest.approx(5 / 4)
    # the metric is symmetric and zero on identical arrays
    assert cop_error(y_pred, y_true) == cop_error(y_true, y_pred)
    assert force_error(y_true, y_true) == 0.0


def test_section_names_resolve():
    rng = np.random.default_rng(0)
    y_true, y_pred = rng.normal(size=(2, 4, 5, 39))
    palm = cop_error(y_true, y_pred, sections="palm")
    assert palm == pytest.approx(cop_error(y_true[..., :3], y_pred[..., :3]))
    thumb = force_error(y_true, y_pred, sections=["thumb_distal"])
    assert thumb == pytest.approx(np.mean(np.abs(y_true[..., 38] - y_pred[..., 38])))
    lay = TekscanLayout.from_grids([(1, 1), (1, 1)], ["left", "right"])
    y6t, y6p = rng.normal(size=(2, 3, 6))
    assert cop_error(y6t, y6p, sections="right", layout=lay) == pytest.approx(
        cop_error(y6t[:, 3:], y6p[:, 3:])
    )
    with pytest.raises(ValueError, match="Unknown section 'pinky'"):
        cop_error(y_true, y_pred, sections="pinky")
    with pytest.raises(ValueError, match="layout has 2"):
        cop_error(y_true, y_pred, sections="left", layout=lay)


def test_metric_errors():
    with pytest.raises(ValueError, match="same shape"):
        cop_error(np.zeros((2, 3)), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="multiple of 3"):
        force_error(np.zeros((2, 4)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="reduce must be one of"):
        cop_error(np.zeros((2, 3)), np.zeros((2, 3)), reduce="median")
    with pytest.raises(ValueError, match="outside"):
        cop_error(np.zeros((2, 3)), np.zeros((2, 3)), sections=[1])
    with pytest.raises(ValueError, match="3-D"):
        error_by_horizon(np.zeros((2, 3)), np.zeros((2, 3)))


def test_error_by_horizon():
    y_true, y_pred = _pair()
    curve = error_by_horizon(y_true, y_pred, rate=100)
    # per window per step: mean over 2 sections: [[2.5, 0], [0, 3]]
    np.testing.assert_allclose(curve.errors, [[2.5, 0.0], [0.0, 3.0]])
    np.testing.assert_allclose(curve.mean, [1.25, 1.5])
    np.testing.assert_allclose(curve.std, [1.25, 1.5])
    np.testing.assert_allclose(curve.time_s, [0.01, 0.02])
    f = error_by_horizon(y_true, y_pred, kind="force", sections=[0])
    np.testing.assert_allclose(f.mean, [0.5, 0.0])
    assert f.time_s is None and f.step.tolist() == [1, 2]


class _Shift(RegressorMixin, BaseEstimator):
    """Predicts the last primer step plus an offset, for every future step."""

    def __init__(self, offset=0.0):
        self.offset = offset

    def fit(self, X, y):
        self.horizon_ = y.shape[1]
        return self

    def predict(self, X):
        return np.repeat(X[:, -1:, :], self.horizon_, axis=1) + self.offset


def test_scorers_in_cross_validation_on_3d_targets():
    X = np.zeros((8, 5, 3))
    y = np.zeros((8, 4, 3))
    groups = np.repeat(np.arange(4), 2)
    est = _Shift(offset=1.0)  # CoP off by sqrt(2), force by 1 on every step
    scores = cross_val_score(
        est, X, y, groups=groups, cv=GroupKFold(2), scoring=neg_cop_error_scorer
    )
    np.testing.assert_allclose(scores, -np.sqrt(2))
    fs = cross_val_score(est, X, y, cv=2, scoring=neg_force_error_scorer)
    np.testing.assert_allclose(fs, -1.0)
    est.fit(X, y)
    assert get_scorer("neg_forecast_mse")(est, X, y) == pytest.approx(-1.0)
    assert forecast_mse(y, est.predict(X)) == pytest.approx(1.0)
    palm = get_scorer("neg_cop_error", sections=[0])
    assert palm(est, X, y) == pytest.approx(-np.sqrt(2))
    assert get_scorer("r2") is not None
    with pytest.raises(ValueError, match="only accepted"):
        get_scorer("r2", sections=[0])


def test_scorer_on_windows_from_trials_with_esn():
    # trials -> windows -> ESN forecaster -> scorer: the scorer returns minus the CoP error
    # of the forecaster's own predictions, fold by fold (GroupKFold keeps trials apart)
    from sklearn.base import clone

    from sktactile.esn import ESNRegressor
    from sktactile.preprocessing import make_windows

    t = np.arange(300) / 100
    trials = np.stack(
        [
            np.column_stack([10 * np.sin(2 * t + p) + 40, 5 * np.cos(2 * t + p) + 50, 2 + t])
            for p in (0.0, 0.7, 1.4, 2.1)
        ]
    )
    w = make_windows(trials, n_primer=40, horizon=20, stride=20)
    est = ESNRegressor(n_reservoir=30, horizon=20, random_state=0)
    cv = list(GroupKFold(2).split(w.X, w.y, w.groups))
    scores = cross_val_score(est, w.X, w.y, cv=cv, scoring=neg_cop_error_scorer)
    for score, (train, test) in zip(scores, cv, strict=True):
        fitted = clone(est).fit(w.X[train], w.y[train])
        assert score == pytest.approx(-cop_error(w.y[test], fitted.predict(w.X[test])))
        assert score < 0


def test_score_of_a_channel_at_rounding_level_counts_as_constant(rng):
    from numpy.testing import assert_allclose
    from sklearn.metrics import r2_score

    from sktactile.utils._scoring import sequence_r2_score

    y = rng.normal(size=(20, 5, 3))
    pred = y + 0.1 * rng.normal(size=y.shape)
    live = r2_score(y[:, :, :2].reshape(-1, 2), pred[:, :, :2].reshape(-1, 2),
                    multioutput="raw_values")
    # a section that nothing touches: rounding noise (variance 5e-24), predicted 0
    y[:, :, 2] = 2e-12 * rng.normal(size=(20, 5))
    pred[:, :, 2] = 0.0
    assert_allclose(sequence_r2_score(y, pred), (live.sum() + 1.0) / 3)
    pred[:, :, 2] = 0.5  # a wrong prediction of the constant channel scores 0
    assert_allclose(sequence_r2_score(y, pred), live.sum() / 3)
    # without such a channel, scikit-learn's r2_score unchanged
    assert sequence_r2_score(y[:, :, :2], pred[:, :, :2]) == r2_score(
        y[:, :, :2].reshape(-1, 2), pred[:, :, :2].reshape(-1, 2))
