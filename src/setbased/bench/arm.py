"""``setbased bench ur5-column``: time one arm controller step.

A step is everything the kinematic controller does at 125 Hz: forward kinematics, the
end-effector, field-of-view and column Jacobians, mode selection (Algorithm 2) and the
damped task-priority solution. The joint angles are replayed from a ur5-column run so the
timed steps include both modes (free and frozen). The fast (numba) path is timed when numba
is installed, both bare (``FastArmStep.step_inplace``: the kernel) and through the public
``ArmController.step`` on the fast backend (what a user calls: input check, the fresh
output arrays, the :class:`~setbased.contract.ArmCommand` and the
:class:`~setbased.arm.controller.ArmStep` record; the observations are built before timing,
they are the caller's input); the reference
:class:`~setbased.core.stack.TaskStack` path is always timed, over fewer steps, for
comparison. The benchmark reports; it asserts nothing.
"""

from __future__ import annotations

import platform
from typing import Any

import numpy as np

from setbased.arm.fast import FastArmStep, numba_available
from setbased.arm.kinematics import ArmState
from setbased.bench.timing import measure
from setbased.contract import ArmObservation
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.base import read_scenario
from setbased.sim.arm import simulate
from setbased.sim.arm_build import build_controller

__all__ = ["DEFAULT_STEPS", "run"]

#: Default number of timed steps of the fast path (the reference path times a tenth).
DEFAULT_STEPS = 20_000

#: Target: 10x faster than mink 1.3's ~245 us per step.
TARGET_MEDIAN_US = 25.0
TARGET_P99_US = 100.0


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the ur5-column controller step.

    Args:
        steps: Timed steps of the fast path (default :data:`DEFAULT_STEPS`); the reference
            path is timed over ``max(steps // 10, 100)`` steps.
        agents: Not used by this benchmark (must be None or 1).

    Returns:
        JSON-ready figures: ``median_us``, ``p99_us``, ``steps``, ``backend`` of the fastest
        available path (the bare kernel with numba), ``controller_median_us`` /
        ``controller_p99_us`` of ``ArmController.step`` on that backend, and
        ``reference_median_us`` / ``reference_p99_us``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the arm benchmark has one robot")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenario = read_scenario("ur5-column", ArmScenario)
    trajectory = simulate(scenario, backend="auto").q  # replayed: both modes included
    configs = np.ascontiguousarray(trajectory[: min(trajectory.shape[0], 1500)])
    count = configs.shape[0]
    # built before timing: the observation is the caller's input (as mink's configuration)
    observations = [ArmObservation(t_s=0.0, q_rad=q) for q in configs]
    controller = build_controller(scenario, backend="reference")
    stack, chain = controller.stack, controller.chain

    def reference_step(k: int) -> object:
        return stack.step(ArmState.compute(chain, configs[k % count]))

    ref_steps = max(n_steps // 10, 100)
    reference = measure(reference_step, steps=ref_steps, warmup=20)
    out: dict[str, Any] = {
        "target": "ur5-column",
        "backend": "reference",
        "median_us": reference.median_us,
        "p99_us": reference.p99_us,
        "mean_us": reference.mean_us,
        "steps": ref_steps,
    }
    if numba_available():
        fast = FastArmStep(chain, stack)
        fast.step_inplace(configs[0])  # compile or load the cached kernel

        def fast_step(k: int) -> object:
            return fast.step_inplace(configs[k % count])

        timed = measure(fast_step, steps=n_steps, warmup=500)
        wrapped = build_controller(scenario, backend="fast")

        def controller_step(k: int) -> object:
            return wrapped.step(observations[k % count])

        public = measure(controller_step, steps=n_steps, warmup=500)
        out.update(
            backend="numba",
            median_us=timed.median_us,
            p99_us=timed.p99_us,
            mean_us=timed.mean_us,
            steps=n_steps,
            controller_backend="fast",
        )
    else:
        wrapped = controller

        def controller_step(k: int) -> object:
            return wrapped.step(observations[k % count])

        public = measure(controller_step, steps=ref_steps, warmup=20)
        out.update(controller_backend="reference")
    out.update(
        controller_median_us=public.median_us,
        controller_p99_us=public.p99_us,
        controller_steps=public.steps,
        reference_median_us=reference.median_us,
        reference_p99_us=reference.p99_us,
        reference_steps=ref_steps,
        speedup_median=reference.median_us / out["median_us"],
        target_median_us=TARGET_MEDIAN_US,
        target_p99_us=TARGET_P99_US,
        peer="mink 1.3 (MuJoCo + daqp), ~245 us per step",
        python=platform.python_version(),
    )
    return out
