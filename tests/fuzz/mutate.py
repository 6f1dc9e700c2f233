"""Seeded mutations of the built-in scenario files, and the CLI's contract for any input.

A mutation takes a built-in scenario (parsed TOML), changes one thing the way a careless
user or a broken generator would (a type swap, an extreme number, an empty or huge array,
unicode, a missing or extra key, deep nesting, a non-UTF-8 byte, a truncated file) and
writes a file. :func:`check_contract` runs ``setbased`` on it in-process and asserts the
contract: exit 0, or exit 2 with exactly one line of at most :data:`MAX_LINE` characters
that starts with ``setbased: error:``; never a traceback, never exit 1.

Run as a script for a large campaign (``python -m tests.fuzz.mutate --count 600``); the
test suite runs a small seeded sample (``tests/test_bad_input_fuzz.py``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import re
import sys
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from setbased.cli.main import main
from setbased.scenarios import builtin_scenarios

#: Longest error line the contract allows [characters].
MAX_LINE = 400

EXTREME_NUMBERS: tuple[Any, ...] = (
    1e308,
    -1e308,
    1e200,
    9223372036854775807,
    -9223372036854775808,
    0,
    -0.0,
    5e-324,
    1e-300,
    math.nan,
    math.inf,
    -math.inf,
    -1,
    2**40,
)
ODD_STRINGS: tuple[str, ...] = (
    "",
    "\x00",
    "a\x00b",
    "é",
    "🚢⚓",
    "\u202eevil",
    "x" * 200_000,
    "../../etc",
    "/abs",
    "line\nbreak",
    "\x1b[31mred",
    "名前",
)


@dataclass(frozen=True)
class Mutant:
    """One mutated scenario: what was changed (for the report) and the file's bytes."""

    kind: str
    base: str
    where: str
    data: bytes


# ---------------------------------------------------------------- TOML writer (inline form)


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(type(value))


def to_toml(data: dict[str, Any]) -> str:
    """TOML text of ``data``: one ``key = value`` line per top-level key, inline tables."""
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in data.items())


# ---------------------------------------------------------------- mutations


def _leaves(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [path] if path else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _leaves(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _leaves(v, (*path, i))
    return out


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        data = data[p]
    return data


def _set(data: Any, path: tuple[Any, ...], value: Any) -> None:
    _get(data, path[:-1])[path[-1]] = value


def _delete(data: Any, path: tuple[Any, ...]) -> None:
    parent = _get(data, path[:-1])
    del parent[path[-1]]


def _where(path: tuple[Any, ...]) -> str:
    return ".".join(str(p) for p in path)


def _numeric_paths(data: Any) -> list[tuple[Any, ...]]:
    return [
        p
        for p in _leaves(data)
        if isinstance(_get(data, p), (int, float)) and not isinstance(_get(data, p), bool)
    ]


def _pick(rng: np.random.Generator, items: list[Any]) -> Any:
    return items[int(rng.integers(len(items)))]


def _swap_type(rng: np.random.Generator, data: dict[str, Any]) -> str:
    path = _pick(rng, _leaves(data))
    choices: list[Any] = ["text", 1, 1.5, True, [], [1, 2], {"x": 1}, [[1.0]], {}]
    _set(data, path, _pick(rng, choices))
    return _where(path)


def _extreme_number(rng: np.random.Generator, data: dict[str, Any]) -> str:
    paths = _numeric_paths(data) or _leaves(data)
    path = _pick(rng, paths)
    _set(data, path, _pick(rng, list(EXTREME_NUMBERS)))
    return _where(path)


def _scale_number(rng: np.random.Generator, data: dict[str, Any]) -> str:
    path = _pick(rng, _numeric_paths(data) or _leaves(data))
    value = _get(data, path)
    factor = float(10.0 ** rng.integers(-12, 13)) * _pick(rng, [1.0, -1.0])
    _set(data, path, float(value) * factor if isinstance(value, (int, float)) else factor)
    return _where(path)


def _empty_array(rng: np.random.Generator, data: dict[str, Any]) -> str:
    lists = [p for p in _leaves(data) if isinstance(_get(data, p), list)]
    path = _pick(rng, lists or _leaves(data))
    _set(data, path, [])
    return _where(path)


def _huge_array(rng: np.random.Generator, data: dict[str, Any]) -> str:
    lists = [p for p in _leaves(data) if isinstance(_get(data, p), list)]
    path = _pick(rng, lists or _leaves(data))
    size = int(_pick(rng, [1000, 150_000]))
    item = _get(data, path)[0] if lists and _get(data, path) else 0.5
    _set(data, path, [item] * size)
    return _where(path)


def _nested_array(rng: np.random.Generator, data: dict[str, Any]) -> str:
    path = _pick(rng, _leaves(data))
    _set(data, path, f"{_NESTED}{int(_pick(rng, [20, 3000]))}")  # expanded in the text
    return _where(path)


_NESTED = "@nested-array-depth-"


def _expand_nested(text: str) -> str:
    def deep(match: re.Match[str]) -> str:
        depth = int(match.group(1))
        return "[" * depth + "1.0" + "]" * depth

    return re.sub(f'"{_NESTED}(\\d+)"', deep, text)


def _unicode(rng: np.random.Generator, data: dict[str, Any]) -> str:
    strings = [p for p in _leaves(data) if isinstance(_get(data, p), str)]
    path = _pick(rng, strings or _leaves(data))
    _set(data, path, _pick(rng, list(ODD_STRINGS)))
    return _where(path)


def _missing_key(rng: np.random.Generator, data: dict[str, Any]) -> str:
    keyed = [p for p in _leaves(data) if isinstance(_get(data, p[:-1]), dict)]
    path = _pick(rng, keyed)
    _delete(data, path)
    return _where(path)


def _extra_key(rng: np.random.Generator, data: dict[str, Any]) -> str:
    tables = [()] + [p for p in _leaves(data) if isinstance(_get(data, p), dict)]
    path = _pick(rng, tables)
    key = _pick(rng, ["bogus", "Name", "duration", "dt", "x\x00"])
    _get(data, path)[key] = 1
    return _where((*path, key))


def _platform(rng: np.random.Generator, data: dict[str, Any]) -> str:
    data["platform"] = _pick(rng, [{"x": 1}, [1], 3, "p" * 200_000, "ARM", "vessel", "arm"])
    return "platform"


TREE_MUTATIONS: dict[str, Callable[[np.random.Generator, dict[str, Any]], str]] = {
    "type-swap": _swap_type,
    "extreme-number": _extreme_number,
    "scaled-number": _scale_number,
    "empty-array": _empty_array,
    "huge-array": _huge_array,
    "nested-array": _nested_array,
    "unicode": _unicode,
    "missing-key": _missing_key,
    "extra-key": _extra_key,
    "platform": _platform,
}
BYTE_MUTATIONS = ("latin1-byte", "truncated", "empty-file")


def builtin_data() -> dict[str, dict[str, Any]]:
    """The parsed built-in scenarios by name."""
    return {s.name: tomllib.loads(s.path.read_text()) for s in builtin_scenarios()}


def mutants(seed: int, count: int) -> list[Mutant]:
    """``count`` seeded mutants, cycling over the built-in scenarios and mutation kinds."""
    rng = np.random.default_rng(seed)
    bases = builtin_data()
    names = sorted(bases)
    kinds = [*TREE_MUTATIONS, *BYTE_MUTATIONS]
    out: list[Mutant] = []
    for i in range(count):
        base = names[i % len(names)]
        kind = kinds[(i // len(names) + i) % len(kinds)]
        data = json.loads(json.dumps(bases[base]))  # deep copy
        if kind in TREE_MUTATIONS:
            where = TREE_MUTATIONS[kind](rng, data)
            text = _expand_nested(to_toml(data)).encode("utf-8", errors="surrogatepass")
        else:
            text, where = _byte_mutation(rng, kind, to_toml(data).encode())
        out.append(Mutant(kind=kind, base=base, where=where, data=text))
    return out


def _byte_mutation(rng: np.random.Generator, kind: str, text: bytes) -> tuple[bytes, str]:
    if kind == "latin1-byte":
        at = int(rng.integers(len(text)))
        return text[:at] + b"\xe9" + text[at:], f"byte {at}"
    if kind == "truncated":
        at = int(rng.integers(1, len(text)))
        return text[:at], f"cut at {at}"
    return b"", "whole file"


# ---------------------------------------------------------------- the contract


@dataclass(frozen=True)
class Outcome:
    """What one CLI call did."""

    code: int
    out: str
    err: str


def run_cli(argv: list[str]) -> Outcome:
    """Run ``setbased argv`` in-process, capturing stdout, stderr and the exit status."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse usage errors
            code = int(exc.code or 0)
        except Exception:  # an exception that escaped main(): the console script's traceback
            err.write(traceback.format_exc())
            code = 1
    return Outcome(code, out.getvalue(), err.getvalue())


def contract_violation(outcome: Outcome) -> str | None:
    """None if ``outcome`` keeps the contract, else what is wrong."""
    if outcome.code == 0:
        return None if not outcome.err.strip() else f"exit 0 but stderr {outcome.err[:200]!r}"
    if outcome.code != 2:
        return f"exit {outcome.code}: {outcome.err[-300:]!r}"
    lines = [line for line in outcome.err.splitlines() if line.strip()]
    if len(lines) != 1:
        return f"{len(lines)} lines on stderr: {outcome.err[:300]!r}"
    if "Traceback" in outcome.err or not re.match(r"setbased( [a-z-]+)?: error: ", lines[0]):
        return f"not a one-line error: {lines[0][:300]!r}"
    if len(lines[0]) > MAX_LINE:
        return f"error line of {len(lines[0])} characters"
    return None


def check_mutant(
    mutant: Mutant, directory: Path, command: str = "validate", *, figures: bool = False
) -> Outcome:
    """Write ``mutant`` into ``directory`` and run ``setbased <command>`` on it."""
    path = directory / f"{mutant.base}-{mutant.kind}.toml"
    path.write_bytes(mutant.data)
    argv = [command, str(path)]
    if command == "run":
        argv += ["--out", str(directory / "out" / path.stem)]
        argv += [] if figures else ["--no-figures"]
    return run_cli(argv)


def argument_mutants(seed: int, count: int, directory: Path) -> list[list[str]]:
    """``count`` seeded odd command lines: odd paths, odd ``--out``, odd numbers, odd flags.

    Every one is either invalid or cheap (the valid runs use the short robotarium-sine-3).
    """
    rng = np.random.default_rng(seed)
    taken = directory / "a-file"
    taken.write_text("not a directory")
    outs = [
        str(taken),
        str(taken / "under" / "it"),
        "/sys/setbased-fuzz",
        "x" * 300,
        "a\x00b",
        str(directory / "fresh" / "deep"),
        "",
    ]
    scenarios = ["robotarium-sine-3", "no-such", "x" * 5000, "a\x00b", "", ".", str(taken)]
    numbers = ["0", "-1", "1", "x", "1e3", "99999999999", "", "2.5", "\u00e9"]
    argvs: list[list[str]] = []
    for _ in range(count):
        kind = int(rng.integers(6))
        if kind == 0:
            argvs.append(["run", _pick(rng, scenarios), "--out", _pick(rng, outs), "--no-figures"])
        elif kind == 1:
            argvs.append(["validate", _pick(rng, scenarios)])
        elif kind == 2:
            target = _pick(rng, ["ur5-column", "vessel", "unicycle-crowd", "teapot", ""])
            flag = _pick(rng, ["--steps", "--agents"])
            argvs.append(["bench", target, flag, _pick(rng, numbers), "--steps", "0"])
        elif kind == 3:
            argvs.append(["export-robotarium", _pick(rng, scenarios), "--out", _pick(rng, outs)])
        elif kind == 4:
            argvs.append(["robotarium-check", _pick(rng, [*outs, *scenarios])])
        else:
            argvs.append(_pick(rng, [["--bogus"], ["run"], [], ["list", "extra"], ["-vvvv"]]))
    return argvs


def _campaign(seed: int, count: int, directory: Path, run_valid: bool, figures: bool) -> int:
    failures = 0
    codes: Counter[tuple[str, int]] = Counter()
    for mutant in mutants(seed, count):
        outcome = check_mutant(mutant, directory)
        if outcome.code == 0 and run_valid:
            outcome = check_mutant(mutant, directory, "run", figures=figures)
        codes[(mutant.kind, outcome.code)] += 1
        problem = contract_violation(outcome)
        if problem:
            failures += 1
            print(f"FAIL {mutant.base} {mutant.kind} at {mutant.where}: {problem}")
    for argv in argument_mutants(seed, count // 4, directory):
        outcome = run_cli(argv)
        codes[("arguments", outcome.code)] += 1
        problem = contract_violation(outcome)
        if problem:
            failures += 1
            print(f"FAIL arguments {argv!r:.200}: {problem}")
    for (kind, code), n in sorted(codes.items()):
        print(f"{kind:>15} exit {code}: {n}")
    print(f"{count} mutants and {count // 4} command lines, {failures} contract violations")
    return failures


if __name__ == "__main__":  # pragma: no cover - the large campaign, run by hand
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--count", type=int, default=600)
    parser.add_argument("--dir", type=Path, default=Path("/tmp/setbased-fuzz"))
    parser.add_argument("--run", action="store_true", help="also run the mutants that validate")
    parser.add_argument("--figures", action="store_true", help="with --run: write the figures")
    ns = parser.parse_args()
    ns.dir.mkdir(parents=True, exist_ok=True)
    sys.exit(1 if _campaign(ns.seed, ns.count, ns.dir, ns.run, ns.figures) else 0)
