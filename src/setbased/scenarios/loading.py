"""Load a scenario file: find its schema through the platform registry and validate it.

This module sits above the platform registry (:mod:`setbased.platform`), which sits above the
schemas it registers; the schema modules themselves import only :mod:`setbased.scenarios.base`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from setbased.errors import ScenarioError, _short_repr
from setbased.platform import PLATFORMS, platform_names
from setbased.scenarios.base import (
    _builtin_dir,
    read_toml,
    resolve_scenario_path,
    validate_scenario,
)

__all__ = ["load_scenario", "parse_scenario"]


def load_scenario(name_or_path: str | Path) -> Any:  # the model's type depends on the file
    """Read and validate a scenario by built-in name or path.

    Returns:
        The platform's scenario model (e.g. ``ArmScenario``); its ``platform`` names it.

    Raises:
        ScenarioError: unreadable file, TOML syntax error, unknown platform, schema violation.
    """
    path = resolve_scenario_path(name_or_path)
    source = str(name_or_path) if path.parent == _builtin_dir() else str(path)
    return parse_scenario(read_toml(path, source), source=source)


def parse_scenario(data: Mapping[str, Any], *, source: str = "<scenario>") -> Any:
    """Validate an already-parsed scenario mapping (see :func:`load_scenario`)."""
    name = data.get("platform")
    loader = PLATFORMS.get(name) if isinstance(name, str) else None
    if loader is None:
        known = ", ".join(platform_names())
        raise ScenarioError(
            source, "platform", f"must be one of {known}, got {_short_repr(name, 60)}"
        )
    if name == "arm" and "model" in data:  # an arm from a model file (MJCF / URDF)
        from setbased.scenarios.arm_model import parse_arm_model

        base = Path(source).parent if Path(source).is_file() else _builtin_dir()
        return validate_scenario(
            lambda d: parse_arm_model(dict(d), base_dir=base), data, source=source
        )
    return validate_scenario(loader().validate, data, source=source)
