"""Test-run rules shared by ``tests/`` and the package's doctests.

- Doctests and tests draw on a non-interactive matplotlib backend (set here, once, so that no
  example sets a global backend itself).
- The default run (``-m 'not slow'``) starts no MuJoCo simulation: the doctests that
  simulate are marked ``slow`` below (they run for real under ``pytest -m slow``), and every
  test or doctest not marked ``slow`` fails if it calls ``mujoco.mj_step``.
"""

import importlib.util
import os

import pytest

# sktactile/sktime.py subclasses sktime's BaseForecaster: its doctests need sktime
collect_ignore = [] if importlib.util.find_spec("sktime") else ["sktactile/sktime.py"]

os.environ.setdefault("MPLBACKEND", "Agg")

# Docstring examples that run the MuJoCo scene (last component of the doctest's name).
SIMULATING_DOCTESTS = {
    "make_bottle_rotation",
    "fetch_bottle_rotation",
    "OpenPalmSlipSimulation",
}

try:
    import mujoco
except ImportError:  # the guard has nothing to guard
    mujoco = None


@pytest.hookimpl(tryfirst=True)  # before the "-m" deselection
def pytest_collection_modifyitems(config, items):
    for item in items:
        if isinstance(item, pytest.DoctestItem):
            if item.name.rsplit(".", 1)[-1] in SIMULATING_DOCTESTS:
                item.add_marker(pytest.mark.slow)


def _no_simulation(*args, **kwargs):
    raise RuntimeError(
        "mujoco.mj_step was called by a test outside the slow marker: the default test run "
        "starts no MuJoCo simulation. Mark the test @pytest.mark.slow, or test the logic on "
        "data made without MuJoCo (sktactile.datasets._synthetic)."
    )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    # Around the whole protocol (setup, call, teardown), so that module- and session-scoped
    # fixtures set up for a test that is not slow are guarded too. Worker processes (joblib
    # n_jobs > 1) do not load this file: the guard covers the test process only.
    if mujoco is None or item.get_closest_marker("slow") is not None:
        yield
        return
    original = mujoco.mj_step
    mujoco.mj_step = _no_simulation
    try:
        yield
    finally:
        mujoco.mj_step = original
