"""Progress of long evaluations: a live bar on a terminal, plain lines in a log.

The behavioural runs of a study can take hours (the paper's 184 King Air runs
took 11.5 minutes on two cores [Agte2010]_). On a terminal the runner shows a
live bar (tqdm) with the count, the rate, the time left and the failures.
When the stream is not a terminal (a log file, CI, a pipe) it writes one plain
line at every 10 % of the work or every 30 s, whichever comes first, so a log
shows progress without a single line of carriage returns.

Examples
--------
>>> import io
>>> log = io.StringIO()
>>> bar = Progress(20, label="evaluating m", stream=log, clock=iter(range(100)).__next__)
>>> for _ in range(20):
...     bar.update()
>>> bar.close()
>>> lines = log.getvalue().splitlines()
>>> len(lines), lines[-1].startswith("evaluating m: 20/20 (100 %)")
(10, True)

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Callable

__all__ = ["Progress", "format_duration", "LOG_STEP_FRACTION", "LOG_INTERVAL_S"]

#: A log line at every this fraction of the work ...
LOG_STEP_FRACTION = 0.10
#: ... or after this many seconds without one.
LOG_INTERVAL_S = 30.0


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
    """Progress of ``total`` items on ``stream``.

    Parameters
    ----------
    total : int
        Number of items.
    label : str
        Text in front of the count.
    stream : file object
        Default ``sys.stderr``.
    enabled : bool, optional
        ``False``: nothing is written. ``True`` or ``None`` (the default): a live
        bar when ``stream`` is a terminal, else plain lines (:data:`LOG_STEP_FRACTION`,
        :data:`LOG_INTERVAL_S`).
    clock : callable, optional
        Seconds, monotonic (default ``time.monotonic``; tests pass their own).
    """

    def __init__(self, total: int, label: str = "evaluating", stream: IO[str] | None = None,
                 enabled: bool | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.total = int(total)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled is not False
        self.count = 0
        self.failed = 0
        self._clock = clock or time.monotonic
        self._start = self._clock()
        self._last_log_s = self._start
        self._last_log_count = 0
        self._closed = False
        self._bar = self._live_bar() if self.enabled and self._is_terminal() else None

    def _is_terminal(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def _live_bar(self):
        from tqdm import tqdm

        return tqdm(total=self.total, desc=self.label, file=self.stream, unit="run",
                    dynamic_ncols=True, leave=True)

    def update(self, n: int = 1, failed: bool = False) -> None:
        """Count ``n`` finished items (``failed``: they failed)."""
        self.count += n
        if failed:
            self.failed += n
        if not self.enabled:
            return
        if self._bar is not None:
            if failed:
                self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self._bar.update(n)
            return
        now = self._clock()
        step = max(1, int(round(self.total * LOG_STEP_FRACTION)))
        if (self.count - self._last_log_count >= step or self.count >= self.total
                or now - self._last_log_s >= LOG_INTERVAL_S):
            self._last_log_s, self._last_log_count = now, self.count
            self.stream.write(self.line(now) + "\n")
            self.stream.flush()

    def line(self, now: float | None = None) -> str:
        """The progress as one line of text: count, share, failures, elapsed, rate, ETA."""
        now = self._clock() if now is None else now
        elapsed = max(now - self._start, 1e-9)
        rate = self.count / elapsed
        left = self.total - self.count
        eta = format_duration(left / rate) if rate > 0 else "?"
        share = 100.0 * self.count / self.total if self.total else 100.0
        text = (f"{self.label}: {self.count}/{self.total} ({share:.0f} %), "
                f"{self.failed} failed, elapsed {format_duration(elapsed)}, {rate:.2f}/s, "
                f"ETA {eta}")
        return text

    def close(self) -> None:
        """Finish the bar (a log gets its last line if the end was not logged)."""
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif self.enabled and self.count and self._last_log_count != self.count:
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
