"""``setbased bench vessel``: time one closed-loop step of ``gunnerus-head-on``.

A step is one pass of :func:`setbased.sim.loop.run_loop`'s body on the assembly that
:func:`setbased.sim.vessel.build` makes, exactly as :func:`~setbased.sim.vessel.simulate` runs
it: ``plant.observe`` (own pose and velocity over ground, the target's position),
``controller.step`` of :class:`~setbased.vessel.VesselGuidanceController` (path parameter,
LOS (28), Algorithm 4/3 with the tangent cone, the k term and COLREGs when avoiding),
recording the step into the preallocated buffers (:class:`~setbased.sim.vessel.VesselRecorder`)
and ``plant.step`` (surge controller and heading autopilot, one RK4 step of the 3-DOF
Gunnerus model). The timed steps run through the whole encounter (path following, avoidance,
path following again). The backend is pure-Python scalar math. The benchmark reports; it
asserts nothing. The peer (PythonVehicleSimulator) is not installable from PyPI; see
``docs/vessel.md`` for a side-by-side measurement.
"""

from __future__ import annotations

import platform
import sys
from typing import Any

from setbased.bench.timing import measure
from setbased.errors import InvalidParameterError
from setbased.scenarios.base import read_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import VesselRecorder, _build

__all__ = ["DEFAULT_STEPS", "TARGET_MEDIAN_US", "run"]

#: Default timed steps (the head-on encounter lasts 15 000 steps; 12 000 covers all phases).
DEFAULT_STEPS = 12_000
#: Target: five times faster than the peer, with recording.
TARGET_MEDIAN_US = 45.0
_WARMUP = 50


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the ``gunnerus-head-on`` closed-loop step.

    Args:
        steps: Timed steps (default :data:`DEFAULT_STEPS`).
        agents: Not used (must be None or 1: one vessel).

    Returns:
        JSON-ready figures: ``median_us``, ``p99_us``, ``mean_us``, ``min_us``, ``steps``,
        ``backend``, ``target_median_us``, ``avoidance_steps``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the vessel benchmark has one vessel")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenario = read_scenario("gunnerus-head-on", VesselScenario)
    asm, plant = _build(scenario, None)
    controller, dt = asm.controller, asm.dt_s
    recorder = VesselRecorder(scenario, plant, n_steps + _WARMUP, scenario.path.build())
    controller.reset()
    state = [asm.state0]
    counter = [0]
    observe, control, record, advance = plant.observe, controller.step, recorder.record, plant.step

    def call(_: int) -> object:
        k = counter[0]
        t_s = k * dt
        s = state[0]
        observation = observe(s, t_s)
        command, decision = control(observation)
        record(k, t_s, s, observation, command, decision)
        state[0] = advance(s, command, dt)
        counter[0] = k + 1
        return None

    stats = measure(call, steps=n_steps, warmup=_WARMUP)
    out = stats.as_dict()
    result = recorder.result("setbased")
    out.update(
        scenario="gunnerus-head-on",
        backend="python-scalar",
        target_median_us=TARGET_MEDIAN_US,
        avoidance_steps=int((result.mode == 1).sum()),
        python=sys.version.split()[0],
        machine=platform.machine(),
    )
    return out
