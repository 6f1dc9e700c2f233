"""Scenario to assembly for the vessel simulator, and its recorder.

:func:`build` maps a validated :class:`~setbased.scenarios.vessel.VesselScenario` to the
set-based :class:`~setbased.vessel.VesselGuidanceController` (or the baseline named by the
scenario's ``controller`` key, resolved lazily with ``setbased.baselines.make_controller``,
or a controller given by the caller) and a :class:`~setbased.platforms.vessel.VesselPlant`;
:class:`VesselRecorder` records a run into preallocated arrays and makes its
:class:`~setbased.sim.vessel_outputs.VesselResult`. Both loops use them: the reference loop
(:func:`setbased.sim.vessel.simulate`) and the compiled one (:mod:`setbased.sim.vessel_batch`,
which builds its inputs from the same assembly and its results with the same recorder).
Re-exported by :mod:`setbased.sim.vessel`.
"""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np

from setbased.contract import Assembly, Controller, VesselCommand, VesselObservation
from setbased.errors import UnsafeStartError
from setbased.mobile.colregs import Situation
from setbased.mobile.paths import Path
from setbased.platforms.vessel import (
    GunnerusParams,
    State,
    VesselPlant,
    VesselState,
)
from setbased.scenarios.vessel import IslandConfig, VesselScenario, obstacle_names
from setbased.sim.vessel_outputs import SERIES, VesselResult
from setbased.vessel.controller import (
    IslandSpec,
    TargetSpec,
    VesselGuidanceController,
    VesselGuidanceParams,
    VesselGuidanceRecord,
)

__all__ = ["VesselAssembly", "VesselRecorder", "build", "check", "make_controller", "start_state"]

#: What :func:`build` returns.
VesselAssembly = Assembly[VesselState, VesselObservation, VesselCommand, Any]

_NAN = math.nan
_COL = {name: i for i, name in enumerate(SERIES)}
_BLOCK = 256  # steps staged per copy into the recorder's arrays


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


def _target_kinematics(sc: VesselScenario) -> tuple[list[list[float]], list[list[float]]]:
    pos, vel = [], []
    for t in sc.targets:
        c = math.radians(t.course_deg)
        pos.append([float(t.position_m[0]), float(t.position_m[1])])
        vel.append([t.speed_mps * math.cos(c), t.speed_mps * math.sin(c)])
    return pos, vel


def make_controller(sc: VesselScenario, path: Path | None = None) -> VesselGuidanceController:
    """The set-based guidance controller a scenario describes."""
    params = VesselGuidanceParams(
        surge_des_mps=sc.speed_mps,
        dt_s=sc.dt_s,
        lookahead_pf_m=sc.lookahead_pf,
        lookahead_oa_m=sc.lookahead_oa,
        classifier=sc.colregs_classifier,
        overlap_handling=sc.overlap_handling,
        side_slip=sc.side_slip,
        side_slip_filter_s=sc.side_slip_filter_s,
        k1=sc.k1,
        k2=sc.k2,
        rules=sc.rules,
        approach=sc.approach,
        min_dwell_s=sc.min_dwell_s,
        turning=sc.turning(),
        evade_above_mps=sc.evade_above_mps,
        action_speed_mps=sc.speed_mps + sc.current.speed_mps,
    )
    islands = [
        IslandSpec(
            (float(i.center_m[0]), float(i.center_m[1])), i.safe_radius_m, i.mode_radius_m, i.name
        )
        for i in sc.islands
    ]
    targets = [TargetSpec(t.safe_radius_m, t.mode_radius_m, t.name) for t in sc.targets]
    land = [spec for area in sc.land for spec in area.specs()]
    return VesselGuidanceController(
        sc.path.build() if path is None else path,
        params=params,
        islands=islands,
        targets=targets,
        land=land,
    )


def check(scenario: VesselScenario) -> None:
    """The checks :func:`build` makes before the first step, without running.

    Raises:
        UnsafeStartError: the vessel starts inside an obstacle's safe radius.
    """
    path = scenario.path.build()
    (x0, y0, *_), _ = start_state(scenario, path)
    pos, _ = _target_kinematics(scenario)
    centres = [i.center_m for i in scenario.islands] + pos
    radii = [i.safe_radius_m for i in scenario.islands] + [
        t.safe_radius_m for t in scenario.targets
    ]
    for j, (c, r_s) in enumerate(zip(centres, radii)):
        d = math.hypot(x0 - c[0], y0 - c[1])
        if d < r_s:
            raise UnsafeStartError(
                "start_m", (x0, y0), f"inside the safe radius of obstacle {j} ({d:.1f} m < R_s)"
            )


def build(
    scenario: VesselScenario,
    *,
    controller: Controller[VesselObservation, VesselCommand, Any] | None = None,
) -> VesselAssembly:
    """Controller, plant and initial state of a vessel scenario.

    Args:
        scenario: A validated scenario.
        controller: The controller to run; None: the one the scenario's ``controller`` key
            names (``"setbased"``: :func:`make_controller`; otherwise a baseline from
            ``setbased.baselines.make_controller(scenario)``).

    Raises:
        UnsafeStartError: the vessel starts inside an obstacle's safe radius.
    """
    return _build(scenario, controller)[0]


def _build(
    scenario: VesselScenario,
    controller: Controller[VesselObservation, VesselCommand, Any] | None,
) -> tuple[VesselAssembly, VesselPlant]:
    check(scenario)
    path = scenario.path.build()
    own, _ = start_state(scenario, path)
    if controller is None:
        if scenario.controller == "setbased":
            controller = make_controller(scenario, path)
        else:
            # lazily: the baselines (campaign engineer's area) import this platform's records
            baselines = importlib.import_module("setbased.baselines")
            controller = baselines.make_controller(scenario)
    pos, vel = _target_kinematics(scenario)
    plant = VesselPlant(
        model=scenario.vessel_model,
        current_ne_mps=scenario.current.velocity_ne_mps,
        target_positions_ne_m=pos,
        target_velocities_ne_mps=vel,
        gunnerus=GunnerusParams(),
        kinematic=scenario.kinematic.build(),
    )
    steps = round(scenario.duration_s / scenario.dt_s) + 1
    return Assembly(controller, plant, VesselState(0.0, own), scenario.dt_s, steps), plant


class VesselRecorder:
    """Preallocated recording of a vessel run (:class:`~setbased.contract.Recorder`).

    Args:
        scenario: The scenario (obstacle names, radii, islands).
        plant: The plant (thruster forces, target motion).
        steps: Rows to allocate.
        path: The path (to track ``theta`` when the controller is a baseline).
    """

    def __init__(
        self, scenario: VesselScenario, plant: VesselPlant, steps: int, path: Path
    ) -> None:
        self.scenario, self.plant, self.path = scenario, plant, path
        self._islands = [(float(i.center_m[0]), float(i.center_m[1])) for i in scenario.islands]
        self._land = [spec for area in scenario.land for spec in area.specs()]
        self.n = n = len(self._islands) + len(scenario.targets) + len(self._land)
        self.rec = np.full((steps, len(SERIES)), np.nan)
        self.obs_xy = np.empty((steps, n, 2))
        self.dist = np.empty((steps, n))
        # a block of _BLOCK steps is staged in flat Python lists (a slice assignment per step
        # is several times cheaper than writing a NumPy row from a tuple) and copied into the
        # arrays when full and by result()
        self._width = w = len(SERIES)
        self._buf_rec = [_NAN] * (_BLOCK * w)
        self._buf_xy = [_NAN] * (_BLOCK * n * 2)
        self._buf_dist = [_NAN] * (_BLOCK * n)
        self._k0 = 0  # the step of the block's first row
        self._rows = 0  # rows staged in the block
        self._situation, self._situation_code = Situation.NO_CONFLICT, Situation.NO_CONFLICT.code
        self.k = 0
        self.theta = path.theta_start
        self._theta_own: float | None = None

    def record(
        self,
        k: int,
        t_s: float,
        state: VesselState,
        observation: VesselObservation,
        command: VesselCommand,
        decision: object,
        /,
    ) -> None:
        """Store step ``k``."""
        x, y, psi, u_r, v_r, r = state.own
        tau = self.plant.forces(state, command)
        i = k - self._k0
        if not 0 <= i < _BLOCK:
            self._flush()
            self._k0, i = k, 0
        w = self._width
        row = i * w
        if isinstance(decision, VesselGuidanceRecord):
            # one unpacking instead of 14 attribute look-ups (the fields in declaration order)
            _, _, psi_pf, theta, y_e, mode, active, lam, situation, k_m, feasible, vx, vy, vr = (
                decision
            )
            self.theta = theta
            if situation is not self._situation:  # it rarely changes; Enum hashing is slow
                self._situation, self._situation_code = situation, situation.code
            self._buf_rec[row : row + w] = (
                t_s, x, y, psi, u_r, v_r, r, command.surge_mps, command.heading_rad,
                psi_pf, theta, y_e, mode, active, lam,
                self._situation_code, k_m, feasible, *tau,
                vx, vy, vr,
            )  # fmt: skip
        else:  # a baseline: track the path here
            path = self.path
            theta = self._theta_own if self._theta_own is not None else path.project(x, y)
            theta = self._theta_own = self.theta = path.update_theta(theta, x, y)
            _, y_e = path.cross_track_xy(theta, x, y)
            self._buf_rec[row : row + w] = (
                t_s, x, y, psi, u_r, v_r, r, command.surge_mps, command.heading_rad,
                _NAN, theta, y_e, 0, -1, 0, Situation.NO_CONFLICT.code, _NAN, 1, *tau,
                _NAN, _NAN, _NAN,
            )  # fmt: skip
        oxy, dst = self._buf_xy, self._buf_dist
        j = i * self.n
        hypot = math.hypot
        for ox, oy in self._islands:
            oxy[2 * j], oxy[2 * j + 1] = ox, oy
            dst[j] = hypot(x - ox, y - oy)
            j += 1
        for ox, oy in observation.target_positions_ne_m.tolist():
            oxy[2 * j], oxy[2 * j + 1] = ox, oy
            dst[j] = hypot(x - ox, y - oy)
            j += 1
        for area in self._land:  # the nearest point of the edge, the signed distance
            oxy[2 * j], oxy[2 * j + 1], dst[j] = area.nearest_point(x, y)
            j += 1
        if i >= self._rows:
            self._rows = i + 1
        self.k = k + 1

    def _flush(self) -> None:
        """Copy the staged block into the arrays."""
        m, k0, n, w = self._rows, self._k0, self.n, self._width
        if m:
            self.rec[k0 : k0 + m] = np.array(self._buf_rec[: m * w], dtype=float).reshape(m, w)
            self.obs_xy[k0 : k0 + m] = np.array(self._buf_xy[: m * n * 2], dtype=float).reshape(
                m, n, 2
            )
            self.dist[k0 : k0 + m] = np.array(self._buf_dist[: m * n], dtype=float).reshape(m, n)
        self._rows = 0

    def result(self, controller_name: str) -> VesselResult:
        """The recorded steps as a :class:`VesselResult` (views, no copies)."""
        self._flush()
        self._k0 = self.k
        sc, steps = self.scenario, self.k
        rec = self.rec[:steps]
        items: list[Any] = [*sc.islands, *sc.targets]
        vel = np.zeros((self.n, 2))
        vel[len(sc.islands) : len(items)] = self.plant.target_v_ne_mps
        series = {name: rec[:, _COL[name]] for name in SERIES}
        return VesselResult(
            scenario=sc,
            path=self.path,
            controller=controller_name,
            obstacle_xy_m=self.obs_xy[:steps],
            distance_m=self.dist[:steps],
            names=obstacle_names(sc.islands, sc.targets, self._land),
            kinds=tuple("island" if isinstance(i, IslandConfig) else "target" for i in items)
            + ("land",) * len(self._land),
            safe_radius_m=np.array(
                [i.safe_radius_m for i in items] + [a.safe_distance_m for a in self._land],
                dtype=float,
            ),
            mode_radius_m=np.array(
                [i.mode_radius_m for i in items] + [a.mode_distance_m for a in self._land],
                dtype=float,
            ),
            velocity_ne_mps=vel,
            **series,
        )
