"""One meaning per metric name (``docs/metrics.md``): checked on one run of each platform.

Every common key is present, in the documented order, the tolerance of
``safe_set_violations`` is written into ``metrics.json``, and ``safe_set_violations`` and
``mode_switches`` recount from ``series.npz`` with the documented definitions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from setbased.scenarios import load_scenario
from setbased.sim import run_to_directory
from setbased.sim.metrics import COMMON_METRICS

TOLERANCE_M = {"arm": 1e-3, "vessel": 1.0, "unicycle": 0.0}


def _changes(mode: np.ndarray) -> int:
    return int(np.count_nonzero(mode[1:] != mode[:-1]))


def _recount(platform: str, z: dict[str, np.ndarray], tol: float) -> tuple[int, int]:
    """(safe_set_violations, mode_switches) from the saved series."""
    if platform == "arm":
        clearance = np.min(z["clearance_m"], axis=1)
        return int(np.count_nonzero(clearance < -tol)), _changes(z["mode"])
    if platform == "vessel":
        clearance = np.min(z["distance_m"] - z["safe_radius_m"][None, :], axis=1)
        active_task = np.where(z["mode"] == 1, z["active"], -1.0)
        return int(np.count_nonzero(clearance < -tol)), _changes(active_task)
    safe = float(z["safe_radius_m"])
    return int(np.count_nonzero(z["min_pair_distance_m"] < safe - tol)), _changes(z["active"])


@pytest.mark.parametrize(
    ("name", "switches"),
    [("ur5-column", 2), ("gunnerus-head-on", 2), ("robotarium-straight-4", None)],
)
def test_common_metrics_mean_the_same_everywhere(
    tmp_path: Path, name: str, switches: int | None
) -> None:
    scenario = load_scenario(name)
    out = run_to_directory(scenario, tmp_path / name, figures=False)
    metrics = json.loads((tmp_path / name / "metrics.json").read_text())
    assert [key for key in metrics if key in COMMON_METRICS] == list(COMMON_METRICS)
    platform = metrics["platform"]
    tol = metrics["safe_set_violation_tolerance_m"]
    assert tol == TOLERANCE_M[platform]
    with np.load(tmp_path / name / "series.npz") as npz:
        z = {key: npz[key] for key in npz.files}
    violations, recounted = _recount(platform, z, tol)
    assert metrics["safe_set_violations"] == violations
    assert metrics["mode_switches"] == recounted
    assert recounted >= 2  # the run did avoid something: the recount is not vacuous
    if switches is not None:
        assert recounted == switches
    assert metrics["time_in_avoidance_s"] > 0.0
    assert out.metrics["min_clearance_m"] >= -tol


def test_the_metric_table_lists_every_common_key() -> None:
    table = (Path(__file__).parent.parent / "docs" / "metrics.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    documented = {key.strip("` ") for row in rows for key in row.split("|")[1].split(",")}
    assert set(COMMON_METRICS) <= documented
    assert "min_saturation_scale" in documented
