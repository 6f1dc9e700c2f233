"""The platform registry: one typed object and one name per platform, loaded lazily."""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
import typing
from pathlib import Path

import pytest

import setbased
from setbased.bench import bench_targets, run_bench
from setbased.errors import InvalidParameterError, ScenarioError
from setbased.platform import (
    PLATFORMS,
    Platform,
    arm_platform,
    get_platform,
    platform_names,
    unicycle_platform,
    vessel_platform,
)
from setbased.scenarios import builtin_scenarios, load_scenario, parse_scenario
from setbased.sim import check_scenario, run_to_directory, simulate

SRC = Path(setbased.__file__).parent

SHORT = {"arm": ("ur5-column", 0.2), "vessel": ("gunnerus-head-on", 5.0),
         "unicycle": ("robotarium-straight-4", 0.5)}  # fmt: skip


def _short(platform: str):
    name, duration_s = SHORT[platform]
    return load_scenario(name).model_copy(update={"duration_s": duration_s})


def test_one_name_per_platform():
    assert platform_names() == ("arm", "unicycle", "vessel")
    for key, loader in PLATFORMS.items():
        platform = loader()
        assert isinstance(platform, Platform)
        assert platform.name == key
        # the scenario file's ``platform`` key is the registry's name
        (literal,) = typing.get_args(platform.schema.model_fields["platform"].annotation)
        assert literal == key
    assert {s.platform for s in builtin_scenarios()} == set(PLATFORMS)


def test_the_typed_loaders_are_the_registry_and_are_cached():
    assert PLATFORMS["arm"] is arm_platform
    assert PLATFORMS["vessel"] is vessel_platform
    assert PLATFORMS["unicycle"] is unicycle_platform
    assert arm_platform() is arm_platform()


@pytest.mark.parametrize("platform", sorted(SHORT))
def test_runner_dispatches_through_the_registry(platform, tmp_path):
    scenario = _short(platform)
    out = run_to_directory(scenario, tmp_path, figures=False)
    assert out.metrics["platform"] == platform  # the metric names the platform by its one name
    assert out.files[0] == tmp_path / "metrics.json"
    assert json.loads((tmp_path / "metrics.json").read_text())["platform"] == platform
    direct = get_platform(platform)
    again = simulate(scenario)
    assert type(again) is type(out.result)
    # same scenario, same metrics: the registry adds nothing to the platform's own functions
    registered = PLATFORMS[platform]()
    assert json.dumps(registered.compute_metrics(again), sort_keys=True) == json.dumps(
        out.metrics, sort_keys=True
    )
    check_scenario(scenario)
    direct.check_scenario(scenario)


def test_a_scenario_of_another_platform_is_refused_by_name():
    vessel = _short("vessel")
    with pytest.raises(InvalidParameterError, match="platform 'arm'") as info:
        arm_platform().simulate_scenario(vessel)
    assert info.value.value == "vessel"
    with pytest.raises(InvalidParameterError, match="known: arm, unicycle, vessel"):
        get_platform("unicycle-crowd")
    with pytest.raises(InvalidParameterError, match="not a known platform"):
        check_scenario(object())


def test_an_unknown_platform_key_names_the_known_ones():
    with pytest.raises(ScenarioError, match="must be one of arm, unicycle, vessel"):
        parse_scenario({"platform": "multiagent", "name": "x"})


def test_bench_targets_come_from_the_platforms():
    targets = bench_targets()
    assert set(targets) == {
        "ur5-column",
        "arm-model",
        "core",
        "vessel",
        "vessel-batch",
        "unicycle-crowd",
    }
    for name in PLATFORMS:
        for target, run in PLATFORMS[name]().benchmarks.items():
            assert targets[target] is run
    with pytest.raises(InvalidParameterError, match="unknown benchmark"):
        run_bench("unicycle")


def _imported_after(code: str) -> set[str]:
    probe = (
        f"{code}\nimport sys, json\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('numpy', 'pydantic', 'matplotlib', 'pandas', 'gymnasium', 'numba', 'setbased'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=None
    )
    return set(json.loads(out.stdout))


def test_the_cli_starts_without_the_heavy_libraries():
    # `setbased --help` imports the CLI module only: no numpy, pydantic or platform code.
    loaded = _imported_after("import setbased.cli.main")
    assert loaded <= {"setbased", "setbased.cli", "setbased.cli.main", "setbased.errors"}, loaded


def test_loading_a_scenario_loads_only_its_platform():
    loaded = _imported_after(
        "from setbased.scenarios import load_scenario\nload_scenario('ur5-column')"
    )
    assert "setbased.scenarios.arm" in loaded
    assert "setbased.sim.arm" in loaded  # the arm's registry entry
    for other in ("setbased.sim.vessel", "setbased.sim.unicycle", "setbased.scenarios.vessel"):
        assert other not in loaded
    for heavy in ("matplotlib", "pandas", "gymnasium", "setbased.plotting.arm"):
        assert heavy not in loaded


def _names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | {
        n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
    }


@pytest.mark.parametrize("module", ["contract.py", "platform.py", "sim/results.py", "sim/loop.py"])
def test_no_any_in_the_contract(module):
    assert "Any" not in _names(SRC / module)


@pytest.mark.parametrize(
    "module_name", ["setbased.platform", "setbased.envs", "setbased.sim.results"]
)
def test_public_names_import_one_by_one(module_name):
    module = importlib.import_module(module_name)
    for name in module.__all__:
        assert getattr(module, name) is not None, f"{module_name}.{name}"


def test_each_controller_refuses_another_platforms_observation():
    """Reported by an adversarial review: an ``ArmObservation`` or None passed to the fleet
    controller gave an AttributeError."""
    import numpy as np

    from setbased.contract import ArmObservation, FleetObservation, VesselObservation
    from setbased.errors import InvalidParameterError
    from setbased.platform import arm_platform, unicycle_platform, vessel_platform
    from setbased.scenarios import load_scenario

    arm = ArmObservation(t_s=0.0, q_rad=np.zeros(6))
    fleet = FleetObservation(t_s=0.0, poses=np.zeros((4, 3)))
    cases = [
        (arm_platform().build, "ur5-column", [None, fleet]),
        (unicycle_platform().build, "robotarium-straight-4", [None, arm]),
        (vessel_platform().build, "gunnerus-head-on", [None, arm, fleet]),
    ]
    assert VesselObservation not in {type(o) for _, _, wrong in cases for o in wrong}
    for build, name, wrong in cases:
        assert build is not None
        controller = build(load_scenario(name)).controller
        for observation in wrong:
            with pytest.raises(InvalidParameterError, match="observation"):
                controller.step(observation)
