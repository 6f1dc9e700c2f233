"""What a run will cost, estimated from a validated scenario before any work is done.

A scenario the run cannot do (tens of GiB of preallocated series, hours of stepping) is
rejected at validation (``setbased validate``, ``load_scenario``, the pre-run check of
``setbased run``) with a message naming the field that drives the cost, instead of failing
to allocate or running for minutes. The estimate is::

    memory = steps x recorded floats per step x 8 bytes
    time   = steps x (per-step cost + per-agent cost x N + per-pair cost x engaged pairs)

with per-step costs measured with ``setbased run`` on the development machine (reference
backends, one process; ``setbased bench`` measures the real figures of a machine). The
estimate is rough (within a factor of 2 of the measured time on the built-ins): it only has to
separate a run of seconds from one of many minutes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from setbased.errors import ScenarioError

__all__ = [
    "MEMORY_BUDGET_BYTES",
    "TIME_BUDGET_S",
    "RunCost",
    "check_budget",
    "estimate_cost",
]

#: Largest recorded series of one run: 2 GiB (every series is preallocated in memory, and a
#: run also writes them to ``series.npz``).
MEMORY_BUDGET_BYTES = 2 * 1024**3
#: Longest estimated run [s]: ``setbased run`` is interactive; two minutes of stepping is a
#: campaign, which is the place for longer work (split it into runs).
TIME_BUDGET_S = 120.0

#: Arm, measured: ur5-column (one column) 3750 steps in 1.3 s -> about 0.2 ms per step plus
#: 0.15 ms per set-based task (obstacle or joint limit) on the reference backend.
_ARM_STEP_S, _ARM_TASK_S = 2.0e-4, 1.5e-4
#: Vessel, measured: gunnerus-head-on (one target) 15 001 steps in 0.5 s.
_VESSEL_STEP_S, _VESSEL_OBSTACLE_S = 3.0e-5, 1.0e-5
#: Unicycles, measured: robotarium-straight-4 0.68 ms per step (4 agents), swarm-crossing
#: 0.7 ms per step (100 agents), swarm-crossing with every pair engaged (R_m = 10 km)
#: 17 ms per step (4950 pairs).
_FLEET_STEP_S, _FLEET_AGENT_S, _FLEET_PAIR_S = 6.0e-4, 5.0e-6, 3.5e-6
#: Unicycle recorder: per agent and step pose (3), command (2), desired velocity (2),
#: cross-track error, mode, lambda, engaged count, arrival (about 10 floats); the pairwise
#: distances are recorded too up to this many agents (setbased.sim.unicycle).
_FLEET_FLOATS_PER_AGENT, _FLEET_ALL_PAIRS_MAX = 10, 40


@dataclass(frozen=True)
class RunCost:
    """Estimated cost of one run.

    Attributes:
        steps: Control steps.
        agents: Simulated robots (1 for the arm and the own ship).
        memory_bytes: Recorded series [bytes].
        time_s: Stepping time [s] (one core, reference backend).
        driver: The field that drives the cost (named in the error message).
    """

    steps: int
    agents: int
    memory_bytes: float
    time_s: float
    driver: str


def estimate_cost(scenario: Any) -> RunCost | None:
    """Estimate the cost of ``scenario``; None for a platform without an estimate."""
    platform = getattr(scenario, "platform", None)
    if platform == "arm" and hasattr(scenario, "model"):
        return _arm_model(scenario)
    if platform == "arm":
        return _arm(scenario)
    if platform == "vessel":
        return _vessel(scenario)
    if platform == "unicycle":
        return _fleet(scenario)
    return None


def check_budget(scenario: Any, *, source: str) -> None:
    """Reject a scenario whose run exceeds :data:`MEMORY_BUDGET_BYTES` or :data:`TIME_BUDGET_S`.

    Raises:
        ScenarioError: naming the field that drives the cost and both estimates.
    """
    cost = estimate_cost(scenario)
    if cost is None:
        return
    if cost.memory_bytes > MEMORY_BUDGET_BYTES or cost.time_s > TIME_BUDGET_S:
        raise ScenarioError(
            source,
            cost.driver,
            f"the run is too large: {cost.steps} steps x {cost.agents} agent(s) would record "
            f"{cost.memory_bytes / 1024**3:.3g} GiB and take about {cost.time_s:.3g} s "
            f"(budget {MEMORY_BUDGET_BYTES / 1024**3:g} GiB, {TIME_BUDGET_S:g} s)",
        )


def _arm(s: Any) -> RunCost:
    steps = int(s.steps)
    joints = len(s.robot.dh.a_m) if getattr(s.robot, "dh", None) is not None else 6
    obstacles = len(s.obstacles)
    limits = len(s.joint_limits.joints) if getattr(s, "joint_limits", None) is not None else 0
    tasks = obstacles + limits
    # q, q_des, q_dot, frames (3 per link), end effector, errors; value/rate/frozen per task.
    floats = 6 * joints + 4 * tasks + 3 * obstacles + 20
    time_s = steps * (_ARM_STEP_S + _ARM_TASK_S * tasks)
    return RunCost(steps, 1, 8.0 * steps * floats, time_s, "duration_s")


#: One step of a model-file arm, per (robot geom, obstacle geom) pair [s]: a conservative
#: reading of ``setbased bench arm-model`` (about 240 us for 17 to 200 pairs, broad phase on).
_MODEL_ARM_STEP_S = 1e-3
_MODEL_ARM_PAIR_S = 2e-5


def _arm_model(s: Any) -> RunCost:
    steps = int(s.steps)
    joints = len(s.model.start_q_rad)
    # every robot geom of a 7-DOF arm (about 16) against every obstacle, plus the self pairs
    pairs = 16 * (len(s.model.obstacles) + len(s.model.obstacle_geoms)) + len(
        s.model.self_collision
    )
    floats = 6 * joints + 3 * pairs + 4 * int(s.control.slots) + 20
    time_s = steps * (_MODEL_ARM_STEP_S + _MODEL_ARM_PAIR_S * pairs)
    return RunCost(steps, 1, 8.0 * steps * floats, time_s, "duration_s")


def _vessel(s: Any) -> RunCost:
    steps = math.ceil(s.duration_s / s.dt_s)
    obstacles = len(s.islands) + len(s.targets)
    floats = 25 + 3 * obstacles  # the record's columns plus obstacle position and range
    time_s = steps * (_VESSEL_STEP_S + _VESSEL_OBSTACLE_S * obstacles)
    return RunCost(steps, 1, 8.0 * steps * floats, time_s, "duration_s")


def _fleet(s: Any) -> RunCost:
    from setbased.unicycle.presets import PRESETS

    preset = PRESETS[s.preset]
    steps = max(1, round(s.duration_s / preset.robot.dt_s))
    gen = s.generator
    n = int(gen.agents) if gen is not None else len(s.agents)
    mode_radius = s.controller.mode_radius_m or preset.params.mode_radius_m
    pairs = _engaged_pairs(s, n, mode_radius)
    floats = _FLEET_FLOATS_PER_AGENT * n + (n * (n - 1) // 2 if n <= _FLEET_ALL_PAIRS_MAX else 0)
    time_s = steps * (_FLEET_STEP_S + _FLEET_AGENT_S * n + _FLEET_PAIR_S * pairs)
    memory = 8.0 * steps * floats
    if gen is not None and n > 1000:
        driver = "generator.agents"
    elif _FLEET_PAIR_S * pairs > _FLEET_STEP_S + _FLEET_AGENT_S * n:
        driver = "controller.mode_radius_m"
    else:
        driver = "duration_s"
    return RunCost(steps, n, memory, time_s, driver)


def _engaged_pairs(s: Any, n: int, mode_radius_m: float) -> float:
    """Pairs closer than R_m if the agents spread evenly over their paths' bounding box."""
    if n < 2:
        return 0.0
    xs: list[float] = []
    ys: list[float] = []
    for agent in s.agents:
        path = agent.path
        for key in ("start_m", "end_m"):
            point = getattr(path, key, None)
            if point is not None:
                xs.append(float(point[0]))
                ys.append(float(point[1]))
    gen = s.generator
    if gen is not None:  # the generator places agents on a circle or in lanes about the origin
        half = gen.radius_m if gen.kind == "antipodal" else 0.5 * gen.spacing_m * n
        xs += [-half, half]
        ys += [-half, half]
    if not xs:
        return 0.5 * n * (n - 1)
    area = max((max(xs) - min(xs)) * (max(ys) - min(ys)), math.pi * mode_radius_m**2, 1e-12)
    neighbours = min(n - 1.0, n * math.pi * mode_radius_m**2 / area)
    return 0.5 * n * neighbours
