"""Shared builders for the multi-agent tests."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from setbased.mobile.paths import StraightPath
from setbased.unicycle.kernel import ControllerParams, FleetKernel
from setbased.unicycle.presets import PAPER_PARAMS
from setbased.unicycle.setup import path_arrays


def straight_controller(
    lines: list[tuple[tuple[float, float], tuple[float, float]]],
    *,
    params: ControllerParams | None = None,
    planned: bool = False,
) -> FleetKernel:
    """A controller for straight paths ``(start, end)``, agents at theta = 0."""
    paths = tuple(StraightPath(a, b) for a, b in lines)
    p = replace(params or PAPER_PARAMS, planned=planned)
    return FleetKernel(path_arrays(paths), p, np.zeros(len(paths)))


def poses_of(points: list[tuple[float, float, float]]) -> np.ndarray:
    """Poses (3, N) from (x, y, heading) triples."""
    return np.array(points, dtype=np.float64).T.copy()
