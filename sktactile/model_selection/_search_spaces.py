"""Ready search spaces with the ranges of the paper's Tables I and II."""

__all__ = ["audio_esn_space", "tactile_esn_space"]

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
