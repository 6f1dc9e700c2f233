"""The project's exception hierarchy: one root class, every error names its field and value."""

from __future__ import annotations

__all__ = [
    "MAX_MESSAGE_CHARS",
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
        text = f"{_one_line(field, 80)}: {problem} (got {_short_repr(value)})"
        super().__init__(_one_line(text, MAX_MESSAGE_CHARS))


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
        where = f"{_one_line(source, 160)}: field '{_one_line(field, 80)}'" if field else source
        super().__init__(_one_line(f"{_one_line(where, 260)}: {problem}", MAX_MESSAGE_CHARS))


class UnknownScenarioError(ScenarioError):
    """A scenario name is neither a built-in scenario nor an existing file."""


#: Longest error message [characters]: the CLI prints it as one line on a terminal.
MAX_MESSAGE_CHARS = 400


def _one_line(text: str, limit: int) -> str:
    """``text`` on one line (control characters escaped), cut to ``limit`` characters."""
    flat = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in str(text))
    return flat if len(flat) <= limit else flat[: limit - 3] + "..."


def _short_repr(value: object, limit: int = 80) -> str:
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ (or a 10**5000-digit int) must not hide the error
        text = f"<{type(value).__name__}>"
    return _one_line(text, limit)
