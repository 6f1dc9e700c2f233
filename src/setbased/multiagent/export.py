"""``setbased export-robotarium``: an uploadable Robotarium experiment from a scenario.

Writes two flat files into the output directory:

* ``setbased_controller.py``: the library's own :mod:`setbased.multiagent.kernel`, copied
  verbatim (it imports only numpy), so the robots run exactly the controller that the
  project's simulator and judge ran;
* ``main.py``: the current ``rps`` loop (``Robotarium(number_of_robots=N, show_figure=...,
  initial_conditions=ic, sim_in_real_time=...)``, ``get_poses`` once per step,
  ``set_velocities(np.arange(N), ...)``, ``step()``, ``debug()`` at the end) with the scenario's
  paths and constants filled in; ``python main.py --fast`` turns off the figure and pacing.

The export is refused (:class:`InvalidParameterError`, with the reason) when the testbed
would not accept or could not run it: more than 20 robots, paths leaving the arena, initial
poses the Robotarium's own positioning may not reach, a safe radius below today's collider
reach, or a simulated run that the project's Robotarium judgement rejects.
"""

from __future__ import annotations

import pprint
from dataclasses import asdict
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.multiagent import kernel
from setbased.multiagent.kernel import neighbour_pairs
from setbased.multiagent.setup import Setup, build
from setbased.platforms.unicycle import GTERNAL
from setbased.scenarios.unicycle import UnicycleScenario

__all__ = [
    "ARENA_MARGIN_M",
    "CONTROLLER_MODULE",
    "MIN_START_SEPARATION_M",
    "TESTBED_MAX_ROBOTS",
    "check_exportable",
    "export_robotarium",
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


def check_exportable(setup: Setup) -> None:
    """Raise :class:`InvalidParameterError` if ``setup`` cannot run on today's Robotarium."""
    n = setup.n_agents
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
        raise InvalidParameterError(
            f"agents[{int(i[c])}].theta0",
            round(float(d[c]), 3),
            f"agents {int(j[c]) + 1} and {int(i[c]) + 1} start closer than "
            f"{MIN_START_SEPARATION_M} m: the Robotarium may never reach these initial poses",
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
    scenario: UnicycleScenario, out_dir: Path, *, verify: bool = True
) -> list[Path]:
    """Write ``main.py`` and ``setbased_controller.py`` for ``scenario`` into ``out_dir``.

    Args:
        scenario: A unicycle scenario with at most 20 agents.
        out_dir: Output directory (created).
        verify: Simulate the run first and refuse if the Robotarium judgement rejects it.

    Returns:
        The two written files.

    Raises:
        InvalidParameterError: the scenario cannot run on the Robotarium (see the module
            docstring); nothing is written.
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
        from setbased.sim.multiagent import robotarium_verdict, simulate_setup

        verdict = robotarium_verdict(simulate_setup(setup))
        if not verdict.accepted:
            raise InvalidParameterError(
                "scenario",
                scenario.name,
                "the simulated run would be rejected by the Robotarium: "
                + "; ".join(verdict.summary_lines()[1:3]),
            )
    template = (
        resources.files("setbased.multiagent.robotarium_template") / "main_template.py"
    ).read_text()
    if _MARKER not in template:  # pragma: no cover - guards the packaged template
        raise InvalidParameterError("template", "main_template.py", "has no scenario marker")
    literal = pprint.pformat(_scenario_literal(setup), width=96, sort_dicts=False)
    main = template.replace(_MARKER, "SCENARIO: dict[str, Any] = " + literal)
    source = Path(kernel.__file__).read_text()
    header = (
        "# Generated by setbased export-robotarium from setbased.multiagent.kernel; the same\n"
        "# code as the library's controller. Flat file, numpy only. Do not edit.\n"
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    main_path = out / "main.py"
    ctrl_path = out / CONTROLLER_MODULE
    main_path.write_text(main)
    ctrl_path.write_text(header + source)
    return [main_path, ctrl_path]
