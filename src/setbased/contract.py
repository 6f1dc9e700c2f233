"""The platform contract: what every controller and plant of every platform looks like.

A *controller* maps an observation to a command and a record of what it decided
(``controller.step(observation) -> (command, record)``), keeps its own memory (latched
directions, frozen tasks, filters) and can be ``reset()``. A *plant* is pure dynamics
(``plant.step(state, command, dt_s) -> state``) and says what a controller observes of a state
(``plant.observe(state, t_s) -> observation``). The observation and command records below are
the platform's shared language: the set-based controller, every baseline, a Gymnasium
environment and a user's own loop all speak it.

This module depends on numpy only, so every layer can import it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ArmCommand",
    "ArmObservation",
    "Assembly",
    "Controller",
    "FleetCommand",
    "FleetObservation",
    "Plant",
    "ProgressFn",
    "Recorder",
    "VesselCommand",
    "VesselObservation",
]

FloatArray = NDArray[np.float64]

ObsT_contra = TypeVar("ObsT_contra", contravariant=True)
ObsT_co = TypeVar("ObsT_co", covariant=True)
CmdT_co = TypeVar("CmdT_co", covariant=True)
CmdT_contra = TypeVar("CmdT_contra", contravariant=True)
RecT_co = TypeVar("RecT_co", covariant=True)
RecT_contra = TypeVar("RecT_contra", contravariant=True)
StateT = TypeVar("StateT")
ObsT = TypeVar("ObsT")
CmdT = TypeVar("CmdT")
RecT = TypeVar("RecT")
StateT_contra = TypeVar("StateT_contra", contravariant=True)

#: Called as ``progress(done_steps, total_steps)`` during a run.
ProgressFn = Callable[[int, int], None]


class Controller(Protocol[ObsT_contra, CmdT_co, RecT_co]):
    """A controller a user can run in a loop of their own."""

    def reset(self) -> None:
        """Forget all memory (latched directions, frozen tasks, filters)."""
        ...

    def step(self, observation: ObsT_contra, /) -> tuple[CmdT_co, RecT_co]:
        """One control period: the command to apply and the record of the decision."""
        ...


class Plant(Protocol[StateT, CmdT_contra, ObsT_co]):
    """Pure dynamics of one platform."""

    def step(self, state: StateT, command: CmdT_contra, dt_s: float, /) -> StateT:
        """The state ``dt_s`` seconds later under ``command`` (the input state is untouched)."""
        ...

    def observe(self, state: StateT, t_s: float, /) -> ObsT_co:
        """What a controller observes of ``state`` at time ``t_s``."""
        ...


class Recorder(Protocol[StateT_contra, ObsT_contra, CmdT_contra, RecT_contra]):
    """Stores one closed-loop step into preallocated arrays (allocated for ``steps`` rows)."""

    def record(
        self,
        k: int,
        t_s: float,
        state: StateT_contra,
        observation: ObsT_contra,
        command: CmdT_contra,
        decision: RecT_contra,
        /,
    ) -> None:
        """Store step ``k`` (the state the command was computed from, and the decision)."""
        ...


@dataclass(frozen=True)
class Assembly(Generic[StateT, ObsT, CmdT, RecT]):
    """What a platform builds from a validated scenario: everything a closed loop needs.

    Attributes:
        controller: The controller (the set-based one, or a baseline).
        plant: The plant.
        state0: Initial state.
        dt_s: Control period [s].
        steps: Number of control periods to run.
    """

    controller: Controller[ObsT, CmdT, RecT]
    plant: Plant[StateT, CmdT, ObsT]
    state0: StateT
    dt_s: float
    steps: int


# --- arm -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ArmObservation:
    """What an arm controller observes.

    Attributes:
        t_s: Time [s].
        q_rad: Joint positions [rad], shape (n,).
    """

    t_s: float
    q_rad: FloatArray


@dataclass(frozen=True)
class ArmCommand:
    """Joint velocity command [rad/s], shape (n,)."""

    q_dot_radps: FloatArray


# --- vessel --------------------------------------------------------------------------------


@dataclass(frozen=True)
class VesselObservation:
    """What a vessel guidance controller observes (NED frame, north-east plane).

    Attributes:
        t_s: Time [s].
        eta: Own pose (north [m], east [m], heading psi [rad]), shape (3,).
        nu: Own body velocity over ground (surge u [m/s], sway v [m/s], yaw rate r [rad/s]),
            shape (3,).
        target_positions_ne_m: Positions of the K target ships (north, east) [m], shape (K, 2).
        target_velocities_ne_mps: Velocities of the target ships over ground [m/s], (K, 2).
        current_ne_mps: Known or estimated current (north, east) [m/s], shape (2,).
    """

    t_s: float
    eta: FloatArray
    nu: FloatArray
    target_positions_ne_m: FloatArray
    target_velocities_ne_mps: FloatArray
    current_ne_mps: FloatArray


@dataclass(frozen=True)
class VesselCommand:
    """Guidance references for the vessel's speed and heading autopilots.

    Attributes:
        surge_mps: Desired surge speed [m/s].
        heading_rad: Desired heading psi_d [rad].
    """

    surge_mps: float
    heading_rad: float


# --- unicycle fleet ------------------------------------------------------------------------


@dataclass(frozen=True)
class FleetObservation:
    """What a fleet controller observes.

    Attributes:
        t_s: Time [s].
        poses: Unicycle poses (x [m], y [m], theta [rad]), shape (N, 3).
    """

    t_s: float
    poses: FloatArray


@dataclass(frozen=True)
class FleetCommand:
    """Unicycle commands, one row per robot.

    Attributes:
        v_mps: Forward speeds [m/s], shape (N,).
        omega_radps: Turn rates [rad/s], shape (N,).
    """

    v_mps: FloatArray
    omega_radps: FloatArray
