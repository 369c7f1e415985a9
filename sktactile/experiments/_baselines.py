"""Baseline forecasters of the paper's Table III, with the ESN's window conventions.

Every baseline takes primers ``X`` of shape ``(n_windows, n_primer, n_channels)`` (or one
2-D primer) and returns ``(n_windows, horizon, n_channels)`` forecasts, like
:class:`sktactile.esn.ESNRegressor` with a ``horizon``. Each reports ``n_weights_``, the
number of parameters fitted to data.
"""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context
from sklearn.metrics import r2_score
from sklearn.utils import check_array, check_random_state
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from sktactile.utils import import_optional_dependency


def _sequences(X, name="X", ndim_ok=(2, 3)):
    arr = check_array(X, allow_nd=True, dtype=np.float64, input_name=name)
    if arr.ndim not in ndim_ok:
        raise ValueError(
            f"{name} must be 2-D (n_steps, n_channels) or 3-D (n_windows, n_steps, n_channels); "
            f"got shape {arr.shape}."
        )
    return (arr[None], True) if arr.ndim == 2 else (arr, False)


class _ForecasterMixin(RegressorMixin):
    """Shared validation, scoring and tags of the window forecasters."""

    # whether fit needs the futures y (the MLP emits them; the others learn from X alone)
    _requires_y = False

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.target_tags.multi_output = True
        tags.target_tags.required = self._requires_y
        return tags

    def _check_fit_windows(self, X, y):
        X3, was_2d = _sequences(X)
        if y is None:
            if self._requires_y:
                raise ValueError(
                    f"{type(self).__name__} requires y to be passed, but the target y is None: "
                    "give the futures that follow each primer."
                )
            return X3, None, was_2d
        Y3, y_2d = _sequences(y, "y")
        if y_2d != was_2d or Y3.shape[0] != X3.shape[0] or Y3.shape[2] != X3.shape[2]:
            raise ValueError(
                f"The futures y of shape {np.shape(y)} do not match the primers X of shape "
                f"{np.shape(X)}: expected (n_windows, n_future, n_channels) with the same "
                "windows and channels."
            )
        return X3, Y3, was_2d

    def _check_predict_windows(self, X):
        check_is_fitted(self)
        X3, was_2d = _sequences(X)
        if X3.shape[2] != self.n_features_in_:
            raise ValueError(
                f"X has {X3.shape[2]} features, but {type(self).__name__} is expecting "
                f"{self.n_features_in_} features as input."
            )
        return X3, was_2d

    def score(self, X, y, sample_weight=None):
        """R² of the forecast over all steps and channels (as ``ESNRegressor.score``)."""
        pred = self.predict(X)
        true = check_array(y, allow_nd=True, dtype=np.float64, input_name="y")
        if true.shape != pred.shape:
            raise ValueError(f"y has shape {true.shape}, the forecast {pred.shape}.")
        C = true.shape[-1]
        if sample_weight is not None and true.ndim == 3:
            sample_weight = np.repeat(np.asarray(sample_weight, float), true.shape[1])
        return r2_score(true.reshape(-1, C), pred.reshape(-1, C), sample_weight=sample_weight)


class LinearExtrapolationForecaster(_ForecasterMixin, BaseEstimator):
    """Extrapolate the straight line through the end of each primer.

    The line is the least-squares fit, per channel, to the last ``window_steps + 1``
    samples of the primer (``window_steps=1``: the slope between the last two samples,
    the paper's "10 ms" predictor at 100 Hz; ``window_steps=300``: its "3000 ms" one).
    Nothing is learnt from data: the two coefficients per channel are computed at
    prediction time, so ``n_weights_`` is 2.

    Parameters
    ----------
    window_steps : int, default=1
        Span of the fitted line, in steps.
    horizon : int, default=300
        Steps to forecast.

    Attributes
    ----------
    n_features_in_ : int
        Number of channels.
    n_weights_ : int
        Coefficients per channel (2).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.experiments import LinearExtrapolationForecaster
    >>> ramp = np.arange(10.0).reshape(1, 10, 1)
    >>> LinearExtrapolationForecaster(horizon=3).fit(ramp).predict(ramp).ravel()
    array([10., 11., 12.])
    """

    _parameter_constraints: dict = {
        "window_steps": [Interval(Integral, 1, None, closed="left")],
        "horizon": [Interval(Integral, 1, None, closed="left")],
    }

    def __init__(self, window_steps=1, *, horizon=300):
        self.window_steps = window_steps
        self.horizon = horizon

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Record the channel count (nothing to learn); ``y`` is accepted and ignored."""
        X3, _, _ = self._check_fit_windows(X, y)
        self.n_features_in_ = X3.shape[2]
        self.n_weights_ = 2
        return self

    def predict(self, X):
        """Forecast ``horizon`` steps after each primer."""
        X3, was_2d = self._check_predict_windows(X)
        k = self.window_steps + 1
        if X3.shape[1] < k:
            raise ValueError(
                f"window_steps={self.window_steps} needs primers of at least {k} steps; got "
                f"{X3.shape[1]}."
            )
        tail = X3[:, -k:]
        t = np.arange(k) - (k - 1) / 2.0
        slope = np.einsum("t,ntc->nc", t, tail) / np.sum(t**2)
        level_end = tail.mean(axis=1) + slope * (k - 1) / 2.0
        steps = np.arange(1, self.horizon + 1)[None, :, None]
        out = level_end[:, None, :] + slope[:, None, :] * steps
        return out[0] if was_2d else out


class MLPForecaster(_ForecasterMixin, BaseEstimator):
    """A multilayer perceptron mapping the whole primer to the whole future in one shot.

    The paper's MLP design: the standardised primer, flattened, is the input, and the
    flattened future the output of a :class:`sklearn.neural_network.MLPRegressor`.

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, default=(30,)
        Hidden units per layer.
    horizon : int, default=300
        Steps to forecast; the futures given to ``fit`` must have this length.
    activation : {"tanh", "relu", "logistic", "identity"}, default="tanh"
    alpha : float, default=1e-4
        L2 penalty.
    learning_rate_init : float, default=1e-3
    max_iter : int, default=200
        Epochs of the Adam solver.
    random_state : int, RandomState instance or None, default=None

    Attributes
    ----------
    mlp_ : MLPRegressor
        The fitted network.
    center_, scale_ : ndarray of shape (n_features_in_,)
        Channel standardisation.
    n_features_in_ : int
    n_weights_ : int
        Weights and biases of the network.
    """

    _requires_y = True

    _parameter_constraints: dict = {
        "hidden_layer_sizes": ["array-like"],
        "horizon": [Interval(Integral, 1, None, closed="left")],
        "activation": [str],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "learning_rate_init": [Interval(Real, 0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        hidden_layer_sizes=(30,),
        *,
        horizon=300,
        activation="tanh",
        alpha=1e-4,
        learning_rate_init=1e-3,
        max_iter=200,
        random_state=None,
    ):
        self.hidden_layer_sizes = hidden_layer_sizes
        self.horizon = horizon
        self.activation = activation
        self.alpha = alpha
        self.learning_rate_init = learning_rate_init
        self.max_iter = max_iter
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit on primers ``X`` and their futures ``y`` of ``horizon`` steps (required)."""
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        from sklearn.neural_network import MLPRegressor

        X3, Y3, _ = self._check_fit_windows(X, y)
        if Y3.shape[1] != self.horizon:
            raise ValueError(
                f"The futures have {Y3.shape[1]} steps but horizon={self.horizon}: the MLP "
                "emits the whole future at once, so they must match."
            )
        C = X3.shape[2]
        both = np.concatenate([X3, Y3], axis=1).reshape(-1, C)
        self.center_ = both.mean(axis=0)
        scale = both.std(axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)
        n = X3.shape[0]
        Xf = ((X3 - self.center_) / self.scale_).reshape(n, -1)
        Yf = ((Y3 - self.center_) / self.scale_).reshape(n, -1)
        self.mlp_ = MLPRegressor(
            hidden_layer_sizes=tuple(self.hidden_layer_sizes),
            activation=self.activation,
            alpha=self.alpha,
            learning_rate_init=self.learning_rate_init,
            max_iter=self.max_iter,
            random_state=check_random_state(self.random_state),
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.mlp_.fit(Xf, Yf)
        self.n_features_in_ = C
        self.n_primer_ = X3.shape[1]
        self.n_weights_ = int(sum(w.size for w in self.mlp_.coefs_)
                              + sum(b.size for b in self.mlp_.intercepts_))
        return self

    def predict(self, X):
        """Forecast ``horizon`` steps after each primer."""
        X3, was_2d = self._check_predict_windows(X)
        if X3.shape[1] != self.n_primer_:
            raise ValueError(
                f"The MLP was fitted on primers of {self.n_primer_} steps; got {X3.shape[1]}."
            )
        n = X3.shape[0]
        Xf = ((X3 - self.center_) / self.scale_).reshape(n, -1)
        out = self.mlp_.predict(Xf).reshape(n, self.horizon, -1) * self.scale_ + self.center_
        return out[0] if was_2d else out


def _sigmoid(v):
    return 0.5 * (1.0 + np.tanh(0.5 * v))


class LSTMForecaster(_ForecasterMixin, BaseEstimator):
    """An LSTM run sequentially like the ESN: one-step-ahead training, open-loop rollout.

    Trained with PyTorch (optional dependency, CPU) by teacher forcing on each window
    (primer followed by its future); :meth:`predict` primes the cell on the primer and
    feeds each prediction back as the next input. The fitted weights are kept as NumPy
    arrays and prediction runs in NumPy, so a fitted model needs no PyTorch.

    Parameters
    ----------
    n_units : int, default=30
        LSTM hidden units.
    horizon : int, default=300
        Steps to forecast.
    n_epochs : int, default=30
        Passes over the training windows.
    batch_size : int, default=64
        Windows per gradient step.
    learning_rate : float, default=1e-2
        Adam step size.
    n_warmup : int, default=10
        Steps of each window not scored in the loss (the state starts at zero).
    random_state : int, RandomState instance or None, default=None
        Seed of the initial weights and of the batch order (PyTorch's global generator is
        forked and restored, not reseeded).

    Attributes
    ----------
    weights_ : dict of ndarray
        ``W_ih`` (4U, C), ``W_hh`` (4U, U), ``b`` (4U,), ``W_out`` (C, U), ``b_out`` (C,),
        gates in PyTorch order (input, forget, cell, output).
    center_, scale_ : ndarray of shape (n_features_in_,)
    n_features_in_ : int
    n_weights_ : int
        Trainable parameters (PyTorch counts two bias vectors per layer).
    loss_curve_ : list of float
        Mean training loss per epoch.
    """

    _parameter_constraints: dict = {
        "n_units": [Interval(Integral, 1, None, closed="left")],
        "horizon": [Interval(Integral, 1, None, closed="left")],
        "n_epochs": [Interval(Integral, 1, None, closed="left")],
        "batch_size": [Interval(Integral, 1, None, closed="left")],
        "learning_rate": [Interval(Real, 0, None, closed="neither")],
        "n_warmup": [Interval(Integral, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        n_units=30,
        *,
        horizon=300,
        n_epochs=30,
        batch_size=64,
        learning_rate=1e-2,
        n_warmup=10,
        random_state=None,
    ):
        self.n_units = n_units
        self.horizon = horizon
        self.n_epochs = n_epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.n_warmup = n_warmup
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit one-step-ahead on each primer (followed by its future when ``y`` is given)."""
        X3, Y3, _ = self._check_fit_windows(X, y)
        S = X3 if Y3 is None else np.concatenate([X3, Y3], axis=1)
        if S.shape[1] - 1 <= self.n_warmup:
            raise ValueError(
                f"n_warmup={self.n_warmup} must be smaller than the {S.shape[1] - 1} training "
                "steps of each window."
            )
        torch = import_optional_dependency("torch", purpose="LSTMForecaster.fit")
        C = S.shape[2]
        flat = S.reshape(-1, C)
        self.center_ = flat.mean(axis=0)
        scale = flat.std(axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)
        Z = ((S - self.center_) / self.scale_).astype(np.float32)
        rng = check_random_state(self.random_state)
        seed = int(rng.randint(np.iinfo(np.int32).max))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            lstm = torch.nn.LSTM(C, self.n_units, batch_first=True)
            head = torch.nn.Linear(self.n_units, C)
            params = list(lstm.parameters()) + list(head.parameters())
            opt = torch.optim.Adam(params, lr=self.learning_rate)
            inputs = torch.from_numpy(Z[:, :-1])
            targets = torch.from_numpy(Z[:, 1:])
            w = self.n_warmup
            self.loss_curve_ = []
            for _ in range(self.n_epochs):
                order = rng.permutation(Z.shape[0])
                total = 0.0
                for start in range(0, len(order), self.batch_size):
                    idx = torch.from_numpy(order[start : start + self.batch_size])
                    out, _ = lstm(inputs[idx])
                    loss = torch.mean((head(out)[:, w:] - targets[idx][:, w:]) ** 2)
                    opt.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(params, 1.0)
                    opt.step()
                    total += float(loss.detach()) * len(idx)
                self.loss_curve_.append(total / Z.shape[0])
        to_np = lambda t: t.detach().numpy().astype(np.float64).copy()  # noqa: E731
        self.weights_ = {
            "W_ih": to_np(lstm.weight_ih_l0),
            "W_hh": to_np(lstm.weight_hh_l0),
            "b": to_np(lstm.bias_ih_l0) + to_np(lstm.bias_hh_l0),
            "W_out": to_np(head.weight),
            "b_out": to_np(head.bias),
        }
        self.n_features_in_ = C
        self.n_weights_ = int(sum(p.numel() for p in params))
        return self

    def _cell(self, u, h, c):
        wt = self.weights_
        U = self.n_units
        g = u @ wt["W_ih"].T + h @ wt["W_hh"].T + wt["b"]
        i, f, z, o = _sigmoid(g[:, :U]), _sigmoid(g[:, U : 2 * U]), np.tanh(g[:, 2 * U : 3 * U]), _sigmoid(g[:, 3 * U :])
        c = f * c + i * z
        h = o * np.tanh(c)
        return h, c

    def predict(self, X):
        """Prime on each primer and roll out ``horizon`` steps."""
        X3, was_2d = self._check_predict_windows(X)
        Z = (X3 - self.center_) / self.scale_
        n = Z.shape[0]
        h = np.zeros((n, self.n_units))
        c = np.zeros((n, self.n_units))
        for t in range(Z.shape[1]):
            h, c = self._cell(Z[:, t], h, c)
        wt = self.weights_
        out = np.empty((n, self.horizon, self.n_features_in_))
        for k in range(self.horizon):
            y = h @ wt["W_out"].T + wt["b_out"]
            out[:, k] = y
            if k + 1 < self.horizon:
                h, c = self._cell(y, h, c)
        out = out * self.scale_ + self.center_
        return out[0] if was_2d else out
