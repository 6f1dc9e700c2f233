"""The project's exception hierarchy: one root class, every error names its field and value."""

from __future__ import annotations

__all__ = [
    "InfeasibleError",
    "InvalidParameterError",
    "ScenarioError",
    "SetbasedError",
    "UnknownScenarioError",
    "UnsafeStartError",
]


class SetbasedError(Exception):
    """Root of every error raised on purpose by :mod:`setbased`."""


class InvalidParameterError(SetbasedError, ValueError):
    """A library argument is out of its domain (NaN, non-positive radius, wrong shape, ...).

    Args:
        field: Name of the offending argument or field, e.g. ``"column.axis"``.
        value: The offending value (shown with ``repr``).
        problem: What is wrong, in a few words.
    """

    def __init__(self, field: str, value: object, problem: str) -> None:
        self.field = field
        self.value = value
        self.problem = problem
        super().__init__(f"{field}: {problem} (got {_short_repr(value)})")


class UnsafeStartError(InvalidParameterError):
    """The initial state already violates a high-priority set-based task (e.g. inside R_s)."""


class InfeasibleError(SetbasedError):
    """A guidance or control law has no real solution, e.g. an obstacle closing faster than
    the vehicle can move (the k term of eq. (37) has no real root)."""


class ScenarioError(SetbasedError):
    """A scenario file could not be read or does not match the schema.

    Args:
        source: File path or built-in scenario name.
        field: Dotted field path (``""`` when the problem is the whole file).
        problem: What is wrong.
    """

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source = source
        self.field = field
        self.problem = problem
        where = f"{source}: field '{field}'" if field else source
        super().__init__(f"{where}: {problem}")


class UnknownScenarioError(ScenarioError):
    """A scenario name is neither a built-in scenario nor an existing file."""


def _short_repr(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
