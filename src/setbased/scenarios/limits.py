"""Physical and memory bounds on every value of a scenario file, checked before the schema.

The schemas (pydantic) check types, signs and the relations between fields; this module
checks what they cannot see from one field alone and what would otherwise reach numpy as a
float that overflows (``1e308``) or an integer that does not fit (``9223372036854775807``):

* the shape of the parsed file: nesting depth, list lengths, string lengths, control
  characters (a NUL byte in a name), keys that are not short printable text;
* the magnitude of every number, from the unit its field name ends in (``_m``, ``_deg``,
  ``_mps``, ...) and the platform: an arm's lengths are bounded by an arm's reach, a
  vessel's by the size of the Earth, a unicycle's by how far the robot can drive in the
  longest run. Each bound below says where it comes from; none is float range.

Every problem raises :class:`~setbased.errors.ScenarioError` naming the file, the dotted
field (``obstacles.0.center_m.2``, the path pydantic would report) and the bound.
"""

from __future__ import annotations

import math
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from setbased.errors import ScenarioError

__all__ = [
    "LENGTH_LIMIT_M",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_LIST_LENGTH",
    "MAX_NAME_CHARS",
    "MAX_STRING_CHARS",
    "UNIT_LIMITS",
    "Limit",
    "check_magnitudes",
    "check_structure",
    "limit_for",
]

#: Largest scenario file [bytes]: the built-in files are 1-2 kB; a file of 10 MB is not a
#: hand-written scenario (a listed swarm of 10 000 agents takes about 1 MB).
MAX_FILE_BYTES = 10_000_000
#: Deepest nesting of tables and arrays: the schemas nest at most 4 levels (a polyline's
#: waypoints inside the path inside the file); 16 leaves room, a recursion never happens.
MAX_DEPTH = 16
#: Longest array: 100 000 entries (a polyline or a coastline of 100 000 vertices is 1.6 MB of
#: floats; a longer list is a data file, not a scenario).
MAX_LIST_LENGTH = 100_000
#: Longest ``description`` (a page of text) and longest other string [characters].
MAX_DESCRIPTION_CHARS = 20_000
MAX_STRING_CHARS = 1_000
#: Longest scenario ``name``: it becomes the default output directory ``runs/NAME``.
MAX_NAME_CHARS = 100


@dataclass(frozen=True)
class Limit:
    """A bound ``|value| <= max_abs`` on the fields whose name ends in ``suffix``."""

    suffix: str
    max_abs: float
    reason: str


#: Largest |coordinate|, length or radius [m] per platform.
LENGTH_LIMIT_M: dict[str, Limit] = {
    # The UR5 reaches 0.85 m, the largest industrial arms about 4 m.
    "arm": Limit("_m", 10.0, "beyond 10 m no point, length or offset is in an arm's workspace"),
    # Half the Earth's circumference is 20 004 km.
    "vessel": Limit("_m", 2.0e7, "no two points at sea are farther apart than 20 000 km"),
    # The GTernal's top speed 0.2 m/s over the longest run (36 000 s) is 7.2 km.
    "unicycle": Limit("_m", 1.0e4, "a unicycle cannot drive 10 km in the longest run"),
}

#: Bounds by unit suffix (longest suffix first; ``_m`` is per platform, see above).
UNIT_LIMITS: tuple[Limit, ...] = (
    Limit("_deg_s", 360.0, "yaw and joint rates: ships turn at a few deg/s, one turn per second"),
    Limit("_mps2", 100.0, "10 g: no vehicle or arm in scope accelerates harder"),
    Limit("_radps", 100.0, "unicycles turn at < 4 rad/s, the fastest servo joints at ~10 rad/s"),
    Limit("_radpm", 1000.0, "a sine path's wavenumber: 1000 rad/m is a 6 mm wavelength"),
    Limit("_per_s", 1000.0, "a gain beyond 1000 /s corrects faster than any servo loop"),
    Limit("_mps", 100.0, "the fastest ships sail at ~50 m/s; arms and unicycles are far slower"),
    Limit("_rps", 100.0, "UR5 joints turn at pi rad/s, the fastest servo joints at ~10 rad/s"),
    Limit("_deg", 720.0, "two turns: joints span +-360 deg; larger angles are a units mistake"),
    Limit("_rad", 4.0 * math.pi, "two turns, as for degrees"),
    Limit("_hz", 10_000.0, "the fastest joint servo loops run at 1-8 kHz"),
    # 20 000 km (the vessel length bound) at 2 m/s takes 116 days: no run lasts longer.
    Limit("_s", 1.0e7, "116 days: the longest voyage a scenario can describe"),
)
#: Fields without a unit suffix that are lengths [m] (the vessel sine path's ``length``).
_LENGTH_NAMES = frozenset({"length"})
#: Dimensionless fields (gains, path parameters, direction vectors, counts): 1e6 keeps their
#: squares and products (1e12) far from overflow; counts are bounded by the run budget.
DIMENSIONLESS_LIMIT = 1.0e6
#: Unicode categories no scenario text may contain: control characters (NUL, escape, CR),
#: surrogates, line and paragraph separators (they break the one-line error messages).
_FORBIDDEN_CATEGORIES = frozenset({"Cc", "Cs", "Zl", "Zp"})


def limit_for(field: str, platform: str) -> Limit:
    """The bound on a numeric field ``field`` (its last key, e.g. ``"center_m"``)."""
    if field.endswith("_m") or field in _LENGTH_NAMES:
        return LENGTH_LIMIT_M.get(platform, LENGTH_LIMIT_M["arm"])
    for limit in UNIT_LIMITS:
        if field.endswith(limit.suffix):
            return limit
    return Limit("", DIMENSIONLESS_LIMIT, "dimensionless values")


def check_structure(data: Mapping[str, Any], *, source: str) -> None:
    """Check the shape of a parsed TOML mapping (before the schema sees it).

    Nesting depth, list lengths, string lengths and characters, keys, and the scenario
    ``name`` (it becomes the default output directory ``runs/NAME``).

    Args:
        data: What ``tomllib`` returned.
        source: File path or built-in name, for the error message.

    Raises:
        ScenarioError: naming the field and the bound it breaks.
    """
    name = data.get("name")
    if isinstance(name, str):
        _check_name(name, source)
    _walk(data, (), "", None, source)


def check_magnitudes(data: Mapping[str, Any], *, source: str) -> None:
    """Check every number of a parsed TOML mapping against the bound of its unit.

    Run after the schema, so that a field's own check (e.g. the step count of
    ``duration_s``) reports first; a schema validator that overflows on a huge value is
    caught by :func:`~setbased.scenarios.base.validate_scenario`, which then runs this check
    to name the value.

    Raises:
        ScenarioError: naming the field, its value and the bound with its reason.
    """
    platform = data.get("platform")
    platform = platform if isinstance(platform, str) and platform in LENGTH_LIMIT_M else "?"
    _walk(data, (), "", platform, source)


def _check_name(name: str, source: str) -> None:
    if not name.strip():
        raise ScenarioError(source, "name", "must not be empty")
    if len(name) > MAX_NAME_CHARS:
        raise ScenarioError(source, "name", f"longer than {MAX_NAME_CHARS} characters")
    if any(sep in name for sep in ("/", "\\")) or name.startswith("."):
        # The name is the default output directory runs/NAME: it may not leave runs/.
        raise ScenarioError(
            source, "name", f"must not contain '/' or '\\' nor start with '.' (got {name!r})"
        )


def _dotted(path: tuple[str | int, ...]) -> str:
    return ".".join(str(p) for p in path)


def _walk(
    value: Any, path: tuple[str | int, ...], key: str, platform: str | None, source: str
) -> None:
    """Walk the mapping: shapes and text if ``platform`` is None, else numbers only."""
    if len(path) > MAX_DEPTH:
        raise ScenarioError(source, _dotted(path[:MAX_DEPTH]), f"nested deeper than {MAX_DEPTH}")
    if isinstance(value, Mapping):
        for k, v in value.items():
            if platform is None:
                _check_string(str(k), path, source, limit=MAX_NAME_CHARS, what="key")
            _walk(v, (*path, str(k)), str(k), platform, source)
    elif isinstance(value, list):
        if platform is None and len(value) > MAX_LIST_LENGTH:
            raise ScenarioError(
                source, _dotted(path), f"has {len(value)} entries, more than {MAX_LIST_LENGTH}"
            )
        for i, v in enumerate(value):
            _walk(v, (*path, i), key, platform, source)
    elif platform is not None:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            _check_number(value, path, key, platform, source)
    elif isinstance(value, str):
        limit = MAX_DESCRIPTION_CHARS if key == "description" else MAX_STRING_CHARS
        _check_string(value, path, source, limit=limit, what="text")


def _check_string(
    text: str, path: tuple[str | int, ...], source: str, *, limit: int, what: str
) -> None:
    if len(text) > limit:
        raise ScenarioError(source, _dotted(path), f"{what} longer than {limit} characters")
    for ch in text:
        if ch not in "\n\t" and unicodedata.category(ch) in _FORBIDDEN_CATEGORIES:
            raise ScenarioError(
                source, _dotted(path), f"{what} contains the control character {ch!r}"
            )


def _check_number(
    value: float, path: tuple[str | int, ...], key: str, platform: str, source: str
) -> None:
    field = _dotted(path)
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(source, field, f"must be finite (got {value})")
    limit = limit_for(key, platform)
    if abs(value) > limit.max_abs:
        shown = f"{value:.6g}" if isinstance(value, float) else _int_text(value)
        raise ScenarioError(source, field, f"|{shown}| exceeds {limit.max_abs:g} ({limit.reason})")


def _int_text(value: int) -> str:
    if abs(value) < 10**20:
        return str(value)
    return f"an integer of about {int(abs(value).bit_length() * math.log10(2)) + 1} digits"
