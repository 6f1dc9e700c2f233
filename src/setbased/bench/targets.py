"""The ``setbased bench`` targets: each platform's (from the registry) plus the standalone ones.

A platform lists its benchmarks in its :class:`~setbased.platform.Platform` (``benchmarks``);
a benchmark that belongs to no platform (e.g. the core solver alone) goes in
:data:`STANDALONE_TARGETS`. Target names are benchmark names (``ur5-column``, ``vessel``,
``unicycle-crowd``), not platform names: one platform may have several.
"""

from __future__ import annotations

from collections.abc import Mapping

from setbased.errors import InvalidParameterError
from setbased.platform import PLATFORMS, BenchFn, lazy_bench
from setbased.sim.results import JsonValue

__all__ = ["STANDALONE_TARGETS", "bench_targets", "run_bench"]


#: Benchmarks of no platform, name -> function (the core solver alone).
STANDALONE_TARGETS: Mapping[str, BenchFn] = {"core": lazy_bench("setbased.bench.core")}


def bench_targets() -> dict[str, BenchFn]:
    """Every benchmark target, name -> function (loads every platform's registry entry).

    Raises:
        InvalidParameterError: two platforms (or a platform and a standalone target) claim the
            same target name.
    """
    out: dict[str, BenchFn] = dict(STANDALONE_TARGETS)
    for name in sorted(PLATFORMS):
        for target, run in PLATFORMS[name]().benchmarks.items():
            if target in out:
                raise InvalidParameterError("benchmarks", target, f"claimed twice ({name})")
            out[target] = run
    return out


def run_bench(
    target: str, *, steps: int | None = None, agents: int | None = None, peer: bool = False
) -> dict[str, JsonValue]:
    """Run the benchmark ``target`` (see :func:`bench_targets`) and return its figures.

    Args:
        target: Benchmark name.
        steps: Timed steps (the target's default when None).
        agents: Number of agents (unicycle-crowd only).
        peer: Also time the peer library in the same process when it is installed
            (see :mod:`setbased.bench.peers`); its figures are added with a ``peer_`` prefix.
    """
    targets = bench_targets()
    if target not in targets:
        known = ", ".join(sorted(targets))
        raise InvalidParameterError("target", target, f"unknown benchmark (known: {known})")
    if steps is not None and steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    if agents is not None and agents < 1:
        raise InvalidParameterError("agents", agents, "must be at least 1")
    result = targets[target](steps=steps, agents=agents)
    if peer:
        from setbased.bench.peers import run_peer

        done = result.get("steps", 1000)
        cap = 2000 if target != "unicycle-crowd" else 50
        peer_steps = min(done if isinstance(done, int) else 1000, cap)
        ran = result.get("agents", agents)
        result.update(
            run_peer(target, steps=peer_steps, agents=ran if isinstance(ran, int) else agents)
        )
    return result
