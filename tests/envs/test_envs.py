"""The Gymnasium envs: check_env, seeding, and the controller-as-policy reproduces the simulator."""

from __future__ import annotations

import itertools
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import setbased.envs  # registers the ids
from setbased.contract import ArmObservation, FleetObservation
from setbased.envs import ENV_IDS, ArmEnv, ArmModelEnv, FleetEnv, VesselEnv
from setbased.errors import InvalidParameterError, SetbasedError, UnsafeStartError
from setbased.platform import (
    arm_model_platform,
    arm_platform,
    unicycle_platform,
    vessel_platform,
)
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.arm_model import ArmModelScenario
from setbased.scenarios.base import read_scenario
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.arm import build as build_arm
from setbased.sim.arm import simulate as simulate_arm
from setbased.sim.arm_model import build as build_arm_model
from setbased.sim.arm_model import check as check_arm_model
from setbased.sim.arm_model import simulate as simulate_arm_model
from setbased.sim.loop import run_loop
from setbased.sim.unicycle import build as build_fleet
from setbased.sim.unicycle import simulate_setup
from setbased.sim.vessel import build as build_vessel
from setbased.unicycle.setup import build as build_setup


def _arm(duration_s: float = 0.4) -> ArmScenario:
    return read_scenario("ur5-column", ArmScenario).model_copy(update={"duration_s": duration_s})


def _arm_model(
    duration_s: float = 0.4, name: str = "ur5-column-mj", plant: str = "kinematic"
) -> ArmModelScenario:
    """A built-in model-file arm scenario, validated again with a shorter run (and a plant)."""
    data = read_scenario(name, ArmModelScenario).model_dump()
    data["duration_s"] = duration_s
    data["model"]["plant"] = plant
    return ArmModelScenario.model_validate(data)


def _fleet(duration_s: float = 1.0) -> UnicycleScenario:
    sc = read_scenario("robotarium-straight-4", UnicycleScenario)
    return sc.model_copy(update={"duration_s": duration_s})


def _vessel(duration_s: float = 20.0) -> VesselScenario:
    sc = read_scenario("gunnerus-head-on", VesselScenario)
    return sc.model_copy(update={"duration_s": duration_s})


CASES = {
    "setbased/Arm-v0": (ArmEnv, _arm, build_arm),
    "setbased/ArmModel-v0": (ArmModelEnv, _arm_model, build_arm_model),
    "setbased/Vessel-v0": (VesselEnv, _vessel, build_vessel),
    "setbased/Fleet-v0": (FleetEnv, _fleet, build_fleet),
}


def test_every_platform_has_a_registered_env():
    assert set(ENV_IDS) == set(CASES)
    for env_id in CASES:
        assert env_id in gym.registry
        assert ENV_IDS[env_id].env_id == env_id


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
        (ArmModelEnv, _arm_model, arm_model_platform),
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


# --- the model-file arm (ArmModelEnv) ------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "plant"),
    [("panda-crate", "kinematic"), ("arm7-moving", "kinematic"), ("ur5-column-mj", "physics")],
)
def test_arm_model_env_passes_check_env_on_more_scenarios(name, plant):
    env = gym.make(
        "setbased/ArmModel-v0", scenario=_arm_model(0.2, name, plant), render_mode="rgb_array"
    )
    check_env(env.unwrapped)
    frame = env.unwrapped.render()
    assert frame.shape == (256, 256, 3)
    assert frame.min() < frame.max()
    env.close()


class _StatePlant:
    """A plant that keeps every state it returns (to compare the physics plant's states)."""

    def __init__(self, plant) -> None:
        self.plant = plant
        self.states: list[object] = []

    def step(self, state, command, dt_s):
        out = self.plant.step(state, command, dt_s)
        self.states.append(out)
        return out

    def observe(self, state, t_s):
        return self.plant.observe(state, t_s)


@pytest.mark.parametrize(
    ("name", "plant", "duration_s"),
    [
        ("ur5-column-mj", "kinematic", 1.2),  # the column freezes a pair from step 85
        ("panda-crate", "kinematic", 1.0),  # the crate from step 106
        ("arm7-moving", "kinematic", 1.6),  # the moving ball from step 174
        ("arm7-shelf", "physics", 0.6),  # the shelf from step 39, through the servos
    ],
)
def test_arm_model_env_reproduces_the_arm_model_simulator(name, plant, duration_s):
    plants: list[_StatePlant] = []

    def build(scenario):
        assembly = build_arm_model(scenario)
        plants.append(_StatePlant(assembly.plant))
        return type(assembly)(
            controller=assembly.controller,
            plant=plants[-1],
            state0=assembly.state0,
            dt_s=assembly.dt_s,
            steps=assembly.steps,
        )

    env = ArmModelEnv(_arm_model(duration_s, name, plant), build=build, normalize_actions=False)
    records, actions = _policy_run(env, seed=5)
    assert env.episode_scenario != env.scenario  # the start was perturbed
    result = simulate_arm_model(env.episode_scenario)
    assert np.any(result.mode > 1), "the run must reach a frozen (avoidance) mode"
    q_obs = np.array([r.q_rad for r in records])
    assert q_obs.shape == (result.q_des.shape[0] + 1, result.q_des.shape[1])
    assert np.array_equal(q_obs[:-1], result.q_des)  # what the controller saw
    assert np.array_equal(actions, result.q_dot)  # what it commanded
    states = plants[-1].states  # the episode's plant (the first one opened the spaces)
    adr = env._tools.probe.arm.qpos_adr
    q_sim = np.array([env.episode_scenario.model.start_q_rad] + [s.qpos[adr] for s in states])
    assert np.array_equal(q_sim[:-1], result.q)  # the simulated q (physics: not q_des)
    if plant == "physics":
        assert not np.array_equal(result.q, result.q_des)  # the servos lag the reference
    else:
        # the reward's measurements are the simulator's clearance_m and position error
        clearances = np.array([env.clearances_m(r) for r in records[:-1]])
        assert np.array_equal(clearances, result.clearance_m)
        errors = np.array([env.position_error_m(r) for r in records[:-1]])
        assert np.array_equal(errors, result.position_error_m)


def test_arm_model_reward_is_progress_and_telescopes():
    env = ArmModelEnv(_arm_model(1.0), build=build_arm_model, normalize_actions=False)
    records, _ = _policy_run(env, seed=1)
    rewards = [env.reward(a, b) for a, b in itertools.pairwise(records)]
    assert all(env.violations(r) == 0 for r in records)  # no penalty in this run
    total = env.position_error_m(records[0]) - env.position_error_m(records[-1])
    assert total > 0.0
    assert np.isclose(sum(rewards), total, rtol=0.0, atol=1e-12)


def test_arm_model_reward_counts_pairs_inside_their_safe_distance_at_the_observed_time():
    # arm7-moving with the hand held at its goal: the ball reaches the hand's links at 1.6 s
    env = ArmModelEnv(_arm_model(5.0, "arm7-moving"), build=build_arm_model, violation_penalty=2.5)
    q = simulate_arm_model(env.scenario).q[-1]
    before = ArmObservation(t_s=0.0, q_rad=q)
    after = ArmObservation(t_s=1.6, q_rad=q)
    assert env.violations(before) == 0
    assert env.violations(after) == 4  # links 4, 5, 6 and 7 against the ball
    assert env.reward(before, after) == pytest.approx(-2.5 * 4)  # the hand did not move
    assert env.terminated(after)


def test_arm_model_unsafe_start_draws_are_redrawn():
    # arm7-shelf starts 8 mm outside a pair's safe distance: +-0.2 rad puts about one draw in
    # ten inside it. Every start that reset hands out passes the simulator's start check.
    sc = _arm_model(0.2, "arm7-shelf")
    env = ArmModelEnv(sc, build=build_arm_model, start_noise_rad=0.2)
    draws = []
    for seed in range(10):
        _, info = env.reset(seed=seed)
        draws.append(info["start_draws"])
        check_arm_model(env.episode_scenario)  # raises UnsafeStartError if it were unsafe
        if info["start_draws"] > 1:  # the first draw of this seed was unsafe
            rng, _ = gym.utils.seeding.np_random(seed)
            with pytest.raises(UnsafeStartError):
                check_arm_model(env.perturb(sc, rng))
    assert sum(d > 1 for d in draws) >= 1, f"no reset met an unsafe draw: {draws}"


def test_arm_model_limits_and_bounds_are_the_models():
    panda = ArmModelEnv(_arm_model(2.0, "panda-crate"), build=build_arm_model)
    limits = np.array([2.175] * 4 + [2.61] * 3)  # the URDF's velocity limits
    assert np.array_equal(panda.limits, limits)
    q0 = np.array(panda.scenario.model.start_q_rad)
    reach = np.abs(q0) + panda.start_noise_rad + limits * 2.0
    assert np.allclose(panda.observation_space.high, reach, rtol=0.0, atol=1e-12)
    # the generated UR5 has no speed limit: pi rad/s, as ArmEnv's default
    ur5 = ArmModelEnv(_arm_model(0.2), build=build_arm_model, normalize_actions=False)
    assert np.array_equal(ur5.limits, np.full(6, np.pi))
    assert np.array_equal(ur5.action_space.high, np.full(6, np.pi))
    upper = ur5._tools.probe.arm.upper_rad
    assert np.allclose(upper, 2.0 * np.pi)
    assert np.array_equal(ur5.observation_space.high, upper)  # its joint range: the wider
    # the scenario's own limits win
    data = _arm_model(0.2).model_dump()
    data["model"]["joint_speed_limit_rps"] = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    own = ArmModelEnv(ArmModelScenario.model_validate(data), build=build_arm_model)
    assert np.array_equal(own.limits, [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])


def test_a_policy_at_the_speed_limit_stays_in_the_arm_model_observation_space():
    env = ArmModelEnv(_arm_model(1.0, "panda-crate"), build=build_arm_model)
    obs, _ = env.reset(seed=0)
    truncated = False
    while not truncated:
        obs, _, _, truncated, _ = env.step(np.ones(env.action_space.shape))
        assert env.observation_space.contains(obs), obs
    upper = np.array(env._tools.probe.arm.upper_rad)
    assert np.any(obs > upper), "the reference is integrated past a joint's range"


@pytest.mark.parametrize(
    ("cls", "given", "fragment"),
    [
        (ArmModelEnv, "ur5-column", r"use ArmEnv \(setbased/Arm-v0\)"),
        (ArmModelEnv, _arm, r"use ArmEnv \(setbased/Arm-v0\)"),
        (ArmEnv, "ur5-column-mj", r"use ArmModelEnv \(setbased/ArmModel-v0\)"),
        (ArmEnv, _arm_model, r"use ArmModelEnv \(setbased/ArmModel-v0\)"),
        (ArmModelEnv, "gunnerus-head-on", r"use VesselEnv \(setbased/Vessel-v0\)"),
    ],
)
def test_an_arm_scenario_of_the_other_kind_names_the_env_that_takes_it(cls, given, fragment):
    scenario = given if isinstance(given, str) else given()
    with pytest.raises(InvalidParameterError, match=fragment) as info:
        cls(scenario)
    assert info.value.field == "scenario"


def test_a_relative_model_file_is_read_from_the_scenario_directory(tmp_path, monkeypatch):
    from setbased.arm.mjrobots import generated_mjcf

    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "ur5.xml").write_text(generated_mjcf("ur5"))
    text = (
        'platform = "arm"\nname = "ur5-file"\nduration_s = 0.2\n'
        '[model]\nfile = "ur5.xml"\nee_site = "ee"\n'
        "start_q_rad = [-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708]\n"
        "[task]\ngoal_m = [0.55, 0.40, 0.30]\n"
    )
    (tmp_path / "robot" / "ur5-file.toml").write_text(text)
    monkeypatch.chdir(tmp_path)  # not the scenario's directory
    env = ArmModelEnv(Path("robot") / "ur5-file.toml")
    assert Path(env.scenario.model.file).resolve() == (tmp_path / "robot" / "ur5.xml").resolve()
    check_env(env, skip_render_check=True)


def test_arm_model_bad_arguments_are_refused():
    with pytest.raises(InvalidParameterError, match="render_mode"):
        ArmModelEnv(_arm_model(), build=build_arm_model, render_mode="human")
    with pytest.raises(InvalidParameterError, match="must be a ArmModelScenario"):
        ArmModelEnv(object(), build=build_arm_model)
    env = ArmModelEnv(_arm_model(), build=build_arm_model)
    with pytest.raises(InvalidParameterError, match="action"):
        env.step(np.zeros(7))  # the UR5 has 6 joints
