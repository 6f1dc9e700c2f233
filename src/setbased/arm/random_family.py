"""A random family of UR5 scenarios for attacking the guarantee (campaigns, property tests).

:func:`random_arm_scenario` draws one validated :class:`~setbased.scenarios.arm.ArmScenario`
from a :class:`numpy.random.Generator`: the paper's start and goal perturbed, one to three
spheres, columns or capsules on or near the start-goal segment of the end effector (some
guarding the wrist instead), random gain, damping, bands, joint limits and speed limits, on
the paper's or the nominal UR5. Every start is safe (each watched point at least 2 mm outside
its safe set, each joint inside its limits); the obstacles may make the goal unreachable, which
is fine: the family tests safety, not convergence. Same generator state = same scenario.
"""

from __future__ import annotations

import math

import numpy as np

from setbased.arm.kinematics import ArmState, LinkPoint
from setbased.arm.ur5 import ur5
from setbased.scenarios.arm import ArmScenario

__all__ = ["PAPER_GOAL_M", "PAPER_START_Q_RAD", "random_arm_scenario"]

#: The paper's start configuration (end effector at (0.50, -0.40, 0.30) m along +x).
PAPER_START_Q_RAD = (-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708)

#: The paper's goal (eq. (21)) [m].
PAPER_GOAL_M = (0.55, 0.40, 0.30)

#: The wrist's watched point: the origin of frame 4 (the wrist-1 joint).
_WRIST_LINK = 4

#: Minimum start clearance of every watched point [m].
_START_MARGIN_M = 2e-3

_KINDS = ("sphere", "column", "capsule")


def _unit(v: np.ndarray) -> np.ndarray:
    out: np.ndarray = v / float(np.linalg.norm(v))
    return out


def _distance(
    kind: str, p: np.ndarray, centre: np.ndarray, axis: np.ndarray, length: float
) -> float:
    d = p - centre
    if kind == "sphere":
        return float(np.linalg.norm(d))
    k = float(d @ axis)
    if kind == "capsule":
        k = min(max(k + 0.5 * length, 0.0), length) - 0.5 * length
    return float(np.linalg.norm(d - axis * k))


def random_arm_scenario(
    rng: np.random.Generator,
) -> tuple[ArmScenario, dict[str, float | int | str]]:
    """Draw one scenario of the family.

    Args:
        rng: The generator (the only source of randomness).

    Returns:
        The validated scenario and every generated parameter, flat (``obstacle<i>_kind``,
        ``obstacle<i>_radius_m``, ... ; a campaign table row).
    """
    preset = "ur5" if rng.random() < 0.5 else "ur5-nominal"
    chain = ur5("paper" if preset == "ur5" else "nominal")
    q0 = np.array(PAPER_START_Q_RAD) + rng.normal(0.0, 0.08, 6)
    state = ArmState.compute(chain, q0)
    p0 = state.ee_position
    goal = np.array(PAPER_GOAL_M) + rng.uniform(-0.08, 0.08, 3)
    wrist0 = state.point_position(LinkPoint(_WRIST_LINK))
    gain = float(rng.uniform(0.2, 3.0))
    damping = float(10.0 ** rng.uniform(-3.0, math.log10(5e-2)))
    band_m = float(rng.uniform(1e-3, 1e-2))
    band_rad = float(rng.uniform(2e-3, 2e-2))
    params: dict[str, float | int | str] = {
        "preset": preset,
        "gain_per_s": gain,
        "damping": damping,
        "band_m": band_m,
        "band_rad": band_rad,
        **{f"start_q{i + 1}_rad": float(v) for i, v in enumerate(q0)},
        **{f"goal_{a}_m": float(v) for a, v in zip("xyz", goal)},
    }
    obstacles: list[dict[str, object]] = []
    count = int(rng.integers(1, 4))
    params["obstacles"] = count
    for i in range(count):
        kind = _KINDS[int(rng.integers(0, 3))]
        wrist = rng.random() < 0.3
        radius = float(rng.uniform(0.04, 0.10))
        length = float(rng.uniform(0.1, 0.3))
        if kind == "column":
            axis = _unit(np.array([rng.normal(0, 0.2), rng.normal(0, 0.2), 1.0]))
        else:
            axis = _unit(rng.normal(size=3))
        if wrist:  # ahead of the wrist, in the direction the end effector must travel
            watched = wrist0
            ahead = _unit(goal - p0 + rng.normal(0.0, 0.1, 3))
            centre = wrist0 + ahead * (radius + float(rng.uniform(0.01, 0.06)))
            link = _WRIST_LINK
        else:
            watched = p0
            s = float(rng.uniform(0.2, 0.8))
            centre = p0 + s * (goal - p0) + rng.normal(0.0, 0.03, 3)
            link = -1
        while True:  # shrink, then push away, until the start is safe
            dist = _distance(kind, watched, centre, axis, length)
            if dist - radius >= _START_MARGIN_M:
                break
            if dist - _START_MARGIN_M >= 0.01:
                radius = dist - _START_MARGIN_M
                continue
            centre = centre + 0.03 * _unit(rng.normal(size=3))
        name = f"obstacle{i}"
        spec: dict[str, object] = {"kind": kind, "name": name, "radius_m": radius, "link": link}
        if kind == "sphere":
            spec["center_m"] = [float(v) for v in centre]
        elif kind == "column":
            spec["point_m"] = [float(v) for v in centre]
            spec["axis"] = [float(v) for v in axis]
        else:
            spec["point_m"] = [float(v) for v in centre - 0.5 * length * axis]
            spec["axis"] = [float(v) for v in axis]
            spec["length_m"] = length
        obstacles.append(spec)
        params[f"{name}_kind"] = kind
        params[f"{name}_radius_m"] = radius
        params[f"{name}_link"] = link
        params[f"{name}_wrist"] = int(wrist)
        for a, v in zip("xyz", centre):
            params[f"{name}_{a}_m"] = float(v)
        params[f"{name}_length_m"] = length if kind == "capsule" else 0.0
    data: dict[str, object] = {
        "platform": "arm",
        "name": "arm-family",
        "duration_s": 8.0,
        "rate_hz": 125.0,
        "robot": {"preset": preset, "start_q_rad": [float(v) for v in q0]},
        "task": {"goal_m": [float(v) for v in goal], "gain_per_s": gain},
        "obstacles": obstacles,
        "controller": {"damping": damping, "band_m": band_m, "band_rad": band_rad},
    }
    limited = int(rng.integers(0, 3))
    params["joint_limits"] = limited
    if limited:
        joints = sorted(int(j) for j in rng.choice(6, size=limited, replace=False))
        lower, upper = [], []
        for j in joints:
            lo = float(np.degrees(q0[j] - rng.uniform(0.05, 0.8)))
            hi = float(np.degrees(q0[j] + rng.uniform(0.05, 0.8)))
            lower.append(lo)
            upper.append(hi)
            params[f"joint{j + 1}_lower_deg"] = lo
            params[f"joint{j + 1}_upper_deg"] = hi
        data["joint_limits"] = {
            "joints": [j + 1 for j in joints],
            "lower_deg": lower,
            "upper_deg": upper,
        }
    speed = float(rng.uniform(0.5, math.pi))
    params["joint_speed_limit_rps"] = speed
    data["robot"] = {**data["robot"], "joint_speed_limit_rps": [speed] * 6}  # type: ignore[dict-item]
    scenario = ArmScenario.model_validate(data)
    return scenario, params
