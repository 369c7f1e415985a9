"""The private base of the ESN family: parameters, reservoir draw, standardisation, readout.

Like ``_BaseRidge`` for scikit-learn's ridge family, :class:`_BaseESN` holds what every
echo state network estimator shares (``ESNRegressor``, ``AudioESNForecaster``): the
reservoir parameters and their constraints, the draw of the fixed weights, the channel
standardisation, the final states of a batch of sequences (Numba for small batches, BLAS
for large ones), the ridge readout with ``alpha="auto"`` (chosen by held-out error from
per-fold Gram matrices) and the R² ``score``. Subclasses add only what differs.
"""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_array, check_random_state
from sklearn.utils.validation import validate_data

from sktactile.esn import _reservoir as reservoir
from sktactile.linear_model._multistep import MultiStepReadoutMixin
from sktactile.utils import _ridge as ridge
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._scoring import sequence_r2_score
from sktactile.utils._sklearn_compat import Interval, StrOptions
from sktactile.utils._validation import check_3d_input, check_nd_array


def fold_members(folds):
    """Indices of the sequences of each fold, from the fold of each sequence."""
    return [np.flatnonzero(folds == k) for k in range(int(folds.max()) + 1)]


def as_sequences(arr, name):
    """(T, C) -> (1, T, C); (n, T, C) unchanged; anything else is an error."""
    if arr.ndim == 2:
        return arr[None], True
    if arr.ndim == 3:
        return arr, False
    raise ValueError(
        f"{name} must be 2-D (n_steps, n_channels) for one sequence or 3-D (n_sequences, "
        f"n_steps, n_channels) for a batch; got an array with {arr.ndim} dimensions of shape "
        f"{arr.shape}."
    )


def split_plan(X3, horizon, known, *, where):
    """Primer (n, P, C) and plan (n, horizon, n_known) of ``X3`` with known future channels.

    ``X3`` holds each primer followed by ``horizon`` steps of the plan; only the ``known``
    channels are read there. Shared by every forecaster that takes ``known_future``.
    """
    H = horizon
    if X3.shape[1] <= H:
        raise ValueError(
            f"With known_future, X holds the primer followed by horizon={H} steps of the "
            f"plan; got {X3.shape[1]} steps {where}, so no primer is left."
        )
    primer, plan = X3[:, :-H], X3[:, -H:][:, :, known]
    if not np.all(np.isfinite(primer)):
        raise ValueError(f"The primers of X {where} contain NaN or infinity.")
    if not np.all(np.isfinite(plan)):
        raise ValueError(
            f"The plan of the known_future channels {known.tolist()} (the last "
            f"horizon={H} steps of X) {where} contains NaN or infinity."
        )
    return primer, plan



class ForecastDataMixin:
    """The checks of a forecaster's training data (not public): one set of rules for the
    ESN and the baselines that take its conventions. ``X`` holds sequences (2-D: one),
    with ``known_future`` each primer followed by ``horizon`` steps of the plan; ``y``
    the futures (or, with ``horizon=None``, per-step targets). Reads ``horizon`` and
    ``known_future``; sets ``known_future_``, ``output_channels_`` and
    ``n_features_in_``."""

    def _validate_X(self, X, *, reset):
        """Validate X as one (2-D) or several (3-D) sequences; return (X3, was_2d)."""
        arr = X if hasattr(X, "ndim") else np.asarray(X)
        ndim = getattr(arr, "ndim", 2)
        finite = self.known_future is None
        if ndim == 3:
            X3 = check_3d_input(
                self, X, reset=reset, ensure_all_finite=finite,
                empty_message="sequences need at least one step and one channel",
            )
            return X3, False
        if ndim > 3:
            as_sequences(arr, "X")  # raises with the shape
        if ndim == 1:
            raise ValueError(
                f"X must be 2-D (n_steps, n_channels) for one sequence or 3-D (n_sequences, "
                f"n_steps, n_channels); got a 1-D array of shape {np.shape(arr)}. Reshape "
                "your data: one frame as a sequence is X[None] (shape (1, n_channels)); one "
                "frame at a time, in real time, is the stream's: stream().update(frame)."
            )
        X2 = validate_data(self, X, reset=reset, dtype=np.float64, ensure_all_finite=finite)
        return X2[None], True

    def _check_known(self, C):
        """(known channels, forecast channels) of C input channels."""
        if self.known_future is None:
            return np.empty(0, dtype=np.intp), np.arange(C)
        if self.horizon is None:
            raise ValueError(
                "known_future names channels whose future is known during a forecast; it "
                "needs horizon (forecasting mode), got horizon=None."
            )
        known = np.atleast_1d(np.asarray(self.known_future))
        if (
            known.ndim != 1 or known.size == 0
            or not np.issubdtype(known.dtype, np.integer)
            or known.min() < 0 or known.max() >= C
            or np.unique(known).size != known.size
        ):
            raise ValueError(
                f"known_future must be distinct channel indices in [0, {C}); got "
                f"{self.known_future!r}."
            )
        if known.size == C:
            raise ValueError(
                f"known_future names all {C} channels: at least one channel must be left "
                "to forecast."
            )
        known = np.sort(known).astype(np.intp)
        return known, np.setdiff1d(np.arange(C), known).astype(np.intp)

    def _split_plan(self, X3, known, *, where):
        return split_plan(X3, self.horizon, known, where=where)

    def _validate_fit_data(self, X, y, reset=True):
        """Return (X3, was_2d, inputs, targets, y_1d) or, forecasting, the full sequences.

        ``reset=False`` (a later ``partial_fit`` call): checked against the fitted
        channels, nothing set."""
        X3, was_2d = self._validate_X(X, reset=reset)
        n, T, C = X3.shape
        known, outputs = self._check_known(C)
        if reset:
            self.known_future_, self.output_channels_ = known, outputs
        if self.horizon is None:
            if y is None:
                raise ValueError(
                    f"{type(self).__name__} requires y to be passed, but the target y is None: "
                    "with horizon=None (sequence regression) give one target per time step "
                    "of X, or set horizon to forecast X itself."
                )
            y_arr = check_array(
                y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y"
            )
            expected = (T,) if was_2d else (n, T)
            if y_arr.shape[: len(expected)] != expected or y_arr.ndim > len(expected) + 1:
                shape = "(T,) or (T, n_outputs)" if was_2d else "(n, T) or (n, T, n_outputs)"
                futures = (not was_2d and y_arr.ndim == 3 and y_arr.shape[0] == n
                           and y_arr.shape[2] == C)
                raise ValueError(
                    f"With horizon=None (sequence regression) y holds a target per step of "
                    f"X: shape {shape} = {expected} or {expected + ('n_outputs',)} for X of "
                    f"shape {X3.shape[1:] if was_2d else X3.shape}; got {y_arr.shape}."
                    + (f" These look like the futures of the primers: set "
                       f"horizon={y_arr.shape[1]} to forecast them." if futures else "")
                )
            return X3, None, y_arr.reshape(n, T, -1), y_arr.ndim == len(expected)
        # forecasting: the full training sequences S (primer, then future) and where the
        # primers end (P)
        if known.size:
            if y is None:
                if not np.all(np.isfinite(X3)):
                    raise ValueError(
                        "fit(X) without y learns from X itself, which must then be finite "
                        "everywhere; give the futures of the forecast channels as y, or "
                        "X without NaN."
                    )
                S, P = X3, None
            else:
                primer, plan = self._split_plan(X3, known, where="in fit")
                S = self._join_future(primer, plan, y, known, outputs, was_2d)
                P = primer.shape[1]
        else:
            S, P = X3, None
            if y is not None:
                y_arr = check_nd_array(y, input_name="y")
                Y3, y_2d = as_sequences(y_arr, "y")
                if y_2d != was_2d or Y3.shape[0] != n or Y3.shape[2] != C:
                    raise ValueError(
                        f"The futures y of shape {y_arr.shape} do not match the primers X of "
                        f"shape {(T, C) if was_2d else (n, T, C)}: expected "
                        f"{f'(n_future, {C})' if was_2d else f'({n}, n_future, {C})'}."
                    )
                S, P = np.concatenate([X3, Y3], axis=1), T
        if S.shape[1] < 2:
            raise ValueError(
                f"Forecasting needs sequences of at least 2 steps to learn one-step-ahead "
                f"prediction; got {S.shape[1]} step (n_samples = {S.shape[1]})."
            )
        return S, P, None, False

    def _join_future(self, primer, plan, y, known, outputs, was_2d):
        n, P, C = primer.shape
        H = self.horizon
        y_arr = check_nd_array(y, input_name="y")
        Y3, y_2d = as_sequences(y_arr, "y")
        if y_2d != was_2d or Y3.shape != (n, H, outputs.size):
            expected = (H, outputs.size) if was_2d else (n, H, outputs.size)
            raise ValueError(
                f"With known_future={known.tolist()}, y holds the futures of the "
                f"{outputs.size} forecast channels: expected shape {expected}, got "
                f"{y_arr.shape}."
            )
        future = np.empty((n, H, C))
        future[:, :, known] = plan
        future[:, :, outputs] = Y3
        return np.concatenate([primer, future], axis=1)

# The parameters of the factored readout of the estimators that forecast many steps at
# once from one readout (the direct strategy, the audio ESN).
READOUT_CONSTRAINTS = {
    "readout_rank": [None, Interval(Integral, 1, None, closed="left"), StrOptions({"auto"})],
    "readout_ranks": [None, "array-like"],
    "horizon_rank": [None, Interval(Integral, 1, None, closed="left"), StrOptions({"auto"})],
    "horizon_ranks": [None, "array-like"],
    "readout_dtype": [StrOptions({"float64", "float32"}), type],
}


class _BaseESN(VersionedStateMixin, MultiStepReadoutMixin, BaseEstimator):
    """Shared machinery of the echo state network estimators (not public)."""

    _parameter_constraints: dict = {
        "n_reservoir": [Interval(Integral, 1, None, closed="left")],
        "spectral_radius": [Interval(Real, 0, None, closed="left")],
        "input_scaling": [Interval(Real, 0, None, closed="left"), "array-like"],
        "bias_scaling": [Interval(Real, 0, None, closed="left")],
        "leak_rate": [Interval(Real, 0, 1, closed="right")],
        "connectivity": [Interval(Real, 0, 1, closed="right")],
        "alpha": [Interval(Real, 0, None, closed="left"), StrOptions({"auto"})],
        "alphas": [None, "array-like"],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "standardize": ["boolean"],
        "random_state": ["random_state"],
    }

    def __setstate__(self, state):
        # a model saved before deep reservoirs (one layer) has no layer bounds
        if "W_" in state and "layer_bounds_" not in state:
            state["layer_bounds_"] = np.array([0, np.shape(state["W_"])[0]])
        # a forecaster saved before every mode stated its readout's factors (None but in
        # the direct strategy) has them only where it was fitted with the direct one
        if "readout_" in state and "horizon" in state:
            state.setdefault("readout_basis_", None)
            state.setdefault("horizon_basis_", None)
        super().__setstate__(state)

    # ------------------------------------------------------------------ setup
    def _draw_reservoir(self, n_features, rng, time_constants=None, n_layers=1,
                        layer_scaling=1.0):
        """Draw ``W_``, ``W_in_``, ``bias_``, ``leak_rates_`` and ``layer_bounds_`` for
        ``n_features`` inputs (``n_layers`` stacked reservoirs: a deep one)."""
        scaling = reservoir.input_scaling_vector(self.input_scaling, n_features)
        if np.any(scaling < 0) or not np.all(np.isfinite(scaling)):
            raise ValueError(f"input_scaling must be finite and >= 0; got {self.input_scaling!r}.")
        N = self.n_reservoir
        if n_layers == 1:
            self.W_ = reservoir.init_reservoir(N, self.connectivity, self.spectral_radius, rng)
            self.W_in_ = rng.uniform(-1.0, 1.0, size=(N, n_features)) * scaling
            self.layer_bounds_ = np.array([0, N])
        else:
            self.W_, self.W_in_, self.layer_bounds_ = reservoir.init_deep_reservoir(
                n_layers, N, n_features, self.connectivity, self.spectral_radius, scaling,
                layer_scaling, rng)
        self.bias_ = rng.uniform(-1.0, 1.0, size=N) * self.bias_scaling
        self.leak_rates_ = reservoir.unit_leak_rates(N, self.leak_rate, time_constants)

    def _layers(self):
        """The layer bounds of a deep reservoir (``layer_bounds_``), None for one layer."""
        bounds = self.layer_bounds_
        return bounds if bounds.size > 2 else None

    def _check_time_constants(self):
        """``time_constants`` as a float array (None without), checked."""
        if getattr(self, "time_constants", None) is None:
            return None
        tc = np.asarray(self.time_constants, dtype=float).ravel()
        if tc.size < 1 or tc.size > self.n_reservoir:
            raise ValueError(
                f"time_constants must hold between 1 and n_reservoir={self.n_reservoir} "
                f"values; got {tc.size}."
            )
        if not np.all(np.isfinite(tc)) or np.any(tc <= 0) or np.any(tc > 1):
            raise ValueError(f"time_constants must lie in (0, 1]; got {tc.tolist()}.")
        return tc

    def _fit_standardizer(self, flat):
        """Set ``center_`` and ``scale_`` from the rows of ``flat`` (n_rows, n_features)."""
        n_features = flat.shape[1]
        if not self.standardize:
            self.center_ = np.zeros(n_features)
            self.scale_ = np.ones(n_features)
            return
        self.center_ = flat.mean(axis=0)
        scale = flat.std(axis=0)
        tiny = 1e-12 * max(1.0, float(np.abs(self.center_).max()))
        self.scale_ = np.where(scale > tiny, scale, 1.0)

    def _standardize(self, X):
        out = np.subtract(X, self.center_)  # one new array, scaled in place
        out /= self.scale_
        return np.ascontiguousarray(out)

    def _rng(self):
        return check_random_state(self.random_state)

    # ------------------------------------------------------------------ states
    def _final_states(self, U):
        """Reservoir states after each standardised sequence of U (n, T, C), from zero."""
        return self._states_at(U, (U.shape[1],))

    def _states_at(self, U, ends):
        """States after the first ``e`` steps of each sequence of U, for each e of ``ends``.

        ``ends`` is increasing; returns ``(n, len(ends) * N)``, the states side by side
        in the order of ``ends`` (one pass over the sequences).
        """
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        n, N = U.shape[0], W.shape[0]
        out = np.empty((n, len(ends) * N))
        layers = self._layers()
        kernels = reservoir.numba_kernels()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH:
            x = np.zeros(N)
            for i in range(n):
                x[:] = 0.0
                start = 0
                for j, end in enumerate(ends):
                    if layers is None:
                        kernels["prime"](U[i, start:end], x, W, W_in, b, leak)
                    else:
                        kernels["prime_layers"](U[i, start:end], x, W, W_in, b, leak,
                                                layers)
                    out[i, j * N : (j + 1) * N] = x
                    start = end
            return out
        for s in range(0, n, reservoir._BATCH):
            Uc = U[s : s + reservoir._BATCH]
            x, start = None, 0
            for j, end in enumerate(ends):
                x = reservoir.run_states_numpy(
                    Uc[:, start:end], W, W_in, b, leak, x0=x, last_only=True, layers=layers
                )
                out[s : s + reservoir._BATCH, j * N : (j + 1) * N] = x
                start = end
        return out

# the chosen ridge readout (one mechanism for every readout: utils._ridge)
_RidgeChoice = ridge.RidgeChoice


class SequenceRegressorMixin(RegressorMixin):
    """``RegressorMixin`` whose ``score`` is the R² over the steps and channels of 3-D output.

    Shared by every sequence regressor (the ESN family, the baselines, the fusion):
    ``predict`` may return ``(n_sequences, n_steps, n_channels)``, which
    :class:`sklearn.base.RegressorMixin` cannot score.
    """

    def score(self, X, y, sample_weight=None):
        """Coefficient of determination R² of the prediction, over all steps and channels.

        3-D targets ``(n_sequences, n_steps, n_channels)`` are flattened to
        ``(n_sequences * n_steps, n_channels)`` and scored with
        :func:`sklearn.metrics.r2_score` (uniform average over channels).

        Parameters
        ----------
        X : array-like
            Input sequences, as in :meth:`predict`.
        y : array-like
            True targets or futures, shaped like ``predict(X)``.
        sample_weight : array-like of shape (n_sequences,), default=None
            Weight of each sequence (repeated over its steps).

        Returns
        -------
        score : float
            R² of ``predict(X)`` against ``y``.
        """
        y_pred = self.predict(X)
        return sequence_r2_score(self._score_target(y, y_pred), y_pred, sample_weight)

    def _score_target(self, y, y_pred):
        """``y`` checked, cut to what ``predict`` forecasts, and shaped like ``y_pred``."""
        from sklearn.utils import check_array

        y_true = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        y_true = self._score_select(y_true, y_pred)
        if y_true.shape != y_pred.shape:
            raise ValueError(
                f"y has shape {y_true.shape} but the prediction for X has shape "
                f"{y_pred.shape}{self._score_shape_hint()}."
            )
        return y_true

    def _score_select(self, y_true, y_pred):
        """The part of ``y`` that ``predict`` forecasts (subclasses select steps/channels)."""
        return y_true

    def _score_shape_hint(self):
        """Appended to the shape error of ``score`` (what ``y`` must hold)."""
        return ""
