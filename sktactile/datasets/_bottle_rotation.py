"""Simulated audio-tactile bottle-rotation dataset (the paper's Section III-A/B)."""

import numbers
import os
import re
import warnings
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed
from sklearn.utils import Bunch, check_random_state

from sktactile.datasets._contents import MATERIALS, REFERENCE_FILLS, get_content
from sktactile.datasets._data_home import (
    CacheError,
    get_data_home,
    load_cache,
    load_descr,
    save_cache,
)
from sktactile.preprocessing._layout import check_layout
from sktactile.utils._progress import Progress
from sktactile.utils._sklearn_compat import Interval, StrOptions, validate_params

GENERATOR_VERSION = "3"  # 3: foam-like skin contact (smooth CoP); 2: palm layout 20 x 24
AUDIO_RATE = 16000
QUICK = {"n_trials": 2, "n_rotations": 2}
DEFAULT = {"n_trials": 4, "n_rotations": 10}

_ALLOWED = StrOptions(set(MATERIALS + REFERENCE_FILLS))


def _mujoco_version():
    from sktactile.utils import import_optional_dependency

    return import_optional_dependency("mujoco", purpose="simulating the bottle dataset").__version__


def _run_trial(material, seed, n_rotations, period, amplitude_deg, grasp_torque_nm):
    from sktactile.datasets._simulation import TACTILE_RATE, TIMESTEP, simulate_rotation_trial
    from sktactile.datasets._sound import synthesize_audio

    out = simulate_rotation_trial(material, seed, n_rotations=n_rotations, period=period,
                                  amplitude_deg=amplitude_deg, grasp_torque_nm=grasp_torque_nm)
    n_samples = out["tactile"].shape[0] * (AUDIO_RATE // TACTILE_RATE)
    rng = np.random.default_rng([seed, 1])
    out["audio"] = synthesize_audio(out.pop("events"), out.pop("sound"), step_s=TIMESTEP,
                                    n_samples=n_samples, rng=rng, rate=AUDIO_RATE)
    return out


@validate_params(
    {
        "material": [_ALLOWED],
        "n_trials": [Interval(numbers.Integral, 1, None, closed="left")],
        "n_rotations": [Interval(numbers.Integral, 1, None, closed="left")],
        "period": [Interval(numbers.Real, 0, None, closed="neither")],
        "amplitude_deg": [Interval(numbers.Real, 0, 90, closed="right")],
        "grasp_torque_nm": [Interval(numbers.Real, 0, None, closed="neither")],
        "random_state": ["random_state"],
        "n_jobs": [numbers.Integral, None],
        "verbose": ["verbose"],
    },
    prefer_skip_nested_validation=True,
)
def make_bottle_rotation(material, *, n_trials=4, n_rotations=10, period=3.0, amplitude_deg=60.0,
                         grasp_torque_nm=1.5, random_state=None, n_jobs=None, verbose=0):
    """Simulate the paper's bottle-rotation experiment for one content.

    An Allegro-like hand wearing a 1050-taxel Tekscan skin holds a bottle in an envelope
    grasp while the wrist rotates it sinusoidally by ``+-amplitude_deg`` with the given
    period; the content moves inside (see the dataset description, ``DESCR``). Each trial
    re-grasps the bottle with small random changes (placement, grasp torque, friction,
    content parameters). Trials run in parallel with joblib.

    Parameters
    ----------
    material : {"water", "slurry", "rice", "gummies", "empty", "rigid"}
        Content of the bottle: one of the paper's four materials, or a reference fill
        (``"empty"`` bottle, ``"rigid"``: 700 g fixed at the bottle's centre).
    n_trials : int, default=4
        Number of trials (re-grasps).
    n_rotations : int, default=10
        Rotation cycles per trial.
    period : float, default=3.0
        Period of one rotation cycle (s).
    amplitude_deg : float, default=60.0
        Amplitude of the wrist rotation (deg): the wrist swings through ``2 * amplitude_deg``.
    grasp_torque_nm : float, default=1.5
        Total flexion torque of the envelope grasp (N m), shared by the fingers.
    random_state : int, RandomState instance or None, default=None
        Seed of the trial variations and of the audio noise. Same seed: bit-identical arrays,
        whatever ``n_jobs``.
    n_jobs : int, default=None
        Parallel trials (joblib; ``None``: 1).
    verbose : int, default=0
        ``> 0``: a line as each trial's simulation ends (trials done, elapsed, time
        left; a bar on a terminal).

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        - ``tactile``: uint8 array ``(n_trials, n_frames, 1050)``, raw counts
          (0.007 N per count) at ``tactile_rate``;
        - ``tactile_rate``: 100 (Hz);
        - ``audio``: float32 array ``(n_trials, n_samples)`` at ``audio_rate``;
        - ``audio_rate``: 16000 (Hz);
        - ``wrist_angle``: float array ``(n_trials, n_frames)``, measured wrist angle (deg);
        - ``time_s``: float array ``(n_frames,)``, time of each frame from the start of the
          rotation;
        - ``layout``: the :class:`~sktactile.preprocessing.TekscanLayout` of the taxels;
        - ``material``, ``params`` (generation parameters, versions, per-trial variation),
          ``DESCR``.

    See Also
    --------
    fetch_bottle_rotation : the same data, cached on disk.

    Examples
    --------
    >>> from sktactile.datasets import make_bottle_rotation
    >>> data = make_bottle_rotation("water", n_trials=1, n_rotations=1, period=1.0,
    ...                             random_state=0)
    >>> data.tactile.shape, data.tactile.dtype, data.audio.shape
    ((1, 100, 1050), dtype('uint8'), (1, 16000))
    """
    mujoco_version = _mujoco_version()
    get_content(material)
    rs = check_random_state(random_state)
    seeds = rs.randint(0, 2**31 - 1, size=n_trials)
    jobs = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(_run_trial)(material, int(s), n_rotations, float(period), float(amplitude_deg),
                            float(grasp_torque_nm))
        for s in seeds
    )
    progress = (Progress(n_trials, f"[make_bottle_rotation] {material}:", "trials simulated")
                if verbose else None)
    results = []
    for trial in jobs:  # in order, as each ends
        results.append(trial)
        if progress is not None:
            progress.update(1, force=True)
    if progress is not None:
        progress.close()
    params = {
        "n_trials": int(n_trials),
        "n_rotations": int(n_rotations),
        "period": float(period),
        "amplitude_deg": float(amplitude_deg),
        "grasp_torque_nm": float(grasp_torque_nm),
        "trial_seeds": [int(s) for s in seeds],
        "trials": [r["params"] for r in results],
        "generator_version": GENERATOR_VERSION,
        "mujoco_version": mujoco_version,
    }
    arrays = {
        "tactile": np.stack([r["tactile"] for r in results]),
        "audio": np.stack([r["audio"] for r in results]),
        "wrist_angle": np.stack([r["wrist_angle"] for r in results]),
    }
    return _bunch(material, arrays, params)


def _bunch(material, arrays, params):
    from sktactile.datasets._simulation import TACTILE_RATE

    n_frames = arrays["tactile"].shape[1]
    return Bunch(
        tactile=arrays["tactile"],
        tactile_rate=TACTILE_RATE,
        audio=arrays["audio"],
        audio_rate=AUDIO_RATE,
        wrist_angle=arrays["wrist_angle"],
        time_s=(np.arange(n_frames) + 1) / TACTILE_RATE,
        layout=check_layout(None),
        material=material,
        params=params,
        DESCR=load_descr("bottle_rotation.rst"),
    )


def _cache_stem(material, n_trials, n_rotations, period, amplitude_deg, grasp_torque_nm, seed,
                mujoco_version):
    stem = (f"bottle_rotation-{material}-t{n_trials}-r{n_rotations}-p{period:g}-a{amplitude_deg:g}"
            f"-g{grasp_torque_nm:g}-s{seed}-v{GENERATOR_VERSION}-mujoco{mujoco_version}")
    return re.sub(r"[^A-Za-z0-9._-]", "_", stem)


@validate_params(
    {
        "material": [_ALLOWED],
        "data_home": [str, os.PathLike, None],
        "quick": ["boolean"],
        "n_trials": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "n_rotations": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "period": [Interval(numbers.Real, 0, None, closed="neither")],
        "amplitude_deg": [Interval(numbers.Real, 0, 90, closed="right")],
        "grasp_torque_nm": [Interval(numbers.Real, 0, None, closed="neither")],
        "random_state": [Interval(numbers.Integral, 0, None, closed="left")],
        "generate_if_missing": ["boolean"],
        "n_jobs": [numbers.Integral, None],
        "verbose": ["verbose"],
    },
    prefer_skip_nested_validation=True,
)
def fetch_bottle_rotation(material="water", *, data_home=None, quick=False, n_trials=None,
                          n_rotations=None, period=3.0, amplitude_deg=60.0, grasp_torque_nm=1.5,
                          random_state=0, generate_if_missing=True, n_jobs=None, verbose=0):
    """Load the simulated bottle-rotation dataset of one content, generating it once.

    The data are generated by :func:`make_bottle_rotation` and cached under
    :func:`get_data_home` as a ``.npz`` file (read with ``allow_pickle=False``) plus a JSON
    file with the parameters, the generator and MuJoCo versions and a SHA-256 checksum. The
    file name encodes every parameter that changes the data; files are written to a
    temporary name and renamed; a cache that fails verification is regenerated (with a
    warning) or, with ``generate_if_missing=False``, reported.

    Parameters
    ----------
    material : {"water", "slurry", "rice", "gummies", "empty", "rigid"}, default="water"
        Content of the bottle.
    data_home : str or path-like, default=None
        Cache folder; ``None``: :func:`get_data_home` (environment ``SKTACTILE_DATA``).
    quick : bool, default=False
        The quick set (2 trials x 2 rotations) for tests, CI and the main job, instead of
        the default set of the paper (4 trials x 10 rotations). ``n_trials`` /
        ``n_rotations`` override either.
    n_trials, n_rotations : int, default=None
        Override the preset's counts.
    period : float, default=3.0
        Rotation period (s).
    amplitude_deg : float, default=60.0
        Rotation amplitude (deg).
    grasp_torque_nm : float, default=1.5
        Total flexion torque of the grasp (N m).
    random_state : int, default=0
        Seed (an int, so that the cache can be named after it).
    generate_if_missing : bool, default=True
        Generate (and cache) the data when no valid cache exists; ``False``: raise
        ``OSError`` instead.
    n_jobs : int, default=None
        Parallel trials when generating.
    verbose : int, default=0
        Progress messages when generating.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        As returned by :func:`make_bottle_rotation`, plus ``filename`` (the cache file).

    Examples
    --------
    >>> import tempfile
    >>> from sktactile.datasets import fetch_bottle_rotation
    >>> home = tempfile.mkdtemp()
    >>> data = fetch_bottle_rotation("rice", data_home=home, n_trials=1, n_rotations=1,
    ...                              period=0.5)
    >>> data.tactile.shape
    (1, 50, 1050)
    >>> again = fetch_bottle_rotation("rice", data_home=home, n_trials=1, n_rotations=1,
    ...                               period=0.5, generate_if_missing=False)
    >>> bool((again.tactile == data.tactile).all())
    True
    """
    preset = QUICK if quick else DEFAULT
    n_trials = preset["n_trials"] if n_trials is None else int(n_trials)
    n_rotations = preset["n_rotations"] if n_rotations is None else int(n_rotations)
    period, amplitude_deg, grasp_torque_nm = float(period), float(amplitude_deg), float(
        grasp_torque_nm)
    seed = int(random_state)
    mujoco_version = _mujoco_version()
    home = get_data_home(data_home)
    stem = _cache_stem(material, n_trials, n_rotations, period, amplitude_deg, grasp_torque_nm,
                       seed, mujoco_version)
    expected = {
        "dataset": "bottle_rotation",
        "material": material,
        "n_trials": n_trials,
        "n_rotations": n_rotations,
        "period": period,
        "amplitude_deg": amplitude_deg,
        "grasp_torque_nm": grasp_torque_nm,
        "random_state": seed,
        "generator_version": GENERATOR_VERSION,
        "mujoco_version": mujoco_version,
    }
    filename = str(Path(home) / f"{stem}.npz")
    try:
        arrays, meta = load_cache(stem, home, expected)
        data = _bunch(material, arrays, meta["params"])
        data.filename = filename
        return data
    except FileNotFoundError:
        if not generate_if_missing:
            raise OSError(f"No cached bottle-rotation data {stem!r} in {home} and "
                          "generate_if_missing=False.") from None
    except CacheError as exc:
        if not generate_if_missing:
            raise
        warnings.warn(f"{exc}; regenerating it.", UserWarning, stacklevel=2)
    data = make_bottle_rotation(material, n_trials=n_trials, n_rotations=n_rotations,
                                period=period, amplitude_deg=amplitude_deg,
                                grasp_torque_nm=grasp_torque_nm, random_state=seed,
                                n_jobs=n_jobs, verbose=verbose)
    arrays = {k: data[k] for k in ("tactile", "audio", "wrist_angle")}
    save_cache(stem, arrays, dict(expected, params=data.params), home)
    data.filename = filename
    return data
