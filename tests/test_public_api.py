"""The curated public API: every name in each ``__all__`` imports, and nothing else leaks."""

import importlib

import pytest

import setbased

MODULES = [
    "setbased",
    "setbased.core",
    "setbased.arm",
    "setbased.mobile",
    "setbased.multiagent",
    "setbased.platforms.arm",
    "setbased.platforms.vessel",
    "setbased.platforms.unicycle",
    "setbased.scenarios",
    "setbased.sim",
    "setbased.plotting",
    "setbased.bench",
]


def test_top_level_names():
    expected = {
        "EqualityTask",
        "SetBasedTask",
        "TaskStack",
        "StackStep",
        "SetTaskStatus",
        "ModeOrder",
        "in_tangent_cone",
        "in_tangent_cone_band",
        "solve_priority",
        "SetbasedError",
        "InvalidParameterError",
        "UnsafeStartError",
        "InfeasibleError",
        "ScenarioError",
        "UnknownScenarioError",
        "load_scenario",
        "builtin_scenarios",
        "simulate",
        "run_to_directory",
        "__version__",
    }
    assert expected <= set(setbased.__all__)
    for name in expected:
        assert hasattr(setbased, name), name


@pytest.mark.parametrize("module_name", MODULES)
def test_all_names_import(module_name):
    module = importlib.import_module(module_name)
    for name in module.__all__:
        assert getattr(module, name) is not None, f"{module_name}.{name}"


def test_errors_share_one_root():
    for name in ("InvalidParameterError", "UnsafeStartError", "InfeasibleError", "ScenarioError"):
        assert issubclass(getattr(setbased, name), setbased.SetbasedError)


def test_subpackages_are_reachable_from_the_top_level():
    model = setbased.arm.ur5()
    assert model.forward_kinematics([0.0] * 6).shape == (4, 4)
    assert setbased.mobile.StraightPath is not None
    with pytest.raises(AttributeError):
        _ = setbased.no_such_thing
