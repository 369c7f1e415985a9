"""Mel spectrogram frames of raw audio clips, through librosa."""

import numbers

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_array, check_is_fitted, validate_data

from sktactile.utils import import_optional_dependency
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context

_AMIN = 1e-10  # floor of the power before taking logs (librosa's default amin)


class MelSpectrogram(VersionedStateMixin, TransformerMixin, BaseEstimator):
    """Raw audio clips to sequences of Mel-band frames.

    Each clip ``(n_samples,)`` is cut into windows of ``window_length`` seconds that overlap
    by the fraction ``overlap``; the power spectrum of each window is pooled into ``n_mels``
    Mel bands with librosa's filter bank (``librosa.feature.melspectrogram``, no padding:
    ``center=False``). The result is a sequence of frames per clip, the input of
    :class:`sktactile.esn.AudioESNForecaster`.

    Parameters
    ----------
    sample_rate : float, default=None
        Sample rate of the audio in Hz (the paper records at 16000 Hz). Required: ``fit``
        raises if it is not given; the audio is never resampled.
    window_length : float, default=0.1
        Window length in seconds (paper: 0.1 s; its PSO searches 0.1-0.9 x 1.5 s). The FFT
        size is ``round(window_length * sample_rate)`` samples.
    overlap : float in [0, 1), default=0.5
        Fraction of a window shared with the next one; the hop is
        ``max(1, round(n_fft * (1 - overlap)))`` samples.
    n_mels : int, default=32
        Number of Mel bands (paper: 32, in 4 groups of 8).
    fmin : float, default=0.0
        Lowest band edge (Hz).
    fmax : float, default=None
        Highest band edge (Hz); ``None``: ``sample_rate / 2``.
    scale : {"db", "log", "power"}, default="db"
        ``"db"``: ``10 log10(max(power, 1e-10))`` (``librosa.power_to_db`` with ``ref=1``,
        no ``top_db`` clipping, so each clip is scaled on its own and alike);
        ``"log"``: natural log of the same; ``"power"``: the Mel power itself.
    n_frames : int, default=None
        Keep the last ``n_frames`` frames of each clip (the most recent audio); ``None``:
        all frames. A clip that gives fewer frames raises a ``ValueError``.
    flatten : bool, default=False
        Return ``(n_clips, n_frames * n_mels)`` (frame-major) instead of
        ``(n_clips, n_frames, n_mels)``, for estimators that need 2-D features.

    Attributes
    ----------
    n_fft_ : int
        Window (FFT) length in samples.
    hop_length_ : int
        Hop between windows in samples.
    n_frames_out_ : int
        Frames per clip in the output.
    band_edges_hz_ : ndarray of shape (n_mels + 2,)
        Mel band edges: band ``k`` rises from ``band_edges_hz_[k]``, peaks at
        ``band_edges_hz_[k + 1]`` and falls to zero at ``band_edges_hz_[k + 2]``.
    n_features_in_ : int
        Samples per clip seen in ``fit``.

    Notes
    -----
    The 3-D output is the library's convention for sequences ``(n_clips, n_frames,
    n_mels)``; scikit-learn's common checks assume 2-D output, which ``flatten=True`` gives.
    Clips in one call must all have the ``n_features_in_`` samples seen in ``fit``.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.preprocessing import MelSpectrogram
    >>> t = np.arange(24000) / 16000
    >>> clips = np.sin(2 * np.pi * 1000 * t)[None, :]  # 1.5 s of a 1 kHz tone
    >>> mel = MelSpectrogram(sample_rate=16000, window_length=0.1, overlap=0.5)
    >>> frames = mel.fit_transform(clips)
    >>> frames.shape  # 1 + (24000 - 1600) // 800 frames of 32 bands
    (1, 29, 32)
    >>> band = int(frames[0].mean(axis=0).argmax())
    >>> bool(mel.band_edges_hz_[band] < 1000 < mel.band_edges_hz_[band + 2])
    True
    """

    _parameter_constraints = {
        "sample_rate": [Interval(numbers.Real, 0, None, closed="neither"), None],
        "window_length": [Interval(numbers.Real, 0, None, closed="neither")],
        "overlap": [Interval(numbers.Real, 0, 1, closed="left")],
        "n_mels": [Interval(numbers.Integral, 1, None, closed="left")],
        "fmin": [Interval(numbers.Real, 0, None, closed="left")],
        "fmax": [Interval(numbers.Real, 0, None, closed="neither"), None],
        "scale": [StrOptions({"db", "log", "power"})],
        "n_frames": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "flatten": ["boolean"],
    }

    def __init__(
        self,
        sample_rate=None,
        *,
        window_length=0.1,
        overlap=0.5,
        n_mels=32,
        fmin=0.0,
        fmax=None,
        scale="db",
        n_frames=None,
        flatten=False,
    ):
        self.sample_rate = sample_rate
        self.window_length = window_length
        self.overlap = overlap
        self.n_mels = n_mels
        self.fmin = fmin
        self.fmax = fmax
        self.scale = scale
        self.n_frames = n_frames
        self.flatten = flatten

    def _validate_audio(self, X, reset):
        X = check_array(X, ensure_2d=False, dtype=[np.float64, np.float32], input_name="X")
        if X.ndim != 2:
            raise ValueError(
                f"Expected 2-D audio (n_clips, n_samples), got {X.ndim}-D with shape {X.shape}. "
                "Reshape your data with X.reshape(1, -1) for a single clip."
            )
        return validate_data(self, X, reset=reset, dtype=[np.float64, np.float32])

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check the sample rate and the clip length, and build the band edges.

        Parameters
        ----------
        X : array-like of shape (n_clips, n_samples)
            Raw audio clips.
        y : None
            Ignored.

        Returns
        -------
        self : MelSpectrogram
            The fitted transformer.
        """
        if self.sample_rate is None:
            raise ValueError(
                "MelSpectrogram needs the audio sample rate: pass sample_rate in Hz (e.g. "
                "MelSpectrogram(sample_rate=16000)); audio is never resampled or assumed."
            )
        X = self._validate_audio(X, reset=True)
        librosa = import_optional_dependency("librosa", purpose="Mel spectrograms")
        sr = float(self.sample_rate)
        nyquist = sr / 2
        fmax = nyquist if self.fmax is None else float(self.fmax)
        if fmax > nyquist:
            raise ValueError(f"fmax={fmax} Hz is above the Nyquist frequency {nyquist} Hz.")
        if self.fmin >= fmax:
            raise ValueError(f"fmin={self.fmin} Hz must be below fmax={fmax} Hz.")
        n_fft = int(round(self.window_length * sr))
        if n_fft < 2:
            raise ValueError(
                f"window_length={self.window_length} s at sample_rate={sr} Hz is {n_fft} "
                "sample(s): a window needs at least 2 samples."
            )
        hop = max(1, int(round(n_fft * (1 - self.overlap))))
        n_samples = X.shape[1]
        if n_samples < n_fft:
            raise ValueError(
                f"Audio clips of {n_samples} samples (n_features = {n_samples}, "
                f"{n_samples / sr:.4g} s) are shorter than "
                f"one window of {n_fft} samples (window_length={self.window_length} s at "
                f"{sr} Hz)."
            )
        n_natural = 1 + (n_samples - n_fft) // hop
        if self.n_frames is not None and self.n_frames > n_natural:
            raise ValueError(
                f"Clips of {n_samples} samples give {n_natural} frame(s) with n_fft={n_fft} "
                f"and hop={hop}, fewer than n_frames={self.n_frames}."
            )
        self.n_fft_ = n_fft
        self.hop_length_ = hop
        self.n_frames_out_ = n_natural if self.n_frames is None else int(self.n_frames)
        self.band_edges_hz_ = librosa.mel_frequencies(
            n_mels=self.n_mels + 2, fmin=self.fmin, fmax=fmax
        )
        self._fmax = fmax
        return self

    def transform(self, X):
        """Mel frames of each clip.

        Parameters
        ----------
        X : array-like of shape (n_clips, n_samples)
            Raw audio clips with the ``n_features_in_`` samples seen in ``fit``.

        Returns
        -------
        frames : ndarray of shape (n_clips, n_frames_out_, n_mels)
            Or ``(n_clips, n_frames_out_ * n_mels)`` with ``flatten=True``; same float
            dtype as ``X`` (float32 or float64).
        """
        check_is_fitted(self)
        X = self._validate_audio(X, reset=False)
        librosa = import_optional_dependency("librosa", purpose="Mel spectrograms")
        start = 1 + (X.shape[1] - self.n_fft_) // self.hop_length_ - self.n_frames_out_
        # drop the leading samples that belong to no kept frame
        X = X[:, start * self.hop_length_ :]
        S = librosa.feature.melspectrogram(
            y=X,
            sr=float(self.sample_rate),
            n_fft=self.n_fft_,
            hop_length=self.hop_length_,
            center=False,
            power=2.0,
            n_mels=self.n_mels,
            fmin=self.fmin,
            fmax=self._fmax,
        )  # (n_clips, n_mels, n_frames)
        if self.scale == "db":
            S = librosa.power_to_db(S, ref=1.0, amin=_AMIN, top_db=None)
        elif self.scale == "log":
            S = np.log(np.maximum(S, _AMIN))
        out = np.ascontiguousarray(np.swapaxes(S, 1, 2)).astype(X.dtype, copy=False)
        if self.flatten:
            out = out.reshape(out.shape[0], -1)
        return out

    def stream(self):
        """Return the sample-by-sample form of :meth:`transform`, for real-time use.

        ``update(samples)`` appends the audio samples recorded since the last update to
        a clip of the ``n_features_in_`` samples seen in ``fit`` (silence before the
        first sample) and returns that clip's Mel frames, as :meth:`transform` gives
        them (to float rounding). A frame shared by successive clips is computed once:
        with a hop that is a multiple of the samples per update, each update computes
        one new frame. What a fitted :class:`sktactile.pipeline.Pipeline` runs for this
        step in its ``stream()`` (``MelSpectrogram -> AudioESNForecaster``: a live audio
        forecast), and what :class:`~sktactile.fusion.FusionStream` runs on its audio.

        Returns
        -------
        stream : MelStream
            ``update(samples) -> (n_frames_out_, n_mels)``, ``reset()``.
        """
        check_is_fitted(self)
        return MelStream(self)

    def get_feature_names_out(self, input_features=None):
        """Get the names of the output features.

        Parameters
        ----------
        input_features : array-like of str, default=None
            Ignored (the names derive from ``n_mels`` and the frames).

        Returns
        -------
        feature_names_out : ndarray of str
            ``mel0 .. mel{n_mels-1}`` (the last axis), or ``frame{t}_mel{k}`` with
            ``flatten=True``.
        """
        check_is_fitted(self)
        bands = [f"mel{k}" for k in range(self.n_mels)]
        if not self.flatten:
            return np.asarray(bands, dtype=object)
        return np.asarray(
            [f"frame{t}_{b}" for t in range(self.n_frames_out_) for b in bands], dtype=object
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.transformer_tags.preserves_dtype = ["float64", "float32"]
        return tags


class MelStream:
    """The clip of the last audio samples and its Mel frames, each computed once.

    A :class:`MelSpectrogram`'s ``stream()``. Reproduces :meth:`MelSpectrogram.transform` (periodic Hann window, no centring, power
    spectrum, librosa's Mel filter bank, then dB / log / power) on frames at absolute
    sample positions, so a frame that successive clips share is computed once.

    Parameters
    ----------
    mel : MelSpectrogram
        A fitted transformer (its clip length is its ``n_features_in_``).

    Attributes
    ----------
    n_seen : int
        Audio samples received since the last :meth:`reset`.
    """

    def __init__(self, mel):
        import scipy.signal

        librosa = import_optional_dependency("librosa", purpose="Mel spectrograms")
        sr = float(mel.sample_rate)
        self.n_fft = mel.n_fft_
        self.hop = mel.hop_length_
        self.n_frames = mel.n_frames_out_
        self.scale = mel.scale
        self.flatten = mel.flatten
        self.basis = librosa.filters.mel(
            sr=sr, n_fft=self.n_fft, n_mels=mel.n_mels, fmin=mel.fmin, fmax=mel._fmax
        ).astype(np.float64)
        self.window = scipy.signal.get_window("hann", self.n_fft, fftbins=True)
        self.clip_length = int(mel.n_features_in_)
        self.first = 1 + (self.clip_length - self.n_fft) // self.hop - self.n_frames
        self.reset()

    def reset(self):
        """Forget every sample: the clip is silence again."""
        self._buffer = np.zeros(self.clip_length)
        self._cache = {}
        self.n_seen = 0

    def update(self, samples):
        """Append the new samples; return the Mel frames of the clip that ends with them.

        Parameters
        ----------
        samples : array-like of shape (n_new_samples,)
            Audio recorded since the previous update (e.g. 160 at 16 kHz and 100 Hz).

        Returns
        -------
        frames : ndarray of shape (n_frames_out_, n_mels)
            Or ``(n_frames_out_ * n_mels,)`` with ``flatten=True``.
        """
        self.append(samples)
        return self.frames()

    def append(self, samples):
        """Append the new samples to the clip (no frame computed: see :meth:`frames`).

        Parameters
        ----------
        samples : array-like of shape (n_new_samples,)
            Audio recorded since the previous call.
        """
        a = np.asarray(samples, dtype=np.float64)
        if a.ndim != 1 or not np.all(np.isfinite(a)):
            raise ValueError(
                f"samples must be a finite 1-D array of the new audio samples; got shape "
                f"{a.shape}."
            )
        if a.size:
            self._buffer = np.concatenate([self._buffer, a])[-self.clip_length :]
            self.n_seen += a.size

    def frames(self):
        """The Mel frames of the current clip (the last ``clip_length`` samples)."""
        end = self.n_seen
        start = end - self.clip_length
        out = np.empty((self.n_frames, self.basis.shape[0]))
        for k in range(self.n_frames):
            p = start + (self.first + k) * self.hop
            frame = self._cache.get(p)
            if frame is None:
                seg = self._buffer[p - start : p - start + self.n_fft]
                spec = np.fft.rfft(self.window * seg)
                frame = self.basis @ (spec.real**2 + spec.imag**2)
                if self.scale == "db":
                    frame = 10.0 * np.log10(np.maximum(frame, _AMIN))
                elif self.scale == "log":
                    frame = np.log(np.maximum(frame, _AMIN))
                if p >= 0:  # a frame of silence before the start is not kept
                    self._cache[p] = frame
            out[k] = frame
        for p in [p for p in self._cache if p < start]:
            del self._cache[p]
        return out.reshape(-1) if self.flatten else out
