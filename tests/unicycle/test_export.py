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
from setbased.scenarios import load_scenario
from setbased.scenarios.unicycle import ControllerOverrides
from setbased.sim.robotarium import (
    CONTROLLER_MODULE,
    START_ERROR_HEADING_RAD,
    START_ERROR_XY_M,
    export_robotarium,
    perturbed_start,
)
from setbased.sim.unicycle import simulate
from setbased.unicycle.kernel import FleetKernel
from setbased.unicycle.setup import build
from tests.unicycle.fake_rps import write_fake_rps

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
    theirs = mod.FleetKernel(
        mod.PathArrays(
            **{k: getattr(s.path_arrays, k) for k in s.path_arrays.__dataclass_fields__}
        ),
        mod.ControllerParams(**s.params.__dict__),
        s.theta0,
    )
    ours = FleetKernel(s.path_arrays, s.params, s.theta0)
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
    gen = sc.generator.model_copy(update={"agents": 21, "radius_m": 0.9})
    sc = sc.model_copy(update={"generator": gen})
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
    with pytest.raises(InvalidParameterError) as err:
        export_robotarium(sc, tmp_path)
    # generated agents: the generator field, 1-based agents in words, 0-based indices
    assert err.value.field == "generator"
    assert "agents 1 and 2 (agents[0], agents[1]) start 0.421 m apart" in str(err.value)
    assert "closer than 0.5 m" in str(err.value)
    assert "generator.radius_m" in str(err.value)
    assert main(["export-robotarium", "robotarium-straight-4-paper", "--out", str(tmp_path)]) == 2
    assert "preset: only today's robot" in capsys.readouterr().err
    small = _scenario(controller=ControllerOverrides(safe_radius_m=0.15))
    with pytest.raises(InvalidParameterError, match=r"controller\.safe_radius_m.*0\.185"):
        export_robotarium(small, tmp_path)
    assert main(["export-robotarium", "swarm-crossing", "--out", str(tmp_path)]) == 2


def _run_main(exported, tmp_path, *args):
    root = write_fake_rps(tmp_path / "fake")
    log = tmp_path / "log.json"
    env = dict(os.environ, PYTHONPATH=f"{root}{os.pathsep}{exported}", FAKE_RPS_LOG=str(log))
    proc = subprocess.run(
        [sys.executable, str(exported / "main.py"), *args],
        cwd=exported,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(log.read_text())


def test_plain_main_shows_the_figure_in_real_time(exported, tmp_path):
    # (--fast passing False / False is checked in test_main_runs_end_to_end_against_a_fake_rps)
    data = _run_main(exported, tmp_path)
    assert data["show_figure"] is True
    assert data["sim_in_real_time"] is True


def test_refuses_presets_other_than_todays_robot(tmp_path, capsys):
    # the paper preset with today's radii: it used to export, judged as a GRITSBot
    sc = load_scenario("robotarium-straight-4-paper")
    sc = sc.model_copy(
        update={
            "controller": sc.controller.model_copy(
                update={"safe_radius_m": 0.2, "mode_radius_m": 0.55}
            )
        }
    )
    with pytest.raises(InvalidParameterError, match=r"only today's robot.*'gternal'") as err:
        export_robotarium(sc, tmp_path)
    assert err.value.field == "preset"
    assert not (tmp_path / "main.py").exists()


def test_perturbed_start_is_seeded_and_within_the_tolerance():
    s = build(load_scenario("robotarium-straight-4"))
    a, b, c = perturbed_start(s, 3), perturbed_start(s, 3), perturbed_start(s, 4)
    np.testing.assert_array_equal(a.poses0, b.poses0)
    assert not np.array_equal(a.poses0, c.poses0)
    dxy = np.abs(a.poses0[:2] - s.poses0[:2])
    dth = np.abs(np.remainder(a.poses0[2] - s.poses0[2] + np.pi, 2 * np.pi) - np.pi)
    assert 0.0 < dxy.max() <= START_ERROR_XY_M
    assert 0.0 < dth.max() <= START_ERROR_HEADING_RAD
    np.testing.assert_array_equal(a.theta0, s.theta0)


def test_export_verifies_perturbed_starts(tmp_path):
    # the former antipodal-8 (0.75 m circle, 22.5 deg): accepted from the exact start, but
    # rejected from some placements within +-2 cm / +-0.1 rad
    sc = load_scenario("robotarium-antipodal-8")
    sc = sc.model_copy(
        update={
            "duration_s": 75.0,
            "controller": type(sc.controller)(),
            "generator": sc.generator.model_copy(update={"radius_m": 0.75, "rotation_deg": 22.5}),
        }
    )
    export_robotarium(sc, tmp_path / "exact", verify_seeds=0)
    with pytest.raises(InvalidParameterError, match=r"perturbed start seed \d .*rejected"):
        export_robotarium(sc, tmp_path / "perturbed")
    assert not (tmp_path / "perturbed" / "main.py").exists()


@pytest.mark.parametrize(
    "name", ["robotarium-straight-4", "robotarium-sine-3", "robotarium-antipodal-8"]
)
def test_todays_builtins_export_over_perturbed_starts(name, tmp_path):
    files = export_robotarium(load_scenario(name), tmp_path)  # raises if any start is rejected
    assert [f.name for f in files] == ["main.py", CONTROLLER_MODULE]


def test_unwritable_output_directory_is_an_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(InvalidParameterError, match="cannot write"):
        export_robotarium(load_scenario("robotarium-straight-4"), blocker / "x", verify=False)
    code = main(["export-robotarium", "robotarium-straight-4", "--out", str(blocker / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert str(blocker / "x") in err
    assert "Traceback" not in err


def test_a_crowd_with_the_extension_exports_and_runs_unchanged(tmp_path):
    from setbased.sim.unicycle import robotarium_verdict
    from setbased.unicycle.crowds import random_arena_crowd

    # 8 agents that the paper's method brought inside R_s 120 times (measured velocities)
    sc, _ = random_arena_crowd(
        np.random.default_rng(39), n_agents=8, preset="gternal", velocities="measured"
    )
    out = tmp_path / "upload"
    export_robotarium(sc, out, verify=False)  # judged below on the simulated run
    literal = (out / "main.py").read_text()
    assert "'crowd': True" in literal
    assert "'arena_m': (-1.6, 1.6, -1.0, 1.0)" in literal
    root = write_fake_rps(tmp_path / "fake")
    log = tmp_path / "log.json"
    env = dict(os.environ, PYTHONPATH=f"{root}{os.pathsep}{out}", FAKE_RPS_LOG=str(log))
    proc = subprocess.run(
        [sys.executable, str(out / "main.py"), "--fast"],
        cwd=out,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    run = simulate(sc)
    assert robotarium_verdict(run).accepted
    assert run.min_pair_distance_m.min() >= 0.2
    # the exported script starts from initial conditions rounded to 1e-6, and stalls and
    # lambda choices amplify such differences: compare outcomes, not poses
    final = np.array(json.loads(log.read_text())["final_poses"])
    s = build(sc)
    goals = np.array([p.point_xy(p.theta_end) for p in s.paths]).T
    assert np.all(np.hypot(*(final[:2] - goals)) <= 0.031)
    assert np.all(np.hypot(*(run.poses[-1, :2] - goals)) <= 0.031)
