"""A model-file arm scenario turned into one MuJoCo model: robot, obstacles, servos (extension).

:func:`build_scene` loads the robot (a file or a generated model), adds the scenario's
obstacles as world geoms (a moving one on a mocap body), an end-effector site if the scenario
names a body, and one servo actuator per controlled joint for the physics plant (position:
``kp``, ``kv`` from the damping ratio and the joint's inertia; velocity: ``kv``). Robot geoms
collide only with obstacle geoms in the physics engine (contype 2 / conaffinity 1 against
1 / 2); self-collision is the controller's and the metrics' business.

Extensions for close tracking, each switched off by its key: per-joint gains from a servo
bandwidth (``servo_bandwidth_hz``, see :func:`_servo_gains`; null uses the uniform
``servo_kp`` and ``servo_damping_ratio``) and gravity compensation through the servos
(``gravity_compensation``: MuJoCo's ``gravcomp`` on the moving bodies, applied as actuator
force, ``actgravcomp``, so a joint's actuator force limit bounds it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from setbased.arm.collision import GeomPair
from setbased.arm.mjmodel import MjArm, ModelLoadError, load_spec, urdf_velocity_limits
from setbased.arm.mjmotion import ObstacleMotion
from setbased.arm.mjrobots import (
    ARM7_SPEED_LIMITS_RPS,
    generated_mjcf,
    panda_urdf_path,
)
from setbased.arm.mjtasks import self_pairs, whole_body_pairs
from setbased.errors import InvalidParameterError
from setbased.scenarios.arm_model import (
    ArmModelScenario,
    BoxObstacle,
    CapsuleObstacle,
    MeshObstacle,
    PlaneObstacle,
    SphereObstacle,
)

__all__ = ["EE_SITE", "MIN_SERVO_BANDWIDTH_HZ", "ObstacleMotion", "Scene", "build_scene"]

#: Name of the site added at ``model.ee_body``.
EE_SITE = "setbased_ee"
#: Slowest joint-servo bandwidth accepted [Hz]: below it the physics plant lags the 125 Hz
#: controller by seconds and measures the servo rather than the controller.
MIN_SERVO_BANDWIDTH_HZ = 1.0

_PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything built from the scenario's ``[model]`` table.

    Attributes:
        arm: The arm on the scene's model (its own MjData).
        site: Name of the end-effector site.
        pairs: Collision pairs (robot-obstacle, then self).
        obstacle_geoms: Geom indices of the obstacles.
        motion: Motion of moving obstacles, None when all are static.
        actuators: Actuator index of each controlled joint, shape (n,).
    """

    arm: MjArm
    site: str
    pairs: tuple[GeomPair, ...]
    obstacle_geoms: tuple[int, ...]
    motion: ObstacleMotion | None
    actuators: tuple[int, ...]


def _quat_yaw(yaw_deg: float) -> list[float]:
    half = math.radians(yaw_deg) / 2.0
    return [math.cos(half), 0.0, 0.0, math.sin(half)]


def _quat_z_to(normal: list[float]) -> list[float]:
    z = np.array(normal, dtype=np.float64)
    z /= np.linalg.norm(z)
    axis = np.cross([0.0, 0.0, 1.0], z)
    s, c = float(np.linalg.norm(axis)), float(z[2])
    if s < 1e-12:
        return [1.0, 0.0, 0.0, 0.0] if c > 0 else [0.0, 1.0, 0.0, 0.0]
    angle = math.atan2(s, c)
    axis /= s
    return [math.cos(angle / 2), *(axis * math.sin(angle / 2)).tolist()]


def _add_obstacle(mujoco: Any, spec: Any, obstacle: Any) -> None:
    g = mujoco.mjtGeom
    kw: dict[str, Any] = {
        "name": obstacle.name,
        "contype": 1,
        "conaffinity": 2,
        "rgba": [0.3, 0.5, 0.3, 1.0]
        if isinstance(obstacle, PlaneObstacle)
        else [0.85, 0.3, 0.25, 0.35],
    }
    parent = spec.worldbody
    if obstacle.moving:
        if isinstance(obstacle, CapsuleObstacle):
            center = [(a + b) / 2 for a, b in zip(obstacle.from_m, obstacle.to_m)]
        else:
            center = list(obstacle.center_m)
        parent = spec.worldbody.add_body(name=f"{obstacle.name}_mocap", mocap=True, pos=center)
        offset = np.array(center)
    else:
        offset = np.zeros(3)
    if isinstance(obstacle, SphereObstacle):
        parent.add_geom(
            type=g.mjGEOM_SPHERE,
            size=[obstacle.radius_m, 0, 0],
            pos=(np.array(obstacle.center_m) - offset).tolist(),
            **kw,
        )
    elif isinstance(obstacle, CapsuleObstacle):
        fromto = [*(np.array(obstacle.from_m) - offset), *(np.array(obstacle.to_m) - offset)]
        parent.add_geom(type=g.mjGEOM_CAPSULE, size=[obstacle.radius_m, 0, 0], fromto=fromto, **kw)
    elif isinstance(obstacle, BoxObstacle):
        parent.add_geom(
            type=g.mjGEOM_BOX,
            size=list(obstacle.half_size_m),
            pos=(np.array(obstacle.center_m) - offset).tolist(),
            quat=_quat_yaw(obstacle.yaw_deg),
            **kw,
        )
    elif isinstance(obstacle, PlaneObstacle):
        parent.add_geom(
            type=g.mjGEOM_PLANE,
            size=[2.0, 2.0, 0.01],
            pos=list(obstacle.point_m),
            quat=_quat_z_to(obstacle.normal),
            **kw,
        )
    elif isinstance(obstacle, MeshObstacle):
        mesh_name = f"{obstacle.name}_mesh"
        scale = [obstacle.scale] * 3
        if obstacle.file is not None:
            if not Path(obstacle.file).is_file():
                raise ModelLoadError(
                    obstacle.file, f"mesh of obstacle {obstacle.name}: no such file"
                )
            spec.add_mesh(name=mesh_name, file=obstacle.file, scale=scale)
        else:
            verts = [v for row in obstacle.vertices_m or [] for v in row]
            spec.add_mesh(name=mesh_name, uservert=verts, scale=scale)
        parent.add_geom(
            type=g.mjGEOM_MESH,
            meshname=mesh_name,
            pos=(np.array(obstacle.center_m) - offset).tolist(),
            **kw,
        )


def _servo_gains(mujoco: Any, probe: MjArm, cfg: Any) -> tuple[Any, Any, Any] | None:
    """Per-joint servo gains from ``servo_bandwidth_hz`` (extension), or None (uniform kp).

    With I_i the i-th diagonal entry of the joint-space inertia (armature included) at the
    start configuration and w = 2 pi f: kp_i = I_i w^2 and kv_i = 2 zeta I_i w for a position
    servo (each joint alone a second-order loop of natural frequency w, damping ratio zeta),
    kv_i = I_i w for a velocity servo (a first-order loop of bandwidth w). A joint whose
    actuator force the model limits (``actuatorfrcrange``, a URDF's ``effort``) keeps the
    uniform servo (NaN entries): a stiffer servo saturates against the limit and overshoots
    (measured on ``panda-crate``, docs/arm_model.md).

    Returns:
        (kp, kv of the position servo, kv of the velocity servo), each shape (n,).

    Raises:
        InvalidParameterError: w times the physics timestep exceeds 1 (too fast to integrate), or
            the bandwidth is below :data:`MIN_SERVO_BANDWIDTH_HZ`.
    """
    if cfg.servo_bandwidth_hz is None or len(cfg.start_q_rad) != probe.n:
        return None  # (a wrong start length is reported by the caller)
    model = probe.model
    omega = 2.0 * math.pi * float(cfg.servo_bandwidth_hz)
    if cfg.servo_bandwidth_hz < MIN_SERVO_BANDWIDTH_HZ:
        raise InvalidParameterError(
            "model.servo_bandwidth_hz",
            cfg.servo_bandwidth_hz,
            f"must be at least {MIN_SERVO_BANDWIDTH_HZ:g} Hz: a slower servo cannot follow the "
            "controller, so the physics check would measure the servo, not the controller",
        )
    if omega * model.opt.timestep > 1.0:
        raise InvalidParameterError(
            "model.servo_bandwidth_hz",
            cfg.servo_bandwidth_hz,
            f"must be at most 1 / (2 pi timestep) = "
            f"{1.0 / (2.0 * math.pi * model.opt.timestep):.4g} Hz",
        )
    data = mujoco.MjData(model)
    data.qpos[:] = probe.qpos(np.array(cfg.start_q_rad, dtype=np.float64))
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inertia = np.diag(full)[probe.dof_adr]
    zeta = float(cfg.servo_damping_ratio)
    kp = inertia * omega**2
    kv = 2.0 * zeta * inertia * omega
    # a joint whose actuator force the model limits keeps the uniform servo (NaN here)
    limited = model.jnt_actfrclimited[probe.joint_ids].astype(bool)
    kp[limited] = np.nan
    kv[limited] = np.nan
    return kp, kv, np.where(limited, np.nan, inertia * omega)


def build_scene(scenario: ArmModelScenario) -> Scene:
    """Load the robot, add obstacles, site and servos, compile, and list the pairs.

    Raises:
        ModelLoadError: the model (or a mesh) does not load or compile.
        InvalidParameterError: an unknown joint, site, body or geom name (the field named).
    """
    import mujoco

    cfg = scenario.model
    joints = cfg.joints
    velocity: dict[str, float] = {}
    if cfg.name == "panda":
        path = panda_urdf_path()
        spec = load_spec(path)
        velocity = urdf_velocity_limits(path)
        joints = joints or _PANDA_JOINTS
    elif cfg.name is not None:
        spec = load_spec(xml=generated_mjcf(cfg.name))
    else:
        path = Path(str(cfg.file))
        spec = load_spec(path)
        if path.suffix.lower() == ".urdf":
            velocity = urdf_velocity_limits(path)
    try:
        probe = MjArm(spec.compile(), joints=joints)
    except ValueError as exc:
        raise ModelLoadError(str(cfg.file or cfg.name), str(exc)) from None
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"model.{exc.field}", exc.value, exc.problem) from None
    moving = probe.moving_bodies()
    for geom in spec.geoms:  # robot geoms collide with obstacles only
        body_id = probe.body_id(geom.parent.name) if geom.parent.name else 0
        if moving[body_id]:
            geom.contype, geom.conaffinity = 2, 1
            geom.rgba = [0.55, 0.65, 0.8, 1.0]
    if cfg.gravity_compensation:  # the servos carry the moving bodies' weight (extension)
        for body in spec.bodies:
            if body.name and moving[probe.body_id(body.name)]:
                body.gravcomp = 1.0
        for jname in probe.joint_names:
            spec.joint(jname).actgravcomp = True
    gains = _servo_gains(mujoco, probe, cfg)
    for name in cfg.obstacle_geoms:
        own = spec.geom(name)
        if own is None:
            raise InvalidParameterError("model.obstacle_geoms", name, "no geom of that name")
        own.contype, own.conaffinity = 1, 2
    for obstacle in cfg.obstacles:
        _add_obstacle(mujoco, spec, obstacle)
    site = cfg.ee_site or EE_SITE
    if cfg.ee_body is not None:
        body = spec.body(cfg.ee_body)
        if body is None:
            raise InvalidParameterError("model.ee_body", cfg.ee_body, "no body of that name")
        body.add_site(name=EE_SITE)
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.7, 0.7, 0.7]
    if not cfg.gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    for k, jname in enumerate(probe.joint_names):
        act = spec.add_actuator(
            name=f"setbased_{jname}", target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        tuned = gains is not None and bool(np.isfinite(gains[0][k]))
        if cfg.actuation == "position" and tuned and gains is not None:
            act.set_to_position(kp=float(gains[0][k]), kv=float(gains[1][k]))
        elif cfg.actuation == "position":
            act.set_to_position(kp=cfg.servo_kp, dampratio=cfg.servo_damping_ratio)
        elif tuned and gains is not None:
            act.set_to_velocity(kv=float(gains[2][k]))
        else:
            act.set_to_velocity(kv=cfg.servo_kp / 10.0)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelLoadError(str(cfg.file or cfg.name), str(exc)) from None
    if cfg.name == "arm7":
        velocity = {f"joint{i + 1}": v for i, v in enumerate(ARM7_SPEED_LIMITS_RPS)}
    arm = MjArm(
        model, joints=list(probe.joint_names), velocity_limits_rps=velocity, name=scenario.name
    )
    if cfg.joint_speed_limit_rps is not None:
        arm.speed_limits_rps = np.array(cfg.joint_speed_limit_rps, dtype=np.float64)
    if len(cfg.start_q_rad) != arm.n:
        raise InvalidParameterError(
            "model.start_q_rad", cfg.start_q_rad, f"must have {arm.n} entries (the joints)"
        )
    arm.site_id(site, field="model.ee_site")
    obstacle_geoms = [arm.geom_id(o.name, field="model.obstacles") for o in cfg.obstacles]
    obstacle_geoms += [arm.geom_id(n, field="model.obstacle_geoms") for n in cfg.obstacle_geoms]
    pairs = whole_body_pairs(arm, obstacle_geoms, safe_distance_m=cfg.safe_distance_m)
    body_pairs = [(a, b) for a, b in cfg.self_collision]
    try:
        pairs += self_pairs(arm, body_pairs, safe_distance_m=cfg.self_safe_distance_m)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"model.{exc.field}", exc.value, exc.problem) from None
    motion = None
    movers = [o for o in cfg.obstacles if o.moving]
    if movers:
        start = np.array(
            model.body_pos[model.body_mocapid >= 0][
                np.argsort(model.body_mocapid[model.body_mocapid >= 0])
            ]
        )
        vel = np.zeros_like(start)
        for obstacle in movers:
            body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{obstacle.name}_mocap"))
            vel[int(model.body_mocapid[body])] = obstacle.velocity_mps
        motion = ObstacleMotion(start, vel)
    actuators = tuple(
        int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"setbased_{j}"))
        for j in arm.joint_names
    )
    return Scene(
        arm=arm,
        site=site,
        pairs=tuple(pairs),
        obstacle_geoms=tuple(obstacle_geoms),
        motion=motion,
        actuators=actuators,
    )
