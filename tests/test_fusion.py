"""WeightedFusion and AudioTactileWindows: alignment, blend and feedback, causality, search."""

import pickle

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import Pipeline

from sktactile.esn import AudioESNForecaster, ESNRegressor
from sktactile.esn import _reservoir as reservoir
from sktactile.fusion import AudioTactileWindows, WeightedFusion, make_audio_tactile_windows
from sktactile.preprocessing import MelSpectrogram
from sktactile.utils._sklearn_compat import _safe_indexing

RATE = 2000  # Hz; 20 audio samples per 100 Hz tactile step keeps the tests fast
LEAD = 8  # the sound leads the force by 8 steps


def synthetic(n_trials, n_steps, rng):
    """Tactile channels driven by a hidden slow process that is audible LEAD steps early.

    Channel 0 follows the process ``s``; channel 1 is half of it plus a predictable
    oscillation; channel 2 a force-like ``1 + 0.3 s^2``. The audio is a 300 Hz tone whose
    amplitude is ``exp(s(t + LEAD))`` plus a little noise.
    """
    spt = RATE // 100
    kernel = np.exp(-0.5 * (np.arange(-40, 41) / 12.0) ** 2)
    kernel /= kernel.sum()
    trials, audio = [], []
    for _ in range(n_trials):
        s = 6 * np.convolve(rng.randn(n_steps + 200), kernel, mode="same")[100 : 100 + n_steps + LEAD]
        k = np.arange(n_steps)
        trials.append(np.c_[s[:n_steps], 0.5 * s[:n_steps] + np.sin(0.05 * k), 1 + 0.3 * s[:n_steps] ** 2])
        env = np.repeat(np.exp(s[LEAD : LEAD + n_steps]), spt)
        t = np.arange(n_steps * spt) / RATE
        audio.append(0.1 * env * np.sin(2 * np.pi * 300 * t) + 0.01 * rng.randn(t.size))
    return np.stack(trials), np.stack(audio)


def make_fusion(**params):
    return WeightedFusion(
        ESNRegressor(n_reservoir=40, horizon=40, strategy="recursive",
                     random_state=0),
        Pipeline(
            [
                ("mel", MelSpectrogram(sample_rate=RATE, n_mels=8)),
                ("esn", AudioESNForecaster(n_reservoir=30, alpha=1e-3, random_state=0)),
            ]
        ),
        **params,
    )


@pytest.fixture(scope="module")
def data():
    rng = np.random.RandomState(0)
    trials, audio = synthetic(6, 500, rng)
    kw = dict(audio_rate=RATE, n_primer=100, horizon=40, stride=10)
    train = make_audio_tactile_windows(trials[:4], audio[:4], **kw)
    test = make_audio_tactile_windows(trials[4:], audio[4:], **kw)
    return trials, audio, train, test


@pytest.fixture(scope="module")
def fitted(data):
    _, _, train, _ = data
    return make_fusion().fit(train.X, train.y)


def fitted_data(data):
    _, _, train, _ = data
    return train.X, train.y


def naive_fused(fusion, X):
    """Reference: the unfolded ESN recursion with the blend fed back, one step at a time."""
    est = fusion.tactile_estimator_
    U = (X.tactile - est.center_) / est.scale_
    a, N = est.leak_rates_, est.n_reservoir
    x = np.zeros((U.shape[0], N))
    for t in range(U.shape[1]):
        x = (1 - a) * x + a * np.tanh(U[:, t] @ est.W_in_.T + x @ est.W_.T + est.bias_)
    A = fusion.audio_estimator_.predict(X.clips(0))[:, :, fusion.audio_columns_]
    dims = fusion.dims_
    A = (A - est.center_[dims]) / est.scale_[dims]
    u, out = U[:, -1], []
    for h in range(est.horizon):
        y = est.readout_[0] + x @ est.readout_[1 : 1 + N] + u @ est.readout_[1 + N :]
        if h < fusion.n_audio_steps_:
            w = fusion.weights_[h]
            y[:, dims] = w * A[:, h] + (1 - w) * y[:, dims]
        out.append(y)
        x = (1 - a) * x + a * np.tanh(y @ est.W_in_.T + x @ est.W_.T + est.bias_)
        u = y
    return np.stack(out, axis=1) * est.scale_ + est.center_


# ----------------------------------------------------------------------------- container
def test_container_indexing_and_alignment():
    tactile = np.arange(5 * 4 * 2, dtype=float).reshape(5, 4, 2)
    audio = np.arange(5 * 12, dtype=float).reshape(5, 12)
    X = AudioTactileWindows(tactile, audio, audio_rate=200, tactile_rate=100, audio_origin=10)
    assert X.shape == (5, 4, 2) and len(X) == 5 and X.n_clip == 8
    for key in ([3, 1], np.array([3, 1]), np.array([False, True, False, True, False])[::-1]):
        sub = X[key]
        np.testing.assert_array_equal(sub.tactile, tactile[key])
        np.testing.assert_array_equal(sub.audio, audio[key])
        assert sub.audio_origin == 10
    assert len(X[2]) == 1 and X[1:4].shape == (3, 4, 2)
    np.testing.assert_array_equal(_safe_indexing(X, [4, 0]).audio, audio[[4, 0]])
    # clip of one primer (8 samples) ending at the origin, then one step (2 samples) later
    np.testing.assert_array_equal(X.clips(0)[0], audio[0, 2:10])
    np.testing.assert_array_equal(X.clips(1)[0], audio[0, 4:12])
    with pytest.raises(ValueError, match="needs audio up to sample 14, but the clips hold 12"):
        X.clips(2)


def test_container_errors():
    with pytest.raises(ValueError, match="misaligned: 3 tactile windows but 2 audio clips"):
        AudioTactileWindows(np.zeros((3, 150, 39)), np.zeros((2, 24000)), audio_rate=16000)
    with pytest.raises(ValueError, match="does not cover the primer: .* spans 24000 audio"):
        AudioTactileWindows(np.zeros((3, 150, 39)), np.zeros((3, 16000)), audio_rate=16000)
    with pytest.raises(ValueError, match="audio_rate must be a positive number"):
        AudioTactileWindows(np.zeros((3, 150, 39)), np.zeros((3, 24000)), audio_rate=0)
    with pytest.raises(ValueError, match="tactile must be a numeric 3-D array"):
        AudioTactileWindows(np.zeros((150, 39)), np.zeros((3, 24000)), audio_rate=16000)
    with pytest.raises(ValueError, match=r"audio_origin must be an integer sample index in \[0, 24000\]"):
        AudioTactileWindows(np.zeros((3, 150, 39)), np.zeros((3, 24000)), audio_rate=16000,
                            audio_origin=30000)


def test_make_windows_aligns_audio_with_primer_end():
    trials = np.zeros((2, 30, 1))
    audio = np.tile(np.arange(30 * 4, dtype=float), (2, 1))  # sample index as value
    w = make_audio_tactile_windows(trials, audio, audio_rate=400, n_primer=10, horizon=5,
                                   stride=5, audio_after=3)
    assert w.X.n_clip == 40 and w.X.audio_origin == 40 and w.X.audio.shape == (8, 52)
    for i, s in enumerate(w.start):
        end = (s + 10) * 4  # primer of window i ends at tactile step s + 10
        np.testing.assert_array_equal(w.X.clips(0)[i], np.arange(end - 40, end))
        np.testing.assert_array_equal(w.X.clips(3)[i], np.arange(end - 28, end + 12))
    with pytest.raises(ValueError, match="audio_after=20 steps needs samples up to"):
        make_audio_tactile_windows(trials, audio, audio_rate=400, n_primer=10, horizon=5,
                                   stride=5, audio_after=20)


# ----------------------------------------------------------------------------- blend kernels
def test_blend_kernels_agree_and_zero_weight_is_plain_rollout(rng):
    N, C, H, n = 12, 3, 15, 4
    esn = ESNRegressor(n_reservoir=N, horizon=H, strategy="recursive",
                       random_state=0).fit(rng.randn(n, 30, C))
    F, f = reservoir.closed_loop_matrix(esn.W_, esn.W_in_, esn.bias_, esn.readout_)
    U = rng.randn(n, 30, C)
    x = reservoir.run_states_numpy(U, esn.W_, esn.W_in_, esn.bias_, esn.leak_rates_, last_only=True)
    targets, weights = rng.randn(n, 5, C), rng.uniform(size=(5, C))
    ref = reservoir.rollout_numpy(x, U[:, -1], F, f, esn.leak_rates_, H)
    zero = reservoir.rollout_numpy(x, U[:, -1], F, f, esn.leak_rates_, H, targets=targets,
                           weights=np.zeros((5, C)), W_in=esn.W_in_)
    np.testing.assert_array_equal(zero, ref)
    blended = reservoir.rollout_numpy(x, U[:, -1], F, f, esn.leak_rates_, H, targets=targets,
                              weights=weights, W_in=esn.W_in_)
    out = np.empty((n, H, C))
    reservoir.blend_kernels()["blend_forecast_batch"](U, esn.W_, esn.W_in_, esn.bias_, esn.leak_rates_,
                                              F, f, targets, weights, out)
    np.testing.assert_allclose(out, blended, rtol=1e-9, atol=1e-9)
    # step 0 is the convex blend of the plain readout and the target
    np.testing.assert_allclose(blended[:, 0], weights[0] * targets[:, 0] + (1 - weights[0]) * ref[:, 0])
    assert not np.allclose(blended[:, 6:], ref[:, 6:])  # the blend propagated past step 5


# ----------------------------------------------------------------------------- fusion
@pytest.mark.parametrize("n", [7, 40])  # Numba per-window path and batched NumPy path
def test_predict_equals_reference_feedback(data, fitted, n):
    _, _, _, test = data
    X = test.X[:n]
    np.testing.assert_allclose(fitted.predict(X), naive_fused(fitted, X), rtol=1e-8, atol=1e-8)


def test_weights_none_is_tactile_only_and_one_is_audio(data, fitted):
    _, _, train, test = data
    none = clone(fitted).set_params(weights=None).fit(train.X, train.y)
    np.testing.assert_allclose(
        none.predict(test.X), none.tactile_estimator_.predict(test.X.tactile), atol=1e-10
    )
    ones = clone(fitted).set_params(weights=np.ones(30)).fit(train.X, train.y)
    pred = ones.predict(test.X)
    audio = ones.audio_estimator_.predict(test.X.clips(0))
    np.testing.assert_allclose(pred[:, :10], audio, atol=1e-10)  # w = 1: audio replaces
    tactile = ones.tactile_estimator_.predict(test.X.tactile)
    assert np.abs(pred[:, 10:] - tactile[:, 10:]).max() > 1e-3  # ... and is fed back


def test_fitted_weights_are_per_step_least_squares(data, fitted):
    _, _, train, _ = data
    w = fitted.weights_
    assert w.shape == (10, 3) and w.min() >= 0 and w.max() <= 1
    # step 0 has no earlier blend: plain least squares on the tactile-only first step
    T = fitted.tactile_estimator_.predict(train.X.tactile)[:, 0]
    A = fitted.audio_estimator_.predict(train.X.clips(0))[:, 0]
    Y = train.y[:, 0]
    expected = np.clip(np.sum((Y - T) * (A - T), axis=0) / np.sum((A - T) ** 2, axis=0), 0, 1)
    np.testing.assert_allclose(w[0], expected, rtol=1e-6, atol=1e-9)
    # the audio hears channel 0 LEAD steps early: its weight rises towards the far steps
    assert w[-1, 0] > 0.5 > w[0, 0]


def test_unrelated_audio_gets_small_weights(data):
    _, _, train, _ = data
    rng = np.random.RandomState(1)
    noise = AudioTactileWindows(train.X.tactile, rng.randn(*train.X.audio.shape),
                                audio_rate=RATE)
    fusion = make_fusion().fit(noise, train.y)
    assert fusion.weights_.mean() < 0.15


def test_fusion_beats_tactile_on_held_out_trials(data, fitted):
    _, _, _, test = data
    fused = fitted.predict(test.X)
    tactile = fitted.tactile_estimator_.predict(test.X.tactile)
    # over the 10 steps the audio forecast covers, the audible channel 0 is much better
    err_f = np.abs(fused - test.y)[:, :10, 0].mean()
    err_t = np.abs(tactile - test.y)[:, :10, 0].mean()
    assert err_f < 0.7 * err_t
    # a channel with weight 0 changes only through the feedback from step 1 on
    only0 = clone(fitted).set_params(dims=[0]).fit(*fitted_data(data))
    fused0, tactile0 = only0.predict(test.X), only0.tactile_estimator_.predict(test.X.tactile)
    np.testing.assert_allclose(fused0[:, 0, 1], tactile0[:, 0, 1], atol=1e-10)
    assert np.abs(fused0[:, 1:, 1] - tactile0[:, 1:, 1]).max() > 1e-3


def test_causal_by_default_offline_needs_option(data):
    trials, audio, train, _ = data
    causal = make_fusion().fit(train.X, train.y)
    # the audio after the origin never reaches a causal forecast
    w = make_audio_tactile_windows(trials[4:], audio[4:], audio_rate=RATE, n_primer=100,
                                   horizon=40, stride=10, audio_after=10)
    later = w.X.audio.copy()
    later[:, w.X.audio_origin :] = 5.0
    changed = AudioTactileWindows(w.X.tactile, later, audio_rate=RATE,
                                  audio_origin=w.X.audio_origin)
    np.testing.assert_array_equal(causal.predict(w.X), causal.predict(changed))
    with pytest.raises(ValueError, match="set offline=True"):
        make_fusion(audio_steps=(0, 10)).fit(train.X, train.y)
    offline = make_fusion(audio_steps=(0, 10), offline=True).fit(train.X, train.y)
    with pytest.raises(ValueError, match="needs audio up to sample"):
        offline.predict(train.X)  # these clips end at the origin
    p = offline.predict(w.X)
    assert not np.allclose(p, offline.predict(changed))
    # steps 0-9 come from the origin forecast, 10-19 from the one taken 10 steps later
    np.testing.assert_allclose(p[:, :10], causal.predict(w.X)[:, :10], atol=1e-10)
    with pytest.raises(ValueError, match="a stream can only use audio_steps"):
        offline.stream()


def test_weight_shapes_and_errors(data):
    _, _, train, _ = data
    grid = np.linspace(0, 1, 30)
    flat = make_fusion(weights=tuple(grid)).fit(train.X, train.y)
    np.testing.assert_array_equal(flat.weights_, grid.reshape(10, 3))  # step-major
    with pytest.raises(ValueError, match=r"weights must have shape \(10, 3\)"):
        make_fusion(weights=np.ones(29)).fit(train.X, train.y)
    with pytest.raises(ValueError, match=r"weights must lie in \[0, 1\]"):
        make_fusion(weights=np.full(30, 1.5)).fit(train.X, train.y)
    with pytest.raises(TypeError, match="X must be an AudioTactileWindows"):
        make_fusion().fit(train.X.tactile, train.y)
    with pytest.raises(ValueError, match=r"y must hold the tactile future after each primer"):
        make_fusion().fit(train.X, train.y[:, :, :2])
    with pytest.raises(ValueError, match=r"dims must be distinct integers \[0, 3\)"):
        make_fusion(dims=(0, 3)).fit(train.X, train.y)
    lean = make_fusion(dims=(0, 2))
    lean.set_params(audio_estimator__esn__channels=(1,))
    with pytest.raises(ValueError, match=r"lack the blended dims \[0, 2\]"):
        lean.fit(train.X, train.y)
    fusion = make_fusion().fit(train.X, train.y)
    other = AudioTactileWindows(train.X.tactile, train.X.audio, audio_rate=RATE / 2)
    with pytest.raises(ValueError, match="audio at 1000 Hz.* fitted with 2000 Hz"):
        fusion.predict(other)


# scikit-learn's checks that never fit: the rest need 2-D arrays, which WeightedFusion
# declares it does not take (two_d_array=False); their equivalents on containers follow
_API_CHECKS = [
    "check_estimator_cloneable", "check_estimator_repr", "check_no_attributes_set_in_init",
    "check_parameters_default_constructible", "check_get_params_invariance",
    "check_set_params", "check_do_not_raise_errors_in_init_or_set_params",
    "check_mixin_order", "check_estimator_tags_renamed", "check_valid_tag_types",
    "check_estimators_unfitted",
]


def test_common_checks_skip_fusion_and_api_checks_pass():
    from sklearn.utils import estimator_checks

    fusion = make_fusion()
    with pytest.warns(estimator_checks.SkipTestWarning, match="requires input"):
        estimator_checks.check_estimator(fusion)  # runs no check: none takes a container
    for name in _API_CHECKS:
        getattr(estimator_checks, name)(type(fusion).__name__, fusion)


def test_estimator_conventions_on_containers(data):
    """What sklearn's common checks would test, on the multimodal input."""
    _, _, train, test = data
    fusion = make_fusion()
    before = {key: joblib.hash(value) for key, value in fusion.get_params(deep=True).items()}
    assert fusion.fit(train.X, train.y) is fusion
    after = {key: joblib.hash(value) for key, value in fusion.get_params(deep=True).items()}
    assert after == before  # nothing overwritten (nor fitted in place) by fit
    assert fusion.n_features_in_ == 3 and len(fusion.estimators_) == 2
    assert fusion.audio_estimator is not fusion.audio_estimator_  # clones
    assert not hasattr(fusion.audio_estimator, "steps") or not hasattr(
        fusion.audio_estimator[-1], "readout_"
    )
    first = fusion.predict(test.X)
    np.testing.assert_array_equal(fusion.fit(train.X, train.y).predict(test.X), first)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(fusion)).predict(test.X), first)
    # windows are independent: predicting a subset gives those rows
    idx = np.array([5, 0, 13])
    np.testing.assert_allclose(fusion.predict(test.X[idx]), first[idx], atol=1e-12)


def test_cross_val_with_group_kfold(data):
    _, _, train, _ = data
    cv = GroupKFold(n_splits=2)
    scores = cross_val_score(make_fusion(), train.X, train.y, groups=train.groups, cv=cv)
    # the same numbers by hand: both modalities were split together along the windows
    for score, (tr, te) in zip(scores, cv.split(train.X, train.y, train.groups), strict=True):
        assert set(train.groups[tr]).isdisjoint(train.groups[te])
        model = make_fusion().fit(train.X[tr], train.y[tr])
        assert score == pytest.approx(model.score(train.X[te], train.y[te]), rel=1e-12)


def test_pso_search_sets_indexed_parameters(data):
    from sktactile.model_selection import PSOSearchCV, audio_esn_space

    _, _, train, _ = data
    space = audio_esn_space(primer_s=1.0, mel_prefix="audio_estimator__mel__",
                            esn_prefix="audio_estimator__esn__", fusion_prefix="")
    space["audio_estimator__mel__window_length"] = (0.1, 0.2)
    search = PSOSearchCV(make_fusion(), space, n_particles=2, n_iter=1, cv=2,
                         random_state=0, error_score="raise")
    search.fit(train.X, train.y)
    best = search.best_estimator_
    assert len(best.weights) == 30
    np.testing.assert_allclose(best.weights_.ravel(), best.weights)
    scal = best.audio_estimator_[-1].input_scaling
    assert len(scal) == 4
    W_in = best.audio_estimator_[-1].W_in_
    assert np.all(np.abs(W_in[:, :2]) <= scal[0] + 1e-12)  # 8 bands: groups of 2


def test_stream_equals_predict(data, fitted):
    trials, audio, _, _ = data
    spt = RATE // 100
    trial, track = trials[5], audio[5]
    stream = fitted.stream()
    starts = [0, 37]
    outs = {}
    for t in range(100 + max(starts)):
        out = stream.update(trial[t], track[t * spt : (t + 1) * spt])
        if t + 1 - 100 in starts:
            outs[t + 1 - 100] = out
    for s in starts:
        X = AudioTactileWindows(trial[None, s : s + 100], track[None, s * spt : (s + 100) * spt],
                                audio_rate=RATE)
        # a fresh stream primes from zero like predict; later windows carry the state on
        if s == 0:
            np.testing.assert_allclose(outs[s], fitted.predict(X)[0], rtol=1e-6, atol=1e-6)
    # the later forecast uses the audio ending at its own origin (causal): compare against
    # a fresh stream fed only that window
    fresh = fitted.stream()
    s = starts[1]
    for t in range(s, s + 100):
        out = fresh.update(trial[t], track[t * spt : (t + 1) * spt])
    X = AudioTactileWindows(trial[None, s : s + 100], track[None, s * spt : (s + 100) * spt],
                            audio_rate=RATE)
    np.testing.assert_allclose(out, fitted.predict(X)[0], rtol=1e-6, atol=1e-6)
    assert fresh.reset().n_seen == 0
    with pytest.raises(ValueError, match=r"frame must be a finite array of shape \(3,\)"):
        fresh.update(np.zeros(4), np.zeros(20))


def test_out_of_fold_weights(data):
    from sklearn.base import clone
    from sklearn.model_selection import KFold

    _, _, train, _ = data
    fusion = make_fusion(cv=KFold(3)).fit(train.X, train.y)
    # the weights are fitted on forecasts of clones that never saw the window
    A = fusion._out_of_fold_audio(fusion.audio_estimator, train.X.clips(0), train.y)
    for tr, te in KFold(3).split(train.y):
        other = clone(fusion.audio_estimator).fit(train.X.clips(0)[tr], train.y[tr])
        np.testing.assert_allclose(A[te], other.predict(train.X.clips(0)[te]))
    T = fusion.tactile_estimator_.predict(train.X.tactile)[:, 0]
    Y = train.y[:, 0]
    expected = np.clip(np.sum((Y - T) * (A[:, 0] - T), axis=0)
                       / np.sum((A[:, 0] - T) ** 2, axis=0), 0, 1)
    np.testing.assert_allclose(fusion.weights_[0], expected, rtol=1e-6, atol=1e-9)
    # the forecasting model itself is the same one as without cv
    in_sample = make_fusion().fit(train.X, train.y)
    np.testing.assert_array_equal(
        fusion.audio_estimator_.predict(train.X.clips(0)),
        in_sample.audio_estimator_.predict(train.X.clips(0)))


def test_delta_audio_target_survives_per_trial_offsets():
    # each trial's channel 0 is shifted by a constant the sound cannot hear (a re-grasp)
    rng = np.random.RandomState(3)
    trials, audio = synthetic(6, 500, rng)
    trials[:, :, 0] += rng.uniform(-3, 3, size=6)[:, None]
    kw = dict(audio_rate=RATE, n_primer=100, horizon=40, stride=10)
    train = make_audio_tactile_windows(trials[:4], audio[:4], **kw)
    test = make_audio_tactile_windows(trials[4:], audio[4:], **kw)
    errors = {}
    for target in ("absolute", "delta"):
        fusion = make_fusion(audio_target=target).fit(train.X, train.y)
        A = fusion.audio_estimator_.predict(test.X.clips(0))[:, :, 0]
        if target == "delta":  # the audio model learnt the change from the last frame
            A = A + test.X.tactile[:, -1:, 0]
        errors[target] = np.abs(A - test.y[:, :10, 0]).mean()
        fused = fusion.predict(test.X)
        assert fused.shape == test.y.shape
    assert errors["delta"] < 0.5 * errors["absolute"]
    with pytest.raises(ValueError, match='audio_target="delta" .* needs audio_steps'):
        make_fusion(audio_target="delta", audio_steps=(0, 5), offline=True).fit(train.X, train.y)


def test_delta_stream_equals_predict(data):
    trials, audio, train, _ = data
    fusion = make_fusion(audio_target="delta").fit(train.X, train.y)
    spt = RATE // 100
    trial, track = trials[5], audio[5]
    stream = fusion.stream()
    for t in range(100):
        out = stream.update(trial[t], track[t * spt : (t + 1) * spt])
    X = AudioTactileWindows(trial[None, :100], track[None, : 100 * spt], audio_rate=RATE)
    np.testing.assert_allclose(out, fusion.predict(X)[0], rtol=1e-6, atol=1e-6)
    # the blended steps differ from the tactile forecast (the audio is used)
    tactile = fusion.tactile_estimator_.predict(X.tactile)[0]
    assert np.abs(out[:10, 0] - tactile[:10, 0]).max() > 1e-3
