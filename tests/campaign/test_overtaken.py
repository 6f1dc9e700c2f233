"""The overtaken encounter in a campaign: generated, run (the scalar loop), judged."""

import logging

import pandas as pd

from setbased.campaign import load_campaign, run_campaign

OVERTAKEN = """
name = "tiny-overtaken"
family = "vessel-encounters"
seed = 11
count = COUNT
controllers = ["setbased", "none"]
[parameters]
encounter = "overtaken"
tcpa_s = { min = 300.0, max = 400.0 }
dt_s = 1.0
current_speed_mps = { min = 0.0, max = 0.5 }
"""


def test_overtaken_campaign_rows(tmp_path, write_spec, caplog):
    spec = load_campaign(write_spec(OVERTAKEN, 3))
    with caplog.at_level(logging.INFO, logger="setbased.campaign.execute"):
        run = run_campaign(spec, tmp_path / "o", workers=1)
    assert run.errors == 0
    assert "fast enough to be evaded" in caplog.text  # not batched: the reference loop
    df = pd.read_parquet(run.table_path)
    assert (df["param.start_situation"] == "overtaken").all()
    assert (df["param.target_speed_mps"] > 1.2 * df["param.speed_mps"] - 1e-9).all()
    setbased = df[df["controller"] == "setbased"]
    none = df[df["controller"] == "none"]
    assert (none["safe_set_violations"] > 0).all()  # the drawn encounters are real threats
    assert (setbased["safe_set_violations"] == 0).all()
    assert (setbased["colregs_compliant"]).all()
