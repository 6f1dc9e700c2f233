"""The Gymnasium envs: check_env, seeding, and the controller-as-policy reproduces the simulator."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import setbased.envs  # registers the ids
from setbased.contract import FleetObservation
from setbased.envs import ENV_IDS, ArmEnv, FleetEnv, VesselEnv
from setbased.errors import InvalidParameterError, SetbasedError
from setbased.platform import arm_platform, unicycle_platform, vessel_platform
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.base import read_scenario
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.arm import build as build_arm
from setbased.sim.arm import simulate as simulate_arm
from setbased.sim.loop import run_loop
from setbased.sim.unicycle import build as build_fleet
from setbased.sim.unicycle import simulate_setup
from setbased.sim.vessel import build as build_vessel
from setbased.unicycle.setup import build as build_setup


def _arm(duration_s: float = 0.4) -> ArmScenario:
    return read_scenario("ur5-column", ArmScenario).model_copy(update={"duration_s": duration_s})


def _fleet(duration_s: float = 1.0) -> UnicycleScenario:
    sc = read_scenario("robotarium-straight-4", UnicycleScenario)
    return sc.model_copy(update={"duration_s": duration_s})


def _vessel(duration_s: float = 20.0) -> VesselScenario:
    sc = read_scenario("gunnerus-head-on", VesselScenario)
    return sc.model_copy(update={"duration_s": duration_s})


CASES = {
    "setbased/Arm-v0": (ArmEnv, _arm, build_arm),
    "setbased/Vessel-v0": (VesselEnv, _vessel, build_vessel),
    "setbased/Fleet-v0": (FleetEnv, _fleet, build_fleet),
}


def test_every_platform_has_a_registered_env():
    assert set(ENV_IDS) == set(CASES)
    for env_id in CASES:
        assert env_id in gym.registry


@pytest.mark.parametrize("env_id", sorted(CASES))
def test_check_env_passes(env_id):
    _, scenario, build = CASES[env_id]
    env = gym.make(env_id, scenario=scenario(), build=build, render_mode="rgb_array")
    check_env(env.unwrapped)
    frame = env.unwrapped.render()
    assert frame.dtype == np.uint8
    assert frame.shape == (256, 256, 3)
    assert frame.min() < frame.max()  # something was drawn
    env.close()


class _Recorder:
    def __init__(self) -> None:
        self.observations: list[object] = []
        self.commands: list[object] = []

    def record(self, k, t_s, state, observation, command, decision) -> None:
        self.observations.append(observation)
        self.commands.append(command)


def _policy_run(env, seed):
    """Drive ``env`` with its own Assembly controller; the observation records, in order."""
    env.reset(seed=seed)
    records = [env.observation_record]
    truncated = False
    actions = []
    while not truncated:
        command, _ = env.controller.step(env.observation_record)
        action = env.action_from_command(command)
        actions.append(action)
        _, _, _, truncated, _ = env.step(action)
        records.append(env.observation_record)
    return records, np.array(actions)


def _loop_run(assembly):
    recorder = _Recorder()
    final, steps = run_loop(
        assembly.controller,
        assembly.plant,
        assembly.state0,
        dt_s=assembly.dt_s,
        steps=assembly.steps,
        recorder=recorder,
    )
    return [*recorder.observations, assembly.plant.observe(final, steps * assembly.dt_s)]


def _fields(observation):
    return {k: np.asarray(v) for k, v in vars(observation).items()}


@pytest.mark.parametrize("env_id", sorted(CASES))
def test_controller_as_policy_is_run_loop_bit_for_bit(env_id):
    cls, scenario, build = CASES[env_id]
    env = cls(scenario(), build=build, normalize_actions=False)
    records, _ = _policy_run(env, seed=11)
    assert env.episode_scenario != env.scenario  # the start was perturbed
    reference = _loop_run(build(env.episode_scenario))
    assert len(records) == len(reference) == env._session.steps + 1
    for got, want in zip(records, reference):
        for name, value in _fields(want).items():
            assert np.array_equal(_fields(got)[name], value), name


def test_arm_env_reproduces_the_arm_simulator():
    env = ArmEnv(_arm(1.6), build=build_arm, normalize_actions=False)
    records, _ = _policy_run(env, seed=5)
    result = simulate_arm(env.episode_scenario)
    q = np.array([r.q_rad for r in records])
    assert q.shape == result.q.shape
    assert np.array_equal(q, result.q)
    assert np.any(result.mode != 1), "the run must reach a frozen (avoidance) mode"


def test_fleet_env_reproduces_the_fleet_simulator():
    env = FleetEnv(_fleet(2.0), build=build_fleet, normalize_actions=False)
    records, _ = _policy_run(env, seed=2)
    result = simulate_setup(build_setup(env.episode_scenario))
    poses = np.array([r.poses.T for r in records])
    assert np.array_equal(poses, result.poses)


@pytest.mark.parametrize("env_id", sorted(CASES))
def test_normalised_actions_stay_in_the_box_and_track_the_exact_run(env_id):
    cls, scenario, build = CASES[env_id]
    exact, _ = _policy_run(cls(scenario(), build=build, normalize_actions=False), seed=4)
    env = cls(scenario(), build=build)
    scaled, actions = _policy_run(env, seed=4)
    assert np.all(np.abs(actions) <= 1.0 + 1e-12), "the controller's commands leave the box"
    for got, want in zip(scaled, exact):
        assert np.allclose(env.encode(got), env.encode(want), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("env_id", sorted(CASES))
def test_reset_is_seeded(env_id):
    cls, scenario, build = CASES[env_id]
    env = cls(scenario(), build=build)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    exact, _ = env.reset(seed=7, options={"perturb": False})
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert not np.array_equal(a, exact)
    assembly = build(env.scenario)
    assert np.array_equal(exact, env.encode(assembly.plant.observe(assembly.state0, 0.0)))


def test_arm_reward_is_progress_and_telescopes():
    env = ArmEnv(_arm(0.4), build=build_arm, normalize_actions=False)
    records, _ = _policy_run(env, seed=1)
    rewards = [env.reward(a, b) for a, b in itertools.pairwise(records)]
    assert all(np.all(env.clearances_m(r) >= 0.0) for r in records)  # no penalty in this run
    total = env.position_error_m(records[0]) - env.position_error_m(records[-1])
    assert total > 0.0
    assert np.isclose(sum(rewards), total, rtol=0.0, atol=1e-12)


def test_fleet_reward_counts_pairs_inside_the_safe_radius():
    env = FleetEnv(_fleet(), build=build_fleet, violation_penalty=2.5)
    obs = env.observation_record
    r_s = env._setup.params.safe_radius_m
    crowded = obs.poses.copy()
    crowded[1, :2] = crowded[0, :2] + [0.5 * r_s, 0.0]  # robot 1 inside robot 0's R_s
    after = FleetObservation(t_s=obs.t_s, poses=crowded)
    progress = float(np.sum(env.distances_to_ends_m(obs) - env.distances_to_ends_m(after)))
    assert env.violations(obs) == 0
    assert env.violations(after) >= 1
    assert env.reward(obs, after) == pytest.approx(progress - 2.5 * env.violations(after))


def test_vessel_reward_counts_a_target_inside_its_safe_radius():
    env = VesselEnv(_vessel(), build=build_vessel)
    obs = env.observation_record
    target = env.scenario.targets[0]
    inside = type(obs)(**{**vars(obs), "eta": np.array([*obs.target_positions_ne_m[0], 0.0])})
    assert env.violations(obs) == 0
    assert env.violations(inside) == 1
    assert target.safe_radius_m > 0.0


def test_an_unsafe_start_draw_is_redrawn():
    # ur5-multi has joint limits near its start: +-0.3 rad pushes joint 4 out of its set in
    # about one draw in five. Every start that reset hands out passes the start check.
    sc = read_scenario("ur5-multi", ArmScenario).model_copy(update={"duration_s": 0.2})
    env = ArmEnv(sc, build=build_arm, start_noise_rad=0.3)
    draws = []
    for seed in range(10):
        _, info = env.reset(seed=seed)
        draws.append(info["start_draws"])
        build_arm(env.episode_scenario)  # raises UnsafeStartError if the start were unsafe
    assert sum(d > 1 for d in draws) >= 1, f"no reset met an unsafe draw: {draws}"


def test_bad_arguments_are_refused():
    with pytest.raises(InvalidParameterError, match="render_mode"):
        ArmEnv(_arm(), build=build_arm, render_mode="human")
    with pytest.raises(InvalidParameterError, match="scenario"):
        ArmEnv(_fleet(), build=build_arm)
    env = ArmEnv(_arm(), build=build_arm)
    with pytest.raises(InvalidParameterError, match="action"):
        env.step(np.zeros(3))


@pytest.mark.parametrize(
    ("cls", "scenario", "platform"),
    [
        (ArmEnv, _arm, arm_platform),
        (VesselEnv, _vessel, vessel_platform),
        (FleetEnv, _fleet, unicycle_platform),
    ],
)
def test_the_registry_build_drives_the_env(cls, scenario, platform):
    # Until a platform registers its build, the env says so; once it does (at merge), the
    # env runs on it and the controller-as-policy reproduces the registry's simulate.
    if platform().build is None:
        with pytest.raises(SetbasedError, match="registers no build"):
            cls(scenario())
        return
    env_id = next(i for i, c in ENV_IDS.items() if c is cls)
    check_env(gym.make(env_id, scenario=scenario()).unwrapped)  # the real build, normalised
    env = cls(scenario(), normalize_actions=False)
    records, _ = _policy_run(env, seed=3)
    reference = _loop_run(platform().build(env.episode_scenario))
    for got, want in zip(records, reference):
        for name, value in _fields(want).items():
            assert np.array_equal(_fields(got)[name], value), name


def test_envs_package_imports_register_once():
    assert setbased.envs.ENV_IDS["setbased/Arm-v0"] is ArmEnv


def test_a_scenario_in_utm_coordinates_passes_check_env():
    """Reported by an adversarial review: ``gunnerus-head-on`` moved to UTM-like coordinates
    (7000 km north, 500 km east) validated, and its first observation was outside the
    observation space (a fixed bound of 1e6 m)."""
    data = _vessel(duration_s=5.0).model_dump()
    shift = np.array([7.0e6, 5.0e5])
    data["path"]["start_m"] = (np.array(data["path"]["start_m"]) + shift).tolist()
    data["path"]["end_m"] = (np.array(data["path"]["end_m"]) + shift).tolist()
    for target in data["targets"]:
        target["position_m"] = (np.array(target["position_m"]) + shift).tolist()
    env = VesselEnv(VesselScenario.model_validate(data))
    observation, _ = env.reset(seed=0)
    assert observation[0] > 7.0e6
    assert env.observation_space.contains(observation)
    check_env(env, skip_render_check=True)
