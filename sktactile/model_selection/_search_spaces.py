"""Ready search spaces: the ranges of the paper's Tables I and II, the spaces of NVAR and
the lagged ridge, and the list of spaces that lets a search choose between them."""

import numbers

__all__ = [
    "audio_esn_space",
    "lagged_ridge_space",
    "model_family_spaces",
    "nvar_space",
    "tactile_esn_space",
]

# Lower bounds of 0 in the paper replaced by small positive values where the estimator
# needs a strictly positive value.
_EPS_LEAK = 0.01
_EPS_TIME_CONSTANT = 0.01
_EPS_SCALING = 1e-4


def tactile_esn_space(*, n_time_constant_groups=0, strategy="direct", prefix=""):
    """Search space of the tactile ESN (the paper's Table I), for one forecasting strategy.

    ================  ===========================  ==========================
    parameter         paper range                  here
    ================  ===========================  ==========================
    spectral_radius   0.01 - 1                     ``(0.01, 1.0)``
    input_scaling     0.0001 - 10                  ``(1e-4, 10.0, "log")``
    noise             0.0 - 0.3                    ``(0.0, 0.3)``
    leak_rate         0 - 1                        ``(0.01, 1.0)``
    time_constants    0 - 1 (per group)            ``(0.01, 1.0)`` per group
    connectivity      (no range given)             ``(0.01, 1.0, "log")``
    ================  ===========================  ==========================

    The space follows the estimator it tunes: the default, ``strategy="direct"``, is the
    space of :class:`~sktactile.esn.ESNRegressor`'s default (direct) strategy, so that
    ``PSOSearchCV(ESNRegressor(horizon=H), tactile_esn_space())`` tunes the estimator as
    it is. Beside Table I it searches the direct readout's settings:
    ``n_readout_frames`` in ``(1, 16)``, the number of last frames the readout reads,
    ``state_delays`` in ``(1, 16)``, the number of reservoir states it reads spread over
    the primer, and ``input_alpha_ratio`` in ``(1e-3, 1, "log")``, the penalty of the
    frames' weights relative to the states'. It has no ``alpha``: the estimator's
    ``alpha="auto"`` chooses the ridge strength from the data at each fit, and a
    searched ``alpha`` would replace that choice by a fixed number.

    ``strategy="recursive"`` gives the space of the paper's recursive strategy
    (``ESNRegressor(strategy="recursive")``): Table I and the ridge ``alpha`` in
    ``(1e-4, 1e4, "log")`` (not tuned in the paper), because the open-loop stability of
    the recursive rollout depends on it (a small ``alpha`` can make the closed loop
    diverge), and the search scores the rollout itself.

    The paper's lower bound 0 for the leakage and the time constants is replaced by 0.01:
    an ESN with leak rate or time constant 0 never updates its state. The paper lists the
    connectivity among the tuned parameters without a range; 0.01 - 1 (fraction of
    non-zero recurrent weights) on a log scale is used.

    Parameters
    ----------
    n_time_constant_groups : int, default=0
        Number of neuron groups with their own relative time constant. With 0 the
        ``time_constants`` parameter is not searched; with ``k > 0`` the keys
        ``time_constants[0]`` ... ``time_constants[k-1]`` are added and passed to the
        estimator as one tuple of ``k`` values in ``(0, 1]``.
    strategy : {"direct", "recursive"}, default="direct"
        The forecasting strategy of the estimator searched (see above): the default is
        that of :class:`~sktactile.esn.ESNRegressor`.
    prefix : str, default=""
        Prepended to every key, e.g. ``"esn__"`` for a Pipeline step named ``esn``.

    Returns
    -------
    param_distributions : dict
        Usable as ``PSOSearchCV(..., param_distributions=...)``.

    Examples
    --------
    >>> from sktactile.esn import ESNRegressor
    >>> from sktactile.model_selection import tactile_esn_space
    >>> space = tactile_esn_space()                    # for ESNRegressor's default strategy
    >>> sorted(space)[:3]
    ['connectivity', 'input_alpha_ratio', 'input_scaling']
    >>> space["n_readout_frames"], "alpha" in space
    ((1, 16), False)
    >>> ESNRegressor().strategy
    'direct'
    >>> recursive = tactile_esn_space(strategy="recursive")  # ESNRegressor(strategy="recursive")
    >>> recursive["alpha"]
    (0.0001, 10000.0, 'log')
    >>> space = tactile_esn_space(n_time_constant_groups=2)
    >>> space["input_scaling"]
    (0.0001, 10.0, 'log')
    >>> sorted(k for k in space if k.startswith("time"))
    ['time_constants[0]', 'time_constants[1]']
    """
    if not isinstance(n_time_constant_groups, int) or n_time_constant_groups < 0:
        raise ValueError(
            f"n_time_constant_groups must be an integer >= 0, got {n_time_constant_groups!r}."
        )
    if strategy not in ("recursive", "direct"):
        raise ValueError(f"strategy must be 'direct' or 'recursive', got {strategy!r}.")
    space = {
        "spectral_radius": (0.01, 1.0),
        "input_scaling": (_EPS_SCALING, 10.0, "log"),
        "noise": (0.0, 0.3),
        "leak_rate": (_EPS_LEAK, 1.0),
        "connectivity": (0.01, 1.0, "log"),
        "alpha": (1e-4, 1e4, "log"),
    }
    if strategy == "direct":
        del space["alpha"]
        space["n_readout_frames"] = (1, 16)
        space["state_delays"] = (1, 16)
        space["input_alpha_ratio"] = (1e-3, 1.0, "log")
    for k in range(n_time_constant_groups):
        space[f"time_constants[{k}]"] = (_EPS_TIME_CONSTANT, 1.0)
    return {prefix + key: value for key, value in space.items()}


def audio_esn_space(
    *,
    primer_s=1.5,
    n_mel_groups=4,
    n_fusion_weights=30,
    mel_prefix="mel__",
    esn_prefix="esn__",
    fusion_prefix="fusion__",
):
    """Search space of the audio ESN pipeline (the paper's Table II).

    ========================  ===================  ================================
    parameter                 paper range          here
    ========================  ===================  ================================
    Mel window_length (s)     0.1 - 0.9 x 1.5 s    ``(0.1 * primer_s, 0.9 * primer_s)``
    Mel overlap (fraction)    0.1 - 0.9            ``(0.1, 0.9)``
    ESN spectral_radius       0 - 1                ``(0.01, 1.0)``
    4 input scalings          0 - 1                ``(1e-4, 1.0)`` each
    ESN leak_rate             0 - 1                ``(0.01, 1.0)``
    30 fusion weights         0 - 1                ``(0.0, 1.0)`` each
    ========================  ===================  ================================

    Lower bounds of 0 are replaced by small positive values where the estimator needs a
    strictly positive value (spectral radius 0.01, input scalings 1e-4, leak rate 0.01);
    a fusion weight of 0 is valid (audio ignored at that step and channel).

    The per-group input scalings are the keys ``input_scaling[0]`` ...
    ``input_scaling[n_mel_groups - 1]`` (Mel bands 1-8, 9-16, 17-24, 25-32 for 32 bands),
    passed to the ESN as one tuple; the fusion weights are ``weights[0]`` ...
    ``weights[n_fusion_weights - 1]`` (10 time steps x 3 dimensions), passed as one tuple.

    Parameters
    ----------
    primer_s : float, default=1.5
        Length of the audio primer in seconds (window lengths are fractions of it).
    n_mel_groups : int, default=4
        Number of groups of Mel bands with their own input scaling.
    n_fusion_weights : int, default=30
        Number of fusion ratio constants; 0 leaves the fusion step out.
    mel_prefix, esn_prefix, fusion_prefix : str
        Pipeline step prefixes of the Mel transformer, the audio ESN and the fusion.

    Returns
    -------
    param_distributions : dict
        Prefixed parameter name -> ``(low, high)`` bounds, for :class:`PSOSearchCV`.

    Examples
    --------
    >>> from sktactile.model_selection import audio_esn_space
    >>> space = audio_esn_space()
    >>> space["mel__window_length"]
    (0.15, 1.35)
    >>> len(space)  # 2 Mel + 2 ESN + 4 input scalings + 30 fusion weights
    38
    """
    if not primer_s > 0:
        raise ValueError(f"primer_s must be > 0 seconds, got {primer_s!r}.")
    space = {
        mel_prefix + "window_length": (round(0.1 * primer_s, 12), round(0.9 * primer_s, 12)),
        mel_prefix + "overlap": (0.1, 0.9),
        esn_prefix + "spectral_radius": (0.01, 1.0),
        esn_prefix + "leak_rate": (_EPS_LEAK, 1.0),
    }
    for k in range(n_mel_groups):
        space[f"{esn_prefix}input_scaling[{k}]"] = (_EPS_SCALING, 1.0)
    for k in range(n_fusion_weights):
        space[f"{fusion_prefix}weights[{k}]"] = (0.0, 1.0)
    return space


def _check_prefix(prefix):
    if not isinstance(prefix, str):
        raise TypeError(f"prefix must be a str, got {prefix!r}.")


def _check_int(name, value, low):
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}.")


def nvar_space(*, max_delay=2, max_strides=16, max_order=2, prefix=""):
    """Search space of :class:`~sktactile.nvar.NVARForecaster`.

    ============  ==========================================  =====================
    parameter     meaning                                     here
    ============  ==========================================  =====================
    delay         frames in the linear part                   ``(1, max_delay)``
    strides       steps between two of them                   ``(1, max_strides)``
    order         highest order of the monomials              ``(2, max_order)``
    ============  ==========================================  =====================

    The space follows the estimator it tunes: NVAR chooses its ridge strength from
    ``alphas`` by the held-out error at each fit, so ``alpha`` is not searched (as the
    ESN's ``alpha="auto"``); its feature map (``delay``, ``strides``, ``order``) is.
    ``strides`` is left out when ``max_delay`` is 1 (one frame has no spacing), and
    ``order`` when ``max_order`` is 2: the estimator's own order, the monomials of order
    2 (order 1 is a linear autoregression, the lagged ridge's family). The features grow
    as ``(delay * n_channels) ** order``: for the 39 tactile channels the defaults give
    at most 3,160 features (``delay=2``, ``order=2``); raise ``max_delay`` or
    ``max_order`` for a few channels only. A window reads ``(delay - 1) * strides + 1``
    frames, which the primers must hold.

    Parameters
    ----------
    max_delay : int, default=2
        Largest ``delay`` searched (from 1).
    max_strides : int, default=16
        Largest ``strides`` searched (from 1), as ``tactile_esn_space`` searches up to
        16 readout frames.
    max_order : int, default=2
        Largest ``order`` searched (from 2).
    prefix : str, default=""
        Prepended to every key, e.g. ``"model__"`` for a Pipeline step named ``model``.

    Returns
    -------
    param_distributions : dict
        Usable as ``PSOSearchCV(NVARForecaster(...), param_distributions=...)``.

    See Also
    --------
    sktactile.nvar.NVARForecaster : The estimator this space tunes.
    model_family_spaces : This space beside the ESN's and the lagged ridge's.

    Examples
    --------
    >>> from sktactile.model_selection import nvar_space
    >>> nvar_space()
    {'delay': (1, 2), 'strides': (1, 16)}
    >>> nvar_space(max_delay=1, max_order=3, prefix="model__")
    {'model__delay': [1], 'model__order': (2, 3)}
    """
    _check_int("max_delay", max_delay, 1)
    _check_int("max_strides", max_strides, 1)
    _check_int("max_order", max_order, 2)
    _check_prefix(prefix)
    # delay=1 is a fixed value where nothing else is searched: NVAR's default is 2
    space = {"delay": (1, int(max_delay)) if max_delay > 1 else [1]}
    if max_delay > 1:
        space["strides"] = (1, int(max_strides))
    if max_order > 2:
        space["order"] = (2, int(max_order))
    return {prefix + key: value for key, value in space.items()}


def lagged_ridge_space(*, prefix=""):
    """Search space of :class:`~sktactile.baselines.LaggedRidgeForecaster`: empty.

    The space follows the estimator it tunes, and the lagged ridge leaves nothing to a
    search: it chooses its number of last frames (from ``lags``) and its ridge strength
    (from ``alphas``) itself, by the held-out error over the training windows at each
    fit (one solve per candidate), as the ESN's ``alpha="auto"`` chooses ``alpha``; a
    searched ``lags`` or ``alpha`` would replace that choice by a fixed number.
    :class:`PSOSearchCV` evaluates a space without a searchable dimension once: with
    this empty space, the cross-validated score of the estimator as it is; in a list of
    spaces (:func:`model_family_spaces`), the lagged ridge is one candidate. Add a key
    to search a choice the estimator does not make (e.g. ``target``).

    Parameters
    ----------
    prefix : str, default=""
        Prepended to every key (there is none: kept so that every space of
        :func:`model_family_spaces` is built the same way).

    Returns
    -------
    param_distributions : dict
        An empty dict, usable as ``PSOSearchCV(..., param_distributions=...)``.

    See Also
    --------
    sktactile.baselines.LaggedRidgeForecaster : The estimator, which tunes itself.
    model_family_spaces : This space beside the ESN's and NVAR's.

    Examples
    --------
    >>> from sktactile.model_selection import lagged_ridge_space
    >>> lagged_ridge_space(prefix="model__")
    {}
    """
    _check_prefix(prefix)
    return {}


def _esn_family(horizon, prefix, n_reservoir, known_future, random_state):
    from sktactile.esn import ESNRegressor

    model = ESNRegressor(n_reservoir, horizon=horizon, known_future=known_future,
                         random_state=random_state)
    return model, tactile_esn_space(prefix=prefix)


def _deep_esn_family(horizon, prefix, n_reservoir, known_future, random_state):
    from sktactile.esn import ESNRegressor

    # the largest of 4, 3, 2 layers that divides the units; a time constant per layer
    n_layers = next((k for k in (4, 3, 2) if n_reservoir % k == 0), 1)
    model = ESNRegressor(n_reservoir, n_layers=n_layers, horizon=horizon,
                         known_future=known_future, random_state=random_state)
    space = tactile_esn_space(n_time_constant_groups=n_layers, prefix=prefix)
    # a layer of s units needs a few non-zero recurrent weights (about 3 / s of them)
    # to have a spectral radius at all: a sparser draw of a small layer is nilpotent
    size = n_reservoir // n_layers
    space[prefix + "connectivity"] = (min(1.0, 3.0 / size), 1.0, "log")
    space[prefix + "layer_scaling"] = (0.05, 2.0, "log")
    return model, space


def _esn_ensemble_family(horizon, prefix, n_reservoir, known_future, random_state):
    from sktactile.ensemble import ReservoirEnsembleForecaster
    from sktactile.esn import ESNRegressor

    # the default ESN's five draws averaged: one candidate (nothing searched), five fits
    member = ESNRegressor(n_reservoir, horizon=horizon, known_future=known_future)
    return ReservoirEnsembleForecaster(member, n_estimators=5,
                                       random_state=random_state), {}


def _nvar_family(horizon, prefix, n_reservoir, known_future, random_state):
    from sktactile.nvar import NVARForecaster

    return NVARForecaster(horizon=horizon, known_future=known_future), nvar_space(prefix=prefix)


def _lagged_ridge_family(horizon, prefix, n_reservoir, known_future, random_state):
    from sktactile.baselines import LaggedRidgeForecaster

    model = LaggedRidgeForecaster(horizon=horizon, known_future=known_future)
    return model, lagged_ridge_space(prefix=prefix)


# family name -> (forecaster, its space)
_FAMILIES = {
    "esn": _esn_family,
    "deep_esn": _deep_esn_family,
    "esn_ensemble": _esn_ensemble_family,
    "nvar": _nvar_family,
    "lagged_ridge": _lagged_ridge_family,
}


def model_family_spaces(*, horizon, step="model",
                        families=("esn", "deep_esn", "esn_ensemble", "nvar", "lagged_ridge"),
                        n_reservoir=100, known_future=None, random_state=None):
    """A list of spaces, one per model family, for a search that chooses the family.

    Each space sets the parameter ``step`` to one forecaster (a list of one value: a
    fixed estimator, cloned for every candidate) and searches that forecaster's own
    space under the prefix ``step + "__"``:

    * ``"esn"``: :class:`~sktactile.esn.ESNRegressor` (its default, direct strategy) and
      :func:`tactile_esn_space`;
    * ``"deep_esn"``: the same units in stacked layers (``n_layers``: the largest of 4,
      3 and 2 that divides ``n_reservoir``), :func:`tactile_esn_space` with one time
      constant per layer (a multi-timescale deep reservoir), ``layer_scaling`` in
      ``(0.05, 2, "log")`` and ``connectivity`` from ``3 / units per layer`` (a
      sparser small layer has no spectral radius to rescale);
    * ``"esn_ensemble"``: :class:`~sktactile.ensemble.ReservoirEnsembleForecaster` of
      five draws of the default ESN, nothing searched (one candidate, five fits): where
      the draws spread (few training trials) their average beats any one draw;
    * ``"nvar"``: :class:`~sktactile.nvar.NVARForecaster` and :func:`nvar_space`;
    * ``"lagged_ridge"``: :class:`~sktactile.baselines.LaggedRidgeForecaster` and
      :func:`lagged_ridge_space` (empty: one candidate).

    Pass the list as ``param_distributions`` of :class:`PSOSearchCV` over an estimator
    with a parameter ``step``, e.g. a Pipeline whose forecasting step is named
    ``"model"``: one swarm per space searches each family, the lagged ridge (nothing to
    search) is evaluated once, and ``best_params_[step]`` is the family that scores
    best (see the budget rule in :class:`PSOSearchCV`'s Notes). Every forecaster gets
    the same ``horizon`` and ``known_future``; for other settings, write the dicts
    yourself (each is ``{step: [forecaster], **its_space(prefix=step + "__")}``).

    Parameters
    ----------
    horizon : int
        Steps to forecast, given to every forecaster.
    step : str, default="model"
        The parameter of the searched estimator that holds the forecaster: a Pipeline
        step name (``"model"``, or ``"outer__model"`` for a nested one) or a
        meta-estimator's parameter.
    families : sequence of {"esn", "deep_esn", "esn_ensemble", "nvar", "lagged_ridge"}, \
default=("esn", "deep_esn", "esn_ensemble", "nvar", "lagged_ridge")
        The families, in the order of the list.
    n_reservoir : int, default=100
        Reservoir size of the ESN (the ESN's default).
    known_future : array-like of int, default=None
        Channels whose future is known (a planned motion), given to every forecaster
        (all three read it with the same meaning).
    random_state : int, RandomState instance or None, default=None
        The ESNs' ``random_state`` (their reservoir draw; the ensemble's draws of its
        members); NVAR and the lagged ridge draw nothing.

    Returns
    -------
    param_distributions : list of dict
        One space per family, usable as ``PSOSearchCV(..., param_distributions=...)``.

    See Also
    --------
    PSOSearchCV : The search over a list of spaces.

    Examples
    --------
    >>> from sktactile.model_selection import model_family_spaces
    >>> spaces = model_family_spaces(horizon=100, random_state=0)
    >>> [type(space["model"][0]).__name__ for space in spaces]  # doctest: +NORMALIZE_WHITESPACE
    ['ESNRegressor', 'ESNRegressor', 'ReservoirEnsembleForecaster', 'NVARForecaster',
     'LaggedRidgeForecaster']
    >>> spaces[1]["model"][0].n_layers, spaces[1]["model__layer_scaling"]
    (4, (0.05, 2.0, 'log'))
    >>> sorted(spaces[3])
    ['model', 'model__delay', 'model__strides']
    >>> spaces[4]
    {'model': [LaggedRidgeForecaster(horizon=100)]}
    """
    _check_int("horizon", horizon, 1)
    if not isinstance(step, str) or not step or step.endswith("_"):
        raise ValueError(
            f"step must be the name of the estimator's parameter that holds the forecaster "
            f"(e.g. a Pipeline step name, 'model'), got {step!r}."
        )
    families = [families] if isinstance(families, str) else list(families)
    unknown = [f for f in families if f not in _FAMILIES]
    if unknown or not families or len(set(families)) != len(families):
        raise ValueError(
            f"families must be distinct names among {list(_FAMILIES)}, got {families!r}."
        )
    prefix = step + "__"
    spaces = []
    for family in families:
        model, space = _FAMILIES[family](horizon, prefix, n_reservoir, known_future,
                                         random_state)
        spaces.append({step: [model], **space})
    return spaces
