"""Progress of long work: a tqdm bar on a terminal, plain lines otherwise.

One small wrapper so that the searches and the reproduction report alike: on a terminal
(standard error is a TTY) a :mod:`tqdm` bar with the best score so far and tqdm's own
elapsed time and time left; elsewhere (a log, a notebook's captured output, CI) one line
at most every ``LINE_EVERY_S`` seconds, and one when the work ends, each with the count,
the elapsed time and an estimate of the time left.
"""

import sys
import time

# Seconds between two plain progress lines (not on a terminal); 0: a line per update.
LINE_EVERY_S = 10.0


def _seconds(s):
    return f"{s:.0f} s" if s >= 10 else f"{s:.1f} s"


class Progress:
    """Count ``total`` units of work (an upper bound), reporting as they complete.

    Parameters
    ----------
    total : int
        Units expected (the time left is estimated for them).
    prefix : str
        What each line starts with, e.g. ``"[PSOSearchCV]"``.
    unit : str
        Name of a unit, plural (e.g. ``"candidates"``).
    file : file-like, default=None
        Where the bar (standard error) goes; the plain lines go to standard output.
    """

    def __init__(self, total, prefix, unit, file=None):
        self.total = int(total)
        self.prefix = prefix
        self.unit = unit
        self.done = 0
        self.start = time.perf_counter()
        self._last_line = self.start
        stream = sys.stderr if file is None else file
        self._bar = None
        if getattr(stream, "isatty", lambda: False)():
            from tqdm.auto import tqdm

            self._bar = tqdm(total=self.total, desc=prefix, unit=unit[:-1] or unit,
                             file=stream, leave=True, dynamic_ncols=True)

    @property
    def elapsed(self):
        return time.perf_counter() - self.start

    def left(self):
        """Seconds left at the mean pace so far (None before the first unit)."""
        if not self.done:
            return None
        return self.elapsed / self.done * max(self.total - self.done, 0)

    def update(self, n, status="", *, force=False):
        """``n`` more units done; ``status`` (e.g. the best score) goes on the line."""
        if not n and not force:
            return
        self.done += int(n)
        if self._bar is not None:
            self._bar.update(int(n))
            if status:
                self._bar.set_postfix_str(status, refresh=False)
            return
        now = time.perf_counter()
        if force or now - self._last_line >= LINE_EVERY_S:
            self._last_line = now
            self.line(self._summary(status))

    def _summary(self, status):
        left = self.left()
        parts = [f"{self.done}/{self.total} {self.unit}"]
        if status:
            parts.append(status)
        parts.append(f"{_seconds(self.elapsed)} elapsed")
        if left is not None and self.done < self.total:
            parts.append(f"about {_seconds(left)} left")
        return ", ".join(parts)

    def line(self, text):
        """Print a line of its own (above the bar on a terminal)."""
        if self._bar is not None:
            self._bar.write(f"{self.prefix} {text}")
        else:
            print(f"{self.prefix} {text}", flush=True)

    def close(self, status=""):
        """End: the bar closes; elsewhere a last line."""
        if self._bar is not None:
            if status:
                self._bar.set_postfix_str(status, refresh=False)
            self._bar.close()
            return
        self.line(f"done: {self.done} {self.unit}" + (f", {status}" if status else "")
                  + f", {_seconds(self.elapsed)}")
