"""The vessel guidance controller, plant, build/simulate and the typed result (issue 8)."""

from __future__ import annotations

import math
import runpy
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from setbased.contract import VesselCommand, VesselObservation
from setbased.errors import InvalidParameterError
from setbased.mobile import StraightPath
from setbased.platforms.vessel import VesselPlant, VesselState, steady_top_speed_mps
from setbased.plotting.style import new_figure
from setbased.plotting.vessel import plot_distance, plot_map, plot_modes
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim.loop import run_loop
from setbased.sim.vessel import SERIES, VesselRecorder, build, compute_metrics, simulate
from setbased.vessel import TargetSpec, VesselGuidanceController, VesselGuidanceParams

from .helpers import scenario

EXAMPLE = Path(__file__).parents[2] / "examples" / "vessel_controller_loop.py"


def _head_on() -> dict:
    return scenario(
        duration_s=700.0,
        targets=[
            {
                "name": "ship",
                "position_m": [0.0, 1500.0],
                "course_deg": 270.0,
                "speed_mps": 1.0,
                "safe_radius_m": 200.0,
                "mode_radius_m": 400.0,
            }
        ],
    )


def test_users_loop_with_the_same_objects_reproduces_simulate():
    sc = parse_scenario(_head_on())
    res = simulate(sc)
    asm = build(sc)
    asm.controller.reset()
    state, psi_des = asm.state0, []
    for k in range(res.steps):
        obs = asm.plant.observe(state, k * asm.dt_s)
        command, _record = asm.controller.step(obs)
        psi_des.append(command.heading_rad)
        state = asm.plant.step(state, command, asm.dt_s)
    assert np.array_equal(np.array(psi_des), res.psi_des_rad)
    assert (res.mode == 1).sum() > 100  # the encounter was avoided


def test_reset_forgets_the_memory_and_reruns_identically():
    sc = parse_scenario(_head_on())
    asm = build(sc)
    runs = []
    for _ in range(2):
        asm.controller.reset()
        state, out = asm.state0, []
        for k in range(3000):
            command, _ = asm.controller.step(asm.plant.observe(state, k * asm.dt_s))
            out.append(command.heading_rad)
            state = asm.plant.step(state, command, asm.dt_s)
        runs.append(out)
    assert runs[0] == runs[1]


def test_controller_refuses_an_observation_with_the_wrong_number_of_targets():
    ctrl = VesselGuidanceController(
        StraightPath([0.0, 0.0], [0.0, 1000.0]),
        params=VesselGuidanceParams(surge_des_mps=3.0),
        targets=[TargetSpec(100.0, 200.0)],
    )
    obs = VesselObservation(
        0.0, np.zeros(3), np.array([3.0, 0, 0]), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(2)
    )
    with pytest.raises(InvalidParameterError, match="target_positions_ne_m"):
        ctrl.step(obs)
    with pytest.raises(InvalidParameterError, match="mode_radius_m"):
        TargetSpec(200.0, 100.0)


class _PathOnly:
    """A user's own controller: steer straight along the path's heading, no avoidance."""

    def reset(self) -> None:
        pass

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, None]:
        return VesselCommand(3.0, math.pi / 2), None


def test_a_given_controller_runs_in_the_same_loop_and_collides():
    sc = parse_scenario(_head_on())
    res = simulate(sc, controller=_PathOnly())
    m = compute_metrics(res)
    assert res.controller == "_PathOnly"
    assert np.all(res.mode == 0)
    assert np.all(np.isnan(res.psi_pf_rad))
    assert m["safe_set_violations"] > 100  # nothing avoided the head-on ship
    assert m["obstacles"][0]["min_distance_m"] < 50.0


def test_run_loop_drives_the_assembly_with_the_recorder():
    sc = load_scenario("gunnerus-head-on")
    asm = build(sc)
    assert isinstance(asm.plant, VesselPlant)
    rec = VesselRecorder(sc, asm.plant, 200, sc.path.build())
    state, steps = run_loop(
        asm.controller, asm.plant, asm.state0, dt_s=asm.dt_s, steps=200, recorder=rec
    )
    assert steps == 200
    assert isinstance(state, VesselState)
    assert state.t_s == pytest.approx(20.0)
    res = rec.result("setbased")
    assert np.all(np.isfinite(res.tau_x_n))
    assert res.steps == 200


def test_result_to_dataframe_and_plots_on_given_axes():
    res = simulate(parse_scenario(_head_on()))
    df = res.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == res.steps
    assert list(df.columns[: len(SERIES)]) == list(SERIES)
    assert np.array_equal(df["ship.distance_m"].to_numpy(), res.distance_m[:, 0])
    fig, axes = new_figure(2, 3, figsize=(9, 5))
    assert plot_map(res, ax=axes[0, 0]) is axes[0, 0]
    assert plot_distance(res, ax=axes[0, 1]) is axes[0, 1]
    four = [axes[0, 2], axes[1, 0], axes[1, 1], axes[1, 2]]
    assert plot_modes(res, axes=four) is four
    assert len(axes[0, 0].lines) > 3
    assert len(axes[0, 1].lines) > 1
    plt.close(fig)


def test_gunnerus_top_speed_from_thrust_and_damping():
    u = steady_top_speed_mps()
    assert u == pytest.approx(9.28, abs=0.01)
    # at u the full surge force balances the damping exactly
    assert 1117.598 * u + 1671.600 * u * u == pytest.approx(154273.0)


def test_example_runs_the_controller_without_the_simulator():
    out = runpy.run_path(str(EXAMPLE))["main"]()
    assert out["closest_m"] >= -1.0  # kept R_s (1 m tolerance)
    assert out["switches"] >= 2
    assert abs(out["y_e_m"]) < 1.0


def _one_target_controller() -> VesselGuidanceController:
    return VesselGuidanceController(
        StraightPath([0.0, 0.0], [0.0, 4000.0]),
        params=VesselGuidanceParams(surge_des_mps=3.0),
        targets=[TargetSpec(250.0, 450.0, "a")],
    )


def _observation(**change: object) -> VesselObservation:
    fields: dict[str, object] = {
        "t_s": 0.0,
        "eta": np.array([0.0, 0.0, math.pi / 2]),
        "nu": np.array([3.0, 0.0, 0.0]),
        "target_positions_ne_m": np.array([[0.0, 400.0]]),
        "target_velocities_ne_mps": np.array([[0.0, -1.0]]),
        "current_ne_mps": np.zeros(2),
    }
    fields.update(change)
    return VesselObservation(**fields)  # type: ignore[arg-type]


def test_a_ship_inside_its_safe_radius_is_avoided():
    """The reference of the refusals below: the same observation, well formed, avoids."""
    _, record = _one_target_controller().step(_observation())
    assert record.mode == 1


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("target_velocities_ne_mps", np.zeros((0, 2))),  # a missing velocity row
        ("target_velocities_ne_mps", np.zeros(2)),
        ("target_positions_ne_m", np.array([[math.nan, 400.0]])),  # an AIS dropout
        ("target_positions_ne_m", np.array([[0.0, math.inf]])),
        ("target_positions_ne_m", np.array([[0.0, 400.0, 0.0]])),
        ("target_velocities_ne_mps", np.array([[0.0, math.nan]])),
        ("eta", np.array([math.nan, 0.0, 0.0])),
        ("eta", np.array([0.0, 0.0, 0.0, 0.0])),
        ("eta", "north"),
        ("nu", np.array([3.0, math.nan, 0.0])),
        ("current_ne_mps", np.array([math.inf, 0.0])),
    ],
)
def test_a_malformed_observation_is_refused_naming_its_field(field, value):
    """Reported by an adversarial review: a short velocity array or a NaN position made the
    ship drop out of the decision (path following 150 m inside R_s), NaN in the own pose gave
    a NaN heading or an error about eq. (37)."""
    with pytest.raises(InvalidParameterError, match=rf"observation\.{field}"):
        _one_target_controller().step(_observation(**{field: value}))


def test_lists_are_taken_as_arrays():
    _, record = _one_target_controller().step(
        _observation(eta=[0.0, 0.0, math.pi / 2], target_positions_ne_m=[[0.0, 400.0]])
    )
    assert record.mode == 1
