"""Regression tests from attacking the Gymnasium envs as a new user would."""

import numpy as np
import pytest

from setbased.envs import ArmEnv, ArmModelEnv, VesselEnv
from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario


@pytest.fixture(scope="module", params=["arm", "arm-model", "vessel"])
def env(request):
    if request.param == "arm":
        return ArmEnv(load_scenario("ur5-column").model_copy(update={"duration_s": 0.2}))
    if request.param == "arm-model":
        return ArmModelEnv(load_scenario("panda-crate").model_copy(update={"duration_s": 0.2}))
    return VesselEnv(load_scenario("gunnerus-head-on").model_copy(update={"duration_s": 5.0}))


BAD_ACTIONS = [
    ("nan", lambda n: np.full(n, np.nan), "NaN"),
    ("one nan", lambda n: np.r_[np.zeros(n - 1), np.nan], "NaN"),
    ("string", lambda n: "abc", "real numbers"),
    ("None", lambda n: None, "real numbers"),
    ("complex", lambda n: np.zeros(n) + 1j, "real numbers"),
    ("shape", lambda n: np.zeros(n + 1), "shape"),
]


@pytest.mark.parametrize(("label", "make", "fragment"), BAD_ACTIONS)
def test_a_bad_action_is_invalid_parameter_and_leaves_the_state(env, label, make, fragment):
    env.reset(seed=3)
    before = env.encode(env.observation_record).copy()
    n = env.action_space.shape[0]
    with pytest.raises(InvalidParameterError, match=fragment) as info:
        env.step(make(n))
    assert info.value.field == "action", label
    np.testing.assert_array_equal(env.encode(env.observation_record), before)
    obs, *_ = env.step(np.zeros(n))  # the episode goes on, finite
    assert np.isfinite(obs).all()


def test_an_action_outside_the_space_is_clipped_as_documented(env):
    n = env.action_space.shape[0]
    env.reset(seed=3)
    big, *_ = env.step(np.full(n, 1e300))
    env.reset(seed=3)
    edge, *_ = env.step(np.ones(n))
    np.testing.assert_array_equal(big, edge)


@pytest.mark.parametrize("seed", [-1, 1.5, "a", True])
def test_a_bad_seed_is_the_projects_error(env, seed):
    with pytest.raises(InvalidParameterError) as info:
        env.reset(seed=seed)
    assert info.value.field == "seed"


def test_numpy_integer_seed_equals_the_python_int(env):
    a, _ = env.reset(seed=np.int64(7))
    b, _ = env.reset(seed=7)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("options", [3, {"perturbe": False}])
def test_bad_reset_options(env, options):
    with pytest.raises(InvalidParameterError) as info:
        env.reset(seed=1, options=options)
    assert info.value.field == "options"


@pytest.mark.parametrize(
    ("cls", "name", "fragment"),
    [
        (ArmEnv, "gunnerus-head-on", "not a VesselScenario"),
        (ArmEnv, "ur5-column-mj", "not a ArmModelScenario"),
        (ArmModelEnv, "ur5-column", "not a ArmScenario"),
        (ArmModelEnv, "robotarium-straight-4", "not a UnicycleScenario"),
        (VesselEnv, "ur5-column", "not a ArmScenario"),
    ],
)
def test_a_scenario_of_another_kind_says_so(cls, name, fragment):
    with pytest.raises(InvalidParameterError, match=fragment) as info:
        cls(name)
    assert info.value.field == "scenario"


@pytest.mark.parametrize(
    ("cls", "name", "option"),
    [
        (ArmEnv, "ur5-column", "start_noise_rad"),
        (ArmEnv, "ur5-column", "violation_penalty"),
        (ArmModelEnv, "ur5-column-mj", "start_noise_rad"),
        (ArmModelEnv, "ur5-column-mj", "violation_penalty"),
        (VesselEnv, "gunnerus-head-on", "start_noise_m"),
        (VesselEnv, "gunnerus-head-on", "arrival_radius_m"),
    ],
)
@pytest.mark.parametrize("value", [float("nan"), -1.0, "0.1"])
def test_bad_env_options(cls, name, option, value):
    with pytest.raises(InvalidParameterError) as info:
        cls(name, **{option: value})
    assert info.value.field == option


def test_a_policy_at_the_speed_limit_stays_in_the_observation_space():
    env = ArmEnv(load_scenario("ur5-column").model_copy(update={"duration_s": 5.0}))
    obs, _ = env.reset(seed=0)
    truncated, steps, widest = False, 0, 0.0
    while not truncated:
        obs, _, _, truncated, _ = env.step(np.ones(env.action_space.shape))
        assert env.observation_space.contains(obs), (steps, obs)
        widest = max(widest, float(np.abs(obs).max()))
        steps += 1
    assert steps == 625
    assert widest > 4.0 * np.pi  # the case the old +-4 pi bound missed was reached
