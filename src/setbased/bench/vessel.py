"""``setbased bench vessel``: time one closed-loop step of ``gunnerus-head-on``.

A step is everything :class:`~setbased.sim.vessel.VesselLoop` does per 0.1 s: move the
target, update the path parameter, LOS (28), Algorithm 4/3 with the tangent cone, the k term
and COLREGs when avoiding, the surge controller and heading autopilot, one RK4 step of the
3-DOF Gunnerus model, and recording the step into the preallocated arrays. The timed steps
run through the whole encounter (path following, avoidance, path following again). The peer
is PythonVehicleSimulator's own loop (about 220 us per step for its Otter model without
logging). The backend is pure-Python scalar math (no numpy in the loop). The benchmark
reports; it asserts nothing.
"""

from __future__ import annotations

import platform
import sys
from typing import Any

from setbased.bench.timing import measure
from setbased.errors import InvalidParameterError
from setbased.scenarios.base import read_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import VesselLoop

__all__ = ["DEFAULT_STEPS", "PEER_US", "TARGET_MEDIAN_US", "run"]

#: Default timed steps (the head-on encounter lasts 15 000 steps; 12 000 covers all phases).
DEFAULT_STEPS = 12_000
#: Target: five times faster than the peer, with recording.
TARGET_MEDIAN_US = 45.0
#: PythonVehicleSimulator, Otter model, no logging [us per step].
PEER_US = 220.0
_WARMUP = 50


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the ``gunnerus-head-on`` closed-loop step.

    Args:
        steps: Timed steps (default :data:`DEFAULT_STEPS`).
        agents: Not used (must be None or 1: one vessel).

    Returns:
        JSON-ready figures: ``median_us``, ``p99_us``, ``mean_us``, ``min_us``, ``steps``,
        ``backend``, ``target_median_us``, ``peer_us``, ``speedup_vs_peer``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the vessel benchmark has one vessel")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    loop = VesselLoop(
        read_scenario("gunnerus-head-on", VesselScenario), max_steps=n_steps + _WARMUP
    )
    step = loop.step

    def call(_: int) -> object:
        return step()

    stats = measure(call, steps=n_steps, warmup=_WARMUP)
    out = stats.as_dict()
    out.update(
        scenario="gunnerus-head-on",
        backend="python-scalar",
        target_median_us=TARGET_MEDIAN_US,
        peer_us=PEER_US,
        speedup_vs_peer=PEER_US / stats.median_us if stats.median_us > 0 else None,
        avoidance_steps=int((loop.rec[: loop.k, 11] == 1).sum()),
        python=sys.version.split()[0],
        machine=platform.machine(),
    )
    return out
