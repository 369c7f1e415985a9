"""Tests of PSOSampler, including optuna's own shipped sampler test cases."""

import os
import pathlib
import subprocess
import sys
import warnings

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from optuna.testing.pytest_samplers import (  # noqa: E402
    BasicSamplerTestCase,
    RelativeSamplerTestCase,
    SingleOnlySamplerTestCase,
)

from sktactile.model_selection import PSOSampler  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)


# -- optuna's shipped test cases ---------------------------------------------------------
class TestBasicPSOSampler(BasicSamplerTestCase):
    @pytest.fixture
    def sampler(self):
        return lambda: PSOSampler(n_particles=4, seed=0)


class TestRelativePSOSampler(RelativeSamplerTestCase):
    @pytest.fixture
    def sampler(self):
        return lambda: PSOSampler(n_particles=4, seed=0)


class TestSingleOnlyPSOSampler(SingleOnlySamplerTestCase):
    @pytest.fixture
    def sampler(self):
        return lambda: PSOSampler(n_particles=4, seed=0)


# -- behaviour ---------------------------------------------------------------------------
def _quadratic(trial):
    x = trial.suggest_float("x", -5.0, 5.0)
    y = trial.suggest_float("y", 1e-3, 1e3, log=True)
    n = trial.suggest_int("n", 0, 10)
    return (x - 1.0) ** 2 + (np.log10(y) - 1.0) ** 2 + (n - 7) ** 2


def _params(study):
    return [t.params for t in study.trials]


def test_converges_and_respects_types():
    study = optuna.create_study(sampler=PSOSampler(n_particles=8, seed=1))
    study.optimize(_quadratic, n_trials=200)
    assert study.best_value < 1e-3
    assert study.best_params["n"] == 7
    assert abs(study.best_params["x"] - 1.0) < 0.03
    for t in study.trials:
        assert type(t.params["n"]) is int and type(t.params["x"]) is float


def test_maximize_direction():
    study = optuna.create_study(direction="maximize", sampler=PSOSampler(seed=0))
    study.optimize(lambda t: -((t.suggest_float("x", -3.0, 3.0) + 2.0) ** 2), n_trials=150)
    assert abs(study.best_params["x"] + 2.0) < 0.01


def test_same_seed_same_study():
    runs = []
    for _ in range(2):
        study = optuna.create_study(sampler=PSOSampler(n_particles=5, seed=3))
        study.optimize(_quadratic, n_trials=30)
        runs.append(_params(study))
    assert runs[0] == runs[1]
    other = optuna.create_study(sampler=PSOSampler(n_particles=5, seed=4))
    other.optimize(_quadratic, n_trials=30)
    assert _params(other) != runs[0]


def test_first_generation_is_a_latin_hypercube():
    n = 6
    study = optuna.create_study(sampler=PSOSampler(n_particles=n, seed=0))
    study.optimize(
        lambda t: t.suggest_float("x", 0.0, 6.0) + t.suggest_float("y", 0.0, 6.0), n_trials=n
    )
    for name in ("x", "y"):
        cells = sorted(int(t.params[name]) for t in study.trials)  # unit cells of width 1
        assert cells == list(range(n))


def _stored(trial, name):
    """[x, v] of a parameter: relative ones in one dict, independent ones per name."""
    relative = trial.system_attrs.get("sktactile_pso", {})
    return relative.get(name) or trial.system_attrs[f"sktactile_pso:{name}"]


def test_swarm_state_is_stored_in_trial_system_attrs():
    study = optuna.create_study(sampler=PSOSampler(n_particles=4, velocity_clamp=0.3, seed=0))
    study.optimize(_quadratic, n_trials=12)
    # trial 0 has no completed trial to infer a search space from: sampled independently
    assert "sktactile_pso:x" in study.trials[0].system_attrs
    assert set(study.trials[1].system_attrs["sktactile_pso"]) == {"x", "y", "n"}
    for t in study.trials:
        for name in ("x", "y", "n"):
            x, v = _stored(t, name)
            assert 0.0 <= x <= 1.0 and abs(v) <= 0.3 + 1e-12
        # the stored unit position decodes to the suggested value
        x_unit = _stored(t, "x")[0]
        assert t.params["x"] == pytest.approx(-5.0 + 10.0 * x_unit)


def test_swarm_survives_a_journal_storage_and_a_new_sampler(tmp_path):
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    reference = optuna.create_study(sampler=PSOSampler(n_particles=5, seed=7))
    reference.optimize(_quadratic, n_trials=40)

    path = str(tmp_path / "journal.log")
    storage = JournalStorage(JournalFileBackend(path))
    study = optuna.create_study(
        study_name="s", storage=storage, sampler=PSOSampler(n_particles=5, seed=7)
    )
    study.optimize(_quadratic, n_trials=17)
    del study
    # a new process would do exactly this: open the storage, new sampler object, continue
    storage = JournalStorage(JournalFileBackend(path))
    resumed = optuna.load_study(
        study_name="s", storage=storage, sampler=PSOSampler(n_particles=5, seed=7)
    )
    resumed.optimize(_quadratic, n_trials=23)
    assert _params(resumed) == _params(reference)


_WORKER = """
import optuna, sys
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from sktactile.model_selection import PSOSampler
optuna.logging.set_verbosity(optuna.logging.WARNING)

def objective(trial):
    x = trial.suggest_float("x", -5.0, 5.0)
    y = trial.suggest_float("y", 1e-3, 1e3, log=True)
    n = trial.suggest_int("n", 0, 10)
    return (x - 1.0) ** 2 + (__import__("math").log10(y) - 1.0) ** 2 + (n - 7) ** 2

storage = JournalStorage(JournalFileBackend(sys.argv[1]))
study = optuna.load_study(study_name="shared", storage=storage,
                          sampler=PSOSampler(n_particles=6, seed=11))
study.optimize(objective, n_trials=int(sys.argv[2]))
"""


def test_several_processes_share_one_swarm(tmp_path):
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    path = str(tmp_path / "journal.log")
    storage = JournalStorage(JournalFileBackend(path))
    optuna.create_study(study_name="shared", storage=storage)
    root = str(pathlib.Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    procs = [
        subprocess.Popen([sys.executable, "-c", _WORKER, path, "40"], env=env, cwd=root)
        for _ in range(2)
    ]
    for p in procs:
        assert p.wait(timeout=120) == 0
    study = optuna.load_study(study_name="shared", storage=JournalStorage(JournalFileBackend(path)))
    trials = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert len(trials) == 80
    assert all(_stored(t, "x") is not None for t in trials)
    # one swarm: the best of 80 shared trials beats the median first-generation trial
    first = sorted(t.value for t in trials if t.number < 6)
    assert study.best_value < first[len(first) // 2]
    assert study.best_value < 0.5


def test_conditional_parameters_use_independent_swarm_steps():
    def objective(trial):
        kind = trial.suggest_categorical("kind", ["a", "b"])
        if kind == "a":
            return (trial.suggest_float("xa", -2.0, 2.0) - 1.0) ** 2
        return 1.0 + (trial.suggest_float("xb", -2.0, 2.0)) ** 2

    study = optuna.create_study(sampler=PSOSampler(n_particles=4, seed=0))
    study.optimize(objective, n_trials=80)
    assert study.best_params["kind"] == "a"
    assert abs(study.best_params["xa"] - 1.0) < 0.05


def test_partial_fixed_sampler_and_enqueued_trials():
    study = optuna.create_study(sampler=PSOSampler(n_particles=3, seed=0))
    study.enqueue_trial({"x": 1.0, "y": 10.0, "n": 7})
    study.optimize(_quadratic, n_trials=10)
    assert study.trials[0].value == 0.0
    assert study.best_value == 0.0  # the enqueued optimum is kept as the global best
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        study.sampler = optuna.samplers.PartialFixedSampler({"n": 3}, study.sampler)
    study.optimize(_quadratic, n_trials=5)
    assert all(t.params["n"] == 3 for t in study.trials[-5:])


def test_swarm_survives_an_rdb_storage(tmp_path):
    pytest.importorskip("sqlalchemy")
    url = f"sqlite:///{tmp_path / 'study.db'}"
    reference = optuna.create_study(sampler=PSOSampler(n_particles=4, seed=5))
    reference.optimize(_quadratic, n_trials=20)
    study = optuna.create_study(
        study_name="r", storage=url, sampler=PSOSampler(n_particles=4, seed=5)
    )
    study.optimize(_quadratic, n_trials=9)
    resumed = optuna.load_study(
        study_name="r", storage=url, sampler=PSOSampler(n_particles=4, seed=5)
    )
    resumed.optimize(_quadratic, n_trials=11)
    assert _params(resumed) == _params(reference)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"n_particles": 0}, ValueError, "n_particles must be >= 1"),
        ({"n_particles": 2.5}, TypeError, "n_particles must be an integer"),
        ({"seed": -1}, ValueError, "seed must be None or an integer"),
        ({"social": 5.0}, ValueError, "social must be in"),
    ],
)
def test_bad_arguments(kwargs, error, message):
    with pytest.raises(error, match=message):
        PSOSampler(**kwargs)
