"""Benchmark: PSOSampler against pyswarms GlobalBestPSO and optuna's CMA-ES.

10-D Sphere, Rastrigin, Rosenbrock and Ackley on their usual domains, 1000 evaluations,
median best value over 10 seeds, all measured side by side in one run. Also reports the
optimiser overhead per evaluation (objective excluded) of the ParticleSwarm core,
pyswarms, and the optuna samplers.

Run::

    PYTHONPATH=. python benchmarks/bench_pso.py             # full table (~3 min, 2 cores)
    PYTHONPATH=. python benchmarks/bench_pso.py --seeds 3   # quicker

(``PYTHONPATH=.`` only when sktactile is not installed.)

Needs ``pyswarms`` and ``cmaes`` (optuna's CmaEsSampler) besides optuna.
"""

import argparse
import time
import warnings

import numpy as np

from sktactile.model_selection import ParticleSwarm, PSOSampler

DIM = 10
BUDGET = 1000


def sphere(x):
    return np.sum(x**2, axis=-1)


def rastrigin(x):
    return 10.0 * x.shape[-1] + np.sum(x**2 - 10.0 * np.cos(2 * np.pi * x), axis=-1)


def rosenbrock(x):
    return np.sum(100.0 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (1 - x[..., :-1]) ** 2, axis=-1)


def ackley(x):
    d = x.shape[-1]
    return (
        -20.0 * np.exp(-0.2 * np.sqrt(np.sum(x**2, axis=-1) / d))
        - np.exp(np.sum(np.cos(2 * np.pi * x), axis=-1) / d)
        + 20.0
        + np.e
    )


PROBLEMS = {
    "Rastrigin": (rastrigin, -5.12, 5.12),
    "Rosenbrock": (rosenbrock, -5.0, 10.0),
    "Ackley": (ackley, -32.768, 32.768),
    "Sphere": (sphere, -5.12, 5.12),
}


def run_pyswarms(func, low, high, seed, options):
    import pyswarms as ps

    # pyswarms has no seed argument: it draws from numpy's global generator.
    np.random.seed(seed)  # noqa: NPY002
    n = 30
    opt = ps.single.GlobalBestPSO(
        n_particles=n,
        dimensions=DIM,
        options=options,
        bounds=(np.full(DIM, low), np.full(DIM, high)),
    )
    cost, _ = opt.optimize(func, iters=BUDGET // n, verbose=False)
    return float(cost)


def _optuna_objective(func, low, high):
    names = [f"x{i}" for i in range(DIM)]

    def objective(trial):
        x = np.array([trial.suggest_float(n, low, high) for n in names])
        return float(func(x))

    return objective


def run_optuna(sampler, func, low, high):
    import optuna

    study = optuna.create_study(sampler=sampler)
    study.optimize(_optuna_objective(func, low, high), n_trials=BUDGET)
    return study.best_value


def overhead_core(n_evals=20000, n_particles=10):
    swarm = ParticleSwarm(
        {f"x{i}": (-5.0, 5.0) for i in range(DIM)}, n_particles=n_particles, random_state=0
    )
    values = np.zeros(n_particles)
    t0 = time.perf_counter()
    for _ in range(n_evals // n_particles):
        swarm.ask()
        swarm.tell(values)
    return (time.perf_counter() - t0) / n_evals


def overhead_pyswarms(n_evals=30000):
    import pyswarms as ps

    opt = ps.single.GlobalBestPSO(
        n_particles=30, dimensions=DIM, options={"c1": 0.5, "c2": 0.3, "w": 0.9}
    )
    t0 = time.perf_counter()
    opt.optimize(lambda x: np.zeros(x.shape[0]), iters=n_evals // 30, verbose=False)
    return (time.perf_counter() - t0) / n_evals


def overhead_optuna(sampler, n_trials=1000):
    import optuna

    study = optuna.create_study(sampler=sampler)
    objective = _optuna_objective(lambda x: 0.0, -5.0, 5.0)
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=n_trials)
    return (time.perf_counter() - t0) / n_trials


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args(argv)

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)

    methods = {
        "PSOSampler (defaults)": lambda f, lo, hi, s: run_optuna(PSOSampler(seed=s), f, lo, hi),
        "pyswarms README (w=.9 c1=.5 c2=.3)": lambda f, lo, hi, s: run_pyswarms(
            f, lo, hi, s, {"c1": 0.5, "c2": 0.3, "w": 0.9}
        ),
        "pyswarms Clerc (w=.7298 c=1.49618)": lambda f, lo, hi, s: run_pyswarms(
            f, lo, hi, s, {"c1": 1.49618, "c2": 1.49618, "w": 0.7298}
        ),
        "optuna CmaEsSampler": lambda f, lo, hi, s: run_optuna(
            optuna.samplers.CmaEsSampler(seed=s), f, lo, hi
        ),
    }
    seeds = range(args.seeds)
    table = {}
    times = {}
    for method, run in methods.items():
        t0 = time.perf_counter()
        for problem, (func, low, high) in PROBLEMS.items():
            table[method, problem] = float(np.median([run(func, low, high, s) for s in seeds]))
        times[method] = time.perf_counter() - t0

    print(f"\n{DIM}-D, {BUDGET} evaluations, median best value over {args.seeds} seeds")
    print("(pyswarms: 30 particles x 33 iterations = 990 evaluations)\n")
    header = f"{'method':38s}" + "".join(f"{p:>12s}" for p in PROBLEMS) + f"{'time (s)':>10s}"
    print(header)
    print("-" * len(header))
    for method in methods:
        row = "".join(f"{table[method, p]:12.4g}" for p in PROBLEMS)
        print(f"{method:38s}{row}{times[method]:10.1f}")

    pso = "PSOSampler (defaults)"
    ahead = all(
        table[pso, p] < table[m, p] for p in PROBLEMS for m in methods if m.startswith("pyswarms")
    )
    print(f"\nPSOSampler ahead of both pyswarms settings on all four: {ahead}")
    cma = "optuna CmaEsSampler"
    print(
        "PSOSampler / CMA-ES ratio: "
        + ", ".join(f"{p} {table[pso, p] / table[cma, p]:.3g}" for p in PROBLEMS)
    )

    print("\nOptimiser overhead per evaluation (objective excluded):")
    print(f"  ParticleSwarm core (ask/tell, 10 particles): {overhead_core() * 1e6:8.2f} us")
    print(f"  pyswarms GlobalBestPSO (30 particles):       {overhead_pyswarms() * 1e6:8.2f} us")
    rs = overhead_optuna(optuna.samplers.RandomSampler(seed=0))
    ps_ = overhead_optuna(PSOSampler(seed=0))
    print(f"  optuna RandomSampler (optuna's own cost):    {rs * 1e3:8.3f} ms per trial")
    print(f"  optuna PSOSampler:                           {ps_ * 1e3:8.3f} ms per trial")


if __name__ == "__main__":
    main()
