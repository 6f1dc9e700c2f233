"""Vectorised Algorithms 4 and 5 for N unicycles in one step (Section 8), numpy only.

This module is the controller that runs everywhere: in the library's simulator, in the swarm
benchmark and, copied verbatim by ``setbased export-robotarium``, on the Robotarium (which has
no numba and no package folders). It therefore imports nothing but ``math``, ``dataclasses``
and ``numpy``, and restates the few formulas it needs from :mod:`setbased.core` and
:mod:`setbased.mobile` (tests check it against them step for step).

Per step, for all agents at once:

1. path parameter by Gauss-Newton projection and the LOS heading psi_pf (eq. (28), (58));
2. engaged sets: higher-priority agents j < i with sigma_a = |p_i - p_j| <= R_m, from a
   uniform grid of cell size R_m (:func:`neighbour_pairs`: O(N log N), no N^2 array), plus
   every agent that has arrived and stopped: it can no longer give way, so it is a
   stationary obstacle for all moving agents, whatever their priority (an extension of the
   paper, whose runs end before agents park in each other's way);
3. Algorithm 4, line 13: the tangent cone (Algorithm 1 on C = [R_m, inf)) of
   sigma_dot = U_des cos(phi - psi_pf) - V_o (eq. (42)) over every engaged obstacle;
4. Algorithm 5 for the agents that fail: one moving engaged obstacle -> go behind it (lambda
   from the angle omega); otherwise the cost function over (obstacle, direction) candidates;
5. lambda is kept while the active obstacle stays the same (``last_mode``), psi_oa by eq. (30)
   with k of eq. (36)-(40); (x_dot, y_dot) = u_des (cos psi_des, sin psi_des) (eq. (50)-(51)).

Extension (``ControllerParams.crowd``, beyond the paper): the forward speed as a further
set-based degree of freedom on every pair distance and arena wall
(:func:`crowd_speed_factors`), yielding for stalled agents (stalled by their speed or by the
progress watchdog ``WATCHDOG_STEPS``; agents parked at their goals within R_m of a newly
stalled agent are released and yield too, stepping away from it while it keeps to its path,
then wait, stopped, while a moving agent is within R_m of their goals, and return to them),
circles ``ORBIT_BAND_M`` outside R_s and arrival at the goal point; ``crowd=False`` is
exactly the paper's method.

Obstacle velocities: ``planned=True`` uses the higher-priority agents' velocities planned in
this same step (the paper's reading: "based on the planned motion of agent 1 and 2, agent 3
..."); these are resolved by fixed-point sweeps over the agents that have engaged obstacles
(exact: agent i is final once every engaged j < i is, so the sweeps stop after the longest
engagement chain). ``planned=False`` uses measured velocities: the finite difference of the
last two poses, as a camera-tracked testbed sees them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PATH_FOLLOWING",
    "SAFETY_BAND_M",
    "ControllerParams",
    "FleetKernel",
    "PathArrays",
    "StepOutput",
    "avoidance_heading",
    "crowd_speed_factors",
    "escape_headings",
    "in_tangent_cone_lower",
    "los_headings",
    "neighbour_pairs",
    "update_theta",
]

F = NDArray[np.float64]
I = NDArray[np.int64]

#: ``active`` value of an agent in path-following mode (otherwise the obstacle's index).
PATH_FOLLOWING = -1
#: The crowd extension keeps pair distances at least R_s + this [m] (and walls + margin).
SAFETY_BAND_M = 1e-4
#: Smallest speed factor of the crowd extension: keeps the heading of a stopped agent's
#: planar velocity, so that ``si_to_uni`` still turns it in place; its intrusion is at most
#: 1e-9 u_des dt per step, far inside SAFETY_BAND_M [-].
SPEED_FLOOR = 1e-9
#: Crowd extension, yielding: an agent whose speed factor stays below STALL_FACTOR for
#: STALL_STEPS consecutive steps while facing within STALL_ALIGN_RAD of its desired heading
#: (blocked, not turning) is *stalled*: it reverses its direction lambda around its active
#: obstacle once and then yields for YIELD_STEPS steps (see YIELD_STEPS).
STALL_FACTOR = 0.05
STALL_STEPS = 60
STALL_ALIGN_RAD = 0.1
#: Crowd extension, yielding: a yield lasts this many steps, whatever the agent does
#: meanwhile; while it lasts the agent heads for its escape heading (``escape_headings``)
#: instead of its path, avoids every agent near it (lower priority included: it gives up its
#: right of way), and every other moving agent avoids it (as if it had arrived); then its
#: stall count starts again from zero [steps].
YIELD_STEPS = 150
#: Crowd extension, yielding: a yielding agent heads away from the agents closer than R_s +
#: this and from the walls closer than their margin + this (its escape heading) [m].
YIELD_REACH_M = 0.05
#: Crowd extension, arrival: an agent whose path parameter has reached the end heads
#: straight for the end point, and an agent within this distance of its end point arrives
#: (stops) once its path parameter is within Delta of the end [m]; the paper's agents stop
#: where the projection reaches the end, possibly far off their goal while avoiding, and then
#: park in other agents' way.
ARRIVAL_RADIUS_M = 0.03
#: Crowd extension: agents circle their obstacles (eq. (30)) this far outside R_s, so that
#: the speed task keeps some slack while they go round [m].
ORBIT_BAND_M = 0.02
#: Crowd extension, progress watchdog: an agent (not arrived, not yielding) whose distance to
#: its end point has not dropped by PROGRESS_M below its best for WATCHDOG_STEPS consecutive
#: steps is stalled as if blocked (it chatters or circles without getting closer) [steps].
WATCHDOG_STEPS = 300
#: Crowd extension, progress watchdog: the least progress towards the end point that counts [m].
PROGRESS_M = 0.02
#: Crowd extension, release: a released agent whose yield has ended *waits* (stops where it
#: is, a stationary obstacle for everyone, as if parked) while any moving agent is within
#: this many mode radii R_m of its end point; then it returns to its goal. Returning at once
#: drove it back into the agent that had stalled at its goal (arena seed 2026 run 24) [-].
WAIT_RADIUS_RM = 1.0
_EMPTY = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True)
class ControllerParams:
    """Guidance constants shared by all agents (Section 9.1, eq. (52)-(55)).

    Attributes:
        safe_radius_m: R_s [m].
        mode_radius_m: R_m [m] (> R_s).
        speed_mps: u_des [m/s].
        lookahead_m: Delta [m] (for LOS and eq. (30)).
        k1: Heading-change weight of the cost function (Algorithm 5, line 15) [1/rad].
        k2: Distance-rate weight of the cost function [s/m].
        dt_s: Control period [s] (for measured velocities).
        planned: Obstacle velocities planned this step (True) or measured (False).
        speed_guard: Obstacle approach speeds |V_o| are capped at this fraction of u_des in
            eq. (37)-(38), which have no real root when |V_o| >= u_des (equal-speed agents);
            0.99 as ``setbased.mobile.avoidance.INFEASIBLE_RATIO``.
        crowd: Extension (beyond the paper): the forward speed as a further set-based degree
            of freedom, see :func:`crowd_speed_factors`. False = the paper's Algorithms 4-5.
        brake_gain: gamma dt of the crowd extension's distance task (<= 0.5 for its guarantee).
        arena_m: (x_min, x_max, y_min, y_max) [m] of walls every agent keeps out of (crowd
            extension), or None (open plane).
        wall_margin_m: Distance the robot centres keep from the walls [m].
    """

    safe_radius_m: float
    mode_radius_m: float
    speed_mps: float
    lookahead_m: float
    k1: float
    k2: float
    dt_s: float
    planned: bool = True
    speed_guard: float = 0.99
    crowd: bool = False
    brake_gain: float = 0.5
    arena_m: tuple[float, float, float, float] | None = None
    wall_margin_m: float = 0.05


@dataclass(frozen=True)
class PathArrays:
    """N paths of the form of eq. (59)-(60), each shape (N,).

    x_p = amp_x sin(omega_x theta) + x0 + a theta, y_p = amp_y sin(omega_y theta) + y0 +
    b theta; a straight line (eq. (56)-(57)) has zero amplitudes and (a, b) its unit direction.
    An agent whose theta reaches ``theta_end`` has arrived and stops.
    """

    amp_x: F
    omega_x: F
    x0: F
    a: F
    amp_y: F
    omega_y: F
    y0: F
    b: F
    theta_end: F

    def points(self, theta: F) -> tuple[F, F, F, F]:
        """Path points and derivatives (x_p, y_p, x_p', y_p') at theta, each (N,)."""
        sx, sy = self.omega_x * theta, self.omega_y * theta
        xp = self.amp_x * np.sin(sx) + self.x0 + self.a * theta
        yp = self.amp_y * np.sin(sy) + self.y0 + self.b * theta
        dx = self.amp_x * self.omega_x * np.cos(sx) + self.a
        dy = self.amp_y * self.omega_y * np.cos(sy) + self.b
        return xp, yp, dx, dy


class StepOutput(NamedTuple):
    """One controller step for all N agents.

    Attributes:
        dxi: Desired (x_dot, y_dot) [m/s], shape (2, N) (eq. (50)-(51)).
        psi_des: Desired heading [rad], (N,).
        active: Active obstacle index per agent, or ``PATH_FOLLOWING`` (-1), (N,).
        lam: lambda in {-1, +1} per agent, (N,).
        n_engaged: Number of engaged obstacles per agent, (N,).
        theta: Path parameter, (N,).
        cross_track: Cross-track error y_e [m], (N,).
        arrived: Agents that reached their path's end, (N,) bool.
        sweeps: Fixed-point sweeps used (1 with measured velocities).
        speed_factor: Speed over u_des in [0, 1] (the crowd extension's slow-down; 1 for
            moving agents and 0 for arrived ones otherwise), (N,).
    """

    dxi: F
    psi_des: F
    active: I
    lam: F
    n_engaged: I
    theta: F
    cross_track: F
    arrived: NDArray[np.bool_]
    sweeps: int
    speed_factor: F


def update_theta(paths: PathArrays, theta: F, x: F, y: F, *, iterations: int = 2) -> F:
    """Gauss-Newton projection onto the paths, theta += x_e / |p'| (never below 0)."""
    for _ in range(iterations):
        xp, yp, dx, dy = paths.points(theta)
        step = (dx * (x - xp) + dy * (y - yp)) / (dx * dx + dy * dy)
        theta = np.maximum(0.0, theta + step)
    return theta


def los_headings(paths: PathArrays, theta: F, x: F, y: F, lookahead_m: float) -> tuple[F, F]:
    """LOS heading psi_pf = gamma_p - atan(y_e / Delta) (eq. (28), (58)) and y_e, each (N,)."""
    xp, yp, dx, dy = paths.points(theta)
    y_e = (-dy * (x - xp) + dx * (y - yp)) / np.hypot(dx, dy)
    psi = np.arctan2(dy, dx) - np.arctan(y_e / lookahead_m)
    return np.remainder(psi + math.pi, 2.0 * math.pi) - math.pi, y_e


def in_tangent_cone_lower(sigma: F, rate: F, lower: float) -> NDArray[np.bool_]:
    """Algorithm 1 on C = [lower, inf), elementwise: inside, or on/below with rate >= 0."""
    return (sigma > lower) | (rate >= 0.0)


def avoidance_heading(phi: F, sigma: F, v_o: F, lam: F, params: ControllerParams) -> F:
    """psi_oa of eq. (30) with e (35) and k (36)-(40), beta_des = 0, elementwise.

    Args:
        phi: Bearing from obstacle to agent (eq. (32)) [rad].
        sigma: Distance [m].
        v_o: Obstacle approach speed V_o (eq. (34)) [m/s].
        lam: Direction lambda (+1 or -1).
        params: Controller constants.
    """
    u = params.speed_mps
    cap = params.speed_guard * u
    v = np.clip(v_o, -cap, cap)
    e = params.safe_radius_m - sigma
    v2 = v * v
    a = u * u - v2
    b = -2.0 * v2 * e
    c = -v2 * (params.lookahead_m**2 + e * e)
    root = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    k = np.where(v >= 0.0, (-b + root) / (2.0 * a), (-b - root) / (2.0 * a))
    return phi + lam * (0.5 * math.pi - np.arctan((e + k) / params.lookahead_m))


def neighbour_pairs(x: F, y: F, radius: float) -> tuple[I, I, F]:
    """All pairs (i, j) with j < i and |p_i - p_j| <= radius, sorted by i then j.

    A uniform grid of cell size ``radius``: each agent looks at its own cell and the four
    "forward" neighbour cells (the other four are covered by the neighbours' own look-ups), so
    every pair is a candidate exactly once. Cell ranges come from a dense cell table when the
    occupied bounding box is small (O(N + pairs)), otherwise from ``searchsorted`` over the
    sorted cell keys (O(N log N + pairs)). No N x N array is ever formed.

    Args:
        x, y: Positions [m], each (N,).
        radius: Search radius [m].

    Returns:
        (i, j, distance [m]), each (P,).
    """
    n = x.shape[0]
    if n < 2:
        return _EMPTY, _EMPTY, np.zeros(0)
    inv = 1.0 / (radius * (1.0 + 1e-9))  # cells a hair larger than radius: no pair is missed
    # Half-spans never overflow; cells grow (still >= radius) so that keys fit in int64.
    half = max(float(0.5 * x.max() - 0.5 * x.min()), float(0.5 * y.max() - 0.5 * y.min()))
    inv = min(inv, 2.0**27 / half) if half > 0.0 else inv
    cx = ((0.5 * x - 0.5 * x.min()) * (2.0 * inv)).astype(np.int64) + 1
    cy = ((0.5 * y - 0.5 * y.min()) * (2.0 * inv)).astype(np.int64) + 1
    rows = int(cy.max()) + 2
    cells = (int(cx.max()) + 2) * rows
    key = cx * rows + cy
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    offsets = np.array([0, rows - 1, rows, rows + 1, 1], dtype=np.int64)
    targets = (sorted_key[None, :] + offsets[:, None]).ravel()
    if cells <= 8 * n + 4096:
        per_cell = np.bincount(key, minlength=cells)
        lo = (np.cumsum(per_cell) - per_cell)[targets]
        counts = per_cell[targets]
    else:
        lo = np.searchsorted(sorted_key, targets, side="left")
        counts = np.searchsorted(sorted_key, targets, side="right") - lo
    total = int(counts.sum())
    if total == 0:
        return _EMPTY, _EMPTY, np.zeros(0)
    a = np.repeat(np.tile(order, 5), counts)
    first = np.repeat(lo - (np.cumsum(counts) - counts), counts)
    b = order[first + np.arange(total)]
    own_cell = np.arange(total) < int(counts[:n].sum())
    keep = ~own_cell | (b < a)
    a, b = a[keep], b[keep]
    dist = np.hypot(x[a] - x[b], y[a] - y[b])
    keep = dist <= radius
    a, b, dist = a[keep], b[keep], dist[keep]
    i, j = np.maximum(a, b), np.minimum(a, b)
    sort = np.argsort(i * n + j, kind="stable")
    return i[sort], j[sort], dist[sort]


def _wrap(angle: F) -> F:
    return np.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


class _Pairs(NamedTuple):
    """Geometry of the engaged pairs of one step (agent i avoids obstacle j)."""

    i: I
    j: I
    sigma: F
    phi: F
    cos_phi: F
    sin_phi: F
    start: I  # first pair index of each pair's agent
    size: I  # number of engaged obstacles of each pair's agent


def _engaged(
    x: F,
    y: F,
    params: ControllerParams,
    arrived: NDArray[np.bool_],
    fixed: NDArray[np.bool_],
    yielding: NDArray[np.bool_],
    found: tuple[I, I, F] | None = None,
) -> _Pairs:
    i, j, sigma = neighbour_pairs(x, y, params.mode_radius_m) if found is None else found
    # a lower-priority agent has stopped (arrived, or stalled under the crowd extension)
    # near a moving one: the moving one avoids it too
    parked = (fixed[i] | yielding[j]) & ~arrived[j]
    if np.any(parked):
        i, j = np.concatenate((i, j[parked])), np.concatenate((j, i[parked]))
        sigma = np.concatenate((sigma, sigma[parked]))
        sort = np.argsort(i * x.shape[0] + j, kind="stable")
        i, j, sigma = i[sort], j[sort], sigma[sort]
    phi = np.arctan2(y[i] - y[j], x[i] - x[j])
    new = np.ones(i.shape[0], dtype=bool)
    new[1:] = i[1:] != i[:-1]
    heads = np.flatnonzero(new)
    sizes: I = np.diff(np.append(heads, i.shape[0])).astype(np.int64)
    start = np.repeat(heads, sizes)
    size = np.repeat(sizes, sizes)
    return _Pairs(i, j, sigma, phi, np.cos(phi), np.sin(phi), start, size)


class _Plan(NamedTuple):
    psi: F
    active: I
    lam: F


def _plan(
    pairs: _Pairs,
    psi_pf: F,
    heading: F,
    vel: F,
    last_active: I,
    last_lam: F,
    params: ControllerParams,
) -> _Plan:
    """Algorithms 4 and 5 for every agent given obstacle velocities ``vel`` (2, N)."""
    n = psi_pf.shape[0]
    u = params.speed_mps
    pi, pj = pairs.i, pairs.j
    vx, vy = vel[0, pj], vel[1, pj]
    if params.planned:  # a lower-priority obstacle has planned nothing yet: still
        still = pj > pi
        vx, vy = np.where(still, 0.0, vx), np.where(still, 0.0, vy)
    v_o = vx * pairs.cos_phi + vy * pairs.sin_phi  # eq. (34)
    rate = u * np.cos(pairs.phi - psi_pf[pi]) - v_o  # eq. (42) under path following
    ok = in_tangent_cone_lower(pairs.sigma, rate, params.mode_radius_m)
    fail = np.zeros(n, dtype=bool)
    fail[pi[~ok]] = True  # Algorithm 4, lines 11-14
    psi = psi_pf.copy()
    active = np.full(n, PATH_FOLLOWING, dtype=np.int64)
    lam = last_lam.copy()
    sel = np.flatnonzero(fail[pi])  # every engaged pair of every avoiding agent
    if sel.size == 0:
        return _Plan(psi, active, lam)
    ai, aj, sig, phi = pi[sel], pj[sel], pairs.sigma[sel], pairs.phi[sel]
    vo, cnt = v_o[sel], pairs.size[sel]
    m = sel.size
    psi_cand = np.empty((2, m))  # row 0: lambda = -1 (psi_cc), row 1: lambda = +1 (psi_c)
    psi_cand[0] = avoidance_heading(phi, sig, vo, np.full(m, -1.0), params)
    psi_cand[1] = avoidance_heading(phi, sig, vo, np.full(m, 1.0), params)
    # Algorithm 5, line 15: k1 |psi - psi_oa| - k2 sum over the other engaged obstacles of
    # sigma_dot under psi_oa; the sum is linear in (cos psi_oa, sin psi_oa).
    sum_c = np.bincount(ai, weights=pairs.cos_phi[sel], minlength=n)[ai] - pairs.cos_phi[sel]
    sum_s = np.bincount(ai, weights=pairs.sin_phi[sel], minlength=n)[ai] - pairs.sin_phi[sel]
    sum_v = np.bincount(ai, weights=vo, minlength=n)[ai] - vo
    others = u * (sum_c * np.cos(psi_cand) + sum_s * np.sin(psi_cand)) - sum_v
    cost = params.k1 * np.abs(_wrap(heading[ai] - psi_cand)) - params.k2 * others
    column = sel - pairs.start[sel]
    # ties: first engaged obstacle, then lambda = -1 (column-major, as MATLAB's min and
    # setbased.mobile.algorithms.minimize_cost)
    tie = np.stack((2 * column, 2 * column + 1))
    flat_agent = np.concatenate((ai, ai))
    flat_cost = cost.ravel()
    order = np.lexsort((tie.ravel(), flat_cost, flat_agent))
    head = np.ones(order.shape[0], dtype=bool)
    head[1:] = flat_agent[order[1:]] != flat_agent[order[:-1]]
    best = order[head]
    best_row, best_pair = best // m, best % m
    lam_cost = np.where(best_row == 0, -1.0, 1.0)
    # Algorithm 5, lines 2-9: a single moving engaged obstacle: go behind it (sign of omega).
    speed_o = np.hypot(vx[sel][best_pair], vy[sel][best_pair])
    single = (cnt[best_pair] == 1) & (speed_o > 0.0)
    if np.any(single):
        bp = best_pair[single]
        course = np.arctan2(vy[sel][bp], vx[sel][bp])
        omega = _wrap(phi[bp] - course)
        lam_cost[single] = np.where(omega > 0.0, 1.0, -1.0)
    agents = ai[best_pair]
    obstacle = aj[best_pair]
    changed = obstacle != last_active[agents]  # Algorithm 4, lines 21-22
    lam[agents] = np.where(changed, lam_cost, last_lam[agents])
    active[agents] = obstacle
    row = (lam[agents] > 0.0).astype(np.int64)
    psi[agents] = _wrap(psi_cand[row, best_pair])  # eq. (30)
    return _Plan(psi, active, lam)


def _subset(pairs: _Pairs, agents: NDArray[np.bool_]) -> _Pairs:
    """The pairs of the flagged agents only (whole groups, ``start`` re-based)."""
    keep = agents[pairs.i]
    new_index = np.cumsum(keep) - 1
    return _Pairs(
        pairs.i[keep],
        pairs.j[keep],
        pairs.sigma[keep],
        pairs.phi[keep],
        pairs.cos_phi[keep],
        pairs.sin_phi[keep],
        new_index[pairs.start[keep]],
        pairs.size[keep],
    )


def _planned(
    pairs: _Pairs,
    psi_pf: F,
    heading: F,
    moving: F,
    last_active: I,
    last_lam: F,
    params: ControllerParams,
) -> tuple[_Plan, int]:
    """Plans with this step's planned obstacle velocities, by fixed-point sweeps.

    Sweep 1 plans everyone against path-following velocities; each further sweep re-plans
    only the agents that engage an agent whose velocity changed in the previous sweep. Agent
    i depends only on engaged j < i (and on stopped agents, whose velocity is zero and never
    changes), so after d + 1 sweeps every agent at depth d of the chain
    of avoiding agents is final; the sweep that changes nothing proves the result equals the
    sequential (agent 1, 2, ...) one, the unique fixed point.

    Returns:
        The plan and the number of sweeps.
    """
    n = psi_pf.shape[0]
    vel = moving * np.stack((np.cos(psi_pf), np.sin(psi_pf)))
    plan = _plan(pairs, psi_pf, heading, vel, last_active, last_lam, params)
    psi, active, lam = plan.psi, plan.active, plan.lam
    sweeps = 1
    while sweeps <= n:
        new_vel = moving * np.stack((np.cos(psi), np.sin(psi)))
        changed = np.any(new_vel != vel, axis=0)
        vel = new_vel
        dirty = np.zeros(n, dtype=bool)
        dirty[pairs.i[changed[pairs.j]]] = True
        if not np.any(dirty):
            break
        sub = _plan(_subset(pairs, dirty), psi_pf, heading, vel, last_active, last_lam, params)
        psi = np.where(dirty, sub.psi, psi)
        active = np.where(dirty, sub.active, active)
        lam = np.where(dirty, sub.lam, lam)
        sweeps += 1
    return _Plan(psi, active, lam), sweeps


def crowd_speed_factors(
    poses: F,
    psi: F,
    stopped: NDArray[np.bool_],
    pair_i: I,
    pair_j: I,
    sigma: F,
    params: ControllerParams,
) -> F:
    """Extension (beyond the paper): the speed factor s_i in [0, 1] of every agent.

    The forward speed is a further set-based degree of freedom. For each pair (i, j) within
    range (of any priority) the distance task sigma = |p_i - p_j| has the valid set
    [R_lo, inf), R_lo = R_s + SAFETY_BAND_M, and its only free input is the speed: with the
    headings psi_des of Algorithms 4-5 fixed, agent i moving at s_i u_des has the Robotarium
    forward speed v_i = s_i u_des cos(theta_i - psi_i) (``si_to_uni``) and contributes
    v_i e_i . n_ij to sigma_dot (n_ij the unit vector from j to i, e_i the robot's heading).
    Each agent keeps its own contribution above its share of a discrete barrier,

        s_i u_des cos(theta_i - psi_i) e_i . n_ij >= -w_ij gamma (sigma - R_lo),

    w_ij = 1/2 against a moving agent and 1 against a stopped (arrived) one, gamma = brake_gain
    / dt. The largest s_i <= 1 meeting all of its constraints is taken (s_i = 0 always meets
    them, so the task is always feasible). Then sigma_dot >= -gamma (sigma - R_lo) for every
    pair, and one Euler step gives sigma(k+1)^2 >= sigma^2 - 2 sigma gamma dt (sigma - R_lo)
    >= R_lo^2 whenever gamma dt <= 1/2: a pair that starts outside R_lo stays outside, for any
    number of engaged agents. Walls (``arena_m``) are the same task on the distance h of the
    centre to each wall minus ``wall_margin_m`` (linear, so gamma dt <= 1 suffices). Per-wheel
    clipping only shrinks |v| without changing its sign, which keeps each inequality.

    Args:
        poses: Measured poses, shape (3, N).
        psi: Desired headings of Algorithms 4-5 [rad], (N,).
        stopped: Agents that have arrived (speed 0), (N,).
        pair_i, pair_j: Pairs (any order) within at least R_lo + 2 u_des / gamma, (P,).
        sigma: Their distances [m], (P,).
        params: Controller constants.

    Returns:
        s, shape (N,), in [SPEED_FLOOR, 1] (stopped agents included; their speed is 0).
    """
    n = poses.shape[1]
    gamma = params.brake_gain / params.dt_s
    lo = params.safe_radius_m + SAFETY_BAND_M
    forward = params.speed_mps * np.cos(poses[2] - psi)  # v per unit speed factor
    ex, ey = np.cos(poses[2]), np.sin(poses[2])
    limit = np.ones(n)
    if pair_i.size:
        inv = 1.0 / np.maximum(sigma, 1e-12)
        nx = (poses[0, pair_i] - poses[0, pair_j]) * inv
        ny = (poses[1, pair_i] - poses[1, pair_j]) * inv
        budget = gamma * (sigma - lo)
        for me, other, sign in ((pair_i, pair_j, 1.0), (pair_j, pair_i, -1.0)):
            rate = sign * forward[me] * (ex[me] * nx + ey[me] * ny)
            share = np.where(stopped[other], 1.0, 0.5)
            closing = rate < 0.0
            np.minimum.at(limit, me[closing], share[closing] * budget[closing] / -rate[closing])
    if params.arena_m is not None:
        x0, x1, y0, y1 = params.arena_m
        m = params.wall_margin_m + SAFETY_BAND_M
        for h, rate in (
            (poses[0] - x0 - m, forward * ex),
            (x1 - m - poses[0], -forward * ex),
            (poses[1] - y0 - m, forward * ey),
            (y1 - m - poses[1], -forward * ey),
        ):
            closing = rate < 0.0
            limit[closing] = np.minimum(limit[closing], gamma * h[closing] / -rate[closing])
    return np.clip(limit, SPEED_FLOOR, 1.0)


def escape_headings(x: F, y: F, found: tuple[I, I, F], params: ControllerParams) -> F:
    """Crowd extension, yielding: the heading away from every agent closer than R_s +
    ``YIELD_REACH_M`` and every wall closer than its margin + ``YIELD_REACH_M``, (N,).

    The direction of the sum of the unit vectors from those agents to the agent and of those
    walls' inward normals; NaN where nothing is that close or the sum vanishes (below 1e-6).
    """
    n = x.shape[0]
    i, j, d = found
    near = d < params.safe_radius_m + YIELD_REACH_M
    i, j, d = i[near], j[near], d[near]
    ux = (x[i] - x[j]) / np.maximum(d, 1e-12)
    uy = (y[i] - y[j]) / np.maximum(d, 1e-12)
    sx = np.bincount(i, weights=ux, minlength=n) - np.bincount(j, weights=ux, minlength=n)
    sy = np.bincount(i, weights=uy, minlength=n) - np.bincount(j, weights=uy, minlength=n)
    if params.arena_m is not None:
        x0, x1, y0, y1 = params.arena_m
        reach = params.wall_margin_m + YIELD_REACH_M
        sx = sx + (x - x0 < reach) - (x1 - x < reach)
        sy = sy + (y - y0 < reach) - (y1 - y < reach)
    return np.where(np.hypot(sx, sy) > 1e-6, np.arctan2(sy, sx), np.nan)


def _within(found: tuple[I, I, F] | None, radius: float) -> tuple[I, I, F] | None:
    """The pairs of ``found`` within ``radius`` (still sorted by i then j)."""
    if found is None:
        return None
    keep = found[2] <= radius
    return found[0][keep], found[1][keep], found[2][keep]


def _filter_pairs(x: F, y: F, params: ControllerParams) -> tuple[I, I, F]:
    """The pairs the crowd extension must see (within R_lo + 2 u_des / gamma, R_s +
    YIELD_REACH_M and R_m)."""
    reach = params.safe_radius_m + SAFETY_BAND_M
    reach += 2.0 * params.speed_mps * params.dt_s / params.brake_gain
    reach = max(reach, params.safe_radius_m + YIELD_REACH_M)  # escape headings
    return neighbour_pairs(x, y, max(reach, params.mode_radius_m))


class FleetKernel:
    """Algorithms 4-5 for N agents with their per-agent memory (last_mode, lambda, theta).

    Agent index is priority: agent 0 has right of way over everyone (the paper's agent 1),
    except over agents that have arrived and stopped, which every moving agent avoids.

    Args:
        paths: The N paths.
        params: Guidance constants.
        theta0: Initial path parameters, (N,) (agents start on their paths).
    """

    def __init__(self, paths: PathArrays, params: ControllerParams, theta0: F) -> None:
        self.paths = paths
        self.params = params
        n = theta0.shape[0]
        self.theta = np.array(theta0, dtype=np.float64)
        self.last_active = np.full(n, PATH_FOLLOWING, dtype=np.int64)
        self.lam = np.full(n, -1.0)  # Algorithm 4, line 4
        self.arrived = np.zeros(n, dtype=bool)
        self.last_xy: F | None = None
        self.stall = np.zeros(n, dtype=np.int64)  # crowd extension: consecutive slow steps
        # crowd extension: progress watchdog (best distance to the end point, steps since)
        self.best = np.full(n, np.inf)
        self.idle = np.zeros(n, dtype=np.int64)
        # crowd extension: parked agents released to yield, and the heading they step away on
        self.released = np.zeros(n, dtype=bool)
        self.push = np.full(n, np.nan)
        self.pusher = np.zeros(n, dtype=bool)
        # crowd extension: released agents waiting for their end point to clear
        self.waiting = np.zeros(n, dtype=bool)

    def _watchdog(self, goal_d: F) -> None:
        """Crowd extension: stall the agents without progress for WATCHDOG_STEPS steps."""
        parked = self.arrived | self.waiting
        reset = (goal_d < self.best - PROGRESS_M) | parked | (self.stall >= STALL_STEPS)
        self.best = np.where(reset, goal_d, self.best)
        self.idle = np.where(reset, 0, self.idle + 1)
        self.stall = np.where(self.idle >= WATCHDOG_STEPS, STALL_STEPS, self.stall)

    def _release(self, x: F, y: F, found: tuple[I, I, F]) -> None:
        """Crowd extension: parked agents (arrived or waiting) within R_m of an agent that
        stalls this step are released: no longer arrived, they yield for YIELD_STEPS, heading
        away from it (the sum of the unit vectors from all such agents) where no escape
        heading applies, and cannot arrive until the yield ends; then they wait while a moving
        agent is near their end point (``_wait``). The stalled agent (``pusher``) keeps its
        path heading during its own yield instead of the escape heading: its way is
        clearing."""
        n = x.shape[0]
        parked = self.arrived | self.waiting
        start = (self.stall == STALL_STEPS) & ~parked
        i, j, d = found
        near = d <= self.params.mode_radius_m
        ux = (x[i] - x[j]) / np.maximum(d, 1e-12)
        uy = (y[i] - y[j]) / np.maximum(d, 1e-12)
        to_i = near & start[j] & parked[i]  # i parked, j stalls: i steps away along u
        to_j = near & start[i] & parked[j]
        sx = np.zeros(n)
        sy = np.zeros(n)
        np.add.at(sx, i[to_i], ux[to_i])
        np.add.at(sx, j[to_j], -ux[to_j])
        np.add.at(sy, i[to_i], uy[to_i])
        np.add.at(sy, j[to_j], -uy[to_j])
        rel = np.zeros(n, dtype=bool)
        rel[i[to_i]] = True
        rel[j[to_j]] = True
        self.pusher[j[to_i]] = True
        self.pusher[i[to_j]] = True
        if not np.any(rel):
            return
        push = np.where(np.hypot(sx, sy) > 1e-6, np.arctan2(sy, sx), np.nan)
        self.push = np.where(rel, push, self.push)
        self.arrived &= ~rel
        self.waiting &= ~rel
        self.released |= rel
        self.stall = np.where(rel, STALL_STEPS, self.stall)

    def _wait(self, x: F, y: F, gx: F, gy: F) -> None:
        """Crowd extension: a waiting agent keeps waiting while some moving agent (neither
        arrived nor waiting) is within WAIT_RADIUS_RM R_m of its end point; it stops waiting
        once it has arrived or the end point is clear."""
        self.waiting &= ~self.arrived
        w = np.flatnonzero(self.waiting)
        if w.size == 0:
            return
        n = x.shape[0]
        # the end points of the waiting agents join the grid as points n, n + 1, ...
        i, j, _ = neighbour_pairs(
            np.concatenate((x, gx[w])),
            np.concatenate((y, gy[w])),
            WAIT_RADIUS_RM * self.params.mode_radius_m,
        )
        goal_agent = (i >= n) & (j < n)  # pairs (end point, agent); j < i always
        owner, other = w[i[goal_agent] - n], j[goal_agent]
        moving = ~(self.arrived | self.waiting)
        busy = np.zeros(n, dtype=bool)
        busy[owner[moving[other] & (other != owner)]] = True
        self.waiting &= busy

    def step(self, poses: F) -> StepOutput:
        """One control step (updates the memory in place).

        Args:
            poses: Measured poses, shape (3, N): x [m], y [m], heading [rad].
        """
        p = self.params
        x, y, heading = poses[0], poses[1], poses[2]
        self.theta = update_theta(self.paths, self.theta, x, y)
        past_end = self.theta >= self.paths.theta_end
        psi_pf, y_e = los_headings(self.paths, self.theta, x, y, p.lookahead_m)
        goal_d = np.zeros_like(x)
        if p.crowd:  # extension: arrive at the end point, heading for it past the path's end
            gx, gy, _, _ = self.paths.points(self.paths.theta_end)
            near_end = self.theta >= self.paths.theta_end - p.lookahead_m
            goal_d = np.hypot(gx - x, gy - y)
            self.arrived |= near_end & (goal_d <= ARRIVAL_RADIUS_M) & ~self.released
            homing = past_end & ~self.arrived
            psi_pf = np.where(homing, np.arctan2(gy - y, gx - x), psi_pf)
            self._wait(x, y, gx, gy)
        else:
            self.arrived |= past_end
        parked = self.arrived  # stopped agents (and, with the extension, waiting ones)
        fixed = parked
        stalled = np.zeros_like(fixed)
        found = None
        if p.crowd:
            found = _filter_pairs(x, y, p)
            self._watchdog(goal_d)
            self._release(x, y, found)
            parked = self.arrived | self.waiting
            stalled = self.stall >= STALL_STEPS
            fixed = parked | stalled
            flip = (self.stall == STALL_STEPS) & (self.last_active >= 0)
            self.lam = np.where(flip, -self.lam, self.lam)
            away = escape_headings(x, y, found, p)
            away = np.where(np.isnan(away) & self.released, self.push, away)
            backs = stalled & ~parked & ~np.isnan(away) & ~self.pusher
            psi_pf = np.where(backs, away, psi_pf)
        pairs = _engaged(x, y, p, parked, fixed, stalled, _within(found, p.mode_radius_m))
        moving = np.where(parked, 0.0, p.speed_mps)
        sweeps = 1
        # crowd extension: the circles of eq. (30) ORBIT_BAND_M outside R_s
        orbit = replace(p, safe_radius_m=p.safe_radius_m + ORBIT_BAND_M) if p.crowd else p
        if p.planned:
            plan, sweeps = _planned(
                pairs, psi_pf, heading, moving, self.last_active, self.lam, orbit
            )
        else:
            xy = poses[:2].copy()
            vel = np.zeros_like(xy) if self.last_xy is None else (xy - self.last_xy) / p.dt_s
            self.last_xy = xy
            plan = _plan(pairs, psi_pf, heading, vel, self.last_active, self.lam, orbit)
        active = np.where(parked, PATH_FOLLOWING, plan.active)
        self.last_active = active
        self.lam = plan.lam
        speed = moving
        if found is not None:  # extension: the speed as a set-based degree of freedom
            factor = crowd_speed_factors(poses, plan.psi, parked, *found, p)
            speed = moving * factor
            aligned = np.abs(_wrap(heading - plan.psi)) < STALL_ALIGN_RAD
            slow = (factor < STALL_FACTOR) & ~parked & aligned & ~stalled
            hold = stalled & (self.stall + 1 < STALL_STEPS + YIELD_STEPS)
            self.stall = np.where(slow | hold, self.stall + 1, 0)
            # a released agent whose yield ends waits for its end point to clear (_wait)
            self.waiting |= self.released & (self.stall < STALL_STEPS)
            self.released &= self.stall >= STALL_STEPS
            self.pusher &= self.stall >= STALL_STEPS
        dxi = speed * np.stack((np.cos(plan.psi), np.sin(plan.psi)))  # eq. (50)-(51)
        n_engaged = np.bincount(pairs.i, minlength=x.shape[0]).astype(np.int64)
        return StepOutput(
            dxi=dxi,
            psi_des=plan.psi,
            active=active,
            lam=self.lam.copy(),
            n_engaged=n_engaged,
            theta=self.theta.copy(),
            cross_track=y_e,
            arrived=self.arrived.copy(),
            sweeps=sweeps,
            speed_factor=speed / p.speed_mps,
        )
