"""A small progress bar on stderr, shown only for runs that last longer than a second."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Call with the fraction done (0..1); draws after ``delay`` seconds, at most 10 Hz.

    On a terminal it redraws one line; elsewhere (CI logs) it prints a line per quarter.
    """

    def __init__(self, label: str, *, stream: TextIO | None = None, delay: float = 1.0) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.delay = delay
        self.start = time.perf_counter()
        self._last_draw = 0.0
        self._shown = False
        self._quarter = 0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, fraction: float) -> None:
        now = time.perf_counter()
        elapsed = now - self.start
        if elapsed < self.delay and fraction < 1.0:
            return
        if fraction < 1.0 and now - self._last_draw < 0.1:
            return
        if not self._shown and fraction >= 1.0 and elapsed < self.delay:
            return
        self._last_draw = now
        self._shown = True
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        if self._tty:
            width = 30
            full = round(width * fraction)
            bar = "#" * full + "-" * (width - full)
            self.stream.write(
                f"\r{self.label:<28} [{bar}] {100 * fraction:5.1f}%  "
                f"{elapsed:5.1f}s  eta {eta:4.1f}s"
            )
            if fraction >= 1.0:
                self.stream.write("\n")
            self.stream.flush()
        else:
            quarter = int(fraction * 4)
            if quarter > self._quarter or fraction >= 1.0:
                self._quarter = quarter
                self.stream.write(f"{self.label}: {100 * fraction:.0f}% ({elapsed:.1f}s)\n")
                self.stream.flush()
