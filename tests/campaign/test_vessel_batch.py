"""Vessel campaigns on the batch simulator write the same table as on the scalar loop."""

import logging

import pandas as pd

from setbased.campaign import load_campaign, run_campaign
from setbased.campaign.execute import Task, run_chunk, run_task
from setbased.campaign.table import TIMING
from setbased.sim import vessel_batch
from tests.campaign.conftest import ENCOUNTERS

RANDOM = """
name = "tiny-random"
family = "vessel-random"
seed = 3
count = COUNT
[parameters]
n_targets = { min = 1, max = 3 }
model = ["kinematic", "gunnerus"]
"""


def _table(path):
    df = pd.read_parquet(path).drop(columns=list(TIMING), errors="ignore")
    return df.sort_values(["index", "controller"]).reset_index(drop=True)


def test_the_table_is_the_same_with_and_without_the_batch(tmp_path, write_spec, monkeypatch):
    batched: list[int] = []
    original = vessel_batch.simulate_batch

    def spy(scenarios, **kwargs):
        batched.append(len(scenarios))
        return original(scenarios, **kwargs)

    monkeypatch.setattr(vessel_batch, "simulate_batch", spy)
    for text, count in ((ENCOUNTERS, 4), (RANDOM, 3)):
        spec = load_campaign(write_spec(text, count))
        on = run_campaign(spec, tmp_path / f"{spec.name}-batch", workers=1)
        off = run_campaign(spec, tmp_path / f"{spec.name}-scalar", workers=1, batch=False)
        assert on.errors == 0
        pd.testing.assert_frame_equal(_table(on.table_path), _table(off.table_path))
    assert sum(batched) == 7  # every run of both campaigns went through the batch


def test_unsupported_runs_fall_back_with_the_reason_logged(write_spec, caplog):
    spec = load_campaign(
        write_spec(
            ENCOUNTERS.replace("[parameters]", 'controllers = ["setbased", "none"]\n[parameters]'),
            2,
        )
    )
    tasks = [Task(spec, i, c) for i in range(2) for c in ("setbased", "none")]
    with caplog.at_level(logging.INFO, logger="setbased.campaign.execute"):
        rows = run_chunk(tasks)
    assert [r["controller"] for r in rows] == ["setbased", "none", "setbased", "none"]
    assert "scalar loop, not batched: controller 'none'" in caplog.text
    for task, row in zip(tasks, rows):
        ref = run_task(task)
        for timing in TIMING:
            row.pop(timing, None), ref.pop(timing, None)
        assert repr(row) == repr(ref)
