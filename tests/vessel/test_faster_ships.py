"""Faster ships (the overtaken encounter): accepted only when they can be evaded, then evaded.

Rules extension item 13 (``setbased.vessel.rules``; ``docs/vessel.md``, "Faster ships").
"""

import logging
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from setbased.errors import InvalidParameterError, ScenarioError
from setbased.mobile.avoidance import ObstacleState
from setbased.scenarios import parse_scenario
from setbased.sim.vessel import simulate
from setbased.sim.vessel_outputs import compute_metrics
from setbased.vessel.derived import EVASION_MARGIN_FRACTION, evasion_action_radius_m
from setbased.vessel.rules import (
    EVASION_STEP_RAD,
    REVERSAL_MARGIN_RAD,
    ColregsGuidance,
    _miss_distance,
)

R_S = 500.0


def overtaken(
    *,
    speed=5.0,
    ratio=1.3,
    dcpa=0.0,
    course=0.0,
    model="kinematic",
    mode_radius=None,
    controller="setbased",
    **extra,
):
    """A faster ship from astern meeting the own ship (north along the path) with a
    straight-line miss distance ``dcpa`` (positive: to starboard) 3 km of relative run later."""
    v = ratio * speed
    c = math.radians(course)
    vt = np.array([v * math.cos(c), v * math.sin(c)])
    rel = vt - np.array([speed, 0.0])
    perp = np.array([-rel[1], rel[0]]) / np.hypot(*rel)
    perp = perp if perp[1] >= 0 else -perp
    tcpa = 3000.0 / np.hypot(*rel)
    start = np.array([speed, 0.0]) * tcpa + dcpa * perp - vt * tcpa
    data = {
        "platform": "vessel",
        "name": "overtaken",
        "vessel_model": model,
        "controller": controller,
        "speed_mps": speed,
        "dt_s": 0.5 if model == "kinematic" else 0.1,
        "duration_s": 2 * tcpa + 300.0,
        "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [1e5, 0.0]},
        "targets": [
            {
                "name": "fast",
                "position_m": [float(start[0]), float(start[1])],
                "course_deg": course,
                "speed_mps": v,
                "safe_radius_m": R_S,
                "mode_radius_m": 1e4 if mode_radius is None else mode_radius,
            }
        ],
        **extra,
    }
    sc = parse_scenario(data)
    if mode_radius is None:  # 1500 m, or the evasion action radius when that is larger
        need = evasion_action_radius_m(
            safe_radius_m=R_S, speed_mps=speed, target_speed_mps=v, turning=sc.turning()
        )
        data["targets"][0]["mode_radius_m"] = max(1500.0, math.ceil(need) + 1.0)
        sc = parse_scenario(data)
    return sc


def test_the_action_radius_worked_example():
    # kinematic defaults: r_max 3 deg/s, lag 10 s -> turn 10 + 90/3 = 40 s; U 5, U_o 6.5 m/s
    sc = overtaken()
    need = evasion_action_radius_m(
        safe_radius_m=R_S, speed_mps=5.0, target_speed_mps=6.5, turning=sc.turning()
    )
    assert need == pytest.approx(1.1 * 500.0 * 6.5 / 5.0 + (5.0 + 6.5) * 40.0)  # 1175 m


@settings(max_examples=40, deadline=None)
@given(ratio=st.floats(1.05, 3.0), bearing_deg=st.floats(-60.0, 60.0))
def test_the_bound_behind_the_action_radius(ratio, bearing_deg):
    """From range D a ship at U can reach a closest approach of at most D U / U_o from a
    faster ship steering at it, and the best grid heading reaches that to within the grid."""
    u, d = 5.0, 1000.0
    b = math.radians(180.0 + bearing_deg)  # the target somewhere astern, steering at us
    ox, oy = d * math.cos(b), d * math.sin(b)
    vo = ratio * u
    target = ObstacleState(ox, oy, -vo * ox / d, -vo * oy / d, R_S, 2000.0)
    misses = [
        _miss_distance(0.0, 0.0, k * EVASION_STEP_RAD, (u, 0.0), (0.0, 0.0), target)
        for k in range(round(2 * math.pi / EVASION_STEP_RAD))
    ]
    assert max(misses) <= d * u / vo * (1 + 1e-9)
    assert max(misses) >= d * u / vo * math.cos(EVASION_STEP_RAD)


@settings(max_examples=60, deadline=None)
@given(
    ratio=st.floats(1.0, 2.5),
    range_m=st.floats(520.0, 3000.0),
    bearing_deg=st.floats(100.0, 260.0),
    course_deg=st.floats(-30.0, 30.0),
    side=st.sampled_from([None, 0.0]),
)
@example(ratio=1.2, range_m=3000.0, bearing_deg=180.0, course_deg=0.0, side=None)  # found
@example(ratio=2.5, range_m=530.0, bearing_deg=180.0, course_deg=0.0, side=None)  # none keeps
@example(ratio=1.5, range_m=1500.0, bearing_deg=200.0, course_deg=10.0, side=0.0)  # one side
def test_the_evasion_heading_is_the_nearest_that_keeps_the_margin(
    ratio, range_m, bearing_deg, course_deg, side
):
    g = ColregsGuidance.__new__(ColregsGuidance)
    u, psi = 5.0, 0.0
    b = math.radians(bearing_deg)
    c = math.radians(course_deg)
    target = ObstacleState(
        range_m * math.cos(b),
        range_m * math.sin(b),
        ratio * u * math.cos(c),
        ratio * u * math.sin(c),
        R_S,
        4000.0,
    )
    heading, found = g._evasion_heading(0.0, 0.0, psi, (u, 0.0), (0.0, 0.0), target, side)
    keep = (1 + EVASION_MARGIN_FRACTION) * R_S
    # the 1 deg grid; the reversal is psi + pi - REVERSAL_MARGIN_RAD (item 17), not psi +- pi
    grid = [psi + s * k * EVASION_STEP_RAD for k in range(180) for s in ((1, -1) if k else (1,))]
    grid.append(psi + math.pi - REVERSAL_MARGIN_RAD)
    allowed = [h for h in grid if side is None or math.remainder(h - side, 2 * math.pi) >= 0]
    ok = [h for h in allowed if _miss_distance(0.0, 0.0, h, (u, 0.0), (0.0, 0.0), target) >= keep]
    assert found == bool(ok)
    if ok:
        nearest = min(abs(math.remainder(h - psi, 2 * math.pi)) for h in ok)
        assert abs(math.remainder(heading - psi, 2 * math.pi)) == pytest.approx(nearest)
        assert _miss_distance(0.0, 0.0, heading, (u, 0.0), (0.0, 0.0), target) >= keep
    else:
        best = max(_miss_distance(0.0, 0.0, h, (u, 0.0), (0.0, 0.0), target) for h in allowed)
        assert _miss_distance(0.0, 0.0, heading, (u, 0.0), (0.0, 0.0), target) == pytest.approx(
            best
        )
    if side is not None:
        assert math.remainder(heading - side, 2 * math.pi) >= -1e-12  # never port of ref


CASES = [  # (own speed, target / own speed, straight-line miss, target course, model)
    (5.0, 1.3, 0.0, 0.0, "kinematic"),
    (5.0, 1.3, 250.0, 8.0, "kinematic"),
    (5.0, 1.3, -250.0, -8.0, "kinematic"),
    (5.0, 1.3, 400.0, 0.0, "kinematic"),
    (5.0, 2.0, 0.0, 0.0, "kinematic"),
    (5.0, 2.0, -250.0, 8.0, "kinematic"),
    (4.0, 1.5, 0.0, 0.0, "gunnerus"),
    (4.0, 1.5, 250.0, -8.0, "gunnerus"),
]


@pytest.mark.parametrize(("speed", "ratio", "dcpa", "course", "model"), CASES)
def test_a_faster_ship_from_astern_is_evaded_and_passes_clear(speed, ratio, dcpa, course, model):
    sc = overtaken(speed=speed, ratio=ratio, dcpa=dcpa, course=course, model=model)
    none = compute_metrics(simulate(sc.model_copy(update={"controller": "none"})))
    assert none["min_clearance_m"] < -R_S + abs(dcpa) + 1.0  # the case is a real threat
    result = simulate(sc)
    m = compute_metrics(result)
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] > 0.0
    (judged,) = m["colregs"]
    assert judged["encounter"] == "overtaken"
    assert judged["passed"], judged["reasons"]  # rule 17: no manoeuvre before R_act
    assert m["time_in_avoidance_s"] > 0.0  # the evasion ran


def test_a_faster_ship_that_passes_clear_is_not_avoided():
    # straight-line miss 900 m > 1.1 R_s: the stand-on ship keeps course and speed (rule 17)
    m = compute_metrics(simulate(overtaken(dcpa=900.0)))
    assert m["time_in_avoidance_s"] == 0.0
    assert m["safe_set_violations"] == 0
    assert m["colregs"][0]["first_turn"] is None


def test_the_compiled_loop_falls_back_with_the_reason(caplog):
    sc = overtaken()
    with caplog.at_level(logging.INFO, logger="setbased.sim.vessel"):
        simulate(sc)
    assert "fast enough to be evaded" in caplog.text
    with pytest.raises(InvalidParameterError, match="fast enough to be evaded"):
        simulate(sc, backend="fast")


@pytest.mark.parametrize(
    ("changes", "text"),
    [
        ({"rules": "paper"}, "cannot keep the safe radius from a faster ship"),
        ({"mode_radius": 1100.0}, r"targets\[0\].mode_radius_m = 1100 m is below the 1175 m"),
    ],
)
def test_a_faster_ship_that_cannot_be_evaded_is_refused(changes, text):
    with pytest.raises(ScenarioError, match=text) as info:
        overtaken(**changes)
    assert info.value.field == "targets"


def test_a_faster_ship_that_is_not_overtaking_is_refused():
    sc = overtaken()
    data = sc.model_dump()
    data["targets"][0].update(position_m=[3000.0, 0.0], course_deg=180.0)  # head-on
    with pytest.raises(
        ScenarioError, match=r"does not start overtaking .*\(head-on at the start\)"
    ):
        parse_scenario(data)


def test_a_faster_ship_beside_other_obstacles_is_refused():
    # its evasion looks at no other obstacle (measured: 5 of 20 random encounters with one or
    # two slower ships beside it entered R_s)
    data = overtaken().model_dump()
    slow = {**data["targets"][0], "name": "slow", "position_m": [4000.0, 0.0], "speed_mps": 1.0}
    with pytest.raises(ScenarioError, match="only obstacle: its evasion does not look at the 1"):
        parse_scenario({**data, "targets": [data["targets"][0], slow]})
    island = {"center_m": [9000.0, 2000.0], "safe_radius_m": 100.0, "mode_radius_m": 900.0}
    with pytest.raises(ScenarioError, match="only obstacle") as info:
        parse_scenario({**data, "islands": [island]})
    assert info.value.field == "targets"
    land = {"polygon_m": [[9000.0, 3000.0], [9500.0, 3000.0], [9500.0, 3500.0]]}
    with pytest.raises(ScenarioError, match="evaded only as the only obstacle") as info:
        parse_scenario({**data, "land": [{**land, "safe_radius_m": 100.0, "mode_radius_m": 900.0}]})
    assert info.value.field == "land"


@pytest.mark.parametrize("dcpa", [0.0, 300.0])
def test_a_faster_ship_is_evaded_against_a_strong_head_current(dcpa):
    # 3.9 m/s against a 5 m/s ship (78 %, the schema allows 80 %): the own ground speed is
    # 1.1 m/s ahead but 6.3 m/s abeam; the evasion must predict with the ground velocity of
    # each heading (before: one speed for all headings, 496 m inside R_s)
    current = {"speed_mps": 3.9, "direction_deg": 180.0}
    sc = overtaken(dcpa=dcpa, mode_radius=3600.0, current=current)
    assert sc.targets[0].speed_mps >= sc.evade_above_mps  # evaded, not avoided by (30)
    m = compute_metrics(simulate(sc))
    assert m["safe_set_violations"] == 0
    assert 0.0 < m["min_clearance_m"] < 100.0  # it came close: the evasion was exercised
    assert m["colregs"][0]["passed"]
