import numpy as np
import pytest


@pytest.fixture
def seed():
    """The seed every randomised test uses, so failures reproduce."""
    return 0


@pytest.fixture
def rng(seed):
    return np.random.RandomState(seed)
