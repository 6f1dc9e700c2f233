"""setbased: set-based collision avoidance for robotic systems.

One platform-independent core (:mod:`setbased.core`: tasks, tangent cone, modes, the
priority resolver) and three thin applications on top of it: :mod:`setbased.arm` (UR5),
:mod:`setbased.mobile` plus :mod:`setbased.platforms` (surface vessels, unicycles) and
:mod:`setbased.unicycle` (unicycle fleets, the Robotarium). The platforms meet in one
registry, :mod:`setbased.platform`, over the contract of :mod:`setbased.contract`.

The names below are imported on first use, so that ``import setbased`` (and the CLI's
start-up) costs only what a program touches.
"""

from __future__ import annotations

import importlib
import typing as _typing

if _typing.TYPE_CHECKING:
    from setbased.core import (
        EqualityTask,
        ModeOrder,
        SetBasedTask,
        SetTaskStatus,
        StackStep,
        TaskStack,
        in_tangent_cone,
        in_tangent_cone_band,
        solve_priority,
    )
    from setbased.errors import (
        InfeasibleError,
        InvalidParameterError,
        ScenarioError,
        SetbasedError,
        UnknownScenarioError,
        UnsafeStartError,
    )
    from setbased.scenarios import builtin_scenarios, load_scenario
    from setbased.sim import run_to_directory, simulate

__version__ = "0.1.0"

#: public name -> the module it comes from (imported on first use).
_LAZY: dict[str, str] = {
    **dict.fromkeys(
        (
            "EqualityTask",
            "ModeOrder",
            "SetBasedTask",
            "SetTaskStatus",
            "StackStep",
            "TaskStack",
            "in_tangent_cone",
            "in_tangent_cone_band",
            "solve_priority",
        ),
        "setbased.core",
    ),
    **dict.fromkeys(
        (
            "InfeasibleError",
            "InvalidParameterError",
            "ScenarioError",
            "SetbasedError",
            "UnknownScenarioError",
            "UnsafeStartError",
        ),
        "setbased.errors",
    ),
    "builtin_scenarios": "setbased.scenarios",
    "load_scenario": "setbased.scenarios",
    "run_to_directory": "setbased.sim",
    "simulate": "setbased.sim",
}

_SUBPACKAGES = frozenset(
    {
        "arm",
        "bench",
        "contract",
        "core",
        "envs",
        "mobile",
        "unicycle",
        "platform",
        "platforms",
        "plotting",
        "scenarios",
        "sim",
    }
)


def __getattr__(name: str) -> object:
    """Import the public names and the subpackages on first use (``setbased.arm.ur5()``)."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:
        return importlib.import_module(f"setbased.{name}")
    raise AttributeError(f"module 'setbased' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | _SUBPACKAGES)


__all__ = [
    "EqualityTask",
    "InfeasibleError",
    "InvalidParameterError",
    "ModeOrder",
    "ScenarioError",
    "SetBasedTask",
    "SetTaskStatus",
    "SetbasedError",
    "StackStep",
    "TaskStack",
    "UnknownScenarioError",
    "UnsafeStartError",
    "__version__",
    "builtin_scenarios",
    "in_tangent_cone",
    "in_tangent_cone_band",
    "load_scenario",
    "run_to_directory",
    "simulate",
    "solve_priority",
]
