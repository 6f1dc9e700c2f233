"""export-robotarium: flat numpy-only files, the library's controller, the rps protocol."""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from setbased.cli.main import main
from setbased.errors import InvalidParameterError
from setbased.multiagent.export import CONTROLLER_MODULE, export_robotarium
from setbased.multiagent.kernel import SwarmController
from setbased.multiagent.setup import build
from setbased.scenarios import load_scenario
from setbased.sim.multiagent import simulate
from tests.multiagent.fake_rps import write_fake_rps

ALLOWED = {
    "numpy",
    "rps",
    "setbased_controller",
    "argparse",
    "sys",
    "typing",
    "__future__",
    "math",
    "dataclasses",
}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    files = export_robotarium(load_scenario("robotarium-straight-4"), out)
    assert [f.name for f in files] == ["main.py", CONTROLLER_MODULE]
    return out


def test_exported_files_are_flat_numpy_only_python_310(exported):
    for name in ("main.py", CONTROLLER_MODULE):
        tree = ast.parse((exported / name).read_text(), feature_version=(3, 10))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                roots = {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                roots = {(node.module or "").split(".")[0]}
            else:
                continue
            assert roots <= ALLOWED, (name, roots)


def test_exported_controller_agrees_with_the_library(exported, monkeypatch):
    spec = importlib.util.spec_from_file_location("exported_ctrl", exported / CONTROLLER_MODULE)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "exported_ctrl", mod)
    spec.loader.exec_module(mod)
    s = build(load_scenario("robotarium-straight-4"))
    theirs = mod.SwarmController(
        mod.PathArrays(
            **{k: getattr(s.path_arrays, k) for k in s.path_arrays.__dataclass_fields__}
        ),
        mod.ControllerParams(**s.params.__dict__),
        s.theta0,
    )
    ours = SwarmController(s.path_arrays, s.params, s.theta0)
    run = simulate(load_scenario("robotarium-straight-4"))
    for k in range(0, 600):
        a, b = ours.step(run.poses[k]), theirs.step(run.poses[k])
        np.testing.assert_array_equal(a.dxi, b.dxi)
        np.testing.assert_array_equal(a.active, b.active)


def test_main_runs_end_to_end_against_a_fake_rps(exported, tmp_path):
    root = write_fake_rps(tmp_path / "fake")
    log = tmp_path / "log.json"
    env = dict(os.environ, PYTHONPATH=f"{root}{os.pathsep}{exported}", FAKE_RPS_LOG=str(log))
    proc = subprocess.run(
        [sys.executable, str(exported / "main.py"), "--fast"],
        cwd=exported,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(log.read_text())
    run = simulate(load_scenario("robotarium-straight-4"))
    steps = run.dxi.shape[0]
    assert data["steps"] == data["get_poses"] == data["set_velocities"] == steps
    assert data["debug"] == 1
    assert data["show_figure"] is False
    assert data["sim_in_real_time"] is False
    # the fake integrates like the library's simulator: same final poses
    np.testing.assert_allclose(np.array(data["final_poses"]), run.poses[-1], atol=1e-9)


def _scenario(**update):
    return load_scenario("robotarium-straight-4").model_copy(update=update)


def test_refuses_more_than_20_robots(tmp_path):
    sc = load_scenario("robotarium-antipodal-8")
    sc = sc.model_copy(update={"generator": sc.generator.model_copy(update={"agents": 21})})
    with pytest.raises(InvalidParameterError, match="at most 20"):
        export_robotarium(sc, tmp_path)
    assert not (tmp_path / "main.py").exists()


def test_refuses_paths_leaving_the_arena(tmp_path):
    sc = _scenario()
    agents = list(sc.agents)
    agents[0] = agents[0].model_copy(
        update={"path": agents[0].path.model_copy(update={"end_m": (1.58, 0.5)})}
    )
    with pytest.raises(InvalidParameterError, match=r"agents\[0\].path.*leaves the arena"):
        export_robotarium(sc.model_copy(update={"agents": agents}), tmp_path)


def test_refuses_close_initial_poses_and_paper_radius(tmp_path, capsys):
    sc = load_scenario("robotarium-antipodal-8")
    sc = sc.model_copy(update={"generator": sc.generator.model_copy(update={"radius_m": 0.55})})
    with pytest.raises(InvalidParameterError, match=r"start closer than 0\.5 m"):
        export_robotarium(sc, tmp_path)
    assert main(["export-robotarium", "robotarium-straight-4-paper", "--out", str(tmp_path)]) == 2
    assert "safe_radius_m" in capsys.readouterr().err
    assert main(["export-robotarium", "swarm-crossing", "--out", str(tmp_path)]) == 2
