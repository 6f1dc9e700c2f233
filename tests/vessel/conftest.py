"""Shared fixtures: each built-in vessel scenario is simulated once per test session."""

from __future__ import annotations

import functools
from typing import Any

import pytest

from setbased.scenarios import load_scenario
from setbased.sim.vessel import compute_metrics, simulate


@functools.cache
def run_builtin(name: str) -> tuple[Any, dict[str, Any]]:
    result = simulate(load_scenario(name))
    return result, compute_metrics(result)


@pytest.fixture
def builtin_run():
    return run_builtin
