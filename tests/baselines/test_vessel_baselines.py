"""Vessel baselines in a small closed loop of the kinematic vessel (platforms/vessel.py)."""

import math

import numpy as np
import pytest

from setbased.baselines import make_controller
from setbased.baselines.vessel import kuwata_situation
from setbased.campaign.encounters import standard_encounter
from setbased.contract import VesselObservation
from setbased.platforms.vessel import kinematic_step

R_S = 200.0


def _encounter(kind, dcpa_m):
    p = {
        "encounter": kind,
        "speed_mps": 4.0,
        "target_speed_ratio": 0.8,
        "dcpa_m": dcpa_m,
        "tcpa_s": 400.0,
        "course_jitter_deg": 0.0,
        "current_speed_mps": 0.0,
        "current_direction_deg": 0.0,
        "vessel_model": "kinematic",
        "safe_radius_m": R_S,
        "mode_radius_m": 800.0,
        "dt_s": 0.5,
    }
    scenario, _ = standard_encounter(np.random.default_rng(0), p, name=kind)
    return scenario


def _loop(scenario, controller):
    """Min distance [m] and the target's relative bearing at that moment [deg]."""
    kp = scenario.kinematic.build()
    tgt = scenario.targets[0]
    c = math.radians(tgt.course_deg)
    vt = np.array([tgt.speed_mps * math.cos(c), tgt.speed_mps * math.sin(c)])
    state = (0.0, 0.0, 0.0, scenario.speed_mps, 0.0, 0.0)
    best = (math.inf, 0.0)
    for k in range(round(scenario.duration_s / scenario.dt_s)):
        t = k * scenario.dt_s
        pt = np.array(tgt.position_m) + vt * t
        obs = VesselObservation(
            t, np.array(state[:3]), np.array(state[3:]), pt[None, :], vt[None, :], np.zeros(2)
        )
        cmd, _ = controller.step(obs)
        state = kinematic_step(state, cmd.surge_mps, cmd.heading_rad, scenario.dt_s, kp)
        d = math.hypot(pt[0] - state[0], pt[1] - state[1])
        if d < best[0]:
            bearing = math.atan2(pt[1] - state[1], pt[0] - state[0]) - state[2]
            best = (d, math.degrees(math.remainder(bearing, 2 * math.pi)))
    return best, state


@pytest.mark.parametrize("name", ["vo", "sbmpc"])
@pytest.mark.parametrize("dcpa_m", [0.0, -30.0])
def test_head_on_pass_port_to_port(name, dcpa_m):
    sc = _encounter("head-on", dcpa_m)
    (d_min, bearing), state = _loop(sc, make_controller(sc, name=name))
    assert d_min >= R_S
    assert bearing < 0.0  # the target is passed on the own port side (rule 14)
    assert abs(state[1]) < 20.0  # back on the path (measured: within 3 m)
    assert state[0] > 3500.0  # and well past the encounter (the path ends at 4400 m)


def test_without_avoidance_the_head_on_collides():
    sc = _encounter("head-on", 0.0)
    (d_min, _), state = _loop(sc, make_controller(sc, name="none"))
    assert d_min < 10.0
    assert abs(state[1]) < 1.0


def test_kuwata_situations():
    own, psi, v = np.zeros(2), 0.0, np.array([4.0, 0.0])
    assert kuwata_situation(own, psi, v, np.array([1000.0, 5.0]), np.array([-3.0, 0.1])) == (
        "head-on"
    )
    assert kuwata_situation(own, psi, v, np.array([500.0, 0.0]), np.array([1.0, 0.0])) == (
        "overtaking"
    )
    assert kuwata_situation(own, psi, v, np.array([-500.0, 0.0]), np.array([6.0, 0.0])) == (
        "overtaken"
    )
    assert kuwata_situation(own, psi, v, np.array([500.0, 500.0]), np.array([0.0, -3.0])) == (
        "crossing-starboard"
    )
    assert kuwata_situation(own, psi, v, np.array([500.0, -500.0]), np.array([0.0, 3.0])) == (
        "crossing-port"
    )


def test_sbmpc_holds_its_behaviour_between_replans():
    sc = _encounter("head-on", 0.0)
    ctl = make_controller(sc, name="sbmpc", replan_s=5.0)
    tgt = sc.targets[0]
    c = math.radians(tgt.course_deg)
    vt = np.array([tgt.speed_mps * math.cos(c), tgt.speed_mps * math.sin(c)])
    offsets = []
    for k in range(20):
        t = 300.0 + 0.5 * k  # range 720 m: within R_m
        pt = np.array(tgt.position_m) + vt * t
        obs = VesselObservation(
            t, np.array([4.0 * t, 0.0, 0.0]), np.array([4.0, 0, 0]), pt[None], vt[None], np.zeros(2)
        )
        offsets.append(ctl.step(obs)[1].course_offset_rad)
    assert offsets[1:10] == [offsets[0]] * 9  # held for 5 s (10 steps of 0.5 s)
    assert any(o > 0 for o in offsets)  # and it turns to starboard in a head-on
