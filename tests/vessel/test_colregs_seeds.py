"""Regression tests of the COLREGs extension, each built from a failing seed of
``docs/scripts/vessel_encounters.py`` (the seed alone fixes the encounter: seed ``s`` has
``1 + s % 3`` targets; the script's summary lists ``failing_seeds``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from setbased.mobile import GuidanceParams, ObstacleState, Situation
from setbased.mobile.avoidance import obstacle_geometry
from setbased.scenarios import load_scenario, parse_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import compute_metrics, simulate
from setbased.vessel.derived import TurningAbility
from setbased.vessel.encounters import current_family_encounter, random_encounter
from setbased.vessel.rules import ColregsGuidance, _relative_motion
from tests.vessel.helpers import found_with


def _seed(seed: int, speed: float, model: str) -> VesselScenario:
    return random_encounter(
        np.random.default_rng(seed),
        n_targets=1 + seed % 3,
        speed_mps=speed,
        model=model,
        turning_ability=found_with(model),
    )[0]


def _run(seed: int, speed: float, model: str) -> tuple[Any, dict[str, Any]]:
    res = simulate(_seed(seed, speed, model))
    return res, compute_metrics(res)


def _verdicts(m: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {j["name"]: j for j in m["colregs"]}


def _item_26_off(monkeypatch: pytest.MonkeyPatch) -> None:
    """Rules item 26 off in the reference loop (the compiled loop always has it), for the
    regression cases of earlier items that item 26 now keeps from arising."""
    from setbased.vessel import rules

    monkeypatch.setattr(rules, "_before_the_bow", lambda *args: (args[4], args[-2]))


def _passes_then_without_item_26(sc: VesselScenario, monkeypatch: pytest.MonkeyPatch) -> Any:
    """``sc`` passes every verdict without a violation (the compiled loop, item 26 on); then
    its reference run with item 26 off (:func:`_item_26_off`)."""
    now = compute_metrics(simulate(sc))
    assert now["safe_set_violations"] == 0
    assert all(j["passed"] for j in now["colregs"]), now["colregs"]
    _item_26_off(monkeypatch)
    return simulate(sc, backend="reference")


def test_give_way_ship_leaves_the_hold_circle_astern_of_the_target():
    # 10 m/s, one crosser from starboard: the exit test asked for a non-negative rate at the
    # present heading, which the hold-distance circle keeps only to -1 % of U, so the ship
    # circled the target for 1200 s and crossed its track 1641 m ahead (rule 15)
    res, m = _run(0, 10.0, "kinematic")
    (j,) = m["colregs"]
    assert j["encounter"] == "crossing-from-right"
    assert j["passed"], j["reasons"]
    assert m["safe_set_violations"] == 0
    assert m["mode_switches"] == 2
    avoiding = float(np.sum(res.mode == 1)) * res.scenario.dt_s
    assert avoiding < 600.0  # 1200 s before


def _guidance() -> ColregsGuidance:
    return ColregsGuidance(
        GuidanceParams(lookahead_oa_m=582.0, surge_des_mps=10.0),
        approach="hold-distance",
        min_dwell_s=10.0,
        dt_s=0.2,
        turning=TurningAbility(math.radians(3.0), 10.0),
    )


def test_turn_back_is_safe_unless_it_sweeps_towards_the_obstacle_or_runs_into_r_s():
    g = _guidance()
    # a still obstacle 1100 m due north of the ship, R_s 500 m
    o = ObstacleState(1100.0, 0.0, 0.0, 0.0, 500.0, 2200.0)
    geo = obstacle_geometry(0.0, 0.0, o)
    east, west, south = 0.5 * math.pi, -0.5 * math.pi, math.pi
    # heading east, slightly closing (-1 % of U), back to a path heading south-east: safe
    psi = east - 0.01
    assert g._safe_turn_back(geo, 500.0, psi, 0.75 * math.pi, 10.0, 0.0)
    # east -> west the short way round passes through north, pointing at it: 70 s at up to
    # 10 m/s closing would take it inside R_s
    assert not g._safe_turn_back(geo, 500.0, east, west + 0.01, 10.0, 0.0)
    # closing hard at the present heading with little room left above R_s
    near = obstacle_geometry(500.0, 0.0, o)
    assert not g._safe_turn_back(near, 500.0, 0.3, south, 10.0, 0.0)
    assert g._safe_turn_back(near, 500.0, south, south, 10.0, 0.0)


def test_no_chattering_at_the_edge_of_the_action_radius():
    # 10 m/s, three ships: the hold-distance circle about one stand-on target sat within
    # metres of R_act, so the target left and re-entered the acting set every 2-10 s
    # (63 mode switches, path-following stays of 2 s)
    res, m = _run(11, 10.0, "kinematic")
    assert m["safe_set_violations"] == 0
    assert m["mode_switches"] <= 10
    mode = res.mode
    change = np.flatnonzero(mode[1:] != mode[:-1]) + 1
    stays = np.diff(change) * res.scenario.dt_s
    assert stays.min() >= 10.0 - 1e-9
    for j in m["colregs"]:
        assert j["passed"], j


def test_a_give_way_decision_is_not_forgotten_while_the_path_closes_on_the_target():
    # 4 m/s, two ships: the own ship hovered about the crosser's R_m, the encounter was
    # forgotten (outside R_m and opening at that instant), re-classified and lambda flipped
    # to +1: crossed 862 m ahead of the give-way target (rule 15)
    _, m = _run(85, 4.0, "gunnerus")
    v = _verdicts(m)
    assert v["t1"]["encounter"] == "crossing-from-right"
    assert v["t1"]["passed"], v["t1"]["reasons"]
    assert m["safe_set_violations"] == 0


def test_stand_on_ship_keeps_its_course_until_action_is_required():
    # 4 m/s, three ships: while standing on, path following (LOS back to the path) changed
    # the course at 771 m, before action was required at 741 m (rule 17)
    _, m = _run(35, 4.0, "gunnerus")
    v = _verdicts(m)
    assert v["t1"]["encounter"] == "crossing-from-left"
    assert v["t1"]["passed"], v["t1"]["reasons"]
    assert m["safe_set_violations"] == 0


def test_two_overtaken_ships_do_not_take_turns_as_the_active_one():
    # 10 m/s, three ships: two ships being overtaken, of nearly equal cost, took turns as the
    # active obstacle (lambda +1 / -1) every 5 s: 24 switches in one run
    res, m = _run(14, 10.0, "kinematic")
    assert m["safe_set_violations"] == 0
    assert m["mode_switches"] <= 12
    act = res.active
    change = np.flatnonzero(act[1:] != act[:-1]) + 1
    stays = np.diff(change) * res.scenario.dt_s
    assert stays.min() >= 10.0 - 1e-9


def test_give_way_action_is_apparent():
    # 4 m/s, seed 112 (two ships) first showed it: a mild crossing from starboard was resolved
    # with a 13 deg turn (rule 16: large enough to be apparent, 30 deg). With the stand-on
    # items 13-16 that seed no longer engages the crosser, so the turn is checked on the
    # guidance itself: a give-way target engaged dead to starboard, then seen where eq. (30)
    # asks for a small turn only (the latched lambda = -1 about a ship on the port beam)
    from setbased.mobile import Situation
    from setbased.vessel.rules import APPARENT_MARGIN_RAD, APPARENT_TURN_RAD

    g = _guidance()
    starboard = ObstacleState(1400.0, 900.0, 0.0, -2.0, 500.0, 2000.0)  # heading west
    out = g.step(x_m=0.0, y_m=0.0, psi_rad=0.0, psi_pf_rad=0.0, speed_mps=10.0,
                 beta_rad=0.0, obstacles=[starboard])  # fmt: skip
    assert g.encounters[0].situation is Situation.CROSSING_FROM_RIGHT
    assert out.mode == 1
    port_beam = ObstacleState(100.0, -1500.0, 0.0, -2.0, 500.0, 2000.0)
    out = g.step(x_m=0.0, y_m=0.0, psi_rad=0.0, psi_pf_rad=0.0, speed_mps=10.0,
                 beta_rad=0.0, obstacles=[port_beam])  # fmt: skip
    # the turn commanded until it is made: 35 deg and the margin (item 12)
    assert out.psi_des_rad == pytest.approx(APPARENT_TURN_RAD + APPARENT_MARGIN_RAD, abs=1e-12)
    assert not g.encounters[0].apparent_done
    psi = APPARENT_TURN_RAD + 0.5 * APPARENT_MARGIN_RAD  # a first-order response gets here
    g.step(x_m=0.0, y_m=0.0, psi_rad=psi, psi_pf_rad=0.0, speed_mps=10.0, beta_rad=0.0,
           obstacles=[port_beam])  # fmt: skip
    assert g.encounters[0].apparent_done


def test_give_way_apparent_turn_counts_when_a_first_order_heading_reaches_it():
    # 10 m/s, two ships: the own ship overtook a slow ship on its port side; a crosser from
    # starboard engaged and the apparent 35 deg give-way turn was commanded, but the
    # kinematic heading (first order) only approaches it, the exact test never counted it
    # as made, and the ship held that heading for 270 s across the crosser's bow (1288 m
    # ahead, rule 15)
    _, m = _run(46, 10.0, "kinematic")
    v = _verdicts(m)
    assert v["t1"]["encounter"] == "crossing-from-right"
    assert v["t1"]["passed"], v["t1"]["reasons"]
    assert m["safe_set_violations"] == 0


def test_stand_on_course_is_not_kept_in_the_middle_of_a_turn():
    # 4 m/s, two ships crossing from port: the ship left avoidance of the first and turned
    # back to the path (to port) while the second was 61 m outside its R_m; it engaged in
    # the middle of that turn, and the yaw carried the ship 6 deg further to port than the
    # course kept from engagement (rule 17: manoeuvred before action was required, and to
    # port for a ship on the own port side)
    _, m = _run(244, 4.0, "gunnerus")
    v = _verdicts(m)
    assert v["t0"]["encounter"] == "crossing-from-left"
    assert not v["t0"]["relieved"]
    assert v["t0"]["first_turn"] == "starboard"
    assert v["t0"]["passed"], v["t0"]["reasons"]
    assert m["safe_set_violations"] == 0


def test_stand_on_ship_may_turn_to_starboard_past_a_reversal(monkeypatch: pytest.MonkeyPatch):
    # 4 m/s, a head-on ship and a crosser from port: avoiding the head-on ship had turned
    # the own ship to port, towards the crosser, when action for the crosser began; the law
    # then asked for a heading just past 180 deg to starboard, which the no-port-turn clamp
    # read as a port turn and replaced by the heading at action, back towards the crosser,
    # over and over: 141 m inside R_s. Since item 26 the own ship turns to starboard before
    # the crosser engages and meets it as a head-on ship (every verdict passes), so the case
    # of item 10 is rebuilt with item 26 off.
    m = compute_metrics(_passes_then_without_item_26(_seed(427, 4.0, "gunnerus"), monkeypatch))
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] > 0.0
    v = _verdicts(m)
    assert v["t1"]["encounter"] == "crossing-from-left"
    assert v["t1"]["passed"], v["t1"]["reasons"]
    assert v["t0"]["passed"], v["t0"]["reasons"]


def test_stand_on_ship_past_a_reversal_does_not_spin_round():
    # 4 m/s, two ships: with the clamp of the test above relaxed only for a ship still
    # starboard of its heading at action, the ship passed that heading + 180 deg, was clamped
    # back to it, and turned a full circle to starboard towards the crosser from port: 30 m
    # inside R_s (this seed passed with the original clamp)
    _, m = _run(7, 4.0, "gunnerus")
    assert m["safe_set_violations"] == 0
    v = _verdicts(m)
    assert v["t1"]["encounter"] == "crossing-from-left"
    assert v["t1"]["passed"], v["t1"]["reasons"]


def test_the_hysteresis_band_yields_to_a_stand_on_duty():
    # 10 m/s, three ships: the own ship kept circling a give-way target (turning to port)
    # while it was just outside its R_m, acting only through the hysteresis band, as a
    # crosser from port engaged: a port turn at 1692 m, before action was required at
    # 1529 m, for a ship on the own port side (rule 17)
    _, m = _run(380, 10.0, "kinematic")
    v = _verdicts(m)
    assert v["t0"]["encounter"] == "crossing-from-left"
    assert not v["t0"]["relieved"]
    assert v["t0"]["first_turn"] != "port"
    assert v["t0"]["passed"], v["t0"]["reasons"]
    assert m["safe_set_violations"] == 0


def test_three_slow_ships_whose_circles_overlap_keep_r_s():
    # 4 m/s, three slow ships (0.5-1.3 m/s) whose safe circles overlap around the own ship:
    # every one-obstacle candidate of Algorithm 5 was predicted to bring another ship inside
    # R_s, the least deep one was taken step after step, and the own ship, circling one of
    # them, ran into the pocket between the other two: 35.6 m inside R_s (259 samples), then
    # looping for about 2000 s. The escape heading (item 14 of setbased.vessel.rules) leaves
    # the pocket while it is still open
    res, m = _run(215, 4.0, "gunnerus")
    assert m["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))
    assert m["min_clearance_m"] > 0.0
    assert m["extra_path_length_m"] < 3000.0  # 5859 m before


def test_escape_clearance_is_the_closest_approach_along_turn_and_line():
    from setbased.vessel.rules import _escape_clearance

    # a still ship 2000 m ahead and 300 m to starboard: keeping the heading, the closest
    # approach of the straight line, 300 m
    o = ObstacleState(2000.0, 300.0, 0.0, 0.0, 500.0, 800.0)
    kept = _escape_clearance(0.0, 0.0, 0.0, 0.0, 4.0, 0.0, o, 8.0, math.radians(6.0))
    assert kept == pytest.approx(300.0, abs=1e-6)
    # turning 90 deg to port, away from it: the range falls only while the heading comes
    # round (2022 m now, 1989 m at the least), then opens
    away = _escape_clearance(0.0, 0.0, 0.0, -0.5 * math.pi, 4.0, 0.0, o, 8.0, math.radians(6.0))
    assert 1950.0 < away < math.hypot(2000.0, 300.0)
    # turning 90 deg to starboard towards a ship 600 m abeam: the line after the turn passes
    # as far from it as the ship ran north during the turn (45 m)
    near = ObstacleState(0.0, 600.0, 0.0, 0.0, 500.0, 800.0)
    at = _escape_clearance(0.0, 0.0, 0.0, 0.5 * math.pi, 4.0, 0.0, near, 8.0, math.radians(6.0))
    assert 0.0 < at < 100.0
    # an obstacle crossing ahead with the same velocity as the own ship never closes
    twin = ObstacleState(0.0, 700.0, 4.0, 0.0, 500.0, 800.0)
    same = _escape_clearance(0.0, 0.0, 0.0, 0.0, 4.0, 0.0, twin, 8.0, math.radians(6.0))
    assert same == pytest.approx(700.0)


def test_in_doubt_a_fine_crossing_on_the_bow_is_head_on():
    # 4 m/s, one ship 17 deg off the reciprocal course with the own ship on its bow: Woerner's
    # 13 deg head-on sector called it a give-way crossing, and the starboard turn crossed its
    # bow at 680 m (rule 15); rule 14(c): in doubt, head-on, passed port to port
    _, m = _run(135, 4.0, "gunnerus")
    (j,) = m["colregs"]
    assert j["encounter"] == "head-on"
    assert j["first_turn"] == "starboard"
    assert j["passed_on"] == "port"
    assert j["passed"], j["reasons"]
    assert m["safe_set_violations"] == 0


def test_encounter_type_in_doubt_head_on_only_near_both_bows():
    from setbased.mobile import Situation
    from setbased.vessel.rules import encounter_type

    def kind(north: float, east: float, course_deg: float) -> Situation:
        c = math.radians(course_deg)
        o = ObstacleState(north, east, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 800.0)
        return encounter_type(x_m=0.0, y_m=0.0, psi_rad=0.0, speed_mps=4.0, obstacle=o)

    # 16.7 deg to starboard, heading almost at the own ship: head-on in doubt
    assert kind(1000.0, 300.0, 196.7) is Situation.HEAD_ON
    # 31 deg to starboard on the same relative line: a give-way crossing
    assert kind(1000.0, 600.0, 211.0) is Situation.CROSSING_FROM_RIGHT
    # on the bow but the own ship 40 deg off the target's bow: a crossing
    assert kind(1000.0, 300.0, 236.7) is Situation.CROSSING_FROM_RIGHT


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_island_in_a_1_mps_current_towards_west_keeps_r_s(side: float):
    # docs/scripts/vessel_currents.py, the island 50 m to either side of the path, derived
    # defaults and the extension, a 1 m/s current towards 270 deg: before this branch's
    # changes the ship left avoidance, re-activated and went 15.8 m inside R_s (515 steps) on
    # both sides
    data = load_scenario("gunnerus-munkholmen").model_dump(exclude_none=True)
    for key in ("rules", "approach", "min_dwell_s", "lookahead_pf_m", "lookahead_oa_m"):
        data.pop(key, None)
    data["duration_s"] = 2400.0
    data["islands"][0]["center_m"][0] = side * abs(data["islands"][0]["center_m"][0])
    data["current"] = {"speed_mps": 1.0, "direction_deg": 270.0}
    m = compute_metrics(simulate(parse_scenario(data)))
    assert m["safe_set_violations"] == 0
    (o,) = m["obstacles"]
    assert o["avoidance_activations"] == 1
    assert o["direction"] == (-1 if side > 0 else 1)


@pytest.mark.parametrize(
    ("seed", "speed", "model", "switches_before"),
    [(680, 10.0, "kinematic", 25), (427, 4.0, "gunnerus", 7)],
)
def test_no_one_step_stay_in_path_following_while_a_stand_on_ship_is_about_to_engage(
    seed, speed, model, switches_before
):
    """Item 15: the ship left avoidance because LOS (28) opened every target, path following
    then kept the present heading (a stand-on ship about to engage, item 9), which did not,
    and it re-entered avoidance the next step (0.2 s stays; seed 680: 25 switches)."""
    _, m = _run(seed, speed, model)
    assert m["safe_set_violations"] == 0
    assert not m["shortest_dwell_s"] <= 1.0  # NaN: a single stay
    assert m["mode_switches"] < switches_before / 2


def _in_current(seed: int, speed: float, model: str) -> VesselScenario:
    """Seed ``seed`` of ``docs/scripts/vessel_encounters.py --current`` (2-3 targets)."""
    return current_family_encounter(
        seed, speed_mps=speed, model=model, turning_ability=found_with(model)
    )[0]


@pytest.mark.parametrize(("seed", "depth_before"), [(46, 26.7), (215, 44.8)])
def test_turns_across_a_current_are_predicted_relative_to_the_water(seed, depth_before):
    """Item 16: the predictions along a turn used the ground speed and drift of the heading
    just commanded at every heading of the turn; seed 46 (0.60 m/s current, two slow ships)
    took a 154 deg turn predicted safe and ran 26.7 m into R_s, seed 215 44.8 m."""
    sc = _in_current(seed, 4.0, "gunnerus")
    assert sc.current.speed_mps > 0.4
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))
    assert int(res.mode.sum()) > 0  # it did avoid
    assert len(m["obstacles"]) >= 2


def test_relative_motion_gives_the_distance_rate_at_every_heading():
    """Item 16: with the water-relative own velocity and the obstacles' velocities relative
    to the water, the rate of eq. (42) at any heading is the exact rate of the ground motion
    (water velocity turned to that heading plus the current, minus the target's velocity)."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(200):
        x, y = rng.uniform(-2000.0, 2000.0, 2)
        water = (float(rng.uniform(0.5, 10.0)), float(rng.uniform(-1.0, 1.0)))
        current = (float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-2.0, 2.0)))
        ox, oy = rng.uniform(-3000.0, 3000.0, 2)
        ovx, ovy = rng.uniform(-5.0, 5.0, 2)
        o = ObstacleState(float(ox), float(oy), float(ovx), float(ovy), 500.0, 900.0)
        geos = [obstacle_geometry(x, y, o)]
        rel = _relative_motion(x, y, 9.9, 0.3, water, current, [o], geos)  # ground U unused
        g = rel.geos[0]
        assert g.distance_m == geos[0].distance_m
        assert g.phi_rad == geos[0].phi_rad
        for h in rng.uniform(-math.pi, math.pi, 5):
            c, s = math.cos(h), math.sin(h)
            vx = water[0] * c - water[1] * s + current[0] - o.vx_mps
            vy = water[0] * s + water[1] * c + current[1] - o.vy_mps
            exact = ((x - o.x_m) * vx + (y - o.y_m) * vy) / geos[0].distance_m
            rate = rel.speed * math.cos(g.phi_rad - h - rel.beta) - g.radial_speed_mps
            assert rate == pytest.approx(exact, abs=1e-9)
            checked += abs(current[0]) + abs(current[1]) > 0.5  # a current that matters
    assert checked > 500
    # without a current: the ground-frame values themselves (the results bit for bit)
    geos = [obstacle_geometry(0.0, 0.0, o)]
    same = _relative_motion(0.0, 0.0, 4.0, 0.1, (3.98, 0.4), (0.0, 0.0), [o], geos)
    assert (same.speed, same.beta) == (4.0, 0.1)
    assert same.geos is geos


def test_the_escape_never_commands_an_exact_reversal():
    """Item 17: the escape grid's reversal candidate was exactly psi + pi; the heading
    autopilot's error remainder(psi_des - psi) then flipped between +pi and -pi and the ship
    kept its heading for about 30 s while closing on a crossing ship (run 975 of the
    vessel-random-4mps-current campaign: 82.4 m inside R_s)."""
    from setbased.campaign import load_campaign
    from setbased.campaign.execute import scenario_for

    sc, _ = scenario_for(load_campaign("vessel-random-4mps-current"), 975)
    res = simulate(sc)
    m = compute_metrics(res)
    turn = np.abs(np.remainder(res.psi_des_rad - res.psi_rad + np.pi, 2.0 * np.pi) - np.pi)
    assert float(turn.max()) > math.radians(150.0)  # it did command a near reversal
    assert not bool(np.any(turn > np.pi - math.radians(0.5)))
    assert m["safe_set_violations"] == 0


def test_eq_30_of_each_candidate_uses_the_drift_of_its_own_heading():
    """Item 18: the controller's second pass evaluates the ground velocity at the heading the
    first pass commanded; when it then chose another obstacle, that obstacle's eq. (30)
    heading was computed with the first heading's drift (seed 176 of the current family:
    -4 deg instead of +8 deg, the range to a slow overtaken ship falling 1.2 m/s for 80 s,
    38.3 m inside R_s)."""
    from setbased.vessel.rules import _ground_speed_beta

    for psi in np.linspace(-math.pi, math.pi, 13):  # the ground velocity in the NED frame
        c, s = math.cos(psi), math.sin(psi)
        vn, ve = 3.9 * c + 0.2 * s + 0.5, 3.9 * s - 0.2 * c - 0.8  # R(psi) (3.9, -0.2) + v_c
        speed, beta = _ground_speed_beta(float(psi), (3.9, -0.2), (0.5, -0.8))
        assert speed == pytest.approx(math.hypot(vn, ve), abs=1e-12)
        assert math.remainder(psi + beta - math.atan2(ve, vn), 2 * math.pi) == pytest.approx(
            0.0, abs=1e-12
        )  # course over ground = heading + drift
    sc = _in_current(176, 4.0, "gunnerus")
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))


def test_look_aheads_are_derived_from_the_fastest_ground_speed():
    """Item 23: the derived Delta_oa and Delta_pf use U + V_c, the fastest speed over ground
    (the turning radius over ground grows with it); seed 7 of the current family (0.86 m/s,
    three ships) circled a stand-on crosser for 900 s with the water-speed Delta_oa of 140 m
    and went 16.9 m inside R_s converging onto its circle."""
    from setbased.vessel.derived import derive

    sc = _in_current(7, 4.0, "gunnerus")
    vc = sc.current.speed_mps
    assert vc > 0.8
    fast = derive(4.0 + vc, sc.turning())
    assert sc.lookahead_oa == pytest.approx(fast.lookahead_oa_m, rel=1e-12)
    assert sc.lookahead_pf == pytest.approx(fast.lookahead_pf_m, rel=1e-12)
    assert sc.lookahead_oa > 1.2 * derive(4.0, sc.turning()).lookahead_oa_m
    still = sc.model_copy(update={"current": sc.current.model_copy(update={"speed_mps": 0.0})})
    assert still.lookahead_oa == derive(4.0, sc.turning()).lookahead_oa_m  # bit for bit
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))
    assert int(res.mode.sum()) > 0  # it did avoid
    # with the water-speed look-ahead the same encounter enters R_s (the reproducer)
    old = sc.model_copy(update={"lookahead_oa_m": derive(4.0, sc.turning()).lookahead_oa_m})
    assert compute_metrics(simulate(old))["min_clearance_m"] < -10.0


def test_a_head_on_ship_run_from_is_passed_on_its_port_side():
    """Rule 14's passing side in the target's frame (``setbased.vessel.evaluation``): seed 52
    at 4 m/s, a head-on ship at 3.11 m/s; the hold-distance law turns the own ship round
    (175 deg), so at the CPA the target is astern on its starboard side, but the own ship
    went by on the target's port side."""
    _, m = _run(52, 4.0, "gunnerus")
    head_on = [j for j in m["colregs"] if j["encounter"] == "head-on"]
    assert len(head_on) == 1
    (j,) = head_on
    assert j["first_turn"] == "starboard"
    assert abs(j["max_course_change_deg"]) > 170.0  # turned round
    assert j["passed_on"] == "starboard"  # the old criterion
    assert j["side_of_target"] == "port"
    assert j["passed"], j["reasons"]


def test_either_side_targets_offer_both_sides_to_algorithm_5():
    """Item 19: a target COLREGs let the own ship pass on either side (overtaking, islands)
    is a candidate with its kept (or less sharp) lambda and with the other one, ranked one
    tier below, so the other side wins only with fewer safety or COLREGs conflicts; a
    rule-bound target keeps its one lambda. Reproducers: seed 239 at 10 m/s passed the ship
    it overtook on the less sharp side and then crossed 1421 m ahead of a give-way crosser
    (rule 15); seed 569 of the current family (0.77 m/s, three ships) went 23.3 m inside
    R_s. Since item 23 the crosser of seed 239 does not engage at all: the side for the
    overtaken ships is chosen with it in view while it is about to engage."""
    res, m = _run(239, 10.0, "kinematic")
    verdicts = _verdicts(m)
    assert sorted(j["encounter"] for j in verdicts.values()) == [
        "not-engaged",
        "overtaking",
        "overtaking",
    ]
    assert all(j["passed"] for j in verdicts.values()), m["colregs"]
    assert m["safe_set_violations"] == 0
    sc = _in_current(569, 4.0, "gunnerus")
    res = simulate(sc)
    assert compute_metrics(res)["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))

    g = _guidance()
    obstacles = [
        ObstacleState(1500.0, 0.0, 2.0, 0.0, 500.0, 2000.0),  # ahead, same way: overtaking
        ObstacleState(1400.0, 1200.0, 0.0, -4.0, 500.0, 2000.0),  # from starboard: give way
    ]
    g.step(
        x_m=0.0, y_m=0.0, psi_rad=0.0, psi_pf_rad=0.0, speed_mps=10.0, beta_rad=0.0,
        obstacles=obstacles,
    )  # fmt: skip
    sits = {i: e.situation for i, e in g.encounters.items()}
    assert sits == {0: Situation.OVERTAKING, 1: Situation.CROSSING_FROM_RIGHT}
    cands = g._candidates([0, 1], 0.0, 0.0, 0.0, 10.0, 0.0, obstacles)
    assert [(j, other) for j, _, other in cands] == [(0, False), (0, True), (1, False)]
    assert cands[0][1] == -cands[1][1]
    assert cands[2][1] == -1


def _campaign_run(camp: Any, index: int) -> VesselScenario:
    """Run ``index`` of a ``vessel-random`` campaign with the turning ability it was found
    with (``setbased.campaign.execute.scenario_for`` with :func:`found_with` pinned)."""
    from setbased.campaign.execute import _rng
    from setbased.campaign.families import FAMILIES
    from setbased.campaign.params import draw

    rng = _rng(camp.seed, index)
    p = draw(FAMILIES[camp.family].params, camp.parameters, rng)
    assert float(p["current_speed_mps"]) == 0.0
    return random_encounter(
        rng,
        n_targets=int(p["n_targets"]),
        speed_mps=float(p["speed_mps"]),
        model=p["model"],
        turning_ability=found_with(p["model"]),
    )[0]


def test_a_head_on_ship_nearly_behind_is_avoided_the_starboard_way_round(monkeypatch):
    """Item 20: as a head-on ship engaged, the hold-distance heading was 184 deg to
    starboard of the own heading, and the heading autopilot took the shorter way, 176 deg to
    port: the Gunnerus swung 110 deg to port (run 82 of vessel-random-4mps, rule 14 failed on
    that port turn). The step at that engagement (the state recorded from run 82 before
    item 23, which since changed the run: t2 now engages as a crossing from port) commands
    179 deg to starboard, and without item 20 the shorter way to port; in run 667 of the
    same campaign item 20 acts, and both backends take the same turn."""
    from setbased.campaign import load_campaign
    from setbased.vessel import rules

    def engage() -> float:
        g = ColregsGuidance(
            GuidanceParams(lookahead_oa_m=139.7, surge_des_mps=4.0),
            approach="hold-distance",
            min_dwell_s=10.0,
            dt_s=0.2,
            turning=TurningAbility(math.radians(3.0), 10.0),
        )
        psi = math.radians(-40.161252874130085)
        u, v = 4.000147925266485, -0.3752850790451075
        out = g.step(
            x_m=739.1666271887807, y_m=-510.9560903134658, psi_rad=psi, psi_pf_rad=psi,
            speed_mps=math.hypot(u, v), beta_rad=math.atan2(v, u),
            obstacles=[ObstacleState(1375.9087850467379, -5.7193801008698415,
                                     -0.7364267493014313, -0.31820985685437075, 500.0, 813.0)],
        )  # fmt: skip
        assert g.encounters[0].situation is Situation.HEAD_ON
        return math.degrees(math.remainder(out.psi_des_rad - psi, 2.0 * math.pi))

    # the substitute: just short of a reversal to starboard
    assert engage() == pytest.approx(179.0, abs=1e-9)
    monkeypatch.setattr(rules, "STARBOARD_TURN", ())
    assert engage() == pytest.approx(-174.93, abs=0.01)  # eq. (30): the shorter way, to port
    monkeypatch.undo()

    camp = load_campaign("vessel-random-4mps")
    res = simulate(_campaign_run(camp, 667))
    m = compute_metrics(res)
    j = _verdicts(m)["t1"]
    assert j["encounter"] == "head-on"
    assert j["passed"], j["reasons"]
    commanded = np.degrees(np.remainder(res.psi_des_rad - res.psi_rad, 2.0 * np.pi))
    substituted = (np.abs(commanded - 179.0) < 1e-6) & (res.situation == 1) & (res.mode == 1)
    assert int(np.sum(substituted)) > 0
    assert m["safe_set_violations"] == 0
    ref = simulate(res.scenario, backend="reference")
    np.testing.assert_array_equal(ref.psi_des_rad, res.psi_des_rad)
    res82 = simulate(_campaign_run(camp, 82))
    m82 = compute_metrics(res82)
    assert all(j["passed"] for j in m82["colregs"]), m82["colregs"]
    assert m82["safe_set_violations"] == 0


@pytest.mark.parametrize(
    ("seed", "speed", "model"),
    [(0, 4.0, "gunnerus"), (494, 10.0, "kinematic"), (12, 10.0, "kinematic")],
)
def test_leaving_avoidance_in_a_current_is_checked_at_the_drift_of_its_own_heading(
    seed, speed, model
):
    """Item 21: under a current the controller decides twice per step, the second time with
    the drift of the heading the first commanded. Leaving avoidance, that drift was the
    avoidance heading's; path following then had another drift, another LOS heading, which
    closed on a crosser, and the ship re-entered the next step (0.2 s stays: seed 0 of the
    4 m/s current family at 444.4 s, seed 494 at 10 m/s). The exit is now checked once more
    at the drift of the path-following heading it commands; both backends agree (seed 12 at
    10 m/s: the reference's third pass ran on the encounters the second had changed, until
    ``restore`` copied them; the two backends then differed from 1436 s on)."""
    sc = _in_current(seed, speed, model)
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert m["shortest_dwell_s"] is None or m["shortest_dwell_s"] > sc.min_dwell_s
    ref = simulate(sc, backend="reference")
    np.testing.assert_array_equal(ref.mode, res.mode)
    np.testing.assert_array_equal(ref.psi_des_rad, res.psi_des_rad)


@pytest.mark.parametrize(("seed", "ship"), [(898, "t1"), (215, "t1")])
def test_a_side_chosen_for_an_overtaken_ship_respects_a_head_on_ship_about_to_engage(
    seed: int, ship: str
):
    """Item 23: 4 m/s, a slow ship overtaken on the starboard bow engages first, and a
    second ship, head-on at the present heading, is just outside its ``R_m``. The overtaken
    ship may be passed on either side; the less sharp side (a port turn) was taken, the
    head-on ship then engaged 40 deg on the starboard bow as a give-way crossing, and the
    starboard turn crossed its bow (rule 15 at 601 m, seed 898; 695 m, seed 215). The side is
    now chosen with the ship about to engage counted as a COLREGs conflict: starboard."""
    res, m = _run(seed, 4.0, "gunnerus")
    v = _verdicts(m)
    assert v[ship]["passed"], v[ship]["reasons"]
    assert m["safe_set_violations"] == 0
    # the step before the second ship engages: avoiding the overtaken one on its other side
    # (lambda -1, a starboard turn; the less sharp side, kept before, was +1, to port)
    k = int(np.searchsorted(res.t_s, v[ship]["engaged_at_s"])) - 1
    assert res.mode[k] == 1
    assert v[res.names[int(res.active[k])]]["encounter"] == "overtaking"
    assert res.lam[k] == -1
    assert angle_diff_deg(res.psi_des_rad[k], res.psi_rad[k]) > 0.0
    ref = simulate(res.scenario, backend="reference")
    np.testing.assert_array_equal(ref.psi_des_rad, res.psi_des_rad)


def angle_diff_deg(a: float, b: float) -> float:
    return math.degrees(math.remainder(a - b, 2.0 * math.pi))


def test_ships_about_to_engage_are_the_rule_bound_ones_within_two_lags():
    g = _guidance()  # 10 m/s, lag 10 s: the band is R_m + (10 + 2) * 20 = R_m + 240 m

    def ship(north: float, east: float, course_deg: float, speed: float = 2.0) -> ObstacleState:
        c = math.radians(course_deg)
        return ObstacleState(north, east, speed * math.cos(c), speed * math.sin(c), 500.0, 1500.0)

    obstacles = [
        ship(1700.0, 0.0, 180.0),  # head-on, 200 m outside R_m: within the band
        ship(1800.0, 0.0, 180.0),  # head-on, 300 m outside: beyond it
        ship(0.0, 1700.0, 270.0),  # crossing from starboard, 200 m outside: within
        ship(1700.0, 0.0, 0.0, 1.0),  # ahead on the same course (overtaking): either side
        ship(0.0, 1700.0, 0.0, 0.0),  # still: an island-like target, not rule-bound
        ship(1200.0, 0.0, 180.0),  # head-on inside R_m: engaged, not "about to"
    ]
    geos = [obstacle_geometry(0.0, 0.0, o) for o in obstacles]
    got = g._coming(0.0, 0.0, 0.0, 10.0, obstacles, geos)
    assert got == [0, 2, 5]  # no encounter yet for any of them: the engaged one counts too
    g.step(
        x_m=0.0, y_m=0.0, psi_rad=0.0, psi_pf_rad=0.0, speed_mps=10.0, beta_rad=0.0,
        obstacles=obstacles,
    )  # fmt: skip
    assert 5 in g.encounters
    assert g._coming(0.0, 0.0, 0.0, 10.0, obstacles, geos) == [0, 2]
    no_turning = ColregsGuidance(
        GuidanceParams(lookahead_oa_m=582.0, surge_des_mps=10.0),
        approach="hold-distance",
        min_dwell_s=10.0,
        dt_s=0.2,
        turning=None,
    )
    assert no_turning._coming(0.0, 0.0, 0.0, 10.0, obstacles, geos) == []


def _track_frame_of(res: Any, i: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Target ``i``'s course over ground and the own ship's distance ahead of it along that
    course and to its starboard side, per step."""
    vx, vy = res.velocity_ne_mps[i]
    course = math.atan2(vy, vx)
    dx = res.x_m - res.obstacle_xy_m[:, i, 0]
    dy = res.y_m - res.obstacle_xy_m[:, i, 1]
    ahead = dx * math.cos(course) + dy * math.sin(course)
    starboard = dy * math.cos(course) - dx * math.sin(course)
    return course, ahead, starboard


def test_a_give_way_ship_that_passed_astern_does_not_come_round_ahead():
    """Item 22: 4 m/s, a slow crosser from starboard (0.64 m/s) passed astern; path
    following kept pointing at it, so avoidance was never left and the hold-distance circle
    (lambda -1) carried the own ship on round it, past abeam, and across its bow 693 m ahead
    (rule 15, seed 496). Once astern on its starboard side, the heading for it is clamped to
    its course while the ship is on that side less than R_m ahead."""
    res, m = _run(496, 4.0, "gunnerus")
    v = _verdicts(m)["t1"]
    assert v["encounter"] == "crossing-from-right"
    assert v["passed"], v["reasons"]
    assert m["safe_set_violations"] == 0
    assert m["extra_path_length_m"] < 2000.0  # 4809 m before
    i = list(res.names).index("t1")
    course, ahead, starboard = _track_frame_of(res, i)
    engaged = res.distance_m[:, i] <= res.mode_radius_m[i]
    # it was astern on the starboard side, and never ahead of the crosser while engaged
    assert bool(np.any(engaged & (ahead < 0.0) & (starboard > 0.0)))
    assert not bool(np.any(engaged & (ahead > 0.0) & (starboard < 0.0)))
    clamped = (res.active == i) & (
        np.abs(np.remainder(res.psi_des_rad - course + np.pi, 2 * np.pi) - np.pi) < 1e-9
    )
    assert int(np.sum(clamped)) > 0  # the clamp acted
    assert bool(np.all(ahead[clamped] >= 0.0))
    ref = simulate(res.scenario, backend="reference")
    np.testing.assert_array_equal(ref.psi_des_rad, res.psi_des_rad)


def test_the_passed_astern_clamp_never_runs_alongside_from_astern():
    """Item 22, found by the campaigns: the first version clamped also while the own ship
    was still astern of the crosser on its starboard side; at the crosser's course the faster
    own ship then ran up alongside it at the lateral distance it had, and run 763 of
    vessel-random-10mps went 197 m inside R_s (run 669 of the current campaign 259 m). Only
    abeam or ahead of the target does running on at its course open the range."""
    from setbased.campaign import load_campaign
    from setbased.campaign.execute import scenario_for

    for name, run in (("vessel-random-10mps", 763), ("vessel-random-10mps-current", 669)):
        res = simulate(scenario_for(load_campaign(name), run)[0])
        m = compute_metrics(res)
        assert m["safe_set_violations"] == 0, (name, run)
        assert bool(np.all(res.distance_m >= res.safe_radius_m))
        assert all(j["passed"] for j in m["colregs"]), m["colregs"]


def test_an_island_and_a_head_on_ship_keep_r_s(monkeypatch):
    """Item 23, found in review (2026-12-21) against its first version (``docs/vessel.md``
    item 27): counting a head-on ship about to engage as a COLREGs conflict flipped the side
    of an island the own ship was passing (lambda +1, a heading 162 deg from its own), and the
    reversal swept over the island, 313.6 m inside its ``R_s``. Now the ship about to engage
    counts only for candidates that avoid a moving ship, and the other side is also
    predicted for its own obstacle on the turn to it. The head-on ship is about to engage
    while the island is avoided (checked). Kinematic, 10 m/s."""
    from setbased.vessel import rules

    sc = parse_scenario(
        {
            "platform": "vessel",
            "name": "island-and-head-on",
            "vessel_model": "kinematic",
            "speed_mps": 10.0,
            "dt_s": 0.2,
            "duration_s": 3600.0,
            "path": {"kind": "straight", "start_m": [0, 0], "end_m": [36000.0, 0]},
            "islands": [
                {"name": "isl", "center_m": [12000.0, -100.0], "safe_radius_m": 500.0,
                 "mode_radius_m": 1728.0}
            ],
            "targets": [
                {"name": "ho", "position_m": [19193.6, 200.0], "course_deg": 180.0,
                 "speed_mps": 4.0, "safe_radius_m": 500.0, "mode_radius_m": 1928.0}
            ],
        }
    )  # fmt: skip
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert bool(np.all(res.distance_m >= res.safe_radius_m))
    counted: list[bool] = []
    coming = rules.ColregsGuidance._coming

    def recording(self: ColregsGuidance, *args: object) -> list[int]:
        got = coming(self, *args)  # type: ignore[arg-type]
        counted.append(bool(got) and self.active == 0)
        return got

    # since item 26 the own ship keeps off the head-on ship's track before it engages, and
    # the island is no longer avoided then: the case is rebuilt with item 26 off
    _item_26_off(monkeypatch)
    monkeypatch.setattr(rules.ColregsGuidance, "_coming", recording)
    ref = simulate(sc, backend="reference")
    assert compute_metrics(ref)["safe_set_violations"] == 0
    assert bool(np.all(ref.distance_m >= ref.safe_radius_m))
    assert any(counted), "the head-on ship was never about to engage while the island was avoided"


def test_a_crosser_about_to_engage_does_not_squeeze_the_own_ship_against_a_cape():
    """Item 23, found by a helper's stress families (2026-12-21) against its second version,
    which counted a ship about to engage for every candidate: avoiding a cape (a land
    polygon) with a crosser from starboard about to engage, the count took the cape's other
    side and the own ship went 21.1 m inside the cape's ``R_s`` (267.4 m clear before). The
    count now applies only to candidates that avoid a moving ship. Gunnerus at 7.25 m/s in
    a 0.64 m/s current."""
    sc = parse_scenario(
        {
            "platform": "vessel", "name": "cape-and-crosser", "vessel_model": "gunnerus",
            "speed_mps": 7.250263453542681, "dt_s": 0.2, "duration_s": 4097.0,
            "rules": "colregs", "approach": "hold-distance", "min_dwell_s": 10.0,
            "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [18566.283849804797, 0.0]},
            "current": {"speed_mps": 0.6433151573702222, "direction_deg": 50.47679332221822},
            "targets": [
                {"name": "b0", "safe_radius_m": 500.0, "mode_radius_m": 1307.0,
                 "position_m": [4278.6691021911665, 2916.975747378165],
                 "course_deg": 313.3557841254808, "speed_mps": 3.61715792032007}
            ],
            "land": [
                {"name": "cape", "safe_radius_m": 380.0659238346019,
                 "mode_radius_m": 1063.065923834602,
                 "polygon_m": [[4935.112570573666, -6000.0],
                               [5878.322806105106, -567.0366282722379],
                               [6821.533041636546, -6000.0]]}
            ],
        }
    )  # fmt: skip
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert float(np.min(res.distance_m - res.safe_radius_m)) > 200.0


def test_a_give_way_ship_already_across_the_bow_is_passed_on_the_own_starboard_side(
    monkeypatch: pytest.MonkeyPatch,
):
    """Item 24: 4 m/s, a slow crosser 23 deg on the starboard bow heading 3 deg off straight
    at the own ship, whose track passes 58 m astern of it at engagement (the own ship is on
    its starboard side, ahead: across its bow already); the two other ships are overtaken.
    The starboard turn (lambda -1) crossed its bow again, 650 m ahead of it (rule 15, seed
    464); it is now passed on the own starboard side (lambda +1, a port turn, apparent).
    Since item 26 the own ship is kept off that track before the crosser engages and meets
    it head-on (every verdict passes); the case of item 24 is rebuilt with item 26 off."""
    res = _passes_then_without_item_26(_seed(464, 4.0, "gunnerus"), monkeypatch)
    m = compute_metrics(res)
    v = _verdicts(m)
    assert v["t0"]["encounter"] == "crossing-from-right"
    assert v["t0"]["passed"], v["t0"]["reasons"]
    assert all(j["passed"] for j in m["colregs"])
    assert m["safe_set_violations"] == 0
    i = list(res.names).index("t0")
    _, ahead, starboard = _track_frame_of(res, i)
    engaged = np.flatnonzero(res.distance_m[:, i] <= res.mode_radius_m[i])
    k0 = int(engaged[0])
    assert ahead[k0] > 0.0
    assert 0.0 < starboard[k0] < 100.0
    assert bool(np.all(starboard[engaged] > 0.0))  # never across its bow again
    active = res.active == i
    assert int(np.sum(active)) > 0
    assert bool(np.all(res.lam[active] == 1))
    assert v["t0"]["first_turn"] == "port"
    assert v["t0"]["max_course_change_deg"] <= -35.0  # rule 16: apparent, to port


_CAPE_330 = {
    "platform": "vessel", "name": "item24-cape", "vessel_model": "gunnerus", "speed_mps": 4.0,
    "turning_ability": found_with("gunnerus"),
    "dt_s": 0.2, "duration_s": 5364.0, "rules": "colregs", "approach": "hold-distance",
    "min_dwell_s": 10.0,
    "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [8581.769179817567, 0.0]},
    "targets": [
        {"name": "x", "position_m": [4030.987813592059, 683.7039404756143],
         "course_deg": 207.26219925457863, "speed_mps": 0.7041263440053481,
         "safe_radius_m": 500.0, "mode_radius_m": 810.0},
    ],
    "land": [
        {"name": "cape", "polygon_m": [[1626.4152937042527, -6000.0],
         [3695.154978931917, -30.966198574415305], [5763.894664159581, -6000.0]],
         "safe_radius_m": 205.71123044409947, "mode_radius_m": 495.71123044409944},
    ],
}  # fmt: skip
_HEAD_ON_107 = {
    "platform": "vessel", "name": "item24-head-on", "vessel_model": "gunnerus",
    "turning_ability": found_with("gunnerus"),
    "speed_mps": 4.0, "dt_s": 0.2, "duration_s": 5507.0, "rules": "colregs",
    "approach": "hold-distance", "min_dwell_s": 10.0,
    "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [8811.50002203332, 0.0]},
    "targets": [
        {"name": "x", "position_m": [4313.455515990123, 1151.8953832548282],
         "course_deg": 221.43670088647485, "speed_mps": 1.0621797928656465,
         "safe_radius_m": 500.0, "mode_radius_m": 820.0},
        {"name": "l0", "position_m": [5569.735260021856, -724.2766198987028],
         "course_deg": 176.1798096853426, "speed_mps": 1.8128232258168802,
         "safe_radius_m": 500.0, "mode_radius_m": 842.0},
    ],
}  # fmt: skip


@pytest.mark.parametrize(
    ("case", "forced_depth_m"),
    [(_CAPE_330, (0.0, 100.0)), (_HEAD_ON_107, (40.0, 40.0))],
    ids=["cape", "head-on"],
)
def test_across_the_bow_keeps_the_starboard_side_near_land_or_another_ship(
    case: dict[str, Any], forced_depth_m: tuple[float, float], monkeypatch: pytest.MonkeyPatch
):
    """Item 24 applies only with no island, land or other rule-bound ship within 3 R_m (of
    its own). From a helper's stress families (4 m/s, Gunnerus): a slow crosser whose track
    passes astern of the own ship engages with a cape 800 m off the port bow (or a head-on
    ship 3 km ahead); passed on the own starboard side, the port turn runs into the cape's
    R_s (122 m inside; 1.5 m with item 25's path-heading clamp) or meets the head-on ship
    (53 m inside, with or without the clamp). Both keep lambda -1."""
    from setbased.vessel import rules

    sc = VesselScenario.model_validate(case)
    res = simulate(sc)
    assert bool(np.all(res.distance_m >= res.safe_radius_m[None, :] - 1.0))
    i = list(res.names).index("x")
    _, ahead, starboard = _track_frame_of(res, i)
    k0 = int(np.flatnonzero(res.distance_m[:, i] <= res.mode_radius_m[i])[0])
    assert _verdicts(compute_metrics(res))["x"]["encounter"] == "crossing-from-right"
    assert ahead[k0] > 0.0
    assert starboard[k0] > 0.0
    active = res.active == i
    assert int(np.sum(active)) > 0
    assert bool(np.all(res.lam[active] == -1))
    # without the check (item 24 everywhere) the run goes inside R_s; by more without the
    # path-heading clamp of item 25 as well (the depths of item 24)
    monkeypatch.setattr(rules.ColregsGuidance, "_not_alone", lambda self, *args: False)
    forced = simulate(sc, backend="reference")
    clearance = forced.distance_m - forced.safe_radius_m[None, :]
    assert float(np.min(clearance)) < -forced_depth_m[0]
    assert bool(np.any(forced.lam[forced.active == i] == 1))
    monkeypatch.setattr(rules, "_off_the_bow", lambda x, y, psi_pf, *args: psi_pf)
    forced = simulate(sc, backend="reference")
    clearance = forced.distance_m - forced.safe_radius_m[None, :]
    assert float(np.min(clearance)) < -forced_depth_m[1]


_NEAR_STILL_6348 = {
    "platform": "vessel", "name": "item24-near-still", "vessel_model": "gunnerus",
    "turning_ability": found_with("gunnerus"),
    "speed_mps": 3.0267368554122682, "dt_s": 0.2, "duration_s": 7053.0, "rules": "colregs",
    "approach": "hold-distance", "min_dwell_s": 10.0,
    "path": {"kind": "polyline", "waypoints_m": [[0.0, 0.0], [2859.7914813822417, 0.0],
             [1457.2740395917901, 4799.2650297179425]]},
    "current": {"speed_mps": 0.18979350713175466, "direction_deg": 241.55363358822905},
    "targets": [
        {"name": "z0", "safe_radius_m": 500.0, "mode_radius_m": 793.0,
         "position_m": [2342.801547055322, -193.6748693812974],
         "course_deg": 204.8447974996892, "speed_mps": 1.957220451046007e-09},
        {"name": "r1", "safe_radius_m": 500.0, "mode_radius_m": 857.0,
         "position_m": [651.872817458117, 295.96906374958866],
         "course_deg": 347.89280076719234, "speed_mps": 1.752821692573779},
    ],
}  # fmt: skip


def test_a_near_still_ship_has_no_track_to_keep_off(monkeypatch: pytest.MonkeyPatch):
    """Item 24 is not applied to a ship slower than 5 % of the own speed: a helper's stress
    run has a target at 2e-9 m/s, classified as a crossing from starboard with the own ship
    "across its bow"; passed on the own starboard side, the own ship circled it for the rest
    of the run (8817 deg of turning, the path's end never reached)."""
    from setbased.vessel import rules

    sc = VesselScenario.model_validate(_NEAR_STILL_6348)
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert all(j["passed"] for j in m["colregs"])
    end = np.array(sc.path.waypoints_m[-1])
    assert float(np.hypot(res.x_m[-1] - end[0], res.y_m[-1] - end[1])) < 50.0
    turning = float(np.degrees(np.sum(np.abs(np.diff(np.unwrap(res.psi_rad))))))
    assert turning < 2000.0
    monkeypatch.setattr(rules, "TRACK_SPEED_FRACTION", 0.0)
    forced = simulate(sc, backend="reference")
    assert bool(np.all(forced.lam[forced.active == 0] == 1))
    assert float(np.degrees(np.sum(np.abs(np.diff(np.unwrap(forced.psi_rad)))))) > 5000.0


@pytest.mark.parametrize(
    ("seed", "current", "name", "ahead_m"),
    [(893, False, "t2", 646.0), (506, True, "t1", 658.0), (713, True, "t1", 623.0)],
    ids=["893", "506-current", "713-current"],
)
def test_across_the_bow_with_other_ships_near_that_the_port_turn_passes_clear(
    seed: int, current: bool, name: str, ahead_m: float, monkeypatch: pytest.MonkeyPatch
):
    """Item 25: 4 m/s, Gunnerus, 2-3 ships (with ``current``: the current family of the
    script); the own ship is already across a give-way crosser's bow at engagement, with
    another ship 0.85-1.6 km away (seed 893: one then head-on and another crosser
    from starboard). Item 24 kept the starboard side there and crossed the bow 623-658 m
    ahead of it (rule 15). The port evasion heading is a turn that passes the other ships
    clear, so it is taken; on the way back to the path the own ship stays off the
    crosser's track until it has passed (seed 893 crossed its bow again, 655 m ahead of it,
    without that). Since item 26 the own ship is kept off the crosser's track before it
    engages (every verdict passes); the case of item 25 is rebuilt with item 26 off."""
    from setbased.vessel import rules

    sc = (_in_current if current else _seed)(seed, 4.0, "gunnerus")
    res = _passes_then_without_item_26(sc, monkeypatch)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert all(j["passed"] for j in m["colregs"]), m["colregs"]
    i = list(res.names).index(name)
    assert _verdicts(m)[name]["encounter"] == "crossing-from-right"
    _, ahead, starboard = _track_frame_of(res, i)
    k0 = int(np.flatnonzero(res.distance_m[:, i] <= res.mode_radius_m[i])[0])
    assert ahead[k0] > 0.0
    assert starboard[k0] > 0.0
    assert int(np.sum(res.active == i)) > 0
    assert bool(np.all(res.lam[res.active == i] == 1))
    # the case the rule is for: another ship within 3 R_m, which blocked item 24 before
    near = [
        k
        for k in range(len(res.names))
        if k != i and res.distance_m[k0, k] <= 3.0 * res.mode_radius_m[k]
    ]
    assert near
    with monkeypatch.context() as patch:  # every rule-bound ship near counts: across the bow
        patch.setattr(rules.ColregsGuidance, "_not_alone", lambda self, *args: True)
        forced = compute_metrics(simulate(res.scenario, backend="reference"))
    assert f"15: crossed {ahead_m:.0f} m ahead of the target" in _verdicts(forced)[name]["reasons"]
    if seed == 893:  # without the path-heading clamp: back across its bow
        monkeypatch.setattr(rules, "_off_the_bow", lambda x, y, psi_pf, *args: psi_pf)
        forced = compute_metrics(simulate(res.scenario, backend="reference"))
        assert any(r.startswith("15: crossed") for r in _verdicts(forced)[name]["reasons"])


def test_not_alone_counts_a_ship_near_unless_the_port_turn_passes_it_clear():
    """Item 25: a rule-bound ship within 3 R_m blocks item 24 unless the port evasion heading
    is a turn whose straight-line closest approach to that ship is at least 1.1 R_s, not
    smaller than at the present heading, and (head-on, give-way) not moved from the own port
    side to the starboard side; land and islands always block."""
    from setbased.vessel.rules import _signed_miss

    g = _guidance()
    water, still = (4.0, 0.0), (0.0, 0.0)

    def ship(north: float, east: float, course_deg: float) -> ObstacleState:
        c = math.radians(course_deg)
        return ObstacleState(north, east, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 850.0)

    x = ship(750.0, 280.0, 200.0)  # the crosser: 800 m on the starboard bow, across its bow
    port = g._evasion_heading(0.0, 0.0, 0.0, water, still, x, 0.0, -1)[0]
    assert math.degrees(port) == pytest.approx(-43.0)

    def alone(*others: ObstacleState, crosser: ObstacleState = x) -> bool:
        obs = [crosser, *others]
        geos = [obstacle_geometry(0.0, 0.0, o) for o in obs]
        return not g._not_alone(0, 0.0, 0.0, 0.0, 4.0, obs, geos, water, still)

    def misses(o: ObstacleState) -> tuple[float, float]:
        return _signed_miss(0.0, 0.0, 0.0, water, still, o), _signed_miss(
            0.0, 0.0, port, water, still, o
        )

    assert alone()
    # head-on 1.5 km ahead, 300 m to starboard: the port turn passes it 989 m off, same side
    clear = ObstacleState(1500.0, 300.0, -2.0, 0.0, 500.0, 850.0)
    now, then = misses(clear)
    assert 0.0 < now < 550.0 <= then
    assert alone(clear)
    # each condition alone blocks: not clear (a crosser from port, 383 m) ...
    near = ship(700.0, -800.0, 45.0)
    now, then = misses(near)
    assert abs(now) <= abs(then) < 550.0
    assert not alone(near)
    # ... closer (from 2500 m to 2376 m) ...
    closer = ship(-2000.0, -1500.0, 0.0)
    now, then = misses(closer)
    assert 550.0 <= abs(then) < abs(now)
    assert not alone(closer)
    # ... and a give-way crosser passing to port at 17 m, to starboard at 858 m after the turn
    flipped = ship(900.0, 500.0, 300.0)
    now, then = misses(flipped)
    assert now < 0.0 < then
    assert then >= 550.0
    assert abs(now) <= abs(then)
    assert not alone(flipped)
    # no turn (the crosser already clears at the present heading): every such ship counts
    clears = ship(750.0, 1200.0, 200.0)
    assert g._evasion_heading(0.0, 0.0, 0.0, water, still, clears, 0.0, -1)[0] == 0.0
    assert alone(crosser=clears)
    assert not alone(clear, crosser=clears)
    assert not alone(ObstacleState(1000.0, 300.0, 0.0, 0.0, 200.0, 500.0))  # an island
    assert alone(ship(9000.0, -300.0, 180.0))  # beyond 3 R_m


def test_off_the_bow_clamps_the_path_heading_to_the_crossers_reciprocal():
    """Item 25: while the own ship is ahead of a crosser passed on the own starboard side
    (lambda +1), on its starboard side and 1.1 R_s off its track, a path heading that closes
    on its track is replaced by the reciprocal of its course; one that does not is kept."""
    from setbased.vessel.rules import Encounter, _off_the_bow

    c = math.radians(198.0)  # course 198 deg, the own ship 900 m ahead and 600 m to starboard
    o = ObstacleState(0.0, 0.0, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 850.0)
    ahead, starboard = 900.0, 600.0
    px = ahead * math.cos(c) - starboard * math.sin(c)
    py = ahead * math.sin(c) + starboard * math.cos(c)
    enc = {0: Encounter(Situation.CROSSING_FROM_RIGHT, 1, 900.0, 850.0)}
    recip = math.radians(18.0)
    for closing in (math.radians(105.0), math.radians(150.0), math.radians(30.0)):
        assert _off_the_bow(px, py, closing, enc, [o]) == pytest.approx(recip)
    for opening in (math.radians(-60.0), math.radians(-160.0), math.radians(-120.0)):
        assert _off_the_bow(px, py, opening, enc, [o]) == opening
    enc[0].lam = -1
    assert _off_the_bow(px, py, math.radians(105.0), enc, [o]) == math.radians(105.0)
    enc[0].lam = 1
    near = (ahead * math.cos(c) - 500.0 * math.sin(c), ahead * math.sin(c) + 500.0 * math.cos(c))
    assert _off_the_bow(*near, math.radians(105.0), enc, [o]) == math.radians(105.0)
    behind = (-ahead * math.cos(c) - starboard * math.sin(c), -ahead * math.sin(c))
    behind = (behind[0], behind[1] + starboard * math.cos(c))  # astern of it: crossing is fine
    assert _off_the_bow(*behind, math.radians(105.0), enc, [o]) == math.radians(105.0)


def test_bound_lambda_is_plus_one_only_across_a_give_way_ships_bow():
    from setbased.vessel.rules import _bound_lambda

    def ship(north: float, east: float, course_deg: float) -> ObstacleState:
        c = math.radians(course_deg)
        return ObstacleState(north, east, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 850.0)

    right = Situation.CROSSING_FROM_RIGHT
    # 800 m on the starboard bow, heading 10 deg east of straight at the own ship: its track
    # crosses the own track 614 m astern, the own ship is on its starboard side, ahead of it
    behind = ship(800.0 * math.cos(0.4), 800.0 * math.sin(0.4), math.degrees(0.4) + 170.0)
    ahead_of = ship(800.0 * math.cos(0.4), 800.0 * math.sin(0.4), math.degrees(0.4) + 190.0)
    assert _bound_lambda(right, 0.0, 0.0, behind, True) == 1
    assert _bound_lambda(right, 0.0, 0.0, ahead_of, True) == -1  # usual: track ahead of us
    assert _bound_lambda(right, 0.0, 0.0, behind, False) == -1  # evaded, or near still
    for sit in (Situation.HEAD_ON, Situation.CROSSING_FROM_LEFT):
        assert _bound_lambda(sit, 0.0, 0.0, behind, True) == -1
    # astern of it on its starboard side (it passed): not across its bow
    passed = ship(800.0 * math.cos(0.4), 800.0 * math.sin(0.4), math.degrees(0.4) + 10.0)
    assert _bound_lambda(right, 0.0, 0.0, passed, True) == -1


def test_the_evasion_heading_to_port_is_the_nearest_port_heading_that_clears():
    """Item 24's heading: of headings not starboard of the heading at action, the one nearest
    the present heading whose straight-line closest approach is 1.1 R_s."""
    from setbased.vessel.rules import _miss_distance

    g = _guidance()
    c = math.radians(200.0)  # a slow ship 800 m on the starboard bow, heading at the own ship
    o = ObstacleState(750.0, 280.0, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 850.0)
    water, still = (10.0, 0.0), (0.0, 0.0)
    port, ok = g._evasion_heading(0.0, 0.0, 0.0, water, still, o, 0.0, -1)
    assert ok
    assert math.remainder(port, 2.0 * math.pi) < 0.0
    assert _miss_distance(0.0, 0.0, port, water, still, o) >= 550.0
    nearer = port + math.radians(1.0)  # one grid step less of a turn: not clear
    assert _miss_distance(0.0, 0.0, nearer, water, still, o) < 550.0
    starboard, ok = g._evasion_heading(0.0, 0.0, 0.0, water, still, o, 0.0)
    assert ok
    assert math.remainder(starboard, 2.0 * math.pi) > 0.0


@pytest.mark.parametrize(
    ("seed", "name", "encounter"),
    [(908, "t0", "head-on"), (506, "t1", "head-on"), (744, "t0", "head-on")],
)
def test_a_ship_about_to_engage_is_not_crossed_ahead_before_the_own_ship_can_act(
    seed: int, name: str, encounter: str
):
    """Item 26: 4 m/s, Gunnerus; a slow ship about 23 deg on the starboard bow heading
    nearly at the own ship. Seed 908: at engagement the own ship was 13.7 m on the ship's
    port side of its track and its own lag carried it across, 700 m ahead (rule 15); seed
    506: it crossed that track 1.1 km ahead before engagement and, with another ship near
    (item 25), turned back across it at 647 m. Now the path heading is the ship's
    reciprocal until engagement, and every verdict passes. Seed 744 (one head-on ship)
    passed before; a first version without the latch let go 32 s before engagement, the
    path heading turned the own ship 66 deg to port and across the bow (676 m)."""
    res, m = _run(seed, 4.0, "gunnerus")
    assert m["safe_set_violations"] == 0
    assert all(j["passed"] for j in m["colregs"]), m["colregs"]
    assert _verdicts(m)[name]["encounter"] == encounter
    i = list(res.names).index(name)
    course, ahead, starboard = _track_frame_of(res, i)
    k0 = int(np.flatnonzero(res.distance_m[:, i] <= res.mode_radius_m[i])[0])
    assert ahead[k0] > 0.0
    assert starboard[k0] < 0.0  # on its port side at engagement, as the rule keeps it
    recip = math.degrees(course) + 180.0
    before = res.mode[:k0] == 0
    kept = np.abs([angle_diff_deg(math.degrees(p), recip) for p in res.psi_des_rad[:k0]])
    assert np.sum(before & (kept < 1e-9)) * res.scenario.dt_s > 20.0  # the rule acted


def test_the_lag_carried_the_own_ship_across_the_bow_without_item_26(
    monkeypatch: pytest.MonkeyPatch,
):
    """Item 26's reproducer: seed 908 without the rule crosses 700 m ahead (rule 15)."""
    _item_26_off(monkeypatch)
    m = compute_metrics(simulate(_seed(908, 4.0, "gunnerus"), backend="reference"))
    assert _verdicts(m)["t0"]["reasons"] == ["15: crossed 700 m ahead of the target"]


def test_before_the_bow_keeps_the_path_heading_off_a_track_it_would_cross_too_soon():
    """Item 26: the path heading becomes the reciprocal of a ship's course if it would carry
    the own ship across that ship's track, from its port side, ahead of it and on a
    collision course, before the own ship could act (the time to engagement and two
    lags); once latched, until one of the other conditions fails."""
    from setbased.vessel.rules import _before_the_bow, encounter_type

    c = math.radians(203.7)
    o = ObstacleState(0.0, 0.0, 2.15 * math.cos(c), 2.15 * math.sin(c), 500.0, 851.0)
    water, still, lead, none = (4.0, 0.0), (0.0, 0.0), 15.8, frozenset()

    def at(ahead: float, starboard: float) -> tuple[float, float]:
        return (ahead * math.cos(c) - starboard * math.sin(c),
                ahead * math.sin(c) + starboard * math.cos(c))  # fmt: skip

    def bow(pos, psi_pf=0.0, latched=none, met=none, obs=o, psi=0.0):
        geos = [obstacle_geometry(*pos, obs)]
        return _before_the_bow(*pos, psi, 4.0, psi_pf, [obs], geos, water, still, lead,
                               math.radians(6.0), math.inf, latched, met)  # fmt: skip

    near = at(950.0, -45.0)  # the own ship 45 m to port of its track, 950 m ahead of it
    assert encounter_type(x_m=near[0], y_m=near[1], psi_rad=0.0, speed_mps=4.0, obstacle=o) in (
        Situation.HEAD_ON,
        Situation.CROSSING_FROM_RIGHT,
    )
    recip = math.radians(23.7)
    psi_pf, latched = bow(near)
    assert psi_pf == pytest.approx(recip)
    assert latched == {0}
    assert bow(near, psi_pf=math.radians(-30.0))[0] == pytest.approx(recip)
    # not closing on its track (a starboard path heading), on its starboard side, met before
    assert bow(near, psi_pf=math.radians(60.0)) == (math.radians(60.0), none)
    assert bow(at(900.0, 14.0)) == (0.0, none)
    assert bow(near, latched=frozenset({0}), met=frozenset({0})) == (0.0, none)
    # too late (14 m to port: 1.6 m/s closing for two lags and the 24 deg turn is 32 m),
    # unless latched before
    assert bow(at(900.0, -14.0)) == (0.0, none)
    assert bow(at(900.0, -14.0), latched=frozenset({0}))[0] == pytest.approx(recip)
    # 160 m to port: it would reach the track in 99 s, its engagement 10 s away; latched
    # (it was kept off before), it stays off
    off = at(900.0, -160.0)
    assert bow(off) == (0.0, none)
    assert bow(off, latched=frozenset({0}))[0] == pytest.approx(recip)
    # latched, it is judged on the path heading: kept while that heading would pass it
    # closer than 1.1 R_s (at the present heading, the reciprocal, 160 m off) ...
    recip_now = {"psi": recip}
    assert bow(off, latched=frozenset({0}), **recip_now)[0] == pytest.approx(recip)
    # ... or cross its track less than R_m ahead of it: heading 40 deg to port 1000 m ahead
    # and 150 m to port, it passes 564 m off and crosses 836 m ahead (not latched at that
    # present heading: no risk by the closest approach)
    port40 = {"psi": math.radians(-40.0), "psi_pf": math.radians(-40.0)}
    assert bow(at(1000.0, -150.0), **port40) == (math.radians(-40.0), none)
    kept, _ = bow(at(1000.0, -150.0), latched=frozenset({0}), **port40)
    assert kept == pytest.approx(recip)
    # no risk: a path heading passing 917 m off and crossing its track astern of it
    assert bow(at(900.0, -1200.0), latched=frozenset({0})) == (0.0, none)
    assert bow(at(2600.0, -14.0), latched=frozenset({0})) == (0.0, none)  # beyond 3 R_m
    assert bow(at(-900.0, -14.0), latched=frozenset({0})) == (0.0, none)
    still_ship = ObstacleState(0.0, 0.0, 0.0, 0.0, 500.0, 851.0)
    assert bow(near, obs=still_ship) == (0.0, none)


def test_a_ship_kept_off_before_the_bow_is_head_on_or_a_give_way_crossing():
    """Item 26 needs no classification: own ship ahead of a moving ship on its port side,
    its straight-line closest approach below 1.1 R_s at the present heading, is head-on or a
    give-way crossing for :func:`encounter_type`, over random geometries (both reached)."""
    from setbased.vessel.rules import _signed_miss, encounter_type

    rng = np.random.default_rng(26)
    seen: dict[Situation, int] = {}
    for _ in range(20000):
        c, v = rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 3.5)
        o = ObstacleState(0.0, 0.0, v * math.cos(c), v * math.sin(c), 500.0, 851.0)
        ahead, port = rng.uniform(1.0, 2500.0), rng.uniform(0.0, 1000.0)
        x, y = ahead * math.cos(c) + port * math.sin(c), ahead * math.sin(c) - port * math.cos(c)
        psi = rng.uniform(-math.pi, math.pi)  # whatever the path heading
        if abs(_signed_miss(x, y, psi, (4.0, 0.0), (0.0, 0.0), o)) >= 550.0:
            continue
        sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=4.0, obstacle=o)
        seen[sit] = seen.get(sit, 0) + 1
    assert set(seen) == {Situation.HEAD_ON, Situation.CROSSING_FROM_RIGHT}
    assert min(seen.values()) > 100


@pytest.mark.parametrize(("seed", "stay_before"), [(625, 0.2), (788, 0.4)])
def test_no_step_back_on_the_path_at_a_hand_over(
    seed: int, stay_before: float, monkeypatch: pytest.MonkeyPatch
):
    """Item 27: with the course-over-ground turning ability, seed 625 at 4 m/s left
    avoidance of a head-on ship at 638.0 s and a give-way crosser crossed its ``R_m`` 0.2 s
    later (a 0.2 s stay in path following; seed 788: a stand-on crosser reaching its action
    radius, 0.4 s). Avoidance is now kept for an obstacle that would start acting within
    ``HANDOVER_S``: the one stay in path following lasts minutes, every verdict passes, and
    both backends agree. The default turning ability, not pinned: these are its seeds."""
    sc = random_encounter(
        np.random.default_rng(seed), n_targets=1 + seed % 3, speed_mps=4.0, model="gunnerus"
    )[0]
    res = simulate(sc)
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert all(j["passed"] for j in m["colregs"]), m["colregs"]
    assert m["shortest_dwell_s"] > 60.0
    ref = simulate(sc, backend="reference")
    np.testing.assert_array_equal(ref.psi_des_rad, res.psi_des_rad)
    monkeypatch.setattr(ColregsGuidance, "_about_to_act", lambda self, *args: False)
    before = compute_metrics(simulate(sc, backend="reference"))
    assert before["shortest_dwell_s"] == pytest.approx(stay_before)


def _situation(o: ObstacleState) -> Situation:
    from setbased.vessel.rules import encounter_type

    return encounter_type(x_m=0.0, y_m=0.0, psi_rad=0.0, speed_mps=4.0, obstacle=o)


def test_a_ship_about_to_act_is_one_that_would_not_be_stand_on():
    """Item 27's test on ships not yet in an encounter: a crosser from starboard (give-way)
    within ``HANDOVER_S`` of its ``R_m`` at its closing rate counts, a slower closing one
    does not, and the mirror crosser from port (stand-on: path following keeps the course
    then) never does."""
    from setbased.vessel.rules import HANDOVER_S

    g = ColregsGuidance(
        GuidanceParams(lookahead_oa_m=184.0, surge_des_mps=4.0),
        approach="hold-distance",
        min_dwell_s=10.0,
        dt_s=0.2,
        turning=TurningAbility(math.radians(5.34), 12.3),
    )
    for east, course, counts in ((800.0, 270.0, True), (-800.0, 90.0, False)):
        c = math.radians(course)
        probe = ObstacleState(500.0, east, 2.0 * math.cos(c), 2.0 * math.sin(c), 500.0, 1.0)
        d = obstacle_geometry(0.0, 0.0, probe).distance_m
        o = probe._replace(mode_radius_m=d - 1.0)
        geos = [obstacle_geometry(0.0, 0.0, o)]
        assert _situation(o) is (
            Situation.CROSSING_FROM_RIGHT if counts else Situation.CROSSING_FROM_LEFT
        )
        fast = -2.0 / HANDOVER_S  # reaches R_m within HANDOVER_S
        slow = -0.5 / HANDOVER_S  # does not
        assert g._about_to_act(0.0, 0.0, 0.0, 4.0, [o], geos, [fast], []) is counts
        assert g._about_to_act(0.0, 0.0, 0.0, 4.0, [o], geos, [slow], []) is False
        assert g._about_to_act(0.0, 0.0, 0.0, 4.0, [o], geos, [fast], [0]) is False  # acting
