"""NVARForecaster against reservoirpy 0.4.2's ``NVAR(delay, order, strides) >> Ridge``.

Run: ``PYTHONPATH=. python benchmarks/bench_nvar.py`` (about 45 s on the 2-core machine:
Lorenz-63 with 600, 2000 and 10,000 training steps, Mackey-Glass with 4000, 9 fit
repeats, 40 test origins); ``--quick`` (about 15 s: 600 and 2000 training steps, 3
repeats, 10 origins); ``--repeats`` sets the fit repeats. Needs reservoirpy
(``pip install -e ".[benchmark]"``). The fit times are of milliseconds: on a shared
machine their ratios move by a factor of up to 1.5 from run to run.

The same data for both libraries: Lorenz-63 from ``reservoirpy.datasets.lorenz``
(``h=0.025``, ``x0=[17.677, 12.931, 43.914]``, RK23, as reservoirpy's NVAR example) and
Mackey-Glass from ``sktactile.datasets.make_mackey_glass`` (tau=17, one sample per time
unit, the first 200 dropped), each standardised by the mean and deviation of its
training part before either library sees it. NVARForecaster standardises its input
itself, so its own standardisation is then the identity (to 1e-16), and its features are
the same numbers as reservoirpy's.

The same features: reservoirpy's ``NVAR`` (``reservoirpy/nodes/nvar.py``) computes the
linear part ``x(t), x(t - s), ..., x(t - (delay - 1) s)`` (newest first, channels side
by side) and the unique monomials of order ``order`` only (``combinations_with_replacement``
of the linear part, lexicographic), no constant; its ``Ridge`` (``fit_bias=True``) fits
an unpenalised bias on centred sums. ``NVARForecaster(delay, strides, order,
monomials="highest")`` computes ``[1, linear part, those monomials]`` with the constant
unpenalised: the same features and the same ridge problem. Each block prints the largest
difference of the feature rows (``nvar_features`` of the standardised series against the
states of reservoirpy's ``NVAR`` node), of the one-step readouts and of the one-step
predictions. reservoirpy is fitted on exactly our rows: inputs ``x[:-1]``, targets
``x[1:] - x[:-1]`` (the change, our ``target="delta"``), ``warmup = n_lags - 1`` (the
rows before its delay store is full).

The feature sets: Lorenz-63, the paper's ``NVAR(delay=2, order=2, strides=1)`` (28
features with the constant, ridge 2.5e-6 as in reservoirpy's example); Mackey-Glass,
``NVAR(delay=4, order=2, strides=5)`` (15 features; at order 2 "all" and "highest" are
the same set) and ``NVAR(delay=8, order=3, strides=2)`` with reservoirpy's cubic
monomials only (129 features), both at ridge 1e-6; and, ours alone, that delay and order
with every monomial of order 2 and 3 (``monomials="all"``, 165 features), which
reservoirpy's ``NVAR`` cannot express.

Figures printed, per system and feature set, for

(a) reservoirpy ``NVAR >> Ridge(ridge=alpha)``, run generatively (its prediction of the
    change added to the last frame, fed back, for ``horizon`` steps, as in its example);
(b) ``NVARForecaster(strategy="recursive", alphas=[alpha])`` (the same one-step readout,
    rolled out by ``predict``);
(c) ``NVARForecaster(strategy="direct", alphas=[alpha])`` (one readout to all
    ``horizon`` steps, fitted on every training window);
(b', c') the same two with the ridge strength chosen by held-out error from the default
    candidates (``alphas=None``: ``logspace(-4, 6, 21)``; by held-out rollouts for the
    recursive strategy), reported apart (a different ridge strength);

- one-step NRMSE: the first forecast step from every test step (teacher-forced);
- the multi-step NRMSE over ``horizon`` steps (Lorenz: 44 steps, one Lyapunov time
  ``1 / 0.906``; Mackey-Glass: 300 steps) from evenly spaced test origins; NRMSE is the
  RMSE in training standard deviations (every channel weighs alike); "diverged" where a
  rollout left the float range;
- the fit time, median of ``--repeats`` fits (a new model each time, the models of a block
  in turn within each repeat; BLAS limited to one thread for every model): reservoirpy's
  node construction and ``fit``; ours without the interval calibration
  (``calibration_skipped``: the same work as reservoirpy's fit, features and readout)
  and as ``fit`` runs by default (with the held-out calibration of
  ``predict_interval``); and the ratio of reservoirpy's fit time to ours, measured in
  the same run.

The issue's goals (#36): our NVAR error at most reservoirpy's with the same features,
and its fit at least 10 times faster; the last lines say, for each block, whether they
are met.
"""

import argparse
import time
import warnings

import numpy as np

from sktactile.datasets import make_mackey_glass
from sktactile.nvar import NVARForecaster, nvar_features
from sktactile.utils import limit_blas_threads
from sktactile.utils._conformal import calibration_skipped

LYAPUNOV_STEPS = 44  # 1 / (0.906 * 0.025): one Lyapunov time of Lorenz-63 at h = 0.025


def nrmse(pred, truth):
    with np.errstate(over="ignore", invalid="ignore"):
        e = float(np.sqrt(np.mean((pred - truth) ** 2)))
    return e if np.isfinite(e) else np.inf


def lorenz_series(n):
    from reservoirpy.datasets import lorenz

    return lorenz(n, x0=[17.677, 12.931, 43.914], h=0.025, method="RK23")


def mackey_glass_series(n):
    return make_mackey_glass(n, n_discard=200)


def standardised(series, n_train):
    mu, sd = series[:n_train].mean(axis=0), series[:n_train].std(axis=0)
    return (series - mu) / sd


class Reservoirpy:
    """reservoirpy's ``NVAR >> Ridge``, fitted on the one-step changes of our rows."""

    def __init__(self, delay, strides, order, alpha):
        self.delay, self.strides, self.order, self.alpha = delay, strides, order, alpha
        self.k = (delay - 1) * strides + 1

    def fit(self, train):
        from reservoirpy.nodes import NVAR, Ridge

        self.model = NVAR(delay=self.delay, order=self.order, strides=self.strides) >> Ridge(
            ridge=self.alpha)
        self.model.fit(train[:-1], train[1:] - train[:-1], warmup=self.k - 1)
        return self

    def readout(self):
        """``[bias; Wout]``: the rows of our ``coef_`` (constant first)."""
        ridge = self.model.nodes[-1]
        return np.vstack([np.reshape(ridge.bias, (1, -1)), ridge.Wout])

    def one_step(self, test):
        """Predictions of ``test[k:]``, each from the true frames before it."""
        change = self.model.run(test[:-1])
        return (test[:-1] + change)[self.k - 1 :]

    def generate(self, test, origins, horizon):
        out = np.empty((origins.size, horizon, test.shape[1]))
        with np.errstate(over="ignore", invalid="ignore"):
            for i, t in enumerate(origins):
                u = test[t - 1] + self.model.run(test[t - self.k : t])[-1]
                out[i, 0] = u
                for h in range(1, horizon):
                    u = u + self.model.step(u)
                    out[i, h] = u
        return out


def ours(delay, strides, order, monomials, strategy, alphas, horizon):
    return NVARForecaster(delay, strides, order, monomials=monomials, strategy=strategy,
                          alphas=alphas, horizon=horizon)


def one_step_ours(model, test):
    k = model.n_lags_
    primers = np.lib.stride_tricks.sliding_window_view(test[:-1], k, axis=0)
    primers = np.moveaxis(primers, -1, 1)  # (n, k, C): the frames before each test step
    return model.predict(primers)[:, 0]


def multi_step_ours(model, test, origins):
    k = model.n_lags_
    return model.predict(np.stack([test[t - k : t] for t in origins]))


def fmt(x, width=10):
    return f"{'diverged':>{width}}" if not np.isfinite(x) else f"{x:>{width}.3e}"


def block(name, series, n_train, n_test, feature_set, alpha, horizon, repeats, n_origins,
          rpy_comparable=True):
    delay, strides, order, monomials = feature_set
    Z = standardised(series, n_train)
    train, test = Z[:n_train], Z[n_train : n_train + n_test]
    k = (delay - 1) * strides + 1
    origins = np.linspace(k, n_test - horizon, n_origins).round().astype(int)
    futures = np.stack([test[t : t + horizon] for t in origins])
    truth_one = test[k:]
    label = (f"NVAR(delay={delay}, order={order}, strides={strides})"
             + ("" if rpy_comparable else f", monomials={monomials!r}"))
    print(f"\n== {name}: {label}, {n_train} training steps, alpha={alpha:g}, "
          f"{origins.size} test origins, horizon {horizon} ==")
    # every fit timed in turn, repeat after repeat (a load that changes during the run
    # weighs on all alike), new models each time
    fits = {}
    rows = {}
    rpy = check = None
    if rpy_comparable:
        rpy = Reservoirpy(delay, strides, order, alpha).fit(train)
        fits["rpy"] = lambda: Reservoirpy(delay, strides, order, alpha).fit(train)
        rows["(a) reservoirpy NVAR >> Ridge, generative"] = [
            nrmse(rpy.one_step(test), truth_one),
            nrmse(rpy.generate(test, origins, horizon), futures), "rpy", None, alpha]
    for key, strategy, alphas in [("(b) ours, recursive", "recursive", [alpha]),
                                  ("(c) ours, direct", "direct", [alpha]),
                                  ("(b') ours, recursive, held-out alpha", "recursive", None),
                                  ("(c') ours, direct, held-out alpha", "direct", None)]:
        def make(s=strategy, a=alphas):
            return ours(delay, strides, order, monomials, s, a, horizon)

        def bare(make=make):
            with calibration_skipped():
                return make().fit(train)

        fits[key + " bare"] = bare
        fits[key + " full"] = lambda make=make: make().fit(train)
        model = make().fit(train)
        n_feat = model.n_nvar_features_
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a diverging rollout warns; its error says so
            one = nrmse(one_step_ours(model, test), truth_one)
            multi = nrmse(multi_step_ours(model, test, origins), futures)
        rows[key] = [one, multi, key + " bare", key + " full", model.alpha_]
        if key == "(b) ours, recursive":
            check = model
    times = {fit_name: [] for fit_name in fits}
    for _ in range(repeats):
        for fit_name, fit in fits.items():
            t0 = time.perf_counter()
            fit()
            times[fit_name].append(time.perf_counter() - t0)
    for row in rows.values():
        row[2] = float(np.median(times[row[2]]))
        row[3] = None if row[3] is None else float(np.median(times[row[3]]))
    print(f"{n_feat} features")
    if rpy is not None:
        C = train.shape[1]
        lin = np.concatenate([train[k - 1 - strides * j : train.shape[0] - strides * j]
                              for j in range(delay)], axis=1)
        from reservoirpy.nodes import NVAR

        states = NVAR(delay=delay, order=order, strides=strides).run(train)[k - 1 :]
        feats = nvar_features(lin.reshape(-1, delay * C), order, monomials=monomials)
        d_feat = float(np.max(np.abs(feats[:, 1:] - states)))
        W_rpy, W = rpy.readout(), check.coef_
        d_coef = float(np.max(np.abs(W_rpy - W)) / np.max(np.abs(W_rpy)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            d_one = float(np.max(np.abs(rpy.one_step(test) - one_step_ours(check, test))))
        print(f"same features: max |nvar_features - reservoirpy NVAR states| = {d_feat:.1e}; "
              f"one-step readouts differ by {d_coef:.1e} (relative), one-step predictions "
              f"by {d_one:.1e} (training std)")
    print(f"{'model':<40}{'1-step':>10}{f'{horizon}-step':>10}{'fit (as rpy)':>14}"
          f"{'rpy/ours':>10}{'fit (default)':>15}{'rpy/ours':>10}{'alpha':>10}")
    t_ref = rows["(a) reservoirpy NVAR >> Ridge, generative"][2] if rpy is not None else None
    for key, (one, multi, t_bare, t_full, a) in rows.items():
        ratio_bare = "" if t_ref is None or t_full is None else f"{t_ref / t_bare:.1f}x"
        ratio_full = "" if t_ref is None or t_full is None else f"{t_ref / t_full:.1f}x"
        full = "" if t_full is None else f"{1e3 * t_full:.2f} ms"
        print(f"{key:<40}{fmt(one)}{fmt(multi)}{1e3 * t_bare:>11.2f} ms{ratio_bare:>10}"
              f"{full:>15}{ratio_full:>10}{a:>10.1e}")
    if rpy is None:
        return None
    a, b = rows["(a) reservoirpy NVAR >> Ridge, generative"], rows["(b) ours, recursive"]
    return f"{name} {label}, {n_train} steps", a, b


def verdict(theirs, mine):
    """'<=' where our error is at most reservoirpy's (to a relative 1e-6), else '>'."""
    if not np.isfinite(theirs) and not np.isfinite(mine):
        return "both diverged"
    ok = mine <= theirs * (1 + 1e-6)
    return f"{'<=' if ok else '>'} ({mine / theirs:.6f})" if np.isfinite(theirs) else "<="


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="about 20 s")
    parser.add_argument("--repeats", type=int, default=None)
    args = parser.parse_args()
    repeats = args.repeats or (3 if args.quick else 9)
    n_origins = 10 if args.quick else 40
    lorenz_sizes = [600] if args.quick else [600, 2000, 10000]
    mg_sizes = [2000] if args.quick else [4000]
    verdicts = []
    with limit_blas_threads(1):
        # every training size ends where the one test segment (2000 steps) starts
        longest = max(lorenz_sizes)
        lz = lorenz_series(longest + 2000)
        for n in lorenz_sizes:
            verdicts.append(block("Lorenz-63", lz[longest - n :], n, 2000, (2, 1, 2, "all"),
                                  2.5e-6, LYAPUNOV_STEPS, repeats, n_origins))
        mg = mackey_glass_series(max(mg_sizes) + 3300)
        for n in mg_sizes:
            verdicts.append(block("Mackey-Glass", mg, n, 3300, (4, 5, 2, "all"), 1e-6, 300,
                                  repeats, n_origins))
            verdicts.append(block("Mackey-Glass", mg, n, 3300, (8, 2, 3, "highest"), 1e-6,
                                  300, repeats, n_origins))
            block("Mackey-Glass", mg, n, 3300, (8, 2, 3, "all"), 1e-6, 300, repeats,
                  n_origins, rpy_comparable=False)
    print("\n== Goals (#36): ours (b) against reservoirpy (a), the same features and alpha ==")
    print("error: ours <= reservoirpy's (ratio ours / reservoirpy); fit: reservoirpy's time / "
          "ours (goal >= 10x)")
    print(f"{'block':<62}{'1-step':>14}{'multi-step':>16}{'fit (as rpy)':>14}"
          f"{'fit (default)':>15}")
    for name, a, b in filter(None, verdicts):
        print(f"{name:<62}{verdict(a[0], b[0]):>14}{verdict(a[1], b[1]):>16}"
              f"{a[2] / b[2]:>13.1f}x{a[2] / b[3]:>14.1f}x")


if __name__ == "__main__":
    main()
