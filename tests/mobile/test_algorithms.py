import itertools
import math

import pytest

from setbased.errors import InvalidParameterError
from setbased.mobile import (
    GuidanceMemory,
    GuidanceParams,
    Mode,
    ObstacleState,
    Situation,
    algorithm3,
    algorithm4,
    avoidance_heading,
    enclosing_obstacle,
    merge_engaged,
    minimize_cost,
)

from . import kin

P = GuidanceParams(
    lookahead_oa_m=100.0, surge_des_mps=4.0, classifier="omega", single_rule="colregs"
)


def _alg3(x, y, psi, psi_pf, obs, mem):
    return algorithm3(
        x_m=x,
        y_m=y,
        psi_rad=psi,
        psi_pf_rad=psi_pf,
        sway_mps=0.0,
        obstacle=obs,
        memory=mem,
        params=P,
    )


def test_outside_mode_radius_is_path_following():
    obs = ObstacleState(0.0, 2000.0, 0.0, -1.0, 400.0, 800.0)
    out = _alg3(0.0, 0.0, math.pi / 2, math.pi / 2, obs, GuidanceMemory())
    assert out.mode is Mode.PATH_FOLLOWING
    assert out.active == -1
    assert out.psi_des_rad == math.pi / 2
    assert out.sigma_rate_mps[0] == pytest.approx(-5.0)  # 4 m/s towards + 1 m/s closing


def test_head_on_switches_with_lambda_minus_one_and_latches():
    obs = ObstacleState(0.0, 790.0, 0.0, -1.0, 400.0, 800.0)
    out = _alg3(0.0, 0.0, math.pi / 2, math.pi / 2, obs, GuidanceMemory())
    assert out.mode is Mode.OBSTACLE_AVOIDANCE
    assert out.lam == -1
    assert out.situation is Situation.HEAD_ON
    assert out.memory == GuidanceMemory(Mode.OBSTACLE_AVOIDANCE, -1, 0, Situation.HEAD_ON)


def test_lambda_is_latched_until_path_following_returns():
    island = ObstacleState(30.0, 1100.0, 0.0, 0.0, 750.0, 1150.0)
    out = _alg3(0.0, 0.0, math.pi / 2, math.pi / 2, island, GuidanceMemory())
    assert out.lam == -1
    # heading now far to port: a fresh choice would be +1, the latched lambda stays -1
    fresh = _alg3(0.0, 0.0, 0.2, math.pi / 2, island, GuidanceMemory())
    assert fresh.lam == 1
    again = _alg3(0.0, 0.0, 0.2, math.pi / 2, island, out.memory)
    assert again.lam == -1
    assert again.mode is Mode.OBSTACLE_AVOIDANCE
    # back in path following, the next entry chooses anew
    free = _alg3(0.0, 5000.0, math.pi / 2, math.pi / 2, island, again.memory)
    assert free.mode is Mode.PATH_FOLLOWING
    assert free.memory.last_mode is Mode.PATH_FOLLOWING
    assert _alg3(0.0, 0.0, 0.2, math.pi / 2, island, free.memory).lam == 1


def test_island_picks_the_less_sharp_turn():
    # path slightly south of the island centre: counter-clockwise (lambda = -1) is gentler
    island = ObstacleState(30.0, 1100.0, 0.0, 0.0, 750.0, 1150.0)
    out = _alg3(0.0, 0.0, math.pi / 2, math.pi / 2, island, GuidanceMemory())
    assert out.mode is Mode.OBSTACLE_AVOIDANCE
    assert out.situation is Situation.STATIONARY
    assert out.lam == -1
    north = ObstacleState(-30.0, 1100.0, 0.0, 0.0, 750.0, 1150.0)
    assert _alg3(0.0, 0.0, math.pi / 2, math.pi / 2, north, GuidanceMemory()).lam == 1


def test_leaves_avoidance_when_path_following_opens_the_distance():
    island = ObstacleState(0.0, 0.0, 0.0, 0.0, 750.0, 1150.0)
    mem = GuidanceMemory(Mode.OBSTACLE_AVOIDANCE, -1, 0, Situation.STATIONARY)
    out = _alg3(-200.0, 740.0, math.pi / 2, math.pi / 2, island, mem)  # east of it, eastbound
    assert out.mode is Mode.PATH_FOLLOWING


def test_algorithm4_single_obstacle_equals_algorithm3():
    obs = ObstacleState(100.0, 700.0, 0.5, -0.8, 400.0, 800.0)
    mem = GuidanceMemory()
    for k in range(50):
        x, y, psi = 10.0 * k, 8.0 * k, 1.2 + 0.01 * k
        a3 = _alg3(x, y, psi, 1.4, obs, mem)
        a4 = algorithm4(
            x_m=x,
            y_m=y,
            psi_rad=psi,
            psi_pf_rad=1.4,
            sway_mps=0.0,
            obstacles=[obs],
            memory=mem,
            params=P,
        )
        assert a3 == a4
        mem = a3.memory


def test_algorithm4_equals_algorithm3_through_switches_and_the_latch():
    """Closed loop past two islands (in, out, in, out) with a heading upset mid-avoidance."""
    islands = [
        ObstacleState(30.0, 800.0, 0.0, 0.0, 150.0, 300.0),
        ObstacleState(-30.0, 2200.0, 0.0, 0.0, 150.0, 300.0),
    ]
    x, y, psi = 0.0, 0.0, math.pi / 2
    mem3 = mem4 = GuidanceMemory()
    modes, latched_steps, upset_done = [], 0, False
    for _ in range(1800):
        obs = islands[0] if y < 1500.0 else islands[1]
        psi_pf = math.pi / 2 + math.atan(x / 150.0)  # LOS (28) for the path x = 0
        a3 = _alg3(x, y, psi, psi_pf, obs, mem3)
        a4 = algorithm4(
            x_m=x,
            y_m=y,
            psi_rad=psi,
            psi_pf_rad=psi_pf,
            sway_mps=0.0,
            obstacles=[obs],
            memory=mem4,
            params=P,
        )
        assert a3 == a4
        if a3.mode is Mode.OBSTACLE_AVOIDANCE and mem3.last_mode is Mode.OBSTACLE_AVOIDANCE:
            assert a3.lam == mem3.lam  # latched while avoiding
            fresh = _alg3(x, y, psi, psi_pf, obs, GuidanceMemory())
            latched_steps += fresh.lam != a3.lam
        modes.append(int(a3.mode))
        mem3, mem4 = a3.memory, a4.memory
        x, y, psi = kin.step(x, y, psi, a3.psi_des_rad, u=4.0, dt=1.0, t_psi=5.0, r_max=0.1)
        if not upset_done and a3.mode is Mode.OBSTACLE_AVOIDANCE and y > 800.0:
            psi, upset_done = psi + 2.0, True  # a fresh choice would now turn the other way
    switches = [b - a for a, b in itertools.pairwise(modes) if b != a]
    assert switches == [1, -1, 1, -1]
    assert latched_steps > 0  # the latch, not a fresh choice, decided those steps


def test_algorithm5_single_moving_obstacle_passes_behind():
    # obstacle heading north at the origin; robot to its east (omega = +90 deg)
    obs = ObstacleState(0.0, 0.0, 1.0, 0.0, 0.08, 0.22)
    params = GuidanceParams(lookahead_oa_m=0.1, surge_des_mps=0.08)
    assert minimize_cost(
        x_m=0.0, y_m=0.2, psi_rad=math.pi, sway_mps=0.0, obstacles=[obs], engaged=[0], params=params
    ) == (0, 1)  # clockwise: via the south
    assert minimize_cost(
        x_m=0.0, y_m=-0.2, psi_rad=0.0, sway_mps=0.0, obstacles=[obs], engaged=[0], params=params
    ) == (0, -1)


def test_algorithm5_worked_example_two_stationary_obstacles():
    # robot at the origin heading +x (Robotarium numbers: k1 = 0.03, k2 = 1, u = 0.08 m/s)
    params = GuidanceParams(lookahead_oa_m=0.1, surge_des_mps=0.08, k1=0.03, k2=1.0)
    a = ObstacleState(0.15, 0.05, 0.0, 0.0, 0.08, 0.22)  # ahead, slightly left (+y)
    b = ObstacleState(0.0, 0.2, 0.0, 0.0, 0.08, 0.22)  # beside, on the +y side
    obs = [a, b]
    active, lam = minimize_cost(
        x_m=0.0, y_m=0.0, psi_rad=0.0, sway_mps=0.0, obstacles=obs, engaged=[0, 1], params=params
    )
    # hand computation of line 15 for the four options
    costs = {}
    for j, other in ((0, 1), (1, 0)):
        oj, oi = obs[j], obs[other]
        phi_j = math.atan2(-oj.y_m, -oj.x_m)
        e_j = oj.safe_radius_m - math.hypot(oj.x_m, oj.y_m)
        phi_i = math.atan2(-oi.y_m, -oi.x_m)
        for lam_ in (-1, 1):
            psi = avoidance_heading(phi_j, e_j, 0.0, lam_, lookahead_m=0.1, beta_des_rad=0.0)
            turn = abs(math.remainder(psi, 2 * math.pi))
            costs[(j, lam_)] = 0.03 * turn - 0.08 * math.cos(phi_i - psi)
    assert (active, lam) == min(costs, key=costs.get)
    assert (active, lam) == (0, 1)  # around a on its -y side, away from b


def test_merge_encloses_members_and_reports_groups():
    a = ObstacleState(0.0, -150.0, 0.0, 0.0, 100.0, 250.0)
    b = ObstacleState(0.0, 150.0, 0.0, 0.0, 100.0, 250.0)
    far = ObstacleState(5000.0, 0.0, 0.0, 0.0, 100.0, 250.0)
    v = enclosing_obstacle([a, b])
    assert v.safe_radius_m == pytest.approx(250.0, rel=0.02)
    assert v.mode_radius_m - v.safe_radius_m == pytest.approx(150.0)
    merged = merge_engaged(-100.0, 0.0, [a, b, far])
    assert merged.members == ((2,), (0, 1))
    assert merged.obstacles[1].safe_radius_m == pytest.approx(v.safe_radius_m)
    assert merge_engaged(-1000.0, 0.0, [a, b, far]).members == ((0,), (1,), (2,))


def test_params_validated():
    with pytest.raises(InvalidParameterError, match="colregs_classifier"):
        GuidanceParams(lookahead_oa_m=1.0, surge_des_mps=1.0, classifier="nope")
    with pytest.raises(InvalidParameterError, match="lookahead_oa_m"):
        GuidanceParams(lookahead_oa_m=0.0, surge_des_mps=1.0)
    with pytest.raises(InvalidParameterError, match="single_rule"):
        GuidanceParams(lookahead_oa_m=1.0, surge_des_mps=1.0, single_rule="x")
