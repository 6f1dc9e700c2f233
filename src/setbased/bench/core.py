"""``setbased bench core``: the general TaskStack with a user's stack (compiled path and reference).

The UR5 column stack of ``ur5-column`` written against the public API (``TaskStack`` over
``ArmState``, ``ColumnTask``, ``PositionFovTask``, the arm predictor ``ArmPredictor``,
saturation at pi rad/s), replayed over the configurations of a ur5-column run. It reports the
total time of one step (forward kinematics included), the time of the tasks' own code in that
step (the state, every task's value and Jacobian, and the predictor's state and task values for
each prediction the step made), and the stack's own time (the difference: mode selection,
damped pseudo-inverses, null-space products, drift correction, guard). Medians over the
replayed configurations. The default (compiled, numba) backend is timed, and the numpy reference
(``backend="numpy"``) on the same configurations in the same run (``reference_*`` keys).
"""

from __future__ import annotations

import platform
import time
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

    def make(backend: Literal["compiled", "numpy"]) -> TaskStack[ArmState]:
        return TaskStack(
            levels,
            chain.n,
            damping=scenario.solver.damping,
            band=scenario.solver.band_m,
            dt_s=scenario.dt_s,
            velocity_limits=np.full(chain.n, np.pi),
            predict=predictor,
            backend=backend,
        )

    stack, reference = make("compiled"), make("numpy")
    sets = stack.set_tasks
    count = configs.shape[0]
    total, tasks, predictions, ref_total, ref_tasks = [], [], [], [], []
    clock = time.perf_counter_ns
    for k in range(n_steps + 50):
        q = configs[k % count]
        predictor.calls = 0
        t0 = clock()
        stack.step(ArmState.compute(chain, q))
        t1 = clock()
        calls = predictor.calls
        predictor.calls = 0
        t6 = clock()
        reference.step(ArmState.compute(chain, q))
        t7 = clock()
        ref_calls = predictor.calls
        # the tasks' own code of that step, timed alone: the state and every task once...
        t2 = clock()
        stack.evaluate(ArmState.compute(chain, q))
        t3 = clock()
        # ... and one prediction (the predicted state and every set task's value) per call
        t4 = clock()
        nxt = predictor(ArmState.compute(chain, q), np.zeros(chain.n), scenario.dt_s)
        for task in sets:
            task.value(nxt)
        t5 = clock()
        if k >= 50:  # warm-up
            total.append(t1 - t0)
            tasks.append((t3 - t2) + calls * (t5 - t4))
            predictions.append(calls)
            ref_total.append(t7 - t6)
            ref_tasks.append((t3 - t2) + ref_calls * (t5 - t4))
    total_us = np.array(total) / 1000.0
    tasks_us = np.array(tasks) / 1000.0
    own_us = total_us - tasks_us
    ref_total_us = np.array(ref_total) / 1000.0
    ref_own_us = ref_total_us - np.array(ref_tasks) / 1000.0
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
        "steps": n_steps,
        "tasks": len(levels),
        "joints": chain.n,
        "target_stack_median_us": 10.0,
        "python": platform.python_version(),
    }
