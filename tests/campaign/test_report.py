"""The report renders from the table alone: markdown plus the figures it names."""

from setbased.campaign import load_campaign, run_campaign, write_report
from setbased.cli.main import main
from tests.campaign.conftest import ARENA, ENCOUNTERS


def test_report_for_vessel_encounters(tmp_path, write_spec):
    out = tmp_path / "out"
    run_campaign(load_campaign(write_spec(ENCOUNTERS, 4)), out, workers=1)
    files = write_report(out)
    names = {f.name for f in files}
    assert {
        "report.md",
        "violation_rate.png",
        "clearance.png",
        "compliance.png",
        "time_per_run.png",
    } <= names
    text = (out / "report.md").read_text()
    for name in names - {"report.md"}:
        assert f"({name})" in text
        assert (out / name).stat().st_size > 5000
    assert "COLREGs compliance by encounter type" in text
    assert "| setbased | 4 | 0 |" in text
    # the per-run metrics side by side, with the medians of the table itself
    import pandas as pd

    frame = pd.read_parquet(out / "runs.parquet")
    assert "| controller | CPA [m] (median / worst) | extra path length [m]" in text
    row = next(
        line
        for line in text.splitlines()
        if line.startswith("| setbased | ") and "/" in line and "[" not in line
    )
    cpa = frame.loc[frame["controller"] == "setbased", "cpa_m"]
    assert row.split(" | ")[1] == f"{cpa.median():.3g} / {cpa.min():.3g}"


def test_cli_campaign_end_to_end_and_resume(tmp_path, write_spec, capsys):
    spec = write_spec(ARENA, 2)
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 0
    first = capsys.readouterr().out
    assert "2 runs (0 already in the table, 0 errors)" in first
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 0
    assert "0 runs (2 already in the table" in capsys.readouterr().out
    text = (out / "report.md").read_text()
    assert "Robotarium verdict" in text
    assert "path length per agent [m] (median)" in text  # 2 s: nobody arrives yet
    assert "closest pair [m] (median / worst)" in text
    # the controller's own time per step, from the table's per-run medians
    import pandas as pd

    frame = pd.read_parquet(out / "runs.parquet")
    head = next(line for line in text.splitlines() if "controller time per step" in line)
    row = next(
        line for line in text.splitlines() if line.startswith("| setbased | ") and " / " in line
    )
    column = head.split(" | ").index("controller time per step [ms] (median / worst)")
    times = 1e3 * frame["controller_time_per_step_s"]
    assert row.split(" | ")[column] == f"{times.median():.3g} / {times.max():.3g}"
