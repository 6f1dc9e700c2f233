"""Metrics and series files of a vessel run (``metrics.json``, ``series.npz``).

The metrics keys are listed in ``docs/vessel.md``. Encounter figures as COLAV simulators
report them: per obstacle the minimum range and its time, the depth of any
safe-radius violation, DCPA/TCPA of the encounter as it stood when the obstacle was first
engaged (the vessel first inside its ``R_m``; at ``t = 0`` if never): straight-line
extrapolation of the relative position and the relative velocity over ground at that moment,
i.e. how severe the encounter was when avoidance could start. Then the COLREGs situation and
the direction (lambda) of every avoidance activation of that obstacle (``situations``,
``directions``) and of the first one (``situation``, ``direction``).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any, ClassVar

import numpy as np

from setbased.mobile.colregs import Situation
from setbased.mobile.paths import Path
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.metrics import count_below, count_mode_switches, time_in_mode
from setbased.sim.results import SimulationResult
from setbased.vessel.derived import evasion_action_radius_m, min_mode_margin_m
from setbased.vessel.evaluation import TargetJudgement, judge_target

__all__ = ["SERIES", "VesselResult", "compute_metrics", "judge_colregs", "save_series"]

#: The per-step series of :class:`VesselResult`, in ``series.npz`` and ``to_dataframe()``.
SERIES = (
    "t_s",
    "x_m",
    "y_m",
    "psi_rad",
    "u_r_mps",
    "v_r_mps",
    "r_radps",
    "surge_des_mps",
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


@dataclass(frozen=True)
class VesselResult(SimulationResult):
    """A finished vessel run; every series has ``T`` (recorded steps) entries.

    Attributes:
        scenario: The scenario that was run.
        path: The desired path.
        controller: Name of the controller that ran (``"setbased"`` or a baseline).
        t_s: Time [s].
        x_m, y_m, psi_rad: Own pose (north, east, heading) [m, m, rad].
        u_r_mps, v_r_mps, r_radps: Water-relative surge, sway [m/s] and yaw rate [rad/s].
        surge_des_mps, psi_des_rad: The command (surge and heading references).
        psi_pf_rad: LOS heading of eq. (28) [rad] (NaN for a baseline).
        theta: Path parameter.
        cross_track_m: ``y_e`` [m].
        mode: 0 path following, 1 collision avoidance.
        active: Active obstacle (-1 none, -2 a virtual obstacle).
        lam: Direction lambda (meaningful in avoidance).
        situation: COLREGs situation code (order of :class:`~setbased.mobile.Situation`).
        k_m: ``k`` of (36)-(40) [m]; k_feasible: 1 exact, 0 saturated.
        tau_x_n, tau_y_n, tau_n_nm: Thruster forces (NaN for the kinematic model).
        virtual_x_m, virtual_y_m, virtual_safe_radius_m: Active virtual obstacle (or NaN).
        obstacle_xy_m: Obstacle centres, shape (T, n, 2) [m] (islands first, then targets).
        distance_m: ``sigma_a`` per obstacle, shape (T, n) [m].
        names: Obstacle names, length n.
        kinds: ``"island"`` or ``"target"`` per obstacle.
        safe_radius_m, mode_radius_m: ``R_s`` and ``R_m`` per obstacle, shape (n,) [m].
        velocity_ne_mps: Obstacle velocity over ground, shape (n, 2) [m/s].
    """

    platform: ClassVar[str] = "vessel"

    scenario: VesselScenario
    path: Path
    controller: str
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    psi_rad: np.ndarray
    u_r_mps: np.ndarray
    v_r_mps: np.ndarray
    r_radps: np.ndarray
    surge_des_mps: np.ndarray
    psi_des_rad: np.ndarray
    psi_pf_rad: np.ndarray
    theta: np.ndarray
    cross_track_m: np.ndarray
    mode: np.ndarray
    active: np.ndarray
    lam: np.ndarray
    situation: np.ndarray
    k_m: np.ndarray
    k_feasible: np.ndarray
    tau_x_n: np.ndarray
    tau_y_n: np.ndarray
    tau_n_nm: np.ndarray
    virtual_x_m: np.ndarray
    virtual_y_m: np.ndarray
    virtual_safe_radius_m: np.ndarray
    obstacle_xy_m: np.ndarray
    distance_m: np.ndarray
    names: tuple[str, ...]
    kinds: tuple[str, ...]
    safe_radius_m: np.ndarray
    mode_radius_m: np.ndarray
    velocity_ne_mps: np.ndarray

    @property
    def steps(self) -> int:
        """Number of recorded steps ``T``."""
        return int(self.t_s.shape[0])

    def series(self) -> dict[str, np.ndarray]:
        """The per-step series of :data:`SERIES` by name, each shape (T,)."""
        return {name: getattr(self, name) for name in SERIES}

    def metrics(self) -> dict[str, Any]:
        """The run's metrics (:func:`compute_metrics`, ``metrics.json``)."""
        return compute_metrics(self)

    def to_dataframe(self) -> Any:
        """A ``pandas.DataFrame`` with one row per step: the :data:`SERIES` columns, then per
        obstacle ``<name>.north_m``, ``<name>.east_m`` and ``<name>.distance_m``."""
        pd = importlib.import_module("pandas")  # the table library, imported when used
        cols: dict[str, np.ndarray] = self.series()
        for j, name in enumerate(self.names):
            cols[f"{name}.north_m"] = self.obstacle_xy_m[:, j, 0]
            cols[f"{name}.east_m"] = self.obstacle_xy_m[:, j, 1]
            cols[f"{name}.distance_m"] = self.distance_m[:, j]
        return pd.DataFrame(cols)


#: Safe-set violations count steps more than this far inside some ``R_s`` [m].
VIOLATION_TOLERANCE_M = 1.0
#: The vessel counts as back on its path when the final |cross-track error| is below this [m].
REJOIN_TOLERANCE_M = 10.0
#: ``crosstrack_rms_after_rejoin_m`` starts once |y_e| is within this band [m].
REJOIN_BAND_M = 5.0

_SITUATIONS = list(Situation)


def _cpa(p_rel: np.ndarray, v_rel: np.ndarray) -> tuple[float, float]:
    """DCPA [m] and TCPA [s] (>= 0) for relative position and velocity."""
    w2 = float(v_rel @ v_rel)
    tcpa = max(0.0, -float(p_rel @ v_rel) / w2) if w2 > 1e-12 else 0.0
    return float(np.hypot(*(p_rel + v_rel * tcpa))), tcpa


def _arc_length(res: VesselResult, theta0: float, theta1: float) -> float:
    thetas = np.linspace(theta0, theta1, 2001)
    pts = res.path.points(thetas)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def _shortest_dwell_s(mode: np.ndarray, dt: float) -> float | None:
    change = np.flatnonzero(mode[1:] != mode[:-1]) + 1
    if len(change) < 2:
        return None
    return float(np.min(np.diff(change)) * dt)  # completed dwell periods only


def _rms_after_rejoin(mode: np.ndarray, y_e: np.ndarray) -> float | None:
    """RMS of ``y_e`` [m] from the first step within :data:`REJOIN_BAND_M` of the path after
    the last return to path following (the start if avoidance never ran) to the end; None if
    the run ends in avoidance or never comes that close after the last return."""
    if mode[-1] != 0:
        return None
    back = np.flatnonzero((mode[1:] == 0) & (mode[:-1] != 0)) + 1
    start = int(back[-1]) if len(back) else 0
    near = np.flatnonzero(np.abs(y_e[start:]) <= REJOIN_BAND_M)
    if not len(near):
        return None
    tail = y_e[start + int(near[0]) :]
    return float(np.sqrt(np.mean(tail**2)))


def judge_colregs(result: VesselResult) -> list[TargetJudgement]:
    """COLREGs verdict per target ship (:mod:`setbased.vessel.evaluation`)."""
    res, sc = result, result.scenario
    own = np.stack((res.x_m, res.y_m), axis=1)
    if res.steps > 1:
        speed = np.hypot(*np.gradient(own, res.t_s, axis=0).T)
    else:
        speed = np.full(res.steps, sc.speed_mps)
    turning = sc.turning()
    out = []
    is_target = np.array([k == "target" for k in res.kinds], dtype=bool)
    engaged = (res.distance_m <= res.mode_radius_m[None, :]) & is_target[None, :]
    for j, kind in enumerate(res.kinds):
        if kind != "target":
            continue
        u_o = float(np.hypot(*res.velocity_ne_mps[j]))
        margin = min_mode_margin_m(  # the guidance's stand-on action radius (its fastest
            speed_mps=sc.speed_mps + sc.current.speed_mps,  # ground speed)
            target_speed_mps=u_o,
            turning=turning,
            lookahead_oa_m=sc.lookahead_oa,
        )
        r_s, r_m = float(res.safe_radius_m[j]), float(res.mode_radius_m[j])
        act = r_s + margin
        if sc.evades(u_o):  # a faster ship is evaded (rules item 13)
            act = evasion_action_radius_m(
                safe_radius_m=r_s,
                speed_mps=sc.speed_mps - sc.current.speed_mps,
                target_speed_mps=u_o,
                turning=turning,
            )
        out.append(
            judge_target(
                name=res.names[j],
                t_s=res.t_s,
                own_xy_m=own,
                psi_rad=res.psi_rad,
                speed_mps=speed,
                target_xy_m=res.obstacle_xy_m[:, j],
                target_velocity_ne_mps=res.velocity_ne_mps[j],
                safe_radius_m=r_s,
                mode_radius_m=r_m,
                action_radius_m=min(r_m, act),
                others_engaged=np.delete(engaged, j, axis=1).any(axis=1),
                psi_des_rad=res.psi_des_rad,
            )
        )
    return out


def compute_metrics(result: VesselResult) -> dict[str, Any]:
    """JSON-ready metrics of a vessel run (common keys first)."""
    res, sc = result, result.scenario
    dt = sc.dt_s
    mode = res.mode
    active = res.active.astype(int)
    lam = res.lam
    sit = res.situation.astype(int)
    y_e = res.cross_track_m
    clearance = res.distance_m - res.safe_radius_m[None, :]
    x, y, psi = res.x_m, res.y_m, res.psi_rad
    metrics: dict[str, Any] = {
        "scenario": sc.name,
        "platform": "vessel",
        "steps": res.steps,
        "controller": res.controller,
        "duration_s": float(res.t_s[-1]),
        "min_clearance_m": float(np.min(clearance)) if clearance.size else None,
        "safe_set_violations": count_below(clearance, -VIOLATION_TOLERANCE_M)
        if clearance.size
        else 0,
        "safe_set_violation_tolerance_m": VIOLATION_TOLERANCE_M,
        # Changes of the active avoidance task (path following = -1), as on every platform.
        "mode_switches": count_mode_switches(np.where(mode == 1, active, -1)),
        "time_in_avoidance_s": time_in_mode(mode == 1, dt),
    }
    u_r, v_r = res.u_r_mps, res.v_r_mps
    cur = np.array(sc.current.velocity_ne_mps)
    obstacles = []
    for j, name in enumerate(res.names):
        d = res.distance_m[:, j]
        i_min = int(np.argmin(d))
        inside = np.flatnonzero(d <= res.mode_radius_m[j])
        i_ref = int(inside[0]) if len(inside) else 0  # first engaged, else t = 0
        c, s_ = math.cos(psi[i_ref]), math.sin(psi[i_ref])
        own_v = cur + np.array([u_r[i_ref] * c - v_r[i_ref] * s_, u_r[i_ref] * s_ + v_r[i_ref] * c])
        p_rel = np.array([x[i_ref], y[i_ref]]) - res.obstacle_xy_m[i_ref, j]
        dcpa, tcpa = _cpa(p_rel, own_v - res.velocity_ne_mps[j])
        mine = ((active == j) & (mode == 1)).astype(int)
        starts_at = np.flatnonzero(np.diff(np.concatenate(([0], mine))) == 1)
        first = int(starts_at[0]) if len(starts_at) else None
        obstacles.append(
            {
                "name": name,
                "kind": res.kinds[j],
                "safe_radius_m": float(res.safe_radius_m[j]),
                "mode_radius_m": float(res.mode_radius_m[j]),
                "min_distance_m": float(d[i_min]),
                "time_of_min_distance_s": float(i_min * dt),
                "violation_depth_m": max(0.0, float(res.safe_radius_m[j] - d[i_min])),
                "dcpa_m": dcpa,
                "tcpa_s": tcpa,
                "cpa_reference_time_s": float(i_ref * dt),
                "avoidance_activations": len(starts_at),
                "situations": [_SITUATIONS[sit[i]].value for i in starts_at],
                "directions": [int(lam[i]) for i in starts_at],
                "situation": _SITUATIONS[sit[first]].value if first is not None else None,
                "direction": int(lam[first]) if first is not None else None,
                "direction_name": (
                    ("clockwise" if lam[first] > 0 else "counter-clockwise")
                    if first is not None
                    else None
                ),
            }
        )
    metrics["obstacles"] = obstacles
    virtual = np.flatnonzero(active == -2)
    metrics["virtual_obstacle_steps"] = len(virtual)
    pf = mode == 0
    # all path-following steps: includes the initial approach and each return to the path
    metrics["crosstrack_rms_m"] = float(np.sqrt(np.mean(y_e[pf] ** 2))) if pf.any() else None
    metrics["crosstrack_rms_after_rejoin_m"] = _rms_after_rejoin(mode, y_e)
    metrics["max_crosstrack_m"] = float(np.max(np.abs(y_e)))
    metrics["final_crosstrack_m"] = float(abs(y_e[-1]))
    metrics["rejoined_path"] = bool(abs(y_e[-1]) < REJOIN_TOLERANCE_M and mode[-1] == 0)
    travelled = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    theta = res.theta
    metrics["travelled_m"] = travelled
    metrics["extra_path_length_m"] = travelled - _arc_length(res, theta[0], theta[-1])
    metrics["shortest_dwell_s"] = _shortest_dwell_s(mode, dt)
    metrics["k_saturated_steps"] = int(np.count_nonzero(res.k_feasible == 0.0))
    metrics["reached_path_end"] = bool(theta[-1] >= res.path.theta_end)
    judged = judge_colregs(res)
    metrics["colregs"] = [j.as_dict() for j in judged]
    metrics["colregs_passed"] = sum(j.passed for j in judged)
    metrics["colregs_failed"] = sum(not j.passed for j in judged)
    return metrics


def save_series(result: VesselResult, out_dir: FsPath) -> list[FsPath]:
    """Write ``series.npz`` (keys in ``docs/vessel.md``); returns the written paths."""
    res = result
    arrays: dict[str, Any] = res.series()
    arrays.update(
        obstacle_xy_m=res.obstacle_xy_m,
        distance_m=res.distance_m,
        safe_radius_m=res.safe_radius_m,
        mode_radius_m=res.mode_radius_m,
        obstacle_names=np.array(res.names, dtype=str),
        path_xy_m=res.path.points(np.linspace(res.path.theta_start, res.path.theta_end, 1000)),
    )
    out = out_dir / "series.npz"
    np.savez_compressed(out, **arrays)
    return [out]
