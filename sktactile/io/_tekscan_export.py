"""Reader and writer of Tekscan ASCII exports (I-Scan, F-Scan and Grip ``.asf``/``.csv``)."""

import io
import math
import os
import re
import warnings
from pathlib import Path

import numpy as np
from sklearn.utils import Bunch

from sktactile.io._units import AREA_MM2, LENGTH_MM, newtons_per_unit, unit_kind
from sktactile.utils._files import atomic_write
from sktactile.utils._options import spell


class TekscanFrameWarning(UserWarning):
    """An export's frames are not one per frame period: dropped, repeated or out of order.

    Emitted by :func:`read_tekscan`; the recording's ``frame_gaps`` and ``repeated_frames``
    list the frames concerned.
    """


_INT_KEYS = ("ROWS", "COLS", "START_FRAME", "END_FRAME", "MIRROR_ROW", "MIRROR_COL")
_FLOAT_KEYS = ("NOISE_THRESHOLD", "SECONDS_PER_FRAME", "SATURATION_PRESSURE")
_MEASURE_KEYS = ("ROW_SPACING", "COL_SPACING", "SENSEL_AREA")
# keys whose conflicting repetition is an error (they decide the shape, the time or units)
_STRUCTURAL = _INT_KEYS[:4] + _MEASURE_KEYS + ("SECONDS_PER_FRAME", "UNITS")
# keys followed by free text, possibly over several lines, never parsed as keys
_TEXT_KEYS = ("COMMENTS", "HEADER_TEXT")
_KNOWN_KEYS = frozenset(
    _INT_KEYS
    + _FLOAT_KEYS
    + _MEASURE_KEYS
    + _TEXT_KEYS
    + ("DATA_TYPE", "VERSION", "HARDWARE", "SOFTWARE", "SENSOR_TYPE", "UNITS", "TIME", "DATE",
       "FILENAME", "MAP_VERSION", "CALIBRATION_INFO", "EXPORTED_BY")
)
_FRAME_RE = re.compile(r"^Frame\s+(-?\d+)(?=$|[\s,;:(])(.*)$")
_KEY_LINE = re.compile(r"^([A-Z][A-Z0-9_]*):?(?:\s+(.*))?$")
_NUMBER_RE = re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")
_TIMESTAMP_RE = re.compile(
    r"time\s*stamp\s*[:=]?\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)", re.IGNORECASE
)
_DATETIME_RE = re.compile(r"\d{1,4}[/.-]\d{1,2}[/.-]\d{1,4}|\d{1,2}:\d{2}")
_DATA_START = frozenset("0123456789-+.B")
_BAD_CHAR = re.compile(r"[^0-9.,B \t\n+\-eE]")


def _error(path, lineno, message):
    where = f"{path}: " if path else ""
    return ValueError(f"{where}line {lineno}: {message}")


def _clean_header(line):
    # CSV variants pad header lines with commas: "ROWS 44,,,,"; some use "ROWS,44"
    line = line.strip().rstrip(",").strip()
    if "," in line and " " not in line.split(",", 1)[0]:
        key, _, rest = line.partition(",")
        line = f"{key} {' '.join(rest.replace(',', ' ').split())}"
    return line


def _number(text, kind, path, lineno, key):
    try:
        value = kind(text)
    except ValueError:
        raise _error(path, lineno, f"{key} must be a number, got {text!r}.") from None
    if kind is float and not math.isfinite(value):
        raise _error(path, lineno, f"{key} must be finite, got {text!r}.")
    return value


def _measure(text, table, path, lineno, key, default_unit):
    parts = text.split()
    if not parts:
        raise _error(path, lineno, f"{key} has no value.")
    value = _number(parts[0], float, path, lineno, key)
    unit = "".join(parts[1:]).lower() if len(parts) > 1 else default_unit
    if unit not in table:
        raise _error(path, lineno, f"{key} has the unknown unit {unit!r} (known: {sorted(table)}).")
    return value * table[unit]


def _well_formed(key, value):
    """Whether ``KEY value`` reads as a header field (used to end a free-text block)."""
    parts = value.split()
    if key in _INT_KEYS:
        return len(parts) == 1 and re.fullmatch(r"-?\d+", parts[0]) is not None
    if key in _FLOAT_KEYS:
        return len(parts) == 1 and _NUMBER_RE.match(parts[0]) is not None
    if key in _MEASURE_KEYS:
        table = AREA_MM2 if key == "SENSEL_AREA" else LENGTH_MM
        return (1 <= len(parts) and _NUMBER_RE.match(parts[0]) is not None
                and (len(parts) == 1 or "".join(parts[1:]).lower() in table))
    if key == "UNITS":
        return 1 <= len(parts) <= 2
    return key in _KNOWN_KEYS or "_" in key


class _Header:
    """Header fields with the line each came from; free text kept apart."""

    def __init__(self, path):
        self.path = path
        self.fields, self.line_of, self.text = {}, {}, []

    def set(self, key, value, lineno):
        old = self.fields.get(key)
        if old is not None and key in _STRUCTURAL and old.split() != value.split():
            raise _error(
                self.path, lineno,
                f"{key} is given twice with different values: {old!r} (line "
                f"{self.line_of[key]}) and {value!r}.",
            )
        if old is None or key not in _STRUCTURAL:
            self.fields[key] = value
            self.line_of[key] = lineno


def _read_header(lines, stop, header):
    block = None  # the free-text key being continued
    for i in range(stop):
        line = _clean_header(lines[i])
        if not line:
            continue
        m = _KEY_LINE.match(line)
        if block is not None:
            if m is not None and m.group(1) not in header.fields and _well_formed(
                m.group(1), (m.group(2) or "").strip()
            ):
                block = None
            else:
                text = lines[i].strip()
                old = header.fields[block]
                header.fields[block] = f"{old}\n{text}" if old else text
                continue
        if m is None:  # free text outside a COMMENTS block: kept, not interpreted
            header.text.append(line)
            continue
        key, value = m.group(1), (m.group(2) or "").strip()
        header.set(key, value, i + 1)
        if key in _TEXT_KEYS:
            block = key


def _frame_extras(rest):
    """Timestamp (s) and other fields written after ``Frame N`` on its line."""
    rest = rest.strip().strip(",").strip()
    if not rest:
        return None, None
    m = _TIMESTAMP_RE.search(rest)
    if m is not None:
        return float(m.group(1)), None
    info, stamp, pending = {}, None, None
    for token in (t.strip() for t in rest.split(",")):
        if not token:
            continue
        if pending is not None:
            info[pending] = token
            pending = None
        elif token.endswith("="):
            pending = token[:-1].strip()
        elif "=" in token:
            k, _, v = token.partition("=")
            info[k.strip()] = v.strip()
        elif stamp is None and _NUMBER_RE.match(token):
            stamp = float(token)
        elif "datetime" not in info and _DATETIME_RE.search(token):
            info["datetime"] = token
        else:
            info.setdefault("text", []).append(token)
    return stamp, info or None


def read_tekscan(path, *, shape_from="header"):
    """Read a Tekscan ASCII export (I-Scan, F-Scan, Grip ``.asf`` / ``.csv``).

    A movie export holds ``KEY value`` header lines (``ROWS``, ``COLS``, ``ROW_SPACING 0.46
    cm``, ``COL_SPACING``, ``SENSEL_AREA 0.2116 cm2``, ``NOISE_THRESHOLD``,
    ``SECONDS_PER_FRAME``, ``START_FRAME``, ``END_FRAME``, ``UNITS``, ``MIRROR_ROW``,
    ``MIRROR_COL``, calibration fields, ``COMMENTS:``, ...), then a line ``ASCII_DATA @@``,
    then blocks of a ``Frame N`` line followed by ``ROWS`` lines of ``COLS``
    comma-separated values, where ``B`` marks a cell outside the sensor outline. The
    variants written by Tekscan's programs are all read:

    - a final ``@@`` line (F-Scan, I-Scan, Grip);
    - free text under ``COMMENTS:`` or ``HEADER_TEXT``, on its line or the lines below,
      never parsed as header keys: the text ends at the next well-formed header field
      not given yet (``ROWS 1 and 2 were taped`` stays text), or at ``ASCII_DATA @@``;
    - header keys after ``ASCII_DATA @@`` (e.g. ``END_FRAME``), merged with the header;
    - ``Frame N, timestamp T`` / ``Frame N timestamp T`` lines: ``time`` then comes from
      the timestamps (seconds);
    - headerless single-frame Grip CSVs: ``Frame 1, 0,, 12/07/2013 6:40:38.2PM,,,Raw
      Sum=,,45``, the rows, ``@@`` (shape from the data, no spacing, the first number
      after the frame number taken as the frame's time in s, the other fields in
      ``frame_info``);
    - CRLF or LF line ends, the trailing commas of CSV exports, ``UNITS`` in any case.

    Dropped, repeated or out-of-order frames (from the frame numbers, the timestamps, or
    ``START_FRAME``/``END_FRAME``) are reported with a :class:`TekscanFrameWarning` and
    in ``frame_gaps`` / ``repeated_frames``; a ``ROWS``/``COLS`` that contradicts the data
    raises an error that says so (or, with ``shape_from="data"``, the data's shape is used).

    Parameters
    ----------
    path : str, os.PathLike or file-like
        File to read (a file object opened in text or binary mode also works).
    shape_from : {"header", "data"}, default="header"
        Where the grid shape comes from: the header's ``ROWS``/``COLS`` (checked against
        every frame), or the data (the rows of the first frame; every frame must agree).
        Headerless files always take it from the data.

    Returns
    -------
    recording : Bunch
        - ``frames`` : ndarray of float64, shape (n_frames, rows, cols), NaN at ``B`` cells;
        - ``time`` : ndarray (n_frames,), seconds from the first exported frame: the
          per-frame timestamps minus the first when every frame line has one, otherwise
          ``(N - START_FRAME) * SECONDS_PER_FRAME`` for the frame numbered ``N``; NaN
          with neither;
        - ``time_source`` : ``"timestamps"``, ``"frame_numbers"`` or None;
        - ``frame_numbers`` : ndarray of int (n_frames,), the ``N`` of each block;
        - ``frame_gaps`` : list of dict, one per gap: ``after_frame`` (None before the
          first), ``missing`` (frames), ``line``, ``source`` (``"frame_numbers"``,
          ``"timestamps"`` or ``"header"``);
        - ``repeated_frames`` : list of dict (``frame``, ``line``, ``kind``: ``"repeated"``
          or ``"out_of_order"``);
        - ``frame_info`` : list (n_frames,) of dict or None, the other fields of each
          ``Frame`` line (e.g. Grip's ``datetime`` and ``Raw Sum``);
        - ``row_spacing``, ``col_spacing`` : float, mm (NaN when absent);
        - ``sensel_area`` : float, mm² (``ROW_SPACING * COL_SPACING`` when the header has
          no ``SENSEL_AREA``; NaN without either);
        - ``units`` : str or None, the ``UNITS`` field as written (e.g. ``"RAW"``,
          ``"KPa"``);
        - ``unit_kind`` : ``"raw"``, ``"pressure"``, ``"force"`` or ``"unknown"``;
        - ``newtons_per_unit`` : float, the force (N) of one unit on one sensel
          (pressure x ``sensel_area``); NaN for raw counts;
        - ``headerless`` : bool;
        - ``filename`` : str or None, the path read;
        - ``metadata`` : dict of every header field, values as written (str), plus parsed
          numbers for the known numeric keys (``ROWS_parsed``, ...) and ``HEADER_TEXT``
          (free-text lines outside a ``COMMENTS`` block). ``MIRROR_ROW``/``MIRROR_COL``
          are reported, not applied.

    Raises
    ------
    ValueError
        For a file that is not an export, a missing ``ROWS``/``COLS``, a ``ROWS``/``COLS``
        that contradicts the data, a row with the wrong number of values, a value that is
        not a number or ``B``, a truncated frame, frame numbers outside
        ``START_FRAME``-``END_FRAME``, or a header field given twice with different
        values; the message names the file and the line.

    See Also
    --------
    write_tekscan : the inverse, for every variant above.
    tekscan_to_taxels : cut the frames into a :class:`~sktactile.preprocessing.TekscanLayout`.
    tekscan_to_newtons : pressures (or calibrated counts) to newtons per sensel.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from sktactile.io import read_tekscan, write_tekscan
    >>> frames = np.array([[[0, 5], [np.nan, 7]], [[1, 2], [np.nan, 3]]])
    >>> path = os.path.join(tempfile.mkdtemp(), "grip.asf")
    >>> write_tekscan(path, frames, row_spacing=4.6, col_spacing=4.6, seconds_per_frame=0.01)
    >>> rec = read_tekscan(path)
    >>> rec.frames[1].tolist(), rec.time.tolist(), rec.row_spacing
    ([[1.0, 2.0], [nan, 3.0]], [0.0, 0.01], 4.6)
    """
    return _read(path, shape_from=shape_from)


def _read(path, *, shape_from="header", warn_gaps=True):
    """:func:`read_tekscan`; ``warn_gaps=False`` for a caller that reports gaps itself."""
    if shape_from not in ("header", "data"):
        raise ValueError(f'shape_from must be "header" or "data", got {shape_from!r}.')
    if hasattr(path, "read"):
        text = path.read()
        if isinstance(text, bytes):
            text = text.decode("latin-1")
        name = getattr(path, "name", None)
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        return _parse(lines, name if isinstance(name, str) else None, shape_from=shape_from,
                      warn_gaps=warn_gaps)
    name = os.fspath(path)
    with open(name, encoding="latin-1", newline=None) as f:
        lines = f.read().split("\n")
    return _parse(lines, name, shape_from=shape_from, warn_gaps=warn_gaps)


def _is_data_row(s):
    c = s[0]
    return c in _DATA_START and (c != "B" or len(s) == 1 or s[1] in ", \t")


def _parse(lines, path=None, *, shape_from="header", warn_gaps=True):
    n_lines = len(lines)
    header_end = next(
        (i for i, raw in enumerate(lines) if raw.strip().rstrip(",").strip() == "ASCII_DATA @@"),
        None,
    )
    first = next((i for i, raw in enumerate(lines) if raw.strip()), 0)
    headerless = header_end is None and bool(_FRAME_RE.match(lines[first].strip()))
    if header_end is None and not headerless:
        raise _error(
            path,
            first + 1,
            "not a Tekscan ASCII export: no 'ASCII_DATA @@' line found and no 'Frame N' line "
            f"to start a headerless Grip export (starts with {lines[first].strip()[:40]!r}).",
        )
    header = _Header(path)
    if not headerless:
        _read_header(lines, header_end, header)
    data_start = first if headerless else header_end + 1

    # one pass over the data: frame lines, rows, header keys, the final '@@'
    numbers, rests, frame_line, first_row = [], [], [], []
    rows_text, rows_line = [], []
    for i in range(data_start, n_lines):
        s = lines[i].strip()
        if not s:
            continue
        if _is_data_row(s):
            if not numbers:
                raise _error(path, i + 1, f"expected a 'Frame N' line, got {s[:40]!r}.")
            rows_text.append(s.rstrip(", \t"))
            rows_line.append(i)
            continue
        if s[0] == "F":
            m = _FRAME_RE.match(s)
            if m is not None:
                numbers.append(int(m.group(1)))
                rests.append(m.group(2))
                frame_line.append(i)
                first_row.append(len(rows_text))
                continue
        if s.rstrip(", \t") == "@@":
            continue
        m = _KEY_LINE.match(_clean_header(s))
        if m is not None and m.group(1) != "ASCII_DATA":
            header.set(m.group(1), (m.group(2) or "").strip(), i + 1)
            continue
        raise _error(path, i + 1, f"expected a 'Frame N' line, got {s[:40]!r}.")
    if not numbers:
        raise _error(path, n_lines, "no 'Frame N' block after 'ASCII_DATA @@'.")

    metadata, line_of = header.fields, header.line_of
    if header.text:  # free text outside a COMMENTS block
        if metadata.get("HEADER_TEXT"):
            metadata["HEADER_TEXT"] = "\n".join([metadata["HEADER_TEXT"], *header.text])
        else:
            metadata["HEADER_TEXT"] = header.text
    parsed = {}
    for key in _INT_KEYS:
        if key in metadata:
            text = metadata[key].split()[0] if metadata[key] else ""
            parsed[key] = _number(text, int, path, line_of[key], key)
    for key in _FLOAT_KEYS:
        if key in metadata and metadata[key]:
            parsed[key] = _number(metadata[key].split()[0], float, path, line_of[key], key)
    from_data = headerless or shape_from == "data"
    if not from_data:
        for key in ("ROWS", "COLS"):
            if key not in parsed:
                raise _error(
                    path, header_end + 1,
                    f"the header before 'ASCII_DATA @@' has no {key} (add it, or read "
                    f"with {spell('shape_from', 'data')} to take the shape from the data).",
                )
            if parsed[key] < 1:
                raise _error(path, line_of[key], "ROWS and COLS must be >= 1.")
    rows, cols = _check_shape(
        path, parsed, line_of, from_data, numbers, frame_line, first_row, rows_text, rows_line,
        n_lines,
    )
    values = _values(path, rows_text, rows_line, cols)
    frames = values.reshape(len(numbers), rows, cols)

    spacing = {}
    for key in ("ROW_SPACING", "COL_SPACING"):
        spacing[key] = (
            _measure(metadata[key], LENGTH_MM, path, line_of[key], key, "mm")
            if metadata.get(key)
            else math.nan
        )
    if metadata.get("SENSEL_AREA"):
        area = _measure(
            metadata["SENSEL_AREA"], AREA_MM2, path, line_of["SENSEL_AREA"], "SENSEL_AREA", "mm2"
        )
    else:
        area = spacing["ROW_SPACING"] * spacing["COL_SPACING"]

    numbers = np.asarray(numbers)
    extras = [_frame_extras(r) for r in rests]
    stamps = [e[0] for e in extras]
    have = [t is not None for t in stamps]
    if any(have) and not all(have):
        k = have.index(False)
        raise _error(
            path, frame_line[k] + 1,
            f"frame {numbers[k]} has no timestamp while other frame lines have one.",
        )
    timestamps = np.asarray(stamps, dtype=float) if all(have) else None
    spf = parsed.get("SECONDS_PER_FRAME", math.nan)
    start = parsed.get("START_FRAME", int(numbers[0]))
    if timestamps is not None:
        time, time_source = timestamps - timestamps[0], "timestamps"
    elif math.isfinite(spf):
        time, time_source = (numbers - start) * spf, "frame_numbers"
    else:
        time, time_source = np.full(numbers.shape, math.nan), None
    gaps, repeats = _frame_gaps(path, numbers, frame_line, timestamps, spf, parsed, n_lines)
    if warn_gaps and (gaps or repeats):
        warnings.warn(_gap_message(path, gaps, repeats), TekscanFrameWarning, stacklevel=4)
    metadata.update({f"{k}_parsed": v for k, v in parsed.items()})
    units = metadata.get("UNITS") or None
    return Bunch(
        frames=frames,
        time=np.asarray(time, dtype=float),
        time_source=time_source,
        frame_numbers=numbers,
        timestamps=timestamps,
        frame_gaps=gaps,
        repeated_frames=repeats,
        frame_info=[e[1] for e in extras],
        row_spacing=spacing["ROW_SPACING"],
        col_spacing=spacing["COL_SPACING"],
        sensel_area=area,
        units=units,
        unit_kind=unit_kind(units),
        newtons_per_unit=newtons_per_unit(units, area),
        headerless=headerless,
        filename=path,
        metadata=metadata,
    )


def _check_shape(path, parsed, line_of, from_data, numbers, frame_line, first_row, rows_text,
                 rows_line, n_lines):
    """Rows and columns of the grid, every frame and row checked against them."""
    counts = np.diff(np.append(first_row, len(rows_text)))
    n_frames = len(numbers)
    if from_data:
        rows = int(counts[0])
        if rows == 0:
            raise _error(path, frame_line[0] + 2, f"frame {numbers[0]} has no rows.")
        hint = ""
    else:
        rows = parsed["ROWS"]
        hint = f" (or read with {spell('shape_from', 'data')})"
    bad = np.flatnonzero(counts != rows)
    if bad.size:
        k = int(bad[0])
        got = int(counts[k])
        last = rows_line[first_row[k] + got - 1] if got else frame_line[k]
        uniform = bool(np.all(counts == counts[0]))
        if not from_data and uniform and n_frames > 1:
            raise _error(
                path, line_of["ROWS"],
                f"the header's ROWS {rows} contradicts the data: every frame holds {got} rows "
                f"(frame {numbers[0]} at line {frame_line[0] + 1}); fix the header{hint}.",
            )
        if got < rows:
            extra = (f"; or the header's ROWS {rows} (line {line_of['ROWS']}) is wrong{hint}"
                     if not from_data and n_frames == 1 else "")
            raise _error(path, last + 2,
                         f"frame {numbers[k]} is truncated: {got} of {rows} rows{extra}.")
        raise _error(
            path, rows_line[first_row[k] + rows] + 1,
            f"frame {numbers[k]} has {got} rows, {rows} expected"
            + (f" (ROWS, line {line_of['ROWS']})" if not from_data else
               f" (from frame {numbers[0]})")
            + ": a 'Frame N' line is missing or the shape is wrong.",
        )
    n_values = np.fromiter((t.count(",") for t in rows_text), dtype=np.int64,
                           count=len(rows_text)) + 1
    cols = int(n_values[0]) if from_data else parsed["COLS"]
    bad = np.flatnonzero(n_values != cols)
    if bad.size:
        j = int(bad[0])
        got = int(n_values[j])
        msg = f"expected {cols} comma-separated values, got {got}"
        if not from_data and np.all(n_values == got):
            msg += (f"; every row has {got}: the header's COLS {cols} (line {line_of['COLS']}) "
                    f"contradicts the data{hint}")
        raise _error(path, rows_line[j] + 1, msg + ".")
    return rows, cols


def _values(path, rows_text, rows_line, cols):
    """All rows as one float array (NaN for ``B``); exact errors from a slow pass."""
    text = "\n".join(rows_text)
    if _BAD_CHAR.search(text) is None:
        try:
            values = np.loadtxt(io.StringIO(text.replace("B", "nan")), delimiter=",",
                                dtype=float, comments=None, ndmin=2)
        except ValueError:
            values = None
        if (values is not None and values.shape == (len(rows_text), cols)
                and not np.isinf(values).any()):
            return values
    out = np.empty((len(rows_text), cols))
    for r, (row, j) in enumerate(zip(rows_text, rows_line, strict=True)):  # line by line
        for c, v in enumerate(row.split(",")):
            v = v.strip()
            if v == "B":
                out[r, c] = math.nan
                continue
            try:
                x = float(v)
            except ValueError:
                raise _error(path, j + 1, f"{v!r} is neither a number nor 'B'.") from None
            if not math.isfinite(x):
                raise _error(path, j + 1, "values must be finite numbers or 'B'.")
            out[r, c] = x
    return out


def _frame_gaps(path, numbers, frame_line, timestamps, spf, parsed, n_lines):
    gaps, repeats = [], []
    d = np.diff(numbers)
    for k in np.flatnonzero(d != 1):
        line = frame_line[k + 1] + 1
        if d[k] > 1:
            gaps.append({"after_frame": int(numbers[k]), "missing": int(d[k] - 1), "line": line,
                         "source": "frame_numbers"})
        else:
            repeats.append({"frame": int(numbers[k + 1]), "line": line,
                            "kind": "repeated" if d[k] == 0 else "out_of_order"})
    if timestamps is not None and len(timestamps) > 1:
        dt = np.diff(timestamps)
        step = spf if math.isfinite(spf) and spf > 0 else float(np.median(dt))
        seen = {g["line"] for g in gaps} | {r["line"] for r in repeats}
        for k in range(dt.size):
            line = frame_line[k + 1] + 1
            if line in seen:
                continue
            if dt[k] <= 0:
                repeats.append({"frame": int(numbers[k + 1]), "line": line,
                                "kind": "repeated" if dt[k] == 0 else "out_of_order"})
            elif step > 0 and dt[k] > 1.5 * step:
                gaps.append({"after_frame": int(numbers[k]),
                             "missing": max(1, int(round(dt[k] / step)) - 1), "line": line,
                             "source": "timestamps"})
    if "START_FRAME" in parsed and "END_FRAME" in parsed:
        lo, hi = parsed["START_FRAME"], parsed["END_FRAME"]
        outside = np.flatnonzero((numbers < lo) | (numbers > hi))
        if outside.size:
            k = int(outside[0])
            raise _error(
                path, frame_line[k] + 1,
                f"frame {numbers[k]} lies outside the header's frames {lo}-{hi} "
                f"({hi - lo + 1} frames; the file holds {len(numbers)}).",
            )
        if numbers[0] > lo:
            gaps.insert(0, {"after_frame": None, "missing": int(numbers[0] - lo),
                            "line": frame_line[0] + 1, "source": "header"})
        if numbers[-1] < hi:
            gaps.append({"after_frame": int(numbers[-1]), "missing": int(hi - numbers[-1]),
                         "line": n_lines, "source": "header"})
    return gaps, repeats


def _gap_message(path, gaps, repeats):
    parts = []
    if gaps:
        where = [f"{g['missing']} "
                 + ("before the first frame" if g["after_frame"] is None
                    else f"after frame {g['after_frame']}") + f" (line {g['line']})"
                 for g in gaps[:5]]
        parts.append(f"{sum(g['missing'] for g in gaps)} frame(s) missing: "
                     + ", ".join(where) + (", ..." if len(gaps) > 5 else ""))
    if repeats:
        parts.append(f"{len(repeats)} frame(s) repeated or out of order: "
                     + ", ".join(f"frame {r['frame']} ({r['kind']}, line {r['line']})"
                                 for r in repeats[:5]) + (", ..." if len(repeats) > 5 else ""))
    return (f"{path or 'the export'}: " + "; ".join(parts)
            + ". `time` shows them; see frame_gaps and repeated_frames.")


def _format(v):
    if math.isnan(v):
        return "B"
    if float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def _format_rows(frame):
    # fast for integer-valued frames (the common raw-count case)
    if np.all(np.isnan(frame) | (frame == np.round(frame))) and np.nanmax(
        np.abs(frame), initial=0
    ) < 2**53:
        ints = np.where(np.isnan(frame), 0, frame).astype(np.int64).astype(str)
        cells = np.where(np.isnan(frame), "B", ints)
        return [",".join(r) for r in cells.tolist()]
    return [",".join(_format(v) for v in r) for r in frame]


_SPACING_UNITS = {"mm": (1.0, "mm", "mm2"), "cm": (10.0, "cm", "cm2"),
                  "inches": (25.4, "inches", "sq_inches")}


def _written(value):
    """A spacing or an area as Tekscan writes it: 12 significant digits, so that a
    product's binary rounding (4.6 * 4.6 = 21.159999999999997) does not show."""
    return f"{float(value):.12g}"


def write_tekscan(
    path,
    frames,
    *,
    row_spacing=4.6,
    col_spacing=None,
    spacing_unit="mm",
    seconds_per_frame=0.01,
    start_frame=1,
    frame_numbers=None,
    timestamps=None,
    timestamp_style="comma",
    units="RAW",
    sensel_area=None,
    noise_threshold=None,
    header=None,
    comments=None,
    keys_after_data=(),
    end_marker=False,
    style="movie",
    recorded_at="12/07/2013 6:40:38.2PM",
    line_ending="\n",
    trailing_commas=False,
):
    """Write frames as a Tekscan ASCII export (atomically), in any variant :func:`read_tekscan` reads.

    Parameters
    ----------
    path : str or os.PathLike
        Destination (``.asf`` or ``.csv``).
    frames : array-like of shape (n_frames, rows, cols)
        Values; NaN cells are written as ``B``.
    row_spacing, col_spacing : float, default=4.6, None
        Spacings in mm (``col_spacing=None``: same as ``row_spacing``).
    spacing_unit : {"mm", "cm", "inches"}, default="mm"
        Unit the spacings and ``SENSEL_AREA`` are written in (converted from mm).
    seconds_per_frame : float or None, default=0.01
        ``SECONDS_PER_FRAME`` (None: not written).
    start_frame : int, default=1
        ``START_FRAME``, the number of the first frame.
    frame_numbers : array-like of int, default=None
        The ``N`` of each ``Frame N`` line (default ``start_frame, start_frame + 1, ...``);
        give gaps or repeats to write dropped or repeated frames. ``END_FRAME`` is then
        ``start_frame + n_frames - 1`` still (what the recording should have held), unless
        ``header`` sets it.
    timestamps : array-like of float, default=None
        Time (s) of each frame, written on its ``Frame`` line.
    timestamp_style : {"comma", "space"}, default="comma"
        ``Frame N, timestamp T`` or ``Frame N timestamp T``.
    units : str, default="RAW"
        ``UNITS`` (e.g. ``"KPa"``, ``"raw"``, ``"psi"``).
    sensel_area : float, default=None
        ``SENSEL_AREA`` in mm² (None: ``row_spacing * col_spacing``).
    noise_threshold : float, default=None
        The ``NOISE_THRESHOLD`` header field (counts); ``None``: not written.
    header : dict, default=None
        Further ``KEY value`` header fields, written before ``ASCII_DATA @@``; a key given
        here replaces the one written from the arguments (e.g. ``{"ROWS": 5}`` to write a
        ``ROWS`` that contradicts the data), and ``None`` as a value drops it.
    comments : str, default=None
        Free text written as ``COMMENTS:`` followed by its lines.
    keys_after_data : sequence of str, default=()
        Header keys written after ``ASCII_DATA @@`` (before the first frame) instead of
        before it (e.g. ``("END_FRAME",)``).
    end_marker : bool, default=False
        End the file with a line ``@@``.
    style : {"movie", "grip"}, default="movie"
        ``"grip"``: a headerless Grip CSV, each frame line ``Frame N, T,, recorded_at,,,Raw
        Sum=,,S`` (T its time, S the sum of its values), with the final ``@@``; the spacing,
        unit and header arguments are not written.
    recorded_at : str, default="12/07/2013 6:40:38.2PM"
        Date and time on Grip frame lines.
    line_ending : {"\\n", "\\r\\n"}, default="\\n"
    trailing_commas : bool, default=False
        Pad header lines and rows with a trailing comma, as CSV exports do.

    Examples
    --------
    See :func:`read_tekscan`.
    """
    frames = np.asarray(frames, dtype=float)
    if frames.ndim != 3 or min(frames.shape) < 1:
        raise ValueError(f"frames must have shape (n_frames, rows, cols), got {frames.shape}.")
    if np.any(np.isinf(frames)):
        raise ValueError("frames must be finite or NaN (written as 'B').")
    if spacing_unit not in _SPACING_UNITS:
        raise ValueError(f"spacing_unit must be one of {sorted(_SPACING_UNITS)}, got "
                         f"{spacing_unit!r}.")
    if style not in ("movie", "grip"):
        raise ValueError(f'style must be "movie" or "grip", got {style!r}.')
    if timestamp_style not in ("comma", "space"):
        raise ValueError(f'timestamp_style must be "comma" or "space", got {timestamp_style!r}.')
    col_spacing = row_spacing if col_spacing is None else col_spacing
    n, rows, cols = frames.shape
    numbers = (np.arange(n) + int(start_frame) if frame_numbers is None
               else np.asarray(frame_numbers, dtype=np.int64))
    if numbers.shape != (n,):
        raise ValueError(f"frame_numbers must hold {n} numbers, got shape {numbers.shape}.")
    if timestamps is not None:
        timestamps = np.asarray(timestamps, dtype=float)
        if timestamps.shape != (n,) or not np.all(np.isfinite(timestamps)):
            raise ValueError(f"timestamps must be {n} finite numbers, got {timestamps!r}.")
    pad = "," if trailing_commas else ""
    out = []
    if style == "movie":
        scale, length, area_unit = _SPACING_UNITS[spacing_unit]
        area = row_spacing * col_spacing if sensel_area is None else sensel_area
        fields = {
            "ROWS": rows,
            "COLS": cols,
            "ROW_SPACING": f"{_written(row_spacing / scale)} {length}",
            "COL_SPACING": f"{_written(col_spacing / scale)} {length}",
            "SENSEL_AREA": f"{_written(area / scale**2)} {area_unit}",
            "SECONDS_PER_FRAME": None if seconds_per_frame is None else repr(
                float(seconds_per_frame)),
            "START_FRAME": int(start_frame),
            "END_FRAME": int(start_frame) + n - 1,
            "UNITS": units,
        }
        if noise_threshold is not None:
            fields["NOISE_THRESHOLD"] = noise_threshold
        fields.update(header or {})
        fields = {k: v for k, v in fields.items() if v is not None}
        unknown = set(keys_after_data) - set(fields)
        if unknown:
            raise ValueError(f"keys_after_data {sorted(unknown)} are not header fields.")
        out += [f"{k} {v}{pad}" for k, v in fields.items() if k not in keys_after_data]
        if comments is not None:
            out.append("COMMENTS:" + pad)
            out += str(comments).splitlines()
        out.append("ASCII_DATA @@")
        out += [f"{k} {fields[k]}{pad}" for k in keys_after_data]
    sums = np.nansum(frames, axis=(1, 2))
    for k in range(n):
        if style == "grip":
            t = 0.0 if timestamps is None else timestamps[k]
            out.append(f"Frame {numbers[k]}, {_format(t)},, {recorded_at},,,Raw Sum=,,"
                       f"{_format(sums[k])}")
        elif timestamps is not None:
            sep = ", " if timestamp_style == "comma" else " "
            out.append(f"Frame {numbers[k]}{sep}timestamp {float(timestamps[k])!r}{pad}")
        else:
            out.append(f"Frame {numbers[k]}{pad}")
        out += [r + pad for r in _format_rows(frames[k])]
        out.append("")
    if end_marker or style == "grip":
        out.append("@@")
    text = line_ending.join(out) + line_ending
    atomic_write(path, lambda tmp: Path(tmp).write_bytes(text.encode("latin-1")))


def tekscan_to_newtons(recording, *, newtons_per_count=None, sensel_area=None):
    """Convert the frames of a read export to newtons per sensel.

    Pressure exports (``UNITS`` kPa, MPa, Pa, psi, mmHg, N/cm2, bar, kg/cm2, ...; any
    case) are multiplied by the sensel area; force exports (N, lbf, kgf) are converted to
    N; raw counts need the calibration of your sensor, ``newtons_per_count``.

    Parameters
    ----------
    recording : Bunch
        The result of :func:`read_tekscan`.
    newtons_per_count : float, default=None
        Force of one raw count (N), required for raw exports (``UNITS RAW`` or no
        ``UNITS``) and refused for calibrated ones.
    sensel_area : float, default=None
        Sensel area (mm²) for a pressure export without ``SENSEL_AREA`` and spacings.

    Returns
    -------
    newtons : ndarray of shape (n_frames, rows, cols)
        Force on each sensel (N), NaN at ``B`` cells.

    Raises
    ------
    ValueError
        For raw counts without ``newtons_per_count``, a calibration given for a calibrated
        export, an unknown unit, or a pressure export without a sensel area.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.utils import Bunch
    >>> from sktactile.io import tekscan_to_newtons
    >>> rec = Bunch(frames=np.array([[[100.0]]]), units="KPa", sensel_area=25.0)
    >>> tekscan_to_newtons(rec).tolist()  # 100 kPa on 25 mm²
    [[[2.5]]]
    """
    from sktactile.io._units import newtons_per_unit as _per_unit

    units = recording.get("units")
    kind = unit_kind(units)
    name = recording.get("filename") or "the recording"
    if kind == "raw":
        if newtons_per_count is None:
            raise ValueError(
                f"{name} holds raw counts (UNITS {units!r}): converting them to newtons needs "
                f"your sensor's calibration, {spell('newtons_per_count')} (N per count; "
                "sktactile assumes none for counts read from a file)."
            )
        if not (np.isfinite(newtons_per_count) and newtons_per_count > 0):
            raise ValueError(f"{spell('newtons_per_count')} must be > 0, got "
                             f"{newtons_per_count!r}.")
        return np.asarray(recording.frames, dtype=float) * float(newtons_per_count)
    if newtons_per_count is not None:
        raise ValueError(
            f"{name} is calibrated (UNITS {units!r}, a {kind}); "
            f"{spell('newtons_per_count')} applies to raw counts only: leave it out."
        )
    if kind == "unknown":
        raise ValueError(
            f"{name} has UNITS {units!r}, which is neither raw counts, a known pressure "
            "(kPa, MPa, Pa, psi, mmHg, N/cm2, bar, kg/cm2, ...) nor a force (N, lbf, kgf): "
            "fix the UNITS line of the export."
        )
    area = recording.get("sensel_area", math.nan) if sensel_area is None else sensel_area
    if kind == "pressure" and not (area is not None and np.isfinite(area) and area > 0):
        raise ValueError(
            f"{name} is a pressure export (UNITS {units!r}) without SENSEL_AREA or spacings: "
            f"add SENSEL_AREA to its header, or pass {spell('sensel_area')} (mm²) to "
            "convert it to newtons."
        )
    return np.asarray(recording.frames, dtype=float) * _per_unit(units, area)


def _units_message(recording):
    """Why ``tekscan_to_taxels`` needs ``units`` for a read recording, and what to pass."""
    units = recording.get("units")
    kind = unit_kind(units)
    name = recording.get("filename") or "The recording"
    if kind == "raw":
        return (
            f"{name} holds raw counts (UNITS {units!r}): their force needs your sensor's "
            'calibration, which sktactile never assumes for a recording. Pass units="newtons", '
            "newtons_per_count=<N per count> for newtons per sensel (then "
            'TekscanSectioner(newtons_per_count=1.0)), or units="native" to keep the counts '
            "(then TekscanSectioner(newtons_per_count=<N per count>))."
        )
    return (
        f"{name} is in {units!r} ({kind}), not raw counts: "
        'pass units="newtons" for newtons per sensel (then '
        'TekscanSectioner(newtons_per_count=1.0)), or units="native" to keep the '
        "recorded values."
    )


def tekscan_to_taxels(recording, layout, *, nan_policy="raise", units=None,
                      newtons_per_count=None):
    """Cut a read recording's frames into the taxel vectors of a layout.

    Parameters
    ----------
    recording : Bunch or ndarray
        The result of :func:`read_tekscan` (or its ``frames``), shape (n_frames, rows, cols).
    layout : TekscanLayout
        A layout with a ``grid_shape`` equal to the recording's ``(rows, cols)``, e.g. made
        by :func:`layout_from_recording` or :meth:`TekscanLayout.from_mask`.
    nan_policy : {"raise", "zero"}, default="raise"
        What to do when a taxel of the layout falls on a ``B`` (NaN) cell.
    units : {None, "native", "newtons"}, default=None
        Units of the taxels: ``"native"``, the values as recorded; ``"newtons"``, newtons
        per sensel (:func:`tekscan_to_newtons`, then use
        ``TekscanSectioner(newtons_per_count=1.0)``). ``None``: native for a bare array,
        an error for a read recording, whatever its units, so that no recording meets
        the sectioner's default (0.007 N per count, the simulated skin's calibration)
        silently: raw counts need your calibration (:ref:`raw_counts`).
    newtons_per_count : float, default=None
        Calibration of raw counts (N per count), with ``units="newtons"``.

    Returns
    -------
    taxels : ndarray of shape (n_frames, layout.n_taxels)
        Ready for :class:`~sktactile.preprocessing.TekscanSectioner` with this layout.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.io import tekscan_to_taxels
    >>> from sktactile.preprocessing import TekscanLayout
    >>> layout = TekscanLayout.from_mask(np.array([[0, -1], [1, 1]]), ["a", "b"])
    >>> frames = np.array([[[3.0, np.nan], [4.0, 5.0]]])
    >>> tekscan_to_taxels(frames, layout).tolist()
    [[3.0, 4.0, 5.0]]

    A read raw-count recording is converted with your calibration:

    >>> from sklearn.utils import Bunch
    >>> rec = Bunch(frames=frames, units="RAW", filename="grip.asf")
    >>> tekscan_to_taxels(rec, layout, units="newtons", newtons_per_count=0.01).tolist()
    [[0.03, 0.04, 0.05]]
    """
    if units not in (None, "native", "newtons"):
        raise ValueError(f'units must be None, "native" or "newtons", got {units!r}.')
    is_recording = isinstance(recording, Bunch)
    if units == "newtons":
        if not is_recording:
            raise ValueError('units="newtons" needs the recording (a Bunch with its units).')
        frames = tekscan_to_newtons(recording, newtons_per_count=newtons_per_count)
    else:
        if newtons_per_count is not None:
            raise ValueError('newtons_per_count is used with units="newtons" only.')
        if units is None and is_recording:
            raise ValueError(_units_message(recording))
        frames = recording.frames if is_recording else np.asarray(recording, float)
    if frames.ndim != 3:
        raise ValueError(f"frames must have shape (n_frames, rows, cols), got {frames.shape}.")
    if layout.grid_shape is None:
        raise ValueError("The layout has no grid_shape: build it with TekscanLayout.from_mask.")
    if frames.shape[1:] != layout.grid_shape:
        raise ValueError(
            f"The recording's grid is {frames.shape[1:]} (rows, cols) but the layout expects "
            f"{layout.grid_shape}."
        )
    taxels = layout.taxels_from_grid(frames)
    nan = np.isnan(taxels)
    if nan.any():
        if nan_policy == "raise":
            cells = np.unique(layout.grid_index[nan.any(axis=0)])
            rc = [tuple(int(v) for v in divmod(int(c), layout.grid_shape[1])) for c in cells[:5]]
            raise ValueError(
                f"{cells.size} taxel(s) of the layout fall on 'B' cells outside the sensor "
                f"(row, col: {rc}...); fix the mask (-1 on those cells) or pass "
                f"{spell('nan_policy', 'zero')}."
            )
        if nan_policy != "zero":
            raise ValueError(f'nan_policy must be "raise" or "zero", got {nan_policy!r}.')
        taxels = np.where(nan, 0.0, taxels)
    return taxels


def layout_from_recording(recording, mask=None, section_names=None):
    """A :class:`~sktactile.preprocessing.TekscanLayout` on a read recording's grid.

    Parameters
    ----------
    recording : Bunch
        The result of :func:`read_tekscan`; its spacings set the taxel positions.
    mask : array-like of int, shape (rows, cols), default=None
        Section of each cell, negative for none (see
        :meth:`TekscanLayout.from_mask`); ``None``: one section ``"sensor"`` made of all
        cells that are not ``B`` in the first frame.
    section_names : sequence of str, default=None
        Names of the sections of ``mask``.

    Returns
    -------
    layout : TekscanLayout
        Taxels on the recording's grid, positions in mm from its spacings.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.utils import Bunch
    >>> from sktactile.io import layout_from_recording
    >>> rec = Bunch(frames=np.array([[[0.0, np.nan], [1.0, 2.0]]]), row_spacing=5.0,
    ...             col_spacing=4.0)
    >>> layout = layout_from_recording(rec)
    >>> layout.section_names, layout.positions_mm.tolist()
    (('sensor',), [[2.0, 2.5], [2.0, 7.5], [6.0, 7.5]])
    """
    from sktactile.preprocessing import TekscanLayout

    frames = recording.frames
    if mask is None:
        mask = np.where(np.isnan(frames[0]), -1, 0)
        section_names = ["sensor"]
    dy = recording.row_spacing
    dx = recording.col_spacing
    if not (np.isfinite(dy) and np.isfinite(dx)):
        name = recording.get("filename") or "The recording"
        raise ValueError(f"{name} has no ROW_SPACING/COL_SPACING: the taxel positions need "
                         "them (add both to the export's header, in mm or cm).")
    mask = np.asarray(mask)
    if mask.shape != frames.shape[1:]:
        raise ValueError(f"mask has shape {mask.shape}, the recording's grid {frames.shape[1:]}.")
    return TekscanLayout.from_mask(mask, section_names, row_spacing_mm=dy, col_spacing_mm=dx)
