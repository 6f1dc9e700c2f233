import json
import math

import numpy as np
import pytest

from setbased.bench.vessel import run as bench_run
from setbased.cli.main import main
from setbased.scenarios import load_scenario, parse_scenario
from setbased.sim import run_to_directory
from setbased.sim.vessel import SERIES, compute_metrics, simulate
from setbased.sim.vessel_outputs import REJOIN_BAND_M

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
        for key in (*SERIES, "obstacle_xy_m", "distance_m", "safe_radius_m", "path_xy_m"):
            assert key in z.files, key
        assert z["distance_m"].shape == (m["steps"], 1)


def test_same_scenario_gives_bit_identical_results():
    a, b = simulate(_small()), simulate(_small())
    for name in SERIES:
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert np.array_equal(a.distance_m, b.distance_m)


def test_builtin_runs_from_the_cli(tmp_path, capsys):
    assert main(["run", "gunnerus-head-on", "--out", str(tmp_path), "--no-figures"]) == 0
    assert "safe_set_violations=0" in capsys.readouterr().out


def test_bench_reports_figures():
    res = bench_run(steps=300)
    assert res["steps"] == 300
    assert res["median_us"] > 0.0
    assert res["p99_us"] >= res["median_us"]
    assert res["backend"] == "fast"
    assert res["fast_run_steps"] == 301
    for key in ("reference_median_us", "controller_median_us", "kernel_median_us"):
        assert res[key] > 0.0
    assert res["reference_p99_us"] >= res["reference_median_us"]


def _two_ship_encounter(classifier="omega"):
    """Head-on ship, then a late crossing from the right (engaged after about 1130 s)."""
    sc = load_scenario("gunnerus-head-on")
    second = sc.targets[0].model_copy(
        update={"name": "second", "position_m": [-1300.0, 5000.0], "course_deg": 0.0}
    )
    return sc.model_copy(
        update={
            "targets": [*sc.targets, second],
            "duration_s": 2000.0,
            "colregs_classifier": classifier,
        }
    )


def test_general_encounter_file_with_many_targets_runs():
    res = simulate(_two_ship_encounter())
    assert res.distance_m.shape[1] == 2
    m = compute_metrics(res)
    assert m["safe_set_violations"] == 0
    assert m["mode_switches"] == 4
    assert m["rejoined_path"]
    assert m["reached_path_end"]
    first, second = m["obstacles"]
    for o in (first, second):
        assert o["safe_radius_m"] - 1.0 <= o["min_distance_m"] <= o["safe_radius_m"] + 15.0
        assert o["avoidance_activations"] == 1
        assert o["directions"] == [-1]
    assert first["situations"] == ["head-on"]
    assert second["situations"] == ["crossing-from-right"]
    # DCPA/TCPA as the encounter stood when each ship was first engaged (inside R_m)
    assert first["cpa_reference_time_s"] == pytest.approx(440.0, abs=1.0)  # 2200 m / 5 m/s
    assert first["dcpa_m"] < 1.0
    assert first["tcpa_s"] == pytest.approx(800.0 / 5.0, abs=1.0)  # R_m / closing speed
    assert second["cpa_reference_time_s"] > 1000.0
    i = round(second["cpa_reference_time_s"] / res.scenario.dt_s)
    assert res.distance_m[i, 1] <= second["mode_radius_m"] < res.distance_m[i - 1, 1]
    assert second["dcpa_m"] < second["safe_radius_m"]  # a real conflict when engaged
    assert 0.0 < second["tcpa_s"] < 400.0


def test_cpa_falls_back_to_t0_and_lists_are_empty_without_avoidance():
    sc = load_scenario("gunnerus-head-on")
    far = sc.targets[0].model_copy(update={"position_m": [3000.0, 3000.0], "course_deg": 0.0})
    m = compute_metrics(simulate(sc.model_copy(update={"targets": [far]})))
    (o,) = m["obstacles"]
    assert o["cpa_reference_time_s"] == 0.0
    assert o["situations"] == []
    assert o["directions"] == []
    assert o["situation"] is None
    # own minus target at t = 0: position (-3000, -3000) m, velocity (-1, 4) m/s
    tcpa = -(-3000.0 * -1.0 + -3000.0 * 4.0) / 17.0
    assert o["tcpa_s"] == pytest.approx(tcpa, rel=1e-9)
    assert o["dcpa_m"] == pytest.approx(math.hypot(-3000 - tcpa, -3000 + 4 * tcpa), rel=1e-9)


def test_crosstrack_rms_after_rejoin_covers_only_the_final_path_following():
    res = simulate(_two_ship_encounter())
    m = compute_metrics(res)
    mode, y_e = res.mode, res.cross_track_m
    back = int(np.flatnonzero((mode[1:] == 0) & (mode[:-1] == 1))[-1]) + 1
    start = back + int(np.flatnonzero(np.abs(y_e[back:]) <= REJOIN_BAND_M)[0])
    assert m["crosstrack_rms_after_rejoin_m"] == pytest.approx(
        float(np.sqrt(np.mean(y_e[start:] ** 2)))
    )
    assert m["crosstrack_rms_after_rejoin_m"] < REJOIN_BAND_M
    assert m["crosstrack_rms_m"] > m["crosstrack_rms_after_rejoin_m"]  # includes the returns


@pytest.mark.parametrize(
    ("name", "situation", "lam"),
    [
        ("gunnerus-munkholmen", "stationary", -1),
        ("gunnerus-head-on", "head-on", -1),
        ("gunnerus-crossing-right", "crossing-from-right", -1),
        ("gunnerus-overtaking", "overtaking", 1),
    ],
)
def test_bearing_classifier_scenarios(name, situation, lam):
    sc = load_scenario(name).model_copy(update={"colregs_classifier": "bearing"})
    m = compute_metrics(simulate(sc))
    assert m["safe_set_violations"] == 0
    assert m["rejoined_path"]
    (o,) = m["obstacles"]
    assert (o["situations"], o["directions"]) == ([situation], [lam])


def test_bearing_classifier_field_is_used_by_the_loop():
    # a crossing ship seen broad on the starboard bow: Fig. 9b's omega calls it crossing from
    # the right; by relative bearing it is outside the give-way table (no conflict)
    sc = _two_ship_encounter().model_copy(
        update={
            "targets": [
                _two_ship_encounter()
                .targets[1]
                .model_copy(update={"position_m": [-1000.0, 5000.0]})
            ]
        }
    )
    by_omega = compute_metrics(simulate(sc))["obstacles"][0]["situations"]
    by_bearing = compute_metrics(simulate(sc.model_copy(update={"colregs_classifier": "bearing"})))[
        "obstacles"
    ][0]["situations"]
    assert by_omega == ["crossing-from-right"]
    assert by_bearing == ["no-conflict"]


def test_recorder_blocks_match_a_direct_numpy_recording_mid_run_and_at_the_end():
    """The recorder stages steps in blocks; the arrays equal a row-by-row NumPy recording."""
    from setbased.scenarios.base import read_scenario
    from setbased.scenarios.vessel import VesselScenario
    from setbased.sim.vessel_build import _BLOCK, VesselRecorder, _build

    sc = read_scenario("gunnerus-head-on", VesselScenario)
    asm, plant = _build(sc, None)
    steps = 18 * _BLOCK + 37  # into the avoidance (from step 4400), not a multiple of the block
    recorder = VesselRecorder(sc, plant, steps, sc.path.build())
    ref_rows, ref_dist = [], []
    asm.controller.reset()
    state = asm.state0
    for k in range(steps):
        obs = plant.observe(state, k * asm.dt_s)
        cmd, dec = asm.controller.step(obs)
        recorder.record(k, k * asm.dt_s, state, obs, cmd, dec)
        x, y = state.own[0], state.own[1]
        ref_rows.append(
            (k * asm.dt_s, *state.own, cmd.surge_mps, cmd.heading_rad, dec.theta, dec.mode)
        )
        ref_dist.append([math.hypot(x - p[0], y - p[1]) for p in obs.target_positions_ne_m])
        state = plant.step(state, cmd, asm.dt_s)
        if k in (_BLOCK - 1, _BLOCK + 5):  # a result mid-run, at and off a block boundary
            mid = recorder.result("setbased")
            assert len(mid.t_s) == k + 1
            assert np.array_equal(mid.distance_m, np.array(ref_dist))
    res = recorder.result("setbased")
    ref = np.array(ref_rows)
    got = np.column_stack(
        [res.t_s, res.x_m, res.y_m, res.psi_rad, res.u_r_mps, res.v_r_mps, res.r_radps]
    )
    assert np.array_equal(got, ref[:, :7])
    assert np.array_equal(res.surge_des_mps, ref[:, 7])
    assert np.array_equal(res.psi_des_rad, ref[:, 8])
    assert np.array_equal(res.theta, ref[:, 9])
    assert np.array_equal(res.distance_m, np.array(ref_dist))
    assert np.array_equal(res.mode, ref[:, 10])
    assert res.mode.sum() > 100  # the encounter reached avoidance within the recorded steps
