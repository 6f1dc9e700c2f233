"""Minimal Assemblies per platform, for the env tests only (not in the package).

The platform owners' ``build(scenario) -> Assembly`` is not on this branch yet; these build one
from the existing pure dynamics and controllers, exactly as today's simulators combine them:

* arm: :class:`ArmController` from ``sim.arm_build.build_controller`` (the simulator's own
  builder), perfect joint tracking (``q = q_des``, the paper's case), the same update
  ``q_des += q_dot dt`` as ``sim.arm.simulate``;
* fleet: the :class:`SwarmController` kernel on ``multiagent.setup.build``'s setup, the
  si-to-uni map and ``platforms.unicycle.integrate``, as ``sim.multiagent.simulate_setup``;
* vessel: a plain LOS heading controller (eq. (28), no avoidance) over
  ``platforms.vessel``'s kinematic or Gunnerus dynamics with the speed/heading autopilots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from setbased.arm.controller import ArmController, ArmStep
from setbased.contract import (
    ArmCommand,
    ArmObservation,
    Assembly,
    FleetCommand,
    FleetObservation,
    VesselCommand,
    VesselObservation,
)
from setbased.mobile.los import LosOutput, los_guidance
from setbased.mobile.paths import Path
from setbased.multiagent.kernel import StepOutput, SwarmController
from setbased.multiagent.setup import Setup
from setbased.multiagent.setup import build as build_setup
from setbased.platforms.unicycle import integrate, si_to_uni
from setbased.platforms.vessel import (
    AutopilotGains,
    GunnerusParams,
    KinematicVesselParams,
    State,
    gunnerus_control,
    gunnerus_step,
    kinematic_step,
)
from setbased.scenarios.arm import ArmScenario
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.arm_build import build_controller
from setbased.sim.vessel import start_state

# --- arm -------------------------------------------------------------------------------------


class ArmSetBased:
    """The arm's set-based controller speaking the contract."""

    def __init__(self, controller: ArmController) -> None:
        self.inner = controller

    def reset(self) -> None:
        self.inner.reset()

    def step(self, observation: ArmObservation) -> tuple[ArmCommand, ArmStep]:
        out = self.inner.step(observation.q_rad)
        return ArmCommand(q_dot_radps=out.q_dot), out


class ArmKinematicPlant:
    """q = q_des (the paper's perfect tracking): q_{k+1} = q_k + q_dot dt."""

    def step(self, state: np.ndarray, command: ArmCommand, dt_s: float) -> np.ndarray:
        return state + command.q_dot_radps * dt_s

    def observe(self, state: np.ndarray, t_s: float) -> ArmObservation:
        return ArmObservation(t_s=t_s, q_rad=state.copy())


def build_arm(scenario: ArmScenario) -> Assembly[np.ndarray, ArmObservation, ArmCommand, ArmStep]:
    if scenario.robot.tracking_time_constant_s != 0.0:
        raise ValueError("the test assembly models perfect tracking only")
    controller = build_controller(scenario, backend=scenario.controller.backend)
    q0 = np.array(scenario.robot.start_q_rad, dtype=np.float64)
    controller.check_start(q0)  # UnsafeStartError, as the simulator
    return Assembly(
        controller=ArmSetBased(controller),
        plant=ArmKinematicPlant(),
        state0=q0,
        dt_s=scenario.dt_s,
        steps=scenario.steps,
    )


# --- unicycle fleet --------------------------------------------------------------------------


class FleetSetBased:
    """The SwarmController kernel plus the si-to-uni map, speaking the contract."""

    def __init__(self, setup: Setup) -> None:
        self.setup = setup
        self.reset()

    def reset(self) -> None:
        s = self.setup
        self.kernel = SwarmController(s.path_arrays, s.params, s.theta0)

    def step(self, observation: FleetObservation) -> tuple[FleetCommand, StepOutput]:
        pose = np.ascontiguousarray(observation.poses.T)
        out = self.kernel.step(pose)
        cmd = si_to_uni(out.dxi, pose, angular_velocity_limit=self.setup.angular_velocity_limit)
        return FleetCommand(v_mps=cmd[0].copy(), omega_radps=cmd[1].copy()), out


@dataclass(frozen=True)
class FleetPlant:
    """Forward-Euler unicycles with wheel clipping; the state is the (3, N) pose array."""

    setup: Setup

    def step(self, state: np.ndarray, command: FleetCommand, dt_s: float) -> np.ndarray:
        commands = np.stack([command.v_mps, command.omega_radps])
        return integrate(state, commands, self.setup.preset.robot)

    def observe(self, state: np.ndarray, t_s: float) -> FleetObservation:
        return FleetObservation(t_s=t_s, poses=np.ascontiguousarray(state.T))


def build_fleet(
    scenario: UnicycleScenario,
) -> Assembly[np.ndarray, FleetObservation, FleetCommand, StepOutput]:
    setup = build_setup(scenario)  # UnsafeStartError for starts closer than R_s
    return Assembly(
        controller=FleetSetBased(setup),
        plant=FleetPlant(setup),
        state0=setup.poses0.copy(),
        dt_s=setup.preset.robot.dt_s,
        steps=setup.steps,
    )


# --- vessel ----------------------------------------------------------------------------------


class LosController:
    """Path following only: eq. (28) with the side-slip term, constant surge reference."""

    def __init__(self, path: Path, *, lookahead_m: float, surge_mps: float) -> None:
        self.path, self.lookahead_m, self.surge_mps = path, lookahead_m, surge_mps
        self.theta: float | None = None

    def reset(self) -> None:
        self.theta = None

    def step(self, observation: VesselObservation) -> tuple[VesselCommand, LosOutput]:
        x, y = float(observation.eta[0]), float(observation.eta[1])
        theta = self.path.project(x, y) if self.theta is None else self.theta
        out = los_guidance(
            self.path,
            theta,
            x,
            y,
            lookahead_m=self.lookahead_m,
            surge_des_mps=self.surge_mps,
            sway_mps=float(observation.nu[1]),
        )
        self.theta = out.theta
        return VesselCommand(surge_mps=self.surge_mps, heading_rad=out.psi_pf_rad), out


class VesselPlant:
    """The scenario's vessel model under its autopilots; straight-running target ships."""

    def __init__(self, scenario: VesselScenario) -> None:
        self.kinematic: KinematicVesselParams | None = (
            scenario.kinematic.build() if scenario.vessel_model == "kinematic" else None
        )
        self.hull, self.gains = GunnerusParams(), AutopilotGains()
        self.current = scenario.current.velocity_ne_mps
        self.p0 = np.array([t.position_m for t in scenario.targets], dtype=np.float64).reshape(
            -1, 2
        )
        self.v = np.array(
            [
                (
                    t.speed_mps * math.cos(math.radians(t.course_deg)),
                    t.speed_mps * math.sin(math.radians(t.course_deg)),
                )
                for t in scenario.targets
            ],
            dtype=np.float64,
        ).reshape(-1, 2)

    def step(self, state: State, command: VesselCommand, dt_s: float) -> State:
        u, psi = command.surge_mps, command.heading_rad
        if self.kinematic is not None:
            return kinematic_step(state, u, psi, dt_s, self.kinematic, self.current)
        tau = gunnerus_control(state, u, psi, self.hull, self.gains)
        return gunnerus_step(state, tau, dt_s, self.hull, self.current)

    def observe(self, state: State, t_s: float) -> VesselObservation:
        return VesselObservation(
            t_s=t_s,
            eta=np.array(state[:3], dtype=np.float64),
            nu=np.array(state[3:], dtype=np.float64),
            target_positions_ne_m=self.p0 + self.v * t_s,
            target_velocities_ne_mps=self.v.copy(),
            current_ne_mps=np.array(self.current, dtype=np.float64),
        )


def build_vessel(
    scenario: VesselScenario,
) -> Assembly[State, VesselObservation, VesselCommand, LosOutput]:
    path = scenario.path.build()
    state0, _ = start_state(scenario, path)
    return Assembly(
        controller=LosController(
            path, lookahead_m=scenario.lookahead_pf_m, surge_mps=scenario.speed_mps
        ),
        plant=VesselPlant(scenario),
        state0=state0,
        dt_s=scenario.dt_s,
        steps=round(scenario.duration_s / scenario.dt_s),
    )
