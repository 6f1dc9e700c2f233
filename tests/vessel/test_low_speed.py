"""A slow Gunnerus (issue 9, "at any speed"): the turning ability of its course over ground,
the derived defaults that follow it, and the slowest speed validation accepts."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from setbased.errors import ScenarioError
from setbased.platforms.vessel import (
    AutopilotGains,
    GunnerusParams,
    course_turning,
    gunnerus_control,
    gunnerus_step,
)
from setbased.scenarios import parse_scenario
from setbased.scenarios.vessel import MIN_GUNNERUS_SPEED_MPS
from setbased.sim.vessel import compute_metrics, simulate
from setbased.sim.vessel_batch import simulate_batch
from setbased.vessel.derived import TurningAbility, derive
from setbased.vessel.encounters import random_encounter
from tests.vessel.helpers import found_with


def _old_turning() -> TurningAbility:
    """The heading autopilot's turning ability the Gunnerus defaults used before (6 deg/s,
    7.9 s)."""
    old = found_with("gunnerus")
    assert old is not None
    return TurningAbility(math.radians(old["max_yaw_rate_deg_s"]), old["lag_s"])


def _course_step(speed: float, seconds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time, heading and course over ground [deg] of a 90 deg heading step, simulated here
    with the plant's reference functions at 0.05 s (half the step of course_turning)."""
    p, g = GunnerusParams(), AutopilotGains()
    state = (0.0, 0.0, 0.0, speed, 0.0, 0.0)
    t, psi, chi = [0.0], [0.0], [0.0]
    for k in range(int(seconds / 0.05)):
        state = gunnerus_step(state, gunnerus_control(state, speed, math.pi / 2, p, g), 0.05, p)
        t.append((k + 1) * 0.05)
        psi.append(math.degrees(state[2]))
        chi.append(math.degrees(state[2] + math.atan2(state[4], state[3])))
    return np.array(t), np.array(psi), np.array(chi)


def test_course_turning_is_the_tangent_of_the_course_response():
    """The worked values (1.5 and 4 m/s) and the definition, checked on an independent
    simulation at half the step: the tangent at the steepest point of the course
    ``chi(t)`` has slope ``r_max`` and meets ``chi = 0`` at ``T``."""
    for speed, rate_deg, lag in ((1.5, 4.20, 16.70), (4.0, 5.34, 12.32)):
        r_max, t_dead = course_turning(speed)
        assert math.degrees(r_max) == pytest.approx(rate_deg, abs=0.01)
        assert t_dead == pytest.approx(lag, abs=0.01)
        t, _, chi = _course_step(speed, 60.0)
        rate = np.gradient(chi, t)
        k = int(np.argmax(rate))
        assert rate[k] == pytest.approx(math.degrees(r_max), rel=0.01)
        assert t[k] - chi[k] / rate[k] == pytest.approx(t_dead, abs=0.1)


def test_the_course_lags_the_heading_more_the_slower_the_ship():
    """The thruster that turns the hull pushes it sideways: the course first swings the
    wrong way (by more at low speed) and its dead time exceeds the heading autopilot's 7.9 s
    that the defaults were derived from before, at every speed the model accepts."""
    speeds = np.linspace(MIN_GUNNERUS_SPEED_MPS, 9.2, 12)
    lags = [course_turning(float(u))[1] for u in speeds]
    rates = [course_turning(float(u))[0] for u in speeds]
    assert all(a > b for a, b in itertools.pairwise(lags))  # the slower, the longer
    assert all(a < b for a, b in itertools.pairwise(rates))
    assert min(lags) > _old_turning().lag_s
    swings = []
    for u in (1.5, 4.0):
        _, psi, chi = _course_step(u, 20.0)
        assert psi.min() >= -1e-9  # the heading never turns the wrong way
        swings.append(-chi.min())
    assert swings[0] > 15.0  # 17.2 deg at 1.5 m/s
    assert 3.0 < swings[1] < 5.0  # 4.3 deg at 4 m/s


def _slow(seed: int, turning_ability: dict[str, float] | None = None):
    return random_encounter(
        np.random.default_rng(5000 + seed),
        n_targets=1 + seed % 3,
        speed_mps=1.5,
        model="gunnerus",
        turning_ability=turning_ability,
    )[0]


def test_a_slow_gunnerus_keeps_r_s_with_the_derived_defaults():
    """The reproducer: at 1.5 m/s, with the defaults derived from the heading autopilot,
    7 of the first 12 encounters of the low-speed family (seeds 5000 on) entered R_s
    (seed 5003, a single ship at 0.29 m/s: 29.7 m inside, the commanded heading swinging by
    up to 110 deg every 40 s); with the course-over-ground turning ability none does."""
    pinned = [_slow(s, found_with("gunnerus")) for s in range(12)]
    old = [compute_metrics(r) for r in simulate_batch(pinned)]
    assert sum(m["safe_set_violations"] > 0 for m in old) >= 6  # the bound was reached (7)
    assert old[3]["min_clearance_m"] < -25.0
    new = [_slow(s) for s in range(12)]
    assert new[3].lookahead_oa == pytest.approx(derive(1.5, new[3].turning()).lookahead_oa_m)
    assert new[3].lookahead_oa > 1.7 * derive(1.5, _old_turning()).lookahead_oa_m  # 52.4 m
    for s, res in enumerate(simulate_batch(new)):
        m = compute_metrics(res)
        assert m["safe_set_violations"] == 0, s
        assert bool(np.all(res.distance_m >= res.safe_radius_m[None, :])), s
        assert all(j["passed"] for j in m["colregs"]), (s, m["colregs"])
    # the compiled loop is the reference loop on the slow single-ship case
    ref = simulate(new[3], backend="reference")
    np.testing.assert_array_equal(ref.psi_des_rad, simulate(new[3]).psi_des_rad)


def _own(**changes: object) -> dict[str, object]:
    data: dict[str, object] = {
        "platform": "vessel",
        "name": "slow",
        "vessel_model": "gunnerus",
        "speed_mps": 1.5,
        "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [3000.0, 0.0]},
    }
    data.update(changes)
    return data


def test_validation_refuses_a_gunnerus_slower_than_it_was_measured_safe():
    parse_scenario(_own())  # 1.5 m/s: accepted
    with pytest.raises(ScenarioError, match=r"speed_mps = 1\.4 m/s: below 1\.5 m/s"):
        parse_scenario(_own(speed_mps=1.4))
    with pytest.raises(ScenarioError, match=r"speed_mps = 1\.4999999999 m/s: below"):
        parse_scenario(_own(speed_mps=1.4999999999))  # not rounded to 1.5 in the message
    with pytest.raises(ScenarioError, match="speed_mps"):
        parse_scenario(_own(speed_mps=0.5, rules="paper"))
    # the kinematic model has no sideways slide: a slow kinematic ship is accepted
    parse_scenario(_own(speed_mps=0.5, vessel_model="kinematic"))


def test_a_given_turning_ability_replaces_the_models():
    given = {"max_yaw_rate_deg_s": 3.0, "lag_s": 20.0}
    sc = parse_scenario(_own(speed_mps=4.0, turning_ability=given))
    assert sc.turning() == TurningAbility(math.radians(3.0), 20.0)
    assert sc.lookahead_oa == derive(4.0, sc.turning()).lookahead_oa_m
    default = parse_scenario(_own(speed_mps=4.0))
    assert default.turning() == TurningAbility(*course_turning(4.0))
    # a claim of much faster turns than the model makes gives a look-ahead below the model's
    # turning radius: refused (a helper's {90 deg/s, 0 s} went 69 m inside R_s before)
    fast = {"max_yaw_rate_deg_s": 90.0, "lag_s": 0.0}
    with pytest.raises(ScenarioError, match=r"lookahead_oa_m = 5\.09\d* m .* turning_ability"):
        parse_scenario(_own(speed_mps=4.0, turning_ability=fast))
    for bad, field in (
        ({"max_yaw_rate_deg_s": 5e-324, "lag_s": 7.9}, "max_yaw_rate_deg_s"),  # was 1/0
        ({"max_yaw_rate_deg_s": 0.0, "lag_s": 5.0}, "max_yaw_rate_deg_s"),
        ({"max_yaw_rate_deg_s": 5.0, "lag_s": -1.0}, "lag_s"),
        ({"max_yaw_rate_deg_s": 5.0}, "lag_s"),
        ({"max_yaw_rate_deg_s": 5.0, "lag_s": 5.0, "rate": 1.0}, "rate"),
    ):
        with pytest.raises(ScenarioError, match=field):
            parse_scenario(_own(turning_ability=bad))
