"""Readers and writers of tactile recordings (Tekscan ASCII exports)."""

from sktactile.io._tekscan import (
    layout_from_recording,
    read_tekscan,
    tekscan_to_taxels,
    write_tekscan,
)

__all__ = ["layout_from_recording", "read_tekscan", "tekscan_to_taxels", "write_tekscan"]
