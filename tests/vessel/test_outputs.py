import json

import numpy as np

from setbased.bench.vessel import run as bench_run
from setbased.cli.main import main
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim import run_to_directory
from setbased.sim.vessel import COLUMNS, simulate

from .helpers import scenario

COMMON = (
    "scenario",
    "platform",
    "steps",
    "duration_s",
    "min_clearance_m",
    "safe_set_violations",
    "mode_switches",
    "time_in_avoidance_s",
)
OBSTACLE = ("name", "min_distance_m", "dcpa_m", "tcpa_s", "situation", "direction")


def _small():
    return parse_scenario(
        scenario(
            duration_s=500.0,
            targets=[
                {
                    "name": "t",
                    "position_m": [0.0, 1400.0],
                    "course_deg": 270.0,
                    "speed_mps": 1.0,
                    "safe_radius_m": 200.0,
                    "mode_radius_m": 400.0,
                }
            ],
            path={"kind": "straight", "start_m": [0.0, 0.0], "end_m": [0.0, 2500.0]},
        )
    )


def test_run_to_directory_writes_metrics_series_figures_and_gif(tmp_path):
    out = run_to_directory(_small(), tmp_path, animate=True)
    names = sorted(p.name for p in out.files)
    assert names == [
        "animation.gif",
        "distance.png",
        "map.png",
        "metrics.json",
        "modes.png",
        "series.npz",
    ]
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in (
        *COMMON,
        "obstacles",
        "crosstrack_rms_m",
        "final_crosstrack_m",
        "extra_path_length_m",
    ):
        assert key in m, key
    assert m["platform"] == "vessel"
    for key in OBSTACLE:
        assert key in m["obstacles"][0]
    assert m["obstacles"][0]["situation"] == "head-on"
    assert m["obstacles"][0]["dcpa_m"] < 1.0  # on a collision course without avoidance
    assert m["extra_path_length_m"] > 0.0
    with np.load(tmp_path / "series.npz") as z:
        for key in (*COLUMNS, "obstacle_xy_m", "distance_m", "safe_radius_m", "path_xy_m"):
            assert key in z.files, key
        assert z["distance_m"].shape == (m["steps"], 1)


def test_same_scenario_gives_bit_identical_results():
    a, b = simulate(_small()), simulate(_small())
    assert np.array_equal(a.record, b.record, equal_nan=True)
    assert np.array_equal(a.distance_m, b.distance_m)


def test_builtin_runs_from_the_cli(tmp_path, capsys):
    assert main(["run", "gunnerus-head-on", "--out", str(tmp_path), "--no-figures"]) == 0
    assert "safe_set_violations=0" in capsys.readouterr().out


def test_bench_reports_figures():
    res = bench_run(steps=300)
    assert res["steps"] == 300
    assert res["median_us"] > 0.0
    assert res["p99_us"] >= res["median_us"]
    assert res["backend"] == "python-scalar"


def test_general_encounter_file_with_many_targets_runs():
    sc = load_scenario("gunnerus-head-on")
    targets = [
        *sc.targets,
        sc.targets[0].model_copy(update={"position_m": [2500.0, 4000.0], "course_deg": 200.0}),
    ]
    res = simulate(sc.model_copy(update={"targets": targets, "duration_s": 300.0}))
    assert res.distance_m.shape[1] == 2
