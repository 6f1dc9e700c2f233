"""The paper's four R/V Gunnerus experiments (Sec. 7), plus the current and overlap cases."""

import math

import numpy as np
import pytest

from setbased.mobile import ObstacleState, Situation, classify
from setbased.scenarios import load_scenario

# scenario -> (situation at the start of avoidance, lambda the paper reports)
PAPER = {
    "gunnerus-munkholmen": ("stationary", -1),  # less sharp turn: counter-clockwise
    "gunnerus-head-on": ("head-on", -1),
    "gunnerus-crossing-right": ("crossing-from-right", -1),
    "gunnerus-overtaking": ("overtaking", 1),  # less sharp turn: clockwise, as in Fig. 14
}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_paper_experiment(name, builtin_run):
    result, m = builtin_run(name)
    assert m["safe_set_violations"] == 0
    (obs,) = m["obstacles"]
    assert obs["min_distance_m"] >= obs["safe_radius_m"] - 1.0
    assert obs["min_distance_m"] <= obs["safe_radius_m"] + 15.0  # it does track R_s
    # avoidance switched on once and off again
    assert m["mode_switches"] == 2
    assert obs["avoidance_activations"] == 1
    assert m["time_in_avoidance_s"] > 100.0
    assert (obs["situation"], obs["direction"]) == PAPER[name]
    assert m["rejoined_path"]
    assert m["final_crosstrack_m"] < 5.0
    assert m["k_saturated_steps"] == 0
    mode = result.mode
    assert mode[0] == 0
    assert mode[-1] == 0


def test_less_sharp_turn_really_is_less_sharp(builtin_run):
    # at the switch to avoidance, the chosen psi_oa is the one closer to the heading
    for name in ("gunnerus-munkholmen", "gunnerus-overtaking"):
        result, _ = builtin_run(name)
        k = int(np.flatnonzero(result.mode == 1)[0])
        turn = abs(math.remainder(result.psi_des_rad[k] - result.psi_rad[k], 2 * math.pi))
        assert turn < math.radians(90.0)


def test_overtaking_scenario_is_an_overtaking():
    sc = load_scenario("gunnerus-overtaking")
    t = sc.targets[0]
    c = math.radians(t.course_deg)
    obs = ObstacleState(t.position_m[0], t.position_m[1], math.cos(c), math.sin(c), 400.0, 800.0)
    psi = sc.path.alpha_rad
    for name in ("omega", "bearing"):
        got = classify(name, x_m=0.0, y_m=0.0, psi_rad=psi, speed_mps=sc.speed_mps, obstacle=obs)
        assert got is Situation.OVERTAKING
    # the paper's literal (-650, 1100) m would be astern: never overtaken by a slower target
    behind = obs._replace(x_m=-650.0, y_m=1100.0)
    bearing = math.atan2(behind.y_m, behind.x_m) - psi
    assert abs(math.remainder(bearing, 2 * math.pi)) > math.radians(112.5)


def test_current_side_slip_term_removes_the_offset(builtin_run):
    _, on = builtin_run("gunnerus-current")
    assert on["safe_set_violations"] == 0
    assert on["final_crosstrack_m"] < 2.0
    from setbased.sim.vessel import compute_metrics, simulate

    off_sc = load_scenario("gunnerus-current").model_copy(update={"side_slip": "off"})
    off = compute_metrics(simulate(off_sc))
    assert off["final_crosstrack_m"] > 10.0  # steady drift without beta_des


def test_overlapping_merge_steers_into_a_real_obstacle(builtin_run):
    _, cost = builtin_run("usv-overlapping")
    _, merge = builtin_run("usv-overlapping-merge")
    assert cost["safe_set_violations"] == 0
    assert cost["rejoined_path"]
    assert merge["virtual_obstacle_steps"] > 0
    assert merge["safe_set_violations"] > 0  # Fig. 15: the flaw of merging
    worst = max(merge["obstacles"], key=lambda o: o["violation_depth_m"])
    assert worst["violation_depth_m"] > 1.0
