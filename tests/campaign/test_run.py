"""Running campaigns: one row per (run, controller), resumable, identical on every executor."""

import pandas as pd
import pytest

from setbased.campaign import load_campaign, read_table, run_campaign
from setbased.campaign.execute import Task, check_runnable, run_task, scenario_for
from setbased.campaign.table import TIMING
from tests.campaign.conftest import ARENA, ENCOUNTERS


def _table(path):
    return pd.read_parquet(path).drop(columns=list(TIMING), errors="ignore")


def _untimed(row):
    return {k: v for k, v in row.items() if k not in TIMING}


def test_rows_keys_parameters_and_metrics(tmp_path, write_spec):
    spec = load_campaign(write_spec(ARENA, 3))
    run = run_campaign(spec, tmp_path / "out", workers=1)
    assert (run.ran, run.skipped, run.errors, run.rows) == (3, 0, 0, 3)
    df = pd.read_parquet(run.table_path)
    assert list(df.columns[:7]) == [
        "family",
        "seed",
        "index",
        "controller",
        "status",
        "error",
        "wall_time_s",
    ]
    assert df["index"].tolist() == [0, 1, 2]
    assert set(df["controller"]) == {"setbased"}
    # every drawn parameter and every metric, nested ones flattened, lists summarised
    for column in ("param.agents", "param.preset", "param.paths", "param.velocities"):
        assert column in df
    for column in (
        "min_clearance_m",
        "safe_set_violations",
        "robotarium.accepted",
        "crosstrack_rms_m.max",
        "path_length_m.mean",
        "all_arrived",
    ):
        assert column in df, column
    assert df["param.agents"].between(2, 4).all()
    assert (df["agents"] == df["param.agents"]).all()
    assert (df["wall_time_s"] > 0).all()
    # the unicycle loop times each controller step: the median is in the table, next to the
    # whole run's wall time, and is a share of it
    assert df.columns[7] == "controller_time_per_step_s"
    per_step = df["controller_time_per_step_s"]
    assert (per_step > 0).all()
    assert (per_step * df["steps"] < df["wall_time_s"]).all()


def test_same_row_from_the_same_seed_and_index(write_spec):
    spec = load_campaign(write_spec(ARENA, 3))
    a = run_task(Task(spec, 2, "setbased"))
    b = run_task(Task(spec, 2, "setbased"))
    assert "controller_time_per_step_s" in a
    assert _untimed(a) == _untimed(b)
    s0, _p0 = scenario_for(spec, 0)
    s1, _p1 = scenario_for(spec, 1)
    assert s0.agents != s1.agents  # different runs draw different scenarios


def test_resume_skips_rows_already_in_the_table(tmp_path, write_spec):
    out = tmp_path / "out"
    spec2 = load_campaign(write_spec(ARENA, 2))
    run_campaign(spec2, out, workers=1)
    first = _table(out / "runs.parquet")
    again = run_campaign(spec2, out, workers=1)
    assert (again.ran, again.skipped) == (0, 2)
    spec4 = load_campaign(write_spec(ARENA, 4))  # the campaign grows: only runs 2, 3 are new
    grown = run_campaign(spec4, out, workers=1)
    assert (grown.ran, grown.skipped, grown.rows) == (2, 2, 4)
    table = _table(out / "runs.parquet")
    pd.testing.assert_frame_equal(table.iloc[:2].reset_index(drop=True), first)
    fresh = tmp_path / "fresh"
    run_campaign(spec4, fresh, workers=1)
    pd.testing.assert_frame_equal(table, _table(fresh / "runs.parquet"))


def test_resume_refuses_another_campaigns_table(tmp_path, write_spec):
    from setbased.campaign import CampaignError

    out = tmp_path / "out"
    run_campaign(load_campaign(write_spec(ARENA, 1)), out, workers=1)
    other = load_campaign(write_spec(ARENA.replace("seed = 11", "seed = 12"), 1, "b.toml"))
    with pytest.raises(CampaignError, match="different campaign"):
        run_campaign(other, out, workers=1)


def test_process_pool_equals_serial_bit_for_bit(tmp_path, write_spec):
    spec = load_campaign(write_spec(ENCOUNTERS, 4))
    serial = run_campaign(spec, tmp_path / "serial", workers=1)
    pool = run_campaign(spec, tmp_path / "pool", workers=2)
    assert pool.ran == 4
    pd.testing.assert_frame_equal(_table(serial.table_path), _table(pool.table_path))


def test_dask_local_cluster_equals_serial_bit_for_bit(tmp_path, write_spec):
    distributed = pytest.importorskip("distributed")
    spec = load_campaign(write_spec(ENCOUNTERS, 4))
    serial = run_campaign(spec, tmp_path / "serial", workers=1)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        dask = run_campaign(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask.ran == 4
    pd.testing.assert_frame_equal(_table(serial.table_path), _table(dask.table_path))


def test_unreachable_scheduler_is_a_campaign_error(tmp_path, write_spec):
    from setbased.campaign import CampaignError

    spec = load_campaign(write_spec(ENCOUNTERS, 1))
    with pytest.raises(CampaignError, match="scheduler"):
        run_campaign(spec, tmp_path / "o", scheduler="tcp://127.0.0.1:9", scheduler_timeout_s=1.0)


def test_metrics_filter_keeps_the_listed_columns(tmp_path, write_spec):
    text = ENCOUNTERS.replace(
        "[parameters]", 'metrics = ["min_clearance_m", "obstacles"]\n[parameters]'
    )
    run = run_campaign(load_campaign(write_spec(text, 1)), tmp_path / "o", workers=1)
    df = read_table(run.table_path)
    metric_cols = {c for c in df.columns if not c.startswith("param.")} - {
        "family",
        "seed",
        "index",
        "controller",
        "status",
        "error",
        "wall_time_s",
    }
    assert "min_clearance_m" in metric_cols
    assert metric_cols - {"min_clearance_m"}
    assert all(c.startswith("obstacles.") for c in metric_cols - {"min_clearance_m"})


def test_a_baseline_without_the_simulator_hook_is_refused_before_running(tmp_path, write_spec):
    import inspect

    from setbased.campaign import CampaignError
    from setbased.sim import unicycle as unicycle_sim

    spec = load_campaign(write_spec(ARENA.replace('["setbased"]', '["setbased", "orca"]'), 1))
    if "controller" in inspect.signature(unicycle_sim.simulate).parameters:
        check_runnable(spec)  # wired: the campaign runs the baseline
        run = run_campaign(spec, tmp_path / "o", workers=1)
        assert run.ran == 2
    else:
        with pytest.raises(CampaignError, match="controller="):
            run_campaign(spec, tmp_path / "o", workers=1)
        assert not (tmp_path / "o").exists()


def test_family_needing_another_area_says_so(write_spec):
    import importlib.util

    from setbased.campaign import CampaignError

    spec = load_campaign(write_spec('name = "a"\nfamily = "arm-obstacles"\nseed = 1\ncount = 1\n'))
    if importlib.util.find_spec("setbased.arm.random_family") is None:
        with pytest.raises(CampaignError, match="random_arm_scenario"):
            check_runnable(spec)
