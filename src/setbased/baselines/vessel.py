"""Vessel baselines: pure LOS (no avoidance), Kuwata's COLREGs velocity obstacles, SB-MPC.

All three speak the platform contract (:class:`~setbased.contract.VesselObservation` in,
:class:`~setbased.contract.VesselCommand` out) and share the nominal guidance: line-of-sight
path following on the scenario's path, eq. (28) with the side-slip term from the observed
velocity over ground, ``psi_pf = gamma_p - atan(y_e / Delta) - atan2(v, u)``, at the scenario's
``speed_mps`` and ``lookahead_pf_m``. Targets are straight-line predictions from the observed
positions and velocities; each target's safe radius R_s and mode radius R_m come from the
scenario (the set-based method's radii).

* ``"none"`` (:class:`LosController`): the nominal guidance, nothing else: the control case.
* ``"vo"`` (:class:`VelocityObstacleController`): Kuwata, Wolf, Zarzhitsky, Huntsberger,
  "Safe maritime autonomous navigation with COLREGS, using velocity obstacles", IEEE JOE
  39(1), 2014, as in the NTNU COLAV simulator (``core/colav/kuwata_vo_alg``; parameters in
  ``reference/baselines.md``). Candidate velocities: headings within +-120 deg of the present
  heading in 2.5 deg steps times speeds 0 to ``speed_mps`` in 0.5 m/s steps (the published
  grid goes to 10 m/s; here the scenario's cruise speed is the top, so every baseline has the
  same top speed as the set-based method). Cost: 1000 if the candidate's relative velocity
  brings the target within R_s (the buffered VO radius, published: d_min 20 m) within
  ``t_max_s`` (published: 60 s); 100 if it lies in the COLREGs-forbidden half plane (passing
  the target on the own starboard side) against a target within R_m in a head-on, overtaking
  or crossing-from-starboard situation; plus ``|v - v_pref|`` [m/s]. Situations by the
  published sectors: head-on if the course difference is within 15 deg of reciprocal, else
  overtaken if the target's relative bearing exceeds 112 deg, overtaking if the own ship's
  bearing from the target exceeds 112 deg, else crossing from starboard or port.
* ``"sbmpc"`` (:class:`SbMpcController`): Johansen, Perez, Cristofaro, "Ship collision
  avoidance and COLREGS compliance using simulation-based control behavior selection with
  predictive hazard assessment", IEEE T-ITS 17(12), 2016, with the NTNU COLAV simulator's
  ``core/colav/sbmpc`` constants: course offsets -90 to 90 deg in 15 deg steps, speed factors
  {0, 0.5, 1}, horizon 300 s sampled every 5 s, P = 1, Q = 4, K_coll = 0.5, kappa = 3,
  K_P = 2.5, K_chi = 1.3, K_dP = 2, K_dchi = 0.9 (starboard) / 1.2 (port), PHI_AH = 68.5 deg,
  PHI_OT = 68.5 deg, PHI_HO = 22.5 deg, PHI_CR = 68.5 deg; d_safe = R_s, d_close = d_init =
  R_m of each target (published d_safe 40 m and d_close 200-1000 m, for small ships). The own
  ship is predicted on a straight line at the offset course and scaled speed (as the
  reference); the behaviour is re-chosen every ``replan_s`` = 5 s and held in between. The
  ship-size factors of the reference's collision cost (own and target lengths) are 1 here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from setbased.contract import VesselCommand, VesselObservation
from setbased.mobile.paths import Path
from setbased.scenarios.vessel import VesselScenario

__all__ = [
    "LosController",
    "LosGuidance",
    "LosRecord",
    "SbMpcController",
    "SbMpcRecord",
    "VelocityObstacleController",
    "VoRecord",
    "kuwata_situation",
]

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return math.remainder(a, _TWO_PI)


@dataclass(frozen=True)
class LosRecord:
    """Nominal guidance of one step: path parameter, cross-track error [m], LOS heading."""

    theta: float
    cross_track_m: float
    psi_los_rad: float


class LosGuidance:
    """The nominal LOS guidance every vessel baseline shares (eq. (28)).

    Args:
        scenario: The vessel scenario (path, speed, lookahead, target radii).
    """

    def __init__(self, scenario: VesselScenario) -> None:
        self.scenario = scenario
        self.path: Path = scenario.path.build()
        self.speed_mps = scenario.speed_mps
        self.lookahead_m = scenario.lookahead_pf  # the file's value or the derived default
        self.safe_radius_m = np.array([t.safe_radius_m for t in scenario.targets])
        self.mode_radius_m = np.array([t.mode_radius_m for t in scenario.targets])
        self.reset()

    def reset(self) -> None:
        """Forget the path progress."""
        self.theta: float | None = None

    def nominal(self, observation: VesselObservation) -> LosRecord:
        """The LOS heading of eq. (28) for this observation (updates the path parameter)."""
        x, y, _psi = (float(v) for v in observation.eta)
        u, v = float(observation.nu[0]), float(observation.nu[1])
        if self.theta is None:
            self.theta = self.path.project(x, y)
        self.theta = self.path.update_theta(self.theta, x, y)
        gamma, y_e = self.path.cross_track_xy(self.theta, x, y)
        beta = math.atan2(v, u) if abs(u) > 1e-6 else 0.0
        psi = _wrap(gamma - math.atan(y_e / self.lookahead_m) - beta)
        return LosRecord(self.theta, y_e, psi)


class LosController(LosGuidance):
    """Pure LOS path following (eq. (28)), no collision avoidance: the control case."""

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, LosRecord]:
        """One guidance step."""
        rec = self.nominal(observation)
        return VesselCommand(surge_mps=self.speed_mps, heading_rad=rec.psi_los_rad), rec


def kuwata_situation(
    own_xy: FloatArray, own_psi: float, own_v: FloatArray, tgt_xy: FloatArray, tgt_v: FloatArray
) -> str:
    """Kuwata et al.'s classification: ``head-on``, ``overtaking``, ``overtaken``,
    ``crossing-starboard`` (target from starboard: give way), ``crossing-port``."""
    tgt_course = math.atan2(tgt_v[1], tgt_v[0]) if float(np.hypot(*tgt_v)) > 1e-6 else own_psi
    own_course = math.atan2(own_v[1], own_v[0]) if float(np.hypot(*own_v)) > 1e-6 else own_psi
    if abs(_wrap(tgt_course - own_course - math.pi)) < math.radians(15.0):
        return "head-on"
    d = tgt_xy - own_xy
    bearing = _wrap(math.atan2(d[1], d[0]) - own_psi)  # target seen from the own ship
    back = _wrap(math.atan2(-d[1], -d[0]) - tgt_course)  # own ship seen from the target
    if abs(bearing) > math.radians(112.0):
        return "overtaken"
    if abs(back) > math.radians(112.0):
        return "overtaking"
    return "crossing-starboard" if bearing > 0.0 else "crossing-port"


@dataclass(frozen=True)
class VoRecord:
    """The VO decision: chosen course [rad] and speed [m/s], its cost, the LOS guidance."""

    course_rad: float
    speed_mps: float
    cost: float
    los: LosRecord


class VelocityObstacleController(LosGuidance):
    """Kuwata et al. 2014 velocity obstacles with COLREGs (module docstring).

    Args:
        scenario: The vessel scenario.
        t_max_s: Look-ahead of the collision cone [s] (published: 60 s for small craft; at
            ship scale, R_s = 200 m and 8 m/s closing, 60 s let head-on runs enter R_s).
        buffer_ratio: The cone's radius is R_s (1 + buffer_ratio) (Kuwata's buffered VO).
        heading_span_deg: Candidate headings within +- this of the present heading.
        heading_step_deg: Heading grid step.
        speed_step_mps: Speed grid step.
    """

    def __init__(
        self,
        scenario: VesselScenario,
        *,
        t_max_s: float = 120.0,
        buffer_ratio: float = 0.1,
        heading_span_deg: float = 120.0,
        heading_step_deg: float = 2.5,
        speed_step_mps: float = 0.5,
    ) -> None:
        super().__init__(scenario)
        self.t_max_s = t_max_s
        self.cone_radius_m = self.safe_radius_m * (1.0 + buffer_ratio)
        n_h = round(2 * heading_span_deg / heading_step_deg) + 1
        self.offsets = np.radians(np.linspace(-heading_span_deg, heading_span_deg, n_h))
        speeds = np.arange(0.0, self.speed_mps + 1e-9, speed_step_mps)
        self.speeds = np.unique(np.append(speeds, self.speed_mps))

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, VoRecord]:
        """One guidance step: the cheapest candidate velocity."""
        los = self.nominal(observation)
        x, y, psi = (float(v) for v in observation.eta)
        own = np.array([x, y])
        u, v = float(observation.nu[0]), float(observation.nu[1])
        c, s = math.cos(psi), math.sin(psi)
        own_v = np.array([u * c - v * s, u * s + v * c])
        courses = (psi + self.offsets)[:, None] * np.ones((1, self.speeds.size))
        speeds = np.ones((self.offsets.size, 1)) * self.speeds[None, :]
        vn, ve = speeds * np.cos(courses), speeds * np.sin(courses)
        pref = np.array([math.cos(los.psi_los_rad), math.sin(los.psi_los_rad)]) * self.speed_mps
        cost = np.hypot(vn - pref[0], ve - pref[1])
        for j in range(observation.target_positions_ne_m.shape[0]):
            p = observation.target_positions_ne_m[j] - own
            vt = observation.target_velocities_ne_mps[j]
            wn, we = vn - vt[0], ve - vt[1]  # own velocity relative to the target
            w2 = np.maximum(wn * wn + we * we, 1e-12)
            t_star = np.clip((p[0] * wn + p[1] * we) / w2, 0.0, self.t_max_s)
            miss = np.hypot(p[0] - wn * t_star, p[1] - we * t_star)
            rs = self.cone_radius_m[j]
            # published: 1000 inside the cone; extension: + 1000 x the depth of the predicted
            # intrusion, so that when every candidate collides the least bad one is chosen
            cost = cost + np.where(miss < rs, 1000.0 * (1.0 + (rs - miss) / rs), 0.0)
            if float(np.hypot(*p)) < self.mode_radius_m[j]:
                sit = kuwata_situation(own, psi, own_v, own + p, vt)
                if sit in ("head-on", "overtaking", "crossing-starboard"):
                    # forbidden: relative velocity left of the line of sight (target passed
                    # on the own starboard side); NED cross product p x w < 0
                    cost = cost + 100.0 * ((p[0] * we - p[1] * wn) < 0.0)
        i, k = np.unravel_index(int(np.argmin(cost)), cost.shape)
        course, speed = float(courses[i, k]), float(speeds[i, k])
        rec = VoRecord(_wrap(course), speed, float(cost[i, k]), los)
        return VesselCommand(surge_mps=speed, heading_rad=_wrap(course)), rec


@dataclass(frozen=True)
class SbMpcRecord:
    """The SB-MPC decision: course offset [rad], speed factor, its cost, the LOS guidance."""

    course_offset_rad: float
    speed_factor: float
    cost: float
    los: LosRecord


class SbMpcController(LosGuidance):
    """Scenario-based MPC of Johansen et al. 2016 (module docstring for the constants).

    Args:
        scenario: The vessel scenario.
        horizon_s: Prediction horizon [s].
        sample_s: Prediction sample time [s].
        replan_s: Time between behaviour choices [s].
    """

    OFFSETS_DEG = (
        -90.0,
        -75.0,
        -60.0,
        -45.0,
        -30.0,
        -15.0,
        0.0,
        15.0,
        30.0,
        45.0,
        60.0,
        75.0,
        90.0,
    )
    SPEED_FACTORS = (0.0, 0.5, 1.0)
    P, Q, K_COLL, KAPPA = 1.0, 4.0, 0.5, 3.0
    K_P, K_CHI, K_DP, K_DCHI_SB, K_DCHI_P = 2.5, 1.3, 2.0, 0.9, 1.2
    PHI_AH, PHI_OT, PHI_HO, PHI_CR = (math.radians(a) for a in (68.5, 68.5, 22.5, 68.5))

    def __init__(
        self,
        scenario: VesselScenario,
        *,
        horizon_s: float = 300.0,
        sample_s: float = 5.0,
        replan_s: float = 5.0,
    ) -> None:
        super().__init__(scenario)
        self.t = np.arange(1, round(horizon_s / sample_s) + 1) * sample_s
        self.replan_s = replan_s

    def reset(self) -> None:
        """Forget the path progress and the last behaviour."""
        super().reset()
        self.last_offset, self.last_factor = 0.0, 1.0
        self.next_plan_s = -math.inf
        self._last_cost = 0.0

    def _cost(
        self, own: FloatArray, chi: float, u: float, obs: VesselObservation, offset: float, f: float
    ) -> float:
        t = self.t
        vs = np.array([math.cos(chi), math.sin(chi)]) * u
        traj = own[None, :] + t[:, None] * vs[None, :]
        worst = 0.0
        for j in range(obs.target_positions_ne_m.shape[0]):
            vo = obs.target_velocities_ne_mps[j]
            if float(np.hypot(*(obs.target_positions_ne_m[j] - own))) > self.mode_radius_m[j]:
                continue  # beyond d_init
            tgt = obs.target_positions_ne_m[j][None, :] + t[:, None] * vo[None, :]
            d = tgt - traj
            dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
            close = dist < self.mode_radius_m[j]
            d_safe = self.safe_radius_m[j]
            risk = np.where(dist < d_safe, (1.0 / t**self.P) * (d_safe / dist) ** self.Q, 0.0)
            coll = self.K_COLL * float(np.sum((vs - vo) ** 2))
            nv_s, nv_o = float(np.hypot(*vs)), float(np.hypot(*vo))
            dot = float(vs @ vo)
            phi = np.remainder(np.arctan2(d[:, 1], d[:, 0]) - chi + math.pi, _TWO_PI) - math.pi
            psi_rel = _wrap(math.atan2(vo[1], vo[0]) - chi) if nv_o > 1e-6 else 0.0
            overtaken = dot > math.cos(self.PHI_OT) * nv_s * nv_o and nv_s < nv_o
            starboard = phi >= 0.0
            head_on = (
                nv_o > 0.05
                and dot < -math.cos(self.PHI_HO) * nv_s * nv_o
                and dot > math.cos(self.PHI_AH) * nv_s
            )
            crossing = dot < math.cos(self.PHI_CR) * nv_s * nv_o and psi_rel < 0.0
            mu = close & ((starboard & head_on) | (crossing & starboard & (not overtaken)))
            h0 = coll * risk + self.KAPPA * mu
            worst = max(worst, float(np.max(h0)))
        d_chi = offset - self.last_offset
        k_dchi = self.K_DCHI_SB if d_chi > 0 else self.K_DCHI_P
        h2 = (
            self.K_P * (1.0 - f)
            + self.K_CHI * offset**2
            + self.K_DP * abs(self.last_factor - f)
            + k_dchi * d_chi**2
        )
        return worst + h2

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, SbMpcRecord]:
        """One guidance step (a new behaviour every ``replan_s``)."""
        los = self.nominal(observation)
        if observation.t_s >= self.next_plan_s:
            own = np.array([float(observation.eta[0]), float(observation.eta[1])])
            best = (math.inf, 0.0, 1.0)
            for off_deg in self.OFFSETS_DEG:
                off = math.radians(off_deg)
                chi = los.psi_los_rad + off
                for f in self.SPEED_FACTORS:
                    c = self._cost(own, chi, f * self.speed_mps, observation, off, f)
                    if c < best[0]:
                        best = (c, off, f)
            self._last_cost, self.last_offset, self.last_factor = best
            self.next_plan_s = observation.t_s + self.replan_s - 1e-9
        heading = _wrap(los.psi_los_rad + self.last_offset)
        rec = SbMpcRecord(self.last_offset, self.last_factor, self._last_cost, los)
        return VesselCommand(surge_mps=self.last_factor * self.speed_mps, heading_rad=heading), rec
