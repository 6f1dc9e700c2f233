"""Task interfaces: equality tasks and scalar set-based (interval) tasks (Section 2).

Tasks are generic in the *state* they read (``S``): the arm passes a kinematics cache so that
forward kinematics is computed once per step for all tasks; a mobile robot passes its pose.
The bases are deliberately tiny: a task gives its value, its Jacobian and its desired
value/bounds; the priority algorithm lives in :mod:`setbased.core.stack`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, finite_float
from setbased.errors import InvalidParameterError

__all__ = ["EqualityTask", "SetBasedTask", "bounds_version"]

#: Bumped whenever a set-based task's bound is assigned after construction (the compiled
#: stack copies the bounds and re-reads them only then).
_bounds_version = 0


def bounds_version() -> int:
    """A counter that changes whenever any :class:`SetBasedTask` bound is assigned."""
    return _bounds_version


S = TypeVar("S")


class EqualityTask(ABC, Generic[S]):
    """An equality task sigma(q) in R^m with desired value, desired rate and gain.

    The closed-loop reference of eq. (3) is ``sigma_dot_des + Lambda @ sigma_tilde`` with
    ``sigma_tilde = sigma_des - sigma``.

    Args:
        name: Label used in records and plots.
        desired: sigma_des, shape (m,).
        gain: Lambda, a scalar (times identity), shape (m,) (diagonal) or (m, m); positive
            definite.
        desired_rate: sigma_dot_des, shape (m,); zeros by default.
    """

    def __init__(
        self,
        name: str,
        *,
        desired: FloatArray,
        gain: float | FloatArray,
        desired_rate: FloatArray | None = None,
    ) -> None:
        self.name = name
        self.desired = finite_array(f"{name}.desired", desired, (None,))
        m = self.desired.shape[0]
        self.gain = _gain_matrix(f"{name}.gain", gain, m)
        self.desired_rate = (
            np.zeros(m)
            if desired_rate is None
            else finite_array(f"{name}.desired_rate", desired_rate, (m,))
        )

    @property
    def dim(self) -> int:
        """Task dimension m."""
        return int(self.desired.shape[0])

    def set_desired(self, desired: ArrayLike) -> None:
        """Change sigma_des at run time (read by every backend at the next step)."""
        self.desired = finite_array(f"{self.name}.desired", desired, (self.dim,))

    def set_desired_rate(self, desired_rate: ArrayLike) -> None:
        """Change sigma_dot_des at run time (the feed-forward of eq. (3))."""
        self.desired_rate = finite_array(f"{self.name}.desired_rate", desired_rate, (self.dim,))

    @abstractmethod
    def value(self, state: S) -> FloatArray:
        """Task value sigma, shape (m,)."""

    @abstractmethod
    def jacobian(self, state: S) -> FloatArray:
        """Task Jacobian d sigma / d q, shape (m, n)."""

    def error(self, state: S) -> FloatArray:
        """Task error sigma_tilde = sigma_des - sigma, shape (m,)."""
        return self.desired - self.value(state)


class SetBasedTask(ABC, Generic[S]):
    """A scalar set-based task sigma(q) with valid set [lower, upper].

    Either bound may be infinite (a collision-avoidance task has ``upper = inf``).

    Args:
        name: Label used in records and plots.
        lower: sigma_min (may be ``-inf``).
        upper: sigma_max (may be ``+inf``).
        band: Tangent-cone band of this task, in the task's own unit (metres for a
            distance, radians for a joint angle); ``None`` uses the stack's default ``band``.
            The set must be wider than twice the band.
        hold_gain_per_s: Gain [1/s] with which the task, while frozen, tracks the value it was
            frozen at (extension, see :class:`~setbased.core.stack.HoldRule`); ``None`` uses
            the stack's default. At most ``1 / dt_s`` when the stack knows its period.
    """

    def __init__(
        self,
        name: str,
        *,
        lower: float,
        upper: float,
        band: float | None = None,
        hold_gain_per_s: float | None = None,
    ) -> None:
        self.name = name
        lo = float(lower)
        hi = float(upper)
        if math.isnan(lo) or lo == math.inf:
            raise InvalidParameterError(f"{name}.lower", lower, "must be a number below +inf")
        if math.isnan(hi) or hi == -math.inf:
            raise InvalidParameterError(f"{name}.upper", upper, "must be a number above -inf")
        if not lo < hi:
            raise InvalidParameterError(f"{name}.upper", upper, f"must exceed lower = {lo}")
        self._lower = lo
        self._upper = hi
        self.band: float | None = None
        if band is not None:
            b = finite_float(f"{name}.band", band)
            if b < 0.0:
                raise InvalidParameterError(f"{name}.band", band, "must be >= 0")
            self.band = b
        self.hold_gain_per_s: float | None = None
        if hold_gain_per_s is not None:
            g = finite_float(f"{name}.hold_gain_per_s", hold_gain_per_s)
            if g <= 0.0:
                raise InvalidParameterError(
                    f"{name}.hold_gain_per_s", hold_gain_per_s, "must be > 0"
                )
            self.hold_gain_per_s = g

    @property
    def lower(self) -> float:
        """sigma_min (may be ``-inf``); may be changed at run time (every backend reads it
        at the next step)."""
        return self._lower

    @lower.setter
    def lower(self, value: float) -> None:
        global _bounds_version
        self._lower = float(value)
        _bounds_version += 1

    @property
    def upper(self) -> float:
        """sigma_max (may be ``+inf``); may be changed at run time."""
        return self._upper

    @upper.setter
    def upper(self, value: float) -> None:
        global _bounds_version
        self._upper = float(value)
        _bounds_version += 1

    @abstractmethod
    def value(self, state: S) -> float:
        """Task value sigma (a scalar)."""

    @abstractmethod
    def jacobian(self, state: S) -> FloatArray:
        """Task Jacobian d sigma / d q, shape (n,)."""

    def contains(self, sigma: float, *, tolerance: float = 0.0) -> bool:
        """True when ``sigma`` lies in [lower - tolerance, upper + tolerance]."""
        return self.lower - tolerance <= sigma <= self.upper + tolerance


def _gain_matrix(field: str, gain: float | FloatArray, m: int) -> FloatArray:
    arr = np.asarray(gain, dtype=np.float64)
    if arr.ndim == 0:
        k = finite_float(field, gain)
        if k <= 0.0:
            raise InvalidParameterError(field, gain, "must be positive")
        return np.eye(m) * k
    if arr.ndim == 1:
        arr = np.diag(finite_array(field, arr, (m,)))
    else:
        arr = finite_array(field, arr, (m, m))
    sym = 0.5 * (arr + arr.T)
    if np.min(np.linalg.eigvalsh(sym)) <= 0.0:
        raise InvalidParameterError(field, gain, "must be positive definite")
    return arr
