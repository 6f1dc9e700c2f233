"""The compiled hot path of the model-file arm against its references, step by step and over
whole runs: point Jacobians vs ``mj_jac``, the screen vs the numpy broad phase, the slots'
values and gradients vs ``pair_distance`` / ``pair_jacobian``, the skipped slot assignment vs
the full one."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest

from setbased.arm.collision import BroadPhase, pair_distance, pair_jacobian
from setbased.arm.mjcontrol import MjArmController
from setbased.arm.mjmodel import MjArm, load_spec
from setbased.arm.mjrobots import arm7_mjcf, ur5_mjcf
from setbased.arm.mjtasks import whole_body_pairs
from setbased.contract import ArmObservation
from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario
from setbased.sim import arm_model

#: A chain with a slide joint, a hinge that is not controlled and a body on a free branch.
_MIXED = """
<mujoco><worldbody>
  <body name="base"><joint name="lift" type="slide" axis="0.2 0 1" range="-0.3 0.3"/>
    <geom type="box" size="0.1 0.1 0.05"/>
    <body name="upper" pos="0 0 0.1"><joint name="shoulder" axis="0 1 0" range="-2 2"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0.1" size="0.04"/>
      <body name="fore" pos="0.3 0 0.1"><joint name="free_wrist" axis="1 0 0"/>
        <geom type="capsule" fromto="0 0 0 0 0.2 0.2" size="0.03"/>
        <body name="tip" pos="0 0.2 0.2"><joint name="tip" axis="0 0.6 0.8" range="-3 3"/>
          <geom type="sphere" size="0.03"/><site name="ee"/>
        </body>
      </body>
    </body>
  </body>
  <body name="loose" pos="1 0 0"><joint name="loose" axis="0 0 1"/><geom size="0.05"/></body>
  <geom name="ball" type="sphere" size="0.1" pos="0.5 0.3 0.4"/>
</worldbody></mujoco>
"""


@pytest.mark.parametrize(
    ("xml", "joints"),
    [(ur5_mjcf(), None), (arm7_mjcf(), None), (_MIXED, ["lift", "shoulder", "tip"])],
    ids=["ur5", "arm7", "slide-and-uncontrolled"],
)
def test_point_jacobians_equal_mj_jac(xml: str, joints: list[str] | None) -> None:
    arm = MjArm(load_spec(xml=xml).compile(), joints=joints)
    rng = np.random.default_rng(3)
    bodies = np.arange(arm.model.nbody, dtype=np.int64)
    worst = 0.0
    moved = 0
    for _ in range(30):
        q = rng.uniform(np.maximum(arm.lower_rad, -3), np.minimum(arm.upper_rad, 3))
        arm.state(q)
        points = rng.uniform(-0.5, 0.5, (bodies.shape[0], 3))
        jacp, jacr = arm.point_jacobians(bodies, points)
        for b in bodies:
            ref_p, ref_r = arm.jacobian_columns(int(b), points[b])
            worst = max(worst, float(np.max(np.abs(jacp[b] - ref_p))))
            worst = max(worst, float(np.max(np.abs(jacr[b] - ref_r))))
            moved += int(np.any(ref_p != 0.0))
    assert worst < 1e-12
    assert moved >= 30 * 3  # the comparison covers bodies the joints move


def test_point_jacobians_refuse_bad_shapes() -> None:
    arm = MjArm(load_spec(xml=arm7_mjcf()).compile())
    with pytest.raises(InvalidParameterError, match="points_m"):
        arm.point_jacobians(np.array([1, 2]), np.zeros((3, 3)))
    with pytest.raises(InvalidParameterError, match="bodies"):
        arm.point_jacobians(np.array([arm.model.nbody]), np.zeros((1, 3)))


def test_the_controller_refuses_a_non_finite_or_misshaped_q() -> None:
    sc = load_scenario("arm7-shelf")
    scene = arm_model.build_scene(sc)
    controller = arm_model.build_controller(sc, scene)
    q = np.array(sc.model.start_q_rad)
    bad = q.copy()
    bad[2] = np.nan
    with pytest.raises(InvalidParameterError, match="finite"):
        controller.step(ArmObservation(t_s=0.0, q_rad=bad))
    with pytest.raises(InvalidParameterError, match="shape"):
        controller.step(ArmObservation(t_s=0.0, q_rad=q[:-1]))


class _Checked(MjArmController):
    """Compares every step's slot table with the reference functions (and counts)."""

    seen: dict[str, int]
    worst: float

    def _fill_slots(self) -> None:
        super()._fill_slots()
        table, arm = self._table, self.arm
        npairs = len(self.pairs)
        for k, item in enumerate(table.items):
            if item < 0:
                assert table.values[k] == 1.0
                assert not np.any(table.gradients[k])
                self.seen["empty"] += 1
            elif item >= npairs:
                side = item - npairs
                joint = self._limit_joint[side // 2]
                q = arm.data.qpos[arm.qpos_adr[joint]]
                ref = q - self._limit_lower[side // 2]
                if side % 2:
                    ref = self._limit_upper[side // 2] - q
                assert table.values[k] == pytest.approx(ref, abs=1e-15)
                expected = np.zeros(arm.n)
                expected[joint] = 1.0 if side % 2 == 0 else -1.0
                np.testing.assert_array_equal(table.gradients[k], expected)
                self.seen["joint"] += 1
            else:
                pair = self.pairs[item]
                witness = pair_distance(arm, pair)
                value = witness.distance_m - pair.safe_distance_m
                rate = 0.0
                mocap = int(arm.model.body_mocapid[arm.model.geom_bodyid[pair.geom2]])
                if self._feedforward and mocap >= 0 and self.obstacle_motion is not None:
                    rate = float(witness.normal @ self.obstacle_motion.velocity_mps[mocap])
                    value += rate * self.dt_s
                    self.seen["moving"] += 1
                self.worst = max(self.worst, abs(table.values[k] - value))
                self.worst = max(self.worst, abs(table.obstacle_rate_mps[k] - rate))
                gradient = pair_jacobian(arm, pair, witness)
                self.worst = max(self.worst, float(np.max(np.abs(table.gradients[k] - gradient))))
                self.seen[pair.kind] += 1


def _checked(sc: Any) -> _Checked:
    scene = arm_model.build_scene(sc)
    ref = arm_model.build_controller(sc, scene)
    controller = _Checked.__new__(_Checked)
    controller.__dict__.update(ref.__dict__)
    controller.seen = {"empty": 0, "joint": 0, "obstacle": 0, "self": 0, "moving": 0}
    controller.worst = 0.0
    return controller


@pytest.mark.parametrize("name", ["arm7-shelf", "arm7-moving"])
def test_slot_kernel_equals_the_reference_functions_over_a_run(name: str) -> None:
    sc = load_scenario(name)
    if name == "arm7-moving":
        sc = sc.model_copy(update={"duration_s": 2.6})
    else:  # joint limits close enough to take slots
        sc = sc.model_copy(
            update={"control": sc.control.model_copy(update={"activation_rad": 1.5})}
        )
    controller = _checked(sc)
    result = arm_model.simulate(sc, controller=controller)
    assert controller.worst < 1e-12
    seen = controller.seen
    assert seen["obstacle"] >= 50, seen
    assert seen["empty"] >= 50, seen
    if name == "arm7-moving":
        assert seen["moving"] >= 20, seen
    else:
        assert seen["joint"] >= 20, seen
    assert arm_model.compute_metrics(result)["safe_set_violations"] == 0


class _AlwaysReassign(MjArmController):
    def _assign_slots(self, screened: int) -> int:
        return self._reassign()


@pytest.mark.parametrize("name", ["arm7-shelf", "arm7-moving"])
def test_skipping_an_unchanged_slot_assignment_changes_nothing(name: str) -> None:
    sc = load_scenario(name).model_copy(update={"duration_s": 2.0})
    scene = arm_model.build_scene(sc)
    ref = arm_model.build_controller(sc, scene)
    full = _AlwaysReassign.__new__(_AlwaysReassign)
    full.__dict__.update(arm_model.build_controller(sc, arm_model.build_scene(sc)).__dict__)
    a = arm_model.simulate(sc, controller=ref)
    b = arm_model.simulate(sc, controller=full)
    assert np.any(a.frozen)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.frozen, b.frozen)


def test_screen_equals_the_numpy_broad_phase() -> None:
    spec = load_spec(xml=arm7_mjcf())
    g = mujoco.mjtGeom
    w = spec.worldbody
    w.add_geom(name="ball", type=g.mjGEOM_SPHERE, size=[0.08, 0, 0], pos=[0.4, 0.2, 0.6])
    w.add_geom(name="crate", type=g.mjGEOM_BOX, size=[0.1, 0.15, 0.05], pos=[0.3, -0.4, 0.5])
    w.add_geom(name="table", type=g.mjGEOM_PLANE, size=[1, 1, 0.01], pos=[0, 0, 0.05])
    arm = MjArm(spec.compile())
    obstacles = [arm.geom_id(n) for n in ("ball", "crate", "table")]
    pairs = whole_body_pairs(arm, obstacles, safe_distance_m=0.02)
    controller = MjArmController(arm, site="ee", goal_m=[0.4, 0.0, 0.4], pairs=pairs)
    ref = BroadPhase(arm, pairs, activation_m=0.05, backend="numpy")
    rng = np.random.default_rng(4)
    near = 0
    for _ in range(50):
        q = rng.uniform(arm.lower_rad, arm.upper_rad)
        arm.state(q)
        controller._screen(q)
        bounds = ref.lower_bounds_m()
        np.testing.assert_allclose(controller._bounds, bounds, atol=1e-12, rtol=0)
        np.testing.assert_array_equal(controller._near[: len(pairs)], ref.near(bounds))
        near += int(np.count_nonzero(controller._near[: len(pairs)]))
    assert near >= 20
