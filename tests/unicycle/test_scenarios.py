"""The built-in unicycle scenarios: safe in their own preset, outputs, bad input."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from setbased.bench.unicycle import run as bench_run
from setbased.cli.main import main
from setbased.errors import InvalidParameterError, ScenarioError, UnsafeStartError
from setbased.plotting.unicycle import write_animation
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim.runner import check_scenario
from setbased.sim.unicycle import check, compute_metrics, simulate, simulate_setup
from setbased.unicycle.setup import build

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


@pytest.mark.parametrize("name", ["robotarium-sine-3", "robotarium-sine-3-paper"])
def test_sine_agent_2_avoids_agent_1_several_times(runs, name):
    # Fig. 19: agent 2 activates collision avoidance against agent 1 several times
    avoid = runs[name].active[:, 1] == 0
    episodes = int(np.count_nonzero(np.diff(avoid.astype(int)) == 1)) + int(avoid[0])
    assert episodes >= 2
    assert compute_metrics(runs[name])["safe_set_violations"] == 0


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


def test_swarm_crossing_everyone_arrives_safely():
    m = compute_metrics(simulate(load_scenario("swarm-crossing")))
    assert m["agents"] == 100
    assert m["arrived"] == 100
    assert m["safe_set_violations"] == 0
    assert m["robotarium"]["collision_pair_steps"] == 0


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


def test_agents_starting_closer_than_safe_radius(capsys, tmp_path):
    two = [
        {"path": {"type": "straight", "start_m": [0, 0], "end_m": [1, 0]}},
        {"path": {"type": "straight", "start_m": [0.1, 0], "end_m": [0.1, 1]}},
    ]
    with pytest.raises(UnsafeStartError) as err:
        build(parse_scenario(_doc(agents=two)))
    assert err.value.field == "agents[1].theta0"
    assert "agents 1 and 2 (agents[0], agents[1]) start 0.100 m apart" in str(err.value)
    # check() makes the same test without simulating; `setbased validate` uses it
    with pytest.raises(UnsafeStartError):
        check(parse_scenario(_doc(agents=two)))
    with pytest.raises(UnsafeStartError):
        check_scenario(parse_scenario(_doc(agents=two)))
    assert check(load_scenario("robotarium-straight-4")) is None
    bad = tmp_path / "close.toml"
    bad.write_text(
        'platform = "unicycle"\nname = "close"\nduration_s = 5.0\n'
        '[[agents]]\npath = { type = "straight", start_m = [0, 0], end_m = [1, 0] }\n'
        '[[agents]]\npath = { type = "straight", start_m = [0.1, 0], end_m = [0.1, 1] }\n'
    )
    assert main(["validate", str(bad)]) == 2
    assert "agents[1].theta0" in capsys.readouterr().err


def test_generated_agents_starting_too_close_name_the_generator():
    sc = load_scenario("robotarium-antipodal-8")
    sc = sc.model_copy(update={"generator": sc.generator.model_copy(update={"radius_m": 0.2})})
    with pytest.raises(UnsafeStartError) as err:
        build(sc)
    assert err.value.field == "generator"
    assert "agents 1 and 2 (agents[0], agents[1])" in str(err.value)
    assert "generator.radius_m" in str(err.value)


def _cli_error(tmp_path, capsys, doc: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(doc)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert str(path) in err
    assert "Traceback" not in err
    return err


_ONE = 'platform = "unicycle"\nname = "bad"\nduration_s = 5.0\n'


def test_theta0_beyond_the_path_end(tmp_path, capsys):
    with pytest.raises(InvalidParameterError, match=r"agents\[0\]\.theta0.*theta_end"):
        build(parse_scenario(_doc(agents=[{**_doc()["agents"][0], "theta0": 1.5}])))
    err = _cli_error(
        tmp_path,
        capsys,
        _ONE + '[[agents]]\npath = { type = "straight", start_m = [0, 0], end_m = [1, 0] }\n'
        "theta0 = 1.5\n",
    )
    assert "agents[0].theta0" in err
    # theta0 = theta_end is allowed (the agent starts at its goal)
    build(parse_scenario(_doc(agents=[{**_doc()["agents"][0], "theta0": 1.0}])))


def test_speed_above_the_robots_top_speed(tmp_path, capsys):
    with pytest.raises(InvalidParameterError, match=r"controller\.speed_mps.*top speed 0\.2"):
        build(parse_scenario(_doc(controller={"speed_mps": 0.25})))
    with pytest.raises(InvalidParameterError, match=r"top speed 0\.1 m/s of the gritsbot"):
        build(parse_scenario(_doc(preset="paper", controller={"speed_mps": 0.12})))
    err = _cli_error(
        tmp_path,
        capsys,
        _ONE + "[controller]\nspeed_mps = 0.3\n"
        '[[agents]]\npath = { type = "straight", start_m = [0, 0], end_m = [1, 0] }\n',
    )
    assert "controller.speed_mps" in err


def test_straight_path_of_zero_length_names_the_agent(tmp_path, capsys):
    two = [
        {"path": {"type": "straight", "start_m": [0, 0], "end_m": [1, 0]}},
        {"path": {"type": "straight", "start_m": [0.5, 0.5], "end_m": [0.5, 0.5]}},
    ]
    with pytest.raises(InvalidParameterError, match=r"agents\[1\]\.path\.end: agent 2"):
        build(parse_scenario(_doc(agents=two)))
    err = _cli_error(
        tmp_path,
        capsys,
        _ONE + '[[agents]]\npath = { type = "straight", start_m = [0, 0], end_m = [0, 0] }\n',
    )
    assert "agents[0].path" in err


def _edge_run(start_x: float, end_x: float):
    # one agent on a straight line at the arena's right edge (x = 1.6), one step
    sc = parse_scenario(
        _doc(
            duration_s=0.033,
            agents=[{"path": {"type": "straight", "start_m": [start_x, 0], "end_m": [end_x, 0]}}],
        )
    )
    return compute_metrics(simulate(sc))["robotarium"]


def test_the_judgement_uses_the_poses_before_integration():
    # measured 1 mm inside, integrated to 1.6 mm outside: the step is judged inside
    assert _edge_run(1.599, 2.0)["boundary_steps"] == 0
    # measured 1 mm outside, integrated back inside: the step is an error
    assert _edge_run(1.601, 1.0)["boundary_steps"] == 1


def test_recorded_commands_are_unclipped_and_raise_actuator_warnings():
    # a start facing away from the path: si_to_uni asks omega = 2 w = 6 rad/s, which needs a
    # wheel at (0.08 + 0.33) / 0.016 = 25.6 rad/s > 12.5: the Robotarium counts a warning
    sc = parse_scenario(_doc(duration_s=0.33, controller={"angular_velocity_limit_radps": 3.0}))
    setup = build(sc)
    poses0 = setup.poses0.copy()
    poses0[2] = np.pi - 0.01
    result = simulate_setup(dataclasses.replace(setup, poses0=poses0))
    assert abs(result.commands[0, 1, 0]) > 5.9  # unclipped omega
    assert compute_metrics(result)["robotarium"]["actuator_warnings"] > 0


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
