"""Closed loop of N unicycles under Algorithms 4-5, as the Robotarium runs it.

:func:`build` turns a validated scenario into an :class:`~setbased.contract.Assembly`: the
fleet controller (:class:`setbased.unicycle.controller.FleetController`, or a baseline named
by the scenario's ``controller = "barrier" | "orca"``, or any controller passed in), the
plant (:class:`setbased.platforms.unicycle.UnicyclePlant`: per-wheel clipping, forward Euler),
the initial poses, the step and the number of steps. :func:`simulate` runs it through the one
closed loop :func:`setbased.sim.loop.run_loop`; each step, exactly as a Robotarium script:
measure the poses, run the controller (kernel, then ``si_to_uni``), integrate. All series are
preallocated by the recorder.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray
from setbased.contract import Assembly, Controller, FleetCommand, FleetObservation
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import UnicyclePlant
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.sim.loop import run_loop
from setbased.sim.metrics import count_mode_switches
from setbased.sim.results import SimulationResult
from setbased.unicycle.controller import FleetController, FleetRecord
from setbased.unicycle.judge import RobotariumVerdict, judge_run
from setbased.unicycle.kernel import (
    PATH_FOLLOWING,
    los_headings,
    neighbour_pairs,
    update_theta,
)
from setbased.unicycle.setup import Setup
from setbased.unicycle.setup import build as build_setup

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "FleetAssembly",
    "FleetControllerLike",
    "UnicycleResult",
    "assemble",
    "build",
    "check",
    "compute_metrics",
    "robotarium_verdict",
    "save_series",
    "simulate",
    "simulate_setup",
]

#: Below this many agents every pair distance is recorded (for Fig. 17/19-style plots).
ALL_PAIRS_MAX_AGENTS = 40
#: Progress is reported every this many steps (and at the end).
PROGRESS_EVERY = 200

#: Any controller of the fleet platform (the set-based one or a baseline).
FleetControllerLike = Controller[FleetObservation, FleetCommand, object]
#: What :func:`build` returns: state = poses (N, 3).
FleetAssembly = Assembly[FloatArray, FleetObservation, FleetCommand, object]


@dataclass(frozen=True)
class UnicycleResult(SimulationResult):
    """A recorded multi-agent run (T steps, N agents).

    Attributes:
        setup: The built scenario.
        t_s: Time of each pose [s], (T + 1,).
        poses: Poses, (T + 1, 3, N); poses[k] is what step k measured.
        dxi: Desired (x_dot, y_dot) [m/s], (T, 2, N) (for a baseline that gives no planar
            velocity: v (cos theta, sin theta)).
        commands: Unclipped (v [m/s], omega [rad/s]) sent, (T, 2, N).
        active: Active obstacle per agent or -1 (path following), (T, N).
        lam: lambda per agent, (T, N).
        n_engaged: Engaged obstacles per agent, (T, N).
        cross_track_m: y_e [m], (T, N).
        arrived: Agents that reached their goal, (T, N).
        min_pair_distance_m: Smallest pair distance at each pose [m], (T + 1,).
        pair_distance_m: Every pair distance (pairs in ``pairs`` order), (T + 1, P), or
            shape (T + 1, 0) above ``ALL_PAIRS_MAX_AGENTS`` agents.
        pairs: (i, j) of each column of ``pair_distance_m``, shape (P, 2).
        sweeps: Fixed-point sweeps per step, (T,).
        speed_factor: Commanded speed over u_des per agent, (T, N) (the crowd extension).
        controller_time_s: Wall time of each ``controller.step`` [s], (T,) (not a metric:
            runs stay bit-identical in everything else).
        controller: Name of the controller that ran (``"setbased"``, ``"barrier"``, ...).
    """

    platform: ClassVar[str] = "unicycle"

    setup: Setup
    t_s: FloatArray
    poses: FloatArray
    dxi: FloatArray
    commands: FloatArray
    active: NDArray[np.int64]
    lam: NDArray[np.int8]
    n_engaged: NDArray[np.int32]
    cross_track_m: FloatArray
    arrived: NDArray[np.bool_]
    min_pair_distance_m: FloatArray
    pair_distance_m: FloatArray
    pairs: NDArray[np.int64]
    sweeps: NDArray[np.int32]
    speed_factor: FloatArray
    controller_time_s: FloatArray
    controller: str = "setbased"

    @property
    def n_agents(self) -> int:
        """N."""
        return self.setup.n_agents

    def metrics(self) -> dict[str, Any]:
        """:func:`compute_metrics` of this run."""
        return compute_metrics(self)

    def to_dataframe(self) -> pd.DataFrame:
        """One row per (step, agent): time, pose, command and decision (pandas, long format).

        Columns: ``step``, ``t_s``, ``agent`` (0-based index = priority), ``x_m``, ``y_m``,
        ``theta_rad``, ``v_mps``, ``omega_radps`` (unclipped), ``x_dot_mps``, ``y_dot_mps``,
        ``active`` (-1 = path following), ``lam``, ``n_engaged``, ``cross_track_m``,
        ``arrived``, ``speed_factor``. The final pose (after the last step) has no row.
        """
        import pandas as pd

        steps, n = self.active.shape
        poses = self.poses[:-1]
        frame: pd.DataFrame = pd.DataFrame(
            {
                "step": np.repeat(np.arange(steps), n),
                "t_s": np.repeat(self.t_s[:-1], n),
                "agent": np.tile(np.arange(n), steps),
                "x_m": poses[:, 0].ravel(),
                "y_m": poses[:, 1].ravel(),
                "theta_rad": poses[:, 2].ravel(),
                "v_mps": self.commands[:, 0].ravel(),
                "omega_radps": self.commands[:, 1].ravel(),
                "x_dot_mps": self.dxi[:, 0].ravel(),
                "y_dot_mps": self.dxi[:, 1].ravel(),
                "active": self.active.ravel(),
                "lam": self.lam.ravel(),
                "n_engaged": self.n_engaged.ravel(),
                "cross_track_m": self.cross_track_m.ravel(),
                "arrived": self.arrived.ravel(),
                "speed_factor": self.speed_factor.ravel(),
            }
        )
        return frame


def check(scenario: UnicycleScenario) -> None:
    """The checks :func:`simulate` makes before its first step, without simulating.

    Builds the setup (:func:`setbased.unicycle.setup.build`): N >= 1, R_m > R_s, u_des
    within the robot's top speed, valid paths, theta0 on each path, start separations of at
    least R_s, the Robotarium's robot limit. Used by ``setbased validate`` through
    :func:`setbased.sim.runner.check_scenario`.

    Raises:
        InvalidParameterError: see :func:`~setbased.unicycle.setup.build`.
        UnsafeStartError: two agents start closer than R_s.
    """
    build_setup(scenario)


def _resolve(
    scenario: UnicycleScenario, controller: FleetControllerLike | None
) -> FleetControllerLike | None:
    """The given controller, the scenario's baseline (lazily imported) or None (set-based)."""
    if controller is not None:
        return controller
    name = scenario.controller_name
    if name == "setbased":
        return None
    # lazy: the baselines are another layer (and optional peers such as pyrvo)
    try:
        from setbased.baselines import (  # type: ignore[import-not-found, unused-ignore]
            make_controller,
        )
    except ModuleNotFoundError as exc:
        if exc.name not in ("setbased.baselines", "setbased"):
            raise
        raise InvalidParameterError(
            "controller", name, "no baseline controllers in this installation"
        ) from None

    resolved: FleetControllerLike = make_controller(scenario)
    return resolved


def assemble(setup: Setup, *, controller: FleetControllerLike | None = None) -> FleetAssembly:
    """The :class:`~setbased.contract.Assembly` of a built setup.

    Args:
        setup: From :func:`setbased.unicycle.setup.build`.
        controller: None = the set-based :class:`FleetController` of ``setup``.
    """
    ctrl: FleetControllerLike = controller or FleetController(
        setup.path_arrays,
        setup.params,
        setup.theta0,
        angular_velocity_limit_radps=setup.angular_velocity_limit,
        robot=setup.preset.robot,
    )
    return Assembly(
        controller=ctrl,
        plant=UnicyclePlant(setup.preset.robot),
        state0=np.ascontiguousarray(setup.poses0.T),
        dt_s=setup.preset.robot.dt_s,
        steps=setup.steps,
    )


def build(
    scenario: UnicycleScenario, *, controller: FleetControllerLike | None = None
) -> FleetAssembly:
    """Controller, plant, initial poses (N, 3), step and steps of ``scenario``.

    Args:
        scenario: A validated unicycle scenario.
        controller: None = the scenario's controller: the set-based :class:`FleetController`
            for ``controller = "setbased"`` (the default), otherwise the baseline that
            :func:`setbased.baselines.make_controller` makes for it; or any fleet controller.

    Raises:
        InvalidParameterError, UnsafeStartError: see :func:`check`.
    """
    setup = build_setup(scenario)
    return assemble(setup, controller=_resolve(scenario, controller))


def simulate(
    scenario: UnicycleScenario,
    *,
    progress: Callable[[int, int], None] | None = None,
    controller: FleetControllerLike | None = None,
) -> UnicycleResult:
    """Build and simulate ``scenario`` (see :func:`build` and :func:`simulate_setup`)."""
    setup = build_setup(scenario)
    chosen = _resolve(scenario, controller)
    name = scenario.controller_name if controller is None else type(controller).__name__
    return simulate_setup(setup, progress=progress, controller=chosen, controller_name=name)


def _distances(poses: FloatArray, pairs: NDArray[np.int64], reach: float) -> tuple[float, Any]:
    x, y = poses[0], poses[1]
    if pairs.shape[0]:
        d = np.hypot(x[pairs[:, 0]] - x[pairs[:, 1]], y[pairs[:, 0]] - y[pairs[:, 1]])
        return float(d.min()), d
    _, _, d = neighbour_pairs(x, y, reach)
    return (float(d.min()) if d.size else np.inf), None


class _Timed:
    """Times each ``step`` of a controller (wall clock, for the campaign table)."""

    def __init__(self, inner: FleetControllerLike, samples: FloatArray) -> None:
        self.inner = inner
        self.samples = samples
        self.k = 0

    def reset(self) -> None:
        self.inner.reset()

    def step(self, observation: FleetObservation, /) -> tuple[FleetCommand, object]:
        t0 = time.perf_counter()
        out = self.inner.step(observation)
        self.samples[self.k] = time.perf_counter() - t0
        self.k += 1
        return out


class _FleetRecorder:
    """Preallocated series of a fleet run (the :class:`~setbased.contract.Recorder`)."""

    def __init__(self, setup: Setup) -> None:
        steps, n = setup.steps, setup.n_agents
        self.setup = setup
        self.poses = np.empty((steps + 1, 3, n))
        self.dxi = np.empty((steps, 2, n))
        self.commands = np.empty((steps, 2, n))
        self.active = np.empty((steps, n), dtype=np.int64)
        self.lam = np.empty((steps, n), dtype=np.int8)
        self.engaged = np.empty((steps, n), dtype=np.int32)
        self.cross = np.empty((steps, n))
        self.arrived = np.empty((steps, n), dtype=bool)
        self.sweeps = np.empty(steps, dtype=np.int32)
        self.speed = np.empty((steps, n))
        if n <= ALL_PAIRS_MAX_AGENTS:
            self.pairs = np.array([(i, j) for i in range(n) for j in range(i)], dtype=np.int64)
        else:
            self.pairs = np.zeros((0, 2), dtype=np.int64)
        self.pair_d = np.empty((steps + 1, self.pairs.shape[0]))
        self.min_d = np.empty(steps + 1)
        self.reach = 2.0 * setup.params.mode_radius_m
        self.theta = setup.theta0.copy()  # path progress of controllers that report none
        self.done = np.zeros(n, dtype=bool)

    def pose(self, k: int, state: FloatArray) -> None:
        self.poses[k] = state.T
        self.min_d[k], d = _distances(self.poses[k], self.pairs, self.reach)
        if d is not None:
            self.pair_d[k] = d

    def record(
        self,
        k: int,
        t_s: float,
        state: FloatArray,
        observation: FleetObservation,
        command: FleetCommand,
        decision: object,
        /,
    ) -> None:
        self.pose(k, state)
        self.commands[k, 0] = command.v_mps
        self.commands[k, 1] = command.omega_radps
        if isinstance(decision, FleetRecord):
            self.dxi[k] = decision.dxi_mps
            self.active[k], self.lam[k] = decision.active, decision.lam
            self.engaged[k], self.cross[k] = decision.n_engaged, decision.cross_track_m
            self.arrived[k], self.sweeps[k] = decision.arrived, decision.sweeps
            self.speed[k] = decision.speed_factor
            return
        # a baseline: progress along the paths measured here, with the set-based definitions
        pose = self.poses[k]
        x, y, th = pose[0], pose[1], pose[2]
        s = self.setup
        self.dxi[k, 0] = command.v_mps * np.cos(th)
        self.dxi[k, 1] = command.v_mps * np.sin(th)
        self.theta = update_theta(s.path_arrays, self.theta, x, y)
        self.done |= self.theta >= s.path_arrays.theta_end
        _, self.cross[k] = los_headings(s.path_arrays, self.theta, x, y, s.params.lookahead_m)
        self.active[k], self.lam[k], self.engaged[k] = PATH_FOLLOWING, 0, 0
        self.arrived[k], self.sweeps[k] = self.done, 0
        self.speed[k] = np.abs(command.v_mps) / s.params.speed_mps


def simulate_setup(
    setup: Setup,
    *,
    progress: Callable[[int, int], None] | None = None,
    controller: FleetControllerLike | None = None,
    controller_name: str = "setbased",
    stop_when_arrived: bool = False,
) -> UnicycleResult:
    """Simulate a built scenario for ``setup.steps`` steps through :func:`run_loop`.

    Args:
        setup: From :func:`setbased.unicycle.setup.build`.
        progress: Called as ``progress(done, total)`` every 200 steps and at the end.
        controller: None = the set-based controller of ``setup``.
        controller_name: Recorded as ``UnicycleResult.controller``.
        stop_when_arrived: End the run at the first step at which every agent has arrived
            (the series are then shorter than ``setup.steps``; for campaigns).
    """
    asm = assemble(setup, controller=controller)
    steps = asm.steps
    rec = _FleetRecorder(setup)
    samples = np.zeros(steps)
    timed = _Timed(asm.controller, samples)

    def throttled(done: int, total: int) -> None:
        if progress is not None and (done % PROGRESS_EVERY == 0 or done == total):
            progress(done, total)

    def all_arrived(k: int, _state: FloatArray, _decision: object) -> bool:
        return bool(rec.arrived[k].all())

    final, ran = run_loop(
        timed,
        asm.plant,
        asm.state0,
        dt_s=asm.dt_s,
        steps=steps,
        recorder=rec,
        progress=throttled if progress is not None else None,
        stop=all_arrived if stop_when_arrived else None,
    )
    rec.pose(ran, final)
    return UnicycleResult(
        setup=setup,
        t_s=np.arange(ran + 1, dtype=np.float64) * asm.dt_s,
        poses=rec.poses[: ran + 1],
        dxi=rec.dxi[:ran],
        commands=rec.commands[:ran],
        active=rec.active[:ran],
        lam=rec.lam[:ran],
        n_engaged=rec.engaged[:ran],
        cross_track_m=rec.cross[:ran],
        arrived=rec.arrived[:ran],
        min_pair_distance_m=rec.min_d[: ran + 1],
        pair_distance_m=rec.pair_d[: ran + 1],
        pairs=rec.pairs,
        sweeps=rec.sweeps[:ran],
        speed_factor=rec.speed[:ran],
        controller_time_s=samples[:ran],
        controller=controller_name,
    )


def robotarium_verdict(result: UnicycleResult) -> RobotariumVerdict:
    """The Robotarium's judgement of the run (poses before each step's integration)."""
    s = result.setup
    return judge_run(
        result.poses[:-1], result.commands, s.preset.robot, check_boundary=s.robotarium
    )


def compute_metrics(result: UnicycleResult) -> dict[str, Any]:
    """Common metrics first, then the multi-agent and Robotarium ones (JSON-ready).

    ``min_clearance_m`` is min over steps and pairs of (distance - R_s) (every pair must avoid
    each other: the lower-priority agent of the pair is responsible); ``safe_set_violations``
    counts steps at which some pair is closer than R_s; ``time_in_avoidance_s`` is summed over
    agents (agent-seconds); ``crosstrack_rms_m`` is per agent over the whole run.
    """
    s = result.setup
    dt = s.preset.robot.dt_s
    steps = result.dxi.shape[0]
    avoiding = result.active != PATH_FOLLOWING
    verdict = robotarium_verdict(result)
    min_d = float(np.min(result.min_pair_distance_m))
    step_xy = np.diff(result.poses[:, :2], axis=0)
    travelled = np.hypot(step_xy[:, 0], step_xy[:, 1]).sum(axis=0)
    return {
        "scenario": s.name,
        "platform": "unicycle",
        "steps": steps,
        "duration_s": steps * dt,
        "min_clearance_m": min_d - s.params.safe_radius_m,
        "safe_set_violations": int(
            np.count_nonzero(result.min_pair_distance_m < s.params.safe_radius_m)
        ),
        "safe_set_violation_tolerance_m": 0.0,
        "mode_switches": count_mode_switches(result.active),
        "time_in_avoidance_s": float(np.count_nonzero(avoiding) * dt),
        "agents": s.n_agents,
        "preset": s.preset.name,
        "velocities": "planned" if s.params.planned else "measured",
        "min_pair_distance_m": min_d,
        "safe_radius_m": s.params.safe_radius_m,
        "mode_radius_m": s.params.mode_radius_m,
        "crosstrack_rms_m": np.sqrt(np.mean(result.cross_track_m**2, axis=0)).tolist(),
        "time_in_avoidance_per_agent_s": (np.count_nonzero(avoiding, axis=0) * dt).tolist(),
        "arrived": int(np.count_nonzero(result.arrived[-1])),
        "max_sweeps": int(result.sweeps.max()) if steps else 0,
        "controller": result.controller,
        "crowd_extension": s.params.crowd,
        "arrival_time_s": _arrival_time(result),
        "path_length_m": float(np.mean(travelled)),
        "path_length_per_agent_m": travelled.tolist(),
        "min_speed_factor": _min_moving_speed_factor(result),
        "robotarium": verdict.as_dict(),
    }


def _arrival_time(result: UnicycleResult) -> float | None:
    """First time at which every agent has arrived [s], or None."""
    done = np.flatnonzero(result.arrived.all(axis=1))
    return float(result.t_s[int(done[0])]) if done.size else None


def _min_moving_speed_factor(result: UnicycleResult) -> float:
    """Smallest speed factor of an agent that has not arrived (1 if there is none)."""
    moving = result.speed_factor[~result.arrived]
    return float(moving.min()) if moving.size else 1.0


def save_series(result: UnicycleResult, out_dir: Path) -> list[Path]:
    """Write ``series.npz`` (keys documented in ``docs/unicycle.md``)."""
    s = result.setup
    path = Path(out_dir) / "series.npz"
    np.savez_compressed(
        path,
        t_s=result.t_s,
        poses=result.poses,
        dxi=result.dxi,
        commands=result.commands,
        active=result.active,
        lam=result.lam,
        n_engaged=result.n_engaged,
        cross_track_m=result.cross_track_m,
        arrived=result.arrived,
        min_pair_distance_m=result.min_pair_distance_m,
        pair_distance_m=result.pair_distance_m,
        pairs=result.pairs,
        robot=np.array(s.preset.robot.name),
        robotarium=np.array(s.robotarium),
        safe_radius_m=np.array(s.params.safe_radius_m),
        mode_radius_m=np.array(s.params.mode_radius_m),
    )
    return [path]
