"""Multi-agent unicycles (Sections 8-9): vectorised Algorithms 4-5, the Robotarium judge and export.

* :class:`FleetKernel` (:mod:`~setbased.unicycle.kernel`): one numpy step of Algorithms
  4-5 for all N agents, with the priority hierarchy and a grid spatial index;
* :class:`ReferenceController`: the per-agent loop over :mod:`setbased.mobile`'s Algorithm 4;
* :data:`PRESETS`: the paper's constants (GRITSBot) and those derived for today's robots;
* :class:`FleetController`: the controller of the platform contract (poses in, (v, omega)
  out) over the kernel, for a user's own loop;
* :func:`random_arena_crowd`, :func:`dense_open_crowd`: seeded random crowds;
* :func:`judge_run` / :func:`check_run_dir`: the Robotarium's safety judgement;
* the Robotarium export (it runs the simulator to verify) is :mod:`setbased.sim.robotarium`.
"""

from setbased.unicycle.controller import FleetController, FleetRecord
from setbased.unicycle.crowds import dense_open_crowd, random_arena_crowd
from setbased.unicycle.judge import RobotariumVerdict, check_run_dir, judge_run
from setbased.unicycle.kernel import (
    PATH_FOLLOWING,
    ControllerParams,
    FleetKernel,
    PathArrays,
    StepOutput,
    neighbour_pairs,
)
from setbased.unicycle.presets import PAPER_PARAMS, PRESETS, Preset, derive_preset
from setbased.unicycle.reference import ReferenceController
from setbased.unicycle.setup import Setup, build

__all__ = [
    "PAPER_PARAMS",
    "PATH_FOLLOWING",
    "PRESETS",
    "ControllerParams",
    "FleetController",
    "FleetKernel",
    "FleetRecord",
    "PathArrays",
    "Preset",
    "ReferenceController",
    "RobotariumVerdict",
    "Setup",
    "StepOutput",
    "build",
    "check_run_dir",
    "dense_open_crowd",
    "derive_preset",
    "judge_run",
    "neighbour_pairs",
    "random_arena_crowd",
]
