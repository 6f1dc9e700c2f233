"""The README's bring-your-own-robot snippets run: the Python loop and the scenario file."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import numpy as np
import pytest

from setbased.scenarios import load_scenario

ROOT = Path(__file__).parents[2]


def _section() -> str:
    text = (ROOT / "README.md").read_text()
    return text.split("## Bring your own robot", 1)[1].split("\n## ", 1)[0]


def test_readme_python_snippet_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    from setbased.arm.mjrobots import arm7_mjcf

    scene = runpy.run_path(str(ROOT / "examples" / "arm_own_robot.py"))["SCENE"]
    (tmp_path / "my_robot.xml").write_text(arm7_mjcf().replace("</worldbody>", scene, 1))
    code = re.findall(r"```python\n(.*?)```", _section(), flags=re.S)[0]
    namespace: dict[str, object] = {}
    exec(compile(code, "README", "exec"), namespace)
    record = namespace["record"]
    assert record.position_error_m < 0.02  # type: ignore[attr-defined]
    assert np.all(record.pair_distance_m >= 0.03 - 1e-3)  # type: ignore[attr-defined]


def test_readme_scenario_snippet_validates(tmp_path: Path) -> None:
    toml = re.findall(r"```toml\n(.*?)```", _section(), flags=re.S)[0]
    path = tmp_path / "my.toml"
    path.write_text(toml)
    scenario = load_scenario(path)
    assert scenario.model.file == str(tmp_path / "my_robot.urdf")
    assert scenario.model.obstacles[0].kind == "box"
