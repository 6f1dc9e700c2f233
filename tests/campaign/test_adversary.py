"""Regression tests from attacking the campaign command as a new user would."""

import datetime
import socket

import pytest

from setbased.campaign import load_campaign, run_campaign
from setbased.campaign.execute import check_scheduler
from setbased.campaign.spec import MAX_COUNT, CampaignError, parse_campaign
from setbased.cli.main import main
from tests.campaign.conftest import ENCOUNTERS, loopback_cluster

BASE = {"name": "t", "family": "vessel-encounters", "seed": 1, "count": 1}


@pytest.mark.parametrize(
    ("value", "field", "fragment"),
    [
        ({"min": 5.0, "max": 3.0}, "parameters.speed_mps", "must not be below min"),
        (float("nan"), "parameters.speed_mps", "finite"),
        ({"min": float("nan"), "max": 3.0}, "parameters.speed_mps.min", "finite"),
        ({"min": 3.0, "max": float("inf")}, "parameters.speed_mps.max", "finite"),
        ({"min": 3.0, "max": 4.0, "step": 1}, "parameters.speed_mps.step", "unknown key"),
        ({"min": 3.0}, "parameters.speed_mps", "both min and max"),
        ({"min": "3", "max": 4.0}, "parameters.speed_mps.min", "must be a number"),
        ([[1.0]], "parameters.speed_mps.0", "a list of values"),
        ([3.0, float("nan")], "parameters.speed_mps.1", "finite"),
        (datetime.date(2026, 1, 1), "parameters.speed_mps", "a list of values"),
    ],
)
def test_bad_parameter_value_names_the_field_not_pydantic_internals(value, field, fragment):
    with pytest.raises(CampaignError) as info:
        parse_campaign({**BASE, "parameters": {"speed_mps": value}}, source="c.toml")
    err = info.value
    assert err.field == field, err
    assert fragment in err.problem, err
    assert "function-after" not in str(err), err
    assert "more problem" not in str(err), err


def test_count_is_bounded_so_the_task_list_fits_in_memory():
    assert MAX_COUNT <= 1_000_000
    with pytest.raises(CampaignError, match="count"):
        parse_campaign({**BASE, "count": MAX_COUNT + 1})


def _free_loopback_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
    return port


def test_refused_scheduler_fails_at_once_not_after_the_timeout():
    address = f"tcp://127.0.0.1:{_free_loopback_port()}"
    # a long timeout: the error must come from the refusal, not from waiting it out
    with pytest.raises(CampaignError, match="cannot reach the Dask scheduler"):
        check_scheduler(address, 20.0)


def test_a_loopback_port_that_is_not_a_scheduler_does_not_hang():
    with socket.socket() as server:  # listens, accepts (in the kernel), never speaks
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        with pytest.raises(CampaignError, match="no Dask scheduler answered"):
            check_scheduler(address, 0.3)


def test_a_real_tcp_scheduler_passes_the_check():
    with loopback_cluster(0) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        check_scheduler(cluster.scheduler_address, 5.0)


@pytest.mark.parametrize(
    "address", ["nonsense", "", "tcp://127.0.0.1:99999", "tcp://:8786", "inproc://x", "udp://h:1"]
)
def test_cli_bad_scheduler_address_exits_2_with_one_line_and_no_out_dir(
    tmp_path, capsys, write_spec, address
):
    spec = write_spec(ENCOUNTERS, 1)
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--scheduler", address]) == 2
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("setbased: error: ")
    assert "scheduler" in lines[0]
    assert "internal error" not in lines[0]
    assert not out.exists()


def test_a_directory_named_like_the_table_is_refused_before_running(tmp_path, write_spec):
    spec = load_campaign(write_spec(ENCOUNTERS, 1))
    (tmp_path / "o" / "runs.parquet").mkdir(parents=True)
    with pytest.raises(CampaignError, match="not a file"):
        run_campaign(spec, tmp_path / "o", workers=1)
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["runs.parquet"]


@pytest.mark.parametrize("encounter", ["overtook", ["head-on", "overtook"]])
def test_an_unknown_encounter_is_refused_when_the_file_is_read(encounter):
    with pytest.raises(CampaignError, match="'overtook' is not one of") as info:
        parse_campaign({**BASE, "parameters": {"encounter": encounter}})
    assert info.value.field == "parameters.encounter"


def test_report_claims_no_violation_rate_when_metrics_filtered_it_out(tmp_path, write_spec):
    from setbased.campaign import write_report

    text = ENCOUNTERS.replace("[parameters]", 'metrics = ["cpa_m"]\n[parameters]')
    run_campaign(load_campaign(write_spec(text, 1)), tmp_path / "o", workers=1)
    files = write_report(tmp_path / "o")
    report = (tmp_path / "o" / "report.md").read_text()
    row = next(line for line in report.splitlines() if line.startswith("| setbased |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[3:5] == ["-", "-"], row  # runs with violation, rate: not measured
    assert "`safe_set_violations` is not in the table" in report
    assert not (tmp_path / "o" / "violation_rate.png").exists()
    assert all(f.exists() for f in files)


def test_cli_out_that_is_a_file_is_one_line_naming_out(tmp_path, capsys, write_spec):
    spec = write_spec(ENCOUNTERS, 1)
    out = tmp_path / "a-file"
    out.write_text("mine")
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "--out" in err
    assert "not a directory" in err
    assert out.read_text() == "mine"
