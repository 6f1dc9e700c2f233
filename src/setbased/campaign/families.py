"""Scenario families: what a campaign draws, builds, runs and measures.

A family declares its parameters (:class:`~setbased.campaign.params.Param`), builds one
scenario from a run's generator and drawn parameters, and may add metrics of its own to the
platform's ``compute_metrics`` (e.g. COLREGs compliance of a generated encounter). The
families are listed in ``docs/campaign.md``.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from setbased.campaign.params import Param, RangeSpec, check_values

__all__ = ["FAMILIES", "TARGET_TYPES", "Family", "colregs_compliance", "random_vessel_measure"]

#: Controller names per platform (``docs/baselines.md``); "setbased" is the paper's method.
PLATFORM_CONTROLLERS: dict[str, tuple[str, ...]] = {
    "arm": ("setbased", "mink"),
    "vessel": ("setbased", "none", "vo", "sbmpc"),
    "unicycle": ("setbased", "barrier", "orca"),
}

Generate = Callable[[np.random.Generator, dict[str, Any], str], tuple[Any, dict[str, Any]]]
Measure = Callable[[Any, dict[str, Any]], dict[str, Any]]


def _no_metrics(_result: Any, _params: dict[str, Any]) -> dict[str, Any]:
    return {}


@dataclass(frozen=True)
class Family:
    """One scenario family.

    Attributes:
        name: Family name (the campaign file's ``family``).
        platform: ``"arm"``, ``"vessel"`` or ``"unicycle"``.
        description: One line.
        params: Declared parameters, in draw order.
        generate: ``generate(rng, params, name) -> (scenario, derived_params)``.
        measure: ``measure(result, params) -> extra metrics``.
        requires: ``"module:function"`` another area provides (checked before a campaign
            starts), or "".
    """

    name: str
    platform: str
    description: str
    params: tuple[Param, ...]
    generate: Generate
    measure: Measure = _no_metrics
    requires: str = ""
    controllers: tuple[str, ...] = field(default=())
    check: Callable[[Mapping[str, Any]], None] | None = None

    def __post_init__(self) -> None:
        if not self.controllers:
            object.__setattr__(self, "controllers", PLATFORM_CONTROLLERS[self.platform])

    def check_parameters(self, values: Mapping[str, Any]) -> None:
        """Raise ``ValueError("parameters.NAME: ...")`` for an unknown or bad parameter."""
        check_values(self.params, values)
        if self.check is not None:
            self.check(values)


# --- unicycle crowds ------------------------------------------------------------------------

_UNI_COMMON = (
    Param("preset", "choice", ["paper", "gternal"], ("paper", "gternal"), doc="robot preset"),
    Param(
        "velocities",
        "choice",
        ["planned", "measured"],
        ("planned", "measured"),
        doc="obstacle-velocity option of the set-based method",
    ),
    Param(
        "crowd",
        "bool",
        False,
        doc="the crowd extension of the set-based method (false: the paper's Algorithms 4-5)",
    ),
)


#: Share of sine paths per ``paths`` choice of the arena family.
_SINE_FRACTION = {"straight": 0.0, "sine": 1.0, "mixed": 0.5}


def _arena(rng: np.random.Generator, p: dict[str, Any], name: str) -> tuple[Any, dict[str, Any]]:
    """The library's generator (:func:`setbased.unicycle.crowds.random_arena_crowd`); the run
    lasts the crowd's stated time limit unless ``duration_s`` is set (> 0)."""
    from setbased.unicycle.crowds import random_arena_crowd

    scenario, derived = random_arena_crowd(
        rng,
        n_agents=int(p["agents"]),
        preset=p["preset"],
        velocities=p["velocities"],
        sine_fraction=_SINE_FRACTION[str(p["paths"])],
        crowd=bool(p["crowd"]),
    )
    update: dict[str, Any] = {"name": name}
    if float(p["duration_s"]) > 0.0:
        update["duration_s"] = float(p["duration_s"])
    keep = ("sine_paths", "path_length_mean_m", "path_length_max_m", "time_limit_s")
    return scenario.model_copy(update=update), {k: derived[k] for k in keep}


def _open(rng: np.random.Generator, p: dict[str, Any], name: str) -> tuple[Any, dict[str, Any]]:
    from setbased.campaign.crowds import open_crowd

    return open_crowd(rng, p, name=name), {}


def _unicycle_measure(result: Any, params: dict[str, Any]) -> dict[str, Any]:
    """Arrival time and path length per agent (from the recorded poses); for a family that
    states a time limit (``time_limit_s``), ``arrived_within_limit``: every agent arrived no
    later than the limit."""
    poses = result.poses  # (T + 1, 3, N)
    dt = float(result.t_s[1] - result.t_s[0]) if len(result.t_s) > 1 else 0.0
    steps = np.hypot(np.diff(poses[:, 0, :], axis=0), np.diff(poses[:, 1, :], axis=0))
    arrived = result.arrived  # (T, N)
    first = np.where(arrived.any(axis=0), np.argmax(arrived, axis=0) + 1, -1)
    times = [float(k * dt) if k >= 0 else None for k in first.tolist()]
    all_arrived = bool(arrived[-1].all()) if arrived.size else False
    out: dict[str, Any] = {
        "path_length_m": np.sum(steps, axis=0).tolist(),
        "arrival_time_s": times,
        "all_arrived": all_arrived,
    }
    if "time_limit_s" in params:
        limit = float(params["time_limit_s"])
        out["arrived_within_limit"] = all_arrived and all(
            t is not None and t <= limit + 1e-9 for t in times
        )
    return out


_ARENA = Family(
    name="unicycle-arena",
    platform="unicycle",
    description="random unicycle crowds crossing the Robotarium arena (straight and sine paths)",
    params=(
        Param("agents", "int", (2, 12), low=1, high=12, doc="number of robots"),
        *_UNI_COMMON,
        Param(
            "paths",
            "choice",
            ["straight", "sine"],
            ("straight", "sine", "mixed"),
            doc="path shape (mixed: drawn per agent)",
        ),
        Param(
            "duration_s",
            "float",
            0.0,
            low=0.0,
            high=3600.0,
            doc="simulated time [s]; 0: the crowd's stated time limit (`time_limit_s`)",
        ),
    ),
    generate=_arena,
    measure=_unicycle_measure,
)

_OPEN = Family(
    name="unicycle-open",
    platform="unicycle",
    description="dense unicycle crowds in the open plane swapping sides through the centre",
    params=(
        Param("agents", "int", (20, 50), low=1, high=100_000, doc="number of robots"),
        *_UNI_COMMON,
        Param("duration_s", "float", 60.0, low=0.1, high=36_000.0, doc="simulated time [s]"),
        Param("density_per_m2", "float", 1.0, low=1e-3, high=50.0, doc="agents per square metre"),
        Param("start_separation_m", "float", 0.45, low=0.0, high=5.0, doc="start separation [m]"),
    ),
    generate=_open,
    measure=_unicycle_measure,
)


# --- vessel encounters ----------------------------------------------------------------------


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def colregs_compliance(result: Any) -> dict[str, Any]:
    """COLREGs compliance of a one-target encounter: the vessel area's rule 8 and 13-17
    evaluator (:func:`setbased.sim.vessel_outputs.judge_colregs`, one evaluator for every
    controller, set-based or baseline), plus the closest point of approach.

    ``colregs_compliant`` is the evaluator's verdict on the target (``colregs_reasons`` the
    failed rules, ``colregs_encounter`` the type it judged at first engagement, which may differ
    from the generated ``encounter`` when the ships' geometry changed before engagement);
    ``cpa_target_bearing_deg`` is the target's bearing from the own bow at the CPA and
    ``cpa_own_aspect_deg`` the own ship's bearing from the target's bow.
    """
    from setbased.sim.vessel_outputs import judge_colregs

    d = result.distance_m[:, 0]
    i = int(np.argmin(d))
    x, y = result.x_m, result.y_m
    psi = result.psi_rad
    tx, ty = result.obstacle_xy_m[i, 0]
    target = result.scenario.targets[0]
    beta = _wrap_deg(math.degrees(math.atan2(ty - y[i], tx - x[i]) - psi[i]))
    alpha = _wrap_deg(math.degrees(math.atan2(y[i] - ty, x[i] - tx)) - target.course_deg)
    judged = judge_colregs(result)[0]
    return {
        "colregs_compliant": bool(judged.passed),
        "colregs_encounter": judged.encounter,
        "colregs_reasons": "; ".join(judged.reasons),
        "cpa_m": float(d[i]),
        "cpa_time_s": float(result.t_s[i]),
        "cpa_target_bearing_deg": beta,
        "cpa_own_aspect_deg": alpha,
    }


def _encounter(
    rng: np.random.Generator, p: dict[str, Any], name: str
) -> tuple[Any, dict[str, Any]]:
    from setbased.campaign.encounters import standard_encounter

    placed = None
    if p.get("generator", "own") == "trafficgen":  # DNV's generator (optional extra)
        from setbased.campaign.trafficgen import trafficgen_encounter

        placed = trafficgen_encounter(rng, p)
    return standard_encounter(rng, p, name=name, placed=placed)


def _check_generator(values: Mapping[str, Any]) -> None:
    """``generator = "trafficgen"`` needs the optional package: refused when the campaign file
    is read, naming the extra that installs it."""
    chosen = values.get("generator", "own")
    wanted = "trafficgen" in (chosen if isinstance(chosen, list) else [chosen])
    if wanted and importlib.util.find_spec("trafficgen") is None:
        raise ValueError(
            "parameters.generator: 'trafficgen' needs DNV's trafficgen package, "
            'not installed (pip install "setbased[trafficgen]")'
        )


def _encounter_measure(result: Any, _params: dict[str, Any]) -> dict[str, Any]:
    return colregs_compliance(result)


_ENCOUNTERS = Family(
    name="vessel-encounters",
    platform="vessel",
    description="the standard COLREGs encounter types, one target (our generator or trafficgen)",
    params=(
        Param(
            "encounter",
            "choice",
            ["head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken"],
            ("head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken"),
            doc="encounter type",
        ),
        Param("speed_mps", "float", (3.0, 5.0), low=0.5, high=6.5, doc="own speed [m/s]"),
        Param(
            "target_speed_ratio",
            "float",
            (0.3, 0.9),
            low=0.0,
            high=0.94,
            doc="target speed / own speed (head-on, crossing)",
        ),
        Param(
            "overtaken_speed_ratio",
            "float",
            (1.2, 1.6),
            low=1.0,
            high=3.0,
            doc="target speed / own speed (overtaken: the faster ship from astern)",
        ),
        Param("dcpa_m", "float", (-50.0, 50.0), low=-5000.0, high=5000.0, doc="signed DCPA [m]"),
        Param("tcpa_s", "float", (300.0, 600.0), low=10.0, high=20_000.0, doc="time to CPA [s]"),
        Param("course_jitter_deg", "float", 5.0, low=0.0, high=5.0, doc="head-on course spread"),
        Param("current_speed_mps", "float", 0.0, low=0.0, high=2.0, doc="current speed [m/s]"),
        Param("current_direction_deg", "float", (0.0, 360.0), doc="current towards [deg]"),
        Param(
            "vessel_model",
            "choice",
            "kinematic",
            ("kinematic", "gunnerus"),
            doc="vessel model",
        ),
        Param("safe_radius_m", "float", 200.0, low=1.0, high=5000.0, doc="R_s [m]"),
        Param("mode_radius_m", "float", 800.0, low=1.0, high=20_000.0, doc="R_m [m]"),
        Param("dt_s", "float", 0.5, low=0.01, high=1.0, doc="time step [s]"),
        Param(
            "generator",
            "choice",
            "own",
            ("own", "trafficgen"),
            doc="target placement: our generator or DNV's trafficgen (`setbased[trafficgen]`)",
        ),
    ),
    generate=_encounter,
    measure=_encounter_measure,
    check=_check_generator,
)


def _random_vessel(
    rng: np.random.Generator, p: dict[str, Any], name: str
) -> tuple[Any, dict[str, Any]]:
    module = importlib.import_module("setbased.vessel.encounters")
    scenario, derived = module.random_encounter(
        rng, n_targets=int(p["n_targets"]), speed_mps=float(p["speed_mps"]), model=p["model"]
    )
    data = scenario.model_dump()
    data["name"] = name
    if float(p["current_speed_mps"]) > 0.0:
        data["current"] = {
            "speed_mps": float(p["current_speed_mps"]),
            "direction_deg": float(p["current_direction_deg"]),
        }  # the schema refuses a target no longer slower than the worst-case ground speed
    return type(scenario).model_validate(data), dict(derived)


#: The judged encounter types of :func:`random_vessel_measure` (``setbased.vessel.evaluation``).
TARGET_TYPES = ("head-on", "crossing-from-right", "crossing-from-left", "overtaking", "overtaken")


def random_vessel_measure(result: Any, _params: dict[str, Any]) -> dict[str, Any]:
    """COLREGs verdicts of a multi-ship encounter, counted per encounter type:
    ``targets_<type>_passed`` / ``_failed`` (the type judged at first engagement, dashes as
    underscores) and ``stand_on_port_turns`` (first manoeuvres to port for a crossing ship on
    the own port side, judged alone, i.e. not relieved by another ship's duties)."""
    from setbased.sim.vessel_outputs import judge_colregs

    out: dict[str, Any] = {}
    for kind in TARGET_TYPES:
        key = kind.replace("-", "_")
        out[f"targets_{key}_passed"] = 0
        out[f"targets_{key}_failed"] = 0
    port = 0
    for j in judge_colregs(result):
        if j.encounter in TARGET_TYPES:
            key = j.encounter.replace("-", "_")
            out[f"targets_{key}_{'passed' if j.passed else 'failed'}"] += 1
        if j.encounter == "crossing-from-left" and j.first_turn == "port" and not j.relieved:
            port += 1
    out["stand_on_port_turns"] = port
    return out


def _span(value: Any, default: tuple[float, float]) -> tuple[float, float]:
    """The smallest and largest value a parameter can draw (a value, a list or a range)."""
    if value is None:
        return default
    if isinstance(value, RangeSpec):
        return float(value.min), float(value.max)
    if isinstance(value, (list, tuple)):
        return min(float(v) for v in value), max(float(v) for v in value)
    return float(value), float(value)


def _check_random_vessel(values: Mapping[str, Any]) -> None:
    """Draws the vessel schema would refuse every time are refused when the file is read: a
    Gunnerus faster than its steady top speed (the kinematic model has no such limit), and a
    current that is not below ``MAX_CURRENT_RATIO`` of the slowest own speed drawn."""
    from setbased.platforms.vessel import steady_top_speed_mps
    from setbased.scenarios.vessel import MAX_CURRENT_RATIO

    slowest, top = _span(values.get("speed_mps"), (3.0, 5.0))
    current = _span(values.get("current_speed_mps"), (0.0, 0.0))[1]
    if current >= MAX_CURRENT_RATIO * slowest:
        raise ValueError(
            f"parameters.current_speed_mps: up to {current:g} m/s is not below "
            f"{MAX_CURRENT_RATIO:g} x the slowest speed_mps ({slowest:g} m/s): the own ship "
            "could not keep its course over ground"
        )
    model = values.get("model", "kinematic")
    if "gunnerus" not in (model if isinstance(model, list) else [model]):
        return
    limit = steady_top_speed_mps()
    if top >= limit:
        raise ValueError(
            f"parameters.speed_mps: {top:g} m/s is not below the Gunnerus model's steady top "
            f'speed {limit:.2f} m/s (use model = "kinematic" for faster ships)'
        )


_RANDOM_VESSEL = Family(
    name="vessel-random",
    platform="vessel",
    description="random encounters with 1-3 (or more) target ships, optionally in a current",
    params=(
        Param("n_targets", "int", (1, 3), low=1, high=50, doc="target ships"),
        Param("speed_mps", "float", (3.0, 5.0), low=0.5, high=20.0, doc="own speed [m/s]"),
        Param("model", "choice", "kinematic", ("kinematic", "gunnerus"), doc="vessel model"),
        Param(
            "current_speed_mps",
            "float",
            0.0,
            low=0.0,
            high=5.0,
            doc="current speed [m/s] (0: none)",
        ),
        Param(
            "current_direction_deg",
            "float",
            0.0,
            low=0.0,
            high=360.0,
            doc="current towards [deg]",
        ),
    ),
    generate=_random_vessel,
    measure=random_vessel_measure,
    requires="setbased.vessel.encounters:random_encounter",
    check=_check_random_vessel,
)


# --- arm ------------------------------------------------------------------------------------


def _random_arm(
    rng: np.random.Generator, _p: dict[str, Any], name: str
) -> tuple[Any, dict[str, Any]]:
    module = importlib.import_module("setbased.arm.random_family")
    scenario, derived = module.random_arm_scenario(rng)
    scenario = scenario.model_copy(update={"name": name})
    return scenario, dict(derived)


_ARM = Family(
    name="arm-obstacles",
    platform="arm",
    description="random arm obstacles on the start-goal segment (arm area's generator)",
    params=(),
    generate=_random_arm,
    requires="setbased.arm.random_family:random_arm_scenario",
)

#: Every family by name.
FAMILIES: dict[str, Family] = {
    f.name: f for f in (_ARENA, _OPEN, _ENCOUNTERS, _RANDOM_VESSEL, _ARM)
}
