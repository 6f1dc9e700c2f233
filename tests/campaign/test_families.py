"""Families: generated scenarios are what they claim (encounter class, DCPA, arena margin)."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.campaign import (
    flatten_metrics,
    load_campaign,
    run_campaign,
    wilson_interval,
    write_report,
)
from setbased.campaign.crowds import open_crowd
from setbased.campaign.encounters import ENCOUNTERS, classify, standard_encounter
from setbased.campaign.execute import scenario_for
from setbased.campaign.families import FAMILIES, TARGET_TYPES
from setbased.errors import SetbasedError
from setbased.unicycle.crowds import MIN_START_SEPARATION_M, PATH_INSET_M, random_arena_crowd
from setbased.unicycle.setup import build
from setbased.vessel.derived import evasion_action_radius_m


def _enc_params(kind, rng):
    return {
        "encounter": kind,
        "speed_mps": float(rng.uniform(3, 5)),
        "target_speed_ratio": float(rng.uniform(0.3, 0.9)),
        "overtaken_speed_ratio": float(rng.uniform(1.2, 1.6)),
        "dcpa_m": float(rng.uniform(-100, 100)),
        "tcpa_s": float(rng.uniform(300, 600)),
        "course_jitter_deg": 5.0,
        "current_speed_mps": 0.0,
        "current_direction_deg": 0.0,
        "vessel_model": "kinematic",
        "safe_radius_m": 200.0,
        "mode_radius_m": 800.0,
        "dt_s": 0.5,
    }


def test_encounters_have_their_class_and_their_dcpa_tcpa():
    """Straight-line CPA of every generated encounter equals the drawn (|dcpa|, tcpa)."""
    counts = dict.fromkeys(ENCOUNTERS, 0)
    for seed in range(60):
        rng = np.random.default_rng(seed)
        kind = ENCOUNTERS[seed % len(ENCOUNTERS)]
        p = _enc_params(kind, rng)
        sc, derived = standard_encounter(rng, p, name="e")
        assert derived["start_situation"] == kind
        t = sc.targets[0]
        c = math.radians(t.course_deg)
        rel_p = np.array(t.position_m)
        rel_v = np.array([t.speed_mps * math.cos(c) - sc.speed_mps, t.speed_mps * math.sin(c)])
        tcpa = -rel_p @ rel_v / (rel_v @ rel_v)
        dcpa = np.hypot(*(rel_p + rel_v * tcpa))
        assert math.isclose(tcpa, p["tcpa_s"], rel_tol=1e-9)
        assert math.isclose(dcpa, abs(p["dcpa_m"]), rel_tol=1e-9, abs_tol=1e-6)
        if kind == "overtaken":  # the one faster target, with R_m raised to evade it
            assert t.speed_mps == p["overtaken_speed_ratio"] * sc.speed_mps > sc.speed_mps
            need = evasion_action_radius_m(
                safe_radius_m=t.safe_radius_m,
                speed_mps=sc.speed_mps,
                target_speed_mps=t.speed_mps,
                turning=sc.turning(),
            )
            assert t.mode_radius_m >= max(need, p["mode_radius_m"])
        else:
            assert t.speed_mps < 0.95 * sc.speed_mps
        counts[kind] += 1
    assert min(counts.values()) >= 10


def test_classify_worked_examples():
    assert classify((0, 0), 0, 4, (3000, 10), 180, 3) == "head-on"
    assert classify((0, 0), 0, 4, (1000, 1000), 270, 3) == "crossing-give-way"
    assert classify((0, 0), 0, 4, (1000, -1000), 90, 3) == "crossing-stand-on"
    assert classify((0, 0), 0, 4, (500, 5), 0, 2) == "overtaking"
    assert classify((0, 0), 0, 2, (-500, 5), 0, 4) == "overtaken"


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    agents=st.integers(2, 12),
    paths=st.sampled_from(["straight", "sine", "mixed"]),
    duration_s=st.sampled_from([0.0, 10.0]),
)
def test_arena_family_uses_the_library_generator(seed, agents, paths, duration_s):
    """The family's crowd is the library's (same draws), with its stated time limit."""
    p = {
        "agents": agents,
        "preset": "gternal",
        "velocities": "planned",
        "crowd": True,
        "paths": paths,
        "duration_s": duration_s,
    }
    sc, derived = FAMILIES["unicycle-arena"].generate(np.random.default_rng(seed), p, "a")
    lib, lib_params = random_arena_crowd(
        np.random.default_rng(seed),
        n_agents=agents,
        preset="gternal",
        velocities="planned",
        sine_fraction={"straight": 0.0, "sine": 1.0, "mixed": 0.5}[paths],
    )
    assert sc.agents == lib.agents
    assert sc.name == "a"
    assert derived["time_limit_s"] == lib_params["time_limit_s"]
    assert sc.duration_s == (duration_s or lib_params["time_limit_s"])
    if paths == "straight":
        assert derived["sine_paths"] == 0
    setup = build(sc)  # the platform accepts it (starts outside R_s, valid paths)
    (x0, x1), (y0, y1) = (-1.6, 1.6), (-1.0, 1.0)
    for path in setup.paths:
        pts = path.points(np.linspace(path.theta_start, path.theta_end, 400))
        assert pts[:, 0].min() >= x0 + PATH_INSET_M - 1e-9
        assert pts[:, 0].max() <= x1 - PATH_INSET_M + 1e-9
        assert pts[:, 1].min() >= y0 + PATH_INSET_M - 1e-9
        assert pts[:, 1].max() <= y1 - PATH_INSET_M + 1e-9
    starts = setup.poses0[:2].T
    d = np.hypot(*(starts[:, None] - starts[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(agents, 1)].min() >= MIN_START_SEPARATION_M - 1e-9


def test_open_crowd_density_and_separation():
    p = {
        "agents": 200,
        "preset": "gternal",
        "velocities": "planned",
        "duration_s": 5.0,
        "density_per_m2": 1.0,
        "start_separation_m": 0.45,
    }
    sc = open_crowd(np.random.default_rng(3), p, name="o")
    setup = build(sc)
    xy = setup.poses0[:2].T
    assert np.hypot(*xy.T).max() <= math.sqrt(200 / math.pi) + 1e-9
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(200, 1)].min() >= 0.45


def test_wilson_worked_examples():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0
    assert math.isclose(hi, 0.27754, abs_tol=1e-5)
    lo, hi = wilson_interval(5, 10)
    assert math.isclose(lo, 0.23659, abs_tol=1e-5)
    assert math.isclose(hi, 0.76341, abs_tol=1e-5)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_flatten_metrics():
    flat = flatten_metrics(
        {
            "a": 1,
            "b": {"c": 2.0, "d": {"e": True}},
            "l": [1.0, 3.0],
            "g": [1.0, None],
            "f": [True, False],
            "s": ["x", None],
            "obstacles": [{"m": 1.0, "k": "t"}, {"m": 3.0, "k": "u"}],
        }
    )
    assert flat == {
        "a": 1,
        "b.c": 2.0,
        "b.d.e": True,
        "l.min": 1.0,
        "l.mean": 2.0,
        "l.max": 3.0,
        "g.missing": 1,
        "g.min": 1.0,
        "g.max": 1.0,
        "f.all": False,
        "f.count": 1,
        "s.all": "x|",
        "obstacles.m.min": 1.0,
        "obstacles.m.mean": 2.0,
        "obstacles.m.max": 3.0,
        "obstacles.k.all": "t|u",
    }


def test_random_vessel_family_puts_the_draw_in_its_current_and_refuses_gunnerus_overspeed(
    tmp_path,
):
    fam = FAMILIES["vessel-random"]
    params = {
        "n_targets": 2,
        "speed_mps": 10.0,
        "model": "kinematic",
        "current_speed_mps": 1.5,
        "current_direction_deg": 200.0,
    }
    sc, _ = fam.generate(np.random.default_rng(5), params, "x")
    assert (sc.current.speed_mps, sc.current.direction_deg) == (1.5, 200.0)
    assert sc.speed_mps == 10.0
    assert len(sc.targets) == 2
    still, _ = fam.generate(np.random.default_rng(5), {**params, "current_speed_mps": 0.0}, "x")
    assert still.current.speed_mps == 0.0
    assert [t.position_m for t in still.targets] == [t.position_m for t in sc.targets]
    # the built-in campaign at 10 m/s draws what its file says
    spec = load_campaign("vessel-random-10mps-current")
    drawn, p = scenario_for(spec, 0)
    assert 0.2 <= p["current_speed_mps"] <= 2.5
    assert drawn.current.speed_mps == p["current_speed_mps"]
    # a Gunnerus faster than its steady top speed is refused when the file is read
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "bad"\nfamily = "vessel-random"\nseed = 1\ncount = 1\n'
        '[parameters]\nspeed_mps = { min = 4.0, max = 9.5 }\nmodel = ["gunnerus", "kinematic"]\n'
    )
    with pytest.raises(SetbasedError, match=r"steady top speed 9\.28"):
        load_campaign(bad)
    # a current the schema would refuse in every draw (not below 0.8 x the slowest speed)
    bad.write_text(
        'name = "bad"\nfamily = "vessel-random"\nseed = 1\ncount = 1\n'
        "[parameters]\nspeed_mps = { min = 3.0, max = 5.0 }\n"
        "current_speed_mps = { min = 0.5, max = 2.5 }\n"
    )
    with pytest.raises(SetbasedError, match=r"current_speed_mps': up to 2\.5 m/s"):
        load_campaign(bad)


def test_random_vessel_campaign_counts_the_verdicts_of_every_target(tmp_path):
    spec_file = tmp_path / "multi.toml"
    spec_file.write_text(
        'name = "multi"\nfamily = "vessel-random"\nseed = 11\ncount = 3\n'
        'controllers = ["setbased"]\n[parameters]\nn_targets = 3\nspeed_mps = 10.0\n'
    )
    done = run_campaign(load_campaign(spec_file), tmp_path / "out", workers=1)
    assert done.errors == 0
    table = pd.read_parquet(done.table_path)
    keys = [k.replace("-", "_") for k in TARGET_TYPES]
    judged = sum(int(table[f"targets_{k}_{v}"].sum()) for k in keys for v in ("passed", "failed"))
    engaged = int((table["colregs.encounter.all"].str.split("|").explode() != "not-engaged").sum())
    assert judged == engaged > 0  # every engaged target counted once, under its type
    passed = sum(int(table[f"targets_{k}_passed"].sum()) for k in keys)
    assert passed == int(table["colregs_passed"].sum()) - int(
        (table["colregs.encounter.all"].str.split("|").explode() == "not-engaged").sum()
    )
    write_report(tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text()
    assert "COLREGs verdicts per target ship" in report
