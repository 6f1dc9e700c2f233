"""A minimal terminal progress bar: drawn only on an interactive stderr, never in CI logs."""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """Callable ``(done, total)`` progress reporter.

    It stays silent unless ``stream`` is a terminal and ``CI`` is unset, and draws nothing
    during the first ``delay_s`` seconds, so short runs never show a bar.
    """

    def __init__(self, label: str, *, stream: TextIO | None = None, delay_s: float = 1.0) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() and not os.environ.get("CI")
        self.delay_s = delay_s
        self._start = time.monotonic()
        self._last = 0.0
        self._drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        now = time.monotonic()
        if now - self._start < self.delay_s or (now - self._last < 0.1 and done < total):
            return
        self._last = now
        frac = min(max(done / total, 0.0), 1.0)
        width = 30
        filled = int(frac * width)
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}%")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """End the bar's line if one was drawn."""
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
