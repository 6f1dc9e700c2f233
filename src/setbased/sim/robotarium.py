"""``setbased export-robotarium``: an uploadable Robotarium experiment from a scenario.

Writes two flat files into the output directory:

* ``setbased_controller.py``: the library's own :mod:`setbased.unicycle.kernel`, copied
  verbatim (it imports only numpy), so the robots run exactly the controller that the
  project's simulator and judge ran;
* ``main.py``: the current ``rps`` loop (``Robotarium(number_of_robots=N, show_figure=...,
  initial_conditions=ic, sim_in_real_time=...)``, ``get_poses`` once per step,
  ``set_velocities(np.arange(N), ...)``, ``step()``, ``debug()`` at the end) with the scenario's
  paths and constants filled in; ``python main.py --fast`` turns off the figure and pacing.

The export is refused (:class:`InvalidParameterError`, with the reason) when the testbed
would not accept or could not run it: a preset other than today's robot (``"gternal"``),
more than 20 robots, paths leaving the arena, initial poses the Robotarium's own positioning
may not reach, a safe radius below today's collider reach, or a simulated run that the
project's Robotarium judgement rejects.

Verification simulates the run on today's robot (GTernal) from the exact initial poses and
from :data:`VERIFY_SEEDS` seeded perturbed starts. Assumption: the Robotarium places each
robot within :data:`START_ERROR_XY_M` (+-2 cm in x and y) and :data:`START_ERROR_HEADING_RAD`
(+-0.1 rad) of its requested initial pose (uniform errors); the reference documents only that
placement is approximate, so this tolerance is ours, about twice the errors seen in practice.
"""

from __future__ import annotations

import pprint
from dataclasses import asdict, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.platforms.unicycle import GTERNAL
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.sim.unicycle import robotarium_verdict, simulate_setup
from setbased.unicycle import kernel
from setbased.unicycle.kernel import neighbour_pairs
from setbased.unicycle.setup import Setup, agent_pair_words, build, start_field

__all__ = [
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
]

#: The testbed runs at most 20 robots.
TESTBED_MAX_ROBOTS = 20
#: Initial poses closer than this may never be reached by the Robotarium's positioning.
MIN_START_SEPARATION_M = 0.5
#: Paths must stay this far inside the arena edge (a robot radius plus a little) [m].
ARENA_MARGIN_M = 0.1
#: File name of the exported controller module.
CONTROLLER_MODULE = "setbased_controller.py"
_MARKER = "SCENARIO: dict[str, Any] = {}"
#: Preset of today's Robotarium robot, the only one the testbed runs.
TODAY_PRESET = "gternal"
#: Assumed placement error of the Robotarium's positioning, uniform in +-this [m] (x and y).
START_ERROR_XY_M = 0.02
#: Assumed heading error of the Robotarium's positioning, uniform in +-this [rad].
START_ERROR_HEADING_RAD = 0.1
#: Perturbed starts (seeds 0 .. VERIFY_SEEDS - 1) simulated besides the exact one.
VERIFY_SEEDS = 5


def check_exportable(setup: Setup) -> None:
    """Raise :class:`InvalidParameterError` if ``setup`` cannot run on today's Robotarium."""
    n = setup.n_agents
    if setup.preset.name != TODAY_PRESET or setup.preset.robot is not GTERNAL:
        raise InvalidParameterError(
            "preset",
            setup.preset.name,
            f"only today's robot can be exported (preset = {TODAY_PRESET!r}, GTernal): the "
            f"{setup.preset.robot.name} constants would be judged and shipped for a robot "
            "the testbed no longer has",
        )
    if not setup.robotarium:
        raise InvalidParameterError(
            "robotarium", False, "the scenario is an open-plane swarm, not a Robotarium run"
        )
    if n > TESTBED_MAX_ROBOTS:
        raise InvalidParameterError(
            "agents", n, f"the Robotarium testbed runs at most {TESTBED_MAX_ROBOTS} robots"
        )
    reach = GTERNAL.collision_distance_max_m
    if setup.params.safe_radius_m <= reach:
        raise InvalidParameterError(
            "controller.safe_radius_m",
            setup.params.safe_radius_m,
            f"must exceed {reach} m, the axle-centre distance at which today's robots can be "
            'flagged as colliding (use preset = "gternal")',
        )
    (x0, x1), (y0, y1) = GTERNAL.arena_x_m, GTERNAL.arena_y_m
    m = ARENA_MARGIN_M
    for k, path in enumerate(setup.paths):
        pts = path.points(np.linspace(float(setup.theta0[k]), path.theta_end, 400))
        bad = (
            (pts[:, 0] < x0 + m)
            | (pts[:, 0] > x1 - m)
            | (pts[:, 1] < y0 + m)
            | (pts[:, 1] > y1 - m)
        )
        if np.any(bad):
            p = pts[int(np.argmax(bad))]
            raise InvalidParameterError(
                f"agents[{k}].path",
                (round(float(p[0]), 3), round(float(p[1]), 3)),
                f"leaves the arena x in [{x0}, {x1}], y in [{y0}, {y1}] (margin {m} m)",
            )
    i, j, d = neighbour_pairs(setup.poses0[0], setup.poses0[1], MIN_START_SEPARATION_M)
    close = np.flatnonzero(d < MIN_START_SEPARATION_M)
    if close.size:
        c = int(close[0])
        a, b = int(j[c]), int(i[c])
        field, value, hint = start_field(setup.generator, b, float(setup.theta0[b]))
        raise InvalidParameterError(
            field,
            value,
            f"{agent_pair_words(a, b)} start {d[c]:.3f} m apart, closer than "
            f"{MIN_START_SEPARATION_M} m: the Robotarium may never reach these initial poses; "
            + hint,
        )


def perturbed_start(setup: Setup, seed: int) -> Setup:
    """``setup`` with its initial poses moved as the Robotarium's positioning might.

    x and y each move uniformly within +-:data:`START_ERROR_XY_M`, the heading within
    +-:data:`START_ERROR_HEADING_RAD` (``numpy.random.default_rng(seed)``); the controller
    still starts from ``setup.theta0`` and projects onto the paths on its first step.
    """
    rng = np.random.default_rng(seed)
    poses = setup.poses0.copy()
    n = setup.n_agents
    poses[:2] += rng.uniform(-START_ERROR_XY_M, START_ERROR_XY_M, (2, n))
    poses[2] += rng.uniform(-START_ERROR_HEADING_RAD, START_ERROR_HEADING_RAD, n)
    poses[2] = np.arctan2(np.sin(poses[2]), np.cos(poses[2]))
    return replace(setup, poses0=poses)


def _verify(setup: Setup, seeds: int) -> None:
    today = replace(setup, preset=replace(setup.preset, robot=GTERNAL))
    starts: list[tuple[str, Setup]] = [("from the exact initial poses", today)]
    starts += [
        (
            f"from perturbed start seed {seed} (initial poses off by up to "
            f"+-{START_ERROR_XY_M} m, +-{START_ERROR_HEADING_RAD} rad)",
            perturbed_start(today, seed),
        )
        for seed in range(seeds)
    ]
    for label, run in starts:
        verdict = robotarium_verdict(simulate_setup(run))
        if not verdict.accepted:
            raise InvalidParameterError(
                "scenario",
                setup.name,
                f"the simulated run {label} would be rejected by the Robotarium: "
                + "; ".join(line.strip() for line in verdict.summary_lines()[1:3]),
            )


def _scenario_literal(setup: Setup) -> dict[str, Any]:
    paths = {k: v.tolist() for k, v in asdict(setup.path_arrays).items()}
    return {
        "name": setup.name,
        "n": setup.n_agents,
        "iterations": setup.steps,
        "initial_conditions": np.round(setup.poses0, 6).tolist(),
        "theta0": setup.theta0.tolist(),
        "angular_velocity_limit": setup.angular_velocity_limit,
        "params": asdict(setup.params),
        "paths": paths,
    }


def export_robotarium(
    scenario: UnicycleScenario,
    out_dir: Path,
    *,
    verify: bool = True,
    verify_seeds: int = VERIFY_SEEDS,
) -> list[Path]:
    """Write ``main.py`` and ``setbased_controller.py`` for ``scenario`` into ``out_dir``.

    Args:
        scenario: A unicycle scenario with at most 20 agents.
        out_dir: Output directory (created).
        verify: Simulate the run on today's robot first, from the exact initial poses and
            from ``verify_seeds`` perturbed starts (:func:`perturbed_start`), and refuse if
            the Robotarium judgement rejects any of them.
        verify_seeds: Number of perturbed starts.

    Returns:
        The two written files.

    Raises:
        InvalidParameterError: the scenario cannot run on the Robotarium (see the module
            docstring), nothing is written; or ``out_dir`` cannot be written.
    """
    if getattr(scenario, "platform", None) != "unicycle":
        raise InvalidParameterError(
            "scenario.platform",
            getattr(scenario, "platform", None),
            "only unicycle scenarios can be exported to the Robotarium",
        )
    setup = build(scenario)
    check_exportable(setup)
    if verify:
        _verify(setup, verify_seeds)
    template = (
        resources.files("setbased.unicycle.robotarium_template") / "main_template.py"
    ).read_text()
    if _MARKER not in template:  # pragma: no cover - guards the packaged template
        raise InvalidParameterError("template", "main_template.py", "has no scenario marker")
    literal = pprint.pformat(_scenario_literal(setup), width=96, sort_dicts=False)
    main = template.replace(_MARKER, "SCENARIO: dict[str, Any] = " + literal)
    source = Path(kernel.__file__).read_text()
    header = (
        "# Generated by setbased export-robotarium from setbased.unicycle.kernel; the same\n"
        "# code as the library's controller. Flat file, numpy only. Do not edit.\n"
    )
    out = Path(out_dir)
    main_path = out / "main.py"
    ctrl_path = out / CONTROLLER_MODULE
    try:
        out.mkdir(parents=True, exist_ok=True)
        main_path.write_text(main)
        ctrl_path.write_text(header + source)
    except OSError as exc:
        raise InvalidParameterError(
            "--out", str(out), f"cannot write the export there ({exc.strerror or exc})"
        ) from None
    return [main_path, ctrl_path]
