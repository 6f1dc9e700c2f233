"""Metric helpers shared by every platform; all are computed from recorded series.

The common keys every platform's ``metrics.json`` starts with have one meaning each,
documented in one table in ``docs/metrics.md`` (:data:`COMMON_METRICS` lists them).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "COMMON_METRICS",
    "count_below",
    "count_mode_switches",
    "time_in_mode",
    "to_jsonable",
    "write_metrics_json",
]

#: Keys of every platform's metrics, in order (meanings, units, tolerances: docs/metrics.md).
COMMON_METRICS = (
    "scenario",
    "platform",
    "steps",
    "duration_s",
    "min_clearance_m",
    "safe_set_violations",
    "safe_set_violation_tolerance_m",
    "mode_switches",
    "time_in_avoidance_s",
)


def count_mode_switches(mode: ArrayLike) -> int:
    """Number of steps at which the recorded mode differs from the previous step's.

    The mode is which set-based tasks are frozen or active (``docs/metrics.md``).

    Args:
        mode: Mode per step, shape (T,) (or (T, N) for N agents: switches are summed).
    """
    arr = np.asarray(mode)
    if arr.shape[0] < 2:
        return 0
    return int(np.count_nonzero(arr[1:] != arr[:-1]))


def time_in_mode(active: ArrayLike, dt_s: float) -> float:
    """Total time [s] for which ``active`` (bool per step, shape (T,)) is true."""
    return float(np.count_nonzero(np.asarray(active, dtype=bool)) * dt_s)


def count_below(values: ArrayLike, threshold: float) -> int:
    """Number of steps at which any entry of a (T,) or (T, k) series is below ``threshold``."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 1:
        return int(np.count_nonzero(arr < threshold))
    return int(np.count_nonzero(np.any(arr.reshape(arr.shape[0], -1) < threshold, axis=1)))


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats (-> None) for JSON output."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        out = float(value)
        return out if math.isfinite(out) else None
    return value


def write_metrics_json(metrics: dict[str, Any], path: Path) -> Path:
    """Write ``metrics`` as indented JSON (non-finite numbers become ``null``)."""
    path.write_text(json.dumps(to_jsonable(metrics), indent=2, sort_keys=False) + "\n")
    return path
