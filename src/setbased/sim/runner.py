"""Platform dispatch: run any validated scenario and write its outputs to a directory.

Each platform supplies a simulation module and a plotting module with the same three-plus-one
functions, so the CLI and this runner never need to know which robot they are driving:

* ``setbased.sim.<platform>.simulate(scenario, *, progress=None) -> result``
* ``setbased.sim.<platform>.compute_metrics(result) -> dict`` (JSON-ready, common keys first)
* ``setbased.sim.<platform>.save_series(result, out_dir) -> list[Path]``
* ``setbased.plotting.<platform>.write_figures(result, out_dir, *, animate) -> list[Path]``
* optionally ``setbased.sim.<platform>.check(scenario) -> None``: the checks ``simulate``
  makes before its first step (a start inside an obstacle's safe set, ...), without running.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from setbased.errors import InvalidParameterError
from setbased.sim.metrics import write_metrics_json
from setbased.sim.outputs import staged_directory

__all__ = [
    "PLATFORM_MODULES",
    "ProgressFn",
    "RunOutput",
    "check_scenario",
    "run_to_directory",
    "simulate",
]

#: Called as ``progress(done_steps, total_steps)`` during a run.
ProgressFn = Callable[[int, int], None]

#: platform -> (simulation module, plotting module)
PLATFORM_MODULES: dict[str, tuple[str, str]] = {
    "arm": ("setbased.sim.arm", "setbased.plotting.arm"),
    "vessel": ("setbased.sim.vessel", "setbased.plotting.vessel"),
    "unicycle": ("setbased.sim.multiagent", "setbased.plotting.unicycle"),
}


@dataclass(frozen=True)
class RunOutput:
    """What :func:`run_to_directory` produced."""

    metrics: dict[str, Any]
    files: tuple[Path, ...]
    result: Any


def _modules(scenario: Any) -> tuple[ModuleType, ModuleType]:
    platform = getattr(scenario, "platform", None)
    if platform not in PLATFORM_MODULES:
        raise InvalidParameterError("scenario.platform", platform, "is not a known platform")
    sim_name, plot_name = PLATFORM_MODULES[platform]
    return importlib.import_module(sim_name), importlib.import_module(plot_name)


def check_scenario(scenario: Any) -> None:
    """Run the platform's pre-simulation checks (what ``simulate`` would reject at start).

    Raises:
        SetbasedError: the same errors ``simulate`` raises before its first step.
    """
    sim, _ = _modules(scenario)
    check = getattr(sim, "check", None)
    if check is not None:
        check(scenario)


def simulate(scenario: Any, *, progress: ProgressFn | None = None) -> Any:
    """Simulate a validated scenario of any platform; returns the platform's result record."""
    sim, _ = _modules(scenario)
    return sim.simulate(scenario, progress=progress)


def run_to_directory(
    scenario: Any,
    out_dir: Path,
    *,
    animate: bool = False,
    figures: bool = True,
    progress: ProgressFn | None = None,
) -> RunOutput:
    """Simulate ``scenario`` and write ``metrics.json``, the series and the figures.

    Args:
        scenario: A validated scenario model.
        out_dir: Output directory (created if missing; written only if the run succeeds).
        animate: Also write a GIF animation.
        figures: Write the PNG figures (turn off for quick metric-only runs).
        progress: Optional progress callback.
    """
    sim, plot = _modules(scenario)
    with staged_directory(out_dir) as stage:  # nothing appears in out_dir unless all succeeds
        result = sim.simulate(scenario, progress=progress)
        metrics: dict[str, Any] = sim.compute_metrics(result)
        files = [write_metrics_json(metrics, stage / "metrics.json")]
        files.extend(sim.save_series(result, stage))
        if figures or animate:
            files.extend(plot.write_figures(result, stage, animate=animate))
    files = [out_dir / f.relative_to(stage) for f in files]
    return RunOutput(metrics=metrics, files=tuple(files), result=result)
