"""`setbased bench arm-model` prints one JSON object (figures reported, never asserted)."""

from __future__ import annotations

import json

import pytest

from setbased.cli.main import main


def test_bench_arm_model_prints_one_json_object(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("mink")
    assert main(["bench", "arm-model", "--steps", "1", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out.strip())
    keys = {"median_us", "p99_us", "steps", "pairs_200", "mink_step_median_us"}
    assert keys <= set(figures)
    assert figures["pairs_10"] == 10
    assert figures["pairs_200"] == 200
    assert figures["placements"] == 1
