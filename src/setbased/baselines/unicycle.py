"""Fleet baselines: the Robotarium's unicycle barrier certificates, and ORCA (pyrvo).

Both share one nominal controller, :class:`PathNominal`: every agent follows its own path
with the line-of-sight law (58) (``psi = gamma_p - atan(y_e / Delta)`` at ``u_des``, the
scenario's speed and lookahead), and stops once its path parameter reaches ``theta_end`` (the
set-based controller's arrival rule). Each baseline then makes the nominal planar velocities
safe its own way and maps them to unicycle commands as the Robotarium does.

* :class:`BarrierController`: ``create_uni_barrier_certificate_with_boundary`` of the
  Robotarium simulator (rps v2.1, ``rps/utilities/barrier_certificates.py``; formulation in
  ``reference/baselines.md``). The nominal velocity goes through ``si_to_uni`` (the
  Robotarium examples' mapping, :func:`setbased.platforms.unicycle.si_to_uni`), then to the
  point ``projection_distance_m`` ahead of each robot, where one QP
  ``min sum |v_i - v_hat_i|^2`` holds, per pair i < j,
  ``-2 dp^T (v_i - v_j) <= gamma h^3`` with ``h = |dp|^2 - (r + 2 d)^2``, per robot and wall
  ``+-v <= 0.4 gamma (wall distance - (r + 2 d) / 2)^3`` (in the arena only), and the
  8-sided speed polygon; the result is mapped back through the projection
  (``v = c vx + s vy``, ``omega = (-s vx + c vy) / d``). Solved with DAQP through
  ``qpsolvers``; a failed QP commands zero velocities (as rps) and is logged.
  Parameters: ``barrier_gain`` 150, ``projection_distance_m`` 0.03 and
  ``magnitude_limit_mps`` min(0.2, robot top speed) as rps; ``safety_radius_m`` defaults to
  the scenario's R_s (rps: 0.12 m), so that axle centres keep R_s, the set-based method's
  radius. Two exact reductions (extension, the solution is the rps QP's): pairs whose
  constraint cannot bind at any feasible velocity are left out, and the QP is solved per
  connected group of interacting robots (the cost and the remaining rows separate).
* :class:`OrcaController`: ORCA (RVO2 C++ through ``pyrvo``): each step the simulator's
  agents are moved to the measured positions, given the nominal velocity as preferred
  velocity, stepped once, and ORCA's new velocity is mapped with ``si_to_uni``
  (``create_si_to_uni_dynamics(linear_velocity_gain=1, angular_velocity_limit=pi)``, the
  reference's mapping). Radius R_s / 2 per agent (pair distance R_s), ``neighbor_dist``
  2 R_m, ``max_neighbors`` 10, ``time_horizon`` 2 s, ``time_horizon_obst`` 2 s, ``max_speed``
  u_des. ORCA is holonomic and knows no arena edge: a unicycle follows its velocity only
  approximately, which is measured, not corrected.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from setbased.contract import FleetCommand, FleetObservation
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import si_to_uni
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.unicycle.setup import Setup, build

__all__ = [
    "BarrierController",
    "BarrierRecord",
    "OrcaController",
    "OrcaRecord",
    "PathNominal",
    "barrier_qp_rows",
]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


class PathNominal:
    """Line-of-sight path following per agent (eq. (58)); stops at the path's end."""

    def __init__(self, setup: Setup) -> None:
        self.setup = setup
        self.speed_mps = setup.params.speed_mps
        self.lookahead_m = setup.params.lookahead_m
        self.reset()

    def reset(self) -> None:
        """Back to the initial path parameters."""
        self.theta = self.setup.theta0.astype(np.float64).copy()
        self.arrived = np.zeros(self.setup.n_agents, dtype=bool)

    def __call__(self, poses: FloatArray) -> FloatArray:
        """Desired planar velocities, shape (2, N), for poses of shape (N, 3)."""
        n = poses.shape[0]
        out = np.zeros((2, n))
        for i, path in enumerate(self.setup.paths):
            x, y = float(poses[i, 0]), float(poses[i, 1])
            if not self.arrived[i]:
                self.theta[i] = path.update_theta(float(self.theta[i]), x, y)
                self.arrived[i] = self.theta[i] >= path.theta_end
            if self.arrived[i]:
                continue
            gamma, y_e = path.cross_track_xy(float(self.theta[i]), x, y)
            psi = gamma - math.atan(y_e / self.lookahead_m)
            out[0, i] = self.speed_mps * math.cos(psi)
            out[1, i] = self.speed_mps * math.sin(psi)
        return out


def _setup(scenario: UnicycleScenario | Setup) -> Setup:
    return scenario if isinstance(scenario, Setup) else build(scenario)


@dataclass(frozen=True)
class BarrierRecord:
    """What the barrier certificate decided in one step.

    Attributes:
        nominal_dxi: Nominal planar velocities, shape (2, N).
        pair_rows: Pair constraints in the QP.
        groups: QPs solved (connected groups of interacting robots).
        failed: True if a QP failed (zero velocities commanded).
        arrived: Agents at their path's end, (N,).
    """

    nominal_dxi: FloatArray
    pair_rows: int
    groups: int
    failed: bool
    arrived: NDArray[np.bool_]


def _cut_distance(radius: float, gain: float, speed: float) -> float:
    """Beyond this projected distance a pair row can never bind: with |v| <= ``speed``
    (8-gon: |v| <= speed / cos(pi / 8)), |2 dp^T (v_i - v_j)| <= 4 |dp| speed' < gamma h^3."""
    top = speed / math.cos(math.pi / 8.0)
    lo, hi = radius, radius + 10.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if gain * (mid * mid - radius * radius) ** 3 > 4.0 * mid * top:
            hi = mid
        else:
            lo = mid
    return hi * 1.01


def barrier_qp_rows(
    points: FloatArray,
    *,
    radius_m: float,
    gain: float,
    magnitude_limit_mps: float,
    boundary: tuple[float, float, float, float] | None,
    pairs: NDArray[np.int64],
) -> tuple[FloatArray, FloatArray]:
    """The rps QP's inequality rows ``G v <= h`` for points (2, N) and the given pairs.

    Variables are ``v = (vx_0, vy_0, vx_1, vy_1, ...)``.
    """
    n = points.shape[1]
    rows = pairs.shape[0] + (4 * n if boundary is not None else 0) + 8 * n
    G = np.zeros((rows, 2 * n))
    h = np.zeros(rows)
    r = 0
    for i, j in pairs.tolist():
        dp = points[:, i] - points[:, j]
        hij = float(dp @ dp) - radius_m**2
        G[r, 2 * i : 2 * i + 2] = -2.0 * dp
        G[r, 2 * j : 2 * j + 2] = 2.0 * dp
        h[r] = gain * hij**3
        r += 1
    if boundary is not None:
        xmin, xmax, ymin, ymax = boundary
        half = radius_m / 2.0
        for k in range(n):
            x, y = points[0, k], points[1, k]
            for a, bound in (
                ((0.0, 1.0), ymax - half - y),
                ((0.0, -1.0), y - ymin - half),
                ((1.0, 0.0), xmax - half - x),
                ((-1.0, 0.0), x - xmin - half),
            ):
                G[r, 2 * k : 2 * k + 2] = a
                h[r] = 0.4 * gain * bound**3
                r += 1
    c8 = math.cos(math.pi / 8.0)
    s2 = 1.0 / math.sqrt(2.0)
    octagon = (
        (1.0, 0.0),
        (s2, s2),
        (0.0, 1.0),
        (-s2, s2),
        (-1.0, 0.0),
        (-s2, -s2),
        (0.0, -1.0),
        (s2, -s2),
    )
    for k in range(n):
        for a in octagon:
            G[r, 2 * k : 2 * k + 2] = a
            h[r] = magnitude_limit_mps * c8
            r += 1
    return G, h


def _groups(n: int, pairs: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in pairs.tolist():
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(k) for k in range(n)])
    return [np.flatnonzero(roots == r) for r in np.unique(roots)]


class BarrierController:
    """The Robotarium's unicycle barrier certificate with the arena boundary (module doc).

    Args:
        scenario: A unicycle scenario (or its built :class:`Setup`).
        safety_radius_m: r of the certificate; None: the scenario's R_s.
        barrier_gain: gamma (rps: 150).
        projection_distance_m: d (rps: 0.03 m).
        magnitude_limit_mps: Speed polygon radius; None: min(0.2, robot top speed).
        boundary: Respect the arena edge; None: when the scenario is in the Robotarium arena.
    """

    def __init__(
        self,
        scenario: UnicycleScenario | Setup,
        *,
        safety_radius_m: float | None = None,
        barrier_gain: float = 150.0,
        projection_distance_m: float = 0.03,
        magnitude_limit_mps: float | None = None,
        boundary: bool | None = None,
    ) -> None:
        self.setup = _setup(scenario)
        robot = self.setup.preset.robot
        self.safety_radius_m = (
            self.setup.params.safe_radius_m if safety_radius_m is None else safety_radius_m
        )
        for name, value in (
            ("safety_radius_m", self.safety_radius_m),
            ("barrier_gain", barrier_gain),
            ("projection_distance_m", projection_distance_m),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidParameterError(name, value, "must be positive and finite")
        self.gain = barrier_gain
        self.d = projection_distance_m
        self.limit = (
            min(0.2, robot.max_linear_speed_mps)
            if magnitude_limit_mps is None
            else magnitude_limit_mps
        )
        use_boundary = self.setup.robotarium if boundary is None else boundary
        self.boundary = (*robot.arena_x_m, *robot.arena_y_m) if use_boundary else None
        self.radius_si = self.safety_radius_m + 2.0 * self.d
        self.cut_m = _cut_distance(self.radius_si, self.gain, self.limit)
        self.nominal = PathNominal(self.setup)

    def reset(self) -> None:
        """Forget the path progress."""
        self.nominal.reset()

    def certify(self, dxu: FloatArray, poses: FloatArray) -> tuple[FloatArray, int, int, bool]:
        """Safe unicycle commands (2, N) for wanted ones, poses (N, 3); rps's ``f(dxu, x)``."""
        from qpsolvers import solve_qp
        from scipy.spatial import cKDTree

        n = poses.shape[0]
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        pts = np.vstack((poses[:, 0] + self.d * c, poses[:, 1] + self.d * s))
        # unicycle -> projected point velocity: p_dot = [c, -d s; s, d c] (v, omega)
        vhat = np.vstack((c * dxu[0] - self.d * s * dxu[1], s * dxu[0] + self.d * c * dxu[1]))
        if n >= 2:
            pairs = np.array(sorted(cKDTree(pts.T).query_pairs(self.cut_m)), dtype=np.int64)
            pairs = pairs.reshape(-1, 2)
        else:
            pairs = np.zeros((0, 2), dtype=np.int64)
        v = np.empty_like(vhat)
        failed = False
        groups = _groups(n, pairs)
        local = np.full(n, -1, dtype=np.int64)
        for members in groups:
            local[members] = np.arange(len(members))
            inside = np.isin(pairs[:, 0], members) if len(pairs) else np.zeros(0, dtype=bool)
            sub_pairs = local[pairs[inside]] if len(pairs) else pairs
            G, h = barrier_qp_rows(
                pts[:, members],
                radius_m=self.radius_si,
                gain=self.gain,
                magnitude_limit_mps=self.limit,
                boundary=self.boundary,
                pairs=sub_pairs,
            )
            m = len(members)
            q = -2.0 * vhat[:, members].T.reshape(-1)
            sol = solve_qp(2.0 * np.eye(2 * m), q, G, h, solver="daqp")
            if sol is None:
                failed = True
                break
            v[:, members] = sol.reshape(m, 2).T
        if failed:
            log.warning("barrier certificate: QP failed, commanding zero velocities")
            return np.zeros((2, n)), len(pairs), len(groups), True
        out = np.vstack((c * v[0] + s * v[1], (-s * v[0] + c * v[1]) / self.d))
        return out, len(pairs), len(groups), False

    def step(self, observation: FleetObservation, /) -> tuple[FleetCommand, BarrierRecord]:
        """One control period."""
        poses = np.asarray(observation.poses, dtype=np.float64)
        dxi = self.nominal(poses)
        dxu = si_to_uni(dxi, poses.T, angular_velocity_limit=self.setup.angular_velocity_limit)
        safe, rows, groups, failed = self.certify(dxu, poses)
        cmd = FleetCommand(v_mps=safe[0].copy(), omega_radps=safe[1].copy())
        return cmd, BarrierRecord(dxi, rows, groups, failed, self.nominal.arrived.copy())


@dataclass(frozen=True)
class OrcaRecord:
    """ORCA's decision in one step: nominal and ORCA velocities, shape (2, N) each."""

    nominal_dxi: FloatArray
    orca_dxi: FloatArray
    arrived: NDArray[np.bool_]


class OrcaController:
    """ORCA (pyrvo) on the nominal path velocities, mapped with ``si_to_uni`` (module doc).

    Args:
        scenario: A unicycle scenario (or its built :class:`Setup`).
        radius_m: Agent radius; None: R_s / 2.
        neighbor_dist_m: None: 2 R_m.
        max_neighbors: Neighbours considered.
        time_horizon_s: Horizon against agents [s].
        angular_velocity_limit_radps: w of ``si_to_uni`` (reference: pi).
    """

    def __init__(
        self,
        scenario: UnicycleScenario | Setup,
        *,
        radius_m: float | None = None,
        neighbor_dist_m: float | None = None,
        max_neighbors: int = 10,
        time_horizon_s: float = 2.0,
        angular_velocity_limit_radps: float = math.pi,
    ) -> None:
        self.setup = _setup(scenario)
        p = self.setup.params
        self.radius_m = p.safe_radius_m / 2.0 if radius_m is None else radius_m
        self.neighbor_dist_m = 2.0 * p.mode_radius_m if neighbor_dist_m is None else neighbor_dist_m
        self.max_neighbors = max_neighbors
        self.time_horizon_s = time_horizon_s
        self.w = angular_velocity_limit_radps
        self.nominal = PathNominal(self.setup)
        self.reset()

    def reset(self) -> None:
        """A fresh RVO simulator with the agents at their start poses."""
        import pyrvo

        self.nominal.reset()
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(self.setup.preset.robot.dt_s)
        sim.set_agent_defaults(
            self.neighbor_dist_m,
            self.max_neighbors,
            self.time_horizon_s,
            self.time_horizon_s,
            self.radius_m,
            self.setup.params.speed_mps,
        )
        for k in range(self.setup.n_agents):
            sim.add_agent((float(self.setup.poses0[0, k]), float(self.setup.poses0[1, k])))
        self.sim = sim

    def step(self, observation: FleetObservation, /) -> tuple[FleetCommand, OrcaRecord]:
        """One control period."""
        poses = np.asarray(observation.poses, dtype=np.float64)
        dxi = self.nominal(poses)
        sim = self.sim
        n = poses.shape[0]
        for i in range(n):
            sim.set_agent_position(i, (float(poses[i, 0]), float(poses[i, 1])))
            sim.set_agent_pref_velocity(i, (float(dxi[0, i]), float(dxi[1, i])))
        sim.do_step()
        orca = np.empty((2, n))
        for i in range(n):
            vel = sim.get_agent_velocity(i)
            orca[0, i], orca[1, i] = vel.x, vel.y
        cmd = si_to_uni(orca, poses.T, angular_velocity_limit=self.w)
        return (
            FleetCommand(v_mps=cmd[0].copy(), omega_radps=cmd[1].copy()),
            OrcaRecord(dxi, orca, self.nominal.arrived.copy()),
        )
