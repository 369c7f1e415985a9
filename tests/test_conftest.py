"""The test-run rules of conftest.py hold: no simulation outside the slow marker, Agg."""

import pytest


def test_default_run_cannot_simulate():
    mujoco = pytest.importorskip("mujoco")
    with pytest.raises(RuntimeError, match="outside the slow marker"):
        mujoco.mj_step(None, None)


@pytest.mark.slow
def test_slow_tests_can_simulate():
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert data.time == pytest.approx(model.opt.timestep)


def test_simulating_doctests_are_slow():
    import conftest

    assert {"make_bottle_rotation", "fetch_bottle_rotation",
            "OpenPalmSlipSimulation"} <= conftest.SIMULATING_DOCTESTS


def test_matplotlib_backend_is_agg():
    matplotlib = pytest.importorskip("matplotlib")
    assert matplotlib.get_backend().lower() == "agg"
