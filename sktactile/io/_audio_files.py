"""Audio files beside tactile recordings: WAV/FLAC reading, resampling, start times."""

import io
import math
import os
import re
import struct
from pathlib import Path

import numpy as np
from sklearn.utils import Bunch

from sktactile.utils._files import atomic_write

_CLOCK_RE = re.compile(
    r"(\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?\s*([AaPp][Mm])?"
)
_DATE_RE = re.compile(r"(\d{4})-(\d{1,2})-(\d{1,2})|(\d{1,2})/(\d{1,2})/(\d{4})")


def clock_seconds(text):
    """Seconds since midnight of a clock time (``6:40:38.2PM``, ``18:40:38.200``), or None.

    Examples
    --------
    >>> from sktactile.io._audio_files import clock_seconds
    >>> round(clock_seconds("12/07/2013 6:40:38.2PM"), 3)
    67238.2
    """
    m = _CLOCK_RE.search(str(text))
    if m is None:
        return None
    hours, minutes = int(m.group(1)), int(m.group(2))
    seconds = float(m.group(3) or 0.0)
    meridiem = (m.group(4) or "").lower()
    if meridiem == "pm" and hours < 12:
        hours += 12
    elif meridiem == "am" and hours == 12:
        hours = 0
    if hours > 23 or minutes > 59 or seconds >= 61:
        return None
    return hours * 3600 + minutes * 60 + seconds


def calendar_day(text):
    """Day number (proleptic Gregorian ordinal) of a ``YYYY-MM-DD`` or ``MM/DD/YYYY`` date."""
    import datetime

    m = _DATE_RE.search(str(text))
    if m is None:
        return None
    try:
        if m.group(1):
            d = datetime.date(int(m.group(1)), int(m.group(2)), int(m.group(3)))
        else:  # Tekscan writes US dates: month/day/year
            d = datetime.date(int(m.group(6)), int(m.group(4)), int(m.group(5)))
    except ValueError:
        return None
    return d.toordinal()


def _riff_chunks(data):
    """(id, offset of the payload, size) of each chunk of a RIFF/WAVE byte string."""
    if len(data) < 12 or data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        return []
    out, pos = [], 12
    while pos + 8 <= len(data):
        cid, size = data[pos:pos + 4], struct.unpack("<I", data[pos + 4:pos + 8])[0]
        out.append((cid, pos + 8, size))
        pos += 8 + size + (size & 1)
    return out


def _bext_start(path, file_rate):
    """Start (day ordinal or None, seconds since midnight) from a WAV's BWF ``bext`` chunk."""
    with open(path, "rb") as f:
        head = f.read(12)
        if head[:4] != b"RIFF" or head[8:12] != b"WAVE":
            return None
        f.seek(0)
        data = f.read()
    for cid, offset, size in _riff_chunks(data):
        if cid == b"bext" and size >= 346:
            chunk = data[offset:offset + size]
            date = chunk[320:330].decode("ascii", "replace")
            low, high = struct.unpack("<II", chunk[338:346])
            return calendar_day(date), ((high << 32) | low) / float(file_rate)
    return None


def read_audio(path, *, sample_rate=None):
    """Read a WAV or FLAC file as mono float32, resampled to the rate asked.

    Parameters
    ----------
    path : str or os.PathLike
        Audio file (anything soundfile reads: WAV, FLAC, OGG, ...).
    sample_rate : float, default=None
        Rate (Hz) to return; ``None``: the file's own rate. Resampling uses
        ``librosa.resample`` and is reported in ``resampled``.

    Returns
    -------
    audio : Bunch
        - ``audio`` : ndarray of float32 (n_samples,), the channels averaged;
        - ``sample_rate`` : float, the rate of ``audio``;
        - ``file_rate`` : float, the file's rate;
        - ``resampled`` : bool;
        - ``n_channels`` : int;
        - ``start_time`` : float or None, seconds since midnight of the first sample,
          from a WAV's Broadcast Wave ``bext`` chunk (``TimeReference``);
        - ``start_day`` : int or None, the ``bext`` date as a day ordinal;
        - ``filename`` : str.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from sktactile.io import read_audio, write_audio
    >>> path = os.path.join(tempfile.mkdtemp(), "mic.wav")
    >>> write_audio(path, np.zeros(800, dtype=np.float32), sample_rate=8000,
    ...             start_time="18:40:38.5")
    >>> a = read_audio(path)
    >>> a.audio.shape, a.sample_rate, a.start_time
    ((800,), 8000.0, 67238.5)
    """
    from sktactile.utils import import_optional_dependency

    sf = import_optional_dependency("soundfile", purpose="reading audio files")
    name = os.fspath(path)
    try:
        data, file_rate = sf.read(name, dtype="float32", always_2d=True)
    except Exception as exc:  # soundfile raises its own LibsndfileError (a RuntimeError)
        raise ValueError(f"{name}: not a readable audio file ({exc}).") from exc
    if data.shape[0] == 0:
        raise ValueError(f"{name}: the audio file holds no samples.")
    audio = data.mean(axis=1, dtype=np.float64).astype(np.float32)
    file_rate = float(file_rate)
    rate = file_rate if sample_rate is None else float(sample_rate)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"sample_rate must be a positive number, got {sample_rate!r}.")
    resampled = rate != file_rate
    if resampled:
        librosa = import_optional_dependency("librosa", purpose="resampling audio")
        audio = librosa.resample(audio, orig_sr=file_rate, target_sr=rate).astype(np.float32)
    start = _bext_start(name, file_rate)
    return Bunch(
        audio=audio,
        sample_rate=rate,
        file_rate=file_rate,
        resampled=resampled,
        n_channels=int(data.shape[1]),
        start_time=None if start is None else start[1],
        start_day=None if start is None else start[0],
        filename=name,
    )


def write_audio(path, audio, *, sample_rate, start_time=None, start_date=None):
    """Write mono audio as a 32-bit float WAV (or FLAC, 24-bit) file, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        ``.wav`` or ``.flac``.
    audio : array-like of shape (n_samples,)
        Samples in [-1, 1].
    sample_rate : int
        Rate (Hz), required.
    start_time : str or float, default=None
        Clock time of the first sample (``"18:40:38.5"`` or seconds since midnight),
        written in a Broadcast Wave ``bext`` chunk (WAV only) so that
        :func:`read_audio` and :func:`load_recording` find it.
    start_date : str, default=None
        ``YYYY-MM-DD`` date written with ``start_time``.

    Examples
    --------
    See :func:`read_audio`.
    """
    from sktactile.utils import import_optional_dependency

    sf = import_optional_dependency("soundfile", purpose="writing audio files")
    audio = np.asarray(audio, dtype=np.float32)
    if audio.ndim != 1 or audio.size == 0:
        raise ValueError(f"audio must be a non-empty 1-D array, got shape {audio.shape}.")
    name = os.fspath(path)
    flac = name.lower().endswith(".flac")
    if flac and start_time is not None:
        raise ValueError("start_time is written in a WAV bext chunk; FLAC files have none.")
    buf = io.BytesIO()
    if flac:
        sf.write(buf, audio, int(sample_rate), format="FLAC", subtype="PCM_24")
    else:
        sf.write(buf, audio, int(sample_rate), format="WAV", subtype="FLOAT")
    data = buf.getvalue()
    if start_time is not None:
        seconds = (clock_seconds(start_time) if isinstance(start_time, str)
                   else float(start_time))
        if seconds is None:
            raise ValueError(f"start_time {start_time!r} is not a clock time (HH:MM:SS.f).")
        ref = int(round(seconds * int(sample_rate)))
        date = (start_date or "").encode("ascii")[:10].ljust(10, b"\0")
        clock = f"{int(seconds // 3600):02d}:{int(seconds % 3600 // 60):02d}:" \
                f"{int(seconds % 60):02d}".encode("ascii")
        payload = (b"\0" * 256 + b"sktactile".ljust(32, b"\0") + b"\0" * 32 + date + clock
                   + struct.pack("<II", ref & 0xFFFFFFFF, ref >> 32) + struct.pack("<H", 1)
                   + b"\0" * (64 + 190))
        chunk = b"bext" + struct.pack("<I", len(payload)) + payload
        body = data[12:] + chunk
        data = b"RIFF" + struct.pack("<I", 4 + len(body)) + b"WAVE" + body
    atomic_write(name, lambda tmp: Path(tmp).write_bytes(data))
