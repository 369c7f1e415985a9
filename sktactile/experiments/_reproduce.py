"""``python -m sktactile reproduce``: run every study, write ``results.json`` and figures."""

import json
import os
import platform
import tempfile
import time

import numpy as np

from sktactile.experiments import _studies
from sktactile.utils._options import spell


def _versions():
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for dist in ("sktactile", "numpy", "scipy", "scikit-learn", "mujoco", "librosa", "optuna",
                 "torch"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = None
    return out


def _write_json(path, obj):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=2, allow_nan=False)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _to_jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_to_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def reproduce(output="sktactile-results", *, mode="quick", random_state=0, verbose=True,
              data_home=None, plot=True, studies=None, data=None, data_options=None):
    """Run the paper's studies on simulated data and write ``output/results.json``.

    With ``data``, the studies run on your recordings instead (see
    :func:`sktactile.experiments._recordings.reproduce_recordings`).

    Parameters
    ----------
    output : str
        Folder for ``results.json`` and the figures (created if needed).
    mode : {"quick", "full", "smoke"}, default="quick"
        Run size (see ``sktactile.experiments._studies.CONFIGS``): ``quick`` (4 trials x 4
        rotations, a 12 x 8 swarm) takes more than 40 minutes on a 2-core machine (its
        first direct tuning alone 40 min, measured beside other jobs), ``full`` uses the
        default dataset (4 trials x 10 rotations per content; 1.6 h when the direct
        tunings searched the paper's Table I only), ``smoke`` is a seconds-long run for the
        test suite.
    random_state : int, default=0
        Seed of the data and the models.
    verbose : bool, default=True
        Print progress.
    data_home : str, default=None
        Dataset cache folder (default :func:`sktactile.datasets.get_data_home`).
    plot : bool, default=True
        Save PNG figures (needs matplotlib).
    studies : list of str, default=None
        Subset of ``["table3", "materials", "frequency", "audio", "slip"]``; all by default.
    data : str, default=None
        A folder of recordings (:func:`sktactile.io.load_recordings`): run the forecasting
        comparison and, where the trials have audio, the audio study on them, per section
        of their layout (``studies`` does not apply).
    data_options : dict, default=None
        With ``data``: ``n_primer``, ``horizon`` and the options of
        :func:`~sktactile.io.load_recordings` (``newtons_per_count``, ``audio``,
        ``audio_offset``, ``audio_rate``, ``frame_gaps``, ``split_seconds``, ...).

    Returns
    -------
    results : dict
        What is written to ``results.json``.
    """
    if data is not None:
        if studies is not None:
            raise ValueError(f"{spell('studies')} selects the simulated studies; on "
                             f"recordings ({spell('data')}) the forecasting comparison runs, "
                             "and the audio study where the trials have audio: leave "
                             f"{spell('studies')} out.")
        from sktactile.experiments._recordings import reproduce_recordings

        return reproduce_recordings(data, output, mode=mode, random_state=random_state,
                                    verbose=verbose, plot=plot, **(data_options or {}))
    if mode not in _studies.CONFIGS:
        raise ValueError(f"mode must be one of {sorted(_studies.CONFIGS)}; got {mode!r}.")
    all_studies = ("table3", "materials", "frequency", "audio", "slip")
    studies = all_studies if studies is None else tuple(studies)
    unknown = set(studies) - set(all_studies)
    if unknown:
        raise ValueError(f"Unknown studies {sorted(unknown)}; choose from {list(all_studies)}.")
    cfg = _studies.CONFIGS[mode]
    os.makedirs(output, exist_ok=True)
    t0 = time.perf_counter()
    kw = {"random_state": random_state, "verbose": verbose, "data_home": data_home}
    results = {"config": {"mode": mode, "random_state": random_state, **cfg,
                          "n_primer": _studies.N_PRIMER, "horizon": _studies.HORIZON,
                          "errors": "palm section: CoP (mm, Euclidean) and force (N, absolute), "
                                    "mean and std over test windows and the 300 steps"},
               "versions": _versions()}

    _studies.start_clock()
    _studies.log(verbose, f"reproduce ({mode}): tuning the tactile ESN on the water training windows")
    water, water_bunch = _studies.load_channels("water", cfg, random_state=random_state,
                                         data_home=data_home)
    train, _ = _studies.split_windows(water, cfg)
    esn_params, history = _studies.tune_esn(train, cfg, random_state=random_state, verbose=verbose)
    results["config"]["esn_params"] = esn_params
    results["config"]["esn_params_source"] = "PSOSearchCV" if history else "untuned defaults"
    results["tuning_history"] = history

    if "table3" in studies:
        _studies.log(verbose, "tuning the direct ESN (touch only, and touch + planned wrist motion)")
        direct_params, _ = _studies.tune_esn(train, cfg, strategy="direct",
                                      random_state=random_state, verbose=verbose)
        plan_train, _ = _studies.plan_windows(water, np.asarray(water_bunch.wrist_angle), cfg)
        plan_params, _ = _studies.tune_esn(plan_train, cfg, strategy="direct", known_future=[39],
                                    random_state=random_state, verbose=verbose)
        results["config"]["esn_direct_params"] = direct_params
        results["config"]["esn_direct_plan_params"] = plan_params
        _studies.log(verbose, "Table III: baselines and the 30-unit ESN (water)")
        results["table3"] = _studies.table3_study(cfg, esn_params, direct_params=direct_params,
                                           plan_params=plan_params, **kw)
    curves = None
    if "materials" in studies:
        _studies.log(verbose, "Figs. 7-9: material-specific, generalized and subset models")
        results["materials"], curves = _studies.materials_study(cfg, esn_params, **kw)
    if "frequency" in studies:
        _studies.log(verbose, "Fig. 10: rotation-frequency-specific and -agnostic models")
        results["frequency"] = _studies.frequency_study(cfg, esn_params, **kw)
    if "audio" in studies:
        _studies.log(verbose, "Figs. 11-12: audio-tactile fusion vs tactile only")
        results["audio"] = _studies.audio_study(cfg, esn_params, **kw)
    if "slip" in studies:
        _studies.log(verbose, "Table IV: slip anticipation in closed loop (open palm)")
        slip = _studies.slip_study(cfg, **kw)
        results["slip"] = slip["slip"]
        results["slip_details"] = {k: v for k, v in slip.items() if k not in ("slip", "trials")}

    results["elapsed_s"] = round(time.perf_counter() - t0, 1)
    return write_results(results, output, verbose=verbose,
                         figures=(lambda r: _figures(r, curves, output)) if plot else None)


def write_results(results, output, *, verbose, figures=None):
    """Write ``output/results.json`` (atomically), then the figures ``figures(results)`` saves.

    Shared by the simulated and the recordings runs; returns the JSON-ready results.
    """
    results = _to_jsonable(results)
    path = os.path.join(output, "results.json")
    _write_json(path, results)
    _studies.log(verbose, f"wrote {path}")
    if figures is not None:
        for fig_path in figures(results):
            _studies.log(verbose, f"wrote {fig_path}")
    return results


def pyplot():
    """matplotlib.pyplot on the Agg backend, or None (with a message) without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figures (pip install 'sktactile[plot]').")
        return None
    return plt


def _figures(results, curves, output):
    plt = pyplot()
    if plt is None:
        return []
    paths = []
    if curves:
        fig, axes = plt.subplots(2, 4, figsize=(14, 5), sharex=True)
        t = np.arange(1, _studies.HORIZON + 1) / _studies.RATE
        for j, m in enumerate(curves):
            for i, (kind, unit) in enumerate((("cop", "mm"), ("force", "N"))):
                ax = axes[i, j]
                for side, color in (("train", "C0"), ("test", "C3")):
                    mean = np.asarray(curves[m][side][f"{kind}_mean"])
                    std = np.asarray(curves[m][side][f"{kind}_std"])
                    ax.plot(t, mean, color=color, label=side)
                    ax.fill_between(t, mean - std, mean + std, color=color, alpha=0.2)
                ax.set(title=f"{m}" if i == 0 else None,
                       ylabel=f"palm {kind} error ({unit})" if j == 0 else None,
                       xlabel="lead time (s)" if i == 1 else None)
        axes[0, 0].legend()
        fig.tight_layout()
        paths.append(os.path.join(output, "fig7_8_error_by_horizon.png"))
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    if "materials" in results:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
        kinds = ("specific", "generalized", "subset")
        mats = list(results["materials"])
        for i, (key, unit) in enumerate((("cop_error_mm", "mm"), ("force_error_n", "N"))):
            for k, kind in enumerate(kinds):
                vals = [results["materials"][m][kind][key] for m in mats]
                axes[i].bar(np.arange(len(mats)) + 0.27 * (k - 1), vals, width=0.27, label=kind)
            axes[i].set_xticks(range(len(mats)), mats)
            axes[i].set_ylabel(f"palm {key.split('_')[0]} error ({unit})")
        axes[0].legend()
        fig.tight_layout()
        paths.append(os.path.join(output, "fig9_materials.png"))
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    if "table3" in results:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        rows = results["table3"]
        ax.barh([r["model"] for r in rows], [r["cop_error_mm"] for r in rows],
                xerr=[r["cop_error_std"] for r in rows], color="C0")
        ax.set_xlabel("palm CoP error (mm), water, 3 s horizon")
        fig.tight_layout()
        paths.append(os.path.join(output, "table3.png"))
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    return paths
