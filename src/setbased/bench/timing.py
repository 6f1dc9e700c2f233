"""Timing helpers: medians and tails of many timed calls (perf_counter_ns)."""

from __future__ import annotations

import gc
import importlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError

__all__ = ["BENCH_TARGETS", "TimingStats", "measure", "run_bench"]

#: ``setbased bench TARGET`` -> module with ``run(*, steps, agents) -> dict``.
BENCH_TARGETS: dict[str, str] = {
    "ur5-column": "setbased.bench.arm",
    "core": "setbased.bench.core",
    "vessel": "setbased.bench.vessel",
    "swarm": "setbased.bench.swarm",
}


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


def run_bench(
    target: str, *, steps: int | None = None, agents: int | None = None, peer: bool = False
) -> dict[str, Any]:
    """Run the benchmark ``target`` (see :data:`BENCH_TARGETS`) and return its figures.

    Args:
        target: Benchmark name.
        steps: Timed steps (the target's default when None).
        agents: Number of agents (swarm only).
        peer: Also time the peer library in the same process when it is installed
            (see :mod:`setbased.bench.peers`); its figures are added with a ``peer_`` prefix.
    """
    if target not in BENCH_TARGETS:
        known = ", ".join(sorted(BENCH_TARGETS))
        raise InvalidParameterError("target", target, f"unknown benchmark (known: {known})")
    if steps is not None and steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    if agents is not None and agents < 1:
        raise InvalidParameterError("agents", agents, "must be at least 1")
    module = importlib.import_module(BENCH_TARGETS[target])
    result: dict[str, Any] = module.run(steps=steps, agents=agents)
    if peer:
        from setbased.bench.peers import run_peer

        peer_steps = min(int(result.get("steps", 1000)), 2000 if target != "swarm" else 50)
        result.update(run_peer(target, steps=peer_steps, agents=result.get("agents", agents)))
    return result
