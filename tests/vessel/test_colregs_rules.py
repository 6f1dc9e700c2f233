"""Issue 9: regression tests built from the issue's reproducers (small and fast)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from setbased.contract import VesselCommand, VesselObservation
from setbased.errors import ScenarioError
from setbased.mobile import GuidanceParams, ObstacleState, Situation
from setbased.platforms.vessel import steady_top_speed_mps
from setbased.scenarios import parse_scenario
from setbased.sim.vessel import compute_metrics, simulate
from setbased.vessel.derived import TurningAbility, derive, min_mode_margin_m
from setbased.vessel.encounters import random_encounter
from setbased.vessel.rules import ColregsGuidance

R_S = 500.0


def _fast(ships: list[dict], /, **changes) -> dict:
    """Own ship north at 10 m/s (kinematic, defaults for its turning), derived defaults."""
    data = {
        "platform": "vessel",
        "name": "issue-9",
        "vessel_model": "kinematic",
        "speed_mps": 10.0,
        "dt_s": 0.2,
        "duration_s": 1500.0,
        "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [11000.0, 0.0]},
        "targets": ships,
    }
    data.update(changes)
    return data


def _r_m(target_speed_mps: float) -> float:
    turning = TurningAbility(math.radians(3.0), 10.0)  # the kinematic defaults
    oa = derive(10.0, turning).lookahead_oa_m
    m = min_mode_margin_m(
        speed_mps=10.0, target_speed_mps=target_speed_mps, turning=turning, lookahead_oa_m=oa
    )
    return R_S + math.ceil(1.25 * m)


def _target(north: float, east: float, course_deg: float, speed: float, name: str) -> dict:
    return {
        "name": name,
        "position_m": [north, east],
        "course_deg": course_deg,
        "speed_mps": speed,
        "safe_radius_m": R_S,
        "mode_radius_m": _r_m(speed),
    }


def _towards(conflict_north: float, t_c: float, course_deg: float, speed: float) -> tuple:
    c = math.radians(course_deg)
    return conflict_north - speed * math.cos(c) * t_c, -speed * math.sin(c) * t_c


def test_stand_on_crossing_does_not_start_with_a_port_turn():
    # item 2: own ship north at 10 m/s, target from port on course 040 at 9 m/s, conflict
    # about 5 km ahead: the paper's law turned 23 deg to port first
    n, e = _towards(5000.0, 500.0, 40.0, 9.0)
    data = _fast([_target(n, e, 40.0, 9.0, "crosser")])
    paper = compute_metrics(simulate(parse_scenario({**data, "rules": "paper"})))
    (j,) = paper["colregs"]
    assert j["encounter"] == "crossing-from-left"
    assert j["first_turn"] == "port"  # the reproducer
    assert not j["passed"]
    m = compute_metrics(simulate(parse_scenario(data)))
    (j,) = m["colregs"]
    assert j["encounter"] == "crossing-from-left"
    assert j["first_turn"] != "port"
    assert j["passed"], j["reasons"]
    assert m["safe_set_violations"] == 0


def test_head_on_plus_crossing_respects_colregs_for_both():
    # item 1: a head-on ship and a give-way crosser engaged together; Algorithm 5's cost alone
    # picked lambda = +1 and passed close to the head-on ship
    hn, he = _towards(5000.0, 500.0, 180.0, 6.0)
    cn, ce = _towards(5600.0, 560.0, 270.0, 7.0)
    data = _fast([_target(hn, he, 180.0, 6.0, "head-on"), _target(cn, ce, 270.0, 7.0, "crosser")])
    m = compute_metrics(simulate(parse_scenario(data)))
    verdicts = {j["name"]: j for j in m["colregs"]}
    assert verdicts["head-on"]["encounter"] == "head-on"
    assert verdicts["crosser"]["encounter"] == "crossing-from-right"
    assert m["safe_set_violations"] == 0
    assert verdicts["head-on"]["passed_on"] == "port"
    for j in verdicts.values():
        assert not any(r.startswith(("14", "15", "safety")) for r in j["reasons"]), j


def _geo_obs(x: float, y: float, vx: float, vy: float, r_m: float) -> ObstacleState:
    return ObstacleState(x, y, vx, vy, R_S, r_m)


def test_decision_is_kept_for_the_encounter_and_forgotten_once_clear():
    # item 3: re-classifying at each re-activation flipped lambda; one decision per target
    g = ColregsGuidance(
        GuidanceParams(lookahead_oa_m=400.0, surge_des_mps=10.0),
        approach="hold-distance",
        min_dwell_s=10.0,
        dt_s=0.2,
        turning=None,
    )
    crosser = _geo_obs(1500.0, 1500.0, 0.0, -6.0, 2200.0)  # from starboard: give way
    kw = dict(psi_pf_rad=0.0, speed_mps=10.0, beta_rad=0.0)
    out = g.step(x_m=0.0, y_m=0.0, psi_rad=0.0, obstacles=[crosser], **kw)
    assert out.situation is Situation.CROSSING_FROM_RIGHT
    assert out.lam == -1
    # later the same ship looks like one being overtaken (own ship behind it, faster)
    later = _geo_obs(1500.0, -300.0, 0.0, -6.0, 2200.0)
    out = g.step(x_m=0.0, y_m=-900.0, psi_rad=-1.2, obstacles=[later], **kw)
    assert g.encounters[0].situation is Situation.CROSSING_FROM_RIGHT
    assert g.encounters[0].lam == -1
    # far and opening: the encounter is over and forgotten
    gone = _geo_obs(-5000.0, -5000.0, 0.0, -6.0, 2200.0)
    g.step(x_m=0.0, y_m=0.0, psi_rad=0.0, obstacles=[gone], **kw)
    assert g.encounters == {}


def test_no_chattering_minimum_dwell_in_avoidance():
    # item 3: up to 150 mode switches and 0.3 s dwell in one run before
    hn, he = _towards(5000.0, 500.0, 180.0, 6.0)
    cn, ce = _towards(5600.0, 560.0, 270.0, 7.0)
    data = _fast([_target(hn, he, 180.0, 6.0, "a"), _target(cn, ce, 270.0, 7.0, "b")])
    res = simulate(parse_scenario(data))
    mode = res.mode
    change = np.flatnonzero(mode[1:] != mode[:-1]) + 1
    starts = [c for c in change if mode[c] == 1]
    assert len(starts) >= 1
    for s in starts:
        ends = change[change > s]
        if len(ends):
            assert (ends[0] - s) * 0.2 >= 10.0 - 1e-9


@pytest.mark.parametrize(
    ("changes", "text"),
    [
        ({"lookahead_oa_m": 100.0}, "lookahead_oa_m = 100 m is below the turning radius"),
        (
            {"targets": [{**_target(0.0, 6000.0, 270.0, 1.0, "x"), "mode_radius_m": 1500.0}]},
            "targets[0].mode_radius_m = 1500 m",
        ),
    ],
)
def test_parameters_that_cannot_keep_r_s_are_refused(changes, text):
    # item 4: at 10 m/s the paper's 100 m look-ahead let a head-on ship 39 m inside R_s
    data = _fast([_target(0.0, 6000.0, 270.0, 1.0, "x")], **changes)
    with pytest.raises(ScenarioError, match=re_escape(text)):
        parse_scenario(data)


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_gunnerus_refuses_speeds_it_cannot_hold(tmp_path, capsys):
    from setbased.cli.main import main

    top = steady_top_speed_mps()
    data = _fast([], vessel_model="gunnerus", speed_mps=10.0)
    with pytest.raises(ScenarioError, match=r"steady top speed 9\.28 m/s"):
        parse_scenario(data)
    parse_scenario({**data, "speed_mps": 0.95 * top})  # a speed it holds
    f = tmp_path / "fast.toml"
    f.write_text(
        'platform = "vessel"\nname = "fast"\nspeed_mps = 10.0\n'
        '[path]\nkind = "straight"\nstart_m = [0.0, 0.0]\nend_m = [5000.0, 0.0]\n'
    )
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "speed_mps" in err


def test_derived_defaults_keep_a_fast_head_on_outside_r_s():
    # item 4: the head-on target at 10 m/s entered R_s with the default look-aheads
    data = _fast([_target(0.0, 0.0, 0.0, 0.0, "x")])
    data["targets"] = [_target(6000.0, 0.0, 180.0, 5.0, "head-on")]
    m = compute_metrics(simulate(parse_scenario(data)))
    assert m["safe_set_violations"] == 0
    (j,) = m["colregs"]
    assert j["encounter"] == "head-on"
    assert j["passed"], j["reasons"]


class _PathOnly:
    def reset(self) -> None:
        pass

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, None]:
        return VesselCommand(10.0, 0.0), None


def test_evaluator_fails_a_ship_that_does_nothing_and_names_the_rules():
    # item 6: head-on ship, the own ship keeps course: safety and rule 14 fail
    data = _fast([_target(6000.0, 0.0, 180.0, 5.0, "head-on")], duration_s=700.0)
    m = compute_metrics(simulate(parse_scenario(data), controller=_PathOnly()))
    (j,) = m["colregs"]
    assert j["encounter"] == "head-on"
    assert not j["passed"]
    assert any(r.startswith("safety") for r in j["reasons"])
    assert any(r.startswith("14: first manoeuvre none") for r in j["reasons"])
    assert m["colregs_failed"] == 1


def test_evaluator_catches_a_give_way_ship_passing_ahead():
    # the own ship crosses a slow crosser from starboard ahead of it (no manoeuvre)
    n, e = _towards(4000.0, 400.0, 270.0, 3.0)
    data = _fast([_target(n - 1500.0, e, 270.0, 3.0, "crosser")], duration_s=900.0)
    m = compute_metrics(simulate(parse_scenario(data), controller=_PathOnly()))
    (j,) = m["colregs"]
    assert j["encounter"] == "crossing-from-right"
    assert any(r.startswith("15: crossed") for r in j["reasons"]), j


def test_random_encounter_is_seeded_and_reports_every_parameter():
    a, row_a = random_encounter(
        np.random.default_rng(7), n_targets=3, speed_mps=10.0, model="kinematic"
    )
    b, row_b = random_encounter(
        np.random.default_rng(7), n_targets=3, speed_mps=10.0, model="kinematic"
    )
    assert a == b
    assert row_a == row_b
    assert len(a.targets) == 3
    for i, t in enumerate(a.targets):
        assert row_a[f"t{i}_course_deg"] == t.course_deg
        assert row_a[f"t{i}_mode_radius_m"] == t.mode_radius_m
        assert all(isinstance(v, (int, float, str)) for v in row_a.values())
    c, _ = random_encounter(np.random.default_rng(8), n_targets=1, speed_mps=4.0, model="gunnerus")
    assert c != a
    assert c.rules == "colregs"


def _judge(
    t: np.ndarray,
    own_xy: np.ndarray,
    target_xy: np.ndarray,
    velocity: tuple[float, float],
    *,
    psi: np.ndarray | None = None,
    mode_radius_m: float = 1500.0,
    psi_des: np.ndarray | None = None,
):
    """judge_target of one target (R_s = R_S, R_act = R_m, own speed 4 m/s; heading north
    unless ``psi`` is given)."""
    from setbased.vessel.evaluation import judge_target

    return judge_target(
        name="t",
        t_s=t,
        own_xy_m=own_xy,
        psi_rad=np.zeros_like(t) if psi is None else psi,
        speed_mps=np.full_like(t, 4.0),
        target_xy_m=target_xy,
        target_velocity_ne_mps=velocity,
        safe_radius_m=R_S,
        mode_radius_m=mode_radius_m,
        action_radius_m=mode_radius_m,
        psi_des_rad=psi_des,
    )


@pytest.mark.parametrize(
    ("east_m", "reversed_at_cpa", "passed"),
    [(700.0, False, True), (700.0, True, True), (-700.0, False, False), (-700.0, True, False)],
)
def test_head_on_passing_side_is_the_own_ship_on_the_targets_port_side(
    east_m, reversed_at_cpa, passed
):
    """Rule 14(a), "each shall pass on the port side of the other": the own ship must be on
    the target's port side (east of a southbound ship) when it comes abeam of it. An own ship
    that has turned round by the CPA (the hold-distance law running from a fast head-on ship,
    seeds 52 and 842 at 4 m/s) sees the target astern on its starboard side although it went
    by on the target's port side; judged by the own heading at the CPA it failed."""
    t = np.arange(2000) * 0.5
    # north at 4 m/s (engaged at t = 214 s, dead ahead: head-on), from t = 250 s out to
    # `east_m` (a starboard turn when east), from t = 350 s north or, turned round, south at
    # 0.5 m/s; the CPA is where the ships are abreast (t = 667 s, range |east_m|)
    north = np.where(t < 250.0, 4.0 * t, 1000.0)
    east = east_m * np.clip((t - 250.0) / 100.0, 0.0, 1.0)
    late = t >= 350.0
    north = np.where(late, 1000.0 + (-0.5 if reversed_at_cpa else 0.5) * (t - 350.0), north)
    psi = np.where(t < 250.0, 0.0, math.copysign(0.3, east_m))
    psi = np.where(late, math.pi if reversed_at_cpa else 0.0, psi)
    target = np.column_stack([3000.0 - 3.0 * t, np.zeros_like(t)])  # southbound at 3 m/s
    j = _judge(t, np.column_stack([north, east]), target, (-3.0, 0.0), psi=psi)
    assert j.encounter == "head-on"
    assert j.side_of_target == ("port" if east_m > 0 else "starboard")
    # the old criterion, the target's side of the own heading at the CPA, flips when reversed
    expected_own_frame = "port" if east_m > 0 else "starboard"
    if reversed_at_cpa:
        expected_own_frame = "starboard" if expected_own_frame == "port" else "port"
    assert j.passed_on == expected_own_frame
    assert ("14: passed starboard-to-starboard" not in j.reasons) is passed


@pytest.mark.parametrize("offset_m", [-900.0, -600.0, 600.0, 900.0])
@pytest.mark.parametrize("course_off_deg", [-20.0, -5.0, 0.0, 10.0, 20.0])
def test_straight_line_passes_are_judged_on_the_same_side_in_both_frames(offset_m, course_off_deg):
    """Two straight-line ships on nearly reciprocal courses: the side of the target's course
    the own ship passes on (rule 14 since 2026-12-21) and the target's side of the own heading
    at the CPA (``passed_on``, the old judge) agree, and both follow the lateral offset."""
    t = np.arange(4000) * 0.5
    own = np.column_stack([4.0 * t, np.zeros_like(t)])  # north at 4 m/s
    c = math.radians(180.0 + course_off_deg)
    vn, ve = 3.0 * math.cos(c), 3.0 * math.sin(c)
    # the target reaches the abeam point (own track at 4000 m) at t = 1000 s, offset east
    start = np.array([4000.0, offset_m]) - 1000.0 * np.array([vn, ve])
    target = start + np.outer(t, [vn, ve])
    j = _judge(t, own, target, (vn, ve))
    assert j.engaged_at_s is not None
    side = "starboard" if offset_m > 0 else "port"  # the target east: own starboard side
    assert j.passed_on == side
    # own west of a southbound target is on its starboard side, and vice versa
    assert j.side_of_target == side


@pytest.mark.parametrize(
    ("offset_m", "needs_action"), [(-800.0, False), (-520.0, False), (-450.0, True), (-100.0, True)]
)
def test_head_on_ship_passing_clear_needs_no_manoeuvre(offset_m, needs_action):
    """Rule 14 applies to ships meeting "so as to involve risk of collision": a head-on ship
    whose straight line at engagement passes at least R_s from the own ship's, port to port,
    needs no manoeuvre (10 m/s campaign runs 181, 201, 869: CPA about 2 km, 14-16 s after
    the ships met at R_m; "first manoeuvre none" failed them before); closer, it does."""
    t = np.arange(4000) * 0.5
    own = np.column_stack([4.0 * t, np.zeros_like(t)])  # north at 4 m/s, no manoeuvre
    target = np.column_stack([8000.0 - 3.0 * t, np.full_like(t, offset_m)])  # abeam at 1143 s
    j = _judge(
        t, own, target, (-3.0, 0.0), mode_radius_m=4500.0
    )  # engaged with both bearings within 11 deg: head-on
    assert j.encounter == "head-on"
    assert j.first_turn is None
    assert j.side_of_target == "port"
    assert ("14: first manoeuvre none, not to starboard" in j.reasons) is needs_action
    assert j.cpa_distance_m == pytest.approx(abs(offset_m), abs=2.0)


@pytest.mark.parametrize(("north_m", "clear"), [(1500.0, True), (1000.0, False)])
def test_rule_16_is_not_judged_for_a_crosser_passing_clear(north_m, clear):
    """Rules 15-16 apply to ships crossing "so as to involve risk of collision": when, at
    engagement, the straight lines already pass at least R_s apart, no action to keep out of
    the way is asked (10 m/s seed 581: the CPA, 1757 m, came 14 s after engagement, and a
    27 deg turn was failed as not apparent). Closer, rule 16 is judged."""
    t = np.arange(3000) * 0.5
    own = np.column_stack([4.0 * t, np.zeros_like(t)])  # north at 4 m/s, no manoeuvre
    target = np.column_stack([np.full_like(t, north_m), 400.0 - 3.0 * t])  # westbound
    j = _judge(t, own, target, (0.0, -3.0))
    assert j.encounter == "crossing-from-right"
    assert ("16" in j.rules) is not clear
    assert j.passed is clear
    if not clear:
        assert any(r.startswith("16: largest course change 0 deg") for r in j.reasons)
        assert any(r.startswith("safety") for r in j.reasons)
    else:
        assert j.cpa_distance_m > R_S


@pytest.mark.parametrize("to_east", [True, False])
def test_passing_side_of_a_slow_ship_never_come_abeam_of_is_where_nearest_abeam(to_east):
    """The passing side when the own ship never comes abeam of the target within the run (a
    very slow head-on ship the own ship goes round ahead of, as seed 325 of the 4 m/s current
    family did): the side where it came nearest to abeam. The own ship starts 1500 m ahead of
    a ship crawling south at 0.1 m/s and 300 m on its starboard (west) side, closes to 447 m
    still on that side (the least range), then opens and ends 40 m ahead of it, 900 m to its
    east (having crossed its bow) or to its west."""
    t = np.arange(2400) * 0.5
    f = t / t[-1]
    target = np.column_stack([3000.0 - 0.1 * t, np.zeros_like(t)])
    # own minus target: always ahead (south) of it; the least range on its starboard side
    east = 1.0 if to_east else -1.0
    rel_n = np.interp(f, [0.0, 0.4, 0.7, 1.0], [-1500.0, -400.0, -800.0, -40.0])
    rel_e = np.interp(f, [0.0, 0.4, 0.7, 1.0], [-300.0, -200.0, 500.0 * east, 900.0 * east])
    own = target + np.column_stack([rel_n, rel_e])
    j = _judge(t, own, target, (-0.1, 0.0), mode_radius_m=1600.0)
    assert j.encounter == "head-on"
    assert bool(np.all(rel_n < 0.0))  # never abeam: the fallback is what is tested
    assert j.cpa_distance_m == pytest.approx(math.hypot(400.0, 200.0), abs=1.0)
    assert j.side_of_target == ("port" if to_east else "starboard")


@pytest.mark.parametrize(
    ("swing_s", "countered", "first_turn"),
    [
        (0.0, True, "starboard"),
        (4.0, True, "starboard"),
        (4.0, None, "port"),
        (4.0, False, "port"),
        (15.0, True, "port"),
    ],
)
def test_a_countered_turn_in_progress_is_judged_from_where_it_stops(swing_s, countered, first_turn):
    """A ship swinging to port when a head-on ship engages (turning for the path or another
    ship, seed 935 at 4 m/s and runs 42, 823 of ``vessel-random-4mps``: 4.7 deg/s), whose
    controller counters at once with a starboard command, was failed for the 8-11 deg the
    Gunnerus needs to stop. The course changes are measured from where such a countered
    swing stops, if it stops within TURN_SETTLE_S. It counts as a manoeuvre when the swing
    is still commanded (``countered`` False: campaign run 259 swung on to the heading it was
    turning to for another ship, then turned back to port), when there is no commanded
    heading (None), or when it lasts longer; a ship not turning at engagement is judged from
    engagement (swing 0)."""
    from setbased.vessel.evaluation import TURN_SETTLE_S

    t = np.arange(3000) * 0.5
    own = np.column_stack([4.0 * t, np.zeros_like(t)])  # north at 4 m/s
    target = np.column_stack([3000.0 - 3.0 * t, np.zeros_like(t)])  # southbound, dead ahead
    t_eng = 214.5  # the first step with range 3000 - 7 t <= R_m = 1500
    start = t_eng - 2.0 if swing_s > 0.0 else t_eng  # the swing is under way at engagement
    stop = t_eng + swing_s
    rate = math.radians(4.7)
    psi = -rate * np.clip(t - start, 0.0, stop - start)  # the swing to port, then stopped
    psi = psi + math.radians(3.0) * np.clip(t - stop, 0.0, 30.0)  # then 90 deg to starboard
    psi_des = None
    if countered is not None:  # from engagement: 90 deg to starboard, or still to port
        turn = math.radians(90.0 if countered else -30.0)
        psi_des = np.where(t >= t_eng, turn, psi)
    j = _judge(t, own, target, (-3.0, 0.0), psi=psi, psi_des=psi_des)
    assert j.encounter == "head-on"
    assert j.engaged_at_s == pytest.approx(t_eng)
    assert j.first_turn == first_turn
    swung_past = math.degrees(rate * (stop - t_eng)) > 5.0  # beyond DETECTABLE_DEG to port
    assert swung_past is (swing_s > 0.0)  # the swing is a detectable port change in each case
    if swing_s and countered and swing_s < TURN_SETTLE_S:
        assert j.course_reference_s == pytest.approx(stop)
    else:
        assert j.course_reference_s == pytest.approx(t_eng)
    assert ("14: first manoeuvre port, not to starboard" in j.reasons) is (first_turn == "port")


def test_the_course_reference_moves_only_for_a_countered_swing_and_only_to_where_it_stops():
    """Random heading traces (a swing of random rate and length through engagement, then a
    random turn) against ``_turn_stopped``: the reference is the engagement unless the ship
    was turning at least TURNING_DEG_S, the command was on the other side and the swing
    stopped (the heading's rate changed sign) within TURN_SETTLE_S; then it is that step.
    The draws reach every branch (counted)."""
    from setbased.vessel.evaluation import TURN_SETTLE_S, TURNING_DEG_S, _turn_stopped

    rng = np.random.default_rng(2026)
    t = np.arange(400) * 0.5
    i0 = 100
    seen = {"moved": 0, "not turning": 0, "not countered": 0, "too long": 0, "goes on": 0}
    for _ in range(400):
        rate = math.radians(rng.uniform(-5.0, 5.0))
        swing = rng.uniform(0.0, 20.0)
        stop = t[i0] + swing
        psi = rate * np.clip(t - (t[i0] - 5.0), 0.0, stop - (t[i0] - 5.0))
        after = math.radians(rng.uniform(-3.0, 3.0))  # the turn after the swing
        psi = psi + after * np.clip(t - stop, 0.0, None)
        goes_on = after * rate > 0.0  # the same way: the heading's rate never changes sign
        countered = bool(rng.integers(2))
        side = -math.copysign(1.0, rate) if countered else math.copysign(1.0, rate)
        psi_des = psi + side * math.radians(rng.uniform(1.0, 90.0))
        k = _turn_stopped(t, psi, psi_des, i0, len(t) - 1)
        assert _turn_stopped(t, psi, None, i0, len(t) - 1) == i0
        if abs(math.degrees(rate)) < TURNING_DEG_S:
            seen["not turning"] += 1
            assert k == i0
        elif not countered:
            seen["not countered"] += 1
            assert k == i0
        elif swing > TURN_SETTLE_S + 0.5 or goes_on:
            seen["too long" if not goes_on else "goes on"] += 1
            assert k == i0
        elif swing < TURN_SETTLE_S - 0.5:
            seen["moved"] += 1
            # the step at the stop: the last sample before it, or the first after it when the
            # step across the stop still moves in the swing's direction
            before = t[i0] + math.floor(swing / 0.5) * 0.5
            assert t[k] == pytest.approx(before) or t[k] == pytest.approx(before + 0.5)
            assert t[k] - t[i0] <= TURN_SETTLE_S
    assert min(seen.values()) >= 10, seen


def test_judge_refuses_commanded_headings_of_another_length_and_repeated_times():
    """``judge_target`` is public: a ``psi_des_rad`` not of the shape of ``t_s`` is refused
    with the field named (it indexed past the end before), and so are time stamps that do
    not increase (a repeated one divided by zero in the heading rate and the straight-line
    CPA)."""
    from setbased.errors import InvalidParameterError
    from setbased.vessel.evaluation import judge_target

    t = np.arange(3000) * 0.5
    own = np.column_stack([4.0 * t, np.zeros_like(t)])
    target = np.column_stack([3000.0 - 3.0 * t, np.zeros_like(t)])
    args = dict(
        name="t", own_xy_m=own, speed_mps=np.full_like(t, 4.0), target_xy_m=target,
        target_velocity_ne_mps=(-3.0, 0.0), safe_radius_m=R_S, mode_radius_m=1500.0,
        action_radius_m=1500.0,
    )  # fmt: skip
    psi = -0.08 * np.clip(t - 212.5, 0.0, 4.0)  # a swing to port through engagement (214.5 s)
    with pytest.raises(InvalidParameterError, match="psi_des_rad"):
        judge_target(t_s=t, psi_rad=psi, psi_des_rad=np.zeros(10), **args)
    repeated = t.copy()
    repeated[429] = repeated[428]  # engagement is step 429
    with pytest.raises(InvalidParameterError, match="t_s"):
        judge_target(t_s=repeated, psi_rad=psi, psi_des_rad=np.ones_like(t), **args)
    j = judge_target(t_s=t, psi_rad=psi, psi_des_rad=np.ones_like(t), **args)
    assert j.engaged_at_s == pytest.approx(214.5)
