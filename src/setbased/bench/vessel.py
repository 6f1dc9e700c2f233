"""``setbased bench vessel``: time one closed-loop step of ``gunnerus-head-on``.

A step is one control period of the closed loop :func:`setbased.sim.vessel.simulate` runs:
``plant.observe`` (own pose and velocity over ground, the target's position), the guidance of
:class:`~setbased.vessel.VesselGuidanceController` (path parameter, LOS (28), Algorithm 4/3
with the tangent cone, the k term and COLREGs when avoiding), recording the step into
preallocated arrays and ``plant.step`` (surge controller and heading autopilot, one RK4 step
of the 3-DOF Gunnerus model). The timed steps run through the whole encounter (path
following, avoidance, path following again). Three figures, nothing hidden:

* the default (``simulate(scenario)``, the compiled loop, ``backend="fast"``): a whole run
  is one call, so a step is the run's wall time divided by its steps, over
  :data:`FAST_REPEATS` runs (``median_us`` / ``p99_us`` / ``min_us`` over the runs; the
  median of the kernel alone, without building the controller and packing the inputs and
  the result, as ``kernel_median_us``; the first call in the process, which loads the numba
  kernel from its on-disk cache or compiles it, as ``first_call_s``);
* the reference loop (``backend="reference"``, pure-Python scalar math), timed step by step:
  ``reference_median_us`` / ``reference_p99_us``;
* within the reference loop, the ``VesselGuidanceController.step`` call alone, the object a
  user runs in a loop of their own: ``controller_median_us`` / ``controller_p99_us``;

and a short run (:data:`SHORT_STEPS` steps) on both backends, which shows the per-call
overhead of the compiled one (``short_run_fast_us``, ``short_run_reference_us``). The
benchmark reports; it asserts nothing. The peer (PythonVehicleSimulator) is not installable
from PyPI; ``docs/scripts/vessel_vs_pvs.py`` times it beside this benchmark in one process.
"""

from __future__ import annotations

import gc
import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.scenarios.base import read_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim import vessel_batch as vb
from setbased.sim.vessel import simulate
from setbased.sim.vessel_build import VesselRecorder, _build

__all__ = ["DEFAULT_STEPS", "FAST_REPEATS", "SHORT_STEPS", "TARGET_MEDIAN_US", "run"]

#: Default timed steps (the head-on encounter lasts 15 000 steps; 12 000 covers all phases).
DEFAULT_STEPS = 12_000
#: Per-step ceiling of the default path [us] (the issue's goal, 10x PythonVehicleSimulator's
#: own loop, is measured against it in one process by ``docs/scripts/vessel_vs_pvs.py``).
TARGET_MEDIAN_US = 45.0
#: Whole runs timed on the compiled loop (and on the kernel alone).
FAST_REPEATS = 9
#: Steps of the short run that shows the compiled loop's per-call overhead.
SHORT_STEPS = 10
_SHORT_REPEATS = 21
_WARMUP = 50
_SCENARIO = "gunnerus-head-on"


def _times_s(fn: Callable[[], object], repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return times


def _reference_loop(scenario: VesselScenario, n_steps: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Per-step wall times [us] of the reference loop and of its controller call alone, and
    the avoidance steps (the loop of ``simulate(backend="reference")``, unrolled)."""
    asm, plant = _build(scenario, None)
    controller, dt = asm.controller, asm.dt_s
    recorder = VesselRecorder(scenario, plant, n_steps + _WARMUP, scenario.path.build())
    controller.reset()
    state = asm.state0
    observe, control, record, advance = plant.observe, controller.step, recorder.record, plant.step
    step_ns = np.empty(n_steps)
    control_ns = np.empty(n_steps)
    clock = time.perf_counter_ns
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for k in range(n_steps + _WARMUP):
            t_s = k * dt
            t0 = clock()
            observation = observe(state, t_s)
            t1 = clock()
            command, decision = control(observation)
            t2 = clock()
            record(k, t_s, state, observation, command, decision)
            state = advance(state, command, dt)
            t3 = clock()
            if k >= _WARMUP:
                step_ns[k - _WARMUP] = t3 - t0
                control_ns[k - _WARMUP] = t2 - t1
    finally:
        if was_enabled:
            gc.enable()
    avoiding = int((recorder.result("setbased").mode == 1).sum())
    return step_ns / 1000.0, control_ns / 1000.0, avoiding


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the ``gunnerus-head-on`` closed-loop step on both backends.

    Args:
        steps: Timed steps of the reference loop and steps of each compiled run (default
            :data:`DEFAULT_STEPS`; the compiled run stops earlier at the path's end, after
            15 001 steps).
        agents: Not used (must be None or 1: one vessel).

    Returns:
        JSON-ready figures: ``median_us``, ``p99_us``, ``mean_us``, ``min_us`` (the default,
        compiled path, per step over whole runs), ``kernel_median_us``, ``first_call_s``,
        ``fast_run_steps``, ``reference_median_us``, ``reference_p99_us``,
        ``controller_median_us``, ``controller_p99_us``, ``short_run_fast_us``,
        ``short_run_reference_us``, ``speedup_vs_reference``, ``steps``, ``backend``,
        ``target_median_us``, ``avoidance_steps``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the vessel benchmark has one vessel")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenario = read_scenario(_SCENARIO, VesselScenario)
    timed = scenario.model_copy(update={"duration_s": n_steps * scenario.dt_s})
    short = scenario.model_copy(update={"duration_s": SHORT_STEPS * scenario.dt_s})

    start = time.perf_counter()
    fast_steps = simulate(timed, backend="fast").steps  # loads (or compiles) the kernel
    first_call_s = time.perf_counter() - start
    per_step = [t / fast_steps * 1e6 for t in _times_s(lambda: simulate(timed), FAST_REPEATS)]
    inputs = vb.pack([timed])
    kernel = [t / fast_steps * 1e6 for t in _times_s(lambda: vb.run(inputs), FAST_REPEATS)]
    short_fast = _times_s(lambda: simulate(short, backend="fast"), _SHORT_REPEATS)
    short_ref = _times_s(lambda: simulate(short, backend="reference"), _SHORT_REPEATS)

    step_us, control_us, avoiding = _reference_loop(scenario, n_steps)
    fast_median = statistics.median(per_step)
    reference_median = float(np.median(step_us))
    return {
        "scenario": _SCENARIO,
        "backend": "fast",
        "median_us": fast_median,
        "p99_us": float(np.percentile(per_step, 99)),
        "mean_us": statistics.fmean(per_step),
        "min_us": min(per_step),
        "kernel_median_us": statistics.median(kernel),
        "first_call_s": first_call_s,
        "fast_repeats": FAST_REPEATS,
        "fast_run_steps": fast_steps,
        "reference_median_us": reference_median,
        "reference_p99_us": float(np.percentile(step_us, 99)),
        "reference_mean_us": float(np.mean(step_us)),
        "controller_median_us": float(np.median(control_us)),
        "controller_p99_us": float(np.percentile(control_us, 99)),
        "short_run_steps": SHORT_STEPS + 1,
        "short_run_fast_us": statistics.median(short_fast) * 1e6,
        "short_run_reference_us": statistics.median(short_ref) * 1e6,
        "speedup_vs_reference": reference_median / fast_median,
        "steps": n_steps,
        "target_median_us": TARGET_MEDIAN_US,
        "avoidance_steps": avoiding,
        "python": sys.version.split()[0],
        "machine": platform.machine(),
    }
