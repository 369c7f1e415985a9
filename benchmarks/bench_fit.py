"""The cost of fitting (and so of tuning) the direct multi-step ridge readout.

Run: ``python benchmarks/bench_fit.py`` (all sections, about 15 minutes on the 2-core
machine, most of it the search in the Gram form); ``--sections 1 2`` for some;
``--no-before`` leaves out the Gram form where it is slow (the search).

Every fit computes its readout in one of two forms that give the same numbers
(``sktactile.utils._ridge_rows``): from the rows (``n x n`` kernels and target Grams,
when there are fewer rows than features) or from the Gram sums (``D x D``). The library
chooses by shape; "before" forces the Gram form, which every fit used before the row form
existed, in the same run.

Figures printed:

1. Fit of ``ESNRegressor(30, horizon=300)`` (the default, 397 features) and of the largest
   candidate of ``tactile_esn_space()`` (16 frames, 16 state delays: 1105 features) on the
   184 windows of the water quick set (``fetch_bottle_rotation("water", n_trials=4,
   n_rotations=3)``, stride 10; groups by trial: 4 folds): median seconds in each form,
   the ratio, the largest relative difference of the forecasts of the two forms, and
   scikit-learn's ``RidgeCV`` (the same 21 alphas, its GCV, ``gcv_mode="auto"``) on the
   fitted model's own feature rows and targets (11,700 columns) and on 16 x 39 of them,
   with the ratio of the fit to it.
2. Growth as the rows grow: the default's fit on 100 ... 20,000 windows of a synthetic
   39-channel quasi-periodic set (150-step primers, 300-step futures), seconds and
   seconds per 1000 rows, in the form the library chooses (and the other form beside it
   up to 2000 rows).
3. ``PSOSearchCV`` 8 particles x 4 iterations over ``tactile_esn_space()`` with
   ``GroupKFold(2)`` on the 92 windows of two water trials (the docs' search):
   seconds in each form.
4. The batch forecast of 4000 windows: the first and a later ``predict`` call.
"""

import argparse
import pathlib
import sys
import time

import numpy as np

from sktactile.esn import ESNRegressor
from sktactile.utils import _ridge_rows as ridge_rows

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_esn import median_time  # noqa: E402  (the timing helper of the ESN benchmark)

LARGEST = {"n_readout_frames": 16, "state_delays": 16, "input_alpha_ratio": 0.1}


def water_windows(n_trials=4):
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner, make_windows

    data = fetch_bottle_rotation("water", n_trials=n_trials, n_rotations=3)
    w = make_windows(data.tactile, n_primer=150, horizon=300, stride=10)
    sectioner = TekscanSectioner()
    return sectioner.fit_transform(w.X), sectioner.transform(w.y), w.groups


def _model_rows(model, X, y):
    """The feature rows and targets of the direct readout that ``model`` fitted."""
    U = model._standardize(np.concatenate([X, y], axis=1))
    first = X.shape[1]
    _, Z, Y = next(model._direct_rows(U, first, first, np.random.default_rng(0)))
    return Z, Y


def section_fit(repeats):
    from sklearn.linear_model import RidgeCV

    from sktactile.utils._ridge import default_alphas

    X, y, g = water_windows()
    print(f"\n1. Fit on the water quick set: {X.shape[0]} windows, groups by trial "
          f"({np.unique(g).size} folds), median of {repeats}")
    print(f"{'model':<34}{'features':>9}{'before (Gram)':>15}{'rows':>9}{'ratio':>8}"
          f"{'forecast diff':>15}{'RidgeCV K':>11}{'RidgeCV 624':>13}{'fit/RidgeCV':>12}")
    for name, params in [("ESNRegressor(30, horizon=300)", {}),
                         ("largest of tactile_esn_space()", LARGEST)]:
        times, preds = {}, {}
        for form in ("gram", None):
            with ridge_rows.forced_form(form):
                model = ESNRegressor(30, horizon=300, random_state=0, **params)
                model.fit(X, y, groups=g)  # compiles and warms
                times[form] = median_time(lambda m=model: m.fit(X, y, groups=g), repeats)
                preds[form] = model.predict(X[:20])
        diff = np.abs(preds[None] - preds["gram"]).max() / np.abs(preds["gram"]).max()
        Z, Y = _model_rows(model, X, y)
        F = Z[:, 1:]
        ridge_all = median_time(
            lambda F=F, Y=Y: RidgeCV(alphas=default_alphas()).fit(F, Y), repeats)
        ridge_624 = median_time(
            lambda F=F, Y=Y: RidgeCV(alphas=default_alphas()).fit(F, Y[:, :16 * 39]),
            repeats)
        print(f"{name:<34}{Z.shape[1]:>9}{times['gram']:>14.3f}s{times[None]:>8.3f}s"
              f"{times['gram'] / times[None]:>7.1f}x{diff:>15.1e}{ridge_all:>10.3f}s"
              f"{ridge_624:>12.3f}s{times[None] / ridge_624:>11.1f}x")


def section_growth(sizes, before_max):
    from sktactile.datasets._synthetic import make_quasi_periodic

    print("\n2. Growth with the rows: ESNRegressor(30, horizon=300) on synthetic windows "
          "(39 channels, 150 + 300 steps), 5 contiguous blocks")
    print(f"{'windows':>8}{'form':>6}{'fit':>9}{'per 1000':>10}{'other form':>12}")
    for n in sizes:
        series = make_quasi_periodic(n, 450, 39, random_state=0)
        X, y = series[:, :150], series[:, 150:]
        model = ESNRegressor(30, horizon=300, random_state=0)
        form = "rows" if ridge_rows.use_rows(n, 1 + 8 * 30 + 4 * 39, 300 * 39) else "Gram"
        repeats = 3 if n <= 2000 else 1
        t = median_time(lambda m=model, X=X, y=y: m.fit(X, y), repeats)
        before = ""
        if n <= before_max:
            with ridge_rows.forced_form("gram" if form == "rows" else "rows"):
                before = f"{median_time(lambda m=model, X=X, y=y: m.fit(X, y), repeats):>10.3f}s"
        print(f"{n:>8}{form:>6}{t:>8.3f}s{1000 * t / n:>9.3f}s{before:>11}")


def section_search(before):
    from sklearn.model_selection import GroupKFold

    from sktactile.model_selection import PSOSearchCV, tactile_esn_space

    X, y, g = water_windows()
    two = g < 2
    X, y, g = X[two], y[two], g[two]
    print(f"\n3. PSOSearchCV 8 x 4 over tactile_esn_space(), GroupKFold(2), "
          f"{X.shape[0]} windows of two trials")
    for form in (["gram"] if before else []) + [None]:
        with ridge_rows.forced_form(form):
            search = PSOSearchCV(ESNRegressor(30, horizon=300, random_state=0),
                                 tactile_esn_space(), n_particles=8, n_iter=4,
                                 cv=GroupKFold(2), random_state=0)
            t0 = time.perf_counter()
            search.fit(X, y, groups=g)
            dt = time.perf_counter() - t0
        label = "before (Gram)" if form else "chosen by shape"
        print(f"  {label:<16} {dt:8.1f} s   best score {search.best_score_:.4f}")


def section_predict():
    from sktactile.datasets._synthetic import make_quasi_periodic

    series = make_quasi_periodic(4000, 450, 39, random_state=1)
    X, y = series[:, :150], series[:, 150:]
    model = ESNRegressor(30, horizon=300, random_state=0).fit(X[:400], y[:400])
    t0 = time.perf_counter()
    model.predict(X)
    first = time.perf_counter() - t0
    later = median_time(lambda: model.predict(X), 3)
    print(f"\n4. predict of 4000 windows (374 MB of forecasts): first call {first:.3f} s, "
          f"later calls {later:.3f} s (median of 3)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-before", action="store_true",
                        help="leave out the Gram form's search (section 3)")
    parser.add_argument("--sizes", type=int, nargs="+",
                        default=[100, 200, 400, 1000, 2000, 5000, 10000, 20000])
    args = parser.parse_args()
    if 1 in args.sections:
        section_fit(args.repeats)
    if 2 in args.sections:
        section_growth(args.sizes, before_max=2000)
    if 3 in args.sections:
        section_search(before=not args.no_before)
    if 4 in args.sections:
        section_predict()


if __name__ == "__main__":
    main()
