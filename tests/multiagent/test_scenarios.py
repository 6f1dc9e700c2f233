"""The built-in unicycle scenarios: safe in their own preset, outputs, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from setbased.bench.swarm import run as bench_run
from setbased.cli.main import main
from setbased.errors import InvalidParameterError, ScenarioError, UnsafeStartError
from setbased.multiagent.setup import build
from setbased.plotting.unicycle import write_animation
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim.multiagent import compute_metrics, simulate

PAPER = [
    "robotarium-straight-4",
    "robotarium-straight-4-paper",
    "robotarium-sine-3",
    "robotarium-sine-3-paper",
]
COMMON = ["min_clearance_m", "safe_set_violations", "mode_switches", "time_in_avoidance_s"]


@pytest.fixture(scope="module")
def runs():
    return {name: simulate(load_scenario(name)) for name in PAPER}


@pytest.mark.parametrize("name", PAPER)
def test_paper_scenarios_are_safe_in_their_own_preset(runs, name):
    m = compute_metrics(runs[name])
    assert m["safe_set_violations"] == 0
    assert m["min_clearance_m"] > 0.0
    assert m["robotarium"]["accepted"]
    assert m["robotarium"]["collision_pair_steps"] == 0
    assert m["arrived"] == m["agents"]  # everyone reaches its goal
    assert m["time_in_avoidance_s"] > 0.0
    assert set(COMMON) <= set(m)
    assert len(m["crosstrack_rms_m"]) == m["agents"]


@pytest.mark.parametrize("name", PAPER)
def test_agent_1_never_leaves_path_following(runs, name):
    result = runs[name]
    assert np.all(result.active[:, 0] == -1)
    assert np.all(result.active[:, 1:] < np.arange(1, result.active.shape[1]))  # priority


def test_sine_agent_2_avoids_agent_1(runs):
    avoid = runs["robotarium-sine-3"].active[:, 1] == 0
    assert int(np.count_nonzero(np.diff(avoid.astype(int)) == 1)) >= 2  # several times


def test_run_directory_figures_and_check(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "robotarium-sine-3-paper", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"metrics.json", "series.npz", "trajectories.png", "distances.png"} <= names
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["platform"] == "unicycle"
    assert main(["robotarium-check", str(out)]) == 0
    assert "run on the Robotarium" in capsys.readouterr().out


def test_animation_is_a_gif(runs, tmp_path):
    path = write_animation(runs["robotarium-straight-4-paper"], tmp_path / "a.gif", frames=4)
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_swarm_crossing_two_streams_and_bench():
    sc = load_scenario("swarm-crossing")
    sc = sc.model_copy(
        update={
            "duration_s": 8.0,
            "generator": sc.generator.model_copy(update={"agents": 60, "streams": 2}),
        }
    )
    m = compute_metrics(simulate(sc))
    assert m["agents"] == 60
    assert m["robotarium"]["boundary_checked"] is False
    b = bench_run(steps=5, agents=50, warmup=2)
    assert {"median_us", "p99_us", "steps", "agents"} <= set(b)
    assert b["agents"] == 50


def _doc(**over):
    base = {
        "platform": "unicycle",
        "name": "t",
        "duration_s": 1.0,
        "agents": [{"path": {"type": "straight", "start_m": [0, 0], "end_m": [1, 0]}}],
    }
    base.update(over)
    return base


def test_no_agents_is_an_error():
    with pytest.raises(ScenarioError, match="N = 0"):
        parse_scenario(_doc(agents=[]))


def test_agents_starting_closer_than_safe_radius():
    two = [
        {"path": {"type": "straight", "start_m": [0, 0], "end_m": [1, 0]}},
        {"path": {"type": "straight", "start_m": [0.1, 0], "end_m": [0.1, 1]}},
    ]
    with pytest.raises(UnsafeStartError, match=r"agents\[1\]\.theta0"):
        build(parse_scenario(_doc(agents=two)))


def test_mode_radius_not_above_safe_radius():
    sc = parse_scenario(_doc(controller={"safe_radius_m": 0.3, "mode_radius_m": 0.3}))
    with pytest.raises(InvalidParameterError, match=r"controller\.mode_radius_m"):
        build(sc)


def test_too_many_robots_for_the_robotarium():
    sc = load_scenario("robotarium-antipodal-8")
    sc = sc.model_copy(update={"generator": sc.generator.model_copy(update={"agents": 23})})
    with pytest.raises(InvalidParameterError, match="at most 22"):
        build(sc)


def test_non_finite_values_and_cli_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'platform = "unicycle"\nname = "bad"\nduration_s = nan\n'
        '[[agents]]\npath = { type = "straight", start_m = [0, 0], end_m = [1, 0] }\n'
    )
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "duration_s" in err
    with pytest.raises(ScenarioError, match="start_m"):
        parse_scenario(
            _doc(
                agents=[
                    {"path": {"type": "straight", "start_m": [0, float("inf")], "end_m": [1, 0]}}
                ]
            )
        )
