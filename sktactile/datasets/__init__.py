"""Datasets: the simulated audio-tactile bottle experiments (MuJoCo) and their cache.

``mujoco`` is imported only inside the functions that simulate.
"""

from sktactile.datasets._bottle_rotation import fetch_bottle_rotation, make_bottle_rotation
from sktactile.datasets._contents import MATERIALS
from sktactile.datasets._data_home import clear_data_home, get_data_home
from sktactile.datasets._slip_scene import OpenPalmSlipSimulation
from sktactile.datasets._synthetic import make_mackey_glass, make_quasi_periodic

__all__ = [
    "MATERIALS",
    "OpenPalmSlipSimulation",
    "clear_data_home",
    "fetch_bottle_rotation",
    "get_data_home",
    "make_bottle_rotation",
    "make_mackey_glass",
    "make_quasi_periodic",
]
