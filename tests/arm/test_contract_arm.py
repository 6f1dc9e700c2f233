"""The arm on the platform contract: controller, plant, build, run_loop, typed result."""

from __future__ import annotations

import sys
import types

import matplotlib.pyplot as plt
import numpy as np
import pytest

from setbased.arm import ArmController, ArmStep
from setbased.contract import ArmCommand, ArmObservation
from setbased.platforms.arm import ArmPlant, ArmPlantState, JointTrackingParams
from setbased.plotting.arm import plot_equality_error, plot_modes, plot_set_task, plot_top_view
from setbased.scenarios import load_scenario
from setbased.sim.arm import ArmRecorder, build, simulate
from setbased.sim.arm_build import build_controller
from setbased.sim.loop import run_loop


@pytest.fixture(scope="module")
def short():  # type: ignore[no-untyped-def]
    return load_scenario("ur5-column").model_copy(update={"duration_s": 1.0})


def test_build_gives_the_contract_pieces(short) -> None:  # type: ignore[no-untyped-def]
    assembly = build(short)
    assert isinstance(assembly.controller, ArmController)
    assert assembly.controller.backend == "fast"  # the default wherever supported
    assert isinstance(assembly.plant, ArmPlant)
    assert isinstance(assembly.state0, ArmPlantState)
    assert assembly.steps == 125
    assert assembly.dt_s == pytest.approx(0.008)


def test_simulate_is_build_through_run_loop(short) -> None:  # type: ignore[no-untyped-def]
    """A user's own run_loop over build(...) reproduces simulate() bit for bit."""
    assembly = build(short)
    recorder = ArmRecorder(short, assembly.steps)
    run_loop(
        assembly.controller,
        assembly.plant,
        assembly.state0,
        dt_s=assembly.dt_s,
        steps=assembly.steps,
        recorder=recorder,
    )
    result = simulate(short)
    np.testing.assert_array_equal(recorder.arrays["q"][:-1], result.q[:-1])
    np.testing.assert_array_equal(recorder.arrays["mode"][:-1], result.mode[:-1])


def test_plant_is_pure_and_lags() -> None:
    plant = ArmPlant(tracking=JointTrackingParams(0.1))
    state = ArmPlantState(q_rad=np.zeros(2), q_des_rad=np.zeros(2))
    nxt = plant.step(state, ArmCommand(q_dot_radps=np.array([1.0, -1.0])), 0.01)
    np.testing.assert_array_equal(state.q_des_rad, 0.0)  # input untouched
    np.testing.assert_allclose(nxt.q_des_rad, [0.01, -0.01])
    np.testing.assert_allclose(nxt.q_rad, (1.0 - np.exp(-0.1)) * nxt.q_des_rad)
    assert plant.observe(nxt, 0.01).q_rad is nxt.q_des_rad  # loop closed on q_des (Fig. 4b)
    assert ArmPlant(observe_measured=True).observe(nxt, 0.0).q_rad is nxt.q_rad


class _Hold:
    """A controller that never moves (a real, trivial controller of the contract)."""

    def reset(self) -> None:
        pass

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, str]:
        return ArmCommand(q_dot_radps=np.zeros_like(observation.q_rad)), "hold"


def test_any_controller_runs_and_is_recorded(short) -> None:  # type: ignore[no-untyped-def]
    result = simulate(short, controller=_Hold())
    np.testing.assert_array_equal(result.q, np.broadcast_to(result.q[0], result.q.shape))
    assert result.mode.max() == 0  # no set-based decision recorded
    reference = simulate(short, backend="reference")
    np.testing.assert_allclose(result.set_values[0], reference.set_values[0], atol=1e-12)


def test_named_baseline_is_resolved_lazily(short, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    seen = []

    def make_controller(scenario):  # type: ignore[no-untyped-def]
        seen.append(scenario.controller_name)
        return _Hold()

    module = types.ModuleType("setbased.baselines")
    module.make_controller = make_controller  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "setbased.baselines", module)
    mink = short.model_copy(update={"controller": "mink"})
    assembly = build(mink)
    assert seen == ["mink"]
    assert isinstance(assembly.controller, _Hold)
    assert simulate(mink).backend == "mink"


def test_controller_step_is_the_contract() -> None:
    controller = build_controller(load_scenario("ur5-column"))
    q = np.array(load_scenario("ur5-column").robot.start_q_rad)
    command, record = controller.step(ArmObservation(t_s=0.0, q_rad=q))
    assert isinstance(command, ArmCommand)
    assert isinstance(record, ArmStep)
    np.testing.assert_array_equal(command.q_dot_radps, record.q_dot)


def test_dataframe_and_plots_with_ax(short) -> None:  # type: ignore[no-untyped-def]
    result = simulate(short)
    frame = result.to_dataframe()
    assert len(frame) == 126
    for column in ("time_s", "q_1_rad", "q_des_6_rad", "ee_z_m", "mode", "column.value"):
        assert column in frame.columns
    np.testing.assert_array_equal(frame["column.frozen"].to_numpy(), result.frozen[:, 0])
    fig, axes = plt.subplots(2, 2)
    assert plot_equality_error(result, ax=axes[0, 0]) is axes[0, 0]
    assert plot_modes(result, ax=axes[0, 1]) is axes[0, 1]
    assert plot_set_task(result, "column", ax=axes[1, 0]) is axes[1, 0]
    assert plot_top_view(result, ax=axes[1, 1]) is axes[1, 1]
    assert len(axes[1, 0].lines) >= 2
    plt.close(fig)
    assert result.metrics()["safe_set_violations"] == 0
