"""Scenario files: one validated schema per platform, plus the built-in scenarios."""

from setbased.scenarios.base import (
    BuiltinScenario,
    StrictModel,
    builtin_scenarios,
    resolve_scenario_path,
)
from setbased.scenarios.loading import load_scenario, parse_scenario

__all__ = [
    "BuiltinScenario",
    "StrictModel",
    "builtin_scenarios",
    "load_scenario",
    "parse_scenario",
    "resolve_scenario_path",
]
