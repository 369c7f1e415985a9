"""Primer/future windows over trials, aligned audio clips, and the split by trial."""

import numbers

import numpy as np
from sklearn.utils import Bunch, check_random_state


def _as_trials(trials):
    if isinstance(trials, np.ndarray):
        if trials.ndim != 3:
            raise ValueError(
                "trials must be a 3-D array (n_trials, n_steps, n_channels) or a list of 2-D "
                f"arrays (n_steps, n_channels), got an array of shape {trials.shape}."
            )
        return list(trials)
    out = []
    for k, t in enumerate(trials):
        t = np.asarray(t)
        if t.ndim != 2:
            raise ValueError(f"trial {k} must be 2-D (n_steps, n_channels), got shape {t.shape}.")
        out.append(t)
    if not out:
        raise ValueError("trials is empty: at least one trial is needed.")
    n_channels = {t.shape[1] for t in out}
    if len(n_channels) > 1:
        raise ValueError(f"all trials must have the same number of channels, got {n_channels}.")
    return out


def _check_int(value, name, minimum):
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}.")
    return int(value)


def _check_rate(value, name):
    if (
        not isinstance(value, numbers.Real)
        or isinstance(value, bool)
        or not np.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name} must be a positive number (Hz), got {value!r}.")
    return float(value)


def window_starts(n_steps, *, n_primer=150, horizon=300, stride=1):
    """Start indices of the primer/future windows that fit in one trial.

    A window starting at ``s`` uses steps ``s .. s + n_primer - 1`` as primer and
    ``s + n_primer .. s + n_primer + horizon - 1`` as future.

    Parameters
    ----------
    n_steps : int
        Length of the trial.
    n_primer : int, default=150
        Primer length (steps).
    horizon : int, default=300
        Future length (steps).
    stride : int, default=1
        Steps between the starts of consecutive windows.

    Returns
    -------
    starts : ndarray of int
        ``0, stride, 2 * stride, ...`` while the whole window fits:
        ``max(0, (n_steps - n_primer - horizon) // stride + 1)`` values.

    Examples
    --------
    >>> from sktactile.preprocessing import window_starts
    >>> window_starts(10, n_primer=3, horizon=2, stride=2).tolist()
    [0, 2, 4]
    """
    n_steps = _check_int(n_steps, "n_steps", 0)
    n_primer = _check_int(n_primer, "n_primer", 1)
    horizon = _check_int(horizon, "horizon", 0)
    stride = _check_int(stride, "stride", 1)
    last = n_steps - n_primer - horizon
    if last < 0:
        return np.zeros(0, dtype=np.intp)
    return np.arange(0, last + 1, stride, dtype=np.intp)


def make_windows(
    trials,
    *,
    n_primer=150,
    horizon=300,
    stride=1,
    audio=None,
    audio_rate=None,
    tactile_rate=100,
    groups=None,
):
    """Cut trials into primer/future windows, with optional aligned audio clips.

    Parameters
    ----------
    trials : ndarray of shape (n_trials, n_steps, n_channels) or list of 2-D arrays
        Tactile sequences (e.g. the 39 sectioner channels), time on axis 0 of each trial.
        A list may hold trials of different lengths.
    n_primer : int, default=150
        Primer length in steps (paper: 150 steps = 1.5 s at 100 Hz).
    horizon : int, default=300
        Future length in steps (paper: 300 steps = 3 s).
    stride : int, default=1
        Steps between consecutive window starts in a trial.
    audio : ndarray of shape (n_trials, n_samples) or list of 1-D arrays, default=None
        Audio recorded with each trial, sample 0 at tactile step 0.
    audio_rate : float, default=None
        Audio sample rate in Hz; required with ``audio`` (never guessed).
    tactile_rate : float, default=100
        Tactile frame rate in Hz, used to align audio with tactile steps.
    groups : array-like of shape (n_trials,), default=None
        Label of each trial (e.g. a material or recording id) copied to its windows;
        ``None``: the trial index.

    Returns
    -------
    windows : Bunch
        - ``X`` : ndarray (n_windows, n_primer, n_channels), primers;
        - ``y`` : ndarray (n_windows, horizon, n_channels), the steps that follow;
        - ``groups`` : ndarray (n_windows,), ``groups`` of each window's trial;
        - ``trial`` : ndarray (n_windows,), trial index of each window;
        - ``start`` : ndarray (n_windows,), first primer step of each window in its trial;
        - ``audio`` : ndarray (n_windows, n_clip) or None, the ``n_primer / tactile_rate``
          seconds of audio (``n_clip = round(n_primer * audio_rate / tactile_rate)``
          samples) that end where the primer ends: samples ``end - n_clip .. end - 1``
          with ``end = round((start + n_primer) * audio_rate / tactile_rate)``.

    Raises
    ------
    ValueError
        If no window fits in any trial, if audio is given without ``audio_rate`` or is
        shorter than a trial's windows need.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.preprocessing import make_windows
    >>> trials = np.arange(2 * 8 * 1.0).reshape(2, 8, 1)
    >>> w = make_windows(trials, n_primer=3, horizon=2, stride=2)
    >>> w.X.shape, w.y.shape, w.trial.tolist(), w.start.tolist()
    ((4, 3, 1), (4, 2, 1), [0, 0, 1, 1], [0, 2, 0, 2])
    >>> w.X[1, :, 0].tolist(), w.y[1, :, 0].tolist()
    ([2.0, 3.0, 4.0], [5.0, 6.0])
    """
    seqs = _as_trials(trials)
    n_primer = _check_int(n_primer, "n_primer", 1)
    horizon = _check_int(horizon, "horizon", 0)
    stride = _check_int(stride, "stride", 1)
    tactile_rate = _check_rate(tactile_rate, "tactile_rate")
    n_trials = len(seqs)
    if groups is None:
        groups = np.arange(n_trials)
    else:
        groups = np.asarray(groups)
        if groups.shape != (n_trials,):
            raise ValueError(
                f"groups must have one label per trial, shape ({n_trials},), got {groups.shape}."
            )

    starts = [
        window_starts(len(t), n_primer=n_primer, horizon=horizon, stride=stride) for t in seqs
    ]
    n_windows = sum(s.size for s in starts)
    if n_windows == 0:
        lengths = sorted({len(t) for t in seqs})
        raise ValueError(
            f"No window of n_primer + horizon = {n_primer + horizon} steps fits in the trials "
            f"(trial lengths: {lengths})."
        )

    clips = None
    if audio is not None:
        if audio_rate is None:
            raise ValueError(
                "audio_rate is required with audio (in Hz, e.g. 16000); it is never guessed."
            )
        audio_rate = _check_rate(audio_rate, "audio_rate")
        if isinstance(audio, np.ndarray) and audio.ndim == 2:
            tracks = list(audio)
        else:
            tracks = [np.asarray(a) for a in audio]
        if len(tracks) != n_trials or any(np.ndim(a) != 1 for a in tracks):
            raise ValueError(
                f"audio must hold one 1-D track per trial ({n_trials}), got "
                f"{len(tracks)} track(s) of dimensions {sorted({np.ndim(a) for a in tracks})}."
            )
        ratio = audio_rate / tactile_rate
        n_clip = int(np.rint(n_primer * ratio))
        if n_clip < 1:
            raise ValueError(
                f"A primer of {n_primer} steps at {tactile_rate} Hz holds no audio sample at "
                f"{audio_rate} Hz."
            )
        dtype = np.result_type(*[a.dtype for a in tracks])
        clips = np.empty((n_windows, n_clip), dtype=dtype)

    n_channels = seqs[0].shape[1]
    dtype = np.result_type(*[t.dtype for t in seqs])
    X = np.empty((n_windows, n_primer, n_channels), dtype=dtype)
    y = np.empty((n_windows, horizon, n_channels), dtype=dtype)
    trial_of = np.empty(n_windows, dtype=np.intp)
    start_of = np.empty(n_windows, dtype=np.intp)
    offset = np.arange(n_primer)
    offset_y = np.arange(n_primer, n_primer + horizon)
    pos = 0
    for k, (t, s) in enumerate(zip(seqs, starts, strict=True)):
        m = s.size
        if m == 0:
            continue
        X[pos : pos + m] = t[s[:, None] + offset]
        y[pos : pos + m] = t[s[:, None] + offset_y]
        trial_of[pos : pos + m] = k
        start_of[pos : pos + m] = s
        if clips is not None:
            ends = np.rint((s + n_primer) * ratio).astype(np.intp)
            track = tracks[k]
            if ends[-1] > track.size or ends[0] - n_clip < 0:
                raise ValueError(
                    f"audio of trial {k} has {track.size} samples but its last window needs "
                    f"samples up to {ends[-1]} (audio_rate={audio_rate} Hz, "
                    f"tactile_rate={tactile_rate} Hz)."
                )
            clips[pos : pos + m] = track[ends[:, None] - n_clip + np.arange(n_clip)]
        pos += m
    return Bunch(X=X, y=y, groups=groups[trial_of], trial=trial_of, start=start_of, audio=clips)


def train_test_split_trials(
    n_trials, *, groups=None, test_size=0.5, shuffle=True, random_state=None
):
    """Split trials into train and test trials, per group (the paper's 50/50 per material).

    Splitting trials (not windows) keeps the overlapping windows of one trial on one side.

    Parameters
    ----------
    n_trials : int
        Number of trials.
    groups : array-like of shape (n_trials,), default=None
        Group (e.g. material) of each trial; each group is split on its own, so every
        material appears in both sets. ``None``: one group.
    test_size : float in (0, 1), default=0.5
        Fraction of each group's trials in the test set: ``ceil(test_size * n)`` trials,
        at most ``n - 1``.
    shuffle : bool, default=True
        Draw the test trials at random; ``False``: the last trials of each group are the
        test trials.
    random_state : int, RandomState instance or None, default=None
        Seed of the draw when ``shuffle=True``.

    Returns
    -------
    train, test : ndarray of int
        Sorted trial indices.

    Examples
    --------
    >>> from sktactile.preprocessing import train_test_split_trials
    >>> groups = ["water"] * 4 + ["rice"] * 4
    >>> train, test = train_test_split_trials(8, groups=groups, shuffle=False)
    >>> train.tolist(), test.tolist()
    ([0, 1, 4, 5], [2, 3, 6, 7])
    """
    n_trials = _check_int(n_trials, "n_trials", 2)
    if not isinstance(test_size, numbers.Real) or not 0 < test_size < 1:
        raise ValueError(f"test_size must be a fraction in (0, 1), got {test_size!r}.")
    if groups is None:
        groups = np.zeros(n_trials, dtype=int)
    groups = np.asarray(groups)
    if groups.shape != (n_trials,):
        raise ValueError(f"groups must have shape ({n_trials},), got {groups.shape}.")
    rng = check_random_state(random_state) if shuffle else None
    train, test = [], []
    for g in sorted(set(groups.tolist()), key=str):
        idx = np.flatnonzero(groups == g)
        if idx.size < 2:
            raise ValueError(
                f"group {g!r} has {idx.size} trial: at least 2 are needed to split it."
            )
        n_test = min(int(np.ceil(test_size * idx.size)), idx.size - 1)
        order = rng.permutation(idx) if shuffle else idx
        test.append(order[idx.size - n_test :])
        train.append(order[: idx.size - n_test])
    return np.sort(np.concatenate(train)), np.sort(np.concatenate(test))
