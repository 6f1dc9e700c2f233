"""The crowd extension (beyond the paper): speed as a set-based degree of freedom, yielding,
arrival at the goal; the random crowd generators; regressions from issue 10's failure classes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.mobile.paths import StraightPath
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.scenarios.unicycle import ControllerOverrides
from setbased.sim.unicycle import robotarium_verdict, simulate_setup
from setbased.unicycle.crowds import (
    MIN_START_SEPARATION_M,
    PATH_INSET_M,
    dense_open_crowd,
    random_arena_crowd,
)
from setbased.unicycle.kernel import (
    SAFETY_BAND_M,
    STALL_STEPS,
    FleetKernel,
    crowd_speed_factors,
    neighbour_pairs,
)
from setbased.unicycle.presets import PRESETS
from setbased.unicycle.reference import ReferenceController
from setbased.unicycle.setup import build, path_arrays


def _arena(seed: int, n: int, preset: str, velocities: str, *, crowd: bool = True):
    scenario, params = random_arena_crowd(
        np.random.default_rng(seed),
        n_agents=n,
        preset=preset,
        velocities=velocities,
        crowd=crowd,
    )
    return build(scenario), params


@pytest.mark.parametrize("velocities", ["planned", "measured"])
def test_kernel_equals_reference_step_for_step_in_crowds(velocities):
    setup, _ = _arena(9, 12, "gternal", velocities)
    p = setup.params
    assert p.crowd
    fast = FleetKernel(setup.path_arrays, p, setup.theta0)
    slow = ReferenceController(setup.paths, p, setup.theta0)
    poses = setup.poses0
    braked = flips = reverse = yielded = 0
    for _ in range(900):
        a, b = fast.step(poses), slow.step(poses)
        np.testing.assert_allclose(a.dxi, b.dxi, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.active, b.active)
        np.testing.assert_array_equal(a.n_engaged, b.n_engaged)
        np.testing.assert_array_equal(a.arrived, b.arrived)
        np.testing.assert_allclose(a.speed_factor, b.speed_factor, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(fast.stall, np.array(slow.stall))
        braked += int(np.count_nonzero((a.speed_factor < 1.0) & ~a.arrived))
        flips += int(np.count_nonzero((fast.stall % STALL_STEPS == 0) & (fast.stall > 0)))
        reverse += int(np.count_nonzero(a.active > np.arange(a.active.size)))
        yielded += int(np.count_nonzero((fast.stall > STALL_STEPS) & ~a.arrived))
        cmd = si_to_uni(a.dxi, poses, angular_velocity_limit=setup.angular_velocity_limit)
        poses = integrate(poses, cmd, setup.preset.robot)
    assert braked > 100  # the speed task acted
    assert flips > 0  # stalls were reached
    assert reverse > 0  # higher-priority agents avoided stalled or parked lower ones
    assert yielded > 0  # yields (escape headings) were held


def test_kernel_equals_reference_through_watchdog_and_release():
    """Seed 31 (measured velocities): the progress watchdog stalls an agent that chatters at
    R_m and the agent parked on its path is released; kernel and reference agree throughout."""
    setup, _ = _arena(31, 11, "gternal", "measured")
    p = setup.params
    fast = FleetKernel(setup.path_arrays, p, setup.theta0)
    slow = ReferenceController(setup.paths, p, setup.theta0)
    poses = setup.poses0
    watchdog = released = 0
    for _ in range(1250):
        stall_before = fast.stall.copy()
        a, b = fast.step(poses), slow.step(poses)
        np.testing.assert_allclose(a.dxi, b.dxi, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.active, b.active)
        np.testing.assert_array_equal(a.arrived, b.arrived)
        np.testing.assert_array_equal(fast.stall, np.array(slow.stall))
        np.testing.assert_array_equal(fast.idle, np.array(slow.idle))
        np.testing.assert_array_equal(fast.released, np.array(slow.released))
        np.testing.assert_array_equal(fast.pusher, np.array(slow.pusher))
        # a watchdog stall: the stall count of an agent not released jumped into the yield
        jumped = (stall_before < STALL_STEPS - 1) & (fast.stall >= STALL_STEPS)
        watchdog += int(np.count_nonzero(jumped & ~fast.released))
        released += int(np.count_nonzero(fast.released))
        cmd = si_to_uni(a.dxi, poses, angular_velocity_limit=setup.angular_velocity_limit)
        poses = integrate(poses, cmd, setup.preset.robot)
    assert watchdog > 0
    assert released > 0


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 30), st.booleans())
def test_one_step_keeps_every_pair_and_wall(seed, n, parked):
    """The discrete guarantee: from poses outside R_lo, one filtered Euler step stays outside,
    for any headings and desired headings (both presets)."""
    rng = np.random.default_rng(seed)
    preset = PRESETS["gternal" if seed % 2 else "paper"]
    p = replace(preset.params, crowd=True, arena_m=(-1.6, 1.6, -1.0, 1.0))
    lo = p.safe_radius_m + SAFETY_BAND_M
    xy = rng.uniform(-0.25 * n**0.5, 0.25 * n**0.5, (2, n))
    # push pairs to just outside R_lo: the hard case
    i, j, d = neighbour_pairs(xy[0], xy[1], lo)
    if i.size:
        xy[:, i] = xy[:, j] + (xy[:, i] - xy[:, j]) / np.maximum(d, 1e-9) * (lo + 1e-4)
    i, j, d = neighbour_pairs(xy[0], xy[1], lo)
    keep = np.ones(n, dtype=bool)
    keep[i] = False  # drop any still too close
    xy = np.clip(xy[:, keep], -1.5, 0.9)
    i, j, d = neighbour_pairs(xy[0], xy[1], lo)
    if i.size:
        return
    m = xy.shape[1]
    poses = np.vstack((xy, rng.uniform(-math.pi, math.pi, m)))
    psi = poses[2] + rng.normal(0.0, 1.0, m)
    stopped = rng.uniform(size=m) < (0.3 if parked else 0.0)
    fi, fj, fd = neighbour_pairs(poses[0], poses[1], p.mode_radius_m)
    factor = crowd_speed_factors(poses, psi, stopped, fi, fj, fd, p)
    speed = np.where(stopped, 0.0, p.speed_mps * factor)
    dxi = speed * np.stack((np.cos(psi), np.sin(psi)))
    after = integrate(poses, si_to_uni(dxi, poses, angular_velocity_limit=10.0), preset.robot)
    _, _, d_after = neighbour_pairs(after[0], after[1], lo + 0.05)
    assert np.all(d_after >= p.safe_radius_m)
    x0, x1, y0, y1 = p.arena_m
    m = p.wall_margin_m
    for before, now, bound in (
        (poses[0] - x0, after[0] - x0, m),
        (x1 - poses[0], x1 - after[0], m),
        (poses[1] - y0, after[1] - y0, m),
        (y1 - poses[1], y1 - after[1], m),
    ):
        inside = before >= bound + SAFETY_BAND_M
        assert np.all(now[inside] >= bound)


@pytest.mark.parametrize(
    ("seed", "n", "velocities", "before"),
    [
        (17, 8, "planned", "safe_set_violations"),  # 164 steps inside R_s with the paper's method
        (7, 9, "measured", "boundary_steps"),  # 666 robot-steps outside the arena before
    ],
)
def test_regressions_from_the_issue(seed, n, velocities, before):
    paper, _ = _arena(seed, n, "gternal", velocities, crowd=False)
    crowd, params = _arena(seed, n, "gternal", velocities)
    old = simulate_setup(paper, stop_when_arrived=True)
    old_verdict = robotarium_verdict(old)
    failed = {
        "safe_set_violations": int(np.count_nonzero(old.min_pair_distance_m < 0.2)),
        "boundary_steps": old_verdict.boundary_steps,
    }
    assert failed[before] > 0  # the failure class is reproduced with the paper's method
    new = simulate_setup(crowd, stop_when_arrived=True)
    verdict = robotarium_verdict(new)
    assert new.min_pair_distance_m.min() >= crowd.params.safe_radius_m
    assert verdict.accepted
    assert verdict.actuator_warnings == 0
    assert new.arrived[-1].all()
    assert new.t_s[-1] <= params["time_limit_s"]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 12), st.sampled_from(["paper", "gternal"]))
def test_arena_crowd_generator(seed, n, preset):
    a, pa = random_arena_crowd(np.random.default_rng(seed), n_agents=n, preset=preset)
    b, pb = random_arena_crowd(np.random.default_rng(seed), n_agents=n, preset=preset)
    assert a == b
    assert pa == pb  # seeded: identical
    setup = build(a)
    assert setup.n_agents == n
    assert setup.params.crowd
    for k, path in enumerate(setup.paths):
        pts = path.points(np.linspace(path.theta_start, path.theta_end, 200))
        assert np.all(np.abs(pts[:, 0]) <= 1.6 - PATH_INSET_M + 1e-9), k
        assert np.all(np.abs(pts[:, 1]) <= 1.0 - PATH_INSET_M + 1e-9), k
    ends = np.array([p.point_xy(p.theta_end) for p in setup.paths]).T
    for pts in (setup.poses0[:2], ends):
        _, _, d = neighbour_pairs(pts[0], pts[1], MIN_START_SEPARATION_M)
        assert np.all(d >= MIN_START_SEPARATION_M - 1e-9)
    assert all(isinstance(v, (int, float, str)) for v in pa.values())


def test_generator_refuses_bad_sizes():
    from setbased.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="n_agents"):
        random_arena_crowd(np.random.default_rng(0), n_agents=13)
    with pytest.raises(InvalidParameterError, match="n_agents"):
        dense_open_crowd(np.random.default_rng(0), n_agents=0)


def test_dense_open_crowd_generator_is_safe_for_a_while():
    scenario, params = dense_open_crowd(np.random.default_rng(3), n_agents=150, duration_s=8.0)
    setup = build(scenario)
    assert not setup.robotarium
    assert params["n_agents"] == 150
    result = simulate_setup(setup)
    assert result.min_pair_distance_m.min() >= setup.params.safe_radius_m
    assert np.count_nonzero(result.speed_factor < 1.0) > 100  # crowded: the speed task acted
    off = scenario.model_copy(update={"controller": ControllerOverrides(crowd=False)})
    paper = simulate_setup(build(off))
    assert paper.min_pair_distance_m.min() < setup.params.safe_radius_m  # the paper's fails


def test_dense_comparison_reports_both_on_the_same_crowd():
    from setbased.bench.unicycle import dense_crowd

    out = dense_crowd(300, steps=60)
    assert out["violation_steps"] == 0
    assert out["min_pair_distance_m"] >= out["safe_radius_m"]
    assert out["min_pair_distance_m"] < out["safe_radius_m"] + 0.01  # pairs were pressed
    assert out["peer"] is not None  # pyrvo is a development dependency
    assert out["peer_min_pair_distance_m"] < 1.0


def test_fleet_controller_keeps_wheels_legal_with_the_extension():
    from setbased.contract import FleetObservation
    from setbased.platforms.unicycle import wheel_speeds
    from setbased.unicycle.controller import FleetController

    scenario, _ = random_arena_crowd(np.random.default_rng(4), n_agents=10, preset="paper")
    setup = build(scenario)
    robot = setup.preset.robot
    rng = np.random.default_rng(0)
    scaled = 0
    for crowd in (True, False):
        ctrl = FleetController(
            setup.path_arrays,
            replace(setup.params, crowd=crowd),
            setup.theta0,
            angular_velocity_limit_radps=setup.angular_velocity_limit,
            robot=robot,
        )
        for _ in range(40):
            poses = setup.poses0.T.copy()
            poses[:, 2] += rng.uniform(-math.pi, math.pi, setup.n_agents)
            command, record = ctrl.step(FleetObservation(t_s=0.0, poses=poses))
            uni = np.stack((command.v_mps, command.omega_radps))
            wheels = wheel_speeds(uni, robot)
            fastest = np.maximum(np.abs(wheels.left), np.abs(wheels.right))
            raw = si_to_uni(
                record.dxi_mps, poses.T, angular_velocity_limit=setup.angular_velocity_limit
            )
            if crowd:
                assert np.all(fastest <= robot.max_wheel_speed_radps)
                # the same arc: (v, omega) scaled together
                np.testing.assert_allclose(uni[0] * raw[1], uni[1] * raw[0], atol=1e-14)
                scaled += int(np.count_nonzero(np.abs(uni[1]) < np.abs(raw[1]) - 1e-12))
            else:
                np.testing.assert_array_equal(uni, raw)
    assert scaled > 20  # the paper preset's pi/2 turn limit would saturate the GRITSBot wheels


@pytest.mark.parametrize("crowd", [False, True])
def test_arrival_within_the_radius_just_short_of_the_path_end(crowd):
    """Crowd extension: an agent within ARRIVAL_RADIUS_M of its end point arrives although its
    projection is still a little short of the end (it was stuck 1 cm from its goal behind a
    neighbour); the paper's agents arrive only at the end of the path."""
    line = (StraightPath((0.0, 0.0), (1.0, 0.0)),)
    p = replace(PRESETS["gternal"].params, crowd=crowd, arena_m=(-1.6, 1.6, -1.0, 1.0))
    pose = np.array([[1.0 - 0.01], [0.005], [0.0]])  # 1 cm short of the end, 5 mm off
    kernel = FleetKernel(path_arrays(line), p, np.zeros(1))
    assert bool(kernel.step(pose).arrived[0]) is crowd
    reference = ReferenceController(line, p, np.zeros(1))
    assert bool(reference.step(pose).arrived[0]) is crowd


def _arrive_safely(setup, params) -> None:
    """Every agent arrives within the stated limit, no pair inside R_s, and the Robotarium
    judgement accepts the run without actuator warnings."""
    result = simulate_setup(setup, stop_when_arrived=True)
    assert result.arrived[-1].all()
    assert result.t_s[-1] <= params["time_limit_s"]
    assert result.min_pair_distance_m.min() >= setup.params.safe_radius_m
    verdict = robotarium_verdict(result)
    assert verdict.accepted
    assert verdict.actuator_warnings == 0


@pytest.mark.parametrize(
    ("seed", "n", "velocities"),
    [
        (5, 7, "planned"),  # four agents deadlocked at zero slack mid-arena (a stall lasted
        # one step)
        (85, 10, "planned"),  # an agent 1 cm from its goal, projection 5 mm short of the end
        (31, 11, "measured"),  # an agent chattering at R_m against an agent parked on its path
        (285, 12, "planned"),  # an agent by a wall blocked by a parked agent of higher priority
    ],
)
def test_liveness_regressions(seed, n, velocities):
    """GTernal crowds in which agents did not arrive before yields were held, backed away and
    arrival was judged by the distance to the goal (seeds 5, 85), and before the progress
    watchdog and the release of parked agents (seeds 31, 285; docs/unicycle.md, rules 2, 4
    and 5)."""
    setup, params = _arena(seed, n, "gternal", velocities)
    _arrive_safely(setup, params)


#: The campaign of docs/campaigns/arena-crowds (``arena-crowds.toml``), restated so that the
#: regression below keeps its crowd if the built-in file changes.
_ARENA_CAMPAIGN = {
    "name": "arena-crowds",
    "family": "unicycle-arena",
    "seed": 2026,
    "count": 300,
    "controllers": ["setbased"],
    "parameters": {
        "agents": {"min": 2, "max": 12},
        "preset": ["paper", "gternal"],
        "velocities": ["planned", "measured"],
        "paths": ["straight", "sine"],
        "crowd": True,
    },
}


def _campaign_run_24():
    """Run 24 of the arena campaign: 11 GTernal agents on sine paths, planned velocities.
    Agent 4 parks 2.8 cm from agent 11's start, the start of agent 11's path, whose course
    is almost opposite to agent 4's."""
    from setbased.campaign import parse_campaign
    from setbased.campaign.execute import scenario_for

    scenario, params = scenario_for(parse_campaign(_ARENA_CAMPAIGN), 24)
    assert (params["agents"], params["preset"], params["velocities"]) == (11, "gternal", "planned")
    setup = build(scenario)
    goals = np.stack(setup.path_arrays.points(setup.path_arrays.theta_end)[:2])
    assert math.dist(goals[:, 3], setup.poses0[:2, 10]) < 0.03
    return setup, params


def test_released_agent_waits_for_its_goal_to_clear():
    """Campaign run 24: agent 11, stalled behind agent 4 parked at agent 11's path start,
    released it; agent 4 yielded along agent 11's path and, returning to its goal as soon as
    its yield ended, drove agent 11 back into the corner every time (one robot short at the
    134 s limit). Now the released agent waits where its yield ended while a moving agent is
    near its goal: everyone arrives within the limit, safely."""
    setup, params = _campaign_run_24()
    _arrive_safely(setup, params)


def test_kernel_equals_reference_through_a_wait():
    """Campaign run 24 through the release of agent 4 and its wait (steps 1360-1640): kernel
    and reference agree step for step, and the waiting agent stands still."""
    setup, _ = _campaign_run_24()
    p = setup.params
    fast = FleetKernel(setup.path_arrays, p, setup.theta0)
    slow = ReferenceController(setup.paths, p, setup.theta0)
    poses = setup.poses0
    waited = 0
    for _ in range(1700):
        before = fast.waiting.copy()
        a, b = fast.step(poses), slow.step(poses)
        np.testing.assert_allclose(a.dxi, b.dxi, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.active, b.active)
        np.testing.assert_array_equal(a.arrived, b.arrived)
        np.testing.assert_allclose(a.speed_factor, b.speed_factor, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(fast.stall, np.array(slow.stall))
        np.testing.assert_array_equal(fast.released, np.array(slow.released))
        np.testing.assert_array_equal(fast.waiting, np.array(slow.waiting))
        assert not np.any(fast.waiting & (fast.released | a.arrived))
        # waiting before and after the step: it waited throughout the step
        np.testing.assert_array_equal(a.dxi[:, before & fast.waiting], 0.0)
        waited += int(np.count_nonzero(fast.waiting))
        cmd = si_to_uni(a.dxi, poses, angular_velocity_limit=setup.angular_velocity_limit)
        poses = integrate(poses, cmd, setup.preset.robot)
    assert waited > 100  # agent 4 waited (146 steps) for agent 11 to clear its goal
