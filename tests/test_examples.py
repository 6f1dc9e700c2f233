"""Every example runs headless in seconds (STYLE habit 15)."""

import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(path), run_name="__main__")
    assert capsys.readouterr().out.strip(), "an example should say what it did"


def test_core_example_avoids_and_converges():
    module = runpy.run_path(str(EXAMPLES[0].parent / "core_point_robot.py"))
    result = module["main"]()
    assert result["goal_error_m"] < 1e-3
    assert result["closest_m"] >= result["radius_m"] - 1e-6
    assert result["mode_switches"] >= 2
