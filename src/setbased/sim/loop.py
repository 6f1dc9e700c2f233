"""The one closed loop that drives every platform (see :mod:`setbased.contract`).

``observe -> controller.step -> record -> plant.step``, for ``steps`` control periods, with an
optional early stop (a converged arm, a vessel at the end of its path) and a progress callback.
Recording goes through a :class:`~setbased.contract.Recorder` that preallocated its arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from setbased.contract import Controller, Plant, ProgressFn, Recorder

__all__ = ["run_loop"]

StateT = TypeVar("StateT")
ObsT = TypeVar("ObsT")
CmdT = TypeVar("CmdT")
RecT = TypeVar("RecT")


def run_loop(
    controller: Controller[ObsT, CmdT, RecT],
    plant: Plant[StateT, CmdT, ObsT],
    state0: StateT,
    *,
    dt_s: float,
    steps: int,
    recorder: Recorder[StateT, ObsT, CmdT, RecT],
    progress: ProgressFn | None = None,
    stop: Callable[[int, StateT, RecT], bool] | None = None,
) -> tuple[StateT, int]:
    """Run the closed loop.

    Args:
        controller: Maps observations to commands.
        plant: Pure dynamics.
        state0: Initial state.
        dt_s: Control period [s].
        steps: Maximum number of control periods.
        recorder: Stores each step (index k, time k dt_s, state, observation, command, record).
        progress: Called as ``progress(k + 1, steps)`` after each step.
        stop: Called as ``stop(k, next_state, record)`` after each step; True ends the run.

    Returns:
        The final state and the number of steps run.
    """
    state = state0
    for k in range(steps):
        t_s = k * dt_s
        observation = plant.observe(state, t_s)
        command, decision = controller.step(observation)
        recorder.record(k, t_s, state, observation, command, decision)
        state = plant.step(state, command, dt_s)
        if progress is not None:
            progress(k + 1, steps)
        if stop is not None and stop(k, state, decision):
            return state, k + 1
    return state, steps
