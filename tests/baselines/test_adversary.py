"""Regression tests from attacking ``make_controller`` as a new user would."""

import numpy as np
import pytest

from setbased.baselines import make_controller
from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario
from setbased.sim import arm_model


def test_mink_for_a_model_file_arm_scenario_equals_the_scenarios_own_mink():
    scenario = load_scenario("ur5-column-mj").model_copy(update={"duration_s": 0.2})
    given = arm_model.simulate(scenario, controller=make_controller(scenario, name="mink"))
    named = arm_model.simulate(scenario.model_copy(update={"controller": "mink"}))
    assert len(given.q) == scenario.steps
    np.testing.assert_array_equal(given.q, named.q)  # the same baseline, bit for bit
    assert not np.array_equal(given.q[-1], given.q[0])  # it moved


@pytest.mark.parametrize(
    ("scenario", "name", "options"),
    [
        ("gunnerus-head-on", "vo", {"bogus": 1}),
        ("gunnerus-head-on", "none", {"horizon_s": 10.0}),
        ("ur5-column", "mink", {"gain": 1.0}),
        ("robotarium-sine-3", "orca", {"x": 1}),
        ("ur5-column-mj", "mink", {"damping": 1e-3}),
    ],
)
def test_an_option_the_baseline_does_not_take_is_invalid_parameter(scenario, name, options):
    with pytest.raises(InvalidParameterError) as info:
        make_controller(load_scenario(scenario), name=name, **options)
    assert info.value.field == "options"
    assert next(iter(options)) in str(info.value)
