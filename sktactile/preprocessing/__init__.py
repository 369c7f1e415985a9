"""Preprocessing: Tekscan layout and sectioner, Mel spectrogram, differences, windows and splits."""

from sktactile.preprocessing._difference import Differencer, DifferencerStream
from sktactile.preprocessing._layout import TekscanLayout
from sktactile.preprocessing._mel import MelSpectrogram, MelStream
from sktactile.preprocessing._sectioner import SectionerStream, TekscanSectioner
from sktactile.preprocessing._windows import make_windows, train_test_split_trials, window_starts

__all__ = [
    "Differencer",
    "DifferencerStream",
    "MelSpectrogram",
    "MelStream",
    "SectionerStream",
    "TekscanLayout",
    "TekscanSectioner",
    "make_windows",
    "train_test_split_trials",
    "window_starts",
]
