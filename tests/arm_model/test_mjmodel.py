"""The MuJoCo kinematics path against the paper's DH path, and finite-difference Jacobians."""

from __future__ import annotations

import numpy as np
import pytest

from setbased.arm import ur5
from setbased.arm.kinematics import LinkPoint
from setbased.arm.mjmodel import MjArm, ModelLoadError, load_spec
from setbased.arm.mjrobots import arm7_mjcf, ur5_mjcf
from setbased.arm.mjtasks import SiteAxisTask, SitePositionTask


@pytest.fixture(scope="module")
def mj_ur5() -> MjArm:
    return MjArm(load_spec(xml=ur5_mjcf()).compile(), name="ur5")


def test_ur5_mjcf_matches_dh_frames_and_jacobian(mj_ur5: MjArm) -> None:
    chain = ur5("paper")
    rng = np.random.default_rng(11)
    ee = mj_ur5.site_id("ee")
    worst_pose = worst_jac = worst_point = 0.0
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        dh = chain.state(q)
        state = mj_ur5.state(q)
        for k in range(7):
            pose = state.site_pose(mj_ur5.site_id(f"frame{k}"))
            worst_pose = max(worst_pose, float(np.max(np.abs(pose.matrix() - dh.frames[k]))))
        jp, jr = state.site_jacobian(ee)
        worst_jac = max(worst_jac, float(np.max(np.abs(np.vstack([jp, jr]) - dh.ee_jacobian))))
        offset = rng.uniform(-0.1, 0.1, 3)
        for link in range(1, 7):
            point = LinkPoint(link, (offset[0], offset[1], offset[2]))
            body = mj_ur5.body_id(f"frame{link}")
            world = state.point_on_body(body, offset)
            assert np.max(np.abs(world - dh.point_position(point))) < 1e-12
            jac = state.point_jacobian(body, world)
            worst_point = max(worst_point, float(np.max(np.abs(jac - dh.point_jacobian(point)))))
    assert worst_pose < 1e-12
    assert worst_jac < 1e-12
    assert worst_point < 1e-12


def _fd(fun, q: np.ndarray, h: float = 1e-6) -> np.ndarray:  # type: ignore[no-untyped-def]
    cols = []
    for i in range(q.shape[0]):
        dq = np.zeros_like(q)
        dq[i] = h
        cols.append((np.asarray(fun(q + dq)) - np.asarray(fun(q - dq))) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("xml", [ur5_mjcf(), arm7_mjcf()], ids=["ur5", "arm7"])
def test_site_tasks_jacobians_finite_difference(xml: str) -> None:
    arm = MjArm(load_spec(xml=xml).compile())
    site = arm.site_id("ee")
    pos = SitePositionTask(site, [0.3, 0.0, 0.4], gain=1.0)
    axis = SiteAxisTask(site, [1.0, 0.0, 0.0], gain=1.0)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-2.0, 2.0, arm.n)
        for task in (pos, axis):
            analytic = task.jacobian(arm.state(q))
            numeric = _fd(lambda x, t=task: t.value(arm.state(x)).copy(), q)
            assert np.max(np.abs(analytic - numeric)) < 1e-7


def test_limits_from_the_model() -> None:
    arm = MjArm(load_spec(xml=arm7_mjcf()).compile())
    assert arm.n == 7
    assert arm.lower_rad[0] == pytest.approx(-2.8973)
    assert arm.upper_rad[3] == pytest.approx(2.9)
    assert np.all(np.isinf(arm.speed_limits_rps))  # no velocity actuators, no URDF limits


def test_urdf_velocity_limits_and_joint_selection(tmp_path) -> None:  # type: ignore[no-untyped-def]
    urdf = tmp_path / "two.urdf"
    urdf.write_text(
        """<robot name="two"><link name="base"/><link name="l1">
<collision><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
</inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-1.5" upper="1.5" velocity="1.25" effort="10"/></joint></robot>"""
    )
    arm = MjArm.from_file(urdf)
    assert arm.joint_names == ("j1",)
    assert arm.speed_limits_rps[0] == pytest.approx(1.25)
    assert arm.lower_rad[0] == pytest.approx(-1.5)


def test_bad_model_file_raises_load_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><geom type='nosuch'/></worldbody></mujoco>")
    with pytest.raises(ModelLoadError, match=r"bad\.xml"):
        MjArm.from_file(bad)
    with pytest.raises(ModelLoadError, match="no such file"):
        MjArm.from_file(tmp_path / "missing.xml")
