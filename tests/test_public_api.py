"""The curated public API: every name in each ``__all__`` imports, and nothing else leaks.

"Both ways" for every package of ``setbased`` (and :mod:`setbased.errors`): each name in
``__all__`` exists, and each public attribute that is not a submodule is in ``__all__``
(``from package import *`` gives exactly ``__all__``). For every other public module: each
name in ``__all__`` exists, and each public class or function defined in that module is
exported by the module or by its package.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from types import ModuleType

import pytest

import setbased

#: Modules that need an optional dependency the tests do not install (the Robotarium's rps).
_NEEDS_EXTRA = ("setbased.unicycle.robotarium_template.main_template",)


def _public_modules() -> list[str]:
    names = ["setbased"]
    for info in pkgutil.walk_packages(setbased.__path__, "setbased."):
        if any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue
        if info.name not in _NEEDS_EXTRA:
            names.append(info.name)
    return names


MODULES = _public_modules()
PACKAGES = [m for m in MODULES if hasattr(importlib.import_module(m), "__path__")]
CURATED = [*PACKAGES, "setbased.errors"]


def _exported(module: ModuleType) -> list[str]:
    return list(getattr(module, "__all__", []))


def test_the_walk_found_the_api() -> None:
    for name in ("setbased.core", "setbased.arm", "setbased.sim", "setbased.scenarios"):
        assert name in PACKAGES
    assert len(MODULES) > 40


@pytest.mark.parametrize("module_name", MODULES)
def test_every_name_in_all_exists(module_name: str) -> None:
    module = importlib.import_module(module_name)
    names = _exported(module)
    assert len(names) == len(set(names)), f"{module_name}.__all__ has duplicates"
    for name in names:
        assert hasattr(module, name), f"{module_name}.{name}"


@pytest.mark.parametrize("module_name", CURATED)
def test_nothing_else_leaks(module_name: str) -> None:
    module = importlib.import_module(module_name)
    for name in _exported(module):  # a lazy package binds its names on first use: bind them
        getattr(module, name)  # all now, so the check does not depend on earlier tests
    dunders = {name for name in _exported(module) if name.startswith("_")}  # __version__
    public = {
        name
        for name, value in vars(module).items()
        if not name.startswith("_") and not inspect.ismodule(value) and name != "annotations"
    }
    assert public | dunders == set(_exported(module)), module_name
    star: dict[str, object] = {}
    exec(f"from {module_name} import *", star)  # the import users write
    star_names = {k for k, v in star.items() if k != "__builtins__" and not inspect.ismodule(v)}
    assert star_names | dunders == set(_exported(module)), module_name


@pytest.mark.parametrize("module_name", MODULES)
def test_every_public_definition_is_exported(module_name: str) -> None:
    module = importlib.import_module(module_name)
    parent = importlib.import_module(module_name.rpartition(".")[0] or module_name)
    reachable = set(_exported(module)) | set(_exported(parent))
    for name, value in vars(module).items():
        defined_here = getattr(value, "__module__", None) == module_name
        if name.startswith("_") or not defined_here:
            continue
        if inspect.isclass(value) or inspect.isfunction(value):
            assert name in reachable, f"{module_name}.{name} is public but not exported"


def test_top_level_names() -> None:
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


def test_errors_share_one_root() -> None:
    for name in ("InvalidParameterError", "UnsafeStartError", "InfeasibleError", "ScenarioError"):
        assert issubclass(getattr(setbased, name), setbased.SetbasedError)


def test_subpackages_are_reachable_from_the_top_level() -> None:
    model = setbased.arm.ur5()
    assert model.forward_kinematics([0.0] * 6).shape == (4, 4)
    assert setbased.mobile.StraightPath is not None
    with pytest.raises(AttributeError):
        _ = setbased.no_such_thing
