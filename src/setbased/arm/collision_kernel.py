"""The broad phase's lower bounds as a numba kernel (same numbers as the numpy path).

Compiled on first use when numba is installed (``setbased[fast]``); :func:`kernel` returns
None without numba, and :class:`~setbased.arm.collision.BroadPhase` then runs its numpy path.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from typing import Any

__all__ = ["kernel"]

_KERNEL: Callable[..., Any] | None = None


def _source(
    x1: Any,
    xmat1: Any,
    offsets: Any,
    r1: Any,
    x2: Any,
    r2: Any,
    center: Any,
    half: Any,
    plane: Any,
    out: Any,
) -> None:  # pragma: no cover - compiled
    for p in range(x1.shape[0]):
        best = 1e300
        for k in range(3):
            c0 = x1[p, 0] + offsets[p, k] * xmat1[p, 2]
            c1 = x1[p, 1] + offsets[p, k] * xmat1[p, 5]
            c2 = x1[p, 2] + offsets[p, k] * xmat1[p, 8]
            d0, d1, d2 = c0 - x2[p, 0], c1 - x2[p, 1], c2 - x2[p, 2]
            # local = R^T (c - x2), R row-major (3, 3)
            l0 = r2[p, 0, 0] * d0 + r2[p, 1, 0] * d1 + r2[p, 2, 0] * d2
            l1 = r2[p, 0, 1] * d0 + r2[p, 1, 1] * d1 + r2[p, 2, 1] * d2
            l2 = r2[p, 0, 2] * d0 + r2[p, 1, 2] * d1 + r2[p, 2, 2] * d2
            if plane[p]:
                dist = l2
            else:
                e0 = max(abs(l0 - center[p, 0]) - half[p, 0], 0.0)
                e1 = max(abs(l1 - center[p, 1]) - half[p, 1], 0.0)
                e2 = max(abs(l2 - center[p, 2]) - half[p, 2], 0.0)
                dist = (e0 * e0 + e1 * e1 + e2 * e2) ** 0.5
            best = min(best, dist)
        out[p] = best - r1[p]


def kernel() -> Callable[..., Any] | None:
    """The compiled kernel, or None when numba is not installed."""
    global _KERNEL
    if _KERNEL is None and importlib.util.find_spec("numba") is not None:
        import numba

        _KERNEL = numba.njit(cache=True, fastmath=False)(_source)
    return _KERNEL
