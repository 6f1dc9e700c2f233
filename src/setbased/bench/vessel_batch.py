"""``setbased bench vessel-batch``: vessel-steps per second of the batch simulator.

A batch of single-target random encounters (:func:`setbased.vessel.encounters.random_encounter`,
seeds 0 ... B-1, the kinematic and the Gunnerus model alternately, the COLREGs extension, own
speed 3-5 m/s) runs whole (path following, avoidance, path following again, until the end of
the path) on :mod:`setbased.sim.vessel_batch`: the compiled loop alone, serial and over
numba's threads (``parallel=True``), and end to end (packing, loop, the results). The scalar
loop (:func:`setbased.sim.vessel.simulate`) runs the first few encounters of the same batch in
the same process, for the ratio. A vessel-step is one control period of one encounter with
its recording. Figures are medians of three repetitions (``*_per_cpu_s``: per second of this
process's CPU time, which a loaded machine inflates less); the benchmark asserts nothing.
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

from setbased.errors import InvalidParameterError
from setbased.sim import vessel_batch as vb
from setbased.sim.vessel import simulate
from setbased.vessel.encounters import random_encounter

__all__ = ["DEFAULT_ENCOUNTERS", "MAX_ROWS", "SCALAR_ENCOUNTERS", "TARGET_STEPS_PER_S", "run"]

#: Encounters in the batch by default.
DEFAULT_ENCOUNTERS = 32
#: Largest recording [rows] the benchmark allocates (about 220 bytes a row).
MAX_ROWS = 4_000_000
#: Encounters of the batch also run on the scalar loop.
SCALAR_ENCOUNTERS = 4
#: Target: vessel-steps per second of single-target encounters on this 2-core machine.
TARGET_STEPS_PER_S = 1e6
_REPEATS = 3


def _scenarios(n: int, steps: int | None) -> list[Any]:
    out = []
    for i in range(n):
        sc, _ = random_encounter(
            np.random.default_rng(i),
            n_targets=1,
            speed_mps=3.0 + (i % 5) * 0.5,
            model=("kinematic", "gunnerus")[i % 2],
        )
        if steps is not None:
            sc = sc.model_copy(update={"duration_s": steps * sc.dt_s})
        out.append(sc)
    return out


def _median_time(fn: Callable[[], object], clock: Callable[[], float] = time.perf_counter) -> float:
    times = []
    for _ in range(_REPEATS):
        start = clock()
        fn()
        times.append(clock() - start)
    return statistics.median(times)


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the batch simulator and the scalar loop on the same encounters.

    Args:
        steps: Step budget of each encounter (None: whole encounters).
        agents: Encounters in the batch (default :data:`DEFAULT_ENCOUNTERS`).

    Returns:
        JSON-ready figures (``*_steps_per_s``: vessel-steps per second).
    """
    n = DEFAULT_ENCOUNTERS if agents is None else int(agents)
    if n < 1:
        raise InvalidParameterError("agents", agents, "must be at least 1")
    if steps is not None and int(steps) < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenarios = _scenarios(n, None if steps is None else int(steps))
    rows = sum(round(sc.duration_s / sc.dt_s) + 1 for sc in scenarios)
    if rows > MAX_ROWS:
        raise InvalidParameterError(
            "agents",
            n,
            f"the recording would need {rows} rows (at most {MAX_ROWS}): fewer or --steps",
        )
    inputs = vb.pack(scenarios)
    vb.run(vb.pack(scenarios[:1]))  # compile or load the cached kernels
    vb.run(vb.pack(scenarios[:1]), parallel=True)
    rec = vb.run(inputs)
    total = int(rec.n_steps.sum())
    serial = _median_time(lambda: vb.run(inputs))
    serial_cpu = _median_time(lambda: vb.run(inputs), time.process_time)
    parallel = _median_time(lambda: vb.run(inputs, parallel=True))
    end_to_end = _median_time(lambda: vb.simulate_batch(scenarios))
    few = scenarios[: min(SCALAR_ENCOUNTERS, n)]
    start, start_cpu = time.perf_counter(), time.process_time()
    scalar_steps = sum(simulate(sc, backend="reference").steps for sc in few)
    scalar, scalar_cpu = time.perf_counter() - start, time.process_time() - start_cpu
    avoiding = int((rec.rec[:, 12] == 1.0).sum())  # the mode column (unused rows are NaN)
    return {
        "encounters": n,
        "vessel_steps": total,
        "avoidance_steps": avoiding,
        "batch_steps_per_s": total / serial,
        "batch_steps_per_cpu_s": total / serial_cpu,
        "batch_parallel_steps_per_s": total / parallel,
        "batch_end_to_end_steps_per_s": total / end_to_end,
        "scalar_steps_per_s": scalar_steps / scalar,
        "scalar_steps_per_cpu_s": scalar_steps / scalar_cpu,
        "scalar_encounters": len(few),
        "speedup_serial": (total / serial) / (scalar_steps / scalar),
        "speedup_parallel": (total / parallel) / (scalar_steps / scalar),
        "target_steps_per_s": TARGET_STEPS_PER_S,
        "threads": numba.get_num_threads(),
        "backend": "numba",
        "python": sys.version.split()[0],
        "machine": platform.machine(),
    }
