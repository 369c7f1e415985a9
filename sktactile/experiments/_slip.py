"""Slip anticipation on the open palm (the paper's Section III-E and Table IV).

A bottle lies on the open palm while the wrist tilts it a little one way and then far the
other way, until it slides off. A controller feeds each 10 ms tactile frame to a streaming
ESN forecaster and closes the fingers as soon as the forecast of the next ``H`` frames
crosses the slip rule (palm force under 1 N, or palm centre of pressure within 5 mm of the
palm's edge). :func:`slip_anticipation_study` counts early, on-time and late closings for
forecast horizons of 10, 30 and 50 ms, beside a controller without prediction.

The rule and the controller are library code (:mod:`sktactile.control`, usable on a robot
without a simulator) and the trial plot is :func:`sktactile.plotting.plot_slip_trial`; this
module only orchestrates the study. mujoco (through
:class:`sktactile.datasets.OpenPalmSlipSimulation`) is imported inside the functions that
need it.
"""

import inspect
import numbers

import numpy as np
from sklearn.base import clone
from sklearn.utils import check_random_state

from sktactile.control import (  # noqa: F401  (slip_rule: the old name keeps working here)
    SLIP_EDGE_MM,
    SLIP_FORCE_N,
    SlipController,
    slip_margins,
    slip_rule,
)
from sktactile.plotting import plot_slip_trial  # noqa: F401  (the old name keeps working)
from sktactile.preprocessing._layout import check_layout

FRAME_S = 0.01  # the simulation's tactile frame period (100 Hz)
# The bottle counts as moving once its centre is this far from where it settled: ten times
# the elastic give of the soft skin seen while it rests under the first tilt (under 0.1 mm).
MOVING_MM = 1.0
OUTCOMES = ("early", "on_time", "late", "no_close")
_DIRECTIONS = ("thumb", "ring")
_TRAINING = ("held", "open")


# ---------------------------------------------------------------------------- one trial
def _palm_reader(layout):
    """Frames ``(..., n_taxels)`` -> palm ``(..., 3)`` channels, by a fitted sectioner."""
    from sktactile.preprocessing import TekscanSectioner

    sectioner = TekscanSectioner(layout).fit(np.zeros((1, layout.n_taxels)))
    p = 3 * layout.section_names.index("palm")
    return sectioner, slice(p, p + 3)


def run_slip_trial(controller, *, first_direction="thumb", seed=0, material="water",
                   simulation_params=None, close_at_step=None, return_trace=False):
    """Run one open-palm trial under a controller; classify its closing.

    The wrist program of :class:`~sktactile.datasets.OpenPalmSlipSimulation` runs to its
    end. After each 10 ms frame the controller sees the palm's 3 channels; the first time it
    asks to close, :meth:`~sktactile.datasets.OpenPalmSlipSimulation.close` is commanded
    (the fingers then take ``close_time_s`` to close) and the controller is no longer asked.

    Outcomes (``displacement`` is the distance of the bottle's centre, in the palm frame,
    from where it settled on the open palm before the program started):

    - ``"late"``: the simulation reports the bottle slipped (its centre passed the palm's
      edge or dropped below the palm) at any time before the program ends, whether the
      closing came too late or never came;
    - ``"early"``: not slipped, and the close command came while the displacement was still
      under 1 mm (``MOVING_MM``): the bottle was stable;
    - ``"on_time"``: not slipped, and the close command came once the bottle had moved
      1 mm or more: moving, but caught;
    - ``"no_close"``: not slipped and never closed (the program did not push it off).

    Parameters
    ----------
    controller : SlipController or None
        ``None`` runs the program without any closing (or only ``close_at_step``).
    first_direction : {"thumb", "ring"}, default="thumb"
        Side tilted down first.
    seed : int, default=0
        Seed of the trial (``OpenPalmSlipSimulation.reset``).
    material : str, default="water"
        Bottle content.
    simulation_params : dict, default=None
        Further keyword arguments of ``OpenPalmSlipSimulation`` (``close_time_s``, ...).
    close_at_step : int, default=None
        Command the closing after this frame regardless of the controller (diagnostics).
    return_trace : bool, default=False
        Add a ``"trace"`` entry with per-frame arrays (for :func:`~sktactile.plotting.plot_slip_trial`).

    Returns
    -------
    record : dict
        ``first_direction``, ``seed``, ``outcome``, ``slipped``, ``close_step`` and
        ``close_time_s`` (``None`` if never closed), ``slip_time_s`` (first frame reported
        slipped, ``None`` if never), ``moving_time_s`` (first frame with a displacement of
        ``MOVING_MM`` or more), ``displacement_at_close_mm``, ``phase_at_close``
        (``"first_tilt"`` before the second tilt starts, else ``"second_tilt"``) and
        ``horizon_ms`` (``0`` without prediction). The trace holds ``time_s``, ``palm``
        (n, 3), ``edge_mm``, ``displacement_mm``, ``forecast_min_force_n`` and
        ``forecast_min_edge_mm`` (NaN where no forecast was used) and the rule's thresholds.
    """
    from sktactile.datasets import OpenPalmSlipSimulation

    if first_direction not in _DIRECTIONS:
        raise ValueError(f"first_direction must be one of {_DIRECTIONS}, got {first_direction!r}.")
    if controller is not None and not isinstance(controller, SlipController):
        raise TypeError(
            f"controller must be a SlipController or None, got {type(controller).__name__}."
        )
    params = dict(simulation_params or {})
    for key in ("material", "first_direction", "hold_bottle", "random_state"):
        if key in params:
            raise ValueError(f"simulation_params must not set {key!r}: it is set by the study.")
    layout = controller.layout if controller is not None else check_layout(None)
    sectioner, palm_idx = _palm_reader(layout)
    sim = OpenPalmSlipSimulation(material, first_direction=first_direction, **params)
    frame = sim.reset(seed=int(seed))
    x0 = sim.bottle_position_mm()
    second_tilt_s = 0.4 * sim.program_s  # the wrist program's second ramp starts here
    if controller is not None:
        controller.reset()
    times, palms, disp, f_force, f_edge = [], [], [], [], []
    close_step = slip_step = moving_step = None
    disp_at_close = None
    step = 0
    while True:
        palm = sectioner.transform(frame[None])[0, palm_idx]
        d = float(np.linalg.norm(sim.bottle_position_mm() - x0))
        if moving_step is None and d >= MOVING_MM:
            moving_step = step
        if slip_step is None and sim.slipped:
            slip_step = step
        times.append(sim.time_s)
        palms.append(palm)
        disp.append(d)
        mf = me = np.nan
        if close_step is None:
            want = False
            if controller is not None:
                want = controller.update(palm)
                fc = controller.last_forecast
                if fc is not None:
                    force, edge = slip_margins(fc, layout=layout)
                    mf, me = float(force.min()), float(np.nanmin(edge))
            if close_at_step is not None and step >= close_at_step:
                want = True
            if want:
                sim.close()
                close_step = step
                disp_at_close = d
        f_force.append(mf)
        f_edge.append(me)
        if sim.done:
            break
        frame = sim.step()
        step += 1
    slipped = bool(sim.slipped)
    if slipped:
        outcome = "late"
    elif close_step is None:
        outcome = "no_close"
    elif disp_at_close < MOVING_MM:
        outcome = "early"
    else:
        outcome = "on_time"
    close_time = None if close_step is None else round(close_step * FRAME_S, 6)
    record = {
        "first_direction": first_direction,
        "seed": int(seed),
        "horizon_ms": 0 if controller is None or controller.horizon is None
        else int(round(controller.horizon * FRAME_S * 1000)),
        "outcome": outcome,
        "slipped": slipped,
        "close_step": close_step,
        "close_time_s": close_time,
        "slip_time_s": None if slip_step is None else round(slip_step * FRAME_S, 6),
        "moving_time_s": None if moving_step is None else round(moving_step * FRAME_S, 6),
        "displacement_at_close_mm": None if disp_at_close is None else round(disp_at_close, 3),
        "phase_at_close": None if close_time is None
        else ("first_tilt" if close_time < second_tilt_s else "second_tilt"),
    }
    if return_trace:
        palm_arr = np.asarray(palms)
        record["trace"] = {
            "time_s": np.asarray(times),
            "palm": palm_arr,
            "edge_mm": layout.edge_distance_mm(palm_arr[:, :2], "palm"),
            "displacement_mm": np.asarray(disp),
            "forecast_min_force_n": np.asarray(f_force),
            "forecast_min_edge_mm": np.asarray(f_edge),
            "force_threshold_n": controller.force_threshold_n if controller else SLIP_FORCE_N,
            "edge_threshold_mm": controller.edge_threshold_mm if controller else SLIP_EDGE_MM,
        }
    return record


def latest_catching_step(*, first_direction="thumb", seed=0, material="water",
                         simulation_params=None, max_step=None):
    """Latest frame after which a close command still keeps the bottle on the hand.

    Bisection over the closing frame between 0 and ``max_step`` (default: the frame at
    which the bottle slips when the hand never closes), assuming that closing earlier never
    loses a bottle that closing later would catch. About ``log2(max_step)`` simulations.

    Returns
    -------
    step : int or None
        ``None`` when even closing at frame 0 loses the bottle, or when the bottle never
        slips without closing (nothing to catch).
    """
    kw = {"first_direction": first_direction, "seed": seed, "material": material,
          "simulation_params": simulation_params}
    if max_step is None:
        free = run_slip_trial(None, **kw)
        if not free["slipped"]:
            return None
        max_step = int(round(free["slip_time_s"] / FRAME_S))
    lo, hi = 0, int(max_step)  # invariant: closing at lo catches, at hi does not
    if run_slip_trial(None, close_at_step=lo, **kw)["slipped"]:
        return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if run_slip_trial(None, close_at_step=mid, **kw)["slipped"]:
            hi = mid
        else:
            lo = mid
    return lo


# ---------------------------------------------------------------------------- training data
def record_slip_training(n_trials=20, *, material="water", training="held",
                         simulation_params=None, random_state=None, seeds=None):
    """Record the training trials of the slip study: palm channels of 5 s wrist programs.

    Trials alternate the first direction (thumb, ring, thumb, ...), as in the paper.

    Parameters
    ----------
    n_trials : int, default=20
        Number of recordings.
    material : str, default="water"
        Bottle content (one of :data:`sktactile.datasets.MATERIALS`).
    training : {"held", "open"}, default="held"
        ``"held"``: the bottle welded to the palm (``hold_bottle=True``), as in the paper;
        the whole program is kept. ``"open"``: the bottle free on the open palm, each
        recording cut just before the frame at which it slipped (what follows is an empty
        palm that the controller never needs to forecast). This is not the paper's protocol:
        these recordings show the bottle starting to slide.
    simulation_params : dict, default=None
        Further ``OpenPalmSlipSimulation`` arguments.
    random_state : int, RandomState instance or None, default=None
        Draws the trial seeds when ``seeds`` is not given.
    seeds : sequence of int, default=None
        Trial seeds (``len(seeds)`` must equal ``n_trials``).

    Returns
    -------
    recordings : list of ndarray of shape (n_frames_i, 3)
        Palm ``cop_x`` (mm), ``cop_y`` (mm), ``force`` (N) of each trial.
    finger_force_max_n : float
        Largest force on any finger section over all recordings (the open hand's fingers
        should carry nothing, which is why only the palm channels are kept).
    """
    from sktactile.datasets import OpenPalmSlipSimulation

    if training not in _TRAINING:
        raise ValueError(f"training must be one of {_TRAINING}, got {training!r}.")
    if not isinstance(n_trials, numbers.Integral) or isinstance(n_trials, bool) or n_trials < 1:
        raise ValueError(f"n_trials must be a positive integer, got {n_trials!r}.")
    if seeds is None:
        seeds = check_random_state(random_state).randint(0, 2**31 - 1, size=n_trials)
    elif len(seeds) != n_trials:
        raise ValueError(f"seeds must hold n_trials={n_trials} values, got {len(seeds)}.")
    layout = check_layout(None)
    sectioner, palm_idx = _palm_reader(layout)
    finger_force = np.zeros(3 * layout.n_sections, bool)
    finger_force[2::3] = True  # the force channel of every section but the palm
    finger_force[palm_idx] = False
    params = dict(simulation_params or {})
    out, finger_max = [], 0.0
    for i, seed in enumerate(seeds):
        sim = OpenPalmSlipSimulation(material, first_direction=_DIRECTIONS[i % 2],
                                     hold_bottle=training == "held", **params)
        frames = [sim.reset(seed=int(seed))]
        while not sim.done:
            frame = sim.step()
            if training == "open" and sim.slipped:
                break
            frames.append(frame)
        channels = sectioner.transform(np.asarray(frames))
        finger_max = max(finger_max, float(channels[:, finger_force].max()))
        out.append(channels[:, palm_idx])
    return out, finger_max


def default_forecaster(random_state=None):
    """The slip study's ESN (unfitted): 200 units, leaky, ridge ``alpha=10``, noise 0.01."""
    from sktactile.esn import ESNRegressor

    return ESNRegressor(200, spectral_radius=0.9, input_scaling=0.5, leak_rate=0.3,
                        alpha=10.0, noise=0.01, n_warmup=50, random_state=random_state)


def fit_slip_forecaster(recordings, *, horizon, n_primer=100, stride=10, forecaster=None,
                        random_state=None):
    """Fit an ESN forecaster of the palm channels on windows of the training recordings.

    Windows of ``n_primer + horizon`` frames every ``stride`` frames; the ESN learns
    one-step-ahead prediction on each (primer followed by its future) and forecasts in
    open loop. A forecaster whose ``fit`` takes ``groups`` gets the recording of each
    window, so that its interval calibration holds out whole recordings.

    Parameters
    ----------
    recordings : list of ndarray of shape (n_frames_i, 3)
        From :func:`record_slip_training`.
    horizon : int
        Longest forecast (frames) the study needs.
    n_primer : int, default=100
        Primer length (frames, 1 s: the slip study's protocol, with which its Table IV
        in the docs' results was measured; the library's other primers are 150 frames);
        must not be shorter than the ESN's ``n_warmup``.
    stride : int, default=10
    forecaster : ESNRegressor, default=None
        Unfitted template (cloned; its ``horizon`` is set); ``None``:
        :func:`default_forecaster`.
    random_state : int, RandomState instance or None, default=None
        Seed of the default forecaster's reservoir (ignored with ``forecaster``).

    Returns
    -------
    forecaster : fitted ESNRegressor
    """
    est = default_forecaster(random_state) if forecaster is None else clone(forecaster)
    est.set_params(horizon=int(horizon))
    if getattr(est, "n_warmup", 0) > n_primer:
        raise ValueError(
            f"n_primer={n_primer} is shorter than the forecaster's n_warmup={est.n_warmup}."
        )
    from sktactile.preprocessing import make_windows

    windows = make_windows(recordings, n_primer=n_primer, horizon=int(horizon),
                           stride=int(stride))
    if "groups" in inspect.signature(est.fit).parameters:
        # whole recordings held out: the interval calibration of predict_interval
        return est.fit(windows.X, windows.y, groups=windows.groups)
    return est.fit(windows.X, windows.y)


# ---------------------------------------------------------------------------- the study
def _counts(records):
    counts = {k: 0 for k in OUTCOMES}
    for r in records:
        counts[r["outcome"]] += 1
    return counts


def _summary(records, horizon_ms, free):
    row = {"horizon_ms": int(round(horizon_ms)), **_counts(records)}
    row["by_side"] = {d: _counts([r for r in records if r["first_direction"] == d])
                      for d in _DIRECTIONS}
    leads = []
    for r in records:
        f = free[(r["first_direction"], r["seed"])]
        if r["close_time_s"] is not None and f["slip_time_s"] is not None:
            leads.append(f["slip_time_s"] - r["close_time_s"])
    row["lead_s"] = {  # free-run slip time minus close command time, closed trials only
        "n": len(leads),
        "mean": round(float(np.mean(leads)), 4) if leads else None,
        "min": round(float(np.min(leads)), 4) if leads else None,
        "max": round(float(np.max(leads)), 4) if leads else None,
    }
    return row


def _check_horizons(horizons_ms):
    out = []
    for h in horizons_ms:
        if isinstance(h, bool) or not isinstance(h, numbers.Real) or not h > 0:
            raise ValueError(f"horizons_ms must be positive numbers of ms, got {h!r}.")
        steps = h / (FRAME_S * 1000)
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(
                f"horizon {h} ms is not a whole number of 10 ms tactile frames (100 Hz)."
            )
        out.append(int(round(steps)))
    if not out:
        raise ValueError("horizons_ms must hold at least one horizon.")
    return out


def _check_count(name, value):
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}.")
    return int(value)


def slip_anticipation_study(*, horizons_ms=(10, 30, 50), n_train=20, n_test_per_side=5,
                            material="water", training="open", n_primer=100,
                            forecaster=None, simulation_params=None, diagnose=False,
                            quick=False, random_state=0, verbose=0, risk=None,
                            adaptation_rate=0.0):
    """Table IV of the paper: early / on-time / late closings per forecast horizon.

    1. Record ``n_train`` training trials (:func:`record_slip_training`, 5 s programs,
       alternating first directions) and fit one ESN forecaster of the palm's 3 channels
       on windows of them (:func:`fit_slip_forecaster`), with the longest horizon.
    2. Draw ``n_test_per_side`` test seeds per first direction (thumb, ring), disjoint from
       the training seeds. Every controller runs the same test trials (a paired design):
       the "no prediction" reference (the rule on the measured frame) and, for each
       horizon, a :class:`~sktactile.control.SlipController` checking the rule on the measured frame and the
       forecast of the next ``H`` frames (one stream of the same ESN, ``stream(H)``).
    3. Each trial is classified by :func:`run_slip_trial` (early: closed while the bottle
       had moved under 1 mm from where it settled, not slipped; on time: closed once it
       had moved 1 mm or more, not slipped; late: it slipped; no_close: never closed and
       never slipped).

    Each test seed is also run once without any closing to get its free slip time; a
    row's ``lead_s`` is that slip time minus the close command time (how long before the
    slip the rule fired). With ``diagnose=True`` the study also finds, per test trial, the
    latest frame at which a close command still catches the bottle
    (:func:`latest_catching_step`), i.e. the lead a controller needs.

    Parameters
    ----------
    horizons_ms : sequence of int, default=(10, 30, 50)
        Forecast horizons, whole multiples of the 10 ms frame period.
    n_train : int, default=20
        Training recordings.
    n_test_per_side : int, default=5
        Test trials per first direction.
    material : str, default="water"
        Bottle content (one of :data:`sktactile.datasets.MATERIALS`).
    training : {"held", "open"}, default="open"
        Training recordings (see :func:`record_slip_training`). ``"held"`` is the paper's
        protocol (the bottle welded to the palm where it settled: about 8 N on the palm
        and a few mm of CoP motion); a forecaster trained on it never sees the CoP near
        the palm's edge, so its forecasts never cross the rule before the measured frame
        does (measured: the same closing times as without prediction). ``"open"``
        (open-palm recordings cut before the slip) is the default. With ``"held"``, the study
        refuses recordings in which the palm carries under ``SLIP_FORCE_N`` in median: a
        forecaster trained on an empty palm forecasts an empty palm, and the rule would
        close the hand at the first frame of every trial.
    n_primer : int, default=100
        Primer length (frames, 1 s: the protocol of the Table IV run in the docs'
        results, where the library's other primers are 150 frames); also the washout
        before the controller uses forecasts (passed to each
        :class:`~sktactile.control.SlipController`).
    forecaster : ESNRegressor, default=None
        Unfitted template; ``None``: :func:`default_forecaster`.
    simulation_params : dict, default=None
        Further ``OpenPalmSlipSimulation`` arguments for training and test trials.
    diagnose : bool, default=False
        Also compute the latest catching frame of each test trial (about 10 more
        simulations per trial).
    quick : bool, default=False
        A CI-sized run: at most 6 training trials and 1 test trial per side.
    random_state : int, RandomState instance or None, default=0
        Draws the seeds and the reservoir.
    verbose : int, default=0
        Print one line per controller.
    risk : float, default=None
        Also run, for each horizon and on the same test trials, the controller that
        acts on the forecast's interval (``SlipController(..., risk=risk)``: the lower
        force bound and the CoP bound nearer the edge of the interval of coverage
        ``1 - 2 * risk``); its rows are ``"slip_interval"``. None: the point rule only.
    adaptation_rate : float, default=0.0
        With ``risk``: the step of the stream's adaptive conformal inference.

    Returns
    -------
    results : dict
        Plain data (JSON-serialisable):

        - ``"slip"``: one row per horizon ``{"horizon_ms", "early", "on_time", "late",
          "no_close", "by_side": {"thumb": {...}, "ring": {...}}, "lead_s": {"n", "mean",
          "min", "max"}}``, totals over both sides (the rows of ``results.json``);
        - ``"slip_interval"`` (with ``risk``): the rows of the interval rule, one per
          horizon, on the same trials;
        - ``"no_prediction"``: the same row for the reference (``horizon_ms`` 0);
        - ``"trials"``: the record of every test trial under every controller;
        - ``"free_slip_time_s"``: ``{"thumb": [...], "ring": [...]}`` per test seed;
        - ``"required_lead_s"`` (``diagnose=True``): free slip time minus the latest
          catching close time, per side;
        - ``"config"``: the parameters, the seeds and ``training_finger_force_max_n``.

    Examples
    --------
    The study simulates (tens of MuJoCo trials), so the default test run skips this example;
    ``tests/test_slip_study.py`` runs it in the slow tier (``pytest -m slow``):

    >>> from sktactile.experiments import slip_anticipation_study
    >>> res = slip_anticipation_study(  # doctest: +SKIP
    ...     horizons_ms=(50,), n_train=2, n_test_per_side=1, training="open")
    >>> [sorted(row) for row in res["slip"]][0][:6]  # doctest: +SKIP
    ['by_side', 'early', 'horizon_ms', 'late', 'lead_s', 'no_close']
    >>> row = res["slip"][0]  # doctest: +SKIP
    >>> row["early"] + row["on_time"] + row["late"] + row["no_close"]  # doctest: +SKIP
    2
    """
    steps = _check_horizons(horizons_ms)
    n_train = _check_count("n_train", n_train)
    n_test_per_side = _check_count("n_test_per_side", n_test_per_side)
    n_primer = _check_count("n_primer", n_primer)
    if training not in _TRAINING:
        raise ValueError(f"training must be one of {_TRAINING}, got {training!r}.")
    if risk is not None and (isinstance(risk, bool) or not isinstance(risk, numbers.Real)
                             or not 0 < risk < 0.5):
        raise ValueError(f"risk must be a number in (0, 0.5) or None, got {risk!r}.")
    if quick:
        n_train, n_test_per_side = min(n_train, 6), min(n_test_per_side, 1)
    rng = check_random_state(random_state)
    n_seeds = n_train + 2 * n_test_per_side
    seeds = rng.randint(0, 2**31 - 1, size=n_seeds)
    while np.unique(seeds).size < n_seeds:  # keep training and test trials distinct
        seeds = rng.randint(0, 2**31 - 1, size=n_seeds)
    train_seeds = [int(s) for s in seeds[:n_train]]
    test_seeds = {"thumb": [int(s) for s in seeds[n_train : n_train + n_test_per_side]],
                  "ring": [int(s) for s in seeds[n_train + n_test_per_side :]]}
    esn_seed = int(rng.randint(0, 2**31 - 1))

    recordings, finger_max = record_slip_training(
        n_train, material=material, training=training, simulation_params=simulation_params,
        seeds=train_seeds,
    )
    median_force = float(np.median(np.concatenate([r[:, 2] for r in recordings])))
    if training == "held" and median_force < SLIP_FORCE_N:
        raise ValueError(
            f"The held training recordings carry no palm load (median palm force "
            f"{median_force:.2f} N, under the {SLIP_FORCE_N} N slip threshold): the "
            f"simulation's hold_bottle weld probably holds the bottle where it was placed, "
            f"above the skin, instead of where it settles on it. A forecaster "
            f"trained on them forecasts an empty palm and would close the hand at once in "
            f"every trial. Fix the held recordings, or pass training='open'."
        )
    est = fit_slip_forecaster(recordings, horizon=max(steps), n_primer=n_primer,
                              forecaster=forecaster, random_state=esn_seed)
    kw = {"material": material, "simulation_params": simulation_params}
    free = {(d, s): run_slip_trial(None, first_direction=d, seed=s, **kw)
            for d in _DIRECTIONS for s in test_seeds[d]}

    def run_all(controller):
        return [run_slip_trial(controller, first_direction=d, seed=s, **kw)
                for d in _DIRECTIONS for s in test_seeds[d]]

    trials = []
    reference = run_all(SlipController(n_primer=n_primer))
    trials += reference
    no_prediction = _summary(reference, 0, free)
    if verbose:
        print(f"[slip] no prediction: {_fmt_row(no_prediction)}")
    rows = []
    for h_ms, h in zip(horizons_ms, steps, strict=True):
        recs = run_all(SlipController(est, horizon=h, n_primer=n_primer))
        trials += recs
        rows.append(_summary(recs, h * FRAME_S * 1000, free))
        if verbose:
            print(f"[slip] {h_ms:g} ms: {_fmt_row(rows[-1])}")
    interval_rows = []
    if risk is not None:
        for h_ms, h in zip(horizons_ms, steps, strict=True):
            recs = run_all(SlipController(est, horizon=h, n_primer=n_primer, risk=risk,
                                          adaptation_rate=adaptation_rate))
            for r in recs:
                r["rule"] = "interval"
            trials += recs
            interval_rows.append(_summary(recs, h * FRAME_S * 1000, free))
            if verbose:
                print(f"[slip] {h_ms:g} ms, interval rule (risk {risk:g}): "
                      f"{_fmt_row(interval_rows[-1])}")
    results = {
        "slip": rows,
        "no_prediction": no_prediction,
        "trials": trials,
        "free_slip_time_s": {d: [free[(d, s)]["slip_time_s"] for s in test_seeds[d]]
                             for d in _DIRECTIONS},
        "config": {
            "horizons_ms": [int(round(h * FRAME_S * 1000)) for h in steps],
            "n_train": n_train, "n_test_per_side": n_test_per_side, "material": material,
            "training": training, "n_primer": n_primer,
            "force_threshold_n": SLIP_FORCE_N, "edge_threshold_mm": SLIP_EDGE_MM,
            "moving_threshold_mm": MOVING_MM, "train_seeds": train_seeds,
            "test_seeds": test_seeds, "training_finger_force_max_n": finger_max,
            "training_median_palm_force_n": median_force,
            "simulation_params": dict(simulation_params or {}),
        },
    }
    if risk is not None:
        results["slip_interval"] = interval_rows
        results["config"].update(risk=float(risk), adaptation_rate=float(adaptation_rate))
    if diagnose:
        req = {}
        for d in _DIRECTIONS:
            req[d] = []
            for s in test_seeds[d]:
                f = free[(d, s)]
                if f["slip_time_s"] is None:
                    req[d].append(None)
                    continue
                last = latest_catching_step(
                    first_direction=d, seed=s, max_step=round(f["slip_time_s"] / FRAME_S), **kw
                )
                req[d].append(None if last is None
                              else round(f["slip_time_s"] - last * FRAME_S, 4))
        results["required_lead_s"] = req
        if verbose:
            print(f"[slip] lead needed to catch the bottle (s): {req}")
    return results


def _fmt_row(row):
    sides = "; ".join(
        f"{d}: {c['early']}/{c['on_time']}/{c['late']}" for d, c in row["by_side"].items()
    )
    lead = row["lead_s"]["mean"]
    lead = "n/a" if lead is None else f"{lead:.3f} s"
    return (f"early {row['early']}, on time {row['on_time']}, late {row['late']}, "
            f"no close {row['no_close']} ({sides}); mean lead before free slip {lead}")
