import numpy as np
import pytest


@pytest.fixture
def seed():
    """The seed every randomised test uses, so failures reproduce."""
    return 0


@pytest.fixture
def rng(seed):
    return np.random.RandomState(seed)


@pytest.fixture
def stand_in_simulator(monkeypatch):
    """make_bottle_rotation without MuJoCo: seeded random trials of the same shapes.

    For the default run's cover of code that fetches the simulated dataset (the cache, the
    README's and the docs' examples); the slow tier runs the same code on the simulation.
    """
    from sktactile.datasets import _bottle_rotation

    def run_trial(material, seed, n_rotations, period, amplitude_deg, grasp_torque_nm):
        rng = np.random.default_rng(seed)
        n = int(round(n_rotations * period * 100))
        return {"tactile": rng.integers(0, 256, (n, 1050)).astype(np.uint8),
                "audio": rng.standard_normal(n * 160).astype(np.float32),
                "wrist_angle": np.linspace(0.0, amplitude_deg, n),
                "params": {"seed": int(seed)}}

    monkeypatch.setattr(_bottle_rotation, "_run_trial", run_trial)
