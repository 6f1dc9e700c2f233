"""``setbased bench unicycle-crowd``: one whole vectorised controller step for N agents.

The closed loop of the ``swarm-crossing`` scenario in its dense variant (four streams, lanes
0.65 m apart, today's constants, planned velocities) is run for ``warmup`` untimed steps so that the
streams are interacting, then each controller step (:meth:`FleetKernel.step`: path
projection, LOS, grid neighbour search, Algorithms 4-5 with the priority sweeps) is timed on
its own; the integration between steps is not timed. The peer is ORCA (C++ RVO2 via
pyrvo): about 5 ms per step for 1000 agents as a Python user drives it, 1.4 ms for its C++
core alone (reported figures, not measured here). `setbased bench unicycle-crowd --peer` times
ORCA in the same run when pyrvo is installed (an optional extra, see :mod:`setbased.bench.peers`).
"""

from __future__ import annotations

import dataclasses
import gc
import importlib.util
import math
import time
from typing import Any

import numpy as np

from setbased.bench.timing import TimingStats
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.scenarios.base import read_scenario
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.unicycle.kernel import (
    ControllerParams,
    FleetKernel,
    PathArrays,
    neighbour_pairs,
)
from setbased.unicycle.setup import build

__all__ = [
    "CROWD_NEIGHBOURS",
    "DENSE",
    "DENSE_STEPS",
    "GOAL_1000_US",
    "PEER_ORCA_1000_US",
    "crowd",
    "dense_crowd",
    "run",
]

#: Closed-loop steps of the dense-crowd comparison (the first tenth untimed).
DENSE_STEPS = 300

#: Mean number of agents within R_m of each agent in the crowd measurement.
CROWD_NEIGHBOURS = 3.0

#: The benchmark's dense variant of swarm-crossing: four streams, lanes 0.65 m apart.
DENSE: dict[str, object] = {"streams": 4, "spacing_m": 0.65, "gap_m": 0.3}

#: Goal for N = 1000 [us per step] and the C++ core of the peer we aim for.
GOAL_1000_US = 5000.0
PEER_ORCA_1000_US = 1400.0


def run(
    *, steps: int | None = None, agents: int | None = None, warmup: int = 150
) -> dict[str, Any]:
    """Time ``steps`` controller steps of swarm-crossing with ``agents`` agents.

    Args:
        steps: Timed steps (default 200).
        agents: N (default 1000).
        warmup: Untimed closed-loop steps first (the streams start to interact).

    Returns:
        ``median_us``, ``p99_us``, ``mean_us``, ``min_us``, ``steps``, ``agents``, plus the
        average number of engaged pairs and of avoiding agents per timed step.
    """
    n = 1000 if agents is None else int(agents)
    timed = 200 if steps is None else int(steps)
    if n < 1:
        raise InvalidParameterError("agents", agents, "must be at least 1")
    if timed < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    base = read_scenario("swarm-crossing", UnicycleScenario)
    if base.generator is None:  # pragma: no cover - the built-in file has one
        raise RuntimeError("the built-in swarm-crossing scenario lost its [generator]")
    scenario = base.model_copy(
        update={"generator": base.generator.model_copy(update=DENSE | {"agents": n})}
    )
    setup = build(scenario)
    ctrl = FleetKernel(setup.path_arrays, setup.params, setup.theta0)
    robot, limit = setup.preset.robot, setup.angular_velocity_limit
    poses = setup.poses0.copy()
    samples = np.empty(timed)
    engaged = 0
    avoiding = 0
    clock = time.perf_counter_ns
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for k in range(warmup + timed):
            t0 = clock()
            out = ctrl.step(poses)
            t1 = clock()
            if k >= warmup:
                samples[k - warmup] = t1 - t0
                engaged += int(out.n_engaged.sum())
                avoiding += int(np.count_nonzero(out.active >= 0))
            poses = integrate(poses, si_to_uni(out.dxi, poses, angular_velocity_limit=limit), robot)
    finally:
        if was_enabled:
            gc.enable()
    us = samples / 1000.0
    stats = TimingStats(
        median_us=float(np.median(us)),
        p99_us=float(np.percentile(us, 99)),
        mean_us=float(np.mean(us)),
        min_us=float(np.min(us)),
        steps=timed,
    )
    out_dict = stats.as_dict()
    out_dict.update(
        agents=n,
        engaged_pairs_per_step=engaged / timed,
        avoiding_agents_per_step=avoiding / timed,
        velocities="planned" if setup.params.planned else "measured",
        goal_1000_us=GOAL_1000_US,
        peer_orca_cpp_1000_us=PEER_ORCA_1000_US,
    )
    crowd_steps = max(5, min(timed, 20))
    for planned in (True, False):
        figures = crowd(n, setup.params, planned=planned, steps=crowd_steps)
        tag = "planned" if planned else "measured"
        out_dict[f"crowd_{tag}_median_us"] = figures["median_us"]
        out_dict[f"crowd_{tag}_p99_us"] = figures["p99_us"]
        if planned:
            out_dict["crowd_engaged_pairs_per_step"] = figures["engaged_pairs_per_step"]
            out_dict["crowd_max_sweeps"] = figures["max_sweeps"]
    out_dict["crowd_steps"] = crowd_steps
    for key, value in dense_crowd(n, steps=max(30, min(DENSE_STEPS, 10 * timed))).items():
        out_dict[f"dense_{key}"] = value
    return out_dict


def _min_distance(x: np.ndarray, y: np.ndarray, reach: float) -> float:
    _, _, d = neighbour_pairs(x, y, reach)
    return float(d.min()) if d.size else math.inf


def dense_crowd(
    n: int, *, steps: int = DENSE_STEPS, seed: int = 0, peer: bool = True
) -> dict[str, Any]:
    """The crowd extension and ORCA on the same dense open-plane crowd, in the same run.

    The crowd is :func:`setbased.unicycle.crowds.dense_open_crowd` (``default_rng(seed)``,
    on average three other agents within R_m, straight 3 m paths in random directions,
    today's constants, measured velocities, crowd extension on). Both run ``steps`` closed-loop
    steps from the same starts; the first tenth is untimed. Timed: our
    :meth:`FleetController.step` (kernel plus ``si_to_uni``) against ORCA's step as a Python
    user drives it (set each agent's preferred velocity towards its goal at u_des, then
    ``do_step``), ORCA with radius R_s / 2 (pair distance R_s), max speed u_des,
    time horizon 2 s, neighbour distance 2 (R_s / 2 + u_des 2 s) + margin = 0.6 m, 10
    neighbours. Untimed: the smallest pair distance over every step (both), the agents within
    3 cm of their goal at the end.

    Returns:
        ``median_us``, ``p99_us``, ``min_pair_distance_m``, ``violation_steps`` (steps with a
        pair closer than R_s), ``arrived``, and the same with a ``peer_`` prefix when pyrvo is
        installed and ``peer`` (else ``peer`` = None), plus ``agents``, ``steps``,
        ``safe_radius_m``.
    """
    from setbased.contract import FleetObservation
    from setbased.unicycle.controller import FleetController
    from setbased.unicycle.crowds import dense_open_crowd

    scenario, _ = dense_open_crowd(np.random.default_rng(seed), n_agents=n)
    setup = build(scenario)
    ctrl = FleetController(
        setup.path_arrays,
        setup.params,
        setup.theta0,
        angular_velocity_limit_radps=setup.angular_velocity_limit,
    )
    robot, r_s, dt = setup.preset.robot, setup.params.safe_radius_m, setup.preset.robot.dt_s
    warm = steps // 10
    poses = setup.poses0.T.copy()
    samples = np.empty(steps - warm)
    closest, bad = math.inf, 0
    clock = time.perf_counter_ns
    for k in range(steps):
        t0 = clock()
        command, _ = ctrl.step(FleetObservation(t_s=k * dt, poses=poses))
        t1 = clock()
        if k >= warm:
            samples[k - warm] = t1 - t0
        cmd = np.stack((command.v_mps, command.omega_radps))
        poses = integrate(poses.T, cmd, robot).T
        d = _min_distance(poses[:, 0], poses[:, 1], 2.0 * r_s)
        closest, bad = min(closest, d), bad + int(d < r_s)
    goals = np.stack(setup.path_arrays.points(setup.path_arrays.theta_end)[:2])
    out: dict[str, Any] = {
        "agents": n,
        "steps": steps,
        "safe_radius_m": r_s,
        "median_us": float(np.median(samples) / 1000.0),
        "p99_us": float(np.percentile(samples, 99) / 1000.0),
        "min_pair_distance_m": closest,
        "violation_steps": bad,
        "arrived": int(np.count_nonzero(np.hypot(*(poses[:, :2].T - goals)) <= 0.03)),
    }
    if not peer or importlib.util.find_spec("pyrvo") is None:
        out["peer"] = None
        return out
    import pyrvo

    sim = pyrvo.RVOSimulator()
    sim.set_time_step(dt)
    u = setup.params.speed_mps
    sim.set_agent_defaults(0.6, 10, 2.0, 2.0, 0.5 * r_s, u)
    for k in range(n):
        sim.add_agent((float(setup.poses0[0, k]), float(setup.poses0[1, k])))
    targets = [(float(goals[0, k]), float(goals[1, k])) for k in range(n)]
    xy = np.empty((2, n))
    closest, bad = math.inf, 0
    for k in range(steps):
        t0 = clock()
        for i, (gx, gy) in enumerate(targets):
            p = sim.get_agent_position(i)
            dx, dy = gx - p.x, gy - p.y
            norm = math.hypot(dx, dy)
            scale = u / norm if norm > u else 1.0
            sim.set_agent_pref_velocity(i, (dx * scale, dy * scale))
        sim.do_step()
        t1 = clock()
        if k >= warm:
            samples[k - warm] = t1 - t0
        for i in range(n):
            p = sim.get_agent_position(i)
            xy[0, i], xy[1, i] = p.x, p.y
        d = _min_distance(xy[0], xy[1], 2.0 * r_s)
        closest, bad = min(closest, d), bad + int(d < r_s)
    out.update(
        peer="ORCA (RVO2 C++ via pyrvo), same crowd",
        peer_median_us=float(np.median(samples) / 1000.0),
        peer_p99_us=float(np.percentile(samples, 99) / 1000.0),
        peer_min_pair_distance_m=closest,
        peer_violation_steps=bad,
        peer_arrived=int(np.count_nonzero(np.hypot(*(xy - goals)) <= 0.03)),
    )
    return out


def crowd(
    n: int, params: ControllerParams, *, planned: bool, steps: int, seed: int = 0
) -> dict[str, float]:
    """The worst case for the engaged sets: a uniform random crowd on crossing straight lines.

    N agents are placed uniformly at random (seeded) at a density giving on average
    :data:`CROWD_NEIGHBOURS` other agents within R_m, each on a straight path in a random
    direction, so most agents are engaged from the first step and long priority chains form.
    Each controller step is timed (the integration between steps is not).

    Args:
        n: Number of agents.
        params: Guidance constants (``planned`` is overridden).
        planned: Use this step's planned velocities (sequential priority sweeps) or measured.
        steps: Timed steps.
        seed: Generator seed.

    Returns:
        ``median_us``, ``p99_us``, ``engaged_pairs_per_step``, ``max_sweeps``.
    """
    rng = np.random.default_rng(seed)
    p = dataclasses.replace(params, planned=planned)
    side = math.sqrt(n * math.pi * p.mode_radius_m**2 / CROWD_NEIGHBOURS)
    x, y = rng.uniform(0.0, side, size=(2, n))
    heading = rng.uniform(-math.pi, math.pi, size=n)
    zeros = np.zeros(n)
    paths = PathArrays(
        amp_x=zeros,
        omega_x=zeros,
        x0=x,
        a=np.cos(heading),
        amp_y=zeros,
        omega_y=zeros,
        y0=y,
        b=np.sin(heading),
        theta_end=np.full(n, 1e9),
    )
    ctrl = FleetKernel(paths, p, zeros.copy())
    poses = np.stack((x, y, heading))
    samples = np.empty(steps)
    engaged = 0
    max_sweeps = 0
    for k in range(steps):
        t0 = time.perf_counter_ns()
        out = ctrl.step(poses)
        samples[k] = time.perf_counter_ns() - t0
        engaged += int(out.n_engaged.sum())
        max_sweeps = max(max_sweeps, out.sweeps)
        poses = poses + p.dt_s * np.stack((out.dxi[0], out.dxi[1], zeros))
        poses[2] = np.arctan2(out.dxi[1], out.dxi[0])
    us = samples / 1000.0
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "engaged_pairs_per_step": engaged / steps,
        "max_sweeps": float(max_sweeps),
    }
