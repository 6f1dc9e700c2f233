"""The surface-vessel closed loop: LOS (28) + Algorithm 4 (3 for one obstacle) + autopilot +
3-DOF (or kinematic) vessel, with every step recorded in preallocated arrays.

Per step ``k`` (``t = k dt``): obstacles move (targets at constant velocity over ground);
the path parameter is updated and (28) gives ``psi_pf``; Algorithm 4 with the COLREGs rule
for a single engaged obstacle (this *is* Algorithm 3) and Algorithm 5 or merging for several
chooses ``psi_des``; the controller and RK4 advance the vessel by ``dt``. The run stops at
``duration_s`` or when the path parameter reaches the path's end. See ``docs/vessel.md``.

Guidance works in the ground frame, like the targets' velocities in ``V_o``: with
``side_slip = "ground"``, ``beta = atan2(v_g, u_g)`` in (28) and (30) and
``U = hypot(u_g, v_g)`` in (38), (42) and Algorithm 5, where ``(u_g, v_g)`` is the body-frame
velocity over ground: the low-pass filtered water-relative ``(u_r, v_r)`` plus the current
seen at the commanded heading (one fixed-point step: the current's share of ``beta`` depends
on the heading). With ``side_slip = "off"``: ``u_des`` and ``v = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from setbased.contract import ProgressFn
from setbased.errors import UnsafeStartError
from setbased.mobile.algorithms import (
    GuidanceMemory,
    GuidanceOutput,
    GuidanceParams,
    algorithm4,
)
from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.merge import merge_engaged
from setbased.mobile.paths import Path
from setbased.platforms.vessel import (
    AutopilotGains,
    GunnerusParams,
    State,
    gunnerus_control,
    gunnerus_step,
    kinematic_step,
)
from setbased.scenarios.vessel import IslandConfig, VesselScenario
from setbased.sim.vessel_outputs import compute_metrics, save_series

__all__ = [
    "COLUMNS",
    "VesselLoop",
    "VesselResult",
    "compute_metrics",
    "remap_active",
    "save_series",
    "simulate",
    "start_state",
]

_NAN = math.nan
_TWO_PI = 2.0 * math.pi

#: Columns of :attr:`VesselResult.record`.
COLUMNS = (
    "t_s",
    "x_m",
    "y_m",
    "psi_rad",
    "u_r_mps",
    "v_r_mps",
    "r_radps",
    "psi_des_rad",
    "psi_pf_rad",
    "theta",
    "cross_track_m",
    "mode",
    "active",
    "lam",
    "situation",
    "k_m",
    "k_feasible",
    "tau_x_n",
    "tau_y_n",
    "tau_n_nm",
    "virtual_x_m",
    "virtual_y_m",
    "virtual_safe_radius_m",
)
_COL = {name: i for i, name in enumerate(COLUMNS)}


@dataclass(frozen=True)
class VesselResult:
    """A finished vessel run (arrays have ``T`` = number of recorded steps rows).

    Attributes:
        scenario: The scenario that was run.
        path: The desired path.
        record: Shape (T, len(COLUMNS)); see :data:`COLUMNS` and :meth:`column`.
        obstacle_xy_m: Obstacle centres, shape (T, n, 2) [m] (islands first, then targets).
        distance_m: ``sigma_a`` per obstacle, shape (T, n) [m].
        names: Obstacle names, length n.
        kinds: ``"island"`` or ``"target"`` per obstacle.
        safe_radius_m, mode_radius_m: ``R_s`` and ``R_m`` per obstacle, shape (n,) [m].
        velocity_ne_mps: Obstacle velocity over ground, shape (n, 2) [m/s].
    """

    scenario: VesselScenario
    path: Path
    record: np.ndarray
    obstacle_xy_m: np.ndarray
    distance_m: np.ndarray
    names: tuple[str, ...]
    kinds: tuple[str, ...]
    safe_radius_m: np.ndarray
    mode_radius_m: np.ndarray
    velocity_ne_mps: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """One recorded series, shape (T,), by its name in :data:`COLUMNS`."""
        return self.record[:, _COL[name]]

    @property
    def steps(self) -> int:
        """Number of recorded steps ``T``."""
        return int(self.record.shape[0])


def _obstacle_table(sc: VesselScenario) -> tuple[list[Any], np.ndarray, np.ndarray]:
    items: list[Any] = [*sc.islands, *sc.targets]
    p0 = np.array(
        [i.center_m if isinstance(i, IslandConfig) else i.position_m for i in items], dtype=float
    ).reshape(-1, 2)
    vel = np.zeros((len(items), 2))
    for j, item in enumerate(items):
        if not isinstance(item, IslandConfig):
            c = math.radians(item.course_deg)
            vel[j] = (item.speed_mps * math.cos(c), item.speed_mps * math.sin(c))
    return items, p0, vel


def start_state(sc: VesselScenario, path: Path) -> tuple[State, float]:
    """Initial vessel state and path parameter (start of the path, on its heading, at speed)."""
    if sc.start_m is None:
        x0, y0 = path.point_xy(path.theta_start)
        theta = path.theta_start
    else:
        x0, y0 = float(sc.start_m[0]), float(sc.start_m[1])
        theta = path.project(x0, y0)
    psi = (
        math.radians(sc.start_heading_deg)
        if sc.start_heading_deg is not None
        else path.gamma_p(theta)
    )
    return (x0, y0, psi, sc.speed_mps, 0.0, 0.0), theta


def _ground_body_velocity(
    psi: float, u_r: float, v_r: float, cur: tuple[float, float]
) -> tuple[float, float]:
    """Body-frame velocity over ground ``(u_g, v_g)`` [m/s]: ``nu_r + R(psi)^T v_c``."""
    c, s = math.cos(psi), math.sin(psi)
    return u_r + c * cur[0] + s * cur[1], v_r - s * cur[0] + c * cur[1]


def remap_active(active_members: tuple[int, ...] | None, members: Sequence[tuple[int, ...]]) -> int:
    """Index of the previously active (merged) obstacle in this step's effective list.

    In merge mode the effective obstacle list is rebuilt every step, so an index kept in
    :class:`~setbased.mobile.GuidanceMemory` may point at another obstacle once groups form
    or break. The active obstacle is identified by its member tuple instead.

    Args:
        active_members: Member indices of the obstacle active in the previous step (None:
            none was active).
        members: This step's member groups (:attr:`MergedObstacles.members`).

    Returns:
        Its index in this step's list, or -1 if that group no longer exists (then
        Algorithm 4 re-latches lambda, line 21).
    """
    if active_members is None:
        return -1
    try:
        return list(members).index(active_members)
    except ValueError:
        return -1


class VesselLoop:
    """The preallocated closed loop of one scenario; :meth:`step` advances it by ``dt``.

    Used by :func:`simulate` and by the benchmark (``setbased bench vessel``), so both time
    exactly the same work: guidance, controller, dynamics and recording.
    """

    def __init__(self, scenario: VesselScenario, *, max_steps: int | None = None) -> None:
        sc = self.scenario = scenario
        self.path = path = sc.path.build()
        items, p0, vel = _obstacle_table(sc)
        self.items, self.p0, self.vel = items, p0, vel
        n = self.n = len(items)
        self.r_s = np.array([i.safe_radius_m for i in items], dtype=float)
        self.r_m = np.array([i.mode_radius_m for i in items], dtype=float)
        self.state, self.theta = start_state(sc, path)
        for j in range(n):
            d = math.hypot(self.state[0] - p0[j, 0], self.state[1] - p0[j, 1])
            if d < self.r_s[j]:
                raise UnsafeStartError(
                    "start_m",
                    self.state[:2],
                    f"inside the safe radius of obstacle {j} ({d:.1f} m < R_s)",
                )
        total = round(sc.duration_s / sc.dt_s) + 1
        self.total = total if max_steps is None else max_steps
        self.rec = np.full((self.total, len(COLUMNS)), np.nan)
        self.obs_xy = np.empty((self.total, n, 2))
        self.dist = np.empty((self.total, n))
        self.params = GuidanceParams(
            lookahead_oa_m=sc.lookahead_oa_m,
            surge_des_mps=sc.speed_mps,
            classifier=sc.colregs_classifier,
            single_rule="colregs",
            k1=sc.k1,
            k2=sc.k2,
        )
        self.gp, self.gains, self.kp = GunnerusParams(), AutopilotGains(), sc.kinematic.build()
        self.dynamic = sc.vessel_model == "gunnerus"
        self.cur = sc.current.velocity_ne_mps
        self.use_slip = sc.side_slip == "ground"
        self.merge = sc.overlap_handling == "merge" and n > 1
        self._p0l, self._vl = p0.tolist(), vel.tolist()
        self._radii = list(zip(self.r_s.tolist(), self.r_m.tolist()))
        self.memory = GuidanceMemory()
        self.u_filt, self.v_filt = self.state[3], self.state[4]  # filtered u_r, v_r
        self._active_members: tuple[int, ...] | None = None
        self._groups: tuple[tuple[int, ...], ...] = ()
        self._alpha_slip = min(1.0, sc.dt_s / sc.side_slip_filter_s)
        self.k = 0

    def step(self) -> bool:
        """Advance one step and record it; returns False once the path's end is reached."""
        k, sc, path, cur = self.k, self.scenario, self.path, self.cur
        t = k * sc.dt_s
        state = self.state
        x, y, psi, u_r, v_r, r = state
        obstacles = [
            ObstacleState(p[0] + v[0] * t, p[1] + v[1] * t, v[0], v[1], rs, rm)
            for p, v, (rs, rm) in zip(self._p0l, self._vl, self._radii)
        ]
        theta = self.theta = path.update_theta(self.theta, x, y)
        gamma, y_e = path.cross_track_xy(theta, x, y)
        u_des = sc.speed_mps
        surge: float | None = None
        v_g = 0.0
        if self.use_slip:
            # over-ground body-frame velocity: the water-relative part first-order filtered
            # (feeding the raw sway back into psi_des excites a sway/yaw loop through the
            # azimuth thruster), plus the known current seen at the present heading; guidance
            # is then consistently in the ground frame, like the targets' velocities in V_o
            a = self._alpha_slip
            self.u_filt += a * (u_r - self.u_filt)
            self.v_filt += a * (v_r - self.v_filt)
            surge, v_g = _ground_body_velocity(psi, self.u_filt, self.v_filt, cur)
            beta = math.atan2(v_g, surge)
        else:
            beta = 0.0
        psi_pf = math.remainder(gamma - math.atan(y_e / sc.lookahead_pf_m) - beta, _TWO_PI)
        virt = (_NAN, _NAN, _NAN)
        considered: Sequence[ObstacleState] = obstacles
        memory = self.memory
        if self.merge:
            merged = merge_engaged(x, y, obstacles, sticky=self._groups)
            self._groups = merged.members
            considered = merged.obstacles
            memory = memory._replace(active=remap_active(self._active_members, merged.members))

        def guide(psi_pf_rad: float, sway_mps: float, surge_mps: float | None) -> GuidanceOutput:
            return algorithm4(
                x_m=x,
                y_m=y,
                psi_rad=psi,
                psi_pf_rad=psi_pf_rad,
                sway_mps=sway_mps,
                obstacles=considered,
                memory=memory,
                params=self.params,
                surge_mps=surge_mps,
            )

        out = guide(psi_pf, v_g, surge)
        if surge is not None and (cur[0] != 0.0 or cur[1] != 0.0):
            # the current's share of beta depends on the heading: evaluate it at the heading
            # just commanded (one fixed-point step towards the heading whose course over
            # ground is the guidance's course)
            surge, v_g = _ground_body_velocity(out.psi_des_rad, self.u_filt, self.v_filt, cur)
            beta = math.atan2(v_g, surge)
            psi_pf = math.remainder(gamma - math.atan(y_e / sc.lookahead_pf_m) - beta, _TWO_PI)
            out = guide(psi_pf, v_g, surge)
        active = out.active
        if self.merge:
            self._active_members = merged.members[active] if active >= 0 else None
        if self.merge and active >= 0:
            members = merged.members[active]
            if len(members) > 1:
                o = merged.obstacles[active]
                virt, active = (o.x_m, o.y_m, o.safe_radius_m), -2
            else:
                active = members[0]
        self.memory = out.memory
        psi_des = out.psi_des_rad
        if self.dynamic:
            tau = gunnerus_control(state, u_des, psi_des, self.gp, self.gains)
            self.state = gunnerus_step(state, tau, sc.dt_s, self.gp, cur)
        else:
            tau = (_NAN, _NAN, _NAN)
            self.state = kinematic_step(state, u_des, psi_des, sc.dt_s, self.kp, cur)
        self.rec[k] = (
            t,
            x,
            y,
            psi,
            u_r,
            v_r,
            r,
            psi_des,
            psi_pf,
            theta,
            y_e,
            out.mode,
            active,
            out.lam,
            out.situation.code,
            out.k_m,
            out.k_feasible,
            *tau,
            *virt,
        )
        oxy, dst = self.obs_xy[k], self.dist[k]
        for j, o in enumerate(obstacles):
            oxy[j, 0], oxy[j, 1] = o.x_m, o.y_m
            dst[j] = math.hypot(x - o.x_m, y - o.y_m)
        self.k = k + 1
        return theta < path.theta_end and self.k < self.total

    def result(self) -> VesselResult:
        """The recorded steps so far as a :class:`VesselResult` (views, no copies)."""
        steps = self.k
        items = self.items
        return VesselResult(
            scenario=self.scenario,
            path=self.path,
            record=self.rec[:steps],
            obstacle_xy_m=self.obs_xy[:steps],
            distance_m=self.dist[:steps],
            names=tuple(i.name or f"obstacle-{j}" for j, i in enumerate(items)),
            kinds=tuple("island" if isinstance(i, IslandConfig) else "target" for i in items),
            safe_radius_m=self.r_s,
            mode_radius_m=self.r_m,
            velocity_ne_mps=self.vel,
        )


def simulate(scenario: VesselScenario, *, progress: ProgressFn | None = None) -> VesselResult:
    """Run a vessel scenario; see the module docstring for the loop.

    Raises:
        UnsafeStartError: the vessel starts inside an obstacle's safe radius.
    """
    loop = VesselLoop(scenario)
    running = True
    while running:
        running = loop.step()
        if progress is not None and loop.k % 500 == 0:
            progress(loop.k, loop.total)
    if progress is not None:
        progress(loop.total, loop.total)
    return loop.result()
