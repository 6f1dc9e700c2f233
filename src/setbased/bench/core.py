"""``setbased bench core``: the general TaskStack with a user's stack (compiled path and reference).

The UR5 column stack of ``ur5-column`` written against the public API (``TaskStack`` over
``ArmState``, ``ColumnTask``, ``PositionFovTask``, the arm predictor ``ArmPredictor``,
saturation at pi rad/s), replayed over the configurations of a ur5-column run. It reports the
total time of one step (forward kinematics included), the time of the tasks' own code in that
step (the state, and every call of a task's value, Jacobian or error and of the predictor,
timed inside the step by wrappers), and the stack's own time (the difference: mode selection,
damped pseudo-inverses, null-space products, drift correction, guard; the wrappers' call
overhead, about 0.1 us per callback, falls on this side). Medians over the replayed
configurations. The default (compiled, numba) backend is timed, and the numpy reference
(``backend="numpy"``) on the same configurations in the same run (``reference_*`` keys).
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np

from setbased._validation import FloatArray
from setbased.arm.fast import ArmPredictor
from setbased.arm.kinematics import ArmState
from setbased.core.stack import TaskStack
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.base import read_scenario
from setbased.sim.arm import simulate
from setbased.sim.arm_build import build_controller

__all__ = ["DEFAULT_STEPS", "run"]

#: Default number of timed steps.
DEFAULT_STEPS = 1500


class _CountingPredictor(ArmPredictor):
    """ArmPredictor that counts its calls (the stack calls it once per prediction)."""

    calls = 0

    def __call__(self, state: ArmState, q_dot: FloatArray, dt_s: float) -> ArmState:
        self.calls += 1
        return super().__call__(state, q_dot, dt_s)


class _TaskClock:
    """Times the task callbacks and the predictor inside a step (outermost call only, so a
    task's ``error`` calling its own ``value`` is counted once)."""

    def __init__(self) -> None:
        self.ns = 0
        self._depth = 0

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        clock = time.perf_counter_ns

        def timed(*args: Any) -> Any:
            if self._depth:
                return fn(*args)
            self._depth = 1
            t0 = clock()
            try:
                return fn(*args)
            finally:
                self.ns += clock() - t0
                self._depth = 0

        return timed

    def instrument(self, tasks: Sequence[object]) -> None:
        for task in tasks:
            for method in ("value", "jacobian", "error"):
                if hasattr(task, method):
                    setattr(task, method, self.wrap(getattr(task, method)))


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the general TaskStack on the UR5 column stack.

    Returns:
        ``total_median_us`` (one step, forward kinematics included), ``tasks_median_us``
        (the tasks' and the predictor's code in that step), ``stack_median_us`` (the
        difference: the stack's own work), ``predictions_per_step`` (mean), ``steps``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the core benchmark has one robot")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenario = read_scenario("ur5-column", ArmScenario)
    configs = simulate(scenario).q_des
    controller = build_controller(scenario, backend="reference")
    chain, levels = controller.chain, controller.stack.levels
    predictor = _CountingPredictor(chain)
    watch = _TaskClock()
    watch.instrument(levels)

    def make(backend: Literal["compiled", "numpy"]) -> TaskStack[ArmState]:
        return TaskStack(
            levels,
            chain.n,
            damping=scenario.solver.damping,
            band=scenario.solver.band_m,
            dt_s=scenario.dt_s,
            velocity_limits=np.full(chain.n, np.pi),
            predict=watch.wrap(predictor),
            backend=backend,
        )

    stack, reference = make("compiled"), make("numpy")
    count = configs.shape[0]
    clock = time.perf_counter_ns
    runs: dict[str, tuple[list[int], list[int]]] = {"compiled": ([], []), "numpy": ([], [])}
    predictions = []
    for k in range(n_steps + 50):
        q = configs[k % count]
        for name, timed in (("compiled", stack), ("numpy", reference)):
            predictor.calls = 0
            watch.ns = 0
            t0 = clock()
            here = ArmState.compute(chain, q)
            t1 = clock()
            timed.step(here)
            t2 = clock()
            if k >= 50:  # warm-up
                runs[name][0].append(t2 - t0)
                # the tasks' own code: the state, every task callback and every prediction
                runs[name][1].append((t1 - t0) + watch.ns)
                if name == "compiled":
                    predictions.append(predictor.calls)
    total_us, tasks_us = (np.array(v) / 1000.0 for v in runs["compiled"])
    own_us = total_us - tasks_us
    ref_total_us, ref_tasks_us = (np.array(v) / 1000.0 for v in runs["numpy"])
    ref_own_us = ref_total_us - ref_tasks_us
    return {
        "target": "core",
        "backend": "compiled (numba TaskStack, the default)",
        "median_us": float(np.median(total_us)),
        "total_median_us": float(np.median(total_us)),
        "total_p99_us": float(np.percentile(total_us, 99)),
        "tasks_median_us": float(np.median(tasks_us)),
        "stack_median_us": float(np.median(own_us)),
        "stack_p99_us": float(np.percentile(own_us, 99)),
        "predictions_per_step": float(np.mean(predictions)),
        "reference_total_median_us": float(np.median(ref_total_us)),
        "reference_stack_median_us": float(np.median(ref_own_us)),
        "reference_tasks_median_us": float(np.median(ref_tasks_us)),
        "steps": n_steps,
        "tasks": len(levels),
        "joints": chain.n,
        "target_stack_median_us": 10.0,
        "python": platform.python_version(),
    }
