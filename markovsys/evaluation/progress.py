"""A plain-text progress bar for long evaluations.

The behavioural runs of a study can take hours (the paper's 184 King Air runs
took 11.5 minutes on two cores [Agte2010]_), so on a terminal the runner shows
the count, the rate and the estimated time remaining. When the stream is not
a terminal (a log file, CI, a pipe) it prints nothing.

Examples
--------
>>> import io
>>> out = io.StringIO()
>>> bar = Progress(3, stream=out, enabled=True, min_interval_s=0.0)
>>> bar.update(); bar.update(); bar.update(); bar.close()
>>> "3/3" in out.getvalue()
True
>>> quiet = io.StringIO()
>>> Progress(3, stream=quiet).update()  # not a TTY: silent
>>> quiet.getvalue()
''

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import shutil
import sys
import time

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``h:mm:ss`` (or ``m:ss`` under an hour).

    Examples
    --------
    >>> format_duration(75), format_duration(3725)
    ('1:15', '1:02:05')
    """
    s = int(round(max(0.0, seconds)))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """A one-line progress bar: ``label  12/40 [#####.....]  3.1/s  ETA 0:09  2 failed``.

    Parameters
    ----------
    total : int
        Number of items.
    label : str
        Text in front of the bar.
    stream : file object
        Default ``sys.stderr``.
    enabled : bool, optional
        Force on or off; default: on when ``stream`` is a terminal.
    min_interval_s : float
        Fewest seconds between redraws.
    """

    def __init__(self, total: int, label: str = "evaluating", stream=None,
                 enabled: bool | None = None, min_interval_s: float = 0.1):
        self.total = int(total)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.count = 0
        self.failed = 0
        self.min_interval_s = min_interval_s
        self._start = time.monotonic()
        self._last = 0.0
        self._closed = False

    def update(self, n: int = 1, failed: bool = False) -> None:
        """Count ``n`` finished items (``failed``: they failed)."""
        self.count += n
        if failed:
            self.failed += n
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last >= self.min_interval_s or self.count >= self.total:
            self._last = now
            self._draw(now)

    def line(self, now: float | None = None) -> str:
        """The current text of the bar."""
        now = time.monotonic() if now is None else now
        elapsed = max(now - self._start, 1e-9)
        rate = self.count / elapsed
        left = self.total - self.count
        eta = format_duration(left / rate) if rate > 0 else "?"
        width = 24
        filled = int(width * self.count / self.total) if self.total else width
        bar = "#" * filled + "." * (width - filled)
        text = (f"{self.label} {self.count}/{self.total} [{bar}] {rate:.2f}/s "
                f"elapsed {format_duration(elapsed)} ETA {eta}")
        if self.failed:
            text += f"  {self.failed} failed"
        return text

    def _draw(self, now: float) -> None:
        cols = shutil.get_terminal_size((100, 20)).columns
        self.stream.write("\r" + self.line(now)[: cols - 1].ljust(cols - 1))
        self.stream.flush()

    def close(self) -> None:
        """Finish the line (only if anything was drawn)."""
        if self.enabled and not self._closed:
            self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
