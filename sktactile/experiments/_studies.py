"""The paper's studies on the simulated bottle data (Section IV, Table III, Figs. 7-10).

Each study is a function that returns plain data (dicts and lists of floats), so that the
reproduction can write it to JSON and the docs can tabulate it. Errors are those of the
palm section (the paper's figures are of the palm): the centre-of-pressure error in mm
(Euclidean) and the total-force error in N (absolute), averaged over the test windows
and the 300 forecast steps, with their standard deviation over windows and steps.
"""

import numbers
import time
import warnings

import numpy as np

from sktactile.datasets import MATERIALS
from sktactile.esn import ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.metrics import cop_error, force_error

# Settings of the three run sizes. ``smoke`` is for the test suite only.
CONFIGS = {
    "smoke": {
        "n_trials": 2, "n_rotations": 2, "stride": 30, "tune": None,
        "mlp_max_iter": 20, "lstm_epochs": 1, "lstm_units": (4,),
        "periods": (2.5, 3.0, 3.5), "freq_trials": 2, "freq_rotations": 2, "freq_train": (2.5, 3.5),
        "slip_extra_horizons_ms": (),
    },
    "quick": {
        "n_trials": 4, "n_rotations": 4, "stride": 10,
        "tune": {"n_particles": 12, "n_iter": 8},
        "mlp_max_iter": 150, "lstm_epochs": 8, "lstm_units": (30, 200),
        "periods": (2.0, 2.5, 3.0, 3.5, 4.0), "freq_trials": 2, "freq_rotations": 3,
        "freq_train": (2.0, 3.0, 4.0), "slip_extra_horizons_ms": (200, 500),
    },
    "full": {
        "n_trials": 4, "n_rotations": 10, "stride": 3,
        "tune": {"n_particles": 20, "n_iter": 15},
        "mlp_max_iter": 400, "lstm_epochs": 30, "lstm_units": (30, 200),
        "periods": (2.0, 2.5, 3.0, 3.5, 4.0), "freq_trials": 4, "freq_rotations": 6,
        "freq_train": (2.0, 3.0, 4.0), "slip_extra_horizons_ms": (100, 200, 300, 400, 500),
    },
}

N_PRIMER, HORIZON, RATE = 150, 300, 100
AUDIO_HORIZON = 10  # steps of the audio forecaster's one-shot forecast (the paper's 10)

# Used when a configuration does not tune (smoke tests): a plain, untuned setting.
DEFAULT_ESN_PARAMS = {
    "spectral_radius": 0.9, "leak_rate": 0.3, "input_scaling": 1.0, "noise": 0.01,
    "alpha": 100.0,
}


_START = time.perf_counter()


def start_clock():
    """Restart the clock that :func:`log` prints (each reproduction starts at 0 s)."""
    global _START
    _START = time.perf_counter()


def log(verbose, msg):
    """Print ``msg`` with the seconds since :func:`start_clock` when ``verbose``."""
    if verbose:
        print(f"[{time.perf_counter() - _START:7.1f} s] {msg}", flush=True)


def load_channels(material, cfg, *, period=3.0, n_trials=None, n_rotations=None,
                  random_state=0, data_home=None):
    """Simulated trials of one content as sectioned channels ``(n_trials, n_frames, 39)``."""
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner

    bunch = fetch_bottle_rotation(
        material, n_trials=n_trials or cfg["n_trials"],
        n_rotations=n_rotations or cfg["n_rotations"], period=period,
        random_state=random_state, data_home=data_home,
    )
    channels = TekscanSectioner().fit_transform(bunch.tactile)
    return channels, bunch


def n_train_trials(n_trials):
    """The paper's 50/50 split by trial: the first half trains, the rest tests."""
    return max(1, n_trials // 2)


def split_windows(channels, cfg):
    """The paper's 50/50 split by trial, then primer/future windows on each side."""
    from sktactile.preprocessing import make_windows

    n_train = n_train_trials(channels.shape[0])
    train = make_windows(channels[:n_train], n_primer=N_PRIMER, horizon=HORIZON,
                         stride=cfg["stride"])
    test = make_windows(channels[n_train:], n_primer=N_PRIMER, horizon=HORIZON,
                        stride=cfg["stride"])
    return train, test


def palm_errors(y_true, y_pred):
    """Mean and std of the palm's CoP (mm) and force (N) errors over windows and steps."""
    cop = cop_error(y_true, y_pred, sections="palm", reduce="none")
    force = force_error(y_true, y_pred, sections="palm", reduce="none")
    return {
        "cop_error_mm": float(cop.mean()), "cop_error_std": float(cop.std()),
        "force_error_n": float(force.mean()), "force_error_std": float(force.std()),
    }


def palm_errors_per_window(y_true, y_pred):
    """The palm's CoP (mm) and force (N) errors of each window, averaged over its steps."""
    return {key: fn(y_true, y_pred, sections="palm", reduce="none")[:, :, 0].mean(axis=1)
            for key, fn in (("cop", cop_error), ("force", force_error))}


def paired_difference(err_a, err_b, blocks, *, n_boot=2000, random_state=0):
    """Mean of ``err_a - err_b`` (per window) with a block-bootstrap 95 % interval.

    The windows of one block (a trial's rotation) overlap and are not independent, so the
    interval resamples whole blocks. Returns ``{"mean", "ci95", "blocks_lower",
    "n_blocks"}``: ``blocks_lower`` counts the blocks where ``a`` is lower on average.
    """
    d = np.asarray(err_a, dtype=float) - np.asarray(err_b, dtype=float)
    if d.ndim != 1 or np.shape(blocks) != d.shape:
        raise ValueError(f"paired errors and blocks must be 1-D of one length; got "
                         f"{d.shape} and {np.shape(blocks)}.")
    ids, inv = np.unique(blocks, return_inverse=True)
    means = np.bincount(inv, weights=d) / np.bincount(inv)
    rng = np.random.default_rng(random_state)
    boots = means[rng.integers(0, ids.size, (n_boot, ids.size))].mean(axis=1)
    return {"mean": float(d.mean()), "ci95": [float(v) for v in np.percentile(boots, [2.5, 97.5])],
            "blocks_lower": int((means < 0).sum()), "n_blocks": int(ids.size)}


def make_esn(params, random_state=0, *, strategy="recursive", **extra):
    """The tactile ESN: 30 units, connectivity 0.1, 300-step open-loop forecast.

    ``strategy="recursive"`` (default) is the paper's model (recursive one-step rollout
    of the values, ``target="absolute"``); ``strategy="direct"`` the library's default
    forecaster (direct readout of the change from the last frame, ``alpha="auto"``).
    """
    if strategy == "recursive":
        kw = {"n_warmup": 50, "strategy": "recursive", "target": "absolute"}
    else:
        kw = {"strategy": "direct"}
    kw = {"n_reservoir": 30, "connectivity": 0.1, "horizon": HORIZON,
          "random_state": random_state, **kw, **extra, **params}
    return ESNRegressor(**kw)


def plan_windows(channels, wrist_angle, cfg):
    """Train/test windows whose primers carry the planned wrist angle (channel 39).

    ``X`` holds the 150-step primer of the 39 sectioner channels and the angle, then the
    300 steps of the plan (the angle; NaN for the touch channels, which are not known);
    ``y`` the 39 channels' futures. For ``ESNRegressor(known_future=[39])``.
    """
    full = np.concatenate([channels, wrist_angle[..., None]], axis=-1)
    out = []
    for w in split_windows(full, cfg):
        future = np.full(w.y.shape, np.nan)
        future[..., 39] = w.y[..., 39]
        w.X = np.concatenate([w.X, future], axis=1)
        w.y = w.y[..., :39]
        out.append(w)
    return tuple(out)


def trial_cv(train):
    """The tuning searches' folds and the fit keywords that go with them.

    Two folds by trial (``GroupKFold``, fitted with ``groups``) when the training windows
    ``train`` come from two trials or more. Over the windows of a single trial, which
    overlap their neighbours, two purged folds in time order
    (``TimeSeriesSplit(n_splits=2, gap=...)``, the gap the windows that share samples
    with a held-out one), fitted without ``groups``; ``KFold(2)`` where the windows are
    too few for that gap and two in each fit (the search then warns that its folds
    overlap). Returns
    ``(cv, fit_kw)``.
    """
    from sklearn.model_selection import GroupKFold, KFold, TimeSeriesSplit

    from sktactile.utils._ridge import window_overlap

    groups = train.groups
    if np.unique(groups).size >= 2:
        return GroupKFold(n_splits=2), {"groups": groups}
    width = window_overlap(np.asarray(getattr(train.X, "tactile", train.X)),
                           np.asarray(train.y))
    cv = TimeSeriesSplit(n_splits=2, gap=width)
    try:  # every fold's fit needs 2 windows (the direct readout holds out blocks)
        if min(len(tr) for tr, _ in cv.split(np.zeros(len(groups)))) >= 2:
            return cv, {}
    except ValueError:
        pass
    return KFold(2), {}


def tune_esn(train, cfg, *, strategy="recursive", sections="palm", random_state=0,
             verbose=False, **extra):
    """Hyperparameters by PSOSearchCV on the training windows (GroupKFold by trial).

    The space is :func:`~sktactile.model_selection.tactile_esn_space` of the strategy
    tuned, without the connectivity (fixed at 0.1 for the paper's 30-unit ESN). For the
    paper's ``strategy="recursive"``: the paper's Table I (spectral radius, input
    scaling, noise, leakage) and the ridge ``alpha``, which open-loop stability depends
    on. For ``strategy="direct"``: Table I and the direct readout's settings
    (``n_readout_frames``, the number of ``state_delays``, ``input_alpha_ratio``); no
    ``alpha``, which the readout chooses itself (``"auto"``). ``n_readout_frames`` is
    searched up to the training primers' length. The score is the CoP error of
    ``sections`` (None: every section). ``extra`` goes to :func:`make_esn`
    (``known_future``, ``horizon``). Without a tuning budget in ``cfg`` the untuned
    :data:`DEFAULT_ESN_PARAMS` are used (without ``alpha`` for the direct strategy).
    """
    if cfg["tune"] is None:
        params = dict(DEFAULT_ESN_PARAMS)
        if strategy == "direct":
            params.pop("alpha")
        return params, None
    from sktactile.metrics import get_scorer
    from sktactile.model_selection import PSOSearchCV, tactile_esn_space

    space = tactile_esn_space(strategy=strategy)
    space.pop("connectivity")  # fixed at 0.1 for the paper's 30-unit ESN
    esn = make_esn({}, random_state, strategy=strategy, **extra)
    if "n_readout_frames" in space:
        # the frames a readout reads come from the primer (X holds the plan after it)
        n_primer = train.X.shape[1] - (esn.horizon if esn.known_future is not None else 0)
        low, high = space["n_readout_frames"]
        space["n_readout_frames"] = (low, max(low, min(high, n_primer)))
    cv, fit_kw = trial_cv(train)
    search = PSOSearchCV(
        esn, space,
        n_particles=cfg["tune"]["n_particles"],
        n_iter=cfg["tune"]["n_iter"], scoring=get_scorer("neg_cop_error", sections=sections),
        cv=cv, refit=False, random_state=random_state, error_score=np.nan,
        verbose=int(bool(verbose)),  # its progress: candidates, best, time left
    )
    with warnings.catch_warnings():
        # candidates whose closed loop diverges are scored as they are (and lose)
        warnings.simplefilter("ignore", ForecastDivergenceWarning)
        search.fit(train.X, train.y, **fit_kw)
    # plain numbers for results.json: the integer settings stay integers
    best = {k: int(v) if isinstance(v, numbers.Integral) else float(v)
            for k, v in search.best_params_.items()}
    log(verbose, f"  PSO best {sections or 'mean'} CoP error {-search.best_score_:.2f} mm "
        f"({strategy}) with {best}")
    history = [float(v) for v in np.maximum.accumulate(
        np.nan_to_num(search.cv_results_["mean_test_score"], nan=-np.inf))]
    return best, history


def tune_audio(train, mel, cfg, *, audio_target="delta", random_state=0, verbose=False):
    """Audio ESN hyperparameters by PSOSearchCV on the training windows (GroupKFold by trial).

    The space is the ESN part of the paper's Table II (spectral radius, leakage, the input
    scalings of the 4 Mel band groups) plus the readout's ridge ``alpha``; the Mel
    transform is fixed (``mel``: computed once, not per particle). The score is the audio
    forecaster's R² of its 10-step forecast of the palm channels; ``audio_target="delta"``
    scores the change from the last primer frame (what :class:`WeightedFusion` fits it on
    then). Without a tuning budget in ``cfg`` the estimator defaults are kept.
    """
    from sktactile.esn import AudioESNForecaster
    from sktactile.model_selection import PSOSearchCV, audio_esn_space

    base = AudioESNForecaster(n_reservoir=100, horizon=AUDIO_HORIZON, channels=(0, 1, 2),
                              random_state=random_state)
    if cfg["tune"] is None:
        return base
    space = {k: v for k, v in audio_esn_space(n_fusion_weights=0, esn_prefix="").items()
             if not k.startswith("mel__")}
    space["alpha"] = (1e-6, 1e4, "log")
    frames = mel.fit_transform(train.X.clips(0))
    y = train.y - train.X.tactile[:, -1:, :] if audio_target == "delta" else train.y
    cv, fit_kw = trial_cv(train)
    search = PSOSearchCV(base, space, n_particles=cfg["tune"]["n_particles"],
                         n_iter=cfg["tune"]["n_iter"], cv=cv, refit=False,
                         random_state=random_state, error_score=np.nan,
                         verbose=int(bool(verbose)))
    search.fit(frames, y[:, : base.horizon], **fit_kw)
    best = search.best_params_
    log(verbose, f"  audio PSO best R2 {search.best_score_:.3f} with "
        + ", ".join(f"{k}={np.round(v, 4).tolist()}" for k, v in best.items()))
    return base.set_params(**best)


def table3_study(cfg, esn_params, *, direct_params=None, plan_params=None, random_state=0,
                 verbose=False, data_home=None):
    """Table III: baselines and the 30-unit ESN on the water data.

    Besides the paper's rows (linear predictors, the recursive ESN, MLPs, LSTMs): the
    strongest simple baselines (repeat-last, the lagged ridge), the library's default
    direct ESN (``direct_params``), and, as "touch + planned motion", the direct ESN and
    the lagged ridge that also read the planned wrist angle over the forecast
    (``known_future``; ``plan_params``).
    """
    from sktactile.baselines import (
        LaggedRidgeForecaster,
        LinearExtrapolationForecaster,
        LSTMForecaster,
        MLPForecaster,
        RepeatLastForecaster,
    )
    from sktactile.preprocessing import make_windows

    channels, bunch = load_channels("water", cfg, random_state=random_state,
                                    data_home=data_home)
    train, test = split_windows(channels, cfg)
    rows = []

    def run(name, model, tr=train, te=test):
        t0 = time.perf_counter()
        model.fit(tr.X, tr.y)
        pred = model.predict(te.X)
        n_weights = model.readout_.size if hasattr(model, "readout_") else model.n_weights_
        row = {"model": name, **palm_errors(te.y, pred), "n_weights": int(n_weights),
               "fit_predict_s": round(time.perf_counter() - t0, 2)}
        rows.append(row)
        log(verbose, f"  {name:<14} CoP {row['cop_error_mm']:6.2f} +- {row['cop_error_std']:5.2f}"
            f" mm, force {row['force_error_n']:5.2f} +- {row['force_error_std']:5.2f} N, "
            f"{row['n_weights']} weights")

    run("linear_10ms", LinearExtrapolationForecaster(1, horizon=HORIZON))
    # the 3000 ms line needs 301 past samples: same trials, primers of 301 steps
    n_train = n_train_trials(channels.shape[0])
    if channels.shape[1] >= 301 + HORIZON:
        long_te = make_windows(channels[n_train:], n_primer=301, horizon=HORIZON,
                               stride=cfg["stride"])
        run("linear_3000ms", LinearExtrapolationForecaster(300, horizon=HORIZON), te=long_te)
    else:
        log(verbose, "  linear_3000ms skipped: trials shorter than 301 + 300 steps")
    run("repeat_last", RepeatLastForecaster(horizon=HORIZON))
    run("lagged_ridge", LaggedRidgeForecaster(horizon=HORIZON))
    run("esn_30", make_esn(esn_params, random_state))
    run("esn_30_direct", make_esn(direct_params or {}, random_state, strategy="direct"))
    plan_train, plan_test = plan_windows(channels, np.asarray(bunch.wrist_angle), cfg)
    run("lagged_ridge_plan", LaggedRidgeForecaster(horizon=HORIZON, known_future=[39]),
        tr=plan_train, te=plan_test)
    run("esn_30_direct_plan", make_esn(plan_params or {}, random_state, strategy="direct",
                                       known_future=[39]),
        tr=plan_train, te=plan_test)
    for h in (1, 30):
        run(f"mlp_{h}", MLPForecaster((h,), horizon=HORIZON, max_iter=cfg["mlp_max_iter"],
                                      random_state=random_state))
    try:
        import torch  # noqa: F401
    except ImportError:
        log(True, "  torch is not installed: the LSTM rows are skipped "
                  "(pip install 'sktactile[torch]')")
    else:
        for units in cfg["lstm_units"]:
            run(f"lstm_{units}", LSTMForecaster(units, horizon=HORIZON,
                                                n_epochs=cfg["lstm_epochs"],
                                                random_state=random_state))
    return rows


def _curves(y_true, y_pred):
    cop = cop_error(y_true, y_pred, sections="palm", reduce="none")[..., 0]
    force = force_error(y_true, y_pred, sections="palm", reduce="none")[..., 0]
    return {"cop_mean": cop.mean(0).tolist(), "cop_std": cop.std(0).tolist(),
            "force_mean": force.mean(0).tolist(), "force_std": force.std(0).tolist()}


def materials_study(cfg, esn_params, *, random_state=0, verbose=False, data_home=None):
    """Figs. 7-9: material-specific, generalized and subset-trained ESNs.

    Returns ``(results, curves)``: ``results[material]`` holds the test errors of the
    ``specific`` (trained on that content), ``generalized`` (all four contents) and
    ``subset`` (water and gummies) models; ``curves[material]`` the train and test error
    by horizon step of the specific model (Figs. 7-8).
    """
    data = {}
    for m in MATERIALS:
        channels, _ = load_channels(m, cfg, random_state=random_state, data_home=data_home)
        data[m] = split_windows(channels, cfg)

    def stack(materials):
        return (np.concatenate([data[m][0].X for m in materials]),
                np.concatenate([data[m][0].y for m in materials]))

    results, curves = {}, {}
    general = make_esn(esn_params, random_state).fit(*stack(MATERIALS))
    subset = make_esn(esn_params, random_state).fit(*stack(("water", "gummies")))
    for m in MATERIALS:
        train, test = data[m]
        specific = make_esn(esn_params, random_state).fit(train.X, train.y)
        pred = specific.predict(test.X)
        results[m] = {
            "specific": palm_errors(test.y, pred),
            "generalized": palm_errors(test.y, general.predict(test.X)),
            "subset": palm_errors(test.y, subset.predict(test.X)),
        }
        curves[m] = {"train": _curves(train.y, specific.predict(train.X)),
                     "test": _curves(test.y, pred)}
        r = results[m]
        log(verbose, f"  {m:<8} CoP mm: specific {r['specific']['cop_error_mm']:6.2f}, "
            f"generalized {r['generalized']['cop_error_mm']:6.2f}, "
            f"subset {r['subset']['cop_error_mm']:6.2f}")
    return results, curves


def frequency_study(cfg, esn_params, *, random_state=0, verbose=False, data_home=None):
    """Fig. 10: rotation-period-specific vs period-agnostic ESNs (water).

    ``specific``: one model per period; ``agnostic``: one model on all periods;
    ``subset``: trained on ``cfg["freq_train"]`` periods only, reported on every period
    with ``seen`` saying whether the period was in its training set.
    """
    data = {}
    for p in cfg["periods"]:
        channels, _ = load_channels("water", cfg, period=p, n_trials=cfg["freq_trials"],
                                    n_rotations=cfg["freq_rotations"],
                                    random_state=random_state, data_home=data_home)
        data[p] = split_windows(channels, cfg)
    agnostic = make_esn(esn_params, random_state).fit(
        np.concatenate([d[0].X for d in data.values()]),
        np.concatenate([d[0].y for d in data.values()]))
    train_periods = tuple(cfg["freq_train"])
    subset = make_esn(esn_params, random_state).fit(
        np.concatenate([data[p][0].X for p in train_periods]),
        np.concatenate([data[p][0].y for p in train_periods]))
    out = {"periods_s": list(cfg["periods"]), "subset_train_periods_s": list(train_periods),
           "per_period": {}}
    for p, (train, test) in data.items():
        specific = make_esn(esn_params, random_state).fit(train.X, train.y)
        out["per_period"][f"{p:g}"] = {
            "specific": palm_errors(test.y, specific.predict(test.X)),
            "agnostic": palm_errors(test.y, agnostic.predict(test.X)),
            "subset": {**palm_errors(test.y, subset.predict(test.X)),
                       "seen": p in train_periods},
        }
        r = out["per_period"][f"{p:g}"]
        log(verbose, f"  period {p:g} s: specific {r['specific']['cop_error_mm']:6.2f}, "
            f"agnostic {r['agnostic']['cop_error_mm']:6.2f}, subset "
            f"{r['subset']['cop_error_mm']:6.2f} mm ({'seen' if p in train_periods else 'unseen'})")
    for kind in ("specific", "agnostic", "subset"):
        vals = [r[kind]["cop_error_mm"] for r in out["per_period"].values()]
        out[f"{kind}_cop_error_mm"] = float(np.mean(vals))
        out[f"{kind}_force_error_n"] = float(np.mean(
            [r[kind]["force_error_n"] for r in out["per_period"].values()]))
    return out


def audio_study(cfg, esn_params, *, random_state=0, verbose=False, data_home=None):
    """Figs. 11-12: audio-tactile fusion vs the tactile-only ESN, per content.

    Three fused models are reported. ``audio_tactile`` is causal (the default of
    :class:`~sktactile.fusion.WeightedFusion`): one audio forecast at the prediction
    origin, from the 1.5 s of audio recorded with the primer, blended into the first 10
    steps. ``audio_tactile_offline`` takes an audio forecast every 50 steps of the
    rollout, from the recorded audio of the trial, as the paper's Fig. 11 marks; it is an
    offline evaluation (it reads audio from after the prediction origin).
    ``audio_tactile_delta`` is causal with the audio forecaster predicting the change from
    the last primer frame (``audio_target="delta"``). The audio ESN is tuned by
    :func:`tune_audio` on the training trials for each target; the blend weights are fitted
    on out-of-fold audio forecasts of the training trials. Each fused model's row also
    holds ``cop_vs_tactile`` and ``force_vs_tactile``: its error minus the tactile
    forecast's, paired per test window, with a 95 % interval from a bootstrap over the
    test trials' rotations (:func:`paired_difference`). ``delta_noise_control`` is the
    delta model fitted and evaluated with white noise of the recording's level in place of
    the sound (its audio ESN tuned on that noise): what the delta target and the blend give
    without anything to hear, so that the sound's own share of a gain shows.
    ``first_audio_steps`` compares, over the steps one audio forecast covers, repeating the
    last primer frame, the tactile rollout and the delta model's audio forecast.
    """
    from sklearn.model_selection import KFold
    from sklearn.pipeline import make_pipeline

    from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
    from sktactile.preprocessing import MelSpectrogram

    offline_steps = tuple(range(0, HORIZON - 10 + 1, 50))
    per_material = {}
    sums = {k: [] for k in ("tactile_only", "audio_tactile", "audio_tactile_delta",
                            "audio_tactile_offline", "delta_noise_control")}
    for m in MATERIALS:
        channels, bunch = load_channels(m, cfg, random_state=random_state, data_home=data_home)
        n_train = n_train_trials(channels.shape[0])
        n_folds = max(2, n_train)
        n_after = offline_steps[-1]
        # the control hears white noise at the recording's level instead of the sound
        noise = np.random.default_rng(random_state).normal(
            scale=float(bunch.audio.std()), size=bunch.audio.shape).astype(bunch.audio.dtype)
        data = {src: tuple(
            make_audio_tactile_windows(
                channels[sl], audio[sl], audio_rate=bunch.audio_rate,
                tactile_rate=bunch.tactile_rate, n_primer=N_PRIMER, horizon=HORIZON,
                stride=cfg["stride"], audio_after=n_after)
            for sl in (slice(0, n_train), slice(n_train, None))
        ) for src, audio in (("sound", bunch.audio), ("noise", noise))}
        train, test = data["sound"]
        mel = MelSpectrogram(sample_rate=bunch.audio_rate, window_length=0.1, overlap=0.5,
                             n_mels=32)
        # the audio ESN tuned by PSO on the training trials (the paper's Table II), once
        # for each target it learns and audio it hears
        audio_models = {
            (src, target): make_pipeline(mel, tune_audio(
                data[src][0], mel, cfg, audio_target=target, random_state=random_state,
                verbose=verbose))
            for src, target in (("sound", "absolute"), ("sound", "delta"), ("noise", "delta"))
        }
        tactile = make_esn(esn_params, random_state).fit(train.X.tactile, train.y)
        t0 = time.perf_counter()
        p_tactile = tactile.predict(test.X.tactile)
        t_tactile = (time.perf_counter() - t0) / len(test.y)
        row = {"tactile_only": palm_errors(test.y, p_tactile)}
        # paired per window against the tactile forecast, in blocks of one trial's rotation
        rotation = int(round(bunch.params["period"] * bunch.tactile_rate))
        blocks = test.trial * (channels.shape[1] // rotation + 1) + test.start // rotation
        tactile_err = palm_errors_per_window(test.y, p_tactile)
        for name, src, kw in (
            ("audio_tactile", "sound", {"audio_target": "absolute"}),
            ("audio_tactile_delta", "sound", {"audio_target": "delta"}),
            ("audio_tactile_offline", "sound", {"audio_steps": offline_steps, "offline": True,
                                                "audio_target": "absolute"}),
            ("delta_noise_control", "noise", {"audio_target": "delta"}),
        ):
            # weights fitted on out-of-fold audio forecasts: KFold without shuffling on
            # windows ordered by trial keeps each trial's windows together
            fit_on, predict_on = data[src]
            fusion = WeightedFusion(make_esn(esn_params, random_state),
                                    audio_models[src, kw["audio_target"]],
                                    cv=KFold(n_folds), random_state=random_state,
                                    **kw).fit(fit_on.X, fit_on.y)
            t0 = time.perf_counter()
            pred = fusion.predict(predict_on.X)
            elapsed = time.perf_counter() - t0
            row[name] = {**palm_errors(test.y, pred),
                         "ms_per_window": 1e3 * elapsed / len(test.y),
                         "weights_mean": float(fusion.weights_.mean()),
                         **{f"{key}_vs_tactile": paired_difference(
                             err, tactile_err[key], blocks, random_state=random_state)
                            for key, err in palm_errors_per_window(test.y, pred).items()}}
            if name == "audio_tactile_delta":
                # the first steps alone: repeating the last frame, the tactile rollout, and
                # the audio forecast (on the blended channels, the rest repeated)
                n_a = fusion.n_audio_steps_
                last = np.repeat(test.X.tactile[:, -1:], n_a, axis=1)
                heard = last.copy()
                heard[:, :, fusion.dims_] += fusion.audio_estimator_.predict(
                    test.X.clips(0))[:, :, fusion.audio_columns_]
                row["first_audio_steps"] = {
                    k: palm_errors(test.y[:, :n_a], p)
                    for k, p in (("repeat_last", last), ("tactile_only", p_tactile[:, :n_a]),
                                 ("audio", heard))}
        row["tactile_only"]["ms_per_window"] = 1e3 * t_tactile
        per_material[m] = row
        for k in sums:
            sums[k].append(row[k])
        log(verbose, f"  {m:<8} palm CoP mm: tactile {row['tactile_only']['cop_error_mm']:6.2f},"
            f" fused {row['audio_tactile']['cop_error_mm']:6.2f}, fused delta "
            f"{row['audio_tactile_delta']['cop_error_mm']:6.2f}, fused offline "
            f"{row['audio_tactile_offline']['cop_error_mm']:6.2f}, noise control "
            f"{row['delta_noise_control']['cop_error_mm']:6.2f}")
    out = {k: {key: float(np.mean([r[key] for r in v])) for key in ("cop_error_mm",
                                                                     "force_error_n")}
           for k, v in sums.items()}
    out["per_material"] = per_material
    return out


def slip_study(cfg, *, random_state=0, verbose=False, data_home=None):
    """Table IV: slip anticipation in closed loop (see :func:`slip_anticipation_study`).

    Besides the paper's 10, 30 and 50 ms horizons, ``cfg["slip_extra_horizons_ms"]`` are
    run on the same trials, to show at which horizon anticipation starts to catch the
    bottle in this simulation. Returns the study's dict; its ``"slip"`` rows are the
    table.
    """
    from sktactile.experiments._slip import slip_anticipation_study

    horizons = (10, 30, 50) + tuple(cfg["slip_extra_horizons_ms"])
    return slip_anticipation_study(horizons_ms=horizons, quick=cfg["tune"] is None,
                                   random_state=random_state, verbose=int(verbose))
