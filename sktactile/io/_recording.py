"""Whole recordings: a Tekscan export and its microphone file, aligned on one clock."""

import math
import os
import warnings
from pathlib import Path

import numpy as np
from sklearn.utils import Bunch

from sktactile.io._audio_files import calendar_day, clock_seconds, read_audio
from sktactile.io._tekscan_export import (
    TekscanFrameWarning,
    _read,
    layout_from_recording,
    tekscan_to_newtons,
)
from sktactile.utils._options import spell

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


def _positive(value, keyword, unit):
    """``value`` as a positive finite float (None stays None), or an error naming it."""
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not (math.isfinite(number) and number > 0):
        raise ValueError(f"{spell(keyword)} must be a positive number ({unit}), got {value!r}.")
    return number


def _check_options(*, newtons_per_count, sensel_area, audio_rate, audio_offset, tactile_rate,
                   frame_gaps, shape_from, nan_policy, split_seconds):
    """Every loading option checked before any file is read; returns the numbers."""
    for keyword, value, allowed in (("frame_gaps", frame_gaps, ("raise", "interpolate", "keep")),
                                    ("shape_from", shape_from, ("header", "data")),
                                    ("nan_policy", nan_policy, ("raise", "zero"))):
        if value not in allowed:
            raise ValueError(f"{spell(keyword)} must be one of {', '.join(allowed)}; got "
                             f"{value!r}.")
    if isinstance(audio_offset, str):
        if audio_offset != "files":
            raise ValueError(f'{spell("audio_offset")} must be "files" or a number of seconds, '
                             f"got {audio_offset!r}.")
    elif isinstance(audio_offset, bool) or not math.isfinite(float(audio_offset)):
        raise ValueError(f"{spell('audio_offset')} must be a finite number of seconds or "
                         f'"files", got {audio_offset!r}.')
    return {"newtons_per_count": _positive(newtons_per_count, "newtons_per_count", "N per count"),
            "sensel_area": _positive(sensel_area, "sensel_area", "mm²"),
            "audio_rate": _positive(audio_rate, "audio_rate", "Hz"),
            "tactile_rate": _positive(tactile_rate, "tactile_rate", "Hz"),
            "split_seconds": _positive(split_seconds, "split_seconds", "s")}


def _first_gap(rec):
    """Where the first dropped or repeated frame is, in words."""
    if rec.frame_gaps:
        g = rec.frame_gaps[0]
        where = ("before the first frame" if g["after_frame"] is None
                 else f"after frame {g['after_frame']}")
        return f"first: {g['missing']} {where}, line {g['line']}"
    r = rec.repeated_frames[0]
    return f"first: frame {r['frame']} {r['kind'].replace('_', ' ')}, line {r['line']}"


def _regularise(rec, frames, time, step, frame_gaps, name):
    """Frames on a regular clock: as read, or dropped frames filled in (``interpolate``)."""
    if not (rec.frame_gaps or rec.repeated_frames):
        return frames, time, []
    missing = sum(g["missing"] for g in rec.frame_gaps)
    found = (f"{missing} frame(s) missing and {len(rec.repeated_frames)} repeated or out of "
             f"order ({_first_gap(rec)})")
    if frame_gaps == "raise":
        raise ValueError(
            f"{name}: {found}; the models count frames, not seconds. Pass "
            f"{spell('frame_gaps', 'interpolate')} to fill them in on a regular clock, or "
            f"{spell('frame_gaps', 'keep')} to use the frames as they are."
        )
    if frame_gaps == "keep":
        warnings.warn(f"{name}: {found}; kept as read ({spell('frame_gaps', 'keep')}).",
                      TekscanFrameWarning, stacklevel=4)
        return frames, time, []
    if rec.repeated_frames:
        raise ValueError(
            f"{name}: frames repeated or out of order ({_first_gap(rec)}); they cannot be "
            f"interpolated onto a regular clock: remove them from the export, or pass "
            f"{spell('frame_gaps', 'keep')}."
        )
    if not (np.all(np.isfinite(time)) and step):
        raise ValueError(f"{name}: no frame times (SECONDS_PER_FRAME or timestamps) to "
                         f"interpolate the dropped frames on: pass {spell('tactile_rate')}.")
    n = int(round(time[-1] / step)) + 1
    grid = np.arange(n) * step
    flat = frames.reshape(len(time), -1)
    filled = np.empty((n, flat.shape[1]))
    for j in range(flat.shape[1]):
        filled[:, j] = np.interp(grid, time, flat[:, j])
    known = np.isin(np.round(grid / step).astype(int), np.round(time / step).astype(int))
    interpolated = np.flatnonzero(~known).tolist()
    warnings.warn(f"{name}: {found}; filled in by linear interpolation "
                  f"({spell('frame_gaps', 'interpolate')}).", TekscanFrameWarning, stacklevel=4)
    return filled.reshape((n,) + frames.shape[1:]), grid, interpolated


def _read_mask(root):
    """``mask.npy`` and ``section_names.txt`` of a folder: (mask, names, mask file) or Nones."""
    mask_file, names_file = root / "mask.npy", root / "section_names.txt"
    if not mask_file.exists():
        if names_file.exists():
            raise ValueError(f"{names_file}: section names without a mask: save the section "
                             f"label of every grid cell as {mask_file.name} beside it.")
        return None, None, None
    try:
        mask = np.load(mask_file, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise ValueError(f"{mask_file}: not a NumPy array file ({exc}).") from None
    if mask.ndim != 2 or not np.issubdtype(mask.dtype, np.integer):
        raise ValueError(
            f"{mask_file}: a mask is a 2-D array of integer section labels (rows, cols of the "
            f"export's grid; -1: no section); got shape {mask.shape}, dtype {mask.dtype} "
            "(save it with np.save(path, mask.astype(int)))."
        )
    names = None
    if names_file.exists():
        names = [line.strip() for line in names_file.read_text().splitlines() if line.strip()]
    return mask, names, mask_file


def _resolve_layout(layout, rec, section_names, name, *, mask_file=None, layout_from=None):
    from sktactile.preprocessing import TekscanLayout

    grid = rec.frames.shape[1:]
    if isinstance(layout, TekscanLayout):
        if layout.grid_shape != grid:
            source = f" (from {layout_from})" if layout_from else ""
            raise ValueError(
                f"{name}: the recording's grid is {grid} (rows, cols) but the layout's is "
                f"{layout.grid_shape}{source}: every trial must come from one sensor grid."
            )
        return layout
    if layout is None:
        return layout_from_recording(rec)
    mask = np.asarray(layout)
    what = mask_file or "the mask"
    if mask.shape != grid:
        raise ValueError(f"{what} has shape {mask.shape}, the grid of {name} is {grid} (rows, "
                         "cols): draw the mask on the export's grid.")
    if mask_file is not None and section_names is not None:
        labels = np.unique(mask[mask >= 0])
        n = int(labels.max()) + 1 if labels.size else 0
        if len(section_names) != n:
            raise ValueError(
                f"{mask_file.parent / 'section_names.txt'} names {len(section_names)} "
                f"section(s), {mask_file} has labels 0 .. {n - 1}: one name a line, "
                "one per label."
            )
    try:
        n = int(mask.max()) + 1
        names = list(section_names) if section_names is not None else [f"section{k}"
                                                                       for k in range(n)]
        return layout_from_recording(rec, mask, names)
    except ValueError as exc:
        if mask_file is None or str(exc).startswith(name):
            raise
        raise ValueError(f"{mask_file}: {exc}") from None


def _load_trial(tactile, audio, *, layout, section_names, newtons_per_count, sensel_area,
                audio_rate, audio_offset, tactile_rate, frame_gaps, shape_from, nan_policy,
                mask_file=None, layout_from=None):
    from sktactile.io._tekscan_export import tekscan_to_taxels

    name = os.fspath(tactile)
    rec = _read(name, shape_from=shape_from, warn_gaps=False)
    spf = rec.metadata.get("SECONDS_PER_FRAME_parsed")
    time = rec.time
    if not np.all(np.isfinite(time)) and tactile_rate is not None:
        start = rec.metadata.get("START_FRAME_parsed", int(rec.frame_numbers[0]))
        time = (rec.frame_numbers - start) / tactile_rate
    step = spf or (1.0 / tactile_rate if tactile_rate else None)
    if step is None and rec.time_source == "timestamps" and time.size > 1:
        step = float(np.median(np.diff(time)))
    newtons = tekscan_to_newtons(rec, newtons_per_count=newtons_per_count,
                                 sensel_area=sensel_area)
    if np.nanmin(newtons, initial=0.0) < 0:
        k, r, c = (int(i) for i in np.argwhere(newtons < 0)[0])
        raise ValueError(
            f"{name}: negative values (first: {rec.frames[k, r, c]:g} in frame "
            f"{rec.frame_numbers[k]}, row {r}, column {c}); a Tekscan export's values are "
            ">= 0: fix the export."
        )
    newtons, time, filled = _regularise(rec, newtons, time, step, frame_gaps, name)
    n_frames = newtons.shape[0]
    nominal = 1.0 / spf if spf else (tactile_rate if tactile_rate else math.nan)
    if rec.time_source == "timestamps" and n_frames > 1 and time[-1] > 0:
        measured = (n_frames - 1) / float(time[-1] - time[0])
    else:
        measured = math.nan
    rate = measured if math.isfinite(measured) else nominal
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(
            f"{name}: no frame rate (no SECONDS_PER_FRAME, no timestamps): pass "
            f"{spell('tactile_rate')} (frames per second), or add SECONDS_PER_FRAME to the "
            "export's header."
        )
    drift_ppm = (measured / nominal - 1.0) * 1e6 if math.isfinite(measured) and math.isfinite(
        nominal) else math.nan
    if math.isfinite(drift_ppm) and abs(drift_ppm) > _DRIFT_WARN_PPM:
        warnings.warn(
            f"{name}: the timestamps give {measured:.4f} frames/s, {drift_ppm:+.0f} ppm off "
            f"the nominal {nominal:.4f} (SECONDS_PER_FRAME); the trial's rate is the "
            "measured one.",
            RecordingAlignmentWarning,
            stacklevel=3,
        )
    lay = _resolve_layout(layout, rec, section_names, name, mask_file=mask_file,
                          layout_from=layout_from)
    try:
        taxels = tekscan_to_taxels(newtons, lay, nan_policy=nan_policy)
    except ValueError as exc:
        where = f" The mask is {mask_file}." if mask_file is not None else ""
        raise ValueError(f"{name}: {exc}{where}") from None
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


def _split_trial(trial, split_seconds):
    """Consecutive trials of ``split_seconds`` cut from one loaded trial (the rest dropped)."""
    rate = trial["tactile_rate"]
    name = trial["files"]["tactile"]
    total = trial["tactile"].shape[0]
    n = int(round(split_seconds * rate))
    if n < 1 or n > total:
        raise ValueError(
            f"{name}: {total} frames ({total / rate:.2f} s at {rate:.4g} Hz), "
            f"{'shorter than' if n > total else 'and'} one trial of "
            f"{spell('split_seconds', split_seconds)} ({n} frames): give a length between "
            f"{1 / rate:.3g} and {total / rate:.3g} s."
        )
    m = total // n
    digits = len(str(m))
    pieces = []
    for k in range(m):
        a, b = k * n, (k + 1) * n
        piece = dict(trial)
        piece["tactile"] = trial["tactile"][a:b]
        piece["time"] = trial["time"][a:b] - trial["time"][a]
        piece["name"] = f"{trial['name']}_part{k + 1:0{digits}d}"
        split = {"recording": name, "part": k + 1, "n_parts": m, "first_frame": a,
                 "n_frames": n, "start_s": float(trial["time"][a]),
                 "dropped_frames": total - m * n}
        if trial["audio"] is not None:
            sr = trial["audio_rate"]
            length = int(round(n * sr / rate))
            # the last part may start one sample early where the rounding of its start and
            # length overrun the aligned audio (1 / audio_rate s, well under a frame)
            first = min(int(round(a * sr / rate)), trial["audio"].size - length)
            piece["audio"] = trial["audio"][first:first + length]
            split["audio_first_sample"] = first
        piece["metadata"] = {
            **trial["metadata"], "split": split,
            "interpolated_frames": [f - a for f in trial["metadata"]["interpolated_frames"]
                                    if a <= f < b]}
        pieces.append(piece)
    return pieces


def load_recording(
    tactile,
    audio=None,
    *,
    layout=None,
    section_names=None,
    newtons_per_count=None,
    sensel_area=None,
    audio_rate=None,
    audio_offset="files",
    tactile_rate=None,
    frame_gaps="raise",
    shape_from="header",
    nan_policy="raise",
    split_seconds=None,
):
    """Load one trial: a Tekscan export and, optionally, the microphone's file beside it.

    The frames are converted to newtons per sensel (:func:`tekscan_to_newtons`), cut into
    the taxels of ``layout``, and the audio (WAV, FLAC: :func:`read_audio`) is resampled to
    ``audio_rate`` and cut so that its first sample is heard at the first tactile frame
    and it lasts as long as the touch. The result has the fields of
    :func:`~sktactile.datasets.fetch_bottle_rotation` (one trial), so the estimators,
    windowing and fusion run on it unchanged; its tactile values are newtons, so
    section it with ``TekscanSectioner(data.layout, newtons_per_count=1.0)``
    (``data.newtons_per_count``). With ``split_seconds``, one long recording becomes
    several trials.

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
        Calibration of a raw-count export (N per count), required for raw counts (none
        is assumed: :ref:`raw_counts`) and refused for calibrated exports.
    sensel_area : float, default=None
        Sensel area (mm²) of a pressure export, in place of its ``SENSEL_AREA`` (or its
        spacings' product); needed for a pressure export that has neither.
    audio_rate : float, default=None
        Audio rate to return (Hz); ``None``: the file's.
    audio_offset : "files" or float, default="files"
        Seconds from the audio's first sample to the first tactile frame (positive: the
        microphone started first). ``"files"``: from the start times the files carry (the
        export's ``TIME``/``DATE`` header or Grip frame time, the WAV's Broadcast Wave
        ``bext`` time reference); an error if either has none.
    tactile_rate : float, default=None
        Frame rate (Hz) for an export with neither ``SECONDS_PER_FRAME`` nor timestamps
        (ignored otherwise).
    frame_gaps : {"raise", "interpolate", "keep"}, default="raise"
        Dropped frames: an error, filled in by linear interpolation on the regular clock
        (listed in ``metadata[k]["interpolated_frames"]``), or kept as read; both of the
        latter with a :class:`TekscanFrameWarning`.
    shape_from : {"header", "data"}, default="header"
        Passed to :func:`read_tekscan`.
    nan_policy : {"raise", "zero"}, default="raise"
        A taxel of the layout on a ``B`` cell: an error, or 0 N.
    split_seconds : float, default=None
        Cut the recording into consecutive trials of this length:
        ``round(split_seconds * tactile_rate)`` frames each (and their audio), named
        ``<stem>_part1``, ``<stem>_part2``, ...; the frames left at the end, fewer than
        one trial, are dropped (``metadata[k]["split"]`` says where each trial starts,
        and how many frames were dropped). ``None``: the recording is one trial.

    Returns
    -------
    data : Bunch
        - ``tactile`` : ndarray of float64 (n_trials, n_frames, n_taxels), newtons per
          sensel (one trial unless ``split_seconds``);
        - ``tactile_rate`` : float (Hz), measured from the timestamps when the export has
          them, else ``1 / SECONDS_PER_FRAME``;
        - ``tactile_units`` : ``"N"``; ``newtons_per_count`` : 1.0 (for the sectioner);
        - ``audio`` : ndarray of float32 (n_trials, n_samples) or None, with
          ``n_samples = round(n_frames * audio_rate / tactile_rate)``;
        - ``audio_rate`` : float or None;
        - ``time_s`` : ndarray (n_frames,), the frame times (s) from each trial's start;
        - ``layout`` : TekscanLayout; ``wrist_angle`` : None (not recorded);
        - ``trial_names`` : list of str (the export's stem); ``filenames`` : list of dict;
        - ``metadata`` : list of dict, one per trial (header, frame gaps, alignment,
          ``split``);
        - ``material`` : None; ``params`` : dict; ``DESCR`` : str.

    Raises
    ------
    ValueError
        Naming the file: raw counts without a calibration, a layout of another grid, no
        frame rate, dropped frames (``frame_gaps="raise"``), no start time for
        ``audio_offset="files"``, audio that starts after the touch or ends before it, a
        recording shorter than ``split_seconds``. Options are checked before any file is
        read.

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

    One long recording cut into trials of 0.6 s (the last 0.2 s are dropped):

    >>> parts = load_recording(os.path.join(folder, "t.asf"), split_seconds=0.6)
    >>> parts.trial_names, parts.tactile.shape, parts.metadata[2]["split"]["first_frame"]
    (['t_part1', 't_part2', 't_part3'], (3, 60, 6), 120)
    """
    opts = _check_options(newtons_per_count=newtons_per_count, sensel_area=sensel_area,
                          audio_rate=audio_rate, audio_offset=audio_offset,
                          tactile_rate=tactile_rate, frame_gaps=frame_gaps,
                          shape_from=shape_from, nan_policy=nan_policy,
                          split_seconds=split_seconds)
    split = opts.pop("split_seconds")
    one = _load_trial(tactile, audio, layout=layout, section_names=section_names,
                      audio_offset=audio_offset, frame_gaps=frame_gaps, shape_from=shape_from,
                      nan_policy=nan_policy, **opts)
    return _bunch([one] if split is None else _split_trial(one, split), one["layout"])


def _align_audio(path, rec, name, n_frames, rate, audio_rate, audio_offset):
    sound = read_audio(path, sample_rate=audio_rate)
    if isinstance(audio_offset, str):
        touch = _tactile_start(rec)
        if touch is None or sound.start_time is None:
            missing = name if touch is None else path
            raise ValueError(
                f"{missing}: no start time in the file (export: TIME/DATE header or Grip frame "
                f"time; WAV: Broadcast Wave bext time reference), so "
                f"{spell('audio_offset', 'files')} cannot align the audio; pass "
                f"{spell('audio_offset')} in seconds (0.0 if both started together)."
            )
        offset = touch[1] - sound.start_time
        if touch[0] is not None and sound.start_day is not None:
            offset += 86400.0 * (touch[0] - sound.start_day)
        source = "files"
    else:
        offset = float(audio_offset)
        source = "given"
    sr = sound.sample_rate
    first = int(round(offset * sr))
    need = int(round(n_frames * sr / rate))
    have = sound.audio.size
    if first < 0:
        raise ValueError(
            f"{path}: the audio starts {-offset:.3f} s after the first tactile frame of "
            f"{name}; every frame needs the sound heard with it (crop the export's first "
            f"frames, or check {spell('audio_offset')})."
        )
    if first + need > have:
        raise ValueError(
            f"{path}: the audio is shorter than the touch: it covers "
            f"{max(have - first, 0) / sr:.3f} s from the first tactile frame, {name} lasts "
            f"{need / sr:.3f} s ({n_frames} frames at {rate:.4g} Hz); check "
            f"{spell('audio_offset')}, or leave the audio out ({spell('audio', False)})."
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
    sensel_area=None,
    audio=True,
    audio_rate=None,
    audio_offset="files",
    tactile_rate=None,
    frame_gaps="raise",
    shape_from="header",
    nan_policy="raise",
    rate_tolerance=1e-3,
    split_seconds=None,
):
    """Load a folder of trials: every Tekscan export, with the audio file of the same name.

    Each export (``*.asf``, ``*.csv``, sorted by name) is loaded with
    :func:`load_recording`, paired with the ``.wav`` or ``.flac`` file of the same stem
    when there is one (all trials or none; ``audio=False`` leaves the audio files out).
    Without ``layout``, a mask ``mask.npy`` in the folder (section labels on the grid,
    ``-1``: none) and ``section_names.txt`` (one name a line) are used when present, else
    the whole sensor is one section (see :ref:`describe_sensor`).

    Trials of different lengths are kept as they are: ``tactile`` (and ``audio``,
    ``time_s``) are then lists of arrays, one per trial, and ``lengths`` says how long
    each is; :func:`~sktactile.preprocessing.make_windows` takes such lists. With
    ``split_seconds``, every recording is cut into trials of that length.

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
    sensel_area : float, default=None
        As in :func:`load_recording`.
    audio : bool, default=True
        Pair each export with the audio file of its name; ``False``: ignore the audio
        files (the trials have no audio).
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
    split_seconds : float, default=None
        As in :func:`load_recording`, for every recording of the folder.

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
        audio when others have it, a mask or section names that do not fit the grid, a
        grid or tactile rate that differs from the first trial's, or any error of
        :func:`load_recording`.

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
    opts = _check_options(newtons_per_count=newtons_per_count, sensel_area=sensel_area,
                          audio_rate=audio_rate, audio_offset=audio_offset,
                          tactile_rate=tactile_rate, frame_gaps=frame_gaps,
                          shape_from=shape_from, nan_policy=nan_policy,
                          split_seconds=split_seconds)
    split = opts.pop("split_seconds")
    tolerance = float(rate_tolerance) if isinstance(rate_tolerance, int | float) else math.nan
    if isinstance(rate_tolerance, bool) or not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"{spell('rate_tolerance')} must be a number >= 0 (a relative "
                         f"difference), got {rate_tolerance!r}.")
    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"{root}: not a folder; {spell('folder')} is the folder of your "
                         "recordings.")
    files = sorted(p for p in root.iterdir() if p.is_file())
    exports = [p for p in files if p.suffix.lower() in TACTILE_SUFFIXES]
    sounds = ({p.stem: p for p in files if p.suffix.lower() in AUDIO_SUFFIXES} if audio
              else {})
    if not exports:
        raise ValueError(
            f"{root}: no recordings (Tekscan exports {', '.join(TACTILE_SUFFIXES)}) in the "
            "folder."
        )
    orphans = sorted(set(sounds) - {p.stem for p in exports})
    if orphans:
        raise ValueError(f"{sounds[orphans[0]]}: an audio file without a Tekscan export of "
                         "the same name: rename or remove it, or leave the audio out "
                         f"({spell('audio', False)}).")
    with_audio = [p.stem in sounds for p in exports]
    if any(with_audio) and not all(with_audio):
        lacking = exports[with_audio.index(False)]
        raise ValueError(f"{lacking}: no audio file of the same name (.wav, .flac), while "
                         f"other trials have one: add it, or leave the audio out "
                         f"({spell('audio', False)}).")
    mask_file = None
    if layout is None:
        layout, names, mask_file = _read_mask(root)
        if section_names is None:
            section_names = names
    trials, first = [], None
    for p in exports:
        # one layout for every trial: the first trial's (a grid that differs is named)
        t = _load_trial(p, sounds.get(p.stem), layout=layout if first is None else first["layout"],
                        section_names=section_names, audio_offset=audio_offset,
                        frame_gaps=frame_gaps, shape_from=shape_from, nan_policy=nan_policy,
                        mask_file=mask_file,
                        layout_from=None if first is None else first["files"]["tactile"],
                        **opts)
        if first is None:
            first = t
        elif abs(t["tactile_rate"] / first["tactile_rate"] - 1) > tolerance:
            raise ValueError(
                f"{p}: {t['tactile_rate']:.4f} frames/s, while {first['files']['tactile']} "
                f"has {first['tactile_rate']:.4f}, more than {spell('rate_tolerance')} "
                f"{tolerance:g} apart (relative): resample the trials to one rate, or allow "
                "a larger difference."
            )
        elif t["audio_rate"] != first["audio_rate"]:
            raise ValueError(f"{p}: audio at {t['audio_rate']} Hz, the first trial's at "
                             f"{first['audio_rate']} Hz; pass {spell('audio_rate')} to "
                             "resample them to one rate.")
        trials.extend([t] if split is None else _split_trial(t, split))
    return _bunch(trials, first["layout"])
