"""The fleet controller, plant and assembly of the platform contract (issue 8, fleet part)."""

from __future__ import annotations

import runpy
import sys
import types
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from setbased.contract import Assembly, FleetCommand, FleetObservation
from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import GTERNAL, UnicyclePlant, integrate
from setbased.plotting.unicycle import plot_distances, plot_modes, plot_trajectories
from setbased.scenarios import load_scenario
from setbased.sim.loop import run_loop
from setbased.sim.unicycle import build, compute_metrics, simulate
from setbased.unicycle.controller import FleetController, FleetRecord

EXAMPLE = Path(__file__).parents[2] / "examples" / "fleet_controller_loop.py"


class _Poses:
    """A user's recorder: keeps the poses only."""

    def __init__(self) -> None:
        self.poses: list[np.ndarray] = []

    def record(self, k, t_s, state, observation, command, decision, /) -> None:
        self.poses.append(state.copy())


def test_user_loop_equals_the_simulator_bit_for_bit():
    scenario = load_scenario("robotarium-sine-3")
    result = simulate(scenario)
    asm = build(scenario)
    assert isinstance(asm, Assembly)
    assert isinstance(asm.controller, FleetController)
    rec = _Poses()
    final, steps = run_loop(
        asm.controller, asm.plant, asm.state0, dt_s=asm.dt_s, steps=asm.steps, recorder=rec
    )
    assert steps == result.active.shape[0]
    np.testing.assert_array_equal(np.stack(rec.poses), np.moveaxis(result.poses[:-1], 1, 2))
    np.testing.assert_array_equal(final, result.poses[-1].T)
    # and by hand, without run_loop: observe, step, integrate
    ctrl = FleetController.from_scenario(scenario)
    poses = asm.state0.copy()
    avoided = 0
    for k in range(400):
        command, record = ctrl.step(FleetObservation(t_s=k * asm.dt_s, poses=poses))
        np.testing.assert_array_equal(record.active, result.active[k])
        avoided += int(np.count_nonzero(record.active >= 0))
        poses = UnicyclePlant(GTERNAL).step(poses, command, asm.dt_s)
    assert avoided > 0


def test_reset_forgets_memory():
    ctrl = FleetController.from_scenario(load_scenario("robotarium-straight-4"))
    asm = build(load_scenario("robotarium-straight-4"))
    obs = FleetObservation(t_s=0.0, poses=asm.state0)
    first = ctrl.step(obs)
    for _ in range(50):
        ctrl.step(obs)
    ctrl.reset()
    again = ctrl.step(obs)
    np.testing.assert_array_equal(first[0].v_mps, again[0].v_mps)
    np.testing.assert_array_equal(first[1].theta, again[1].theta)


def test_bad_observations_are_refused():
    ctrl = FleetController.from_scenario(load_scenario("robotarium-straight-4"))
    with pytest.raises(InvalidParameterError, match=r"observation.poses.*\(4, 3\)"):
        ctrl.step(FleetObservation(t_s=0.0, poses=np.zeros((3, 4))))
    bad = np.zeros((4, 3))
    bad[1, 0] = np.nan
    with pytest.raises(InvalidParameterError, match="finite"):
        ctrl.step(FleetObservation(t_s=0.0, poses=bad))


def test_plant_clips_each_wheel_and_leaves_the_state_alone():
    plant = UnicyclePlant(GTERNAL)
    state = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 1.0]])
    before = state.copy()
    command = FleetCommand(v_mps=np.array([1.0, 0.1]), omega_radps=np.array([0.0, 9.0]))
    out = plant.step(state, command, 0.033)
    np.testing.assert_array_equal(state, before)
    expected = integrate(state.T, np.stack((command.v_mps, command.omega_radps)), GTERNAL).T
    np.testing.assert_array_equal(out, expected)
    # robot 0 asked 1 m/s: both wheels clip at 12.5 rad/s -> 0.2 m/s
    assert out[0, 0] == pytest.approx(0.2 * 0.033)
    obs = plant.observe(out, 1.5)
    assert obs.t_s == 1.5
    assert obs.poses is not out


class _Stop:
    """A user's controller: every robot stands still."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def step(self, observation, /):
        z = np.zeros(self.n)
        return FleetCommand(v_mps=z, omega_radps=z.copy()), None


def test_any_controller_runs_in_the_simulator():
    scenario = load_scenario("robotarium-straight-4")
    result = simulate(scenario, controller=_Stop(4))
    np.testing.assert_array_equal(result.poses[-1], result.poses[0])
    m = compute_metrics(result)
    assert m["arrived"] == 0
    assert m["time_in_avoidance_s"] == 0.0
    assert result.controller == "_Stop"


def test_a_named_baseline_is_resolved_lazily(monkeypatch):
    calls = []

    def make_controller(scenario):
        calls.append(scenario.controller_name)
        return _Stop(len(scenario.agents))

    fake = types.ModuleType("setbased.baselines")
    fake.make_controller = make_controller
    monkeypatch.setitem(sys.modules, "setbased.baselines", fake)
    base = load_scenario("robotarium-straight-4").model_dump()
    scenario = type(load_scenario("robotarium-straight-4")).model_validate(
        {**base, "controller": "orca"}
    )
    assert scenario.controller_name == "orca"
    assert isinstance(build(scenario).controller, _Stop)
    result = simulate(scenario)
    assert calls == ["orca", "orca"]
    assert result.controller == "orca"
    # the default never imports the baselines
    monkeypatch.delitem(sys.modules, "setbased.baselines")
    assert isinstance(build(load_scenario("robotarium-straight-4")).controller, FleetController)


def test_dataframe_and_plots_with_axes():
    result = simulate(load_scenario("robotarium-straight-4"))
    frame = result.to_dataframe()
    steps, n = result.active.shape
    assert len(frame) == steps * n
    row = frame.iloc[5 * n + 2]
    assert row["agent"] == 2
    assert row["x_m"] == result.poses[5, 0, 2]
    assert row["v_mps"] == result.commands[5, 0, 2]
    assert (frame["active"] >= 0).sum() == np.count_nonzero(result.active >= 0)
    assert result.metrics() == compute_metrics(result)
    fig, axes = plt.subplots(1, 3)
    assert plot_trajectories(result, ax=axes[0]) is axes[0]
    assert plot_distances(result, ax=axes[1]) is axes[1]
    assert plot_modes(result, 3, ax=axes[2]) is axes[2]
    assert len(axes[1].lines) >= 6 + 2  # six pairs, R_s and R_m
    plt.close(fig)


def test_example_runs_without_the_simulator(capsys):
    out = runpy.run_path(str(EXAMPLE))["main"]()
    assert out["closest_m"] > out["safe_radius_m"]
    assert out["arrived_s"] < 50.0
    assert "4 GTernal robots" in capsys.readouterr().out


def test_record_is_the_kernel_step():
    ctrl = FleetController.from_scenario(load_scenario("robotarium-antipodal-8"))
    asm = build(load_scenario("robotarium-antipodal-8"))
    _, record = ctrl.step(FleetObservation(t_s=0.0, poses=asm.state0))
    assert isinstance(record, FleetRecord)
    assert record.dxi_mps.shape == (2, 8)
    assert record.speed_factor.shape == (8,)


@pytest.mark.parametrize(
    ("name", "closest_m", "switches", "avoiding_s"),
    [
        # recorded with the simulator before the platform contract and the crowd extension
        ("robotarium-straight-4", 0.265908756715434, 14, 37.488),
        ("robotarium-sine-3-paper", 0.1484462442904925, 10, 6.666),
    ],
)
def test_paper_scenarios_reproduce_as_before(name, closest_m, switches, avoiding_s):
    m = compute_metrics(simulate(load_scenario(name)))
    assert m["crowd_extension"] is False
    # the distance is compared to 1e-12 relative: numpy 2.4's vectorised trigonometry moved
    # it by one unit in the last place; the decisions below are compared exactly
    assert m["min_pair_distance_m"] == pytest.approx(closest_m, rel=1e-12, abs=0.0)
    assert m["mode_switches"] == switches
    assert m["time_in_avoidance_s"] == avoiding_s


def test_a_named_baseline_without_the_baselines_is_an_input_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "setbased.baselines", None)  # as if not installed
    base = load_scenario("robotarium-straight-4")
    scenario = type(base).model_validate({**base.model_dump(), "controller": "barrier"})
    with pytest.raises(InvalidParameterError, match=r"controller.*barrier"):
        build(scenario)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"lookahead_m": 0.0}, "params.lookahead_m"),  # every command was NaN
        ({"safe_radius_m": -0.1}, "params.safe_radius_m"),
        ({"mode_radius_m": 0.05}, "params.mode_radius_m"),
        ({"speed_guard": 1.0}, "params.speed_guard"),
        ({"k2": float("nan")}, "params.k2"),
    ],
)
def test_a_users_bad_constants_are_refused(change, field):
    from dataclasses import replace

    from setbased.scenarios import load_scenario
    from setbased.unicycle.controller import FleetController

    good = FleetController.from_scenario(load_scenario("robotarium-straight-4"))
    with pytest.raises(InvalidParameterError, match=field.replace(".", r"\.")):
        FleetController(
            good.paths,
            replace(good.params, **change),
            good.theta0,
            angular_velocity_limit_radps=good.angular_velocity_limit_radps,
        )
