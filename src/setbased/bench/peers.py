"""Peer benchmarks run in the same process as ours, when the peer is installed.

* ``ur5-column``: mink (MuJoCo-based weighted-QP differential IK) on an equivalent UR5 task:
  a frame task on the end effector plus one collision pair (end-effector sphere vs. the
  column), solved with daqp. The UR5 model is built here from the same DH table.
* ``unicycle-crowd``: ORCA (C++ RVO2 through ``pyrvo``) driven as a Python user does: set every
  agent's preferred velocity, then step.

Both are optional (``pip install "setbased[peers]"``); a missing peer is reported, not raised.
"""

from __future__ import annotations

import importlib.util
import math
from typing import Any

import numpy as np

from setbased.arm.dh_mjcf import dh_mjcf
from setbased.bench.timing import TimingStats, measure

__all__ = ["dh_mjcf", "peer_available", "run_peer", "ur5_mjcf"]

# The paper's Table 1 (a_i [m], alpha_i [rad], d_i [m]).
_UR5_DH = (
    (0.0, math.pi / 2, 0.089),
    (-0.425, 0.0, 0.0),
    (-0.392, 0.0, 0.0),
    (0.0, math.pi / 2, 0.109),
    (0.0, -math.pi / 2, 0.095),
    (0.0, 0.0, 0.082),
)


def peer_available(target: str) -> bool:
    """True when the peer library of ``target`` can be imported."""
    names = {"ur5-column": ("mink", "mujoco", "daqp"), "unicycle-crowd": ("pyrvo",)}.get(target, ())
    return bool(names) and all(importlib.util.find_spec(n) is not None for n in names)


def ur5_mjcf() -> str:
    """An MJCF string of the UR5 built from the DH table (standard convention), with the
    column of ``ur5-column`` and an 0.08 m end-effector sphere (see :func:`dh_mjcf`)."""
    return dh_mjcf(
        [(a, alpha, d, 0.0) for a, alpha, d in _UR5_DH],
        world='<geom name="column" type="capsule" fromto="0.52 0 -1 0.52 0 1.3" size="0.02"/>',
        ee='<geom name="ee_geom" type="sphere" size="0.08" mass="0.1"/>',
        name="ur5-dh",
    )


def _figures(peer: str, stats: TimingStats) -> dict[str, Any]:
    return {
        "peer": peer,
        "peer_median_us": stats.median_us,
        "peer_p99_us": stats.p99_us,
        "peer_steps": stats.steps,
    }


def _mink_ur5(steps: int) -> dict[str, Any]:
    import mink
    import mujoco

    model = mujoco.MjModel.from_xml_string(ur5_mjcf())
    q0 = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    configuration = mink.Configuration(model, q0.copy())
    task = mink.FrameTask("ee_site", "site", position_cost=1.0, orientation_cost=0.5)
    rotation = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    target = mink.SE3.from_rotation_and_translation(
        mink.SO3.from_matrix(rotation), np.array([0.55, 0.40, 0.30])
    )
    task.set_target(target)
    limits = [
        mink.ConfigurationLimit(model),
        mink.CollisionAvoidanceLimit(
            model,
            geom_pairs=[(["ee_geom"], ["column"])],
            minimum_distance_from_collisions=0.0,
            collision_detection_distance=0.2,
        ),
    ]
    dt = 1.0 / 125.0

    def step(_k: int) -> None:
        velocity = mink.solve_ik(configuration, [task], dt, "daqp", damping=1e-3, limits=limits)
        configuration.integrate_inplace(velocity, dt)

    return _figures(
        "mink 1.3 (frame task + 1 collision pair, daqp)", measure(step, steps=steps, warmup=20)
    )


def _orca_swarm(agents: int, steps: int) -> dict[str, Any]:
    import pyrvo

    sim = pyrvo.RVOSimulator()
    sim.set_time_step(0.033)
    # neighbor_dist, max_neighbors, time_horizon, time_horizon_obst, radius, max_speed
    sim.set_agent_defaults(1.0, 10, 2.0, 2.0, 0.1, 0.2)
    side = math.ceil(math.sqrt(agents))
    spacing = 0.4
    goals = []
    for i in range(agents):
        x = (i % side) * spacing
        y = (i // side) * spacing
        sim.add_agent((x, y))
        goals.append((side * spacing - x, side * spacing - y))

    def step(_k: int) -> None:
        for i, (gx, gy) in enumerate(goals):
            p = sim.get_agent_position(i)
            dx, dy = gx - p.x, gy - p.y
            norm = math.hypot(dx, dy)
            scale = 0.2 / norm if norm > 0.2 else 1.0
            sim.set_agent_pref_velocity(i, (dx * scale, dy * scale))
        sim.do_step()

    return _figures(
        "ORCA (RVO2 C++ via pyrvo; Python sets preferred velocities, then steps)",
        measure(step, steps=steps, warmup=5),
    )


def run_peer(target: str, *, steps: int, agents: int | None = None) -> dict[str, Any]:
    """Time the peer of ``target``; ``{"peer": None, "peer_note": ...}`` when not installed."""
    if not peer_available(target):
        return {"peer": None, "peer_note": f"no peer installed for {target} (setbased[peers])"}
    if target == "ur5-column":
        return _mink_ur5(steps)
    return _orca_swarm(agents or 1000, steps)
