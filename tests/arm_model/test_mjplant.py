"""The physics plant's servo extensions: per-joint gains from a bandwidth, velocity
feed-forward, gravity compensation; each switched off by its key."""

from __future__ import annotations

import numpy as np
import pytest

from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.sim import arm_model

_PLAIN = {"servo_bandwidth_hz": None, "servo_feedforward": False, "gravity_compensation": False}


def _physics(sc: ArmModelScenario, **model: object) -> ArmModelScenario:
    cfg = sc.model.model_copy(update={"plant": "physics", **model})
    return sc.model_copy(update={"model": cfg})


def test_servo_extensions_track_the_reference_closer_than_the_plain_servo() -> None:
    sc = load_scenario("arm7-shelf").model_copy(update={"duration_s": 1.5})
    kinematic = arm_model.simulate(sc)
    tuned = arm_model.simulate(_physics(sc))
    plain = arm_model.simulate(_physics(sc, **_PLAIN))
    assert np.max(tuned.tracking_error_rad) < 0.25 * np.max(plain.tracking_error_rad)
    gap_tuned = np.max(np.abs(tuned.min_clearance_m - kinematic.min_clearance_m))
    gap_plain = np.max(np.abs(plain.min_clearance_m - kinematic.min_clearance_m))
    assert gap_tuned < 0.5 * gap_plain
    m = arm_model.compute_metrics(tuned)
    assert m["contact_steps"] == 0
    assert m["max_joint_torque_nm"] == pytest.approx(float(np.max(tuned.joint_torque_nm)))
    assert m["max_joint_torque_nm"] > 0.0
    assert arm_model.compute_metrics(kinematic)["max_joint_torque_nm"] == 0.0


def test_gravity_compensation_removes_the_static_sag() -> None:
    sc = load_scenario("arm7-shelf")
    still = sc.task.model_copy(update={"gain_per_s": 1e-9})  # the reference does not move
    sc = sc.model_copy(update={"task": still, "duration_s": 1.0})
    sag = arm_model.simulate(_physics(sc, gravity_compensation=False))
    held = arm_model.simulate(_physics(sc))
    assert sag.tracking_error_rad[-1] > 2e-4  # gravity pulls the arm off its reference
    assert held.tracking_error_rad[-1] < 1e-2 * sag.tracking_error_rad[-1]
    # the weight is carried through the actuators: their force holds the arm
    assert np.max(held.joint_torque_nm[-1]) > 1.0


def test_each_extension_changes_the_run_and_the_plain_servo_is_reachable() -> None:
    sc = load_scenario("arm7-shelf").model_copy(update={"duration_s": 0.4})
    plain = arm_model.simulate(_physics(sc, **_PLAIN)).q
    for key, value in (
        ("servo_bandwidth_hz", 30.0),
        ("servo_feedforward", True),
        ("gravity_compensation", True),
    ):
        one = arm_model.simulate(_physics(sc, **{**_PLAIN, key: value})).q
        assert not np.allclose(one, plain, atol=1e-6), key
    scene = arm_model.build_scene(_physics(sc, **_PLAIN))
    kp = scene.arm.model.actuator_gainprm[list(scene.actuators), 0]
    np.testing.assert_array_equal(kp, 3000.0)  # the uniform servo_kp


def test_bandwidth_gains_follow_the_joint_inertia() -> None:
    sc = _physics(load_scenario("arm7-shelf"), servo_bandwidth_hz=20.0)
    scene = arm_model.build_scene(sc)
    m = scene.arm.model
    act = list(scene.actuators)
    kp, kv = m.actuator_gainprm[act, 0], -m.actuator_biasprm[act, 2]
    omega = 2 * np.pi * 20.0
    inertia = kp / omega**2
    np.testing.assert_allclose(kv, 2 * sc.model.servo_damping_ratio * inertia * omega)
    assert inertia[0] > 5 * inertia[-1]  # the shoulder carries the arm, the wrist little
    assert np.all(inertia > m.dof_armature[scene.arm.dof_adr])


def test_a_bandwidth_too_fast_for_the_timestep_is_refused() -> None:
    sc = _physics(load_scenario("arm7-shelf"), servo_bandwidth_hz=200.0)
    with pytest.raises(InvalidParameterError, match="servo_bandwidth_hz"):
        arm_model.build_scene(sc)


@pytest.mark.parametrize("hz", [1e-9, 0.5])
def test_a_bandwidth_too_slow_to_follow_the_controller_is_refused(hz: float) -> None:
    sc = _physics(load_scenario("arm7-shelf"), servo_bandwidth_hz=hz)
    with pytest.raises(InvalidParameterError, match="at least 1 Hz"):
        arm_model.build_scene(sc)
