"""Whole recordings: a Tekscan export and its microphone file, aligned on one clock."""

import math
import os
import warnings
from pathlib import Path

import numpy as np
from sklearn.utils import Bunch

from sktactile.io._audio_files import calendar_day, clock_seconds, read_audio
from sktactile.io._tekscan_export import (
    layout_from_recording,
    read_tekscan,
    tekscan_to_newtons,
)

TACTILE_SUFFIXES = (".asf", ".csv")
AUDIO_SUFFIXES = (".wav", ".flac")
_DRIFT_WARN_PPM = 1000.0  # 0.1 %: a tactile clock this far from its nominal rate is reported


class RecordingAlignmentWarning(UserWarning):
    """The tactile clock runs off its nominal rate, or audio and touch end far apart."""


_DESCR = """\
Your recordings
---------------

Tekscan exports read by :func:`sktactile.io.read_tekscan`, converted to newtons per
sensel (``tactile_units``; a pressure export with its ``SENSEL_AREA``, raw counts with
the calibration given), cut into the taxels of ``layout``, with the microphone's audio
resampled to ``audio_rate`` and aligned so that sample 0 is heard at tactile frame 0.
``metadata`` holds, per trial, the files, the export's header, the frame gaps, and the
alignment (offset, its source, the measured tactile rate and its drift from the nominal
rate, the audio cut before and after the touch).
"""


def _tactile_start(rec):
    """(day ordinal or None, seconds since midnight) of the export's first frame, or None."""
    md = rec.metadata
    for key in ("TIME", "START_TIME"):
        if md.get(key):
            seconds = clock_seconds(md[key])
            if seconds is not None:
                day = calendar_day(md.get("DATE", "")) if md.get("DATE") else calendar_day(md[key])
                return day, seconds
    info = rec.frame_info[0] if rec.frame_info else None
    if info and info.get("datetime"):
        seconds = clock_seconds(info["datetime"])
        if seconds is not None:
            return calendar_day(info["datetime"]), seconds
    return None


def _regularise(rec, frames, frame_gaps, name):
    """Frames on a regular clock: as read, or dropped frames filled in (``interpolate``)."""
    gaps = rec.frame_gaps or rec.repeated_frames
    if not gaps or frame_gaps == "keep":
        return frames, rec.time, []
    if frame_gaps == "raise":
        missing = sum(g["missing"] for g in rec.frame_gaps)
        raise ValueError(
            f"{name}: {missing} frame(s) missing and {len(rec.repeated_frames)} repeated or "
            "out of order (see read_tekscan(...).frame_gaps); the models count frames, not "
            "seconds. Pass frame_gaps='interpolate' to fill them in on a regular clock, or "
            "'keep' to use the frames as they are."
        )
    if rec.repeated_frames:
        raise ValueError(
            f"{name}: frames repeated or out of order (first: frame "
            f"{rec.repeated_frames[0]['frame']}, line {rec.repeated_frames[0]['line']}); "
            "they cannot be interpolated onto a regular clock."
        )
    time = rec.time
    if not np.all(np.isfinite(time)):
        raise ValueError(f"{name}: no frame times (SECONDS_PER_FRAME or timestamps) to "
                         "interpolate the dropped frames on.")
    step = rec.metadata.get("SECONDS_PER_FRAME_parsed") or float(np.median(np.diff(time)))
    n = int(round(time[-1] / step)) + 1
    grid = np.arange(n) * step
    flat = frames.reshape(len(time), -1)
    filled = np.empty((n, flat.shape[1]))
    for j in range(flat.shape[1]):
        filled[:, j] = np.interp(grid, time, flat[:, j])
    known = np.isin(np.round(grid / step).astype(int), np.round(time / step).astype(int))
    return filled.reshape((n,) + frames.shape[1:]), grid, np.flatnonzero(~known).tolist()


def _resolve_layout(layout, rec, section_names, name):
    from sktactile.preprocessing import TekscanLayout

    if isinstance(layout, TekscanLayout):
        if layout.grid_shape != rec.frames.shape[1:]:
            raise ValueError(
                f"{name}: the recording's grid is {rec.frames.shape[1:]} (rows, cols) but the "
                f"layout's is {layout.grid_shape}."
            )
        return layout
    if layout is None:
        return layout_from_recording(rec)
    mask = np.asarray(layout)
    if mask.shape != rec.frames.shape[1:]:
        raise ValueError(
            f"{name}: the mask has shape {mask.shape}, the recording's grid "
            f"{rec.frames.shape[1:]}."
        )
    n = int(mask.max()) + 1
    names = list(section_names) if section_names is not None else [f"section{k}"
                                                                   for k in range(n)]
    return layout_from_recording(rec, mask, names)


def load_recording(
    tactile,
    audio=None,
    *,
    layout=None,
    section_names=None,
    newtons_per_count=None,
    audio_rate=None,
    audio_offset="files",
    tactile_rate=None,
    frame_gaps="raise",
    shape_from="header",
    nan_policy="raise",
):
    """Load one trial: a Tekscan export and, optionally, the microphone's file beside it.

    The frames are converted to newtons per sensel (:func:`tekscan_to_newtons`), cut into
    the taxels of ``layout``, and the audio (WAV, FLAC: :func:`read_audio`) is resampled to
    ``audio_rate`` and cut so that its first sample is heard at the first tactile frame
    and it lasts as long as the touch. The result has the fields of
    :func:`~sktactile.datasets.fetch_bottle_rotation` (one trial), so the estimators,
    windowing and fusion run on it unchanged; its tactile values are newtons, so
    section it with ``TekscanSectioner(data.layout, newtons_per_count=1.0)``
    (``data.newtons_per_count``).

    Parameters
    ----------
    tactile : str or os.PathLike
        The Tekscan ASCII export (any variant :func:`read_tekscan` reads).
    audio : str or os.PathLike, default=None
        The microphone's file.
    layout : TekscanLayout, array-like of int or None, default=None
        A layout on the export's grid, a mask of section labels (``-1``: no section; see
        :func:`layout_from_recording`), or ``None``: every cell that is not ``B`` in the
        first frame forms one section ``"sensor"``.
    section_names : sequence of str, default=None
        Names of the sections of a mask.
    newtons_per_count : float, default=None
        Calibration of a raw-count export (N per count), required for raw counts;
        pressure exports are converted with their ``SENSEL_AREA``.
    audio_rate : float, default=None
        Audio rate to return (Hz); ``None``: the file's.
    audio_offset : "files" or float, default="files"
        Seconds from the audio's first sample to the first tactile frame (positive: the
        microphone started first). ``"files"``: from the start times the files carry (the
        export's ``TIME``/``DATE`` header or Grip frame time, the WAV's Broadcast Wave
        ``bext`` time reference); an error if either has none.
    tactile_rate : float, default=None
        Frame rate (Hz) for an export with neither ``SECONDS_PER_FRAME`` nor timestamps.
    frame_gaps : {"raise", "interpolate", "keep"}, default="raise"
        Dropped frames: an error, filled in by linear interpolation on the regular clock
        (listed in ``metadata[0]["interpolated_frames"]``), or kept as read.
    shape_from : {"header", "data"}, default="header"
        Passed to :func:`read_tekscan`.
    nan_policy : {"raise", "zero"}, default="raise"
        A taxel of the layout on a ``B`` cell: an error, or 0 N.

    Returns
    -------
    data : Bunch
        - ``tactile`` : ndarray of float64 (1, n_frames, n_taxels), newtons per sensel;
        - ``tactile_rate`` : float (Hz), measured from the timestamps when the export has
          them, else ``1 / SECONDS_PER_FRAME``;
        - ``tactile_units`` : ``"N"``; ``newtons_per_count`` : 1.0 (for the sectioner);
        - ``audio`` : ndarray of float32 (1, n_samples) or None, with
          ``n_samples = round(n_frames * audio_rate / tactile_rate)``;
        - ``audio_rate`` : float or None;
        - ``time_s`` : ndarray (n_frames,), the frame times (s);
        - ``layout`` : TekscanLayout; ``wrist_angle`` : None (not recorded);
        - ``trial_names`` : list of str (the export's stem); ``filenames`` : list of dict;
        - ``metadata`` : list of one dict (header, frame gaps, alignment);
        - ``material`` : None; ``params`` : dict; ``DESCR`` : str.

    Raises
    ------
    ValueError
        Naming the file: raw counts without a calibration, a layout of another grid, no
        frame rate, dropped frames (``frame_gaps="raise"``), no start time for
        ``audio_offset="files"``, audio that starts after the touch or ends before it.

    See Also
    --------
    load_recordings : a folder of trials.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from sktactile.io import load_recording, write_audio, write_tekscan
    >>> folder = tempfile.mkdtemp()
    >>> write_tekscan(os.path.join(folder, "t.asf"), np.full((200, 2, 3), 10.0),
    ...               units="kPa", row_spacing=5.0)
    >>> write_audio(os.path.join(folder, "t.wav"), np.zeros(4000, np.float32),
    ...             sample_rate=2000)
    >>> data = load_recording(os.path.join(folder, "t.asf"), os.path.join(folder, "t.wav"),
    ...                       audio_offset=0.0)
    >>> data.tactile.shape, round(float(data.tactile[0, 0, 0]), 6), data.audio.shape
    ((1, 200, 6), 0.25, (1, 4000))
    """
    one = _load_trial(tactile, audio, layout=layout, section_names=section_names,
                      newtons_per_count=newtons_per_count, audio_rate=audio_rate,
                      audio_offset=audio_offset, tactile_rate=tactile_rate,
                      frame_gaps=frame_gaps, shape_from=shape_from, nan_policy=nan_policy)
    return _bunch([one], one["layout"])


def _load_trial(tactile, audio, *, layout, section_names, newtons_per_count, audio_rate,
                audio_offset, tactile_rate, frame_gaps, shape_from, nan_policy):
    from sktactile.io._tekscan_export import tekscan_to_taxels

    if frame_gaps not in ("raise", "interpolate", "keep"):
        raise ValueError(f'frame_gaps must be "raise", "interpolate" or "keep", got '
                         f"{frame_gaps!r}.")
    name = os.fspath(tactile)
    rec = read_tekscan(name, shape_from=shape_from)
    newtons = tekscan_to_newtons(rec, newtons_per_count=newtons_per_count)
    newtons, time, filled = _regularise(rec, newtons, frame_gaps, name)
    n_frames = newtons.shape[0]
    spf = rec.metadata.get("SECONDS_PER_FRAME_parsed")
    nominal = 1.0 / spf if spf else (float(tactile_rate) if tactile_rate else math.nan)
    if rec.time_source == "timestamps" and n_frames > 1 and time[-1] > 0:
        measured = (n_frames - 1) / float(time[-1] - time[0])
    else:
        measured = math.nan
    rate = measured if math.isfinite(measured) else nominal
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(
            f"{name}: no frame rate (no SECONDS_PER_FRAME, no timestamps): pass tactile_rate."
        )
    drift_ppm = (measured / nominal - 1.0) * 1e6 if math.isfinite(measured) and math.isfinite(
        nominal) else math.nan
    if math.isfinite(drift_ppm) and abs(drift_ppm) > _DRIFT_WARN_PPM:
        warnings.warn(
            f"{name}: the timestamps give {measured:.4f} frames/s, {drift_ppm:+.0f} ppm off "
            f"the nominal {nominal:.4f} (SECONDS_PER_FRAME); tactile_rate is the measured "
            "rate.",
            RecordingAlignmentWarning,
            stacklevel=3,
        )
    lay = _resolve_layout(layout, rec, section_names, name)
    try:
        taxels = tekscan_to_taxels(newtons, lay, nan_policy=nan_policy)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    alignment = {"tactile_rate_nominal_hz": nominal, "tactile_rate_measured_hz": measured,
                 "tactile_drift_ppm": drift_ppm, "tactile_duration_s": n_frames / rate}
    clip = None
    if audio is not None:
        clip, more = _align_audio(os.fspath(audio), rec, name, n_frames, rate, audio_rate,
                                  audio_offset)
        alignment.update(more)
    return {
        "tactile": taxels, "audio": clip, "tactile_rate": rate,
        "audio_rate": alignment.get("audio_rate_hz"), "time": time, "layout": lay,
        "name": Path(name).stem,
        "files": {"tactile": name, "audio": None if audio is None else os.fspath(audio)},
        "metadata": {"header": rec.metadata, "units": rec.units, "unit_kind": rec.unit_kind,
                     "frame_gaps": rec.frame_gaps, "repeated_frames": rec.repeated_frames,
                     "interpolated_frames": filled, "alignment": alignment},
    }


def _align_audio(path, rec, name, n_frames, rate, audio_rate, audio_offset):
    sound = read_audio(path, sample_rate=audio_rate)
    if isinstance(audio_offset, str):
        if audio_offset != "files":
            raise ValueError(f'audio_offset must be "files" or a number of seconds, got '
                             f"{audio_offset!r}.")
        touch = _tactile_start(rec)
        if touch is None or sound.start_time is None:
            missing = name if touch is None else path
            raise ValueError(
                f"{missing}: no start time in the file (export: TIME/DATE header or Grip frame "
                "time; WAV: Broadcast Wave bext time reference), so audio_offset='files' "
                "cannot align the audio; pass audio_offset in seconds (0.0 if both started "
                "together)."
            )
        offset = touch[1] - sound.start_time
        if touch[0] is not None and sound.start_day is not None:
            offset += 86400.0 * (touch[0] - sound.start_day)
        source = "files"
    else:
        offset = float(audio_offset)
        if not math.isfinite(offset):
            raise ValueError(f"audio_offset must be finite, got {audio_offset!r}.")
        source = "given"
    sr = sound.sample_rate
    first = int(round(offset * sr))
    need = int(round(n_frames * sr / rate))
    have = sound.audio.size
    if first < 0:
        raise ValueError(
            f"{path}: the audio starts {-offset:.3f} s after the first tactile frame of "
            f"{name}; every frame needs the sound heard with it (crop the export's first "
            "frames, or check audio_offset)."
        )
    if first + need > have:
        raise ValueError(
            f"{path}: the audio is shorter than the touch: it covers "
            f"{max(have - first, 0) / sr:.3f} s from the first tactile frame, {name} lasts "
            f"{need / sr:.3f} s ({n_frames} frames at {rate:.4g} Hz)."
        )
    tail = (have - first - need) / sr
    info = {"audio_rate_hz": sr, "audio_file_rate_hz": sound.file_rate,
            "audio_resampled": sound.resampled, "audio_channels": sound.n_channels,
            "offset_s": offset, "offset_source": source, "audio_cut_before_s": first / sr,
            "audio_cut_after_s": tail}
    return sound.audio[first:first + need], info


def _stack(arrays):
    if len({a.shape for a in arrays}) == 1:
        return np.stack(arrays)
    return list(arrays)


def _bunch(trials, layout):
    tactile = _stack([t["tactile"] for t in trials])
    has_audio = [t["audio"] is not None for t in trials]
    audio = _stack([t["audio"] for t in trials]) if all(has_audio) else None
    lengths = [t["tactile"].shape[0] for t in trials]
    times = [t["time"] for t in trials]
    return Bunch(
        tactile=tactile,
        tactile_rate=trials[0]["tactile_rate"],
        tactile_units="N",
        newtons_per_count=1.0,
        audio=audio,
        audio_rate=trials[0]["audio_rate"] if audio is not None else None,
        wrist_angle=None,
        time_s=times[0] if len(set(lengths)) == 1 else times,
        lengths=np.asarray(lengths),
        layout=layout,
        material=None,
        trial_names=[t["name"] for t in trials],
        filenames=[t["files"] for t in trials],
        metadata=[t["metadata"] for t in trials],
        params={"n_trials": len(trials), "source": "recordings",
                "tactile_rates_hz": [t["tactile_rate"] for t in trials]},
        DESCR=_DESCR,
    )


def load_recordings(
    folder,
    *,
    layout=None,
    section_names=None,
    newtons_per_count=None,
    audio_rate=None,
    audio_offset="files",
    tactile_rate=None,
    frame_gaps="raise",
    shape_from="header",
    nan_policy="raise",
    rate_tolerance=1e-3,
):
    """Load a folder of trials: every Tekscan export, with the audio file of the same name.

    Each export (``*.asf``, ``*.csv``, sorted by name) is loaded with
    :func:`load_recording`, paired with the ``.wav`` or ``.flac`` file of the same stem
    when there is one (all trials or none). Without ``layout``, a mask ``mask.npy`` in
    the folder (section labels on the grid, ``-1``: none) and ``section_names.txt`` (one
    name a line) are used when present, else the whole sensor is one section.

    Trials of different lengths are kept as they are: ``tactile`` (and ``audio``,
    ``time_s``) are then lists of arrays, one per trial, and ``lengths`` says how long
    each is; :func:`~sktactile.preprocessing.make_windows` takes such lists.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder of trials.
    layout : TekscanLayout, array-like of int or None, default=None
        As in :func:`load_recording`, for every trial.
    section_names : sequence of str, default=None
        As in :func:`load_recording`.
    newtons_per_count : float, default=None
        As in :func:`load_recording`.
    audio_rate : float, default=None
        As in :func:`load_recording`.
    audio_offset : "files" or float, default="files"
        As in :func:`load_recording`.
    tactile_rate : float, default=None
        As in :func:`load_recording`.
    frame_gaps : {"raise", "interpolate", "keep"}, default="raise"
        As in :func:`load_recording`.
    shape_from : {"header", "data"}, default="header"
        As in :func:`load_recording`.
    nan_policy : {"raise", "zero"}, default="raise"
        As in :func:`load_recording`.
    rate_tolerance : float, default=1e-3
        Largest relative difference between the trials' tactile rates.

    Returns
    -------
    data : Bunch
        As :func:`load_recording`, with one entry per trial: ``tactile`` (n_trials,
        n_frames, n_taxels) or a list, ``audio`` (n_trials, n_samples), a list, or None,
        ``trial_names``, ``lengths``, ``metadata``, ...

    Raises
    ------
    ValueError
        Naming the file: an empty folder, an audio file without an export, a trial without
        audio when others have it, a grid or tactile rate that differs from the first
        trial's, or any error of :func:`load_recording`.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from sktactile.io import load_recordings, write_tekscan
    >>> folder = tempfile.mkdtemp()
    >>> for k, n in enumerate((120, 150)):
    ...     write_tekscan(os.path.join(folder, f"trial{k}.asf"), np.ones((n, 2, 2)))
    >>> data = load_recordings(folder, newtons_per_count=0.007)
    >>> data.trial_names, data.lengths.tolist(), [t.shape for t in data.tactile]
    (['trial0', 'trial1'], [120, 150], [(120, 4), (150, 4)])
    """
    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"{root}: not a folder of recordings.")
    files = sorted(p for p in root.iterdir() if p.is_file())
    exports = [p for p in files if p.suffix.lower() in TACTILE_SUFFIXES]
    sounds = {p.stem: p for p in files if p.suffix.lower() in AUDIO_SUFFIXES}
    if not exports:
        raise ValueError(
            f"{root}: no recordings (Tekscan exports {', '.join(TACTILE_SUFFIXES)}) in the "
            "folder."
        )
    orphans = sorted(set(sounds) - {p.stem for p in exports})
    if orphans:
        raise ValueError(f"{sounds[orphans[0]]}: an audio file without a Tekscan export of "
                         "the same name.")
    with_audio = [p.stem in sounds for p in exports]
    if any(with_audio) and not all(with_audio):
        lacking = exports[with_audio.index(False)]
        raise ValueError(f"{lacking}: no audio file of the same name (.wav, .flac), while "
                         "other trials have one.")
    if layout is None and (root / "mask.npy").exists():
        layout = np.load(root / "mask.npy", allow_pickle=False)
        names_file = root / "section_names.txt"
        if section_names is None and names_file.exists():
            section_names = [s.strip() for s in names_file.read_text().splitlines()
                             if s.strip()]
    trials, first_layout = [], None
    for p in exports:
        # one layout for every trial: the first trial's (a grid that differs is named)
        lay = first_layout if first_layout is not None else layout
        t = _load_trial(p, sounds.get(p.stem), layout=lay, section_names=section_names,
                        newtons_per_count=newtons_per_count, audio_rate=audio_rate,
                        audio_offset=audio_offset, tactile_rate=tactile_rate,
                        frame_gaps=frame_gaps, shape_from=shape_from, nan_policy=nan_policy)
        if first_layout is None:
            first_layout = t["layout"]
        elif abs(t["tactile_rate"] / trials[0]["tactile_rate"] - 1) > rate_tolerance:
            raise ValueError(
                f"{p}: {t['tactile_rate']:.4f} frames/s, while {trials[0]['files']['tactile']} "
                f"has {trials[0]['tactile_rate']:.4f}; resample the trials to one rate."
            )
        elif t["audio_rate"] != trials[0]["audio_rate"]:
            raise ValueError(f"{p}: audio at {t['audio_rate']} Hz, the first trial's at "
                             f"{trials[0]['audio_rate']} Hz; pass audio_rate to resample.")
        trials.append(t)
    return _bunch(trials, first_layout)
