"""numpydoc validation of the public API's docstrings (as scikit-learn's test_docstrings.py).

Every public class and function (the ``__all__`` of every public module) and every public
method and property of those classes (their own, and those inherited from sktactile's private
bases) is validated; every numpydoc check runs except those
in ``IGNORED`` (style choices of this project, as in scikit-learn). Objects whose docstrings
still fail are listed in ``KNOWN_FAILURES`` with the failing checks: strict expected
failures, so fixing one fails the run until its entry is removed.
"""

import importlib
import inspect

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

import sktactile  # noqa: E402

# numpydoc checks not enforced: extended summary (ES01), Examples on every method (EX01), a
# See Also section everywhere (SA01) and its descriptions (SA03), a Returns section on
# methods returning self or None (RT01), and the type-only first Returns line (RT02: this
# project names the returned value, ``self : Estimator``, like scikit-learn).
IGNORED = {"ES01", "EX01", "SA01", "SA03", "RT01", "RT02"}

# Public objects whose docstrings are known to fail: object -> failing checks, each a strict
# xfail (it fails once the docstring passes). None today; keep it that way.
KNOWN_FAILURES = {}


def _public_objects():
    seen = set()
    for module_name in sorted(sktactile._submodules):
        module = importlib.import_module(f"sktactile.{module_name}")
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue  # constants (MATERIALS, scorers) have no docstring of their own
            qualname = f"{obj.__module__}.{obj.__qualname__}"
            if qualname not in seen:
                seen.add(qualname)
                yield qualname
            if not inspect.isclass(obj):
                continue
            # the class's own methods, and those it inherits from sktactile's private bases
            # (a family's shared ``fit`` or ``predict``), named where they are defined
            for cls in obj.__mro__:
                if cls is not obj and not cls.__module__.startswith("sktactile."):
                    continue
                owner = f"{cls.__module__}.{cls.__qualname__}"
                for attr, value in vars(cls).items():
                    if attr.startswith("_"):
                        continue
                    if inspect.isfunction(value) or isinstance(
                        value, property | classmethod | staticmethod
                    ):
                        method = f"{owner}.{attr}"
                        if method not in seen:
                            seen.add(method)
                            yield method


def _params():
    for name in _public_objects():
        marks = ()
        if name in KNOWN_FAILURES:
            reason = f"known numpydoc failures {sorted(KNOWN_FAILURES[name])}"
            marks = (pytest.mark.xfail(reason=reason, strict=True),)
        yield pytest.param(name, id=name, marks=marks)


def test_known_failures_are_public_objects():
    names = set(_public_objects())
    assert set(KNOWN_FAILURES) <= names, set(KNOWN_FAILURES) - names


def test_public_api_is_found():
    names = set(_public_objects())
    assert {"sktactile.control.SlipController.update",
            "sktactile.preprocessing._layout.TekscanLayout.allegro",
            "sktactile.esn._regressor.ESNRegressor.fit"} <= names


@pytest.mark.parametrize("name", list(_params()))
def test_docstring(name):
    result = numpydoc_validate.validate(name)
    errors = [(code, message) for code, message in result["errors"] if code not in IGNORED]
    assert not errors, "\n".join(f"{name} {code}: {message}" for code, message in errors)
