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
def noisy_trials():
    """A maker of exchangeable synthetic trials ``(n_trials, n_steps, 2)``: two smooth
    channels (one process at a random phase per trial) plus white Gaussian noise of std
    ``sigma``, drawn from ``rng``."""

    def make(n_trials, rng, *, sigma, n_steps=1000):
        t = np.arange(n_steps) * 0.05
        out = []
        for phase in rng.uniform(0, 2 * np.pi, n_trials):
            clean = np.c_[np.sin(t + phase), np.cos(t + phase) * np.sin(0.3 * (t + phase))]
            out.append(clean + sigma * rng.randn(n_steps, 2))
        return np.stack(out)

    return make


@pytest.fixture
def purged_block_errors():
    """A brute force of the purged held-out choice of a ridge strength: for each alpha, the
    summed squared error of each of ``n_blocks`` contiguous blocks of the rows ``(Z, Y)``,
    predicted by the ridge (the first column, the bias, unpenalised) refitted on the rows
    more than ``width`` rows away from the block."""

    def errors(Z, Y, alphas, n_blocks, width):
        n = len(Z)
        rows = np.arange(n)
        edges = np.linspace(0, n, n_blocks + 1).round().astype(int)
        out = np.zeros(len(alphas))
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            far = (rows < lo - width) | (rows >= hi + width)
            for j, a in enumerate(alphas):
                P = a * np.eye(Z.shape[1])
                P[0, 0] = 0.0
                W = np.linalg.solve(Z[far].T @ Z[far] + P, Z[far].T @ Y[far])
                out[j] += np.sum((Y[lo:hi] - Z[lo:hi] @ W) ** 2)
        return out

    return errors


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
