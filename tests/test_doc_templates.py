"""The shared docstring texts (``sktactile.utils._docstrings``): filled where they are named."""

import importlib
import inspect
import re

import pytest

import sktactile
from sktactile.baselines import LaggedRidgeForecaster
from sktactile.esn import AudioESNForecaster, ESNClassifier, ESNRegressor, ESNSequenceRegressor
from sktactile.nvar import NVARForecaster
from sktactile.utils._docstrings import docdict, fill_doc

_PLACEHOLDER = re.compile(r"%\(\w+\)s")


def test_fill_doc_indents_the_entry_as_its_line():
    docdict["_test_entry"] = "alpha : float\n    Strength.\n\n    Second paragraph."
    try:
        @fill_doc
        def f():
            """Summary.

            Parameters
            ----------
            %(_test_entry)s
            """

        assert f.__doc__ == (
            "Summary.\n\n            Parameters\n            ----------\n"
            "            alpha : float\n                Strength.\n\n"
            "                Second paragraph.\n            "
        )
    finally:
        del docdict["_test_entry"]


def test_fill_doc_leaves_other_percent_signs():
    @fill_doc
    def f():
        """A 31 % error, and %(inline)s inside a line, stay as written."""

    assert f.__doc__ == "A 31 % error, and %(inline)s inside a line, stay as written."


def test_fill_doc_names_an_unknown_entry():
    def f():
        """Summary.

        %(no_such_entry)s
        """

    with pytest.raises(KeyError, match=r"f names %\(no_such_entry\)s"):
        fill_doc(f)


def _public_docstrings():
    for module_name in sorted(sktactile._submodules):
        module = importlib.import_module(f"sktactile.{module_name}")
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            yield f"{module_name}.{name}", getattr(obj, "__doc__", None)
            if inspect.isclass(obj):
                for cls in obj.__mro__:
                    if cls.__module__.startswith("sktactile."):
                        for attr, value in vars(cls).items():
                            yield f"{module_name}.{name}.{attr}", getattr(value, "__doc__", None)


def test_no_public_docstring_keeps_a_placeholder():
    left = [name for name, doc in _public_docstrings() if doc and _PLACEHOLDER.search(doc)]
    assert not left, left


def _described(cls, section, name):
    from numpydoc.docscrape import ClassDoc

    entries = {p.name: (p.type, p.desc) for p in ClassDoc(cls)[section]}
    return entries[name]


@pytest.mark.parametrize("section, name, classes", [
    ("Parameters", "n_reservoir",
     [ESNRegressor, AudioESNForecaster, ESNSequenceRegressor, ESNClassifier]),
    ("Parameters", "connectivity",
     [ESNRegressor, AudioESNForecaster, ESNSequenceRegressor, ESNClassifier]),
    ("Parameters", "alphas",
     [ESNRegressor, AudioESNForecaster, ESNSequenceRegressor, ESNClassifier]),
    ("Parameters", "horizon_ranks", [ESNRegressor, AudioESNForecaster]),
    ("Parameters", "target", [LaggedRidgeForecaster, NVARForecaster]),
    ("Attributes", "nbytes_", [ESNSequenceRegressor, ESNClassifier]),
])
def test_a_shared_entry_reads_the_same_in_each_class(section, name, classes):
    pytest.importorskip("numpydoc")
    first = _described(classes[0], section, name)
    assert first[1], "the entry has a description"
    for cls in classes[1:]:
        assert _described(cls, section, name) == first, cls.__name__


def test_every_entry_is_named_by_a_docstring():
    import pathlib

    package = pathlib.Path(sktactile.__file__).parent
    named = set()
    for path in package.rglob("*.py"):
        named |= set(re.findall(r"^[ \t]*%\((\w+)\)s[ \t]*$", path.read_text(), re.MULTILINE))
    assert set(docdict) <= named, sorted(set(docdict) - named)
