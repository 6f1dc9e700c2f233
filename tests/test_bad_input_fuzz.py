"""A small seeded sample of the mutation fuzzer (``tests/fuzz/mutate.py``) in the suite.

60 mutants cycle over every built-in scenario and every mutation kind; each goes through
``setbased validate`` and must keep the contract (exit 0, or exit 2 with one short line).
The large campaign is ``python -m tests.fuzz.mutate --count 600 [--run]``.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from setbased.scenarios import builtin_scenarios
from tests.fuzz.mutate import (
    BYTE_MUTATIONS,
    TREE_MUTATIONS,
    argument_mutants,
    check_mutant,
    contract_violation,
    mutants,
    run_cli,
)

SAMPLE = 60


def test_mutated_scenarios_keep_the_contract(tmp_path: Path) -> None:
    sample = mutants(seed=2026, count=SAMPLE)
    codes: Counter[int] = Counter()
    failures = []
    for mutant in sample:
        outcome = check_mutant(mutant, tmp_path)
        codes[outcome.code] += 1
        problem = contract_violation(outcome)
        if problem:
            failures.append(f"{mutant.base} {mutant.kind} at {mutant.where}: {problem}")
    assert not failures, "\n".join(failures)
    # The sample exercised what it claims: every built-in, every kind, both outcomes.
    assert {m.base for m in sample} == {s.name for s in builtin_scenarios()}
    assert {m.kind for m in sample} == {*TREE_MUTATIONS, *BYTE_MUTATIONS}
    assert codes[2] >= SAMPLE // 2, codes
    assert codes[0] >= 3, codes


def test_a_mutant_that_validates_also_runs(tmp_path: Path) -> None:
    """The first valid mutant of a short built-in runs to the end (or exits 2, one line)."""
    ran = 0
    for mutant in mutants(seed=5, count=200):
        if mutant.base != "robotarium-sine-3" or check_mutant(mutant, tmp_path).code != 0:
            continue
        outcome = check_mutant(mutant, tmp_path, "run")
        assert contract_violation(outcome) is None, (mutant.kind, mutant.where, outcome)
        ran += 1
        if ran == 1:
            break
    assert ran == 1


def test_odd_command_lines_keep_the_contract(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # relative --out arguments land here, not in the checkout
    argvs = argument_mutants(seed=2026, count=40, directory=tmp_path)
    failures = []
    codes: Counter[int] = Counter()
    for argv in argvs:
        outcome = run_cli(argv)
        codes[outcome.code] += 1
        problem = contract_violation(outcome)
        if problem:
            failures.append(f"{argv!r:.200}: {problem}")
    assert not failures, "\n".join(failures)
    assert {argv[0] for argv in argvs if argv} >= {"run", "validate", "bench", "export-robotarium"}
    assert codes[2] >= 30, codes
