"""The straightforward per-agent controller: Algorithm 4 of :mod:`setbased.mobile`, agent by agent.

This is the readable specification the vectorised :class:`~setbased.unicycle.kernel.
FleetKernel` is tested against: a Python loop over the agents in priority order, each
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
from setbased.mobile.angles import angle_diff
from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.los import los_guidance
from setbased.mobile.paths import Path
from setbased.unicycle.kernel import (
    ARRIVAL_RADIUS_M,
    ORBIT_BAND_M,
    PATH_FOLLOWING,
    PROGRESS_M,
    SAFETY_BAND_M,
    SPEED_FLOOR,
    STALL_ALIGN_RAD,
    STALL_FACTOR,
    STALL_STEPS,
    WAIT_RADIUS_RM,
    WATCHDOG_STEPS,
    YIELD_REACH_M,
    YIELD_STEPS,
    ControllerParams,
    StepOutput,
)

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
        self.stall = [0] * n  # crowd extension: consecutive slow steps
        self.best = [math.inf] * n  # crowd extension: progress watchdog
        self.idle = [0] * n
        self.released = [False] * n  # crowd extension: parked agents released to yield
        self.push: list[float | None] = [None] * n
        self.pusher = [False] * n
        self.waiting = [False] * n  # crowd extension: released agents waiting for their goal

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
        goal_d = [0.0] * n
        goals: list[tuple[float, float]] = []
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
            past_end = los.theta >= self.paths[i].theta_end
            psi_pf = los.psi_pf_rad
            if p.crowd:  # extension: arrive at the end point, heading for it past the end
                gx, gy = self.paths[i].point_xy(self.paths[i].theta_end)
                goals.append((gx, gy))
                goal_d[i] = math.hypot(gx - x, gy - y)
                close = goal_d[i] <= ARRIVAL_RADIUS_M and not self.released[i]
                near_end = los.theta >= self.paths[i].theta_end - p.lookahead_m
                self.arrived[i] = self.arrived[i] or (near_end and close)
                if past_end and not self.arrived[i]:
                    psi_pf = math.atan2(gy - y, gx - x)
            else:
                self.arrived[i] = self.arrived[i] or past_end
            guidance.append(psi_pf)
        if p.crowd:
            self._wait(poses, goals)
        yielding = [False] * n
        parked = list(self.arrived)  # stopped agents (with the extension, waiting ones too)
        fixed = list(parked)
        if p.crowd:  # extension: stalled agents reverse lambda, yield, and are avoided
            self._watchdog(goal_d)
            self._release(poses)
            parked = [a or w for a, w in zip(self.arrived, self.waiting)]
            for i in range(n):
                yielding[i] = self.stall[i] >= STALL_STEPS
                fixed[i] = parked[i] or yielding[i]
                memory = self.memory[i]
                if self.stall[i] == STALL_STEPS and memory.active >= 0:
                    self.memory[i] = memory._replace(lam=-memory.lam)
                away = _escape_heading(poses, i, p)
                if away is None and self.released[i]:
                    away = self.push[i]
                backs = yielding[i] and not parked[i] and not self.pusher[i]
                if backs and away is not None:
                    guidance[i] = away  # a yielding agent backs away from its neighbours
        # crowd extension: the circles of eq. (30) ORBIT_BAND_M outside R_s
        orbit_m = p.safe_radius_m + (ORBIT_BAND_M if p.crowd else 0.0)
        for i in range(n):
            x, y, heading = (float(v) for v in poses[:, i])
            ids = list(range(i)) + [
                j for j in range(i + 1, n) if (fixed[j] or yielding[i]) and not parked[i]
            ]
            obstacles = [
                ObstacleState(
                    float(poses[0, j]),
                    float(poses[1, j]),
                    float(vel[0, j]),
                    float(vel[1, j]),
                    orbit_m,
                    p.mode_radius_m,
                )
                for j in ids
            ]
            out = algorithm4(
                x_m=x,
                y_m=y,
                psi_rad=heading,
                psi_pf_rad=guidance[i],
                sway_mps=0.0,
                obstacles=obstacles,
                memory=_local(self.memory[i], ids),
                params=self.guidance,
            )
            engaged[i] = sum(out.engaged)
            if parked[i]:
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
        factor = np.where(np.array(parked), 0.0, 1.0)
        if p.crowd:
            for i in range(n):
                limit = _speed_limit(poses, psi_des, parked, i, p)
                dxi[:, i] *= limit
                factor[i] *= limit
                error = abs(angle_diff(float(poses[2, i]), float(psi_des[i])))
                aligned = error < STALL_ALIGN_RAD
                slow = limit < STALL_FACTOR and not parked[i] and aligned
                slow = slow and not yielding[i]
                hold = yielding[i] and self.stall[i] + 1 < STALL_STEPS + YIELD_STEPS
                self.stall[i] = self.stall[i] + 1 if slow or hold else 0
                if self.released[i] and self.stall[i] < STALL_STEPS:
                    self.waiting[i] = True  # its yield has ended: wait for its goal to clear
                self.released[i] = self.released[i] and self.stall[i] >= STALL_STEPS
                self.pusher[i] = self.pusher[i] and self.stall[i] >= STALL_STEPS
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
            speed_factor=factor,
        )

    def _watchdog(self, goal_d: list[float]) -> None:
        """Crowd extension: stall the agents without progress for WATCHDOG_STEPS steps."""
        for i, d in enumerate(goal_d):
            parked = self.arrived[i] or self.waiting[i]
            if d < self.best[i] - PROGRESS_M or parked or self.stall[i] >= STALL_STEPS:
                self.best[i], self.idle[i] = d, 0
            else:
                self.idle[i] += 1
            if self.idle[i] >= WATCHDOG_STEPS:
                self.stall[i] = STALL_STEPS

    def _wait(self, poses: FloatArray, goals: list[tuple[float, float]]) -> None:
        """Crowd extension: a waiting agent keeps waiting while a moving agent (neither
        arrived nor waiting) is within WAIT_RADIUS_RM R_m of its end point (agent by agent,
        the scalar form of the kernel's)."""
        n = poses.shape[1]
        self.waiting = [w and not a for w, a in zip(self.waiting, self.arrived)]
        moving = [not (a or w) for a, w in zip(self.arrived, self.waiting)]
        reach = WAIT_RADIUS_RM * self.params.mode_radius_m
        busy = [False] * n
        for i in range(n):
            if not self.waiting[i]:
                continue
            gx, gy = goals[i]
            for k in range(n):
                d = math.hypot(gx - float(poses[0, k]), gy - float(poses[1, k]))
                if k != i and moving[k] and d <= reach:
                    busy[i] = True
        self.waiting = [w and b for w, b in zip(self.waiting, busy)]

    def _release(self, poses: FloatArray) -> None:
        """Crowd extension: parked agents (arrived or waiting) within R_m of an agent that
        stalls this step yield too, heading away from it (pair by pair, the scalar form of
        the kernel's)."""
        n = poses.shape[1]
        parked = [a or w for a, w in zip(self.arrived, self.waiting)]
        start = [self.stall[i] == STALL_STEPS and not parked[i] for i in range(n)]
        sums: dict[int, list[float]] = {}
        for i in range(n):
            for j in range(n):
                if i == j or not (parked[i] and start[j]):
                    continue
                dx, dy = float(poses[0, i] - poses[0, j]), float(poses[1, i] - poses[1, j])
                sigma = math.hypot(dx, dy)
                if sigma <= self.params.mode_radius_m:
                    total = sums.setdefault(i, [0.0, 0.0])
                    total[0] += dx / max(sigma, 1e-12)
                    total[1] += dy / max(sigma, 1e-12)
                    self.pusher[j] = True
        for i, (sx, sy) in sums.items():
            self.push[i] = math.atan2(sy, sx) if math.hypot(sx, sy) > 1e-6 else None
            self.arrived[i] = False
            self.waiting[i] = False
            self.released[i] = True
            self.stall[i] = STALL_STEPS


def _local(memory: GuidanceMemory, ids: list[int]) -> GuidanceMemory:
    """Memory with the active agent as an index into this step's obstacle list ``ids``."""
    return memory._replace(active=ids.index(memory.active) if memory.active in ids else -1)


def _global(memory: GuidanceMemory, ids: list[int]) -> GuidanceMemory:
    """Memory with the active obstacle as an agent index."""
    return memory._replace(active=ids[memory.active] if memory.active >= 0 else -1)


def _escape_heading(poses: FloatArray, i: int, p: ControllerParams) -> float | None:
    """Crowd extension: agent i's escape heading, neighbour by neighbour and wall by wall (the
    scalar form of :func:`setbased.unicycle.kernel.escape_headings`), or None."""
    x, y = float(poses[0, i]), float(poses[1, i])
    sx = sy = 0.0
    for j in range(poses.shape[1]):
        if j == i:
            continue
        dx, dy = x - float(poses[0, j]), y - float(poses[1, j])
        sigma = math.hypot(dx, dy)
        if sigma < p.safe_radius_m + YIELD_REACH_M:
            sx += dx / max(sigma, 1e-12)
            sy += dy / max(sigma, 1e-12)
    if p.arena_m is not None:
        x0, x1, y0, y1 = p.arena_m
        reach = p.wall_margin_m + YIELD_REACH_M
        sx += float(x - x0 < reach) - float(x1 - x < reach)
        sy += float(y - y0 < reach) - float(y1 - y < reach)
    return math.atan2(sy, sx) if math.hypot(sx, sy) > 1e-6 else None


def _speed_limit(
    poses: FloatArray, psi: FloatArray, arrived: list[bool], i: int, p: ControllerParams
) -> float:
    """Crowd extension: agent i's speed factor, pair by pair and wall by wall (the scalar form
    of :func:`setbased.unicycle.kernel.crowd_speed_factors`)."""
    gamma = p.brake_gain / p.dt_s
    lo = p.safe_radius_m + SAFETY_BAND_M
    x, y, th = (float(v) for v in poses[:, i])
    forward = p.speed_mps * math.cos(th - float(psi[i]))
    ex, ey = math.cos(th), math.sin(th)
    limit = 1.0
    for j in range(poses.shape[1]):
        if j == i:
            continue
        dx, dy = x - float(poses[0, j]), y - float(poses[1, j])
        sigma = math.hypot(dx, dy)
        rate = forward * (ex * dx + ey * dy) / max(sigma, 1e-12)
        if rate < 0.0:
            share = 1.0 if arrived[j] else 0.5
            limit = min(limit, share * gamma * (sigma - lo) / -rate)
    if p.arena_m is not None:
        x0, x1, y0, y1 = p.arena_m
        m = p.wall_margin_m + SAFETY_BAND_M
        for h, rate in (
            (x - x0 - m, forward * ex),
            (x1 - m - x, -forward * ex),
            (y - y0 - m, forward * ey),
            (y1 - m - y, -forward * ey),
        ):
            if rate < 0.0:
                limit = min(limit, gamma * h / -rate)
    return min(max(limit, SPEED_FLOOR), 1.0)
