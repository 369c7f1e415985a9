"""Audio-tactile fusion: a weighted blend of an audio forecast into the tactile rollout.

Two pieces:

* :class:`AudioTactileWindows`, the multimodal input: aligned tactile primers and audio
  clips in one small indexable container (``.shape``, ``len``, array indexing along the
  windows), so both modalities travel together through ``cross_val_score``,
  ``GroupKFold`` splits, ``PSOSearchCV`` and Pipelines (scikit-learn's splitters index it
  like an array); :func:`make_audio_tactile_windows` builds it from trials.
* :class:`WeightedFusion`, the paper's multimodal model (Section III-D): a tactile ESN
  forecaster rolls out in open loop; at the steps an audio forecast covers, its
  prediction is replaced by ``w[t, d] * audio + (1 - w[t, d]) * tactile`` and the blend is
  fed back into the tactile reservoir.
"""

import inspect
from numbers import Integral

import numpy as np
from sklearn import config_context
from sklearn.base import BaseEstimator, MetaEstimatorMixin, clone
from sklearn.pipeline import Pipeline
from sklearn.utils import Bunch, check_random_state
from sklearn.utils.validation import check_is_fitted

from sktactile.esn._base import SequenceRegressorMixin
from sktactile.preprocessing._windows import _check_rate
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils._conformal import IntervalForecasterMixin
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import HasMethods, StrOptions, _fit_context
from sktactile.utils._tags import set_sequence_tags
from sktactile.utils._validation import check_nd_array

__all__ = ["AudioTactileWindows", "FusionStream", "WeightedFusion", "make_audio_tactile_windows"]


# ----------------------------------------------------------------------------- container
class AudioTactileWindows:
    """Aligned tactile primers and audio clips: the input of :class:`WeightedFusion`.

    Window ``i`` holds the tactile primer ``tactile[i]`` (the ``n_primer`` steps up to the
    prediction origin) and the audio ``audio[i]`` recorded with it; sample
    ``audio_origin`` of every clip is the instant the primer ends (the prediction origin).
    The container behaves like an array of windows for scikit-learn's model selection:
    ``len``, ``.shape`` (the tactile shape) and indexing along the first axis (an int,
    slice, integer array or boolean mask) return a new container, so ``KFold`` /
    ``GroupKFold`` splits, ``cross_val_score`` and ``PSOSearchCV`` keep the modalities
    aligned.

    Parameters
    ----------
    tactile : array-like of shape (n_windows, n_primer, n_channels)
        Tactile primers (e.g. the 39 sectioner channels at 100 Hz).
    audio : array-like of shape (n_windows, n_samples)
        Audio clips, float.
    audio_rate : float
        Audio sample rate in Hz (required; never guessed or resampled).
    tactile_rate : float, default=100
        Tactile frame rate in Hz.
    audio_origin : int, default=None
        Index of the audio sample at the prediction origin (the end of the primer), the
        same in every clip: samples before it were recorded during the primer, samples
        from it on after the origin (used only by offline evaluation, see
        :class:`WeightedFusion`). None: ``n_samples`` (the clips end at the origin, as
        :func:`~sktactile.preprocessing.make_windows` cuts them).

    Attributes
    ----------
    n_clip : int
        Audio samples spanning one primer, ``round(n_primer * audio_rate / tactile_rate)``:
        the length of the clips given to the audio forecaster.
    shape : tuple
        ``tactile.shape``.

    Raises
    ------
    ValueError
        If the window counts differ, the shapes are wrong, or the audio before the origin
        does not cover the primer.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.fusion import AudioTactileWindows
    >>> X = AudioTactileWindows(np.zeros((6, 150, 39)), np.zeros((6, 24000)),
    ...                         audio_rate=16000)
    >>> X.shape, X.n_clip, len(X[[0, 2, 4]]), X[1:3].audio.shape
    ((6, 150, 39), 24000, 3, (2, 24000))
    """

    def __init__(self, tactile, audio, *, audio_rate, tactile_rate=100, audio_origin=None):
        tactile = np.asarray(tactile)
        audio = np.asarray(audio)
        if tactile.ndim != 3 or not np.issubdtype(tactile.dtype, np.number):
            raise ValueError(
                "tactile must be a numeric 3-D array (n_windows, n_primer, n_channels), got "
                f"shape {tactile.shape} of dtype {tactile.dtype}."
            )
        if audio.ndim != 2 or not np.issubdtype(audio.dtype, np.floating):
            raise ValueError(
                "audio must be a float 2-D array (n_windows, n_samples), got shape "
                f"{audio.shape} of dtype {audio.dtype}."
            )
        if tactile.shape[0] != audio.shape[0]:
            raise ValueError(
                f"The modalities are misaligned: {tactile.shape[0]} tactile windows but "
                f"{audio.shape[0]} audio clips; give one clip per window."
            )
        self.audio_rate = _check_rate(audio_rate, "audio_rate")
        self.tactile_rate = _check_rate(tactile_rate, "tactile_rate")
        n_samples = audio.shape[1]
        if audio_origin is None:
            audio_origin = n_samples
        if (
            not isinstance(audio_origin, Integral)
            or isinstance(audio_origin, bool)
            or not 0 <= audio_origin <= n_samples
        ):
            raise ValueError(
                f"audio_origin must be an integer sample index in [0, {n_samples}], got "
                f"{audio_origin!r}."
            )
        n_primer = tactile.shape[1]
        self.n_clip = int(np.rint(n_primer * self.audio_rate / self.tactile_rate))
        if self.n_clip < 1:
            raise ValueError(
                f"A primer of {n_primer} steps at {self.tactile_rate} Hz holds no audio "
                f"sample at {self.audio_rate} Hz."
            )
        if audio_origin < self.n_clip:
            raise ValueError(
                f"The audio does not cover the primer: a primer of {n_primer} steps at "
                f"{self.tactile_rate:g} Hz spans {self.n_clip} audio samples at "
                f"{self.audio_rate:g} Hz, but the clips hold only {audio_origin} samples "
                "before the prediction origin (audio_origin)."
            )
        self.tactile = tactile
        self.audio = audio
        self.audio_origin = int(audio_origin)

    @property
    def shape(self):
        """The tactile shape ``(n_windows, n_primer, n_channels)``."""
        return self.tactile.shape

    @property
    def n_primer(self):
        """Steps of each tactile primer."""
        return self.tactile.shape[1]

    def __len__(self):
        return self.tactile.shape[0]

    def __getitem__(self, key):
        if isinstance(key, tuple):  # sklearn's _safe_indexing passes (key, Ellipsis)
            if len(key) == 0 or any(k is not Ellipsis for k in key[1:]):
                raise IndexError(
                    "AudioTactileWindows is indexed along its windows only (one index)."
                )
            key = key[0]
        if isinstance(key, Integral):
            key = [key]
        return AudioTactileWindows(
            self.tactile[key],
            self.audio[key],
            audio_rate=self.audio_rate,
            tactile_rate=self.tactile_rate,
            audio_origin=self.audio_origin,
        )

    def __repr__(self):
        return (
            f"AudioTactileWindows(n_windows={len(self)}, n_primer={self.n_primer}, "
            f"n_channels={self.shape[2]}, n_samples={self.audio.shape[1]}, "
            f"audio_rate={self.audio_rate:g}, tactile_rate={self.tactile_rate:g}, "
            f"audio_origin={self.audio_origin})"
        )

    def clips(self, offset=0):
        """Audio clips of one primer's duration ending ``offset`` tactile steps after the origin.

        Parameters
        ----------
        offset : int, default=0
            Tactile steps after the prediction origin; 0: the audio of the primer itself
            (everything a causal model may use).

        Returns
        -------
        clips : ndarray of shape (n_windows, n_clip)
            Samples ``end - n_clip .. end - 1`` with
            ``end = audio_origin + round(offset * audio_rate / tactile_rate)``.
        """
        end = self.audio_origin + int(np.rint(offset * self.audio_rate / self.tactile_rate))
        if end > self.audio.shape[1]:
            raise ValueError(
                f"An audio forecast {offset} steps after the origin needs audio up to sample "
                f"{end}, but the clips hold {self.audio.shape[1]} samples (audio_origin="
                f"{self.audio_origin}); build the windows with more audio after the primer "
                "(make_audio_tactile_windows(..., audio_after=...))."
            )
        return self.audio[:, end - self.n_clip : end]


def make_audio_tactile_windows(
    trials,
    audio,
    *,
    audio_rate,
    tactile_rate=100,
    n_primer=150,
    horizon=300,
    stride=1,
    audio_after=0,
    groups=None,
):
    """Cut trials into aligned audio-tactile primer windows and their tactile futures.

    Parameters
    ----------
    trials : ndarray of shape (n_trials, n_steps, n_channels) or list of 2-D arrays
        Tactile sequences (e.g. sectioner output).
    audio : ndarray of shape (n_trials, n_samples) or list of 1-D arrays
        Audio of each trial, sample 0 at tactile step 0.
    audio_rate : float
        Audio sample rate (Hz), required.
    tactile_rate : float, default=100
        Tactile frame rate (Hz).
    n_primer, horizon, stride : int
        As in :func:`~sktactile.preprocessing.make_windows`.
    audio_after : int, default=0
        Tactile steps of audio kept after each primer's end, for offline evaluation with
        audio forecasts taken during the rollout (``WeightedFusion(offline=True,
        audio_steps=...)``); 0 keeps only the audio up to the prediction origin.
    groups : array-like of shape (n_trials,), default=None
        Label of each trial copied to its windows (None: the trial index).

    Returns
    -------
    windows : Bunch
        ``X`` (:class:`AudioTactileWindows`), ``y`` (n_windows, horizon, n_channels),
        ``groups``, ``trial``, ``start`` (as in ``make_windows``).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.fusion import make_audio_tactile_windows
    >>> w = make_audio_tactile_windows(np.zeros((2, 50, 3)), np.zeros((2, 8000)),
    ...                                audio_rate=1600, n_primer=20, horizon=10, stride=5)
    >>> w.X.shape, w.X.audio.shape, w.y.shape, w.groups.tolist()
    ((10, 20, 3), (10, 320), (10, 10, 3), [0, 0, 0, 0, 0, 1, 1, 1, 1, 1])
    """
    from sktactile.preprocessing import make_windows

    if not isinstance(audio_after, Integral) or isinstance(audio_after, bool) or audio_after < 0:
        raise ValueError(f"audio_after must be an integer >= 0 (steps), got {audio_after!r}.")
    w = make_windows(
        trials,
        n_primer=n_primer,
        horizon=horizon,
        stride=stride,
        audio=audio,
        audio_rate=audio_rate,
        tactile_rate=tactile_rate,
        groups=groups,
    )
    clips = w.audio
    origin = clips.shape[1]
    if audio_after:
        ratio = float(audio_rate) / float(tactile_rate)
        tracks = list(audio) if isinstance(audio, np.ndarray) else [np.asarray(a) for a in audio]
        n_after = int(np.rint(audio_after * ratio))
        ends = np.rint((w.start + n_primer) * ratio).astype(np.intp) + n_after
        longer = np.empty((clips.shape[0], origin + n_after), dtype=clips.dtype)
        for i, (k, e) in enumerate(zip(w.trial, ends, strict=True)):
            if e > tracks[k].size:
                raise ValueError(
                    f"audio of trial {k} has {tracks[k].size} samples, but audio_after="
                    f"{audio_after} steps needs samples up to {e}; lower audio_after."
                )
            longer[i] = tracks[k][e - origin - n_after : e]
        clips = longer
    X = AudioTactileWindows(
        w.X, clips, audio_rate=audio_rate, tactile_rate=tactile_rate, audio_origin=origin
    )
    return Bunch(X=X, y=w.y, groups=w.groups, trial=w.trial, start=w.start)


# ----------------------------------------------------------------------------- estimator
def _fit_with_groups(estimator, X, y, groups):
    """Fit ``estimator``, passing ``groups`` where its fit (a Pipeline's: its final step's)
    takes them, as a meta-estimator passes ``sample_weight`` to its sub-estimators."""
    if groups is None:
        return estimator.fit(X, y)
    name, final = estimator.steps[-1] if isinstance(estimator, Pipeline) else (None, estimator)
    if final in (None, "passthrough") or "groups" not in inspect.signature(final.fit).parameters:
        return estimator.fit(X, y)
    kw = {"groups": groups} if name is None else {f"{name}__groups": groups}
    # the sub-estimators get the groups from this fit, whatever their metadata requests
    with config_context(enable_metadata_routing=False):
        return estimator.fit(X, y, **kw)


def _int_indices(value, name, *, low=0, high=None, allow_empty=False):
    arr = np.asarray(value)
    if arr.ndim == 0:
        arr = arr[None]
    ok = arr.ndim == 1 and (arr.size > 0 or allow_empty)
    ok = ok and (arr.size == 0 or np.issubdtype(arr.dtype, np.integer))
    ok = ok and (arr.size == 0 or (arr.min() >= low and (high is None or arr.max() < high)))
    ok = ok and np.unique(arr).size == arr.size
    if not ok:
        rng = f"[{low}, {high})" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be distinct integers {rng}; got {value!r}.")
    return arr.astype(np.intp)


class WeightedFusion(VersionedStateMixin, IntervalForecasterMixin, MetaEstimatorMixin,
                     SequenceRegressorMixin, BaseEstimator):
    """Tactile ESN rollout with audio forecasts blended in and fed back (audio-tactile ESN).

    A meta-estimator over a tactile open-loop forecaster (an
    :class:`~sktactile.esn.ESNRegressor` with a ``horizon``) and an audio forecaster (a
    Pipeline such as ``MelSpectrogram -> AudioESNForecaster`` mapping an audio clip to the
    next few tactile steps), both fitted as clones (``estimators_``). During the tactile
    rollout, at each step ``t`` an audio forecast covers and each blended channel ``d``,
    the tactile prediction is replaced by ``w[t, d] * audio + (1 - w[t, d]) * tactile`` and
    this blend becomes the next input of the tactile reservoir, so the correction
    propagates through the rest of the rollout (the paper's Section III-D; 10 steps x 3
    dimensions = 30 ratio constants).

    Read more in the :ref:`User Guide <fusion>`.

    Parameters
    ----------
    tactile_estimator : estimator, default=None
        Open-loop tactile forecaster with a ``horizon``; an :class:`ESNRegressor` (the
        blended rollout runs on its fitted reservoir). None:
        ``ESNRegressor(n_reservoir=100, horizon=300, strategy="recursive",
        random_state=random_state)``. Checked before anything is fitted: it must be an
        ``ESNRegressor`` with a ``horizon`` and ``strategy="recursive"``.

    audio_estimator : estimator, default=None
        Maps the audio clips ``X.clips(k)`` ``(n_windows, n_clip)`` to a tactile forecast
        ``(n_windows, n_audio_steps, n_out)``, fitted on the tactile futures ``y``. Its
        output channels are the ``channels_`` of its final step when it has them (as
        :class:`~sktactile.esn.AudioESNForecaster`), else all tactile channels (when
        ``n_out`` equals them) or the ``dims`` in order. None:
        ``Pipeline([("mel", MelSpectrogram(sample_rate=X.audio_rate)), ("esn",
        AudioESNForecaster(channels=dims, random_state=random_state))])``.

    weights : "fit", None or array-like of shape (n_audio_steps, n_dims), default="fit"
        Blend weights ``w[t, d]`` in ``[0, 1]``; an array may also be given flattened
        (row-major, e.g. the 30 values ``weights[0..29]`` of
        :func:`~sktactile.model_selection.audio_esn_space`, step-major). ``"fit"``:
        fitted on the training windows, step by step through the blended rollout: the
        least-squares weight of step ``t`` and channel ``d`` given the blends of the
        earlier steps, clipped to ``[0, 1]``. None: all zero (the tactile forecast alone,
        a baseline within one search).

    dims : array-like of int, default=(0, 1, 2)
        Tactile channels blended with audio (columns ``d`` of the weights); the default
        is the palm's CoP x, CoP y and force of
        :class:`~sktactile.preprocessing.TekscanSectioner`'s 39 channels.

    audio_steps : array-like of int, default=(0,)
        Rollout steps after the prediction origin at which an audio forecast is taken
        (see Notes). The default, ``(0,)``, is the causal model: one audio forecast at the
        origin. Steps > 0 read audio recorded after the origin and need ``offline=True``.

    offline : bool, default=False
        Allow ``audio_steps > 0`` (offline evaluation as in the paper's Fig. 11, where the
        recorded audio of the whole trial is at hand). Such a model cannot run live.

    audio_target : {"absolute", "delta"}, default="absolute"
        What the audio forecaster learns: the tactile future itself (the paper), or its
        change from the last primer frame (``y - X.tactile[:, -1]``), added back to that
        frame at prediction. Sound cannot tell a trial's grasp offset, which shifts the
        absolute CoP, so ``"delta"`` generalises across re-grasps. Needs
        ``audio_steps=(0,)`` (the frame at a later origin is not observed in a forecast).

    cv : int, cross-validation generator or None, default=None
        How the audio forecasts that ``weights="fit"`` fits the weights on are made, as
        ``cv`` of :class:`sklearn.ensemble.StackingRegressor`. None: the fitted audio
        forecaster's in-sample forecasts of the training windows (an audio model that
        fits its training data closely then earns too much weight). An int or a splitter
        (``KFold`` without shuffling keeps neighbouring windows of a trial together):
        out-of-fold forecasts of clones fitted on the other folds. An int is ``cv``
        contiguous blocks of windows (``KFold(cv)``), or, with ``fit``'s ``groups``, the
        most folds of whole groups (``GroupKFold`` with ``min(cv, n_groups)`` splits, as
        the ESNs hold out groups); a splitter gets the ``groups``.

    random_state : int, RandomState instance or None, default=None
        Seed of the default sub-estimators (given estimators are cloned unchanged).

    Attributes
    ----------
    estimators_ : list of estimators
        ``[tactile_estimator_, audio_estimator_]``.

    tactile_estimator_ : ESNRegressor
        The fitted tactile forecaster.

    audio_estimator_ : estimator
        The fitted audio forecaster.

    weights_ : ndarray of shape (n_audio_steps_, n_dims)
        Blend weights used by :meth:`predict`.

    n_audio_steps_ : int
        Steps covered by one audio forecast.

    dims_ : ndarray of int
        Blended tactile channels.

    audio_columns_ : ndarray of int
        Column of the audio forecast holding each channel of ``dims_``.

    n_features_in_ : int
        Tactile channels.

    audio_rate_, tactile_rate_ : float
        Sample rates of the training windows (Hz); predict requires the same.

    n_clip_ : int
        Audio samples per clip given to the audio forecaster.

    calibration_ : object or None
        The interval calibration of :meth:`predict_interval`: the forecasts of the
        training windows of each of the tactile estimator's ``cv`` contiguous blocks by a
        fusion fitted on the other blocks (clones of the sub-estimators with their
        chosen ``alpha_``, and ``weights_``), summarised as for
        :class:`~sktactile.esn.ESNRegressor`; ``cv`` more fits of the sub-estimators,
        without their searches. None with futures shorter than the tactile horizon, and
        offline with training clips that end at the origin.

    See Also
    --------
    sktactile.esn.ESNRegressor : The tactile forecaster.
    sktactile.esn.AudioESNForecaster : The audio forecaster.
    AudioTactileWindows : The multimodal input.

    Notes
    -----
    Timing and causality. Let the prediction origin be the last primer step ``t0`` and
    rollout index ``h`` the forecast of step ``t0 + 1 + h`` (``h = 0 .. horizon - 1``).
    An audio forecast taken at rollout step ``k`` (an entry of ``audio_steps``) is
    computed from the ``n_primer / tactile_rate`` seconds of audio (``X.n_clip``
    samples) that end ``k`` tactile steps after ``t0`` (:meth:`AudioTactileWindows.clips`)
    and covers rollout indices ``k .. k + n_audio_steps_ - 1`` with the weights
    ``weights_[0 .. n_audio_steps_ - 1]``; a later forecast overrides an earlier one where
    they overlap. With the default ``audio_steps=(0,)`` the only audio used is the 1.5 s
    recorded during the primer (audio up to ``t0``, never after), blended into the first
    10 forecast steps (10-100 ms ahead at 100 Hz); the correction then propagates through
    the remaining 290 steps by the feedback. :meth:`stream` is causal in the same way: at
    every update (each a new origin) the audio forecast is taken from the last
    ``n_clip`` samples received.

    Fitting: the tactile estimator is fitted on ``(X.tactile, y)``; the audio estimator on
    ``(X.clips(0), y)`` (the audio of each primer and the future after it); the weights
    on the training windows' in-sample forecasts (out-of-fold ones with ``cv``).
    ``fit(X, y, groups=...)`` passes the groups on to every fit that takes them (the
    tactile ESN, the audio forecaster or its Pipeline's final step, and their clones
    fitted on the folds of ``cv``), so that whatever is chosen by held-out error holds
    out whole groups.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import AudioESNForecaster, ESNRegressor
    >>> from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
    >>> from sktactile.preprocessing import MelSpectrogram
    >>> from sklearn.pipeline import make_pipeline
    >>> rng = np.random.RandomState(0)
    >>> t = np.arange(1200) / 100
    >>> trials = np.stack([np.c_[np.sin(2 * t + p), np.cos(3 * t + p)] for p in (0, 1)])
    >>> audio = rng.randn(2, 1200 * 20) * 0.1            # 2 kHz audio, 20 samples per step
    >>> w = make_audio_tactile_windows(trials, audio, audio_rate=2000, n_primer=100,
    ...                                horizon=50, stride=20)
    >>> fusion = WeightedFusion(
    ...     ESNRegressor(n_reservoir=40, horizon=50, strategy="recursive", random_state=0),
    ...     make_pipeline(MelSpectrogram(sample_rate=2000, n_mels=8),
    ...                   AudioESNForecaster(n_reservoir=20, horizon=5, random_state=0)),
    ...     dims=[0, 1])
    >>> fusion.fit(w.X, w.y).predict(w.X).shape
    (106, 50, 2)
    >>> fusion.weights_.shape
    (5, 2)
    """

    _parameter_constraints: dict = {
        "tactile_estimator": [HasMethods(["fit", "predict"]), None],
        "audio_estimator": [HasMethods(["fit", "predict"]), None],
        "weights": [None, StrOptions({"fit"}), "array-like"],
        "dims": ["array-like"],
        "audio_steps": ["array-like"],
        "offline": ["boolean"],
        "audio_target": [StrOptions({"absolute", "delta"})],
        "cv": [None, "cv_object"],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        tactile_estimator=None,
        audio_estimator=None,
        *,
        weights="fit",
        dims=(0, 1, 2),
        audio_steps=(0,),
        offline=False,
        audio_target="absolute",
        cv=None,
        random_state=None,
    ):
        self.tactile_estimator = tactile_estimator
        self.audio_estimator = audio_estimator
        self.weights = weights
        self.dims = dims
        self.audio_steps = audio_steps
        self.offline = offline
        self.audio_target = audio_target
        self.cv = cv
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = set_sequence_tags(super().__sklearn_tags__(), target_required=True)
        # X is an AudioTactileWindows container, never a 2-D array: scikit-learn's common
        # checks, which fit on arrays, do not apply (tests/test_fusion.py runs the API
        # checks and the equivalents of the others on containers)
        tags.input_tags.two_d_array = False
        return tags

    # ------------------------------------------------------------------ validation
    def _check_X(self, X, *, reset):
        if not isinstance(X, AudioTactileWindows):
            raise TypeError(
                f"{type(self).__name__} needs both modalities: X must be an "
                "AudioTactileWindows (aligned tactile primers and audio clips, see "
                "sktactile.fusion.make_audio_tactile_windows); got "
                f"{type(X).__name__}."
            )
        tactile = check_nd_array(X.tactile, input_name="X.tactile")
        if reset:
            self.n_features_in_ = tactile.shape[2]
            self.audio_rate_ = X.audio_rate
            self.tactile_rate_ = X.tactile_rate
            self.n_clip_ = X.n_clip
            return tactile
        if tactile.shape[2] != self.n_features_in_:
            raise ValueError(
                f"X has {tactile.shape[2]} tactile channels, but {type(self).__name__} was "
                f"fitted on {self.n_features_in_}."
            )
        if (X.audio_rate, X.tactile_rate, X.n_clip) != (
            self.audio_rate_, self.tactile_rate_, self.n_clip_
        ):
            raise ValueError(
                f"X has audio at {X.audio_rate:g} Hz, tactile at {X.tactile_rate:g} Hz and "
                f"clips of {X.n_clip} samples, but {type(self).__name__} was fitted with "
                f"{self.audio_rate_:g} Hz, {self.tactile_rate_:g} Hz and {self.n_clip_} "
                "samples; the audio forecaster needs the same sample rate and clip length."
            )
        return tactile

    def _check_steps(self):
        steps = np.sort(_int_indices(self.audio_steps, "audio_steps"))
        if steps.max() > 0 and not self.offline:
            raise ValueError(
                f"audio_steps={self.audio_steps!r} takes audio forecasts after the prediction "
                "origin, which read audio recorded after the time the model predicts from; "
                "set offline=True to evaluate so (offline only), or use audio_steps=(0,)."
            )
        if self.audio_target == "delta" and steps.max() > 0:
            raise ValueError(
                f'audio_target="delta" forecasts the change from the frame at the prediction '
                f"origin and needs audio_steps=(0,); got audio_steps={self.audio_steps!r}."
            )
        return steps

    def _sub_estimators(self, X):
        from sktactile.esn import AudioESNForecaster, ESNRegressor
        from sktactile.preprocessing import MelSpectrogram

        rng = check_random_state(self.random_state)
        tactile = self.tactile_estimator
        if tactile is None:
            tactile = ESNRegressor(
                n_reservoir=100, horizon=300, strategy="recursive",
                random_state=rng.randint(np.iinfo(np.int32).max),
            )
        elif not (
            isinstance(tactile, ESNRegressor)
            and tactile.horizon is not None
            and tactile.strategy == "recursive"
            and tactile.known_future is None
        ):
            raise ValueError(
                "tactile_estimator must be an ESNRegressor forecaster with a horizon and "
                "strategy='recursive' (the blend is fed back into its rollout) and no "
                f"known_future; got {tactile!r}."
            )
        audio = self.audio_estimator
        if audio is None:
            audio = Pipeline(
                [
                    ("mel", MelSpectrogram(sample_rate=X.audio_rate)),
                    (
                        "esn",
                        AudioESNForecaster(
                            channels=tuple(int(d) for d in np.atleast_1d(self.dims)),
                            random_state=rng.randint(np.iinfo(np.int32).max),
                        ),
                    ),
                ]
            )
        return clone(tactile), clone(audio)

    def _audio_columns(self, audio, n_out, C, dims):
        final = audio[-1] if isinstance(audio, Pipeline) else audio
        channels = getattr(final, "channels_", None)
        if channels is not None:
            pos = {int(c): k for k, c in enumerate(channels)}
            missing = [int(d) for d in dims if int(d) not in pos]
            if missing:
                raise ValueError(
                    f"The audio forecaster predicts channels {np.asarray(channels).tolist()}, "
                    f"which lack the blended dims {missing}; set its channels to include "
                    f"dims={dims.tolist()}."
                )
            return np.array([pos[int(d)] for d in dims], dtype=np.intp)
        if n_out == C:
            return dims.copy()
        if n_out == dims.size:
            return np.arange(dims.size)
        raise ValueError(
            f"The audio forecast has {n_out} channels: expected all {C} tactile channels or "
            f"the {dims.size} blended dims."
        )

    def _audio_forecast(self, clips, n):
        A = np.asarray(self.audio_estimator_.predict(clips), dtype=np.float64)
        if A.ndim != 3 or A.shape[0] != n:
            raise ValueError(
                "The audio forecaster must return (n_windows, n_steps, n_channels); got "
                f"shape {A.shape}."
            )
        return A

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=False)
    def fit(self, X, y, groups=None):
        """Fit the tactile and audio forecasters and the blend weights.

        Parameters
        ----------
        X : AudioTactileWindows
            Aligned tactile primers and audio clips.
        y : array-like of shape (n_windows, n_future, n_channels)
            Tactile futures after each primer (``n_future`` at least the audio
            forecaster's steps).
        groups : array-like of shape (n_windows,), default=None
            Group of each training window (the trial it was cut from). Passed on to the
            fits that take it (the tactile ESN's ``alpha="auto"``, the audio ESN's) and,
            with ``cv``, the out-of-fold audio forecasts hold out whole groups (see
            ``cv``): overlapping windows of one trial make a held-out window's fitted
            neighbours forecast it too well. In a search, route it with scikit-learn's
            metadata routing (``set_fit_request(groups=True)``).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        if y is None:
            raise ValueError(
                f"{type(self).__name__} requires y to be passed, but the target y is None: "
                "give the tactile futures (n_windows, n_future, n_channels)."
            )
        tactile = self._check_X(X, reset=True)
        n, _, C = tactile.shape
        y = check_nd_array(y, input_name="y")
        if y.ndim != 3 or y.shape[0] != n or y.shape[2] != C:
            raise ValueError(
                f"y must hold the tactile future after each primer, shape ({n}, n_future, "
                f"{C}); got {y.shape}."
            )
        dims = _int_indices(self.dims, "dims", high=C)
        steps = self._check_steps()
        if groups is not None:
            groups = np.asarray(groups)
            ridge.group_folds(groups, n, 2)  # one label per window, checked before any fit
        tactile_est, audio_est = self._sub_estimators(X)
        _fit_with_groups(tactile_est, tactile, y, groups)
        H = tactile_est.horizon
        if steps.max() >= H:
            raise ValueError(
                f"audio_steps={self.audio_steps!r} lie beyond the tactile horizon={H}."
            )
        # the audio forecaster's targets: the future, or its change from the last frame
        y_audio = y - tactile[:, -1:, :] if self.audio_target == "delta" else y
        _fit_with_groups(audio_est, X.clips(0), y_audio, groups)
        self.tactile_estimator_ = tactile_est
        self.audio_estimator_ = audio_est
        self.estimators_ = [tactile_est, audio_est]
        A = self._audio_forecast(X.clips(0), n)
        Ha = A.shape[1]
        self.audio_columns_ = self._audio_columns(audio_est, A.shape[2], C, dims)
        self.dims_ = dims
        self.n_audio_steps_ = Ha
        self._steps = steps
        if isinstance(self.weights, str):
            if y.shape[1] < Ha:
                raise ValueError(
                    f"Fitting the weights needs y with at least {Ha} future steps (the audio "
                    f"forecast's); got {y.shape[1]}."
                )
            if self.cv is not None:
                A = self._out_of_fold_audio(audio_est, X.clips(0), y_audio, groups)
            A_dims = A[:, :, self.audio_columns_] + self._audio_offset(tactile)
            self.weights_ = self._fit_weights(tactile, y, A_dims)
        elif self.weights is None:
            self.weights_ = np.zeros((Ha, dims.size))
        else:
            w = np.asarray(self.weights, dtype=np.float64)
            if w.size != Ha * dims.size:
                raise ValueError(
                    f"weights must have shape ({Ha}, {dims.size}) (audio steps x dims) or "
                    f"{Ha * dims.size} values flattened row-major; got shape {w.shape}."
                )
            if not np.all(np.isfinite(w)) or w.min() < 0 or w.max() > 1:
                raise ValueError(f"weights must lie in [0, 1]; got {w.ravel().tolist()}.")
            self.weights_ = w.reshape(Ha, dims.size).copy()
        self.calibration_ = (None if getattr(self, "_in_calibration", False)
                             or not conformal.calibrating()
                             else self._fold_calibration(X, y, groups))
        return self

    _calibration_requirement = (
        "it holds out folds of the training windows (the tactile estimator's cv "
        "contiguous blocks) with futures y of the tactile horizon; give more windows, or "
        "longer futures"
    )

    def _fold_calibration(self, X, y, groups=None):
        """Interval calibration from forecasts of held-out folds of the training windows.

        The tactile estimator's ``cv`` contiguous blocks of windows (whole groups with
        ``groups``) are held out in turn and forecast by a fusion fitted on the others:
        clones of the fitted sub-estimators with the ridge strengths they chose
        (``alpha_``, so no search is repeated) and the fitted blend weights
        ``weights_`` (fitted on every window: 3 x 10 numbers). None with futures
        shorter than the tactile horizon, fewer than two folds, or (offline) clips
        without the audio of the later ``audio_steps``.
        """
        from sklearn.model_selection import KFold

        from sktactile.utils._conformal import ConformalCalibration

        tactile = self.tactile_estimator_
        n, H = len(X), tactile.horizon
        if y.shape[1] < H:
            return None
        try:  # offline audio steps read audio after the origin: the clips must hold it
            X.clips(int(self._steps.max()))
        except ValueError:
            return None
        folds = ridge.group_folds(groups, n, tactile.cv)  # whole groups: the ESNs' rule
        if folds is not None:
            splits = ridge.fold_splits(folds)
        elif n > 1:
            splits = list(KFold(n_splits=min(tactile.cv, n)).split(np.zeros(n)))
        else:
            return None
        template = clone(self).set_params(
            tactile_estimator=clone(tactile).set_params(alpha=float(np.max(tactile.alpha_))),
            audio_estimator=_with_chosen_alpha(self.audio_estimator_),
            weights=self.weights_.copy(), cv=None,
        )
        residuals = np.empty((n, H, self.n_features_in_))
        for train, test in splits:
            part = clone(template)
            part._in_calibration = True
            part.fit(X[train], y[train])
            residuals[test] = y[test][:, :H] - part.predict(X[test])
        return ConformalCalibration.from_residuals(residuals)

    def _audio_offset(self, tactile):
        """What is added to the audio forecast of the blended dims: (n, 1, n_dims)."""
        if self.audio_target == "delta":
            return tactile[:, -1:, self.dims_]
        return np.zeros((1, 1, self.dims_.size))

    def _out_of_fold_audio(self, audio_est, clips, y, groups=None):
        """Audio forecasts of each training window by a clone not fitted on its fold."""
        from sklearn.model_selection import check_cv

        folds = (ridge.group_folds(groups, clips.shape[0], self.cv)
                 if isinstance(self.cv, Integral) else None)
        if folds is not None:  # an int cv with groups: whole groups, the ESNs' rule
            splits = ridge.fold_splits(folds)
        else:
            splits = check_cv(self.cv).split(clips, y, groups)
        A = None
        for train, test in splits:
            est = _fit_with_groups(clone(audio_est), clips[train], y[train],
                                   None if groups is None else groups[train])
            part = np.asarray(est.predict(clips[test]))
            if A is None:
                A = np.empty((clips.shape[0],) + part.shape[1:])
            A[test] = part
        return A

    def _fit_weights(self, tactile, y, A):
        """Greedy least squares per step and dim through the blended rollout.

        Step by step, the weight of step ``h`` is the least-squares blend of the tactile
        ESN's readout at ``h`` (with the steps before it already blended and fed back) and
        the audio forecast, clipped to ``[0, 1]``; the rollouts are the ESN's own
        (:meth:`ESNRegressor.rollout <sktactile.esn.ESNRegressor.rollout>`, from the
        states after the primers, run once).
        """
        est = self.tactile_estimator_
        scale = est.scale_
        dims = self.dims_
        Ha = A.shape[1]
        x = est.final_states(tactile)
        n, C = tactile.shape[0], tactile.shape[2]
        Y = y[:, :Ha][:, :, dims]
        targets = np.zeros((n, Ha, C))
        targets[:, :, dims] = A
        blend = np.zeros((Ha, C))
        for h in range(Ha):
            # step h unblended (its weight is still 0), the steps before it blended
            yh = est.rollout(tactile, h + 1, blend=targets[:, : h + 1],
                             blend_weights=blend[: h + 1], initial_states=x)[:, h, dims]
            # least squares in the standardised units, as the readout was fitted
            gap = (targets[:, h, dims] - yh) / scale[dims]
            num = np.sum((Y[:, h] - yh) / scale[dims] * gap, axis=0)
            den = np.sum(gap * gap, axis=0)
            ok = den > 1e-12 * max(1.0, float(den.max()))
            blend[h, dims] = np.clip(np.where(ok, num / np.where(ok, den, 1.0), 0.0), 0, 1)
        return blend[:, dims]

    # ------------------------------------------------------------------ predict
    def _blend_plan(self, X, n, H):
        """Audio targets (tactile channel space, its units) and weights per step."""
        C = self.n_features_in_
        Ha = self.n_audio_steps_
        Hb = min(int(self._steps.max()) + Ha, H)
        targets = np.zeros((n, Hb, C))
        weights = np.zeros((Hb, C))
        dims, cols = self.dims_, self.audio_columns_
        for k in self._steps.tolist():
            A = self._audio_forecast(X.clips(k), n)
            if A.shape[1] != Ha:
                raise ValueError(
                    f"The audio forecaster returned {A.shape[1]} steps, {Ha} at fit time."
                )
            m = min(Ha, Hb - k)
            A_d = A[:, :m][:, :, cols] + self._audio_offset(X.tactile)
            for j, d in enumerate(dims):
                targets[:, k : k + m, d] = A_d[:, :, j]
                weights[k : k + m, d] = self.weights_[:m, j]
        return targets, weights

    def predict(self, X):
        """Forecast the tactile future of each window with the audio forecasts blended in.

        Parameters
        ----------
        X : AudioTactileWindows
            Tactile primers and their audio.

        Returns
        -------
        y_pred : ndarray of shape (n_windows, horizon, n_channels)
            Tactile forecast (the tactile estimator's horizon), in the original units.
        """
        check_is_fitted(self)
        tactile = self._check_X(X, reset=False)
        est = self.tactile_estimator_
        H = est.horizon
        n = tactile.shape[0]
        targets, weights = self._blend_plan(X, n, H)
        return est.rollout(tactile, H, blend=targets, blend_weights=weights)

    # ------------------------------------------------------------------ streaming
    def stream(self, *, coverage=0.9, adaptation_rate=0.0, n_warmup=0):
        """Return a real-time driver: ``update(frame, audio)`` -> fused forecast.

        Parameters
        ----------
        coverage : float, default=0.9
            Coverage of the intervals that ``update(frame, audio,
            return_interval=True)`` returns with each forecast (those of
            :meth:`predict_interval` without adaptation).
        adaptation_rate : float, default=0.0
            Step of the adaptive conformal inference of the intervals, as in
            :meth:`sktactile.esn.ESNRegressor.stream`; 0: no adaptation.
        n_warmup : int, default=0
            Frames after a reset whose forecasts do not adapt the intervals.

        Returns
        -------
        stream : FusionStream
            See :class:`FusionStream`. Only the causal model (``audio_steps=(0,)``) can
            stream.
        """
        check_is_fitted(self)
        if self._steps.tolist() != [0]:
            raise ValueError(
                f"audio_steps={self.audio_steps!r} uses audio recorded after the prediction "
                "origin (offline evaluation); a stream can only use audio_steps=(0,)."
            )
        from sktactile.utils._conformal import check_stream_intervals

        intervals = check_stream_intervals(getattr(self, "calibration_", None),
                                           self.tactile_estimator_.horizon, coverage,
                                           adaptation_rate, n_warmup)
        return FusionStream(self, intervals=intervals)


def _with_chosen_alpha(estimator):
    """An unfitted clone of a fitted estimator (or Pipeline) whose final step chose its
    ridge strength (``alpha="auto"``, ``alpha_``): with that ``alpha`` fixed."""
    final = estimator[-1] if isinstance(estimator, Pipeline) else estimator
    copy = clone(estimator)
    chosen = getattr(final, "alpha_", None)
    if getattr(final, "alpha", None) == "auto" and np.ndim(chosen) == 0 and chosen is not None:
        name = f"{estimator.steps[-1][0]}__alpha" if isinstance(estimator, Pipeline) else "alpha"
        copy.set_params(**{name: float(chosen)})
    return copy


class FusionStream:
    """Real-time driver of a fitted :class:`WeightedFusion` (see :meth:`WeightedFusion.stream`).

    Each :meth:`update` receives one tactile frame and the audio samples recorded since
    the previous update, advances the tactile reservoir by the frame, takes an audio
    forecast from the last ``n_clip_`` audio samples (the primer's duration, ending now:
    causal) and returns the blended rollout from there. Until ``n_clip_`` samples have
    arrived there is no audio forecast and the forecast is the tactile one. When the audio
    forecaster is a Pipeline ``MelSpectrogram -> AudioESNForecaster``, Mel frames are
    computed incrementally (one new frame per update when the Mel hop is a multiple of the
    audio samples per update) and the audio reservoir is re-run over the clip's frames;
    otherwise the audio forecaster's ``predict`` runs on the clip.

    After the frames and audio of a window, the forecast equals
    ``WeightedFusion.predict`` on that window (up to float rounding of the Mel spectra).

    Parameters
    ----------
    fusion : WeightedFusion
        A fitted fusion.
    intervals : object, default=None
        The intervals of the forecasts (made by :meth:`WeightedFusion.stream`).

    Attributes
    ----------
    n_seen : int
        Tactile frames received since creation or the last :meth:`reset`.
    horizon : int
        Steps of each forecast.
    miscoverage : ndarray of shape (horizon,) or None
        The miscoverage level of each lead time of the intervals (``1 - coverage``, or
        adapted online); None without intervals.
    """

    def __init__(self, fusion, intervals=None):
        self._intervals = intervals
        from sktactile.esn import AudioESNForecaster
        from sktactile.preprocessing import MelSpectrogram

        est = fusion.tactile_estimator_
        self._fusion = fusion
        # the tactile side is the ESN's own stream; the blend enters through its rollout
        self._tactile = est.stream()
        self._n_features = est.n_features_in_
        self.horizon = est.horizon
        self._n_clip = fusion.n_clip_
        audio = fusion.audio_estimator_
        self._esn = self._mel_model = None
        if (
            isinstance(audio, Pipeline)
            and len(audio.steps) == 2
            and isinstance(audio[0], MelSpectrogram)
            and isinstance(audio[-1], AudioESNForecaster)
            and not audio[0].flatten
        ):
            self._mel_model, self._esn = audio[0], audio[-1]
        C = self._n_features
        self._targets = np.zeros((fusion.n_audio_steps_, C))
        self._weights = np.zeros_like(self._targets)
        self._weights[:, fusion.dims_] = fusion.weights_
        self.reset()

    def reset(self):
        """Forget every frame and sample: zero state, empty audio buffer."""
        self._tactile.reset()
        self._buffer = np.zeros(0)
        self._n_samples = 0
        self.n_seen = 0
        self._mel = (
            self._mel_model.stream() if self._esn is not None else None
        )
        if self._intervals is not None:
            self._intervals.reset()
        return self

    @property
    def miscoverage(self):
        """The miscoverage level of each lead time, shape (horizon,); None without."""
        return None if self._intervals is None else self._intervals.miscoverage.copy()

    def update(self, frame, audio, *, return_interval=False):
        """Advance by one tactile frame and its audio; return the fused forecast.

        Parameters
        ----------
        frame : array-like of shape (n_channels,)
            The newest tactile frame.
        audio : array-like of shape (n_new_samples,)
            Audio samples recorded since the previous update (e.g. 160 at 16 kHz and
            100 Hz).
        return_interval : bool, default=False
            Also return the forecast's interval (see :meth:`WeightedFusion.stream`).

        Returns
        -------
        forecast : ndarray of shape (horizon, n_channels)
            In the tactile units.
        interval : ndarray of shape (horizon, n_channels, 2)
            Lower and upper bounds (only with ``return_interval=True``).
        """
        if return_interval and self._intervals is None:
            raise ValueError(
                "This stream has no interval calibration: the fusion has none "
                f"({self._fusion._calibration_requirement})."
            )
        frame, forecast = self._update(frame, audio)
        intervals = self._intervals
        if intervals is None:
            return forecast
        measured = frame if intervals.adaptation_rate > 0 else None
        interval = intervals.step(measured, forecast, self.n_seen > intervals.n_warmup,
                                  return_interval)
        return (forecast, interval) if return_interval else forecast

    def _update(self, frame, audio):
        """Check and feed one frame and its audio: the frame (checked) and the forecast."""
        frame_raw = np.asarray(frame, dtype=np.float64)
        if frame_raw.shape != (self._n_features,) or not np.all(np.isfinite(frame_raw)):
            raise ValueError(
                f"frame must be a finite array of shape ({self._n_features},); got shape "
                f"{frame_raw.shape}."
            )
        a = np.asarray(audio, dtype=np.float64)
        if a.ndim != 1 or not np.all(np.isfinite(a)):
            raise ValueError(
                f"audio must be a finite 1-D array of the new samples; got shape {a.shape}."
            )
        if a.size:
            self._n_samples += a.size
            if self._mel is not None:  # the Mel stream keeps the clip
                self._mel.append(a)
            else:
                self._buffer = np.concatenate([self._buffer, a])[-self._n_clip :]
        m = min(self._targets.shape[0], self.horizon)
        if self._n_samples < self._n_clip:  # no clip yet: the tactile forecast alone
            out = self._tactile.update(frame_raw)
        else:
            f = self._fusion
            A = self._audio_forecast()
            A_d = A[:, f.audio_columns_]
            if f.audio_target == "delta":
                A_d = A_d + frame_raw[f.dims_]
            self._targets[:, f.dims_] = A_d
            out = self._tactile.update(frame_raw, blend=self._targets[:m],
                                       blend_weights=self._weights[:m])
        self.n_seen += 1
        return frame_raw, out

    def _audio_forecast(self):
        if self._mel is not None:
            frames = self._mel.frames()
            return self._esn.predict(frames[None])[0]
        return np.asarray(self._fusion.audio_estimator_.predict(self._buffer[None]))[0]
