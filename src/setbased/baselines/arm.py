"""Arm baseline: mink's differential IK (``solve_ik``) with its ``CollisionAvoidanceLimit``.

mink (Zakka et al., MuJoCo-based weighted-QP differential inverse kinematics, the peer of
``setbased bench ur5-column``) solves, every control period, ``min_v sum_tasks |J v dt + gain
e|^2 + damping |v|^2`` subject to its limits. The model is built from the scenario's DH chain
as MJCF (:func:`setbased.arm.dh_mjcf.dh_mjcf`, the bench's builder); every obstacle of the
scenario becomes a MuJoCo geom (sphere; a column is a capsule 20 m long centred on its point;
a capsule), and its watched point (``link``, ``offset_m``) a sphere geom of radius
``point_radius_m`` on the body that carries that DH frame. Parameters:

* task: a ``FrameTask`` on ``ee_site`` with position cost 1 and orientation cost 0 (the
  scenario's position goal; the field-of-view part of the set-based equality task is not
  given to mink), ``gain = min(1, task.gain_per_s / rate_hz)``, so that the nominal
  convergence rate matches the set-based task's ``gain_per_s``;
* limits: ``VelocityLimit`` at the scenario's joint speed limits (when saturation is on),
  ``ConfigurationLimit`` (the scenario's joint limits, else +-2 pi), and one
  ``CollisionAvoidanceLimit`` with every (watched point, obstacle) pair,
  ``minimum_distance_from_collisions`` = R_s of the obstacle minus ``point_radius_m`` minus the
  obstacle geom's radius (0 when R_s is the geom radius, which it is here: the geom *is* the
  safe set), ``collision_detection_distance`` 0.2 m, gain 0.85 (mink's default);
* solver DAQP, ``damping`` 1e-3 (as the bench).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from setbased.contract import ArmCommand, ArmObservation
from setbased.scenarios.arm import ArmScenario, CapsuleObstacle, ColumnObstacle, SphereObstacle

__all__ = ["MinkController", "MinkRecord", "scenario_mjcf"]

FloatArray = NDArray[np.float64]

#: Radius of the geom standing for a watched point [m].
POINT_RADIUS_M = 1e-3


def _vec(v: Any) -> str:
    return " ".join(f"{float(x):.12g}" for x in v)


def _point_in_body(chain: Any, link: int, offset: FloatArray) -> tuple[int, FloatArray]:
    """Body index (0 = world, k = ``link{k}``, n = ee) and position there of a point fixed in
    DH frame ``link`` (see :func:`setbased.arm.dh_mjcf.dh_mjcf`)."""
    n = chain.n
    k = n if link == -1 else link
    if k == 0 or k == n:
        return k, offset
    a, d, alpha, off = (
        chain.a_m[k - 1],
        chain.d_m[k - 1],
        chain.alpha_rad[k - 1],
        chain.offset_rad[k - 1],
    )
    ca, sa = math.cos(alpha), math.sin(alpha)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    co, so = math.cos(off), math.sin(off)
    rz = np.array([[co, -so, 0.0], [so, co, 0.0], [0.0, 0.0, 1.0]])
    return k, rz @ (np.array([a, 0.0, d]) + rx @ offset)


def scenario_mjcf(scenario: ArmScenario) -> tuple[str, list[tuple[str, str]]]:
    """The arm scenario as MJCF and its (watched point geom, obstacle geom) pairs."""
    from setbased.arm.dh_mjcf import dh_mjcf
    from setbased.sim.arm_build import build_chain

    chain = build_chain(scenario)
    world: list[str] = []
    ee: list[str] = []
    links: dict[int, list[str]] = {}
    pairs: list[tuple[str, str]] = []
    for i, o in enumerate(scenario.obstacles):
        gname = f"obstacle{i}"
        if isinstance(o, SphereObstacle):
            world.append(
                f'<geom name="{gname}" type="sphere" pos="{_vec(o.center_m)}" size="{o.radius_m}"/>'
            )
        else:
            p = np.array(o.point_m, dtype=float)
            axis = np.array(o.axis, dtype=float)
            axis /= np.linalg.norm(axis)
            if isinstance(o, ColumnObstacle):
                a, b = p - 10.0 * axis, p + 10.0 * axis
            else:
                assert isinstance(o, CapsuleObstacle)
                a, b = p, p + o.length_m * axis
            world.append(
                f'<geom name="{gname}" type="capsule" fromto="{_vec(a)} {_vec(b)}" '
                f'size="{o.radius_m}"/>'
            )
        body, pos = _point_in_body(chain, o.link, np.array(o.offset_m, dtype=float))
        point = (
            f'<geom name="point{i}" type="sphere" pos="{_vec(pos)}" size="{POINT_RADIUS_M}" '
            f'mass="0.001"/>'
        )
        if body == 0:
            world.append(point)
        elif body == chain.n:
            ee.append(point)
        else:
            links.setdefault(body, []).append(point)
        pairs.append((f"point{i}", gname))
    ranges = None
    limits = scenario.joint_limits
    if limits is not None:
        full = [(-2.0 * math.pi, 2.0 * math.pi)] * chain.n
        for j, lo, hi in zip(limits.joints, limits.lower_deg, limits.upper_deg):
            full[j - 1] = (math.radians(lo), math.radians(hi))
        ranges = full
    rows = [
        (
            float(chain.a_m[i]),
            float(chain.alpha_rad[i]),
            float(chain.d_m[i]),
            float(chain.offset_rad[i]),
        )
        for i in range(chain.n)
    ]
    xml = dh_mjcf(
        rows,
        world="".join(world),
        ee="".join(ee),
        link_geoms={k: "".join(v) for k, v in links.items()},
        ranges_rad=ranges,
        name=scenario.name,
    )
    return xml, pairs


@dataclass(frozen=True)
class MinkRecord:
    """mink's decision: the end-effector position error [m] before the step."""

    position_error_m: float


class MinkController:
    """mink ``solve_ik`` with ``CollisionAvoidanceLimit`` on the arm scenario (module doc).

    Args:
        scenario: The arm scenario.
        damping: mink's Levenberg-Marquardt damping.
        collision_detection_distance_m: Distance below which a pair enters the QP.
        solver: A ``qpsolvers`` solver name.
    """

    def __init__(
        self,
        scenario: ArmScenario,
        *,
        damping: float = 1e-3,
        collision_detection_distance_m: float = 0.2,
        solver: str = "daqp",
    ) -> None:
        import mink
        import mujoco

        from setbased.sim.arm_build import speed_limits

        self.scenario = scenario
        xml, pairs = scenario_mjcf(scenario)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.dt_s = 1.0 / scenario.rate_hz
        self.solver = solver
        self.damping = damping
        self.goal = np.array(scenario.task.goal_m, dtype=float)
        self.task = mink.FrameTask(
            "ee_site",
            "site",
            position_cost=1.0,
            orientation_cost=0.0,
            gain=min(1.0, scenario.task.gain_per_s * self.dt_s),
        )
        self.task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.identity(), self.goal))
        limits: list[Any] = [mink.ConfigurationLimit(self.model)]
        n = self.model.nq
        speeds = speed_limits(scenario, n)
        if speeds is not None:
            limits.append(
                mink.VelocityLimit(self.model, {f"j{i + 1}": speeds[i] for i in range(n)})
            )
        if pairs:
            # the obstacle geom is the safe set: surfaces may touch, the point geom is tiny
            limits.append(
                mink.CollisionAvoidanceLimit(
                    self.model,
                    geom_pairs=[([p], [o]) for p, o in pairs],
                    minimum_distance_from_collisions=0.0,
                    collision_detection_distance=collision_detection_distance_m,
                )
            )
        self.limits = limits
        self.configuration = mink.Configuration(self.model)
        self.reset()

    def reset(self) -> None:
        """Back to the scenario's start configuration."""
        self.configuration.update(np.array(self.scenario.robot.start_q_rad, dtype=float))

    def ee_position_m(self, q: FloatArray) -> FloatArray:
        """End-effector position in the MuJoCo model at ``q`` [m]."""
        self.configuration.update(np.asarray(q, dtype=float))
        out: FloatArray = (
            self.configuration.get_transform_frame_to_world("ee_site", "site").translation().copy()
        )
        return out

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, MinkRecord]:
        """One control period: mink's joint velocity at the observed configuration."""
        import mink

        q = np.asarray(observation.q_rad, dtype=float)
        self.configuration.update(q)
        pos = self.configuration.get_transform_frame_to_world("ee_site", "site").translation()
        err = float(np.linalg.norm(pos - self.goal))
        v = mink.solve_ik(
            self.configuration,
            [self.task],
            self.dt_s,
            self.solver,
            damping=self.damping,
            limits=self.limits,
        )
        return ArmCommand(q_dot_radps=np.asarray(v, dtype=float)), MinkRecord(err)
