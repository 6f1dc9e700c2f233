"""setbased: set-based collision avoidance for robotic systems.

One platform-independent core (:mod:`setbased.core`: tasks, tangent cone, modes, the
priority resolver) and three thin applications on top of it: :mod:`setbased.arm` (UR5),
:mod:`setbased.mobile` plus :mod:`setbased.platforms` (surface vessels, unicycles) and
:mod:`setbased.multiagent` (unicycle swarms, the Robotarium).
"""

import importlib
from types import ModuleType as _ModuleType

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

_SUBPACKAGES = frozenset(
    {"arm", "bench", "core", "mobile", "multiagent", "platforms", "plotting", "scenarios", "sim"}
)


def __getattr__(name: str) -> _ModuleType:
    """Import the application subpackages on first use (``setbased.arm.ur5()`` works)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"setbased.{name}")
    raise AttributeError(f"module 'setbased' has no attribute {name!r}")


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
