"""Atomic file writes: a reader never sees a half-written file."""

import os
import tempfile
from pathlib import Path


def atomic_write(path, write):
    """Write through ``write(tmp_path)`` into a temporary file, then rename it to ``path``.

    The temporary file lies in the same folder (so the rename is atomic) and is removed if
    ``write`` fails.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; replaced if it exists.
    write : callable
        Called with the temporary file's path (a str); writes the content there.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from sktactile.utils._files import atomic_write
    >>> target = Path(tempfile.mkdtemp()) / "a.txt"
    >>> atomic_write(target, lambda tmp: Path(tmp).write_text("done"))
    >>> target.read_text(), [p.name for p in target.parent.iterdir()]
    ('done', ['a.txt'])
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".part",
                               dir=path.parent.absolute())
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
