"""Saving and loading models: the library's version in the state (a warning when another
version loads it), joblib and skops files with the library's types trusted."""

import os
import pickle

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from sklearn.base import BaseEstimator, TransformerMixin

from sktactile import __version__
from sktactile.esn import ESNRegressor
from sktactile.exceptions import InconsistentVersionWarning
from sktactile.io import load_model, save_model, trusted_types
from sktactile.pipeline import Pipeline, make_pipeline
from sktactile.preprocessing import TekscanSectioner
from sktactile.utils import all_estimators
from sktactile.utils._persistence import VersionedStateMixin


class _Square(TransformerMixin, BaseEstimator):
    """A user's own step: not among the library's trusted types."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        return np.asarray(X) ** 2


@pytest.fixture(scope="module")
def model():
    rng = np.random.RandomState(0)
    counts = rng.randint(0, 40, size=(24, 30, 1050)).astype(float)
    y = TekscanSectioner().fit(counts).transform(rng.randint(0, 40, size=(24, 5, 1050)))
    return make_pipeline(TekscanSectioner(), ESNRegressor(20, horizon=5, random_state=0,
                                                          alpha=1.0)).fit(counts, y), counts


def test_every_estimator_keeps_the_version():
    for name, cls in all_estimators() + [("Pipeline", Pipeline)]:
        assert issubclass(cls, VersionedStateMixin), name


def test_state_carries_the_version_and_another_version_warns(model):
    pipe, counts = model
    esn = pipe[-1]
    state = esn.__getstate__()
    assert state["_sktactile_version"] == __version__
    same = pickle.loads(pickle.dumps(esn))  # the same version: no warning
    assert_array_equal(same.predict(pipe[0].transform(counts[:2])),
                       esn.predict(pipe[0].transform(counts[:2])))
    old = ESNRegressor.__new__(ESNRegressor)
    with pytest.warns(InconsistentVersionWarning, match=r"ESNRegressor from sktactile "
                      r"version 0\.0\.1 when using version " + __version__.replace(".", r"\.")
                      ) as record:
        old.__setstate__(dict(state, _sktactile_version="0.0.1"))
    w = record[0].message
    assert (w.estimator_name, w.original_version, w.current_version) == (
        "ESNRegressor", "0.0.1", __version__)
    unknown = dict(state)
    del unknown["_sktactile_version"]
    with pytest.warns(InconsistentVersionWarning, match="version unknown"):
        ESNRegressor.__new__(ESNRegressor).__setstate__(unknown)


@pytest.mark.parametrize("suffix", [".joblib", ".skops"])
def test_save_and_load_give_the_same_forecasts_and_stream(model, tmp_path, suffix):
    pipe, counts = model
    path = save_model(pipe, tmp_path / f"model{suffix}")
    assert os.listdir(tmp_path) == [f"model{suffix}"]  # no temporary file left
    loaded = load_model(path)
    assert isinstance(loaded, Pipeline)
    assert_array_equal(loaded.predict(counts[:3]), pipe.predict(counts[:3]))
    a, b = pipe.stream(), loaded.stream()
    for frame in counts[0]:
        fa, fb = a.update(frame), b.update(frame)
    assert_array_equal(fa, fb)


def test_skops_trusts_the_library_and_refuses_an_unknown_type(model, tmp_path):
    skops_io = pytest.importorskip("skops.io")
    pipe, counts = model
    path = save_model(pipe, tmp_path / "model.skops")
    # skops' own load with the library's list
    loaded = skops_io.load(path, trusted=trusted_types())
    assert_array_equal(loaded.predict(counts[:2]), pipe.predict(counts[:2]))
    assert set(skops_io.get_untrusted_types(file=path)) <= set(trusted_types())
    odd = Pipeline([("square", _Square()), ("esn", pipe[-1])])
    bad = save_model(odd, tmp_path / "odd.skops")
    with pytest.raises(ValueError, match=r"holds types that are not trusted: "
                                         r"\['(tests\.)?test_persistence\._Square'\]"):
        load_model(bad)
    with pytest.raises(Exception, match="Untrusted types found"):
        skops_io.load(bad, trusted=trusted_types())
    assert isinstance(load_model(bad, trusted=trusted_types() + [_Square.__module__ + "._Square"]),
                      Pipeline)


def test_a_failed_save_leaves_nothing(tmp_path):
    class Unpicklable(BaseEstimator):
        def __init__(self):
            self.f = lambda x: x

    with pytest.raises((pickle.PicklingError, AttributeError)):
        save_model(Unpicklable(), tmp_path / "m.joblib")
    assert os.listdir(tmp_path) == []
    with pytest.raises(FileNotFoundError, match="No model file"):
        load_model(tmp_path / "m.joblib")
