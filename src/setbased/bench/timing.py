"""Timing helpers: medians and tails of many timed calls (perf_counter_ns).

The targets of ``setbased bench`` are in :mod:`setbased.bench.targets`.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError

__all__ = ["TimingStats", "measure"]


@dataclass(frozen=True)
class TimingStats:
    """Per-call wall time statistics [us]."""

    median_us: float
    p99_us: float
    mean_us: float
    min_us: float
    steps: int

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain dict."""
        return asdict(self)


def measure(call: Callable[[int], object], *, steps: int, warmup: int = 50) -> TimingStats:
    """Time ``call(k)`` for k = 0 .. steps-1 individually (after ``warmup`` untimed calls).

    The garbage collector is disabled while timing so that one collection does not land in
    a single sample; it is re-enabled afterwards.
    """
    if steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    for k in range(warmup):
        call(k)
    samples = np.empty(steps)
    clock = time.perf_counter_ns
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for k in range(steps):
            t0 = clock()
            call(k)
            samples[k] = clock() - t0
    finally:
        if was_enabled:
            gc.enable()
    us = samples / 1000.0
    return TimingStats(
        median_us=float(np.median(us)),
        p99_us=float(np.percentile(us, 99)),
        mean_us=float(np.mean(us)),
        min_us=float(np.min(us)),
        steps=steps,
    )
