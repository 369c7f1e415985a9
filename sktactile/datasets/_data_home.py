"""Data home, DESCR files and safe (pickle-free) caching of generated datasets."""

import hashlib
import json
import os
import shutil
import zipfile
from importlib import resources
from pathlib import Path

import numpy as np

from sktactile.utils._files import atomic_write


def get_data_home(data_home=None):
    """Folder where sktactile caches generated datasets.

    By default ``~/sktactile_data``; the ``SKTACTILE_DATA`` environment variable overrides
    it, and an explicit ``data_home`` overrides both. The folder is created if needed.

    Parameters
    ----------
    data_home : str or path-like, default=None
        Explicit folder.

    Returns
    -------
    data_home : str
        Absolute path of the folder.

    Examples
    --------
    >>> import os, tempfile
    >>> from sktactile.datasets import get_data_home
    >>> tmp = tempfile.mkdtemp()
    >>> get_data_home(tmp) == os.path.abspath(tmp)
    True
    """
    if data_home is None:
        data_home = os.environ.get("SKTACTILE_DATA", os.path.join("~", "sktactile_data"))
    path = Path(os.path.expanduser(os.fspath(data_home))).absolute()
    path.mkdir(parents=True, exist_ok=True)
    return str(path)


def clear_data_home(data_home=None):
    """Delete everything in the data home (the folder itself is kept empty).

    Parameters
    ----------
    data_home : str or path-like, default=None
        Folder to clear; ``None``: :func:`get_data_home`.

    Examples
    --------
    >>> import os, tempfile
    >>> from sktactile.datasets import clear_data_home
    >>> tmp = tempfile.mkdtemp()
    >>> open(os.path.join(tmp, "x.npz"), "w").close()
    >>> clear_data_home(tmp)
    >>> os.listdir(tmp)
    []
    """
    home = Path(get_data_home(data_home))
    for p in home.iterdir():
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


def load_descr(name):
    """Text of ``descr/<name>`` shipped inside the package."""
    return resources.files("sktactile.datasets").joinpath("descr", name).read_text("utf-8")


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def save_cache(stem, arrays, metadata, data_home):
    """Store arrays as ``stem.npz`` (no pickle) and metadata with a checksum as ``stem.json``."""
    home = Path(data_home)
    npz = home / f"{stem}.npz"

    def write_npz(tmp):
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)

    atomic_write(npz, write_npz)
    meta = dict(metadata)
    meta["sha256"] = _sha256(npz)
    meta["arrays"] = {k: [str(v.dtype), list(v.shape)] for k, v in arrays.items()}

    def write_json(tmp):
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(meta, f, indent=1, sort_keys=True)

    atomic_write(home / f"{stem}.json", write_json)


class CacheError(OSError):
    """A cached dataset is missing, corrupt or does not match its metadata."""


def load_cache(stem, data_home, expected_metadata):
    """Load ``stem.npz`` after checking its checksum, metadata, dtypes and shapes.

    Raises
    ------
    FileNotFoundError
        Nothing cached under that name.
    CacheError
        The cache exists but is corrupt or inconsistent.
    """
    home = Path(data_home)
    npz, js = home / f"{stem}.npz", home / f"{stem}.json"
    if not npz.exists() and not js.exists():
        raise FileNotFoundError(f"no cached dataset {stem!r} in {home}")
    try:
        with open(js, encoding="utf-8") as f:
            meta = json.load(f)
        if not isinstance(meta, dict):
            raise ValueError("metadata is not a JSON object")
        for k, v in expected_metadata.items():
            if meta.get(k) != v:
                raise ValueError(f"metadata {k!r} is {meta.get(k)!r}, expected {v!r}")
        if _sha256(npz) != meta.get("sha256"):
            raise ValueError("checksum mismatch")
        with np.load(npz, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        spec = meta.get("arrays", {})
        if set(spec) != set(arrays):
            raise ValueError("array names differ from the metadata")
        for k, (dtype, shape) in spec.items():
            if str(arrays[k].dtype) != dtype or list(arrays[k].shape) != shape:
                raise ValueError(f"array {k!r} has the wrong dtype or shape")
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        raise CacheError(f"cached dataset {stem!r} in {home} is corrupt: {exc}") from exc
    return arrays, meta
