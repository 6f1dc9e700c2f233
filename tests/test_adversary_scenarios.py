"""Regression tests from attacking scenario files as a new user would (arm controllers,
model files)."""

import re
from pathlib import Path

import pytest

from setbased.cli.main import main
from setbased.errors import ScenarioError
from setbased.scenarios import load_scenario
from setbased.scenarios.base import _builtin_dir


def _ur5_column(tmp_path: Path, controller: str) -> Path:
    """ur5-column with its [controller] table replaced by a top-level ``controller``."""
    text = (_builtin_dir() / "ur5-column.toml").read_text()
    text = re.sub(r"\n\[controller\]\n(?:[^\[\n][^\n]*\n?)*", "\n", text)
    text = text.replace("description", f"controller = {controller}\ndescription", 1)
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("controller", ['"none"', '"vo"', '"bogus"', "3", "[1]"])
def test_unknown_arm_controller_is_one_plain_line(tmp_path, controller):
    with pytest.raises(ScenarioError) as info:
        load_scenario(_ur5_column(tmp_path, controller))
    err = info.value
    assert err.field == "controller", err
    assert "'mink'" in err.problem, err
    assert "ControllerConfig" not in str(err), err
    assert "more problem" not in str(err), err


@pytest.mark.parametrize("name", ['"mink"', '"setbased"'])
def test_arm_controller_names_still_load(tmp_path, name):
    assert load_scenario(_ur5_column(tmp_path, name)).controller_name == name.strip('"')


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("band_m = 0.005", "band_m = -1", "controller.band_m"),
        ("band_m = 0.005", "bnd_m = 1", "controller.bnd_m"),
    ],
)
def test_a_bad_controller_table_names_its_key_not_the_union_branch(tmp_path, old, new, field):
    path = tmp_path / "s.toml"
    path.write_text((_builtin_dir() / "ur5-column.toml").read_text().replace(old, new))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == field, info.value
    assert "more problem" not in str(info.value)


@pytest.mark.parametrize("suffix", ["", ".txt", ".MJCF"])
def test_a_model_file_of_another_kind_is_one_line_without_mujocos_warning(tmp_path, capfd, suffix):
    model = tmp_path / f"robot{suffix}"
    model.write_text("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    text = (_builtin_dir() / "ur5-column-mj.toml").read_text()
    path = tmp_path / "s.toml"
    path.write_text(text.replace('name = "ur5"', f'file = "{model}"', 1))
    assert main(["validate", str(path)]) == 2
    err = capfd.readouterr().err  # capfd: MuJoCo's C warnings bypass sys.stderr
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "not an MJCF (.xml) or URDF (.urdf) file" in lines[0]


def test_a_self_collision_pair_of_one_body_is_a_schema_error(tmp_path):
    text = (_builtin_dir() / "arm7-moving.toml").read_text()
    path = tmp_path / "s.toml"
    path.write_text(text.replace('[["link1", "link6"]', '[["link1", "link1"]', 1))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == "model.self_collision"
    assert "with itself" in info.value.problem
