"""The straightforward per-agent controller: Algorithm 4 of :mod:`setbased.mobile`, agent by agent.

This is the readable specification the vectorised :class:`~setbased.multiagent.kernel.
SwarmController` is tested against: a Python loop over the agents in priority order, each
calling the scalar :func:`setbased.mobile.algorithms.algorithm4` with the list of the
higher-priority agents as its obstacles (Algorithm 4, line 2), followed by the lower-priority
agents that have arrived and stopped (every moving agent avoids those). With ``planned`` velocities
agent i sees the velocities that agents 0 .. i-1 planned earlier in the same loop, which is
what the paper's text describes; with measured velocities it sees pose differences.
It costs O(N^2) per step and is meant for tests and small N.
"""

from __future__ import annotations

import math

import numpy as np

from setbased._validation import FloatArray
from setbased.mobile.algorithms import GuidanceMemory, GuidanceParams, Mode, algorithm4
from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.los import los_guidance
from setbased.mobile.paths import Path
from setbased.multiagent.kernel import PATH_FOLLOWING, ControllerParams, StepOutput

__all__ = ["ReferenceController"]


class ReferenceController:
    """Per-agent Algorithms 4-5 (same interface as the vectorised controller).

    Args:
        paths: The N paths (library objects).
        params: Guidance constants.
        theta0: Initial path parameters, (N,).
    """

    def __init__(self, paths: tuple[Path, ...], params: ControllerParams, theta0: FloatArray):
        self.paths = paths
        self.params = params
        self.guidance = GuidanceParams(
            lookahead_oa_m=params.lookahead_m,
            surge_des_mps=params.speed_mps,
            k1=params.k1,
            k2=params.k2,
        )
        n = len(paths)
        self.theta = [float(t) for t in theta0]
        # memories hold the active obstacle as an agent index (the scalar algorithm's is an
        # index into the obstacle list passed, which changes when agents arrive)
        self.memory = [GuidanceMemory() for _ in range(n)]
        self.arrived = [False] * n
        self.last_xy: FloatArray | None = None

    def step(self, poses: FloatArray) -> StepOutput:
        """One control step for all agents, in priority order (updates the memory)."""
        p = self.params
        n = len(self.paths)
        if p.planned:
            vel = np.zeros((2, n))
        else:
            xy = poses[:2].copy()
            vel = np.zeros_like(xy) if self.last_xy is None else (xy - self.last_xy) / p.dt_s
            self.last_xy = xy
        dxi = np.zeros((2, n))
        psi_des = np.zeros(n)
        active = np.full(n, PATH_FOLLOWING, dtype=np.int64)
        lam = np.zeros(n)
        engaged = np.zeros(n, dtype=np.int64)
        cross = np.zeros(n)
        guidance = []
        for i in range(n):  # path parameters first: who has arrived is known before planning
            x, y = float(poses[0, i]), float(poses[1, i])
            los = los_guidance(
                self.paths[i],
                self.theta[i],
                x,
                y,
                lookahead_m=p.lookahead_m,
                surge_des_mps=p.speed_mps,
            )
            self.theta[i] = los.theta
            cross[i] = los.cross_track_m
            self.arrived[i] = self.arrived[i] or los.theta >= self.paths[i].theta_end
            guidance.append(los)
        for i in range(n):
            x, y, heading = (float(v) for v in poses[:, i])
            los = guidance[i]
            ids = list(range(i)) + [
                j for j in range(i + 1, n) if self.arrived[j] and not self.arrived[i]
            ]
            obstacles = [
                ObstacleState(
                    float(poses[0, j]),
                    float(poses[1, j]),
                    float(vel[0, j]),
                    float(vel[1, j]),
                    p.safe_radius_m,
                    p.mode_radius_m,
                )
                for j in ids
            ]
            out = algorithm4(
                x_m=x,
                y_m=y,
                psi_rad=heading,
                psi_pf_rad=los.psi_pf_rad,
                sway_mps=0.0,
                obstacles=obstacles,
                memory=_local(self.memory[i], ids),
                params=self.guidance,
            )
            engaged[i] = sum(out.engaged)
            if self.arrived[i]:
                self.memory[i] = GuidanceMemory(Mode.PATH_FOLLOWING, out.lam, -1)
                psi_des[i], lam[i] = out.psi_des_rad, out.lam
                continue
            self.memory[i] = _global(out.memory, ids)
            psi_des[i], lam[i] = out.psi_des_rad, out.lam
            active[i] = ids[out.active] if out.mode is Mode.OBSTACLE_AVOIDANCE else PATH_FOLLOWING
            dxi[:, i] = (
                p.speed_mps * math.cos(out.psi_des_rad),
                p.speed_mps * math.sin(out.psi_des_rad),
            )
            if p.planned:
                vel[:, i] = dxi[:, i]
        return StepOutput(
            dxi=dxi,
            psi_des=psi_des,
            active=active,
            lam=lam,
            n_engaged=engaged,
            theta=np.array(self.theta),
            cross_track=cross,
            arrived=np.array(self.arrived),
            sweeps=1,
            speed_factor=np.where(np.array(self.arrived), 0.0, 1.0),
        )


def _local(memory: GuidanceMemory, ids: list[int]) -> GuidanceMemory:
    """Memory with the active agent as an index into this step's obstacle list ``ids``."""
    return memory._replace(active=ids.index(memory.active) if memory.active in ids else -1)


def _global(memory: GuidanceMemory, ids: list[int]) -> GuidanceMemory:
    """Memory with the active obstacle as an agent index."""
    return memory._replace(active=ids[memory.active] if memory.active >= 0 else -1)
