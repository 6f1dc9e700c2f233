"""The closed loop: platform simulations, preallocated results, metrics."""

from setbased.sim.metrics import count_below, count_mode_switches, time_in_mode
from setbased.sim.runner import (
    RunOutput,
    check_scenario,
    run_to_directory,
    simulate,
)

__all__ = [
    "RunOutput",
    "check_scenario",
    "count_below",
    "count_mode_switches",
    "run_to_directory",
    "simulate",
    "time_in_mode",
]
