"""Run any validated scenario through its platform (looked up in :mod:`setbased.platform`).

The CLI and the campaign runner call these; they never need to know which robot they drive.
Each function finds ``scenario.platform`` in the registry and hands the scenario to that
platform's typed functions (which check it against their schema first).
"""

from __future__ import annotations

from pathlib import Path

from setbased.contract import ProgressFn
from setbased.platform import RunOutput, platform_of

__all__ = [
    "ProgressFn",
    "RunOutput",
    "check_scenario",
    "run_to_directory",
    "simulate",
]


def check_scenario(scenario: object) -> None:
    """Run the platform's pre-simulation checks (what ``simulate`` would reject at start).

    Raises:
        InvalidParameterError: ``scenario.platform`` is not a registered platform.
        SetbasedError: the same errors ``simulate`` raises before its first step.
    """
    platform_of(scenario).check_scenario(scenario)


def simulate(scenario: object, *, progress: ProgressFn | None = None) -> object:
    """Simulate a validated scenario of any platform; returns the platform's typed result."""
    return platform_of(scenario).simulate_scenario(scenario, progress=progress)


def run_to_directory(
    scenario: object,
    out_dir: Path,
    *,
    animate: bool = False,
    figures: bool = True,
    progress: ProgressFn | None = None,
) -> RunOutput:
    """Simulate ``scenario`` and write ``metrics.json``, the series and the figures.

    Args:
        scenario: A validated scenario model.
        out_dir: Output directory (created if missing).
        animate: Also write a GIF animation.
        figures: Write the PNG figures (turn off for quick metric-only runs).
        progress: Optional progress callback.
    """
    return platform_of(scenario).run_to_directory(
        scenario, out_dir, animate=animate, figures=figures, progress=progress
    )
