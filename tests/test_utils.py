"""Tests of sktactile.utils: optional-dependency hints, the scikit-learn compat layer, shared tags."""

import importlib
import importlib.metadata

import pytest

from sktactile.utils import import_optional_dependency
from sktactile.utils._optional import _requirement
from sktactile.utils._sklearn_compat import all_fits_failed, checked_search_cv


def test_missing_dependency_names_the_extra(monkeypatch):
    from sktactile.utils import _optional

    monkeypatch.setitem(_optional._EXTRAS, "sktactile_missing_module", ("torch", "torch"))
    with pytest.raises(ImportError, match=r"required for x .*pip install 'sktactile\[torch\]'"):
        import_optional_dependency("sktactile_missing_module", purpose="x")


def test_install_hint_takes_the_range_from_the_package_metadata(monkeypatch):
    # one source of truth: the extras of pyproject.toml, as installed
    requires = ['numpy>=1.24', 'torch>=2.13,<2.14; extra == "torch"',
                'mujoco>=3.1; extra == "test"', 'mujoco>=3.1; extra == "sim"']
    monkeypatch.setattr(importlib.metadata, "requires", lambda name: requires)
    assert _requirement("torch", "torch") == "torch>=2.13,<2.14"
    assert _requirement("mujoco", "sim") == "mujoco>=3.1"
    assert _requirement("librosa", "audio") == "librosa"  # not in the metadata: the name


def test_all_fits_failed_matches_sklearns_wording():
    from sklearn.linear_model import Ridge
    from sklearn.model_selection import GridSearchCV

    search = GridSearchCV(Ridge(), {"alpha": [-1.0, -2.0]}, cv=2, error_score=float("nan"))
    with pytest.raises(ValueError) as info:
        search.fit([[0.0], [1.0], [2.0], [3.0]], [0.0, 1.0, 2.0, 3.0])
    assert all_fits_failed(info.value)
    assert not all_fits_failed(ValueError("Input contains NaN."))


def test_checked_search_cv_falls_back_when_sklearn_keeps_none():
    class Search:
        pass

    search = Search()
    assert checked_search_cv(search, "fallback") == "fallback"
    search._checked_cv_orig = "kept"
    assert checked_search_cv(search, "fallback") == "kept"


@pytest.mark.parametrize(
    ("name", "target_required"),
    [
        ("sktactile.esn.AudioESNForecaster", True),
        ("sktactile.fusion.WeightedFusion", True),
        ("sktactile.baselines.MLPForecaster", True),
        ("sktactile.baselines.RepeatLastForecaster", False),
        ("sktactile.baselines.LSTMForecaster", False),
    ],
)
def test_sequence_tags_declare_3d_input_and_multi_output(name, target_required):
    # set_sequence_tags: the one place these estimators declare their input and targets
    module, cls = name.rsplit(".", 1)
    tags = getattr(importlib.import_module(module), cls)().__sklearn_tags__()
    assert tags.input_tags.three_d_array
    assert tags.target_tags.multi_output
    assert tags.target_tags.required is target_required


def test_limit_blas_threads_sets_and_restores_the_blas_threads():
    import numpy as np  # noqa: F401  (loads the BLAS that the limit controls)
    from threadpoolctl import threadpool_info, threadpool_limits

    from sktactile.utils._threads import limit_blas_threads

    def blas_threads():
        return [d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"]

    with threadpool_limits(limits=2, user_api="blas"):
        start = blas_threads()
        with limit_blas_threads(1):
            assert set(blas_threads()) == {1}
            with limit_blas_threads(None):  # no limit: the current setting stays
                assert set(blas_threads()) == {1}
            with limit_blas_threads(2):
                assert set(blas_threads()) == {2}
            assert set(blas_threads()) == {1}
        assert blas_threads() == start
        with pytest.raises(RuntimeError), limit_blas_threads(1):
            raise RuntimeError  # restored on an error too
        assert blas_threads() == start


def test_progress_is_a_bar_on_a_terminal_and_lines_elsewhere(capsys, monkeypatch):
    import io

    from sktactile.utils import _progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    bar = _progress.Progress(3, "[work]", "candidates", file=term)
    for _ in range(3):
        bar.update(1, "best 0.5")
    bar.close()
    assert "3/3" in term.getvalue() and "best 0.5" in term.getvalue()
    assert capsys.readouterr().out == ""  # the bar only
    monkeypatch.setattr(_progress, "LINE_EVERY_S", 3600.0)
    lines = _progress.Progress(4, "[work]", "candidates", file=io.StringIO())
    lines.update(1, "best 1")  # within the interval: no line
    lines.update(1, "best 2", force=True)
    lines.close("best 2")
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2
    assert out[0].startswith("[work] 2/4 candidates, best 2, ") and "s left" in out[0]
    assert out[1].startswith("[work] done: 2 candidates, best 2, ")
