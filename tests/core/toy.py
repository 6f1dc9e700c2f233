"""A small linear system for testing the core: the 'end effector' is p = A q."""

from __future__ import annotations

import numpy as np

from setbased._validation import FloatArray
from setbased.core import EqualityTask, SetBasedTask


class LinearPosition(EqualityTask[FloatArray]):
    """sigma = A q (the state is q itself)."""

    def __init__(self, A: FloatArray, goal: FloatArray, gain: float = 1.0) -> None:
        super().__init__("position", desired=goal, gain=gain)
        self.A = A

    def value(self, state: FloatArray) -> FloatArray:
        return self.A @ state

    def jacobian(self, state: FloatArray) -> FloatArray:
        return self.A


class SphereDistance(SetBasedTask[FloatArray]):
    """sigma = |A q - c| >= radius (eq. (5)-(7) for a linear 'arm')."""

    def __init__(self, name: str, A: FloatArray, centre: FloatArray, radius: float) -> None:
        super().__init__(name, lower=radius, upper=np.inf)
        self.A = A
        self.centre = centre

    def value(self, state: FloatArray) -> float:
        return float(np.linalg.norm(self.A @ state - self.centre))

    def jacobian(self, state: FloatArray) -> FloatArray:
        d = self.A @ state - self.centre
        return np.asarray((d / np.linalg.norm(d)) @ self.A)


class Coordinate(SetBasedTask[FloatArray]):
    """sigma = q[i] within [lower, upper] (a joint limit)."""

    def __init__(self, name: str, index: int, n: int, lower: float, upper: float) -> None:
        super().__init__(name, lower=lower, upper=upper)
        self.index = index
        self.n = n

    def value(self, state: FloatArray) -> float:
        return float(state[self.index])

    def jacobian(self, state: FloatArray) -> FloatArray:
        row = np.zeros(self.n)
        row[self.index] = 1.0
        return row
