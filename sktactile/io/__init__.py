"""Readers and writers of tactile recordings (Tekscan ASCII exports, audio, whole trials)
and of fitted models (joblib, skops)."""

from sktactile.io._audio_files import read_audio, write_audio
from sktactile.io._models import load_model, save_model, trusted_types
from sktactile.io._recording import (
    RecordingAlignmentWarning,
    load_recording,
    load_recordings,
)
from sktactile.io._tekscan_export import (
    TekscanFrameWarning,
    layout_from_recording,
    read_tekscan,
    tekscan_to_newtons,
    tekscan_to_taxels,
    write_tekscan,
)

__all__ = [
    "RecordingAlignmentWarning",
    "TekscanFrameWarning",
    "layout_from_recording",
    "load_model",
    "load_recording",
    "load_recordings",
    "read_audio",
    "read_tekscan",
    "save_model",
    "tekscan_to_newtons",
    "tekscan_to_taxels",
    "trusted_types",
    "write_audio",
    "write_tekscan",
]
