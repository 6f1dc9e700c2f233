"""``setbased bench arm-model``: the whole-body set-based controller against mink.

Three parts, all on the project's 7-DOF arm (``arm7``, table plane, self pairs):

1. **Placements** (``placements`` seeded random spheres near the hand's straight path from the
   start to the goal): the same start, goal, obstacles and collision pairs for our
   :class:`~setbased.arm.mjcontrol.MjArmController` and mink's ``solve_ik`` with its
   ``CollisionAvoidanceLimit`` (daqp), interleaved in one process. Per method: the median
   controller step, the minimum whole-body clearance over every run (MuJoCo's distance of
   every pair at every step), the number of runs with a pair below its safe distance by
   more than 1 mm, and the runs that reached the goal.
2. **Pairs**: the step with 200 collision pairs of which at most 3 are near their bounds
   against the step with 10 pairs (same configurations replayed), medians.
3. **Physics**: the set-based controller on the MuJoCo physics plant (gravity, position
   servos) over the same placements: its minimum clearance next to the kinematic one, the
   tracking error and the peak joint torque, with the servo extensions (per-joint gains
   from a 30 Hz bandwidth, velocity feed-forward, gravity compensation) and without them
   (the plain 3000 N m/rad servo, ``physics_plain_*``).

The benchmark reports; it asserts nothing.
"""

from __future__ import annotations

import importlib.util
import platform
import time
from typing import Any

import numpy as np

from setbased.bench.timing import measure
from setbased.contract import ArmObservation
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.sim import arm_model

__all__ = ["DEFAULT_PLACEMENTS", "placement_scenario", "run"]

#: Default number of seeded obstacle placements.
DEFAULT_PLACEMENTS = 50

_START_Q = [-0.8093, 0.4743, -0.5929, 1.6262, -1.2433, -1.4837, 0.0]  # hand (0.30, -0.45, 0.45)
_GOAL_M = [0.45, 0.35, 0.45]
_SELF = [["link1", "link6"], ["link1", "link7"], ["link2", "link7"]]


def placement_scenario(
    rng: np.random.Generator, *, duration_s: float = 3.0, plant: str = "kinematic"
) -> ArmModelScenario:
    """One seeded placement: a sphere near the middle of the hand's path, over a table."""
    mid = (np.array([0.30, -0.45, 0.45]) + np.array(_GOAL_M)) / 2.0
    center = mid + rng.uniform([-0.08, -0.12, -0.06], [0.12, 0.12, 0.12])
    radius = float(rng.uniform(0.04, 0.08))
    data = {
        "platform": "arm",
        "name": "bench-placement",
        "duration_s": duration_s,
        "model": {
            "name": "arm7",
            "ee_site": "ee",
            "start_q_rad": _START_Q,
            "plant": plant,
            "safe_distance_m": 0.03,
            "self_collision": _SELF,
            "obstacles": [
                {"kind": "plane", "name": "table", "point_m": [0.0, 0.0, 0.0]},
                {"kind": "sphere", "name": "ball", "center_m": center.tolist(), "radius_m": radius},
            ],
        },
        "task": {"goal_m": _GOAL_M, "gain_per_s": 4.0, "position_tolerance_m": 0.01},
    }
    return ArmModelScenario.model_validate(data)


class _TimedController:
    """Wraps a controller and records the wall time of each ``step`` [us]."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.samples_us: list[float] = []

    def reset(self) -> None:
        self.inner.reset()

    def step(self, observation: ArmObservation, /) -> Any:
        t0 = time.perf_counter_ns()
        out = self.inner.step(observation)
        self.samples_us.append((time.perf_counter_ns() - t0) / 1000.0)
        return out


def _placements(count: int) -> dict[str, Any]:
    from setbased.sim.arm_model_mink import MinkArmController

    rng = np.random.default_rng(2024)
    ours = _TimedController(None)
    peer = _TimedController(None)
    scaled = _TimedController(None)
    figures: dict[str, list[float]] = {
        "ours_min": [],
        "mink_min": [],
        "ours_err": [],
        "mink_err": [],
        "scaled_min": [],
        "scaled_err": [],
        "physics_min": [],
        "physics_track": [],
        "physics_torque": [],
        "physics_gap": [],
        "physics_plain_min": [],
        "physics_plain_track": [],
        "physics_plain_torque": [],
        "physics_plain_gap": [],
    }
    violations = {"ours": 0, "mink": 0, "scaled": 0, "physics": 0, "physics_plain": 0}
    done = 0
    while done < count:
        sc = placement_scenario(rng)
        scene = arm_model.build_scene(sc)
        controller = arm_model.build_controller(sc, scene)
        try:
            controller.check_start(np.array(_START_Q))
        except InvalidParameterError:
            continue  # the sphere touches the start: draw again (same seed, same sequence)
        done += 1
        ours.inner = controller
        result = arm_model.simulate(sc, controller=ours)
        kinematic_min = result.min_clearance_m
        m = arm_model.compute_metrics(result)
        figures["ours_min"].append(m["min_clearance_m"])
        figures["ours_err"].append(m["final_position_error_m"])
        violations["ours"] += int(m["safe_set_violations"] > 0)
        peer.inner = MinkArmController.from_scene(scene, sc)
        result = arm_model.simulate(sc, controller=peer)
        m = arm_model.compute_metrics(result)
        figures["mink_min"].append(m["min_clearance_m"])
        figures["mink_err"].append(m["final_position_error_m"])
        violations["mink"] += int(m["safe_set_violations"] > 0)
        # mink's collision bound is gain (d - d_min) / dt on the displacement dq: with its
        # gain scaled by dt the bound is gain (d - d_min), the velocity damper's intent
        scaled.inner = MinkArmController.from_scene(scene, sc)
        for limit in scaled.inner.limits[2:]:  # the collision limits
            limit.gain = 0.85 * sc.dt_s
        m = arm_model.compute_metrics(arm_model.simulate(sc, controller=scaled))
        figures["scaled_min"].append(m["min_clearance_m"])
        figures["scaled_err"].append(m["final_position_error_m"])
        violations["scaled"] += int(m["safe_set_violations"] > 0)
        plain = {"servo_bandwidth_hz": None, "servo_feedforward": False}
        plain["gravity_compensation"] = False  # the servo before the extensions
        for label, extra in (("physics", {}), ("physics_plain", plain)):
            model = sc.model.model_copy(update={"plant": "physics", **extra})
            physics = arm_model.simulate(sc.model_copy(update={"model": model}))
            m = arm_model.compute_metrics(physics)
            figures[f"{label}_min"].append(m["min_clearance_m"])
            figures[f"{label}_track"].append(m["max_tracking_error_rad"])
            figures[f"{label}_torque"].append(m["max_joint_torque_nm"])
            gap = np.max(np.abs(physics.min_clearance_m - kinematic_min))
            figures[f"{label}_gap"].append(float(gap))
            violations[label] += int(m["safe_set_violations"] > 0)
    tol = 0.01
    out: dict[str, Any] = {
        "placements": count,
        "ours_step_median_us": float(np.median(ours.samples_us)),
        "ours_step_p99_us": float(np.percentile(ours.samples_us, 99)),
        "ours_steps": len(ours.samples_us),
        "mink_step_median_us": float(np.median(peer.samples_us)),
        "mink_step_p99_us": float(np.percentile(peer.samples_us, 99)),
        "ours_min_clearance_m": float(np.min(figures["ours_min"])),
        "ours_median_min_clearance_m": float(np.median(figures["ours_min"])),
        "mink_min_clearance_m": float(np.min(figures["mink_min"])),
        "mink_median_min_clearance_m": float(np.median(figures["mink_min"])),
        "ours_runs_with_violation": violations["ours"],
        "mink_runs_with_violation": violations["mink"],
        "ours_runs_converged": int(np.sum(np.array(figures["ours_err"]) < tol)),
        "mink_runs_converged": int(np.sum(np.array(figures["mink_err"]) < tol)),
        "mink_dt_gain_step_median_us": float(np.median(scaled.samples_us)),
        "mink_dt_gain_min_clearance_m": float(np.min(figures["scaled_min"])),
        "mink_dt_gain_median_min_clearance_m": float(np.median(figures["scaled_min"])),
        "mink_dt_gain_runs_with_violation": violations["scaled"],
        "mink_dt_gain_runs_converged": int(np.sum(np.array(figures["scaled_err"]) < tol)),
    }
    for label in ("physics", "physics_plain"):
        out[f"{label}_min_clearance_m"] = float(np.min(figures[f"{label}_min"]))
        out[f"{label}_median_min_clearance_m"] = float(np.median(figures[f"{label}_min"]))
        out[f"{label}_runs_below_safe"] = int(np.sum(np.array(figures[f"{label}_min"]) < 0.0))
        out[f"{label}_runs_with_violation"] = violations[label]
        out[f"{label}_max_tracking_error_rad"] = float(np.max(figures[f"{label}_track"]))
        out[f"{label}_max_clearance_gap_m"] = float(np.max(figures[f"{label}_gap"]))
        out[f"{label}_max_joint_torque_nm"] = float(np.max(figures[f"{label}_torque"]))
        out[f"{label}_median_peak_joint_torque_nm"] = float(np.median(figures[f"{label}_torque"]))
    return out


def _pair_scaling(steps: int) -> dict[str, Any]:
    """10 pairs vs 200 pairs (at most 3 near their bounds), same configurations replayed."""
    rng = np.random.default_rng(7)
    near = {"kind": "sphere", "name": "near", "center_m": [0.42, -0.05, 0.5], "radius_m": 0.05}

    def scenario(far: int, self_pairs: list[list[str]]) -> ArmModelScenario:
        obstacles: list[dict[str, Any]] = [near]
        for k in range(far):  # far away: beyond 1.2 m of the base, never near a bound
            angle = rng.uniform(0, 2 * np.pi)
            pos = [1.6 * np.cos(angle), 1.6 * np.sin(angle), rng.uniform(0.2, 1.2)]
            obstacles.append(
                {"kind": "sphere", "name": f"far{k}", "center_m": pos, "radius_m": 0.05}
            )
        data = {
            "platform": "arm",
            "name": f"pairs-{far}",
            "duration_s": 2.0,
            "model": {
                "name": "arm7",
                "ee_site": "ee",
                "start_q_rad": _START_Q,
                "safe_distance_m": 0.03,
                "self_collision": self_pairs,
                "obstacles": obstacles,
            },
            "task": {"goal_m": _GOAL_M, "gain_per_s": 1.0},
        }
        return ArmModelScenario.model_validate(data)

    small = scenario(0, _SELF)  # 7 robot geoms x 1 obstacle + 3 self pairs = 10
    large = scenario(27, [*_SELF, ["link2", "link6"]])  # 7 x 28 + 4 self pairs = 200
    out: dict[str, Any] = {}
    trajectory = arm_model.simulate(small).q_des
    for label, sc in (("10", small), ("200", large)):
        scene = arm_model.build_scene(sc)
        controller = arm_model.build_controller(sc, scene)
        controller.reset()
        count = trajectory.shape[0]
        near_counts: list[int] = []

        def step(
            k: int,
            c: Any = controller,
            counts: list[int] = near_counts,
            dt_s: float = sc.dt_s,
            rows: int = count,
        ) -> object:
            _, record = c.step(ArmObservation(t_s=k * dt_s, q_rad=trajectory[k % rows]))
            counts.append(int(np.count_nonzero(record.measured)))
            return record

        stats = measure(step, steps=steps, warmup=50)
        out[f"pairs_{label}"] = len(scene.pairs)
        out[f"pairs_{label}_step_median_us"] = stats.median_us
        out[f"pairs_{label}_step_p99_us"] = stats.p99_us
        out[f"pairs_{label}_max_measured"] = max(near_counts)
    out["pairs_ratio_median"] = out["pairs_200_step_median_us"] / out["pairs_10_step_median_us"]
    return out


def run(*, steps: int | None = None, agents: int | None = None) -> dict[str, Any]:
    """Run the three parts.

    Returns:
        JSON-ready figures; ``median_us`` / ``p99_us`` / ``steps`` are our controller step
        over the placements (over the 10-pair replay without mink).

    Args:
        steps: Number of placements (default :data:`DEFAULT_PLACEMENTS`); the pair-scaling
            part times ``20 * steps`` steps.
        agents: Not used (must be None or 1).
    """
    if agents not in (None, 1):
        raise InvalidParameterError("agents", agents, "the arm benchmark has one robot")
    count = DEFAULT_PLACEMENTS if steps is None else int(steps)
    if count < 1:
        raise InvalidParameterError("steps", steps, "must be at least 1")
    out: dict[str, Any] = {"target": "arm-model", "robot": "arm7 (generated MJCF, 7 DOF)"}
    out.update(_pair_scaling(20 * count))
    out["median_us"] = out["pairs_10_step_median_us"]  # replaced by the placements' figure
    out["p99_us"] = out["pairs_10_step_p99_us"]
    out["steps"] = 20 * count
    if importlib.util.find_spec("mink") is not None:
        out.update(_placements(count))
        out["median_us"] = out["ours_step_median_us"]
        out["p99_us"] = out["ours_step_p99_us"]
        out["steps"] = out["ours_steps"]
        out["peer"] = "mink 1.3 solve_ik + CollisionAvoidanceLimit (daqp), same pairs"
    else:
        out["peer"] = None
        out["peer_note"] = "mink not installed (pip install 'setbased[peers]')"
    out["python"] = platform.python_version()
    return out
