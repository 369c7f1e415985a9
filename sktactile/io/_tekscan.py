"""Reader and writer of Tekscan ASCII movie exports (I-Scan / Grip ``.asf`` and ``.csv``)."""

import math
import os
import re
import tempfile

import numpy as np
from sklearn.utils import Bunch

# length unit token -> millimetres
_LENGTH_MM = {
    "mm": 1.0,
    "millimeter": 1.0,
    "millimeters": 1.0,
    "milimeters": 1.0,  # spelling seen in real exports
    "cm": 10.0,
    "centimeter": 10.0,
    "centimeters": 10.0,
    "m": 1000.0,
    "meter": 1000.0,
    "meters": 1000.0,
    "in": 25.4,
    "inch": 25.4,
    "inches": 25.4,
}
# area unit token -> square millimetres
_AREA_MM2 = {
    "mm2": 1.0,
    "mm^2": 1.0,
    "sq_mm": 1.0,
    "cm2": 100.0,
    "cm^2": 100.0,
    "sq_cm": 100.0,
    "m2": 1e6,
    "m^2": 1e6,
    "in2": 645.16,
    "in^2": 645.16,
    "sq_in": 645.16,
}
_INT_KEYS = ("ROWS", "COLS", "START_FRAME", "END_FRAME", "MIRROR_ROW", "MIRROR_COL")
_FLOAT_KEYS = ("NOISE_THRESHOLD", "SECONDS_PER_FRAME", "SATURATION_PRESSURE")
_FRAME_RE = re.compile(r"^Frame\s+(-?\d+)\b")
_KEY_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*:?$")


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
    unit = parts[1].lower() if len(parts) > 1 else default_unit
    if unit not in table:
        raise _error(path, lineno, f"{key} has the unknown unit {unit!r} (known: {sorted(table)}).")
    return value * table[unit]


def read_tekscan(path):
    """Read a Tekscan ASCII movie export (I-Scan / Grip ``.asf`` or ``.csv``).

    The file holds ``KEY value`` header lines (``ROWS``, ``COLS``, ``ROW_SPACING 0.46 cm``,
    ``COL_SPACING``, ``SENSEL_AREA 0.2116 cm2``, ``NOISE_THRESHOLD``,
    ``SECONDS_PER_FRAME``, ``START_FRAME``, ``END_FRAME``, ``UNITS``, ``MIRROR_ROW``,
    ``MIRROR_COL``, calibration fields, ...), then a line ``ASCII_DATA @@``, then blocks of
    a ``Frame N`` line followed by ``ROWS`` lines of ``COLS`` comma-separated values, where
    ``B`` marks a cell outside the sensor outline. CRLF and LF line ends are accepted, and
    so are the trailing commas of CSV exports.

    Parameters
    ----------
    path : str, os.PathLike or file-like
        File to read (a file object opened in text or binary mode also works).

    Returns
    -------
    recording : Bunch
        - ``frames`` : ndarray of float64, shape (n_frames, rows, cols), NaN at ``B`` cells;
        - ``time`` : ndarray (n_frames,), seconds, ``(N - START_FRAME) *
          SECONDS_PER_FRAME`` for the frame numbered ``N`` (the first exported frame at
          0 s); NaN when the header has no ``SECONDS_PER_FRAME``;
        - ``frame_numbers`` : ndarray of int (n_frames,), the ``N`` of each block;
        - ``row_spacing``, ``col_spacing`` : float, mm (NaN when absent);
        - ``sensel_area`` : float, mm^2 (NaN when absent);
        - ``units`` : str or None, the ``UNITS`` field (e.g. ``"RAW"``, ``"kPa"``);
        - ``metadata`` : dict of every header field, values as written (str), plus parsed
          numbers for the known numeric keys. ``MIRROR_ROW``/``MIRROR_COL`` are reported,
          not applied.

    Raises
    ------
    ValueError
        For a file that is not an export, a missing ``ROWS``/``COLS``, a row with the wrong
        number of values, a value that is not a number or ``B``, a truncated frame, or a
        frame count that contradicts ``START_FRAME``/``END_FRAME``; the message names the
        line.

    See Also
    --------
    write_tekscan : the inverse.
    tekscan_to_taxels : cut the frames into a :class:`~sktactile.preprocessing.TekscanLayout`.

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
    if hasattr(path, "read"):
        text = path.read()
        if isinstance(text, bytes):
            text = text.decode("latin-1")
        name = getattr(path, "name", None)
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        return _parse(lines, name if isinstance(name, str) else None)
    name = os.fspath(path)
    with open(name, encoding="latin-1", newline=None) as f:
        lines = f.read().split("\n")
    return _parse(lines, name)


def _parse(lines, path=None):
    header_end = next(
        (i for i, raw in enumerate(lines) if raw.strip().rstrip(",").strip() == "ASCII_DATA @@"),
        None,
    )
    if header_end is None:
        first = next((i for i, raw in enumerate(lines) if raw.strip()), 0)
        raise _error(
            path,
            first + 1,
            "not a Tekscan ASCII export: no 'ASCII_DATA @@' line found (starts with "
            f"{lines[first].strip()[:40]!r}).",
        )
    metadata, line_of, extra = {}, {}, []
    for i in range(header_end):
        line = _clean_header(lines[i])
        if not line:
            continue
        key, _, value = line.partition(" ")
        if _KEY_RE.match(key):
            key = key.rstrip(":")
            metadata[key] = value.strip()
            line_of[key] = i + 1
        else:  # free text (e.g. a comment continued over lines): kept, not interpreted
            extra.append(line)
    if extra:
        metadata["HEADER_TEXT"] = extra
    for key in ("ROWS", "COLS"):
        if key not in metadata:
            raise _error(path, header_end + 1, f"the header before 'ASCII_DATA @@' has no {key}.")
    parsed = {}
    for key in _INT_KEYS:
        if key in metadata:
            text = metadata[key].split()[0] if metadata[key] else ""
            parsed[key] = _number(text, int, path, line_of[key], key)
    for key in _FLOAT_KEYS:
        if key in metadata and metadata[key]:
            parsed[key] = _number(metadata[key].split()[0], float, path, line_of[key], key)
    rows, cols = parsed["ROWS"], parsed["COLS"]
    if rows < 1 or cols < 1:
        raise _error(path, line_of["ROWS" if rows < 1 else "COLS"], "ROWS and COLS must be >= 1.")
    spacing = {}
    for key in ("ROW_SPACING", "COL_SPACING"):
        spacing[key] = (
            _measure(metadata[key], _LENGTH_MM, path, line_of[key], key, "mm")
            if metadata.get(key)
            else math.nan
        )
    area = (
        _measure(
            metadata["SENSEL_AREA"], _AREA_MM2, path, line_of["SENSEL_AREA"], "SENSEL_AREA", "mm2"
        )
        if metadata.get("SENSEL_AREA")
        else math.nan
    )

    frames, numbers = [], []
    i = header_end + 1
    n_lines = len(lines)
    while i < n_lines:
        line = lines[i].strip().rstrip(",").strip()
        if not line:
            i += 1
            continue
        m = _FRAME_RE.match(line)
        if m is None:
            raise _error(path, i + 1, f"expected a 'Frame N' line, got {line[:40]!r}.")
        numbers.append(int(m.group(1)))
        if i + rows >= n_lines:  # fewer lines left than ROWS: truncated (checked before work)
            rows_left = sum(
                1
                for j in range(i + 1, n_lines)
                if lines[j].strip() and not _FRAME_RE.match(lines[j].strip())
            )
            raise _error(
                path,
                n_lines,
                f"frame {numbers[-1]} is truncated: {min(rows_left, rows)} of {rows} rows.",
            )
        grid = []
        for r in range(rows):
            j = i + 1 + r
            if j >= n_lines or not lines[j].strip() or _FRAME_RE.match(lines[j].strip()):
                raise _error(
                    path,
                    min(j, n_lines) + 1 if j < n_lines else n_lines,
                    f"frame {numbers[-1]} is truncated: {r} of {rows} rows.",
                )
            values = lines[j].strip().rstrip(",").split(",")
            if len(values) != cols:
                raise _error(
                    path, j + 1, f"expected {cols} comma-separated values, got {len(values)}."
                )
            try:
                row = [math.nan if v.strip() == "B" else float(v) for v in values]
            except ValueError:
                bad = next(v for v in values if not _is_value(v))
                raise _error(path, j + 1, f"{bad.strip()!r} is neither a number nor 'B'.") from None
            if not all(
                math.isfinite(x) or v.strip() == "B" for x, v in zip(row, values, strict=True)
            ):
                raise _error(path, j + 1, "values must be finite numbers or 'B'.")
            grid.append(row)
        frames.append(np.array(grid, dtype=float))
        i += 1 + rows
    if not frames:
        raise _error(path, n_lines, "no 'Frame N' block after 'ASCII_DATA @@'.")
    numbers = np.asarray(numbers)
    start = parsed.get("START_FRAME", int(numbers[0]))
    if "START_FRAME" in parsed and "END_FRAME" in parsed:
        expected = parsed["END_FRAME"] - parsed["START_FRAME"] + 1
        if expected != len(frames):
            raise _error(
                path,
                n_lines,
                f"the header announces frames {parsed['START_FRAME']}-{parsed['END_FRAME']} "
                f"({expected} frames) but the file holds {len(frames)}.",
            )
    spf = parsed.get("SECONDS_PER_FRAME", math.nan)
    time = (numbers - start) * spf
    metadata.update({f"{k}_parsed": v for k, v in parsed.items()})
    return Bunch(
        frames=np.stack(frames),
        time=np.asarray(time, dtype=float),
        frame_numbers=numbers,
        row_spacing=spacing["ROW_SPACING"],
        col_spacing=spacing["COL_SPACING"],
        sensel_area=area,
        units=metadata.get("UNITS") or None,
        metadata=metadata,
    )


def _is_value(v):
    v = v.strip()
    if v == "B":
        return True
    try:
        float(v)
    except ValueError:
        return False
    return True


def _format(v):
    if math.isnan(v):
        return "B"
    if float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def write_tekscan(
    path,
    frames,
    *,
    row_spacing=4.6,
    col_spacing=None,
    seconds_per_frame=0.01,
    start_frame=1,
    units="RAW",
    noise_threshold=None,
    header=None,
    line_ending="\n",
    trailing_commas=False,
):
    """Write frames as a Tekscan ASCII movie export (atomically).

    Parameters
    ----------
    path : str or os.PathLike
        Destination (``.asf`` or ``.csv``).
    frames : array-like of shape (n_frames, rows, cols)
        Values; NaN cells are written as ``B``.
    row_spacing, col_spacing : float, default=4.6, None
        Spacings in mm (``col_spacing=None``: same as ``row_spacing``).
    seconds_per_frame : float, default=0.01
    start_frame : int, default=1
    units : str, default="RAW"
    noise_threshold : float, default=None
    header : dict, default=None
        Further ``KEY: value`` header fields, written before ``ASCII_DATA @@``.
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
    col_spacing = row_spacing if col_spacing is None else col_spacing
    n, rows, cols = frames.shape
    fields = {
        "ROWS": rows,
        "COLS": cols,
        "ROW_SPACING": f"{row_spacing!r} mm",
        "COL_SPACING": f"{col_spacing!r} mm",
        "SENSEL_AREA": f"{row_spacing * col_spacing!r} mm2",
        "SECONDS_PER_FRAME": repr(float(seconds_per_frame)),
        "START_FRAME": int(start_frame),
        "END_FRAME": int(start_frame) + n - 1,
        "UNITS": units,
    }
    if noise_threshold is not None:
        fields["NOISE_THRESHOLD"] = noise_threshold
    fields.update(header or {})
    pad = "," if trailing_commas else ""
    out = [f"{k} {v}{pad}" for k, v in fields.items()]
    out.append("ASCII_DATA @@")
    for k in range(n):
        out.append(f"Frame {int(start_frame) + k}{pad}")
        for r in range(rows):
            out.append(",".join(_format(v) for v in frames[k, r]) + pad)
        out.append("")
    text = line_ending.join(out) + line_ending
    name = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(name))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tekscan-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="latin-1", newline="") as f:
            f.write(text)
        os.replace(tmp, name)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def tekscan_to_taxels(recording, layout, *, nan_policy="raise"):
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
    """
    frames = recording.frames if isinstance(recording, Bunch) else np.asarray(recording, float)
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
                f"(row, col: {rc}...); fix the mask or pass nan_policy='zero'."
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
        raise ValueError("The recording has no ROW_SPACING/COL_SPACING: positions need them.")
    mask = np.asarray(mask)
    if mask.shape != frames.shape[1:]:
        raise ValueError(f"mask has shape {mask.shape}, the recording's grid {frames.shape[1:]}.")
    return TekscanLayout.from_mask(mask, section_names, row_spacing_mm=dy, col_spacing_mm=dx)
