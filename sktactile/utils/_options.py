"""How a message names a setting: as a Python keyword, or as the command-line option.

The loaders and studies are called from Python (``load_recordings(folder,
frame_gaps="interpolate")``) and from the command line (``python -m sktactile reproduce
--data DIR --frame-gaps interpolate``). An error should tell the user what to change in
the call they made, so messages name settings through :func:`spell`: the keyword (and
value) by default, the option of the command line inside :func:`option_spelling`, which
the command line enters with its one table of keyword -> option (as
:func:`sklearn.config_context` sets a configuration for a block of code).
"""

import contextlib
import contextvars

_SPELLING = contextvars.ContextVar("sktactile_option_spelling", default=None)
_NO_VALUE = object()


@contextlib.contextmanager
def option_spelling(options):
    """Within the block, :func:`spell` names the keywords of ``options`` by their option.

    Parameters
    ----------
    options : mapping of str to str
        Keyword -> command-line option (e.g. ``{"frame_gaps": "--frame-gaps"}``); for a
        boolean keyword, the flag that sets it away from its default
        (``{"audio": "--no-audio"}``).
    """
    token = _SPELLING.set(dict(options))
    try:
        yield
    finally:
        _SPELLING.reset(token)


def spell(keyword, value=_NO_VALUE):
    """The setting ``keyword`` (set to ``value``) as the caller writes it.

    Parameters
    ----------
    keyword : str
        The keyword of the Python function.
    value : object, optional
        The value to suggest.

    Returns
    -------
    text : str
        ``keyword`` or ``keyword=value!r`` from Python; inside :func:`option_spelling`,
        the option or ``option value`` (a boolean: the flag alone).

    Examples
    --------
    >>> from sktactile.utils._options import option_spelling, spell
    >>> spell("frame_gaps", "interpolate")
    "frame_gaps='interpolate'"
    >>> with option_spelling({"frame_gaps": "--frame-gaps", "audio": "--no-audio"}):
    ...     spell("frame_gaps", "interpolate"), spell("audio", False)
    ('--frame-gaps interpolate', '--no-audio')
    """
    options = _SPELLING.get()
    if options is None or keyword not in options:
        return keyword if value is _NO_VALUE else f"{keyword}={value!r}"
    option = options[keyword]
    if value is _NO_VALUE or isinstance(value, bool):
        return option
    return f"{option} {value}"


def spelling_options():
    """The keyword -> option table in force, or None (Python spelling)."""
    options = _SPELLING.get()
    return None if options is None else dict(options)
