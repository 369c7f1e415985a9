"""The studies on the user's own recordings (``python -m sktactile reproduce --data DIR``).

The forecasting comparison (the tactile ESN, tuned by PSO when the run size tunes, against
the baselines) and, where the recordings have audio, the audio-tactile fusion study run on
a folder of trials loaded by :func:`sktactile.io.load_recordings`. Errors are reported per
section of the recordings' layout (not only the palm, which a custom layout may not have),
overall and by forecast step. The building blocks are those of the simulated studies
(``sktactile.experiments._studies``); only the data loading and the per-section reporting
are new here. One recording (not cut into trials) is evaluated by a backtest
(:func:`sktactile.model_selection.backtest`): the models are fitted on its first half and
forecast from origins over its second half.
"""

import math
import numbers
import os
import time

import numpy as np

from sktactile.experiments import _studies
from sktactile.experiments._reproduce import _versions, pyplot, write_results
from sktactile.metrics import cop_error, force_error
from sktactile.utils._options import spell

# the audio study's Mel spectrogram of each primer's audio
_MEL = {"window_length": 0.1, "overlap": 0.5, "n_mels": 32}


def _section_errors(y_true, y_pred, layout):
    """Per-section mean/std CoP (mm) and force (N) errors and their curves by step."""
    cop = cop_error(y_true, y_pred, layout=layout, reduce="none")  # (n, H, n_sections)
    force = force_error(y_true, y_pred, layout=layout, reduce="none")
    out = {}
    for k, name in enumerate(layout.section_names):
        out[name] = {
            "cop_error_mm": float(cop[..., k].mean()), "cop_error_std": float(cop[..., k].std()),
            "force_error_n": float(force[..., k].mean()),
            "force_error_std": float(force[..., k].std()),
            "cop_by_step_mm": cop[..., k].mean(axis=0).tolist(),
            "force_by_step_n": force[..., k].mean(axis=0).tolist(),
        }
    return out


def _summary(per_section):
    return {key: float(np.mean([v[key] for v in per_section.values()]))
            for key in ("cop_error_mm", "force_error_n")}


def _baselines(cfg, horizon, random_state, verbose=True):
    from sktactile.baselines import (
        LaggedRidgeForecaster,
        LinearExtrapolationForecaster,
        MLPForecaster,
    )

    models = {"lagged_ridge": LaggedRidgeForecaster(horizon=horizon),
              "linear_10ms": LinearExtrapolationForecaster(1, horizon=horizon),
              "mlp_30": MLPForecaster((30,), horizon=horizon, max_iter=cfg["mlp_max_iter"],
                                      random_state=random_state)}
    try:
        import torch  # noqa: F401
    except ImportError:
        _studies.log(verbose, "  torch is not installed: the LSTM row is skipped "
                              "(pip install 'sktactile[torch]')")
    else:
        from sktactile.baselines import LSTMForecaster

        models["lstm_30"] = LSTMForecaster(30, horizon=horizon, n_epochs=cfg["lstm_epochs"],
                                           random_state=random_state)
    return models


def _window_length(value, default, keyword):
    """``n_primer`` / ``horizon``: a positive whole number of frames (None: the paper's)."""
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{spell(keyword)} must be a whole number of frames >= 1, got "
                         f"{value!r}.")
    return int(value)


def _shortest(horizon, random_state):
    """Shortest primer and window (frames) that the study's ESNs can learn from.

    Read from their parameters: the direct ESN reads the last ``n_readout_frames`` frames
    of each primer (and the states ``state_delays`` steps before its end: an int spreads
    them over the primer); the recursive ESN learns one step ahead on primer and future
    after ``n_warmup`` steps.
    """
    recursive = _studies.make_esn({"horizon": horizon}, random_state)
    direct = _studies.make_esn({"horizon": horizon}, random_state, strategy="direct")
    delays = direct.state_delays
    reach = 0 if isinstance(delays, numbers.Integral) else int(np.max(delays)) + 1
    return max(direct.n_readout_frames, reach, 2), recursive.n_warmup + 2


def _trial_labels(data):
    """Each trial's file, with its part when a recording was split."""
    labels = []
    for files, meta in zip(data.filenames, data.metadata, strict=True):
        split = meta.get("split")
        labels.append(files["tactile"] if split is None else
                      f"{files['tactile']} (part {split['part']} of {split['n_parts']})")
    return labels


def _one_trial_message(data, label, n_primer, horizon):
    """Why one trial cannot be studied: cut into a single trial, or shorter than 2 windows.

    One recording that was not cut into trials is backtested (fitted on its first half,
    forecast over its second half), which needs two windows of frames.
    """
    n = int(data.lengths[0])
    window = n_primer + horizon
    split = data.metadata[0].get("split")
    if split is not None:
        return (f"{label}: one trial only; the studies train on the first half of the "
                "trials and test on the others, so they need at least 2: "
                f"{spell('split_seconds')} cut the recording into one trial of "
                f"{split['n_frames']} frames: give a shorter length.")
    return (f"{label}: one trial only, of {n} frames; one recording is backtested (fitted on "
            "its first half, forecast over its second half), which needs at least two "
            f"windows of {spell('n_primer')} + {spell('horizon')} = {n_primer} + {horizon} = "
            f"{window} frames: record longer, add recordings to the folder, or lower "
            f"{spell('n_primer')} / {spell('horizon')} (cutting it into trials with "
            f"{spell('split_seconds')} also needs shorter windows).")


def _fusion_cv(n_train):
    """The folds in which the fusion fits the audio forecaster out of sample."""
    from sklearn.model_selection import KFold

    return KFold(max(2, n_train))


def _check_windows(train, n_train, cfg, has_audio, n_primer, horizon, source=None):
    """Every fit of the study gets at least 2 training windows (checked before any fit).

    The direct ESN (and the untuned audio ESN) choose their ridge ``alpha`` by held-out
    error over blocks of training windows, so every fit needs 2 windows or more: on all
    the training windows, in each fold of the tuning searches, and in each fold in which
    the fusion fits its audio forecaster. ``source`` names where the training windows come
    from (default: the ``n_train`` training trials).
    """
    folds = []
    n = len(train.X)
    if cfg["tune"] is not None:
        cv, fit_kw = _studies.trial_cv(train)
        folds.append(("each fold of the tuning", cv, fit_kw))
    if has_audio:
        folds.append(("each fold of the audio-tactile fusion", _fusion_cv(n_train), {}))
    shortfalls = [] if n >= 2 else ["the models need at least 2 to learn from"]
    for what, cv, fit_kw in folds:
        if n < cv.get_n_splits():
            shortfalls.append(f"{what} needs at least {cv.get_n_splits()} in all")
            continue
        fewest = min(len(tr) for tr, _ in cv.split(np.zeros(n), **fit_kw))
        if fewest < 2:
            shortfalls.append(f"{what} leaves {fewest} to learn from (2 needed)")
    if shortfalls:
        source = f"the {n_train} training trial(s)" if source is None else source
        raise ValueError(
            f"{source} give {n} window(s) of {spell('n_primer')} + "
            f"{spell('horizon')} = {n_primer} + {horizon} frames (one every {cfg['stride']} "
            f"frames): {'; '.join(shortfalls)}. Lower {spell('n_primer')} or "
            f"{spell('horizon')}, or record longer or more trials."
        )


def recordings_study(data, *, mode="quick", n_primer=None, horizon=None, random_state=0,
                     verbose=False):
    """Forecasting comparison and, with audio, the fusion study on loaded recordings.

    Parameters
    ----------
    data : Bunch
        From :func:`sktactile.io.load_recordings` (newtons per sensel). With 2 trials or
        more, the first half of the trials trains, the rest tests (the paper's split by
        trial). One recording (not cut by ``split_seconds``), at least two windows long, is
        backtested by :func:`~sktactile.model_selection.backtest`: each model is fitted on
        the windows of its first half, then forecasts from origins every ``stride`` frames
        over its second half (``update="none"``); the audio study, which compares models
        on test trials, is then skipped (``audio`` says why).
    mode : {"quick", "full", "smoke"}, default="quick"
        Run size (window stride, tuning budget, baseline iterations).
    n_primer, horizon : int, default=None
        Primer and forecast lengths in frames (``None``: the paper's 150 and 300).
    random_state : int, default=0
    verbose : bool, default=False

    Returns
    -------
    results : dict
        ``forecasting``: per model, the test errors of every section (mean, std, by
        step) and their mean over sections; ``audio`` (with audio): the tactile ESN and the
        fused model (``audio_target="delta"``), per section, with the fused model's CoP
        error on the first section paired against the tactile forecast (95 % interval from
        a bootstrap over test trials); ``evaluation``: the split by trial or the backtest
        (its first origin, stride and number of origins).

    Raises
    ------
    ValueError
        Before any model is fitted: a single trial cut by ``split_seconds`` or shorter
        than two windows, trials shorter than one window,
        windows too short for the ESNs, or too few training windows for a fit (each
        message names the setting to change).
    """
    from sktactile.baselines import RepeatLastForecaster
    from sktactile.model_selection import backtest
    from sktactile.preprocessing import TekscanSectioner, make_windows

    cfg = _studies.CONFIGS[mode]
    n_primer = _window_length(n_primer, _studies.N_PRIMER, "n_primer")
    horizon = _window_length(horizon, _studies.HORIZON, "horizon")
    layout = data.layout
    names = _trial_labels(data)
    window = n_primer + horizon
    single = len(names) == 1
    if single and ("split" in data.metadata[0] or int(data.lengths[0]) < 2 * window):
        raise ValueError(_one_trial_message(data, names[0], n_primer, horizon))
    min_primer, min_window = _shortest(horizon, random_state)
    if n_primer < min_primer or window < min_window:
        raise ValueError(
            f"windows of {spell('n_primer')} + {spell('horizon')} = {n_primer} + {horizon} "
            f"frames are too short for the ESNs: the direct ESN reads the last "
            f"{min_primer} frames of each primer ({spell('n_primer')} >= {min_primer}), the "
            f"recursive one learns after a warm-up of {min_window - 2} frames "
            f"({spell('n_primer')} + {spell('horizon')} >= {min_window})."
        )
    if data.audio is not None and not single:
        shortest_audio = math.ceil(_MEL["window_length"] * data.tactile_rate - 1e-9)
        if n_primer < shortest_audio or horizon < _studies.AUDIO_HORIZON:
            raise ValueError(
                f"windows of {spell('n_primer')} + {spell('horizon')} = {n_primer} + "
                f"{horizon} frames are too short for the audio study: its Mel frames are "
                f"{_MEL['window_length']} s of the primer's audio ({spell('n_primer')} >= "
                f"{shortest_audio}) and it forecasts {_studies.AUDIO_HORIZON} steps "
                f"({spell('horizon')} >= {_studies.AUDIO_HORIZON}); or leave the audio out "
                f"({spell('audio', False)})."
            )
    sectioner = TekscanSectioner(layout, newtons_per_count=data.newtons_per_count)
    channels = [sectioner.fit_transform(t) for t in data.tactile]
    for name, ch, meta in zip(names, channels, data.metadata, strict=True):
        if ch.shape[0] < window:
            longer = (f", a longer {spell('split_seconds')}" if "split" in meta else "")
            raise ValueError(
                f"{name}: {ch.shape[0]} frames, shorter than one window of "
                f"{spell('n_primer')} + {spell('horizon')} = {n_primer} + {horizon} frames; "
                f"record longer trials{longer} or lower {spell('n_primer')} / "
                f"{spell('horizon')}."
            )
    rate = data.tactile_rate
    kw = {"n_primer": n_primer, "horizon": horizon, "stride": cfg["stride"],
          "tactile_rate": rate}
    if single:
        # the backtest's training windows: those of the first half (the same stride)
        half = channels[0].shape[0] // 2
        train = make_windows([channels[0][:half]], **kw)
        _check_windows(train, 1, cfg, False, n_primer, horizon,
                       source=f"the first half of {names[0]} ({half} frames)")
        test = None
        n_origins = len(range(half, channels[0].shape[0] - horizon + 1, cfg["stride"]))
        evaluation = {"kind": "backtest", "recording": data.trial_names[0],
                      "first_origin": half, "stride": cfg["stride"], "n_origins": n_origins,
                      "update": "none"}
        _studies.log(verbose, f"recordings: one recording of {channels[0].shape[0]} frames, "
              f"backtested: fitted on its first {half} ({len(train.X)} windows), "
              f"{n_origins} origins over the rest, {layout.n_sections} section(s)")
    else:
        n_train = _studies.n_train_trials(len(channels))
        train = make_windows(channels[:n_train], **kw)
        test = make_windows(channels[n_train:], **kw)
        _check_windows(train, n_train, cfg, data.audio is not None, n_primer, horizon)
        evaluation = {"kind": "split by trial", "n_train_trials": n_train,
                      "n_test_trials": len(channels) - n_train}
        _studies.log(verbose, f"recordings: {len(channels)} trials ({n_train} train), "
              f"{len(train.X)} / {len(test.X)} windows, {layout.n_sections} section(s)")
        if n_train == 1:
            import warnings

            warnings.warn(
                f"One trial trains, {len(channels) - 1} test: the models learn one trial's "
                "conditions, and the tuning can hold out only purged blocks of that trial's "
                "windows (in time order), which tell less about another trial than a "
                "trial held out does. Add recordings to the folder, or cut longer ones "
                f"with {spell('split_seconds')}, for two training trials or more.",
                UserWarning, stacklevel=2)

    def forecasts(model):
        """(truth, forecasts) of ``model`` on the test trials, or backtested on the one."""
        if test is not None:
            return test.y, model.fit(train.X, train.y).predict(test.X)
        result = backtest(model, channels[0], n_primer=n_primer, start=half,
                          stride=cfg["stride"], train_windows_stride=cfg["stride"],
                          return_forecasts=True)
        return result.truth, result.forecasts
    # scored on every section: a custom layout names its own sections
    esn_params, history = _studies.tune_esn(train, cfg, sections=None, horizon=horizon,
                                     random_state=random_state, verbose=verbose)
    direct_params, _ = _studies.tune_esn(train, cfg, strategy="direct", sections=None,
                                  horizon=horizon, random_state=random_state, verbose=verbose)
    results = {"esn_params": esn_params, "esn_direct_params": direct_params,
               "esn_params_source": "PSOSearchCV" if history else "untuned defaults",
               "tuning_history": history, "n_train_windows": int(len(train.X)),
               "n_test_windows": int(len(test.X) if test is not None else n_origins),
               "evaluation": evaluation, "forecasting": {}}
    models = {"esn_30": _studies.make_esn({**esn_params, "horizon": horizon}, random_state),
              "esn_30_direct": _studies.make_esn({**direct_params, "horizon": horizon}, random_state,
                                          strategy="direct"),
              **_baselines(cfg, horizon, random_state, verbose)}
    if test is not None:
        rows = {"repeat_last": _section_errors(
            test.y, np.repeat(test.X[:, -1:], horizon, axis=1), layout)}
    else:
        rows = {"repeat_last": _section_errors(
            *forecasts(RepeatLastForecaster(horizon=horizon)), layout)}
    for name, model in models.items():
        t0 = time.perf_counter()
        rows[name] = _section_errors(*forecasts(model), layout)
        rows[name]["fit_predict_s"] = round(time.perf_counter() - t0, 2)
    for name, per in rows.items():
        sections = {k: v for k, v in per.items() if isinstance(v, dict)}
        results["forecasting"][name] = {**_summary(sections), "sections": sections,
                                        **{k: v for k, v in per.items()
                                           if not isinstance(v, dict)}}
        r = results["forecasting"][name]
        _studies.log(verbose, f"  {name:<12} CoP {r['cop_error_mm']:6.2f} mm, force "
              f"{r['force_error_n']:6.2f} N (mean over sections)")
    if data.audio is not None and single:
        results["audio"] = {"skipped": (
            "one recording: the audio-tactile fusion is compared on test trials; cut the "
            f"recording into trials ({spell('split_seconds')}) to run it")}
        _studies.log(verbose, f"  audio: skipped ({results['audio']['skipped']})")
    elif data.audio is not None:
        results["audio"] = _audio_study(data, channels, n_train, cfg, esn_params, n_primer,
                                        horizon, random_state, verbose)
    return results


def _audio_study(data, channels, n_train, cfg, esn_params, n_primer, horizon, random_state,
                 verbose):
    from sklearn.pipeline import make_pipeline

    from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
    from sktactile.preprocessing import MelSpectrogram

    _studies.log(verbose, "  audio: the tactile ESN against the audio-tactile fusion (delta target)")
    audio = list(data.audio)
    kw = {"audio_rate": data.audio_rate, "tactile_rate": data.tactile_rate,
          "n_primer": n_primer, "horizon": horizon, "stride": cfg["stride"]}
    train = make_audio_tactile_windows(channels[:n_train], audio[:n_train], **kw)
    test = make_audio_tactile_windows(channels[n_train:], audio[n_train:], **kw)
    mel = MelSpectrogram(sample_rate=data.audio_rate, **_MEL)
    audio_model = make_pipeline(mel, _studies.tune_audio(train, mel, cfg, audio_target="delta",
                                                  random_state=random_state, verbose=verbose))
    tactile = _studies.make_esn({**esn_params, "horizon": horizon}, random_state)
    p_tactile = tactile.fit(train.X.tactile, train.y).predict(test.X.tactile)
    # the paper's recursive ESN: the blend is fed back into its rollout
    rollout = _studies.make_esn({**esn_params, "horizon": horizon}, random_state)
    fusion = WeightedFusion(rollout, audio_model, cv=_fusion_cv(n_train), audio_target="delta",
                            random_state=random_state).fit(train.X, train.y)
    pred = fusion.predict(test.X)
    layout = data.layout
    out = {}
    for name, p in (("tactile_only", p_tactile), ("audio_tactile_delta", pred)):
        sections = _section_errors(test.y, p, layout)
        out[name] = {**_summary(sections), "sections": sections}
    first = layout.section_names[0]
    err = {name: cop_error(test.y, p, sections=first, layout=layout,
                           reduce="none")[..., 0].mean(axis=1)
           for name, p in (("tactile", p_tactile), ("fused", pred))}
    out["audio_tactile_delta"]["cop_vs_tactile"] = _studies.paired_difference(
        err["fused"], err["tactile"], test.trial, random_state=random_state)
    out["audio_tactile_delta"]["paired_section"] = first
    out["audio_tactile_delta"]["weights_mean"] = float(fusion.weights_.mean())
    _studies.log(verbose, f"  tactile CoP {out['tactile_only']['cop_error_mm']:6.2f} mm, fused "
          f"{out['audio_tactile_delta']['cop_error_mm']:6.2f} mm (mean over sections)")
    return out


def reproduce_recordings(data_dir, output="sktactile-results", *, mode="quick", random_state=0,
                         verbose=True, plot=True, n_primer=None, horizon=None, **load_kw):
    """Run the studies on the recordings in ``data_dir``; write ``results.json`` and figures.

    Parameters
    ----------
    data_dir : str
        Folder of trials for :func:`sktactile.io.load_recordings` (exports, audio files of
        the same names, optionally ``mask.npy`` and ``section_names.txt``).
    output : str, default="sktactile-results"
        Folder for ``results.json`` and the figures (``error_by_horizon.png``,
        ``section_errors.png``).
    mode : {"quick", "full", "smoke"}, default="quick"
    random_state : int, default=0
    verbose : bool, default=True
    plot : bool, default=True
    n_primer, horizon : int, default=None
        Window lengths in frames (the paper's 150 and 300 by default).
    **load_kw
        Passed to :func:`~sktactile.io.load_recordings` (``newtons_per_count``,
        ``audio``, ``audio_offset``, ``audio_rate``, ``frame_gaps``, ``split_seconds``,
        ...).

    Returns
    -------
    results : dict
        What is written to ``results.json``: ``config``, ``versions``, ``data`` (the trials,
        their files, units and alignment), ``forecasting`` and, with audio, ``audio``.
    """
    from sktactile.io import load_recordings

    if mode not in _studies.CONFIGS:
        raise ValueError(f"mode must be one of {sorted(_studies.CONFIGS)}; got {mode!r}.")
    n_primer = _window_length(n_primer, _studies.N_PRIMER, "n_primer")
    horizon = _window_length(horizon, _studies.HORIZON, "horizon")
    _studies.start_clock()
    t0 = time.perf_counter()
    _studies.log(verbose, f"reproduce ({mode}) on the recordings in {data_dir}")
    data = load_recordings(data_dir, **load_kw)
    os.makedirs(output, exist_ok=True)
    results = {
        "config": {"mode": mode, "random_state": random_state, "source": "recordings",
                   "data_dir": os.fspath(data_dir),
                   "n_primer": n_primer, "horizon": horizon,
                   "errors": "per section of the recordings' layout: CoP (mm, Euclidean) and "
                             "force (N, absolute), mean and std over test windows and steps"},
        "versions": _versions(),
        "data": {"trials": data.trial_names, "lengths": data.lengths.tolist(),
                 "tactile_rate_hz": data.tactile_rate, "audio_rate_hz": data.audio_rate,
                 "sections": list(data.layout.section_names),
                 "n_taxels": int(data.layout.n_taxels), "files": data.filenames,
                 "units": [m["units"] for m in data.metadata],
                 "alignment": [m["alignment"] for m in data.metadata],
                 # where each trial starts in its recording, when recordings were split
                 "split": [m.get("split") for m in data.metadata]},
    }
    # the loading options as given (a layout object is not written)
    results["config"]["load_options"] = {
        k: v for k, v in load_kw.items() if v is None or isinstance(v, str | int | float)}
    results.update(recordings_study(data, mode=mode, n_primer=n_primer, horizon=horizon,
                                    random_state=random_state, verbose=verbose))
    results["elapsed_s"] = round(time.perf_counter() - t0, 1)
    figures = (lambda r: _figures(r, output, data.tactile_rate)) if plot else None
    return write_results(results, output, verbose=verbose, figures=figures)


def _figures(results, output, rate):
    plt = pyplot()
    if plt is None:
        return []
    rows = results["forecasting"]
    sections = results["data"]["sections"]
    shown = sections[:6]
    fig, axes = plt.subplots(2, len(shown), figsize=(3.2 * len(shown) + 1, 5), sharex=True,
                             squeeze=False)
    for j, sec in enumerate(shown):
        for i, (key, unit) in enumerate((("cop_by_step_mm", "mm"), ("force_by_step_n", "N"))):
            ax = axes[i, j]
            for name, row in rows.items():
                curve = np.asarray(row["sections"][sec][key], dtype=float)
                ax.plot(np.arange(1, curve.size + 1) / rate, curve, label=name)
            ax.set(title=sec if i == 0 else None, xlabel="lead time (s)" if i == 1 else None,
                   ylabel=f"{'CoP' if i == 0 else 'force'} error ({unit})" if j == 0 else None)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    paths = [os.path.join(output, "error_by_horizon.png")]
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    names = list(rows)
    width = 0.8 / len(names)
    for i, (key, unit) in enumerate((("cop_error_mm", "mm"), ("force_error_n", "N"))):
        for k, name in enumerate(names):
            vals = [rows[name]["sections"][s][key] for s in sections]
            axes[i].bar(np.arange(len(sections)) + width * (k - (len(names) - 1) / 2), vals,
                        width=width, label=name)
        axes[i].set_xticks(range(len(sections)), sections, rotation=30, ha="right")
        axes[i].set_ylabel(f"{'CoP' if i == 0 else 'force'} error ({unit})")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(os.path.join(output, "section_errors.png"))
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    return paths
