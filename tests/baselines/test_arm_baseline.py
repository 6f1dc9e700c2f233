"""mink on the arm scenario: the MJCF equals the DH chain, and it passes the column."""

import numpy as np
import pytest

from setbased.baselines import make_controller
from setbased.baselines.arm import MinkController, scenario_mjcf
from setbased.contract import ArmObservation
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim.arm_build import build_chain

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("mink")


def _custom():
    return parse_scenario(
        {
            "platform": "arm",
            "name": "custom",
            "duration_s": 1.0,
            "robot": {
                "preset": "custom",
                "dh": {
                    "a_m": [0.1, 0.4, 0.3],
                    "d_m": [0.2, 0.0, 0.05],
                    "alpha_deg": [90.0, 0.0, -90.0],
                    "offset_deg": [10.0, -30.0, 45.0],
                },
                "start_q_rad": [0.1, 0.2, 0.3],
            },
            "task": {"goal_m": [0.4, 0.2, 0.3]},
            "obstacles": [
                {
                    "kind": "sphere",
                    "name": "s",
                    "center_m": [2, 2, 2],
                    "radius_m": 0.1,
                    "link": 2,
                    "offset_m": [0.05, -0.02, 0.03],
                },
                {
                    "kind": "sphere",
                    "name": "t",
                    "center_m": [2, 2, 2],
                    "radius_m": 0.1,
                    "link": -1,
                    "offset_m": [0.0, 0.0, 0.1],
                },
            ],
        }
    )


@pytest.mark.parametrize("which", ["ur5", "custom"])
def test_mjcf_kinematics_equal_the_dh_chain(which):
    sc = load_scenario("ur5-column") if which == "ur5" else _custom()
    chain = build_chain(sc)
    xml, pairs = scenario_mjcf(sc)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-3, 3, chain.n)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        frames = chain.frames(q)
        ee = frames[-1]
        np.testing.assert_allclose(data.site("ee_site").xpos, ee[:3, 3], atol=1e-12)
        np.testing.assert_allclose(data.site("ee_site").xmat.reshape(3, 3), ee[:3, :3], atol=1e-12)
        for i, o in enumerate(sc.obstacles):  # the watched points sit where the task watches
            frame = frames[chain.n if o.link == -1 else o.link]
            want = frame[:3, :3] @ np.array(o.offset_m) + frame[:3, 3]
            np.testing.assert_allclose(data.geom(f"point{i}").xpos, want, atol=1e-12)
    assert len(pairs) == len(sc.obstacles)


def test_mink_passes_the_column_and_reaches_the_goal():
    sc = load_scenario("ur5-column").model_copy(update={"duration_s": 20.0})
    ctl = make_controller(sc, name="mink")
    assert isinstance(ctl, MinkController)
    chain = build_chain(sc)
    q = np.array(sc.robot.start_q_rad)
    dt = 1.0 / sc.rate_hz
    clearance = []
    for k in range(round(sc.duration_s * sc.rate_hz)):
        cmd, rec = ctl.step(ArmObservation(k * dt, q))
        assert np.all(np.abs(cmd.q_dot_radps) <= np.pi + 1e-6)  # the UR5's speed limits
        q = q + cmd.q_dot_radps * dt
        p = chain.forward_kinematics(q)[:3, 3]
        clearance.append(np.hypot(p[0] - 0.52, p[1]) - 0.10)  # the column's R_s
    assert min(clearance) >= -1e-3  # mink's limit keeps the point out of the column
    assert min(clearance) < 0.05  # and the column was in the way
    assert rec.position_error_m < 1e-3
