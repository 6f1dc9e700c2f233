"""Scenario files: the schema base, the built-in files, reading TOML and naming errors.

A scenario file names its platform in the top-level ``platform`` key (``"arm"``, ``"vessel"``
or ``"unicycle"``); the rest of the file is validated by that platform's pydantic model
(unknown keys rejected, NaN/inf rejected, units in field names, degrees only where a field's
name says ``_deg``). Every problem becomes a :class:`~setbased.errors.ScenarioError` naming the
file, the dotted field and the problem. The schemas derive from :class:`StrictModel`;
:mod:`setbased.scenarios.loading` finds a file's schema through the platform registry.
"""

from __future__ import annotations

import difflib
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict
from pydantic import ValidationError as PydanticValidationError

from setbased.errors import ScenarioError, UnknownScenarioError, _short_repr
from setbased.scenarios.budget import check_budget
from setbased.scenarios.limits import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    check_magnitudes,
    check_structure,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "BuiltinScenario",
    "StrictModel",
    "builtin_scenarios",
    "read_scenario",
    "read_toml",
    "resolve_scenario_path",
    "scenario_error",
    "validate_scenario",
]


class StrictModel(BaseModel):
    """Base of every schema model: frozen, unknown keys forbidden, NaN and inf rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


@dataclass(frozen=True)
class BuiltinScenario:
    """One built-in scenario: its name, platform, one-line description and file."""

    name: str
    platform: str
    description: str
    path: Path


def _builtin_dir() -> Path:
    return Path(str(resources.files("setbased.scenarios") / "builtin"))


def builtin_scenarios() -> list[BuiltinScenario]:
    """All built-in scenarios, sorted by name."""
    out: list[BuiltinScenario] = []
    for path in sorted(_builtin_dir().glob("*.toml")):
        data = read_toml(path, path.stem)
        out.append(
            BuiltinScenario(
                name=path.stem,
                platform=str(data.get("platform", "?")),
                description=str(data.get("description", "")).strip().splitlines()[0]
                if data.get("description")
                else "",
                path=path,
            )
        )
    return out


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """Map a built-in scenario name or a file path to a file path."""
    candidate = Path(name_or_path)
    try:
        exists = candidate.is_file()
    except (OSError, ValueError) as exc:  # a NUL byte, a name too long for the OS
        raise UnknownScenarioError(
            _short_repr(str(name_or_path), 120),
            "",
            f"not a readable path ({getattr(exc, 'strerror', None) or exc})",
        ) from None
    if exists:
        return candidate
    if candidate.suffix == ".toml":
        raise UnknownScenarioError(str(name_or_path), "", "no such scenario file")
    builtin = _builtin_dir() / f"{candidate.name}.toml"
    if candidate.name == str(name_or_path) and builtin.is_file():
        return builtin
    names = [s.name for s in builtin_scenarios()]
    close = difflib.get_close_matches(candidate.name, names, n=3)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    raise UnknownScenarioError(
        _short_repr(str(name_or_path), 120).strip("'"),
        "",
        f"unknown scenario (not a file nor a built-in name; {hint}'setbased list' shows all)",
    )


ModelT = TypeVar("ModelT", bound=BaseModel)


def validate_scenario(
    validate: Callable[[Mapping[str, Any]], ModelT], data: Mapping[str, Any], *, source: str
) -> ModelT:
    """Validate a parsed scenario mapping: its shape, the schema, every number, the budget.

    ``check_structure`` (depth, lengths, control characters) runs before the schema,
    ``check_magnitudes`` (every number against its unit's bound) and ``check_budget`` (memory
    and time of the run) after it, so pydantic's own messages come first.

    Raises:
        ScenarioError: naming the file, the dotted field and the problem.
    """
    check_structure(dict(data), source=source)
    try:
        scenario = validate(data)
    except PydanticValidationError as exc:
        # a number beyond its unit's physical bound is named first: a cross-field check
        # (turning radius, top speed, ...) fed with it would blame another field
        check_magnitudes(dict(data), source=source)
        raise scenario_error(source, exc) from None
    except (ArithmeticError, RecursionError, MemoryError) as exc:  # a validator overflowed
        check_magnitudes(dict(data), source=source)  # names the huge value if there is one
        raise ScenarioError(source, "", f"cannot be validated ({type(exc).__name__})") from None
    check_magnitudes(dict(data), source=source)
    check_budget(scenario, source=source)
    return scenario


def read_scenario(name_or_path: str | Path, schema: type[ModelT]) -> ModelT:
    """Read a scenario (built-in name or path) known to be of ``schema``'s platform.

    The typed twin of :func:`setbased.scenarios.load_scenario` for code that knows its
    platform (a benchmark, a test, a platform's own module); it needs no registry.

    Raises:
        ScenarioError: unreadable file, TOML syntax error, schema violation (including a
            file of another platform).
    """
    path = resolve_scenario_path(name_or_path)
    source = str(name_or_path) if path.parent == _builtin_dir() else str(path)
    return validate_scenario(schema.model_validate, read_toml(path, source), source=source)


def read_toml(path: Path, source: str) -> dict[str, Any]:
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot read file: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", f"larger than {MAX_FILE_BYTES} bytes: not a scenario")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            source, "", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line})"
        ) from None
    try:
        data: dict[str, Any] = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError(source, "", f"arrays nested deeper than {MAX_DEPTH}") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise ScenarioError(source, "", f"unreadable value: {exc}") from None
    return data


def _model_names(cls: type[BaseModel]) -> set[str]:
    names = {cls.__name__}
    for sub in cls.__subclasses__():
        names |= _model_names(sub)
    return names


def _union_branch(part: object) -> bool:
    """A ``loc`` part pydantic adds for a union's branch (a model's class name, a validator's
    ``function-after[...]``), not a key of the file."""
    if not isinstance(part, str):
        return False
    return part.startswith(("function-", "literal[")) or part in _model_names(StrictModel)


def scenario_error(source: str, exc: PydanticValidationError) -> ScenarioError:
    errors = exc.errors()
    first = errors[0]
    branch = [part for part in first["loc"] if _union_branch(part)]
    if branch:  # the other branches' errors are alternatives, not further problems
        errors = [e for e in errors if [p for p in e["loc"] if _union_branch(p)] == branch]
    field = ".".join(str(part) for part in first["loc"] if not _union_branch(part))
    message = first["msg"]
    if first["type"] == "extra_forbidden":
        message = "unknown key (misspelled?)"
    elif first["type"] == "value_error":
        message = message.removeprefix("Value error, ")
    elif "input" in first and first["type"] != "missing":
        message = f"{message} (got {_short_repr(first['input'], 60)})"
    more = len(errors) - 1
    if more:
        message += f" (and {more} more problem{'s' if more > 1 else ''})"
    return ScenarioError(source, field, message)
