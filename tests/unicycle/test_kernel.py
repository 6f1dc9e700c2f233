"""Algorithm 4 (engaged / active logic), Algorithm 5 (cost function) and the spatial index."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.core.tangent_cone import in_tangent_cone
from setbased.mobile.algorithms import GuidanceParams, minimize_cost
from setbased.mobile.avoidance import ObstacleState
from setbased.platforms.unicycle import GTERNAL, integrate, si_to_uni
from setbased.unicycle.kernel import (
    PATH_FOLLOWING,
    avoidance_heading,
    in_tangent_cone_lower,
    neighbour_pairs,
)
from setbased.unicycle.presets import PAPER_PARAMS
from tests.unicycle.helpers import poses_of, straight_controller

P = PAPER_PARAMS  # R_s = 0.08, R_m = 0.22, u = 0.08, Delta = 0.10, k1 = 0.03, k2 = 1.0


def test_engaged_obstacle_on_the_path_activates_avoidance():
    # agent 2 drives east straight at agent 1, 0.15 m ahead (inside R_m)
    ctrl = straight_controller([((0.15, 0.0), (0.15, 1.0)), ((0.0, 0.0), (1.0, 0.0))])
    out = ctrl.step(poses_of([(0.15, 0.0, math.pi / 2), (0.0, 0.0, 0.0)]))
    assert out.n_engaged.tolist() == [0, 1]
    assert out.active.tolist() == [PATH_FOLLOWING, 0]


def test_engaged_obstacle_behind_keeps_path_following():
    # the obstacle is inside R_m but path following increases the distance (tangent cone)
    ctrl = straight_controller([((-0.15, 0.0), (-0.15, 1.0)), ((0.0, 0.0), (1.0, 0.0))])
    out = ctrl.step(poses_of([(-0.15, 0.0, math.pi / 2), (0.0, 0.0, 0.0)]))
    assert out.n_engaged.tolist() == [0, 1]
    assert out.active.tolist() == [PATH_FOLLOWING, PATH_FOLLOWING]


def test_obstacle_outside_mode_radius_is_not_engaged():
    ctrl = straight_controller([((0.3, 0.0), (0.3, 1.0)), ((0.0, 0.0), (1.0, 0.0))])
    out = ctrl.step(poses_of([(0.3, 0.0, math.pi / 2), (0.0, 0.0, 0.0)]))
    assert out.n_engaged.tolist() == [0, 0]
    assert out.active.tolist() == [PATH_FOLLOWING, PATH_FOLLOWING]


def test_priority_the_first_agent_ignores_lower_ones():
    # agent 1 drives straight at agent 2: agent 1 has right of way and never engages
    ctrl = straight_controller([((0.0, 0.0), (1.0, 0.0)), ((0.15, 0.0), (0.15, 1.0))])
    out = ctrl.step(poses_of([(0.0, 0.0, 0.0), (0.15, 0.0, math.pi / 2)]))
    assert out.n_engaged.tolist() == [0, 1]
    assert out.active[0] == PATH_FOLLOWING
    np.testing.assert_allclose(out.dxi[:, 0], [P.speed_mps, 0.0], atol=1e-15)


def test_three_agents_only_higher_priority_obstacles_count():
    lines = [((0.1, 0.0), (0.1, 1.0)), ((0.0, 0.12), (1.0, 0.12)), ((0.0, -0.1), (1.0, -0.1))]
    ctrl = straight_controller(lines)
    out = ctrl.step(poses_of([(0.1, 0.0, math.pi / 2), (0.0, 0.12, 0.0), (0.0, -0.1, 0.0)]))
    assert out.n_engaged.tolist() == [0, 1, 2]
    assert out.active[0] == PATH_FOLLOWING
    assert out.active[2] in (0, 1)


def test_lambda_is_kept_while_the_active_obstacle_stays():
    ctrl = straight_controller([((0.15, 0.0), (0.15, 1.0)), ((0.0, 0.0), (1.0, 0.0))])
    pose = poses_of([(0.15, 0.0, math.pi / 2), (0.0, 0.0, 0.0)])
    first = ctrl.step(pose)
    lam = first.lam[1]
    # flip the heading so that the cost now prefers the other direction: lambda must stay
    pose2 = poses_of([(0.15, 0.0, math.pi / 2), (0.0, 0.0, -first.psi_des[1])])
    second = ctrl.step(pose2)
    assert second.active[1] == 0
    assert second.lam[1] == lam


def test_cost_function_worked_example():
    # agent 3 at the origin heading east; agents 1 and 2 stationary, both engaged, both ahead
    x, y, psi = 0.0, 0.0, 0.0
    obs = [(0.12, 0.06), (0.10, -0.09)]
    ctrl = straight_controller(
        [((0.12, 0.06), (0.12, 1.0)), ((0.10, -0.09), (0.10, -1.0)), ((0.0, 0.0), (1.0, 0.0))]
    )
    out = ctrl.step(poses_of([(*obs[0], math.pi / 2), (*obs[1], -math.pi / 2), (x, y, psi)]))
    # by hand: psi_oa = phi + lam (pi/2 - atan(e / Delta)) with k = 0 (stationary)
    costs = {}
    for j, (xo, yo) in enumerate(obs):
        phi = math.atan2(y - yo, x - xo)
        e = P.safe_radius_m - math.hypot(x - xo, y - yo)
        for lam in (-1, 1):
            psi_oa = phi + lam * (math.pi / 2 - math.atan(e / P.lookahead_m))
            turn = abs(math.remainder(psi - psi_oa, 2 * math.pi))
            other = obs[1 - j]
            phi_o = math.atan2(y - other[1], x - other[0])
            rate = P.speed_mps * math.cos(phi_o - psi_oa)
            costs[(j, lam)] = P.k1 * turn - P.k2 * rate
    best = min(costs, key=costs.__getitem__)
    assert out.active[2] == best[0]
    assert out.lam[2] == best[1]
    # and the scalar Algorithm 5 of setbased.mobile agrees
    obstacles = [
        ObstacleState(xo, yo, 0.0, 0.0, P.safe_radius_m, P.mode_radius_m) for xo, yo in obs
    ]
    params = GuidanceParams(lookahead_oa_m=P.lookahead_m, surge_des_mps=P.speed_mps)
    assert (
        minimize_cost(
            x_m=x,
            y_m=y,
            psi_rad=psi,
            sway_mps=0.0,
            obstacles=obstacles,
            engaged=[0, 1],
            params=params,
        )
        == best
    )


def _pass_side(obstacle_start, obstacle_end):
    """Roll agent 1 (crossing) and agent 2 (east-bound, avoiding) forward; return agent 2's
    signed lateral offset from agent 1 along agent 1's course when agent 2 crosses agent 1's
    track (< 0: agent 2 passed behind agent 1)."""
    ctrl = straight_controller(
        [(obstacle_start, obstacle_end), ((0.0, 0.0), (1.0, 0.0))], planned=True
    )
    course = math.atan2(obstacle_end[1] - obstacle_start[1], obstacle_end[0] - obstacle_start[0])
    poses = poses_of([(*obstacle_start, course), (0.0, 0.0, 0.0)])
    first = None
    for _ in range(400):
        out = ctrl.step(poses)
        if first is None:
            first = out
        poses = integrate(poses, si_to_uni(out.dxi, poses, angular_velocity_limit=3.0), GTERNAL)
        if poses[0, 1] >= poses[0, 0]:  # agent 2 has crossed agent 1's (vertical) track
            rel = poses[:2, 1] - poses[:2, 0]
            return first, float(rel[0] * math.cos(course) + rel[1] * math.sin(course))
    raise AssertionError("agent 2 never crossed agent 1's track")


@pytest.mark.parametrize("north", [True, False])
def test_single_moving_obstacle_goes_behind_it(north):
    # agent 1 crosses agent 2's path just ahead of it (northward from the south-east, or
    # southward from the north-east); Algorithm 5 lines 2-9: go behind it. Here
    # phi = atan2(y - y_o, x - x_o) and omega = wrap(phi - beta_o): northward, phi = 157 deg,
    # beta_o = 90 deg, omega = +67 deg > 0 so lambda = +1; southward the signs flip.
    y0 = -0.05 if north else 0.05
    end = (0.12, 1.0) if north else (0.12, -1.0)
    first, along = _pass_side((0.12, y0), end)
    assert first.active[1] == 0
    assert first.lam[1] == (1.0 if north else -1.0)
    # the heading it chose turns towards agent 1's tail: south when agent 1 heads north
    assert (math.sin(first.psi_des[1]) < 0.0) == north
    assert along < 0.0  # agent 2 crossed agent 1's track behind it, not in front


@given(
    st.floats(0.0, 0.5),
    st.floats(-0.2, 0.2),
    st.sampled_from([0.0, 0.22, 0.3]),
)
def test_vectorised_tangent_cone_is_algorithm_1(sigma, rate, lower):
    got = bool(in_tangent_cone_lower(np.array([sigma]), np.array([rate]), lower)[0])
    assert got == in_tangent_cone(sigma, rate, lower, math.inf)


def test_avoidance_heading_stationary_on_the_circle_is_tangent():
    psi = avoidance_heading(
        np.array([0.3]), np.array([P.safe_radius_m]), np.zeros(1), np.array([1.0]), P
    )
    assert psi[0] == pytest.approx(0.3 + math.pi / 2)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 200), st.integers(2, 120), st.floats(0.05, 0.6))
def test_neighbour_pairs_match_brute_force(seed, n, radius):
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)
    i, j, d = neighbour_pairs(x, y, radius)
    dist = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    want = [(a, b) for a in range(n) for b in range(a) if dist[a, b] <= radius]
    assert list(zip(i.tolist(), j.tolist())) == want
    np.testing.assert_allclose(d, [dist[a, b] for a, b in want])
