"""Closed loop of N unicycles under Algorithms 4-5, as the Robotarium runs it.

Each step, exactly as a Robotarium script: measure the poses, run the vectorised controller
(:class:`setbased.multiagent.kernel.SwarmController`), map (x_dot, y_dot) to (v, omega) with
``si_to_uni``, then integrate with per-wheel clipping
(:func:`setbased.platforms.unicycle.integrate`). All series are preallocated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.multiagent.judge import RobotariumVerdict, judge_run
from setbased.multiagent.kernel import PATH_FOLLOWING, SwarmController, neighbour_pairs
from setbased.multiagent.setup import Setup, build
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.sim.metrics import count_mode_switches

__all__ = [
    "MultiAgentResult",
    "check",
    "compute_metrics",
    "robotarium_verdict",
    "save_series",
    "simulate",
    "simulate_setup",
]

#: Below this many agents every pair distance is recorded (for Fig. 17/19-style plots).
ALL_PAIRS_MAX_AGENTS = 40


@dataclass(frozen=True)
class MultiAgentResult:
    """A recorded multi-agent run (T steps, N agents).

    Attributes:
        setup: The built scenario.
        t_s: Time of each pose [s], (T + 1,).
        poses: Poses, (T + 1, 3, N); poses[k] is what step k measured.
        dxi: Desired (x_dot, y_dot) [m/s], (T, 2, N).
        commands: Unclipped (v [m/s], omega [rad/s]) sent, (T, 2, N).
        active: Active obstacle per agent or -1 (path following), (T, N).
        lam: lambda per agent, (T, N).
        n_engaged: Engaged obstacles per agent, (T, N).
        cross_track_m: y_e [m], (T, N).
        arrived: Agents that reached their goal, (T, N).
        min_pair_distance_m: Smallest pair distance at each pose [m], (T + 1,).
        pair_distance_m: Every pair distance (pairs in ``pairs`` order), (T + 1, P), or
            shape (T + 1, 0) above ``ALL_PAIRS_MAX_AGENTS`` agents.
        pairs: (i, j) of each column of ``pair_distance_m``, shape (P, 2).
        sweeps: Fixed-point sweeps per step, (T,).
    """

    setup: Setup
    t_s: FloatArray
    poses: FloatArray
    dxi: FloatArray
    commands: FloatArray
    active: NDArray[np.int64]
    lam: NDArray[np.int8]
    n_engaged: NDArray[np.int32]
    cross_track_m: FloatArray
    arrived: NDArray[np.bool_]
    min_pair_distance_m: FloatArray
    pair_distance_m: FloatArray
    pairs: NDArray[np.int64]
    sweeps: NDArray[np.int32]


def check(scenario: UnicycleScenario) -> None:
    """The checks :func:`simulate` makes before its first step, without simulating.

    Builds the setup (:func:`setbased.multiagent.setup.build`): N >= 1, R_m > R_s, u_des
    within the robot's top speed, valid paths, theta0 on each path, start separations of at
    least R_s, the Robotarium's robot limit. Used by ``setbased validate`` through
    :func:`setbased.sim.runner.check_scenario`.

    Raises:
        InvalidParameterError: see :func:`~setbased.multiagent.setup.build`.
        UnsafeStartError: two agents start closer than R_s.
    """
    build(scenario)


def simulate(
    scenario: UnicycleScenario, *, progress: Callable[[int, int], None] | None = None
) -> MultiAgentResult:
    """Build and simulate ``scenario`` (see :func:`simulate_setup`)."""
    return simulate_setup(build(scenario), progress=progress)


def _distances(poses: FloatArray, pairs: NDArray[np.int64], reach: float) -> tuple[float, Any]:
    x, y = poses[0], poses[1]
    if pairs.shape[0]:
        d = np.hypot(x[pairs[:, 0]] - x[pairs[:, 1]], y[pairs[:, 0]] - y[pairs[:, 1]])
        return float(d.min()), d
    _, _, d = neighbour_pairs(x, y, reach)
    return (float(d.min()) if d.size else np.inf), None


def simulate_setup(
    setup: Setup, *, progress: Callable[[int, int], None] | None = None
) -> MultiAgentResult:
    """Simulate a built scenario for ``setup.steps`` steps.

    Args:
        setup: From :func:`setbased.multiagent.setup.build`.
        progress: Called as ``progress(done, total)`` every 200 steps.
    """
    steps, n = setup.steps, setup.n_agents
    robot, params = setup.preset.robot, setup.params
    ctrl = SwarmController(setup.path_arrays, params, setup.theta0)
    poses = np.empty((steps + 1, 3, n))
    dxi = np.empty((steps, 2, n))
    commands = np.empty((steps, 2, n))
    active = np.empty((steps, n), dtype=np.int64)
    lam = np.empty((steps, n), dtype=np.int8)
    engaged = np.empty((steps, n), dtype=np.int32)
    cross = np.empty((steps, n))
    arrived = np.empty((steps, n), dtype=bool)
    sweeps = np.empty(steps, dtype=np.int32)
    if n <= ALL_PAIRS_MAX_AGENTS:
        pairs = np.array([(i, j) for i in range(n) for j in range(i)], dtype=np.int64)
    else:
        pairs = np.zeros((0, 2), dtype=np.int64)
    pair_d = np.empty((steps + 1, pairs.shape[0]))
    min_d = np.empty(steps + 1)
    reach = 2.0 * params.mode_radius_m
    poses[0] = setup.poses0
    for k in range(steps):
        pose = poses[k]
        min_d[k], d = _distances(pose, pairs, reach)
        if d is not None:
            pair_d[k] = d
        out = ctrl.step(pose)
        dxi[k] = out.dxi
        commands[k] = si_to_uni(out.dxi, pose, angular_velocity_limit=setup.angular_velocity_limit)
        active[k], lam[k], engaged[k] = out.active, out.lam, out.n_engaged
        cross[k], arrived[k], sweeps[k] = out.cross_track, out.arrived, out.sweeps
        poses[k + 1] = integrate(pose, commands[k], robot)
        if progress is not None and (k + 1) % 200 == 0:
            progress(k + 1, steps)
    min_d[steps], d = _distances(poses[steps], pairs, reach)
    if d is not None:
        pair_d[steps] = d
    if progress is not None:
        progress(steps, steps)
    return MultiAgentResult(
        setup=setup,
        t_s=np.arange(steps + 1, dtype=np.float64) * robot.dt_s,
        poses=poses,
        dxi=dxi,
        commands=commands,
        active=active,
        lam=lam,
        n_engaged=engaged,
        cross_track_m=cross,
        arrived=arrived,
        min_pair_distance_m=min_d,
        pair_distance_m=pair_d,
        pairs=pairs,
        sweeps=sweeps,
    )


def robotarium_verdict(result: MultiAgentResult) -> RobotariumVerdict:
    """The Robotarium's judgement of the run (poses before each step's integration)."""
    s = result.setup
    return judge_run(
        result.poses[:-1], result.commands, s.preset.robot, check_boundary=s.robotarium
    )


def compute_metrics(result: MultiAgentResult) -> dict[str, Any]:
    """Common metrics first, then the multi-agent and Robotarium ones (JSON-ready).

    ``min_clearance_m`` is min over steps and pairs of (distance - R_s) (every pair must avoid
    each other: the lower-priority agent of the pair is responsible); ``safe_set_violations``
    counts steps at which some pair is closer than R_s; ``time_in_avoidance_s`` is summed over
    agents (agent-seconds); ``crosstrack_rms_m`` is per agent over the whole run.
    """
    s = result.setup
    dt = s.preset.robot.dt_s
    steps = result.dxi.shape[0]
    avoiding = result.active != PATH_FOLLOWING
    verdict = robotarium_verdict(result)
    min_d = float(np.min(result.min_pair_distance_m))
    return {
        "scenario": s.name,
        "platform": "unicycle",
        "steps": steps,
        "duration_s": steps * dt,
        "min_clearance_m": min_d - s.params.safe_radius_m,
        "safe_set_violations": int(
            np.count_nonzero(result.min_pair_distance_m < s.params.safe_radius_m)
        ),
        "safe_set_violation_tolerance_m": 0.0,
        "mode_switches": count_mode_switches(result.active),
        "time_in_avoidance_s": float(np.count_nonzero(avoiding) * dt),
        "agents": s.n_agents,
        "preset": s.preset.name,
        "velocities": "planned" if s.params.planned else "measured",
        "min_pair_distance_m": min_d,
        "safe_radius_m": s.params.safe_radius_m,
        "mode_radius_m": s.params.mode_radius_m,
        "crosstrack_rms_m": np.sqrt(np.mean(result.cross_track_m**2, axis=0)).tolist(),
        "time_in_avoidance_per_agent_s": (np.count_nonzero(avoiding, axis=0) * dt).tolist(),
        "arrived": int(np.count_nonzero(result.arrived[-1])),
        "max_sweeps": int(result.sweeps.max()) if steps else 0,
        "robotarium": verdict.as_dict(),
    }


def save_series(result: MultiAgentResult, out_dir: Path) -> list[Path]:
    """Write ``series.npz`` (keys documented in ``docs/multiagent.md``)."""
    s = result.setup
    path = Path(out_dir) / "series.npz"
    np.savez_compressed(
        path,
        t_s=result.t_s,
        poses=result.poses,
        dxi=result.dxi,
        commands=result.commands,
        active=result.active,
        lam=result.lam,
        n_engaged=result.n_engaged,
        cross_track_m=result.cross_track_m,
        arrived=result.arrived,
        min_pair_distance_m=result.min_pair_distance_m,
        pair_distance_m=result.pair_distance_m,
        pairs=result.pairs,
        robot=np.array(s.preset.robot.name),
        robotarium=np.array(s.robotarium),
        safe_radius_m=np.array(s.params.safe_radius_m),
        mode_radius_m=np.array(s.params.mode_radius_m),
    )
    return [path]
