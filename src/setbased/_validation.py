"""Boundary checks shared by every module: each raises :class:`InvalidParameterError`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased.errors import InvalidParameterError

FloatArray = NDArray[np.float64]


def finite_float(field: str, value: Any) -> float:
    """Return ``value`` as a finite float or raise naming ``field``."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(field, value, "must be a real number") from None
    if not math.isfinite(out):
        raise InvalidParameterError(field, value, "must be finite")
    return out


def positive_float(field: str, value: Any) -> float:
    """Return ``value`` as a finite float > 0 or raise naming ``field``."""
    out = finite_float(field, value)
    if out <= 0.0:
        raise InvalidParameterError(field, value, "must be positive")
    return out


def nonnegative_float(field: str, value: Any) -> float:
    """Return ``value`` as a finite float >= 0 or raise naming ``field``."""
    out = finite_float(field, value)
    if out < 0.0:
        raise InvalidParameterError(field, value, "must be non-negative")
    return out


def finite_array(
    field: str, value: ArrayLike, shape: tuple[int | None, ...] | None = None
) -> FloatArray:
    """Return ``value`` as a float64 array with every entry finite.

    Args:
        field: Name used in the error message.
        value: Array-like input.
        shape: Expected shape; ``None`` entries match any length.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(field, value, "must be an array of real numbers") from None
    if shape is not None and not _shape_matches(arr.shape, shape):
        want_txt = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise InvalidParameterError(field, value, f"must have shape {want_txt}, not {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(field, value, "must contain only finite values")
    return arr


def _shape_matches(have: tuple[int, ...], want: tuple[int | None, ...]) -> bool:
    return len(have) == len(want) and all(w is None or h == w for h, w in zip(have, want))


def unit_vector(field: str, value: ArrayLike, dim: int = 3) -> FloatArray:
    """Return ``value`` normalised to unit length; a zero-length vector is an error."""
    arr = finite_array(field, value, (dim,))
    norm = float(np.linalg.norm(arr))
    if norm < 1e-12:
        raise InvalidParameterError(field, value, "must have non-zero length")
    return arr / norm
