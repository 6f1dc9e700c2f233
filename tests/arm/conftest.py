"""Shared fixtures of the arm tests: the UR5, random configurations, one ur5-column run."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from setbased.arm import ArmState, DHChain, ur5
from setbased.scenarios import load_scenario
from setbased.sim.arm import ArmResult, simulate

#: The start configuration of ur5-column: end effector at (0.50, -0.40, 0.30) m along +x.
Q0 = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])


@pytest.fixture(scope="session")
def robot() -> DHChain:
    return ur5()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


@pytest.fixture(scope="session")
def column_run() -> ArmResult:
    """One reference-path run of ur5-column (shared by the metric and figure tests)."""
    return simulate(load_scenario("ur5-column"), backend="reference")


def numeric_jacobian(
    fun: Callable[[np.ndarray], np.ndarray], q: np.ndarray, *, h: float = 1e-6
) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at ``q``, shape (m, n)."""
    cols = []
    for i in range(q.shape[0]):
        dq = np.zeros_like(q)
        dq[i] = h
        cols.append((np.atleast_1d(fun(q + dq)) - np.atleast_1d(fun(q - dq))) / (2 * h))
    return np.stack(cols, axis=-1)


def state_at(chain: DHChain, q: np.ndarray) -> ArmState:
    return ArmState.compute(chain, q)
