"""Tests of the PSO core: search-space dimensions, the ask/tell swarm, ready spaces."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import loguniform, norm, randint, uniform

from sktactile.model_selection import (
    Categorical,
    Integer,
    ParticleSwarm,
    Real,
    audio_esn_space,
    check_search_space,
    tactile_esn_space,
)
from sktactile.model_selection._pso import (
    DEFAULT_COGNITIVE,
    DEFAULT_INERTIA,
    _initial_positions,
    _move,
    _velocity_update,
)


# -- dimensions -------------------------------------------------------------------------
def test_real_linear_and_log_decode_encode():
    lin = Real(-2.0, 6.0)
    np.testing.assert_allclose(lin.decode([0.0, 0.25, 1.0]), [-2.0, 0.0, 6.0])
    np.testing.assert_allclose(lin.encode([-2.0, 0.0, 6.0]), [0.0, 0.25, 1.0])
    log = Real(1e-4, 10.0, log=True)
    # log space: the unit midpoint is the geometric mean sqrt(1e-4 * 10) = 10 ** -1.5
    np.testing.assert_allclose(log.decode(0.5), 10**-1.5)
    np.testing.assert_allclose(log.decode(0.2), 10**-3.0)
    np.testing.assert_allclose(log.encode(log.decode([0.1, 0.7])), [0.1, 0.7])
    # out-of-range unit coordinates are clipped to the bounds
    assert lin.decode(1.5) == 6.0 and lin.decode(-0.5) == -2.0


def test_real_with_step_is_a_grid():
    dim = Real(-1.0, 1.0, step=0.5)  # 5 values, cells of width 1/5
    np.testing.assert_allclose(
        dim.decode([0.0, 0.19, 0.2, 0.5, 0.99, 1.0]), [-1.0, -1.0, -0.5, 0.0, 1.0, 1.0]
    )
    np.testing.assert_allclose(dim.encode([-1.0, 0.0]), [0.1, 0.5])


def test_integer_cells_and_log():
    dim = Integer(1, 4)  # four cells of width 0.25
    assert dim.decode([0.0, 0.2499, 0.25, 0.5, 0.99, 1.0]).tolist() == [1, 1, 2, 3, 4, 4]
    np.testing.assert_allclose(dim.encode([1, 4]), [0.125, 0.875])
    stepped = Integer(0, 10, step=5)
    assert stepped.decode([0.0, 0.5, 1.0]).tolist() == [0, 5, 10]
    log = Integer(1, 100, log=True)
    values = log.decode(np.linspace(0, 1, 101))
    assert values.min() == 1 and values.max() == 100
    # on a log scale small values get wider cells: value 1 takes more room than 99
    assert np.sum(values == 1) > np.sum(values == 99)
    assert log.decode(0.5) == round(np.exp(0.5 * (np.log(0.5) + np.log(100.5))))


def test_categorical_cells():
    dim = Categorical(["a", "b", "c"])
    assert dim.decode([0.0, 0.33, 0.34, 0.67, 1.0]).tolist() == ["a", "a", "b", "c", "c"]
    assert dim.encode("b") == pytest.approx(0.5)
    with pytest.raises(ValueError, match="not one of the choices"):
        dim.encode("z")


@pytest.mark.parametrize(
    "spec, message, error",
    [
        ((1.0, 0.5), "inverted bounds", ValueError),
        ((5, 2), "inverted bounds", ValueError),
        ((0.0, 1.0, "log"), "log-scale dimension needs low > 0", ValueError),
        ((1.0, 2.0, "linear"), "must be 'log'", ValueError),
        ((1.0,), r"\(low, high\)", ValueError),
        ((1.0, float("inf")), "finite", TypeError),
        ([], "at least one choice", ValueError),
        (norm(0, 1), "unsupported distribution scipy.stats.norm", TypeError),
        ("abc", "cannot search", TypeError),
    ],
)
def test_bad_specs_name_the_parameter(spec, message, error):
    with pytest.raises(error, match=message) as excinfo:
        check_search_space({"alpha": spec})
    assert "alpha" in str(excinfo.value)


def test_bad_space_containers():
    with pytest.raises(TypeError, match="list of dicts"):
        check_search_space([{"a": (0.0, 1.0)}])
    with pytest.raises(ValueError, match="empty"):
        check_search_space({})
    with pytest.raises(ValueError, match="without gaps"):
        check_search_space({"w[0]": (0.0, 1.0), "w[2]": (0.0, 1.0)})
    with pytest.raises(ValueError, match="both whole and by components"):
        check_search_space({"w": (0.0, 1.0), "w[0]": (0.0, 1.0)})


def test_scipy_distributions_translate_to_bounds():
    space = check_search_space(
        {"a": uniform(loc=1.0, scale=2.0), "b": loguniform(1e-3, 1e2), "c": randint(2, 5)}
    )
    a, b, c = space.dimensions
    assert isinstance(a, Real) and (a.low, a.high, a.log) == (1.0, 3.0, False)
    assert isinstance(b, Real) and (b.low, b.high, b.log) == (1e-3, 1e2, True)
    # randint's high is exclusive, Integer's is inclusive
    assert isinstance(c, Integer) and (c.low, c.high) == (2, 4)


def test_tuple_types_and_vector_assembly():
    space = check_search_space(
        {"n": (1, 5), "x": (0, 1.0), "w[1]": (0.0, 1.0), "w[0]": (10.0, 20.0), "k": ["p", "q"]}
    )
    assert isinstance(space.dimensions[0], Integer)  # both ints
    assert isinstance(space.dimensions[1], Real)  # one float
    assert space.estimator_param_names() == ["n", "x", "k", "w"]
    (params,) = space.decode(np.array([[0.0, 0.5, 0.5, 0.0, 0.9]]))
    assert params == {"n": 1, "x": 0.5, "k": "q", "w": (10.0, 0.5)}
    assert type(params["n"]) is int and type(params["x"]) is float


# -- kernels -----------------------------------------------------------------------------
def test_constriction_defaults_match_clerc():
    phi = 4.1
    chi = 2.0 / abs(2.0 - phi - np.sqrt(phi**2 - 4 * phi))
    assert DEFAULT_INERTIA == pytest.approx(chi, abs=1e-4)
    assert DEFAULT_COGNITIVE == pytest.approx(chi * phi / 2, abs=1e-4)


def test_velocity_update_by_hand():
    x, v = np.array([0.5]), np.array([0.1])
    out = _velocity_update(
        x,
        v,
        np.array([0.7]),
        np.array([0.1]),
        np.array([0.5]),
        np.array([0.25]),
        0.5,
        2.0,
        2.0,
        1.0,
    )
    # 0.5*0.1 + 2*0.5*(0.2) + 2*0.25*(-0.4) = 0.05 + 0.2 - 0.2
    np.testing.assert_allclose(out, [0.05])
    clamped = _velocity_update(x, v, np.array([1.0]), x, np.ones(1), np.ones(1), 0.7, 2.0, 2.0, 0.2)
    np.testing.assert_allclose(clamped, [0.2])


def test_move_reflects_instead_of_pinning():
    x, v = _move(np.array([0.9, 0.1, 0.5]), np.array([0.3, -0.3, 0.2]))
    np.testing.assert_allclose(x, [0.8, 0.2, 0.7])
    np.testing.assert_allclose(v, [-0.3, 0.3, 0.2])


def test_initial_positions_are_a_latin_hypercube(seed):
    rng = np.random.RandomState(seed)
    pos = _initial_positions(rng, 7, 4)
    for j in range(4):
        assert sorted(np.floor(pos[:, j] * 7).astype(int).tolist()) == list(range(7))


# -- the swarm ---------------------------------------------------------------------------
def _sphere_run(swarm, n_iter, centre=0.0):
    for _ in range(n_iter):
        cands = swarm.ask()
        swarm.tell([sum((v - centre) ** 2 for v in p.values()) for p in cands])
    return swarm


def test_swarm_converges_on_sphere(seed):
    space = {f"x{i}": (-5.0, 5.0) for i in range(5)}
    swarm = _sphere_run(ParticleSwarm(space, n_particles=15, random_state=seed), 100, 1.0)
    assert swarm.best_value_ < 1e-6
    assert all(abs(v - 1.0) < 1e-3 for v in swarm.best_params_.values())
    assert swarm.n_iter_ == 100


def test_swarm_velocity_clamp_and_bounds(seed):
    space = {"x": (-5.0, 5.0), "y": (0.0, 1.0)}
    swarm = ParticleSwarm(space, n_particles=8, velocity_clamp=0.1, random_state=seed)
    for _ in range(30):
        _sphere_run(swarm, 1, centre=-5.0)  # optimum on the lower bound of x
        assert np.all(np.abs(swarm.velocities_) <= 0.1 + 1e-12)
        assert np.all((swarm.positions_ >= 0) & (swarm.positions_ <= 1))
    # the best approaches the bound, but particles are not stuck on it
    assert swarm.best_params_["x"] < -4.9
    assert np.mean(swarm.positions_[:, 0] == 0.0) < 0.5


def test_swarm_is_deterministic_and_resumable(seed):
    space = {"a": (0.0, 1.0), "b": (1e-3, 1e3, "log"), "c": (1, 9)}
    one = _sphere_run(ParticleSwarm(space, random_state=seed), 20)
    two = _sphere_run(ParticleSwarm(space, random_state=seed), 20)
    np.testing.assert_array_equal(one.positions_, two.positions_)
    other = _sphere_run(ParticleSwarm(space, random_state=seed + 1), 20)
    assert not np.array_equal(one.positions_, other.positions_)
    # resume: 10 iterations, save (pickle), restore, 10 more == 20 in one go
    half = _sphere_run(ParticleSwarm(space, random_state=seed), 10)
    restored = _sphere_run(pickle.loads(pickle.dumps(half)), 10)
    np.testing.assert_array_equal(restored.positions_, one.positions_)
    assert restored.best_value_ == one.best_value_
    copied = half.copy()
    _sphere_run(copied, 3)
    assert half.n_iter_ == 10 and copied.n_iter_ == 13


def test_tell_checks_length_and_treats_nan_as_worst(seed):
    swarm = ParticleSwarm({"x": (0.0, 1.0)}, n_particles=3, random_state=seed)
    with pytest.raises(ValueError, match="tell expects 3 values"):
        swarm.tell([1.0, 2.0])
    first = swarm.positions_[:, 0].copy()
    swarm.tell([np.nan, 5.0, np.nan])
    assert swarm.best_value_ == 5.0
    assert swarm.best_position_[0] == first[1]
    assert swarm.pbest_values_[0] == np.inf


def test_patience_stops_after_k_stale_iterations(seed):
    swarm = ParticleSwarm({"x": (0.0, 1.0)}, n_particles=4, patience=3, random_state=seed)
    for _ in range(3):
        swarm.tell(np.ones(4))
        assert not swarm.stop_
    swarm.tell(np.ones(4))  # first tell improved (from inf); three stale tells follow
    assert swarm.stop_ and swarm.n_iter_ == 4


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n_particles": 0}, "n_particles must be >= 1"),
        ({"inertia": 1.5}, "inertia must be in"),
        ({"velocity_clamp": 0.0}, "velocity_clamp"),
        ({"patience": 0}, "patience"),
    ],
)
def test_swarm_rejects_bad_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ParticleSwarm({"x": (0.0, 1.0)}, **kwargs)


def test_integer_dimension_only_proposes_admissible_values(seed):
    swarm = ParticleSwarm({"n": (2, 4)}, n_particles=6, random_state=seed)
    seen = set()
    for _ in range(10):
        cands = swarm.ask()
        seen.update(c["n"] for c in cands)
        swarm.tell([abs(c["n"] - 3) for c in cands])
    assert seen <= {2, 3, 4}
    assert swarm.best_params_ == {"n": 3}


# -- ready spaces ------------------------------------------------------------------------
def test_tactile_space_matches_table_one():
    space = tactile_esn_space(n_time_constant_groups=3, prefix="esn__")
    assert space["esn__spectral_radius"] == (0.01, 1.0)
    assert space["esn__input_scaling"] == (1e-4, 10.0, "log")
    assert space["esn__noise"] == (0.0, 0.3)
    # 0 in the paper -> small positive (the estimator needs > 0)
    assert space["esn__leak_rate"][0] > 0 and space["esn__leak_rate"][1] == 1.0
    assert [space[f"esn__time_constants[{k}]"] for k in range(3)] == [(0.01, 1.0)] * 3
    decoded = check_search_space(space).decode(np.full((1, len(space)), 0.5))[0]
    assert len(decoded["esn__time_constants"]) == 3
    with pytest.raises(ValueError, match="n_time_constant_groups"):
        tactile_esn_space(n_time_constant_groups=-1)


def test_audio_space_matches_table_two():
    space = audio_esn_space()
    assert space["mel__window_length"] == pytest.approx((0.15, 1.35))
    assert space["mel__overlap"] == (0.1, 0.9)
    assert sum(k.startswith("esn__input_scaling[") for k in space) == 4
    assert sum(k.startswith("fusion__weights[") for k in space) == 30
    assert all(lo > 0 for k, (lo, hi) in space.items() if k.startswith("esn__"))
    decoded = check_search_space(space).decode(np.zeros((1, len(space))))[0]
    assert len(decoded["fusion__weights"]) == 30 and len(decoded["esn__input_scaling"]) == 4


def test_tactile_space_names_are_esn_parameters():
    import sktactile.esn as esn
    if not hasattr(esn, "ESNRegressor"):
        pytest.skip("sktactile.esn.ESNRegressor not written yet")
    params = esn.ESNRegressor().get_params()
    names = check_search_space(tactile_esn_space(n_time_constant_groups=2)).estimator_param_names()
    assert set(names) <= set(params)


def test_import_does_not_load_optuna():
    code = (
        "import sys, sktactile.model_selection as m; "
        "assert 'optuna' not in sys.modules, 'optuna imported'; "
        "m.PSOSampler; assert 'optuna' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=_repo_root())


def _repo_root():
    import pathlib

    return str(pathlib.Path(__file__).resolve().parents[1])
