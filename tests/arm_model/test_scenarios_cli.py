"""Model-file arm scenarios through the CLI: validate rejects bad models with one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from setbased.arm.mjrobots import arm7_mjcf
from setbased.cli.main import main
from setbased.errors import ScenarioError
from setbased.scenarios import load_scenario

_BASE = """platform = "arm"
name = "custom"
duration_s = 0.2
[model]
file = "{file}"
ee_site = "{site}"
start_q_rad = [{q}]
{extra}
[[model.obstacles]]
kind = "sphere"
name = "ball"
center_m = [{center}]
radius_m = 0.05
[task]
goal_m = [0.3, 0.0, 0.6]
"""

_Q = "0.0, 0.3, 0.0, 1.5, 0.0, 0.5, 0.0"


def _write(
    tmp_path: Path,
    *,
    file: str = "robot.xml",
    site: str = "ee",
    q: str = _Q,
    center: str = "0.6, 0.5, 0.6",
    extra: str = "",
) -> Path:
    (tmp_path / "robot.xml").write_text(arm7_mjcf())
    path = tmp_path / "scenario.toml"
    path.write_text(_BASE.format(file=file, site=site, q=q, center=center, extra=extra))
    return path


def _one_line(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = main(list(argv))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err
    return code, lines[0] if len(lines) == 1 else err


def test_a_valid_custom_file_runs(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _write(tmp_path)  # the model path is relative to the scenario file
    assert main(["validate", str(path)]) == 0
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["pairs"] == 7
    assert metrics["safe_set_violations"] == 0
    capsys.readouterr()


@pytest.mark.parametrize(
    ("kwargs", "fragments"),
    [
        ({"file": "missing.xml"}, ("missing.xml", "no such file")),
        ({"site": "nosuch"}, ("model.ee_site", "nosuch")),
        ({"extra": 'obstacle_geoms = ["ghost"]'}, ("model.obstacle_geoms", "ghost")),
        ({"extra": 'self_collision = [["link1", "elbow"]]'}, ("self_collision", "elbow")),
        ({"center": "0.0, 0.0, 0.5"}, ("in collision", "ball")),
        ({"q": "0.0, 0.3"}, ("start_q_rad",)),
    ],
)
def test_validate_rejects_with_one_line(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    kwargs: dict[str, str],
    fragments: tuple[str, ...],
) -> None:
    path = _write(tmp_path, **kwargs)
    code, line = _one_line(capsys, "validate", str(path))
    assert code == 2
    assert line.startswith("setbased: error: ")
    for fragment in fragments:
        assert fragment in line, line


def test_a_model_that_does_not_compile(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _write(tmp_path)
    (tmp_path / "robot.xml").write_text("<mujoco><worldbody><geom type='nosuch'/></mujoco>")
    code, line = _one_line(capsys, "validate", str(path))
    assert code == 2
    assert "robot.xml" in line


def test_schema_rejects_unknown_keys(tmp_path: Path) -> None:
    path = _write(tmp_path, extra="colour = 3")
    with pytest.raises(ScenarioError, match=r"model\.colour"):
        load_scenario(path)


@pytest.mark.parametrize("name", ["arm7-shelf", "arm7-moving", "ur5-column-mj"])
def test_builtin_scenarios_validate(capsys: pytest.CaptureFixture[str], name: str) -> None:
    assert main(["validate", name]) == 0
    assert "valid arm scenario" in capsys.readouterr().out


def test_panda_from_example_robot_data(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from setbased.arm.mjrobots import panda_urdf_path
    from setbased.errors import SetbasedError

    try:
        panda_urdf_path()
    except SetbasedError:
        pytest.skip("the panda extra (example-robot-data) is not installed")
    assert main(["validate", "panda-crate"]) == 0
    sc = load_scenario("panda-crate")
    from setbased.sim import arm_model

    short = sc.model_copy(update={"duration_s": 0.4})
    result = arm_model.simulate(short)
    assert result.q.shape[1] == 7
    assert len(result.pair_names) > 20
    capsys.readouterr()


def test_model_geoms_and_mesh_files_are_obstacles(tmp_path: Path) -> None:
    xml = arm7_mjcf().replace(
        "</worldbody>",
        '<geom name="post" type="cylinder" size="0.03 0.3" pos="-0.5 0.4 0.3"/></worldbody>',
        1,
    )
    (tmp_path / "robot.xml").write_text(xml)
    (tmp_path / "rock.obj").write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    path = tmp_path / "scenario.toml"
    text = _BASE.format(file="robot.xml", site="ee", q=_Q, center="0.6, 0.5, 0.6", extra="")
    text = text.replace("[[model.obstacles]]", 'obstacle_geoms = ["post"]\n[[model.obstacles]]', 1)
    text = text.replace(
        "[task]",
        '[[model.obstacles]]\nkind = "mesh"\nname = "rock"\nfile = "rock.obj"\n'
        "center_m = [-0.4, -0.4, 0.5]\n[task]",
    )
    path.write_text(text)
    sc = load_scenario(path)
    from setbased.sim import arm_model

    scene = arm_model.build_scene(sc)
    names = {p.name.split("|")[1] for p in scene.pairs}
    assert names == {"ball", "rock", "post"}
    arm_model.check(sc)
