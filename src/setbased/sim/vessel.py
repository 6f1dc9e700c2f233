"""The surface-vessel simulator: a scenario becomes an :class:`~setbased.contract.Assembly`
(controller + plant + initial state) run by :func:`setbased.sim.loop.run_loop`.

* :func:`build` maps a validated :class:`~setbased.scenarios.vessel.VesselScenario` to the
  set-based :class:`~setbased.vessel.VesselGuidanceController` (or the baseline named by the
  scenario's ``controller`` key, resolved lazily with ``setbased.baselines.make_controller``,
  or a controller given by the caller) and a :class:`~setbased.platforms.vessel.VesselPlant`.
* :func:`simulate` runs it, recording every step into preallocated buffers
  (:class:`VesselRecorder`), and stops at ``duration_s`` or when the path parameter reaches
  the path's end. See ``docs/vessel.md``.

Backends of :func:`simulate`: ``"reference"`` is the Python closed loop above;
``"fast"`` is the compiled loop of :mod:`setbased.sim.vessel_batch` with a batch of one
(numba, :mod:`setbased.vessel.batch_kernel`), which gives the same result bit for bit (every
recorded array, tested over whole runs of the built-in scenarios and a seeded random family);
``"auto"`` (the default) takes the fast one whenever :func:`fast_unsupported` finds no reason
against it and otherwise logs the reason (``logging``, level INFO) and runs the reference.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import math
from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from setbased.contract import Assembly, Controller, ProgressFn, VesselCommand, VesselObservation
from setbased.errors import InvalidParameterError, UnsafeStartError
from setbased.mobile.colregs import Situation
from setbased.mobile.paths import Path
from setbased.platforms.vessel import (
    GunnerusParams,
    State,
    VesselPlant,
    VesselState,
)
from setbased.scenarios.vessel import IslandConfig, VesselScenario
from setbased.sim.loop import run_loop
from setbased.sim.vessel_outputs import SERIES, VesselResult, compute_metrics, save_series
from setbased.vessel.controller import (
    IslandSpec,
    TargetSpec,
    VesselGuidanceController,
    VesselGuidanceParams,
    VesselGuidanceRecord,
    remap_active,
)

__all__ = [
    "BACKENDS",
    "SERIES",
    "Backend",
    "VesselAssembly",
    "VesselRecorder",
    "VesselResult",
    "build",
    "check",
    "compute_metrics",
    "fast_unsupported",
    "make_controller",
    "remap_active",
    "save_series",
    "simulate",
    "start_state",
]

log = logging.getLogger(__name__)

#: How :func:`simulate` runs the closed loop (the names the arm controller uses too).
Backend = Literal["auto", "reference", "fast"]
#: The accepted values of ``backend``.
BACKENDS: tuple[Backend, ...] = ("auto", "reference", "fast")

#: What :func:`build` returns.
VesselAssembly = Assembly[VesselState, VesselObservation, VesselCommand, Any]

_NAN = math.nan
_COL = {name: i for i, name in enumerate(SERIES)}
_PROGRESS_EVERY = 500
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
        land_names = tuple(a.name or f"land-{i}" for i, a in enumerate(self._land))
        series = {name: rec[:, _COL[name]] for name in SERIES}
        return VesselResult(
            scenario=sc,
            path=self.path,
            controller=controller_name,
            obstacle_xy_m=self.obs_xy[:steps],
            distance_m=self.dist[:steps],
            names=tuple(i.name or f"obstacle-{j}" for j, i in enumerate(items)) + land_names,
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


def _throttled(progress: ProgressFn) -> ProgressFn:
    def call(done: int, total: int) -> None:
        if done % _PROGRESS_EVERY == 0:
            progress(done, total)

    return call


def fast_unsupported(
    scenario: VesselScenario,
    controller: Controller[VesselObservation, VesselCommand, Any] | None = None,
) -> str | None:
    """Why the compiled loop cannot run ``scenario`` (None: it can).

    The reasons: a controller object given by the caller, what
    :func:`setbased.sim.vessel_batch.supports` excludes (baseline controllers,
    ``overlap_handling = "merge"`` with several obstacles), numba missing from the
    environment, or ``NUMBA_DISABLE_JIT`` set (the kernel would run as slow Python).
    """
    if controller is not None:
        return "a controller object given by the caller (the compiled loop builds its own)"
    from setbased.sim.vessel_batch import supports  # it imports this module

    reason = supports(scenario)
    if reason is not None:
        return reason
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed"
    try:
        numba = importlib.import_module("numba")
    except ImportError as exc:  # pragma: no cover - a broken numba install
        return f"numba cannot be imported ({exc})"
    if numba.config.DISABLE_JIT:
        return "NUMBA_DISABLE_JIT is set"
    return None


def simulate(
    scenario: VesselScenario,
    *,
    progress: ProgressFn | None = None,
    controller: Controller[VesselObservation, VesselCommand, Any] | None = None,
    backend: Backend = "auto",
) -> VesselResult:
    """Run a vessel scenario.

    Args:
        scenario: A validated scenario.
        progress: Called as ``progress(done, total)``; the reference loop calls it every 500
            steps and at the end, the compiled one (a whole run in one call) at the end only.
        controller: As in :func:`build` (a controller object runs on the reference loop).
        backend: ``"auto"`` (the compiled loop whenever :func:`fast_unsupported` allows it,
            otherwise the reference loop with the reason logged at INFO), ``"reference"``
            (the Python loop, :func:`~setbased.sim.loop.run_loop`) or ``"fast"`` (the compiled
            loop, :mod:`setbased.sim.vessel_batch`, or an error). Both give the same result,
            bit for bit. The compiled loop's first use compiles the numba kernel (about a
            minute, cached on disk afterwards; see ``docs/vessel.md``).

    Raises:
        UnsafeStartError: the vessel starts inside an obstacle's safe radius.
        InvalidParameterError: ``backend`` is not one of :data:`BACKENDS`, or it is
            ``"fast"`` and the compiled loop cannot run the scenario.
    """
    if backend not in BACKENDS:
        raise InvalidParameterError("backend", backend, "must be 'auto', 'reference' or 'fast'")
    if backend != "reference":
        reason = fast_unsupported(scenario, controller)
        if reason is None:
            log.debug("vessel %s: compiled loop", scenario.name)
            return _simulate_fast(scenario, progress)
        if backend == "fast":
            raise InvalidParameterError("backend", backend, f"not supported: {reason}")
        log.info("vessel %s: reference loop (%s)", scenario.name, reason)
    return _simulate_reference(scenario, progress, controller)


def _simulate_fast(scenario: VesselScenario, progress: ProgressFn | None) -> VesselResult:
    from setbased.sim.vessel_batch import simulate_batch  # it imports this module

    (result,) = simulate_batch([scenario])
    if progress is not None:
        total = round(scenario.duration_s / scenario.dt_s) + 1
        progress(total, total)
    return result


def _simulate_reference(
    scenario: VesselScenario,
    progress: ProgressFn | None,
    controller: Controller[VesselObservation, VesselCommand, Any] | None,
) -> VesselResult:
    asm, plant = _build(scenario, controller)
    path = scenario.path.build()
    recorder = VesselRecorder(scenario, plant, asm.steps, path)
    theta_end = path.theta_end
    stop: Callable[[int, VesselState, Any], bool] = lambda _k, _s, _d: recorder.theta >= theta_end  # noqa: E731
    asm.controller.reset()
    run_loop(
        asm.controller,
        asm.plant,
        asm.state0,
        dt_s=asm.dt_s,
        steps=asm.steps,
        recorder=recorder,
        progress=None if progress is None else _throttled(progress),
        stop=stop,
    )
    if progress is not None:
        progress(asm.steps, asm.steps)
    name = scenario.controller if controller is None else type(controller).__name__
    return recorder.result(name)
