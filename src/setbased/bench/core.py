"""``setbased bench core``: the general TaskStack with a user's stack (compiled path and reference).

Two stacks written against the public API (``TaskStack`` over ``ArmState``, the arm predictor
``ArmPredictor``, saturation at pi rad/s, the ur5-column solver options):

* the UR5 column stack of ``ur5-column`` (``ColumnTask`` + ``PositionFovTask``, 2 tasks),
  replayed over the configurations of a ur5-column run;
* an 8-task stack on the same 6 joints: the column at the end effector and at the wrist
  (frame 4), five joint limits and the ``PositionFovTask``, replayed over the configurations
  of its own closed loop ``q+ = q + dt q_dot`` from the ur5-column start (so its limits and
  the column are active on part of the steps).

How the stack's own time is measured: a first, untimed pass records every output of the
user's code in each step (each task's ``value``, ``jacobian`` and ``error``, outermost calls
only, and every prediction). Then, step by step and interleaved, the real step
(``ArmState.compute`` + ``TaskStack.step``) is timed (``total``), and the same step of a stack
whose tasks and predictor are replaced by stubs that hand back the recorded outputs (so it
makes the same decisions, checked, at almost no task cost): that is the stack's own time
(mode selection, tangent-cone tests, damped pseudo-inverses, null-space products, drift
correction, step guard, the record, and the calls into the tasks; the stubs' own calls, about
0.1 us each, ``user_calls_per_step`` of them, are counted as the stack's, so the figure is an
upper bound; ``stack_net_median_us`` subtracts them at ``stub_call_us`` each, timed in a loop
of stub calls). ``tasks`` = total - own. Medians over the steps. ``stack_warm_median_us``: the
stub steps again, back to back with no user code between them (warm caches), for comparison:
in a real loop the user's code runs between two steps, which the interleaved figure includes.
``kernel_median_us``: the compiled mode selection and solves alone (the numba
:func:`~setbased.core._compiled.search` on the workspaces as the stub step handed them over,
recorded in an untimed pass, and fed the recorded predicted values at its yields), timed in
the same interleaved loop right after the stub step: what the step costs without the Python
that moves the tasks' outputs into the workspace and builds the record;
``kernel_warm_median_us`` the same calls back to back.
``floor_median_us``: the least a step of this contract costs in Python, timed in the same
interleaved loop: the same calls into the stubs in the same order, each output stored into
a preallocated array, nothing else (no checks, no mode selection, no record; checked to make
exactly the recorded calls); ``floor_net_median_us`` without the stubs' calls,
``floor_warm_median_us`` back to back. The stack's own time cannot go below it while the
tasks are Python objects returning arrays. ``empty_call_median_us``: an empty numba call
on the two workspaces right after the user's step (a pass of its own), the least any
compiled kernel adds; ``empty_call_warm_median_us`` back to back.
The default (compiled, numba) backend is timed and the numpy reference (``backend="numpy"``)
on the same configurations in the same run (``reference_*`` keys; the 8-task stack's keys
start with ``eight_``).
"""

from __future__ import annotations

import gc
import platform
import time
from collections.abc import Callable, Sequence
from typing import Any, Literal

import numba
import numpy as np

from setbased._validation import FloatArray
from setbased.arm.fast import ArmPredictor
from setbased.arm.kinematics import ArmState, LinkPoint
from setbased.arm.obstacles import ColumnTask, JointLimitTask
from setbased.core._compiled import I_RESULT, I_SETS, O_NEXT, search
from setbased.core.stack import TaskStack
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.base import read_scenario
from setbased.sim.arm import simulate
from setbased.sim.arm_build import build_controller

__all__ = ["DEFAULT_STEPS", "eight_task_levels", "run"]

#: Default number of timed steps per stack.
DEFAULT_STEPS = 1500

#: Untimed steps before the timed ones.
WARMUP = 50

#: Joint limits of the 8-task stack [rad] (joint index, lower, upper): around the ur5-column
#: motion, so that some of them bind.
EIGHT_TASK_LIMITS = ((0, -1.0, 0.8), (1, -2.5, -1.0), (2, -2.6, -0.5), (3, 0.0, 1.1), (4, 0.3, 2.6))

#: The clock of the timed steps (wall time, as every bench target).
CLOCK = time.perf_counter_ns

Levels = Sequence[EqualityTask[ArmState] | SetBasedTask[ArmState]]


def eight_task_levels(levels: Levels) -> list[EqualityTask[ArmState] | SetBasedTask[ArmState]]:
    """The 8-task stack from the ur5-column levels (column, position + field of view): the
    column at the end effector and at frame 4, the joint limits of
    :data:`EIGHT_TASK_LIMITS`, then the equality task."""
    column = next(t for t in levels if isinstance(t, ColumnTask))
    equality = [t for t in levels if isinstance(t, EqualityTask)]
    wrist = ColumnTask(
        column.point_m,
        column.axis,
        radius_m=column.radius_m,
        point=LinkPoint(4),
        name="column-wrist",
        band_m=column.band,
    )
    limits = [
        JointLimitTask(joint, lower_rad=lo, upper_rad=hi, band_rad=0.02)
        for joint, lo, hi in EIGHT_TASK_LIMITS
    ]
    return [column, wrist, *limits, *equality]


class _Recorder:
    """Records the outputs of the outermost calls into the tasks and the predictor, in call
    order (a task's ``error`` calling its own ``value`` is one call)."""

    def __init__(self) -> None:
        self.outputs: list[Any] = []
        self._depth = 0

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        def recorded(*args: Any) -> Any:
            if self._depth:
                return fn(*args)
            self._depth = 1
            try:
                out = fn(*args)
            finally:
                self._depth = 0
            self.outputs.append(out)
            return out

        return recorded

    def instrument(self, tasks: Sequence[object]) -> None:
        for task in tasks:
            for method in ("value", "jacobian", "error"):
                if hasattr(task, method):
                    setattr(task, method, self.wrap(getattr(task, method)))

    @staticmethod
    def remove(tasks: Sequence[object]) -> None:
        for task in tasks:
            for method in ("value", "jacobian", "error"):
                if method in vars(task):
                    delattr(task, method)


class _Feed:
    """The recorded outputs of one step, handed out in call order."""

    def __init__(self) -> None:
        self.next: Callable[[], Any] = iter(()).__next__


class _ReplaySet(SetBasedTask[ArmState]):
    """A set-based task that returns the recorded outputs of the real one."""

    def __init__(self, task: SetBasedTask[ArmState], feed: _Feed) -> None:
        super().__init__(
            task.name,
            lower=task.lower,
            upper=task.upper,
            band=task.band,
            hold_gain_per_s=task.hold_gain_per_s,
        )
        self._feed = feed

    def value(self, state: ArmState) -> float:
        out: float = self._feed.next()
        return out

    def jacobian(self, state: ArmState) -> FloatArray:
        out: FloatArray = self._feed.next()
        return out


class _ReplayEquality(EqualityTask[ArmState]):
    """An equality task that returns the recorded outputs of the real one."""

    def __init__(self, task: EqualityTask[ArmState], feed: _Feed) -> None:
        super().__init__(
            task.name,
            desired=np.array(task.desired),
            gain=np.array(task.gain),
            desired_rate=np.array(task.desired_rate),
        )
        self._feed = feed

    def value(self, state: ArmState) -> FloatArray:
        out: FloatArray = self._feed.next()
        return out

    def jacobian(self, state: ArmState) -> FloatArray:
        out: FloatArray = self._feed.next()
        return out

    def error(self, state: ArmState) -> FloatArray:
        out: FloatArray = self._feed.next()
        return out


def _make(
    levels: Levels,
    scenario: ArmScenario,
    n: int,
    predictor: Callable[..., Any],
    backend: Literal["compiled", "numpy"],
) -> TaskStack[ArmState]:
    return TaskStack(
        levels,
        n,
        damping=scenario.solver.damping,
        band=scenario.solver.band_m,
        dt_s=scenario.dt_s,
        velocity_limits=np.full(n, np.pi),
        predict=predictor,
        backend=backend,
    )


def _time_stack(
    levels: Levels, scenario: ArmScenario, configs: FloatArray, steps: int
) -> dict[str, Any]:
    chain = build_controller(scenario, backend="reference").chain
    predictor = ArmPredictor(chain)
    count = configs.shape[0]
    # spread over the whole run (the column and the limits bind in its second half)
    sequence = [configs[(k * count) // (steps + WARMUP)] for k in range(steps + WARMUP)]
    states = [ArmState.compute(chain, q) for q in sequence]
    backends: tuple[Literal["compiled", "numpy"], ...] = ("compiled", "numpy")
    # untimed recording pass: every output of the user's code, step by step, per backend
    recorded: dict[str, list[list[Any]]] = {}
    modes: dict[str, list[int]] = {}
    recorder = _Recorder()
    recorder.instrument(levels)
    try:
        for backend in backends:
            stack = _make(levels, scenario, chain.n, recorder.wrap(predictor), backend)
            recorded[backend], modes[backend] = [], []
            for state in states:
                recorder.outputs = []
                modes[backend].append(stack.step(state).mode)
                recorded[backend].append(recorder.outputs)
    finally:
        _Recorder.remove(levels)
    feed = _Feed()
    replayed = [
        _ReplaySet(t, feed) if isinstance(t, SetBasedTask) else _ReplayEquality(t, feed)
        for t in levels
    ]

    def replay_predictor(state: ArmState, q_dot: FloatArray, dt_s: float) -> ArmState:
        out: ArmState = feed.next()
        return out

    real = {b: _make(levels, scenario, chain.n, predictor, b) for b in backends}
    stubs = {b: _make(replayed, scenario, chain.n, replay_predictor, b) for b in backends}
    kernel_inputs = _kernel_inputs(stubs["compiled"], states, recorded["compiled"], feed)
    kernel_fw = np.empty_like(kernel_inputs[0][0])
    kernel_iw = np.empty_like(kernel_inputs[0][1])
    kernel_next = _next_region(kernel_fw, kernel_inputs[0][1])
    kernel = np.empty(steps)

    def replay_kernel(k: int) -> int:
        """Time [ns] of step k's kernel call on its recorded inputs (the same mode, checked)."""
        fw0, iw0, feeds = kernel_inputs[k]
        kernel_fw[:] = fw0
        kernel_iw[:] = iw0
        fed = iter(feeds).__next__
        t0 = CLOCK()
        for _ in search(kernel_fw, kernel_iw):
            kernel_next[:] = fed()
        t1 = CLOCK()
        if 1 + int(kernel_iw[kernel_iw[I_RESULT]]) != modes["compiled"][k]:
            raise RuntimeError("the replayed kernel differs from the recorded step")
        return t1 - t0

    floor_step = _floor(replayed, replay_predictor, scenario.dt_s, chain.n)
    predictions = [sum(isinstance(o, ArmState) for o in c) for c in recorded["compiled"]]
    floor = np.empty(steps)

    def replay_floor(k: int) -> int:
        """Time [ns] of step k's floor (the recorded calls, checked, and the stores)."""
        feed.next = iter(recorded["compiled"][k]).__next__
        t0 = CLOCK()
        floor_step(states[k], predictions[k])
        t1 = CLOCK()
        _exhausted(feed)
        return t1 - t0

    probe_fw, probe_iw = kernel_inputs[0][0], kernel_inputs[0][1]

    def replay_empty(k: int) -> int:
        """Time [ns] of an empty compiled call on the workspaces (step ``k`` unused)."""
        t0 = CLOCK()
        _empty(probe_fw, probe_iw)
        return CLOCK() - t0

    def back_to_back(replay: Callable[[int], int]) -> FloatArray:
        """``replay`` of every step in a row, the timed steps' times [ns]."""
        out = np.empty(steps)
        for k in range(len(sequence)):
            elapsed = replay(k)
            if k >= WARMUP:
                out[k - WARMUP] = elapsed
        return out

    total = {b: np.empty(steps) for b in backends}
    own = {b: np.empty(steps) for b in backends}
    clock = CLOCK
    compute = ArmState.compute
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for k, q in enumerate(sequence):
            for backend in backends:
                outputs = recorded[backend][k]
                t0 = clock()
                out = real[backend].step(compute(chain, q))
                t1 = clock()
                feed.next = iter(outputs).__next__
                t2 = clock()
                replay = stubs[backend].step(states[k])
                t3 = clock()
                if out.mode != modes[backend][k] or replay.mode != out.mode:
                    raise RuntimeError("the timed step differs from the recorded one")
                if k >= WARMUP:
                    total[backend][k - WARMUP] = t1 - t0
                    own[backend][k - WARMUP] = t3 - t2
            # the compiled mode selection and solves alone, on this step's recorded inputs
            elapsed = replay_kernel(k)
            if k >= WARMUP:
                kernel[k - WARMUP] = elapsed
            # the floor: the same calls into the stubs, their outputs stored, nothing else
            elapsed = replay_floor(k)
            if k >= WARMUP:
                floor[k - WARMUP] = elapsed
        # entering compiled code at all: an empty numba call on the workspaces, right after
        # the user's step (its state and tasks), and back to back
        empty_call = np.empty(steps)
        for k, q in enumerate(sequence):
            real["compiled"].step(compute(chain, q))
            elapsed = replay_empty(k)
            if k >= WARMUP:
                empty_call[k - WARMUP] = elapsed
        empty_warm = back_to_back(replay_empty)
        # the same stub steps back to back (warm caches: no user code between them)
        warm = np.empty(steps)
        stub = stubs["compiled"]
        stub.reset()
        for k in range(len(sequence)):
            feed.next = iter(recorded["compiled"][k]).__next__
            t0 = clock()
            replay = stub.step(states[k])
            t1 = clock()
            if replay.mode != modes["compiled"][k]:
                raise RuntimeError("the warm replay differs from the recorded step")
            if k >= WARMUP:
                warm[k - WARMUP] = t1 - t0
        # and the kernel alone back to back, and the floor
        kernel_warm = back_to_back(replay_kernel)
        floor_warm = back_to_back(replay_floor)
    finally:
        if was_enabled:
            gc.enable()
    # the stubs' own cost: one stub call, averaged over a loop of them (call + feed)
    probe = replayed[0]
    reps = 20_000
    feed.next = iter([0.0] * reps).__next__
    t0 = clock()
    for _ in range(reps):
        probe.value(states[0])
    stub_call_us = (clock() - t0) / reps / 1000.0
    figures: dict[str, Any] = {}
    for backend, prefix in (("compiled", ""), ("numpy", "reference_")):
        total_us, own_us = total[backend] / 1000.0, own[backend] / 1000.0
        figures[f"{prefix}total_median_us"] = float(np.median(total_us))
        figures[f"{prefix}stack_median_us"] = float(np.median(own_us))
        figures[f"{prefix}tasks_median_us"] = float(np.median(total_us - own_us))
        if not prefix:
            figures["total_p99_us"] = float(np.percentile(total_us, 99))
            figures["stack_p99_us"] = float(np.percentile(own_us, 99))
    kept = recorded["compiled"][WARMUP:]
    figures["user_calls_per_step"] = float(np.mean([len(c) for c in kept]))
    figures["predictions_per_step"] = float(
        np.mean([sum(isinstance(o, ArmState) for o in c) for c in kept])
    )
    figures["stub_call_us"] = stub_call_us
    # the own time without the stubs' calls (their count times one call's cost)
    figures["stack_net_median_us"] = figures["stack_median_us"] - (
        figures["user_calls_per_step"] * stub_call_us
    )
    figures["stack_warm_median_us"] = float(np.median(warm / 1000.0))
    figures["kernel_median_us"] = float(np.median(kernel / 1000.0))
    figures["kernel_p99_us"] = float(np.percentile(kernel / 1000.0, 99))
    figures["kernel_warm_median_us"] = float(np.median(kernel_warm / 1000.0))
    figures["floor_median_us"] = float(np.median(floor / 1000.0))
    figures["floor_net_median_us"] = figures["floor_median_us"] - (
        figures["user_calls_per_step"] * stub_call_us
    )
    figures["floor_warm_median_us"] = float(np.median(floor_warm / 1000.0))
    figures["empty_call_median_us"] = float(np.median(empty_call / 1000.0))
    figures["empty_call_warm_median_us"] = float(np.median(empty_warm / 1000.0))
    figures["frozen_steps"] = int(sum(m != 1 for m in modes["compiled"][WARMUP:]))
    figures["tasks"] = len(levels)
    return figures


@numba.njit(cache=True, nogil=True)
def _empty(fw: FloatArray, iw: Any) -> int:  # pragma: no cover - compiled
    """An empty compiled call on the two workspaces (``empty_call_*``)."""
    return 0


def _exhausted(feed: _Feed) -> None:
    """The floor step made exactly the recorded calls (every output handed out, no more)."""
    try:
        feed.next()
    except StopIteration:
        return
    raise RuntimeError("the floor step made fewer calls than the recorded step")


def _floor(
    tasks: Sequence[EqualityTask[ArmState] | SetBasedTask[ArmState]],
    predictor: Callable[[ArmState, FloatArray, float], ArmState],
    dt_s: float,
    n: int,
) -> Callable[[ArmState, int], None]:
    """The least Python a step of this contract costs (``floor_*``): the calls into the
    tasks and the predictor in the compiled step's order, each output stored into a
    preallocated array (set-based Jacobian rows and values, equality Jacobians and errors,
    predicted values), and nothing else: no shape checks, no mode selection, no record."""
    sets = [t for t in tasks if isinstance(t, SetBasedTask)]
    equality = [t for t in tasks if isinstance(t, EqualityTask)]
    block, values, nxt = np.zeros((len(sets), n)), np.zeros(len(sets)), np.zeros(len(sets))
    eq_out = [(t, np.zeros((t.dim, n)), np.zeros(t.dim)) for t in equality]
    at = np.zeros(n)

    def step(state: ArmState, n_predictions: int) -> None:
        for k, task in enumerate(sets):
            block[k] = task.jacobian(state)
            values[k] = task.value(state)
        for eq, rows, err in eq_out:
            err[...] = eq.error(state)
            rows[...] = eq.jacobian(state)
        for _ in range(n_predictions):
            ahead = predictor(state, at, dt_s)
            for k, task in enumerate(sets):
                nxt[k] = task.value(ahead)

    return step


def _next_region(fw: FloatArray, iw: Any) -> FloatArray:
    """The view of the float workspace that receives the predicted task values."""
    at = int(iw[O_NEXT])
    out: FloatArray = fw[at : at + int(iw[I_SETS])]
    return out


def _kernel_inputs(
    stack: TaskStack[ArmState],
    states: Sequence[ArmState],
    recorded: Sequence[Sequence[Any]],
    feed: _Feed,
) -> list[tuple[FloatArray, Any, list[FloatArray]]]:
    """One untimed pass of the compiled stub stack that records, per step, the two
    workspaces as :func:`~setbased.core._compiled.search` receives them (the tasks'
    outputs written in) and the predicted values it is fed at each of its yields."""
    stack.reset()
    feed.next = iter(recorded[0]).__next__
    stack.step(states[0])  # builds the compiled workspace
    compiled = stack._compiled
    if not compiled:
        raise RuntimeError("the core benchmark's stack has no compiled path")
    inputs: list[tuple[FloatArray, Any, list[FloatArray]]] = []

    def recording(fw: FloatArray, iw: Any) -> Any:
        fed: list[FloatArray] = []
        inputs.append((fw.copy(), iw.copy(), fed))
        nxt = _next_region(fw, iw)
        for request in search(fw, iw):
            yield request
            fed.append(nxt.copy())

    compiled._search = recording
    try:
        stack.reset()
        for state, outputs in zip(states, recorded):
            feed.next = iter(outputs).__next__
            stack.step(state)
    finally:
        del compiled._search
    stack.reset()
    return inputs


def _closed_loop(levels: Levels, scenario: ArmScenario, steps: int) -> FloatArray:
    """Configurations of the closed loop q+ = q + dt q_dot of ``levels`` from the
    ur5-column start."""
    chain = build_controller(scenario, backend="reference").chain
    stack = _make(levels, scenario, chain.n, ArmPredictor(chain), "compiled")
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    out = np.empty((steps, chain.n))
    for k in range(steps):
        out[k] = q
        q = q + scenario.dt_s * stack.step(ArmState.compute(chain, q)).q_dot
    return out


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Time the general TaskStack on the UR5 column stack and on the 8-task stack.

    Returns:
        ``total_median_us`` (one step, forward kinematics included), ``tasks_median_us``
        (the state and the tasks' and predictor's calls of that step), ``stack_median_us``
        (the difference: the stack's own work), the same with ``reference_`` for the numpy
        path, and with ``eight_`` for the 8-task stack; ``predictions_per_step`` (mean),
        ``steps``.
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the core benchmark has one robot")
    n_steps = DEFAULT_STEPS if steps is None else int(steps)
    if n_steps < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    scenario = read_scenario("ur5-column", ArmScenario)
    controller = build_controller(scenario, backend="reference")
    levels = controller.stack.levels
    two = _time_stack(levels, scenario, simulate(scenario).q_des, n_steps)
    eight_levels = eight_task_levels(levels)
    loop = _closed_loop(eight_levels, scenario, round(scenario.duration_s / scenario.dt_s))
    eight = _time_stack(eight_levels, scenario, loop, n_steps)
    out: dict[str, Any] = {
        "target": "core",
        "backend": "compiled (numba TaskStack, the default)",
        "median_us": two["total_median_us"],
        **two,
    }
    out.update({f"eight_{key}": value for key, value in eight.items()})
    out.update(
        steps=n_steps,
        joints=controller.chain.n,
        target_stack_median_us=10.0,
        own_time="the step with the tasks replaced by stubs returning their recorded outputs",
        python=platform.python_version(),
    )
    return out
