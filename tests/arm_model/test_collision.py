"""Pair tasks: finite-difference Jacobians, exact broad-phase bounds, pruned = reference."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from setbased.arm.collision import BroadPhase, CollisionPairTask, pair_distance
from setbased.arm.mjmodel import MjArm, load_spec
from setbased.arm.mjrobots import arm7_mjcf
from setbased.arm.mjtasks import self_pairs, whole_body_pairs
from setbased.scenarios import load_scenario
from setbased.sim import arm_model


@pytest.fixture(scope="module")
def scene_arm() -> tuple[MjArm, list]:  # type: ignore[type-arg]
    spec = load_spec(xml=arm7_mjcf())
    g = mujoco.mjtGeom
    w = spec.worldbody
    w.add_geom(name="ball", type=g.mjGEOM_SPHERE, size=[0.08, 0, 0], pos=[0.4, 0.2, 0.6])
    w.add_geom(
        name="bar", type=g.mjGEOM_CAPSULE, size=[0.04, 0, 0], fromto=[0.5, -0.4, 0.2, 0.5, 0.4, 0.3]
    )
    w.add_geom(
        name="crate",
        type=g.mjGEOM_BOX,
        size=[0.1, 0.15, 0.05],
        pos=[0.3, -0.4, 0.5],
        quat=[0.92, 0, 0, 0.38],
    )
    w.add_geom(name="table", type=g.mjGEOM_PLANE, size=[1, 1, 0.01], pos=[0, 0, 0.05])
    spec.add_mesh(name="tet", uservert=[0, 0, 0, 0.2, 0, 0, 0, 0.2, 0, 0, 0, 0.2])
    w.add_geom(name="rock", type=g.mjGEOM_MESH, meshname="tet", pos=[-0.4, 0.3, 0.5])
    arm = MjArm(spec.compile())
    obstacles = [arm.geom_id(n) for n in ("ball", "bar", "crate", "table", "rock")]
    pairs = whole_body_pairs(arm, obstacles, safe_distance_m=0.02)
    pairs += self_pairs(arm, [("link1", "link6"), ("link2", "link7")], safe_distance_m=0.01)
    return arm, pairs


def test_pair_jacobians_match_finite_differences(scene_arm) -> None:  # type: ignore[no-untyped-def]
    arm, pairs = scene_arm
    rng = np.random.default_rng(5)
    checked = {"sphere": 0, "capsule": 0, "box": 0, "plane": 0, "mesh": 0, "self": 0}
    kinds = {0: "plane", 2: "sphere", 3: "capsule", 6: "box", 7: "mesh"}
    h = 1e-6
    for _ in range(25):
        q = rng.uniform(arm.lower_rad, arm.upper_rad)
        state = arm.state(q)
        for pair in pairs:
            task = CollisionPairTask(pair)
            d0 = task.value(state)
            if not 0.01 < d0 < 1.0:
                continue
            jac = task.jacobian(state)
            numeric = np.zeros(arm.n)
            for i in range(arm.n):
                dq = np.zeros(arm.n)
                dq[i] = h
                arm.state(q + dq)
                up = pair_distance(arm, pair).distance_m
                arm.state(q - dq)
                down = pair_distance(arm, pair).distance_m
                numeric[i] = (up - down) / (2 * h)
            state = arm.state(q)
            kind = "self" if pair.kind == "self" else kinds[int(arm.model.geom_type[pair.geom2])]
            tol = 1e-4 if kind == "mesh" else 1e-6
            assert np.max(np.abs(jac - numeric)) < tol, (pair.name, jac, numeric)
            checked[kind] += 1
    assert min(checked.values()) >= 10, checked


def test_broad_phase_is_a_lower_bound(scene_arm) -> None:  # type: ignore[no-untyped-def]
    arm, pairs = scene_arm
    broad = BroadPhase(arm, pairs, activation_m=0.05)
    rng = np.random.default_rng(8)
    tight = 0
    for _ in range(100):
        arm.state(rng.uniform(arm.lower_rad, arm.upper_rad))
        bounds = broad.lower_bounds_m()
        true = np.array([pair_distance(arm, p).distance_m for p in pairs])
        assert np.all(bounds <= true + 1e-6)  # the mesh distance (GJK) is exact to ~1e-8 m
        tight += int(np.count_nonzero((true < 0.1) & (true - bounds < 0.05)))
    assert tight >= 20  # near pairs are bounded within 5 cm


def test_pruned_run_equals_every_pair_in_the_stack() -> None:
    sc = load_scenario("arm7-shelf")
    sc = sc.model_copy(update={"duration_s": 2.4})
    pruned = arm_model.simulate(sc)
    full = arm_model.simulate(
        sc.model_copy(update={"control": sc.control.model_copy(update={"pruning": "none"})})
    )
    assert np.any(pruned.frozen)  # the comparison reaches frozen pairs
    np.testing.assert_array_equal(pruned.frozen, full.frozen)
    np.testing.assert_allclose(pruned.q, full.q, atol=1e-12, rtol=0)


def test_shelf_run_keeps_every_pair_safe_and_is_deterministic() -> None:
    sc = load_scenario("arm7-shelf")
    a = arm_model.simulate(sc)
    b = arm_model.simulate(sc)
    m = arm_model.compute_metrics(a)
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] > -1e-3
    assert m["pairs_ever_frozen"] >= 1
    assert m["slot_overflow_steps"] == 0
    assert m["converged"]
    np.testing.assert_array_equal(a.q, b.q)
    frame = a.to_dataframe()
    assert len(frame) == a.time_s.shape[0]
    assert {"min_clearance_m", "q1_rad", "q_des7_rad"} <= set(frame.columns)


def test_physics_plant_tracks_and_reports_clearance() -> None:
    sc = load_scenario("arm7-shelf")
    model = sc.model.model_copy(update={"plant": "physics"})
    sc = sc.model_copy(update={"model": model, "duration_s": 1.0})
    result = arm_model.simulate(sc)
    m = arm_model.compute_metrics(result)
    assert m["plant"] == "physics"
    assert 0.0 < m["max_tracking_error_rad"] < 0.1  # gravity sag and servo lag, bounded
    assert m["contact_steps"] == 0
    assert m["min_clearance_m"] > -5e-3


def test_moving_obstacle_feedforward_keeps_the_pairs_safe() -> None:
    sc = load_scenario("arm7-moving").model_copy(update={"duration_s": 2.6})
    with_ff = arm_model.compute_metrics(arm_model.simulate(sc))
    assert with_ff["pairs_ever_frozen"] >= 1  # the ball does reach the arm's pairs
    assert with_ff["safe_set_violations"] == 0
    # the paper's frozen mode (zero rate at the frozen q) cannot give way to a moving ball
    scene = arm_model.build_scene(sc)
    plain = arm_model.build_controller(sc, scene)
    paper = arm_model.MjArmController(
        scene.arm,
        site=scene.site,
        goal_m=sc.task.goal_m,
        pairs=scene.pairs,
        dt_s=sc.dt_s,
        obstacle_motion=scene.motion,
        obstacle_feedforward=False,
    )
    assert plain.stack.n == paper.stack.n
    without = arm_model.compute_metrics(arm_model.simulate(sc, controller=paper))
    assert without["safe_set_violations"] > 0


def test_mink_baseline_runs_on_the_same_scene() -> None:
    pytest.importorskip("mink")
    sc = load_scenario("arm7-shelf").model_copy(update={"controller": "mink", "duration_s": 0.4})
    result = arm_model.simulate(sc)
    assert result.controller == "mink"
    assert result.position_error_m[-1] < result.position_error_m[0]  # it moves to the goal
    assert not np.any(result.frozen)  # mink has no modes


def test_broad_phase_kernel_equals_numpy(scene_arm) -> None:  # type: ignore[no-untyped-def]
    arm, pairs = scene_arm
    fast = BroadPhase(arm, pairs, activation_m=0.05)
    ref = BroadPhase(arm, pairs, activation_m=0.05, backend="numpy")
    if fast.backend != "numba":
        pytest.skip("numba not installed")
    rng = np.random.default_rng(9)
    for _ in range(30):
        arm.state(rng.uniform(arm.lower_rad, arm.upper_rad))
        np.testing.assert_allclose(fast.lower_bounds_m(), ref.lower_bounds_m(), atol=1e-12)


def test_self_pairs_freeze_and_hold_when_the_goal_is_inside_the_arm() -> None:
    sc = load_scenario("arm7-moving")
    model = sc.model.model_copy(update={"obstacles": [sc.model.obstacles[0]]})  # table only
    task = sc.task.model_copy(update={"goal_m": [0.05, 0.15, 0.3]})  # at the shoulder
    result = arm_model.simulate(sc.model_copy(update={"model": model, "task": task}))
    self_pairs_mask = np.array([k == "self" for k in result.pair_kinds])
    assert np.count_nonzero(np.any(result.frozen[:, self_pairs_mask], axis=0)) >= 2
    assert np.min(result.clearance_m[:, self_pairs_mask]) >= -1e-3


def test_physics_plant_is_pure_deterministic_and_drives_velocity_servos() -> None:
    sc = load_scenario("arm7-shelf")
    for actuation in ("position", "velocity"):
        model = sc.model.model_copy(update={"plant": "physics", "actuation": actuation})
        short = sc.model_copy(update={"model": model, "duration_s": 0.5})
        assembly = arm_model.build(short)
        state = assembly.state0
        qpos = state.qpos.copy()
        command, _ = assembly.controller.step(assembly.plant.observe(state, 0.0))
        after = assembly.plant.step(state, command, assembly.dt_s)
        np.testing.assert_array_equal(state.qpos, qpos)  # the input state is untouched
        assert after.t_s == pytest.approx(assembly.dt_s)
        a = arm_model.simulate(short)
        b = arm_model.simulate(short)
        np.testing.assert_array_equal(a.q, b.q)  # same scenario, same numbers
        assert 0.0 < float(np.max(a.tracking_error_rad)) < 0.1, actuation
