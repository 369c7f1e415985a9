"""Sequence-level ESNs: one label (ESNClassifier) or one value (ESNSequenceRegressor) each.

The reservoir runs over each sequence from a zero state; a summary of its states (the
last state, the mean state, both, or the reservoir model space of Bianchi et al., 2020:
the coefficients of a ridge model of each sequence's own state dynamics) and of the
inputs is the feature vector of the sequence, and a linear readout maps it to a label or
a value.
"""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import ClassifierMixin, RegressorMixin
from sklearn.preprocessing import LabelEncoder
from sklearn.utils import check_array
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d, validate_data

from sktactile.esn import _reservoir as reservoir
from sktactile.esn._base import _BaseESN, fold_members
from sktactile.utils import _ridge as ridge
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context
from sktactile.utils._validation import check_3d_input

# Warn when a batch has this many times more channels than steps: the likely transpose of
# the (n_sequences, n_channels, n_steps) layout of aeon / sktime.
_TRANSPOSE_RATIO = 4
# summary="model_space": principal axes kept by default (at most n_reservoir), and the
# most state values (n_sequences * n_steps * n_reservoir) kept between fit's two uses
# (the axes, then the features) instead of running the reservoir twice: 256 MiB.
_N_COMPONENTS = 20
_KEEP_STATES = 2**25


def _require_y(estimator, y):
    if y is None:
        raise ValueError(
            f"{type(estimator).__name__} requires y to be passed, but the target y is None: "
            "give one target per sequence."
        )


class _SequenceSummaryESN(_BaseESN):
    """Shared parameters, validation and summary features of the sequence-level ESNs."""

    _parameter_constraints: dict = {
        **_BaseESN._parameter_constraints,
        "time_constants": [None, "array-like"],
        "n_warmup": [Interval(Integral, 0, None, closed="left")],
        "summary": [StrOptions({"last", "mean", "last+mean", "model_space"})],
        "n_components": [None, Interval(Integral, 1, None, closed="left")],
        "model_space_alpha": [Interval(Real, 0, None, closed="neither")],
        "forgetting_factor": [Interval(Real, 0, 1, closed="right")],
    }

    def __init__(self, n_reservoir=100, *, spectral_radius=0.9, input_scaling=1.0,
                 bias_scaling=1.0, leak_rate=1.0, time_constants=None, connectivity=0.1,
                 alpha="auto", alphas=None, cv=5, n_warmup=0, summary="mean",
                 n_components=None, model_space_alpha=1.0, forgetting_factor=1.0,
                 standardize=True, random_state=None):
        self.forgetting_factor = forgetting_factor
        self.n_reservoir = n_reservoir
        self.spectral_radius = spectral_radius
        self.input_scaling = input_scaling
        self.bias_scaling = bias_scaling
        self.leak_rate = leak_rate
        self.time_constants = time_constants
        self.connectivity = connectivity
        self.alpha = alpha
        self.alphas = alphas
        self.cv = cv
        self.n_warmup = n_warmup
        self.summary = summary
        self.n_components = n_components
        self.model_space_alpha = model_space_alpha
        self.standardize = standardize
        self.random_state = random_state

    def _readout_factors(self):
        # one readout to the targets, never factored
        return self.readout_, None, None

    def _validate_sequences(self, X, *, reset):
        """3-D (n, T, C) sequences, or 2-D (n, C) read as sequences of one step."""
        ndim = getattr(X if hasattr(X, "ndim") else np.asarray(X), "ndim", 2)
        if ndim == 3:
            X3 = check_3d_input(self, X, reset=reset,
                                empty_message="sequences need at least one step and one channel")
            n, T, C = X3.shape
            if reset and C >= _TRANSPOSE_RATIO * T and T > 1:
                warnings.warn(
                    f"X has shape {X3.shape}: {C} channels of {T} steps each. sktactile reads "
                    "(n_sequences, n_steps, n_channels); arrays of aeon or sktime are "
                    "(n_sequences, n_channels, n_steps): pass X.transpose(0, 2, 1) if so.",
                    UserWarning,
                    stacklevel=3,
                )
            return X3
        if ndim > 3:
            raise ValueError(
                f"X must be 3-D (n_sequences, n_steps, n_channels) or 2-D (n_sequences, "
                f"n_channels) sequences of one step; got {ndim} dimensions."
            )
        return validate_data(self, X, reset=reset, dtype=np.float64)[:, None, :]

    def _setup(self, X3):
        """Draw the reservoir and fit the standardisation (and the model space's axes).

        Returns the training states when ``summary="model_space"`` computed them and they
        fit in memory (else None), for :meth:`_features` to reuse.
        """
        C = X3.shape[2]
        if self.summary == "model_space":
            self._check_model_space(X3)
        self._draw_reservoir(C, self._rng(), self._check_time_constants())
        self._fit_standardizer(X3.reshape(-1, C))
        if self.summary == "model_space":
            return self._fit_state_components(self._standardize(X3))
        # a refit with another summary drops the axes of an earlier one
        for name in ("components_", "states_mean_", "explained_variance_"):
            self.__dict__.pop(name, None)
        return None

    def _n_components(self):
        return min(_N_COMPONENTS, self.n_reservoir) if self.n_components is None \
            else self.n_components

    def _check_model_space(self, X3):
        """Errors of ``summary="model_space"``, before any work."""
        if self.n_components is not None and self.n_components > self.n_reservoir:
            raise ValueError(
                f"n_components={self.n_components} must be <= n_reservoir="
                f"{self.n_reservoir} (the model space reduces the states to n_components)."
            )
        self._check_transitions(X3)

    def _check_transitions(self, X3):
        if self.summary == "model_space" and X3.shape[1] - self._n_skip(X3.shape[1]) < 2:
            raise ValueError(
                f'summary="model_space" fits a model of each sequence\'s state transitions: '
                f"it needs sequences of at least 2 steps after n_warmup={self.n_warmup}; got "
                f"{X3.shape[1]} steps. For sequences of one step (2-D X), use "
                f'summary="mean" or "last".'
            )

    def _n_skip(self, T):
        return min(self.n_warmup, T - 1)

    def _state_chunks(self, U):
        """Batches of (n, T, N) teacher-forced states of U (from zero), in order."""
        n, T, _ = U.shape
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        per_chunk = max(1, reservoir._CHUNK_ROWS // T)
        for s in range(0, n, per_chunk):
            yield reservoir.run_states_numpy(U[s : s + per_chunk], W, W_in, b, leak)

    def _fit_state_components(self, U):
        """Principal axes of the training states (after ``n_warmup``): ``components_``.

        Returns the states' batches when they take at most ``_KEEP_STATES`` values, else
        None (they are then computed again for the features).
        """
        w = self._n_skip(U.shape[1])
        N = self.n_reservoir
        keep = U.shape[0] * U.shape[1] * N <= _KEEP_STATES
        kept = []
        total, scatter, count = np.zeros(N), np.zeros((N, N)), 0
        for states in self._state_chunks(U):
            flat = states[:, w:].reshape(-1, N)
            total += flat.sum(axis=0)
            scatter += flat.T @ flat
            count += flat.shape[0]
            if keep:
                kept.append(states)
        self.states_mean_ = total / count
        cov = (scatter - count * np.outer(self.states_mean_, self.states_mean_)) / max(1, count - 1)
        eigval, eigvec = np.linalg.eigh(cov)
        n_components = self._n_components()
        axes = eigvec[:, ::-1][:, :n_components].T
        # deterministic signs, as scikit-learn's svd_flip: largest loading positive
        signs = np.sign(axes[np.arange(axes.shape[0]), np.argmax(np.abs(axes), axis=1)])
        self.components_ = axes * np.where(signs == 0, 1.0, signs)[:, None]
        self.explained_variance_ = np.clip(eigval[::-1][:n_components], 0.0, None)
        return kept if keep else None

    def _model_space(self, states):
        """Ridge model ``z[t+1] ~ [1, z[t]]`` of each sequence's reduced states, flattened."""
        w = self._n_skip(states.shape[1])
        Z = (states[:, w:] - self.states_mean_) @ self.components_.T
        n, _, D = Z.shape
        A = np.concatenate([np.ones(Z[:, :-1].shape[:2] + (1,)), Z[:, :-1]], axis=2)
        penalty = self.model_space_alpha * np.eye(D + 1)
        penalty[0, 0] = 0.0
        G = np.einsum("ntd,nte->nde", A, A) + penalty
        coef = np.linalg.solve(G, np.einsum("ntd,nte->nde", A, Z[:, 1:]))
        return coef.reshape(n, -1)

    def _features(self, X3, batches=None):
        """Rows ``[1, state summary, mean input]`` of each sequence.

        ``batches``: those of :meth:`_state_chunks` of ``X3``, when already computed.
        """
        self._check_transitions(X3)
        U = self._standardize(X3)
        n, T, C = U.shape
        w = self._n_skip(T)
        parts = [np.ones((n, 1))]
        if self.summary == "last":
            parts.append(self._final_states(U))
        else:
            summaries = []
            for states in (self._state_chunks(U) if batches is None else batches):
                if self.summary == "model_space":
                    summaries.append(self._model_space(states))
                    continue
                mean = states[:, w:].mean(axis=1)
                summaries.append(np.concatenate([states[:, -1], mean], axis=1)
                                 if self.summary == "last+mean" else mean)
            parts.append(np.concatenate(summaries))
        parts.append(U.mean(axis=1))
        return np.concatenate(parts, axis=1)

    def _fit_readout(self, Z, Y, folds=None):
        """Ridge readout of the rows ``Z = [1, F]`` to ``Y``, with the folds it held out.

        With more features than sequences (the model space of a few hundred sequences)
        the readout is solved in the row space of ``F``: ``F = U S V^T`` (thin SVD),
        features ``F V``, readout mapped back by ``V``. The isotropic ridge penalty and
        every training fold's solution (a combination of its rows) are unchanged by this
        rotation, so the readout, the held-out errors and ``alpha_`` are those of the full
        problem, at ``n_sequences**2 * n_features`` cost instead of ``n_features**3``.
        Returns ``(readout, rows solved on, each fold's row indices, fold sums)``.
        """
        F = Z[:, 1:]
        basis = None
        if F.shape[1] > F.shape[0]:
            _, sv, Vt = np.linalg.svd(F, full_matrices=False)
            basis = Vt[sv > sv[0] * max(F.shape) * np.finfo(float).eps].T
            Z = np.concatenate([Z[:, :1], F @ basis], axis=1)
        fold_rows = self._fold_rows(Z.shape[0], folds)
        blocks = self._fold_blocks(Z, Y, fold_rows)
        readout = self._solve_readout(blocks, "training sequences")
        if basis is not None:
            readout = np.concatenate([readout[:1], basis @ readout[1:]])
        return readout, Z, fold_rows, blocks

    def _fold_rows(self, n, folds=None):
        """Rows of each held-out fold: whole groups (``folds``) or an interleaved random split."""
        if folds is not None:
            return fold_members(folds)
        n_folds = min(self.cv, n) if isinstance(self.alpha, str) else 1
        order = self._rng().permutation(n)
        return [np.sort(order[k::n_folds]) for k in range(n_folds)]

    def _fold_blocks(self, Z, Y, fold_rows):
        """Per-fold Gram sums over the row indices of each fold (see :meth:`_fold_rows`)."""
        blocks = []
        for rows in fold_rows:
            z, y = Z[rows], Y[rows]
            blocks.append((z.T @ z, z.T @ y, float(np.einsum("ij,ij->", y, y))))
        return blocks


@fill_doc
class ESNClassifier(ClassifierMixin, _SequenceSummaryESN):
    """Echo state network classifier: one label per sequence.

    Each sequence (a tactile window, or Mel frames of a clip) drives the reservoir from a
    zero state; the summary of its states (``summary``) and its mean input are the
    features of a ridge readout trained one-vs-rest on ``+-1`` targets (as
    :class:`~sklearn.linear_model.RidgeClassifier`), with ``alpha="auto"`` chosen by the
    held-out squared error over ``cv`` random folds of the training sequences.
    ``predict_proba`` is the softmax of the decision values scaled by a temperature
    fitted on the training sequences' held-out decisions (the log-loss minimiser).

    Read more in the :ref:`User Guide <sequence_estimators>`.

    Parameters
    ----------
    %(n_reservoir_spectral_radius)s
    input_scaling : float or array-like, default=0.1
        Scale of the input weights (one value, one per channel, or one per group).
    %(bias_scaling)s
    leak_rate : float, default=0.3
        Leaking rate in ``(0, 1]``.
    time_constants : array-like, default=None
        Relative time constants of equal groups of units (see ``ESNRegressor``).
    %(connectivity)s
    alpha : float or "auto", default="auto"
        Ridge strength of the readout; ``"auto"`` chooses it from ``alphas``.
    %(alphas)s
    %(sequence_cv_warmup)s
    summary : {"mean", "last", "last+mean", "model_space"}, default="model_space"
        The reservoir's summary of a sequence: the mean of its states (after
        ``n_warmup``), its last state, both, or its reservoir model space (Bianchi et
        al., 2020): the states are reduced to their ``n_components`` principal axes
        over the training sequences, and the coefficients of a ridge model
        ``z[t+1] ~ [1, z[t]]`` of each sequence's own reduced states (strength
        ``model_space_alpha``) are its summary, ``n_components * (n_components + 1)``
        values. It describes how a sequence moves rather than where it sits, and needs
        sequences of at least 2 steps after ``n_warmup``. The defaults (model space,
        ``input_scaling=0.1``, ``leak_rate=0.3``) are the setting of best mean
        cross-validated accuracy on five benchmark sets (see the User Guide).
    n_components : int, default=None
        Principal axes of the states kept by ``summary="model_space"`` (at most
        ``n_reservoir``); None: ``min(20, n_reservoir)``. Unused otherwise.
    model_space_alpha : float, default=1.0
        Ridge strength (> 0) of each sequence's state model in
        ``summary="model_space"``; unused otherwise.
    %(standardize)s
    %(sequence_random_state)s

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    readout_ : ndarray of shape (n_features_out, n_classes or 1)
        Ridge readout on ``[1, state summary, mean input]``.
    alpha_ : float
        Ridge strength used.
    alpha_errors_ : ndarray of shape (n_alphas,)
        Held-out squared error of each alpha of the grid (on the ``+-1`` targets); only
        with ``alpha="auto"``.
    temperature_ : float
        Scale of the decision values in ``predict_proba``.
    W_in_, W_, bias_, leak_rates_ : ndarray
        Reservoir weights, as in :class:`ESNRegressor`.
    components_ : ndarray of shape (n_components, n_reservoir)
        Principal axes of the training states (``summary="model_space"`` only).
    states_mean_ : ndarray of shape (n_reservoir,)
        Mean training state (``summary="model_space"`` only).
    explained_variance_ : ndarray of shape (n_components,)
        Variance of the training states along each axis (``summary="model_space"`` only).
    %(sequence_fitted_sizes)s

    See Also
    --------
    ESNSequenceRegressor : One value per sequence.
    sklearn.linear_model.RidgeClassifierCV : The readout's model.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import ESNClassifier
    >>> rng = np.random.RandomState(0)
    >>> t = np.arange(60) * 0.2
    >>> slow = np.sin(t)[None, :, None] + 0.3 * rng.randn(40, 60, 2)
    >>> fast = np.sin(3 * t)[None, :, None] + 0.3 * rng.randn(40, 60, 2)
    >>> X, y = np.concatenate([slow, fast]), np.repeat(["slow", "fast"], 40)
    >>> clf = ESNClassifier(50, leak_rate=0.5, random_state=0).fit(X[::2], y[::2])
    >>> float(clf.score(X[1::2], y[1::2]))
    1.0
    >>> clf.predict_proba(X[:1]).sum()
    np.float64(1.0)
    """

    def __init__(self, n_reservoir=100, *, spectral_radius=0.9, input_scaling=0.1,
                 bias_scaling=1.0, leak_rate=0.3, time_constants=None, connectivity=0.1,
                 alpha="auto", alphas=None, cv=5, n_warmup=0, summary="model_space",
                 n_components=None, model_space_alpha=1.0, standardize=True,
                 random_state=None):
        super().__init__(
            n_reservoir, spectral_radius=spectral_radius, input_scaling=input_scaling,
            bias_scaling=bias_scaling, leak_rate=leak_rate, time_constants=time_constants,
            connectivity=connectivity, alpha=alpha, alphas=alphas, cv=cv, n_warmup=n_warmup,
            summary=summary, n_components=n_components, model_space_alpha=model_space_alpha,
            standardize=standardize, random_state=random_state,
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        return tags

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, groups=None):
        """Fit the readout on the summaries of the training sequences.

        Parameters
        ----------
        X : array-like of shape (n_sequences, n_steps, n_channels) or (n_sequences, n_channels)
            Training sequences (2-D: sequences of one step).
        y : array-like of shape (n_sequences,)
            One label per sequence.
        groups : array-like of shape (n_sequences,), default=None
            Group of each sequence (the trial or subject it comes from). With
            ``alpha="auto"`` whole groups are held out to choose the ridge strength and
            the temperature (:class:`~sklearn.model_selection.GroupKFold` with
            ``min(cv, n_groups)`` splits) instead of an interleaved random split:
            overlapping windows of one trial resemble each other, and a held-out window
            whose neighbours were fitted favours too weak a penalty. Ignored with a
            numeric ``alpha`` or a single group; in a search, route it with
            ``set_fit_request(groups=True)``.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        _require_y(self, y)
        X3 = self._validate_sequences(X, reset=True)
        y = check_array(y, ensure_2d=False, dtype=None, input_name="y")
        if y.ndim == 2 and y.shape[1] == 1:
            y = column_or_1d(y, warn=True)
        if y.ndim != 1 or y.shape[0] != X3.shape[0]:
            raise ValueError(
                f"y must hold one label per sequence of X: shape ({X3.shape[0]},); got "
                f"{y.shape}."
            )
        check_classification_targets(y)
        encoder = LabelEncoder().fit(y)
        self.classes_ = encoder.classes_
        if self.classes_.size < 2:
            raise ValueError(
                f"ESNClassifier needs samples of at least 2 classes in the data, but the data "
                f"contain only one class: {self.classes_[0]!r}."
            )
        folds = self._group_folds(groups, X3.shape[0])
        codes = encoder.transform(y)
        K = self.classes_.size
        Y = -np.ones((codes.size, K))
        Y[np.arange(codes.size), codes] = 1.0
        if K == 2:
            Y = Y[:, 1:]
        Z = self._features(X3, self._setup(X3))
        self.readout_, Zr, fold_rows, blocks = self._fit_readout(Z, Y, folds)
        self.temperature_ = self._fit_temperature(Zr, codes, fold_rows, blocks)
        self._set_size()
        return self

    def _fit_temperature(self, Z, codes, fold_rows, blocks):
        """Temperature minimising the log-loss of held-out (or training) decisions.

        ``Z``, ``fold_rows`` and ``blocks``: the rows the readout was solved on, each
        fold's row indices and its sums.
        """
        G_all = sum(b[0] for b in blocks)
        Z_all = sum(b[1] for b in blocks)
        if len(blocks) >= 2:
            D = np.empty((Z.shape[0], self.readout_.shape[1]))
            for rows, (G_k, Zy_k, _) in zip(fold_rows, blocks, strict=True):
                W = ridge.ridge_solve(G_all - G_k, Z_all - Zy_k, self.alpha_)
                D[rows] = Z[rows] @ W
        else:
            D = Z @ ridge.ridge_solve(G_all, Z_all, self.alpha_)
        temps = np.logspace(-2, 3, 51)
        losses = [_log_loss(_proba(D, t), codes) for t in temps]
        return float(temps[int(np.argmin(losses))])

    @fill_doc
    def decision_function(self, X):
        """Readout of each sequence's summary: one value per class (1-D for two classes).

        Parameters
        ----------
        %(sequence_X)s

        Returns
        -------
        scores : ndarray of shape (n_sequences,) or (n_sequences, n_classes)
            Greater means more likely (the positive class ``classes_[1]`` for two).
        """
        check_is_fitted(self)
        D = self._features(self._validate_sequences(X, reset=False)) @ self.readout_
        return D[:, 0] if D.shape[1] == 1 else D

    @fill_doc
    def predict(self, X):
        """Label of each sequence.

        Parameters
        ----------
        %(sequence_X)s

        Returns
        -------
        labels : ndarray of shape (n_sequences,)
            Predicted classes.
        """
        D = self.decision_function(X)
        idx = (D > 0).astype(int) if D.ndim == 1 else np.argmax(D, axis=1)
        return self.classes_[idx]

    @fill_doc
    def predict_proba(self, X):
        """Class probabilities of each sequence (rows sum to 1).

        Parameters
        ----------
        %(sequence_X)s

        Returns
        -------
        proba : ndarray of shape (n_sequences, n_classes)
            Softmax of the decision values scaled by ``temperature_``.
        """
        D = self.decision_function(X)
        return _proba(D[:, None] if D.ndim == 1 else D, self.temperature_)

    @fill_doc
    def predict_log_proba(self, X):
        """Logarithm of :meth:`predict_proba`.

        Parameters
        ----------
        %(sequence_X)s

        Returns
        -------
        log_proba : ndarray of shape (n_sequences, n_classes)
            Log-probabilities.
        """
        return np.log(np.clip(self.predict_proba(X), np.finfo(float).tiny, None))


def _proba(D, temperature):
    """Softmax of temperature-scaled decisions; one column means two classes (-d, d)."""
    if D.shape[1] == 1:
        D = np.concatenate([-D, D], axis=1)
    z = temperature * D
    z -= z.max(axis=1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=1, keepdims=True)


def _log_loss(p, codes):
    return float(-np.mean(np.log(np.clip(p[np.arange(codes.size), codes], 1e-15, None))))


@fill_doc
class ESNSequenceRegressor(RegressorMixin, _SequenceSummaryESN):
    """Echo state network regressor of one value (or vector) per sequence.

    The reservoir, summaries and held-out choice of ``alpha`` of :class:`ESNClassifier`,
    with a ridge readout to the targets: for "how full is the bottle?" or "how heavy is
    the object?" from a window of touch or sound. (:class:`ESNRegressor` predicts one
    value per time step, or forecasts.)

    Its defaults are not the classifier's: the mean summary and the reservoir defaults of
    :class:`ESNRegressor` (``input_scaling=1.0``, ``leak_rate=1.0``). The classifier's
    (``summary="model_space"``, ``input_scaling=0.1``, ``leak_rate=0.3``) were chosen by
    the cross-validated accuracy of five classification sets; no study has measured them
    for regression, and the mean summary also takes one-step sequences (2-D ``X``).

    Read more in the :ref:`User Guide <sequence_estimators>`.

    Parameters
    ----------
    %(n_reservoir_spectral_radius)s
    input_scaling : float or array-like, default=1.0
        Scale of the input weights.
    %(bias_scaling)s
    leak_rate : float, default=1.0
        Leaking rate in ``(0, 1]``.
    time_constants : array-like, default=None
        Relative time constants of equal groups of units.
    %(connectivity)s
    alpha : float or "auto", default="auto"
        Ridge strength; ``"auto"`` chooses it from ``alphas`` by held-out error.
    %(alphas)s
    %(sequence_cv_warmup)s
    summary : {"mean", "last", "last+mean", "model_space"}, default="mean"
        The reservoir's summary of a sequence (see :class:`ESNClassifier`).
    n_components : int, default=None
        Principal axes of the states kept by ``summary="model_space"``; None:
        ``min(20, n_reservoir)``.
    model_space_alpha : float, default=1.0
        Ridge strength of each sequence's state model in ``summary="model_space"``.
    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier sequences at each :meth:`partial_fit` call (data ``j``
        calls old weigh ``forgetting_factor ** j``: a weighted batch ridge). :meth:`fit`
        ignores it.
    %(standardize)s
    %(sequence_random_state)s

    Attributes
    ----------
    readout_ : ndarray of shape (n_features_out,) or (n_features_out, n_outputs)
        Ridge readout on ``[1, state summary, mean input]`` (1-D for a 1-D ``y``).
    alpha_ : float
        Ridge strength used.
    alpha_errors_ : ndarray of shape (n_alphas,)
        Held-out squared error of each alpha of the grid; only with ``alpha="auto"``.
    W_in_, W_, bias_, leak_rates_ : ndarray
        Reservoir weights.
    components_, states_mean_, explained_variance_ : ndarray
        The states' principal axes, as in :class:`ESNClassifier` (``summary="model_space"``
        only).
    %(sequence_fitted_sizes)s

    See Also
    --------
    ESNClassifier : One label per sequence.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import ESNSequenceRegressor
    >>> rng = np.random.RandomState(0)
    >>> amp = rng.uniform(0.5, 2, 80)
    >>> X = amp[:, None, None] * np.sin(np.arange(50) * 0.3)[None, :, None]
    >>> model = ESNSequenceRegressor(50, random_state=0).fit(X[:60], amp[:60])
    >>> bool(model.score(X[60:], amp[60:]) > 0.95)
    True
    """

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.target_tags.multi_output = True
        return tags

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, groups=None):
        """Fit the readout on the summaries of the training sequences.

        Parameters
        ----------
        X : array-like of shape (n_sequences, n_steps, n_channels) or (n_sequences, n_channels)
            Training sequences.
        y : array-like of shape (n_sequences,) or (n_sequences, n_outputs)
            One value (or vector) per sequence.
        groups : array-like of shape (n_sequences,), default=None
            Group of each sequence; with ``alpha="auto"`` whole groups are held out (as
            in :meth:`ESNClassifier.fit`).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        _require_y(self, y)
        X3 = self._validate_sequences(X, reset=True)
        y = self._check_y(y, X3.shape[0])
        return ridge.fit_keeping_sums(self, X3, y, groups)

    def _fit(self, X3, y, groups, keep_sums=False):
        folds = self._group_folds(groups, X3.shape[0])
        Z = self._features(X3, self._setup(X3))
        Y = y.reshape(y.shape[0], -1)
        readout, _, fold_rows, _ = self._fit_readout(Z, Y, folds)
        self.readout_ = readout[:, 0] if y.ndim == 1 else readout
        if keep_sums:  # the fold sums in the features themselves (not their row space)
            blocks = self._fold_blocks(Z, Y, fold_rows)
            blocks = [(G, ZtY, np.einsum("ij,ij->j", Y[r], Y[r]))
                      for (G, ZtY, _), r in zip(blocks, fold_rows, strict=True)]
            self._online = ridge.OnlineSums(blocks, self.cv, groups, folds)
        self._set_size()
        return self

    @staticmethod
    def _check_y(y, n):
        """``y`` as a float array of one value or vector per sequence of the ``n``."""
        y = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        if y.ndim not in (1, 2) or y.shape[0] != n:
            raise ValueError(
                f"y must hold one value or vector per sequence of X: shape ({n},) "
                f"or ({n}, n_outputs); got {y.shape}."
            )
        return y

    @_fit_context(prefer_skip_nested_validation=True)
    @fill_doc
    def partial_fit(self, X, y, groups=None):
        """Fit the readout on one more part of the training sequences.

        The first call fits as :meth:`fit` does (drawing the reservoir, setting the
        standardisation and, with ``summary="model_space"``, the states' axes, which then
        stay) and keeps the readout's sums per held-out fold; each later call adds its
        sequences' sums (the earlier ones weighed by ``forgetting_factor``), chooses
        ``alpha`` again (``alpha="auto"``) from all the held-out sums when the call has
        ``groups`` (without, the fitted alpha stays), and solves. With
        ``standardize=False`` (or parts that share the first call's scaling) and the
        first call's summary axes, the readout equals :meth:`fit`'s on all the parts at
        once for a numeric ``alpha``. A later call's sequences are held out as one fold
        (each call in turn, or each of its ``groups``).

        %(partial_fit_after_fit)s

        Parameters
        ----------
        X : array-like of shape (n_sequences, n_steps, n_channels) or (n_sequences, n_channels)
            Training sequences, as in :meth:`fit`.
        y : array-like of shape (n_sequences,) or (n_sequences, n_outputs)
            One value (or vector) per sequence, as in the first call.
        %(partial_fit_sequence_folds)s
        """
        first = ridge.is_first_partial_fit(self, "readout_")
        _require_y(self, y)
        X3 = self._validate_sequences(X, reset=first)
        y = self._check_y(y, X3.shape[0])
        if first:
            return ridge.fit_keeping_sums(self, X3, y, groups)
        n_out = 1 if self.readout_.ndim == 1 else self.readout_.shape[1]
        if (y.ndim == 1) != (self.readout_.ndim == 1) or y.reshape(len(y), -1).shape[1] != n_out:
            raise ValueError(
                f"y has shape {y.shape}; the model was fitted on "
                f"{'one value' if self.readout_.ndim == 1 else f'{n_out} outputs'} per sequence."
            )
        if groups is not None:
            ridge.group_folds(groups, X3.shape[0], self.cv)  # the label check
        Z = self._features(X3)
        Y = y.reshape(y.shape[0], -1)
        online = self._online
        sums = ridge.BlockSums(len(Z), 1, online.call_blocks(len(Z), groups))
        sums.add(Z, Y)
        online.add_call(sums.by_block(), self.forgetting_factor)
        blocks = online.sums()
        readout = (self._solve_readout(blocks, "training sequences") if groups is not None
                   else ridge.ridge_solve(sum(b[0] for b in blocks), sum(b[1] for b in blocks),
                                          self.alpha_))
        self.readout_ = readout[:, 0] if y.ndim == 1 else readout
        self.online_nbytes_ = online.nbytes
        self._set_size()
        return self

    @fill_doc
    def predict(self, X):
        """One value (or vector) per sequence.

        Parameters
        ----------
        %(sequence_X)s

        Returns
        -------
        y_pred : ndarray of shape (n_sequences,) or (n_sequences, n_outputs)
            Predictions, shaped like the ``y`` of fit.
        """
        check_is_fitted(self)
        return self._features(self._validate_sequences(X, reset=False)) @ self.readout_

