"""Guidance under a current is done in the ground frame (beta, U and V_o over ground)."""

import math

import pytest

from setbased.mobile import GuidanceMemory, GuidanceParams, ObstacleState, algorithm3, algorithm4
from setbased.scenarios import load_scenario
from setbased.scenarios.vessel import CurrentConfig
from setbased.sim.vessel import compute_metrics, simulate

P = GuidanceParams(lookahead_oa_m=100.0, surge_des_mps=4.0, single_rule="colregs")


@pytest.mark.parametrize(
    "direction_deg",
    [0.0, 270.0, 315.0],  # across the eastbound path, along it (against), and both
)
def test_moving_target_under_current_no_violation_and_rejoins(direction_deg):
    # before the frames were made consistent: 906, 257 and 1252 violation steps and a
    # final cross-track error of 7.5, 0.0 and 12.8 m
    sc = load_scenario("gunnerus-head-on").model_copy(
        update={
            "current": CurrentConfig(speed_mps=1.5, direction_deg=direction_deg),
            "duration_s": 1800.0,
        }
    )
    result = simulate(sc)
    m = compute_metrics(result)
    assert m["safe_set_violations"] == 0
    assert m["mode_switches"] == 2
    assert m["obstacles"][0]["direction"] == -1
    assert result.mode[-1] == 0
    assert m["final_crosstrack_m"] < 0.5
    assert m["crosstrack_rms_after_rejoin_m"] < 2.0


def test_surge_keyword_sets_speed_and_side_slip():
    obs = ObstacleState(0.0, 2000.0, 0.0, -1.0, 400.0, 800.0)
    common = dict(x_m=0.0, y_m=0.0, psi_rad=math.pi / 2, psi_pf_rad=math.pi / 2, params=P)
    default = algorithm3(sway_mps=0.0, obstacle=obs, memory=GuidanceMemory(), **common)
    explicit = algorithm3(
        sway_mps=0.0, obstacle=obs, memory=GuidanceMemory(), surge_mps=4.0, **common
    )
    assert default == explicit  # None means params.surge_des_mps
    slow = algorithm3(sway_mps=0.0, obstacle=obs, memory=GuidanceMemory(), surge_mps=2.5, **common)
    assert slow.sigma_rate_mps[0] == pytest.approx(-3.5)  # U = 2.5 over ground + 1 closing
    # beta = atan2(v, u): the PF rate uses the course over ground psi_pf + beta
    crab = algorithm4(
        sway_mps=1.0, obstacles=[obs], memory=GuidanceMemory(), surge_mps=3.0, **common
    )
    beta = math.atan2(1.0, 3.0)
    expected = math.hypot(3.0, 1.0) * math.cos(-math.pi / 2 - math.pi / 2 - beta) - 1.0
    assert crab.sigma_rate_mps[0] == pytest.approx(expected)
