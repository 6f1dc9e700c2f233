"""The curated public names of the multi-agent modules, listed explicitly and imported by name."""

import importlib

import pytest

EXPECTED = {
    "setbased.unicycle": [
        "PAPER_PARAMS",
        "PATH_FOLLOWING",
        "PRESETS",
        "ControllerParams",
        "FleetController",
        "FleetRecord",
        "PathArrays",
        "Preset",
        "ReferenceController",
        "RobotariumVerdict",
        "Setup",
        "StepOutput",
        "FleetKernel",
        "build",
        "check_run_dir",
        "dense_open_crowd",
        "derive_preset",
        "judge_run",
        "neighbour_pairs",
        "random_arena_crowd",
    ],
    "setbased.platforms.unicycle": [
        "GRITSBOT",
        "GTERNAL",
        "ROBOTS",
        "RobotParams",
        "UnicyclePlant",
        "WheelSpeeds",
        "clip_wheels",
        "integrate",
        "si_to_uni",
        "wheel_speeds",
    ],
    "setbased.sim.unicycle": [
        "FleetAssembly",
        "FleetControllerLike",
        "UnicycleResult",
        "assemble",
        "build",
        "check",
        "compute_metrics",
        "robotarium_verdict",
        "save_series",
        "simulate",
        "simulate_setup",
    ],
    "setbased.plotting.unicycle": [
        "plot_distances",
        "plot_modes",
        "plot_trajectories",
        "write_animation",
        "write_figures",
    ],
    "setbased.unicycle.controller": ["FleetController", "FleetRecord"],
    "setbased.unicycle.crowds": [
        "MAX_ARENA_AGENTS",
        "MIN_START_SEPARATION_M",
        "PATH_INSET_M",
        "START_INSET_M",
        "CrowdParams",
        "arena_time_limit_s",
        "dense_open_crowd",
        "random_arena_crowd",
    ],
    "setbased.bench.unicycle": [
        "CROWD_NEIGHBOURS",
        "DENSE",
        "DENSE_STEPS",
        "GOAL_1000_US",
        "PEER_ORCA_1000_US",
        "crowd",
        "dense_crowd",
        "run",
    ],
    "setbased.sim.robotarium": [
        "ARENA_MARGIN_M",
        "CONTROLLER_MODULE",
        "MIN_START_SEPARATION_M",
        "START_ERROR_HEADING_RAD",
        "START_ERROR_XY_M",
        "TESTBED_MAX_ROBOTS",
        "VERIFY_SEEDS",
        "check_exportable",
        "export_robotarium",
        "perturbed_start",
    ],
}


@pytest.mark.parametrize("module", sorted(EXPECTED))
def test_public_names_are_exactly_the_expected_ones(module):
    mod = importlib.import_module(module)
    assert sorted(mod.__all__) == sorted(EXPECTED[module])
    for name in EXPECTED[module]:
        assert getattr(mod, name) is not None, (module, name)


def test_names_import_one_by_one():
    from setbased.sim.robotarium import export_robotarium  # noqa: F401
    from setbased.sim.unicycle import check, simulate  # noqa: F401
    from setbased.unicycle import (  # noqa: F401
        PRESETS,
        FleetKernel,
        ReferenceController,
        build,
        check_run_dir,
        judge_run,
    )
