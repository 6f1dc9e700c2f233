"""The vectorised step agrees with the per-agent reference (scalar Algorithm 4 of mobile/)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.mobile.paths import StraightPath
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.scenarios import load_scenario
from setbased.sim.robotarium import perturbed_start
from setbased.sim.unicycle import simulate
from setbased.unicycle.kernel import FleetKernel
from setbased.unicycle.presets import PRESETS
from setbased.unicycle.reference import ReferenceController
from setbased.unicycle.setup import build, path_arrays


def _compare(paths, params, theta0, poses, steps, robot, limit):
    fast = FleetKernel(path_arrays(paths), params, theta0)
    slow = ReferenceController(paths, params, theta0)
    avoided = 0
    for _ in range(steps):
        a, b = fast.step(poses), slow.step(poses)
        np.testing.assert_allclose(a.dxi, b.dxi, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.active, b.active)
        np.testing.assert_array_equal(a.lam[a.active >= 0], b.lam[b.active >= 0])
        np.testing.assert_array_equal(a.n_engaged, b.n_engaged)
        avoided += int(np.count_nonzero(a.active >= 0))
        poses = integrate(poses, si_to_uni(a.dxi, poses, angular_velocity_limit=limit), robot)
    return avoided


@pytest.mark.parametrize("velocities", ["planned", "measured"])
@pytest.mark.parametrize(
    "name", ["robotarium-straight-4", "robotarium-sine-3-paper", "robotarium-antipodal-8"]
)
def test_scenarios_agree_step_for_step(name, velocities):
    s = build(load_scenario(name))
    if s.generator == "antipodal":
        # on the exact circle mirror-image candidates of the cost function tie, and rounding
        # (a different summation order) picks the side; start as the Robotarium would place
        # the robots, slightly off the nominal poses
        s = perturbed_start(s, 0)
    params = replace(s.params, planned=velocities == "planned")
    avoided = _compare(
        s.paths, params, s.theta0, s.poses0, 500, s.preset.robot, s.angular_velocity_limit
    )
    assert avoided > 0  # the comparison exercised the avoidance branch


@pytest.mark.parametrize("planned", [True, False])
@pytest.mark.parametrize("seed", [1, 2])
def test_random_crowd_agrees(seed, planned):
    rng = np.random.default_rng(seed)
    n = 25
    preset = PRESETS["gternal"]
    start = rng.uniform(-1.5, 1.5, (n, 2))
    heading = rng.uniform(-np.pi, np.pi, n)
    end = start + 3.0 * np.stack((np.cos(heading), np.sin(heading)), axis=1)
    paths = tuple(StraightPath(a, b) for a, b in zip(start, end))
    poses = np.vstack((start.T, heading + rng.normal(0.0, 0.5, n)))
    params = replace(preset.params, planned=planned)
    avoided = _compare(
        paths, params, np.zeros(n), poses, 120, preset.robot, preset.angular_velocity_limit
    )
    assert avoided > 0


def test_same_scenario_gives_bit_identical_runs():
    scenario = load_scenario("robotarium-antipodal-8")
    a, b = simulate(scenario), simulate(scenario)
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.active, b.active)
    np.testing.assert_array_equal(a.commands, b.commands)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.booleans())
def test_agent_1_has_right_of_way_in_random_crowds(seed, planned):
    rng = np.random.default_rng(seed)
    n = 12
    preset = PRESETS["gternal"]
    start = rng.uniform(-0.8, 0.8, (n, 2))
    heading = rng.uniform(-np.pi, np.pi, n)
    end = start + 2.0 * np.stack((np.cos(heading), np.sin(heading)), axis=1)
    paths = tuple(StraightPath(a, b) for a, b in zip(start, end))
    ctrl = FleetKernel(path_arrays(paths), replace(preset.params, planned=planned), np.zeros(n))
    poses = np.vstack((start.T, heading))
    for _ in range(30):
        out = ctrl.step(poses)
        assert out.active[0] == -1
        assert np.all(out.active < np.arange(n))  # only higher-priority agents are avoided
        poses = integrate(poses, si_to_uni(out.dxi, poses), preset.robot)


@pytest.mark.parametrize("planned", [True, False])
def test_agents_avoid_a_lower_priority_agent_parked_on_their_path(planned):
    # agent 2 reaches its goal on agent 1's path and stops; agent 1 (right of way) must
    # still go around it, and the vectorised step must agree with the reference throughout
    preset = PRESETS["gternal"]
    paths = (StraightPath((-0.6, 0.0), (1.2, 0.0)), StraightPath((0.5, -0.3), (0.5, 0.0)))
    poses = np.array([[-0.6, 0.5], [0.0, -0.3], [0.0, np.pi / 2]])
    params = replace(preset.params, planned=planned)
    fast = FleetKernel(path_arrays(paths), params, np.zeros(2))
    slow = ReferenceController(paths, params, np.zeros(2))
    closest = np.inf
    avoided = False
    for _ in range(800):
        a, b = fast.step(poses), slow.step(poses)
        np.testing.assert_allclose(a.dxi, b.dxi, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.active, b.active)
        np.testing.assert_array_equal(a.n_engaged, b.n_engaged)
        avoided |= bool(a.active[0] == 1 and a.arrived[1])
        cmd = si_to_uni(a.dxi, poses, angular_velocity_limit=preset.angular_velocity_limit)
        poses = integrate(poses, cmd, preset.robot)
        closest = min(closest, float(np.hypot(*(poses[:2, 0] - poses[:2, 1]))))
    assert avoided
    assert a.arrived.all()
    assert closest > 0.185  # never within the Robotarium's collider reach
