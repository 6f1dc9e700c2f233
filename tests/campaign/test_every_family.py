"""Every campaign family with every controller of its platform: a small campaign of each, run
serially and on a Dask cluster whose scheduler and worker talk TCP on the loopback, gives the
same table (but the wall time), every row ran, and the report renders."""

import pandas as pd
import pytest

from setbased.campaign import load_campaign, run_campaign, write_report
from setbased.campaign.families import FAMILIES, PLATFORM_CONTROLLERS
from setbased.campaign.table import TIMING
from tests.campaign.conftest import loopback_cluster

#: One small campaign per family (its parameters; the controllers are all of the platform's).
SPECS = {
    "unicycle-arena": "agents = { min = 2, max = 3 }\nduration_s = 3.0\ncrowd = true\n",
    "unicycle-open": "agents = 6\nduration_s = 3.0\ncrowd = true\n",
    "vessel-encounters": (
        'tcpa_s = { min = 150.0, max = 200.0 }\ndt_s = 1.0\nencounter = "head-on"\n'
    ),
    "vessel-random": "n_targets = 1\n",
    "arm-obstacles": "",
}


def test_every_family_is_covered():
    assert set(SPECS) == set(FAMILIES)


@pytest.mark.parametrize("family", sorted(SPECS))
def test_family_with_every_controller_serial_and_on_a_tcp_cluster(family, tmp_path):
    controllers = PLATFORM_CONTROLLERS[FAMILIES[family].platform]
    names = ", ".join(f'"{c}"' for c in controllers)
    text = f'name = "every-{family}"\nfamily = "{family}"\nseed = 3\ncount = 1\n'
    text += f"controllers = [{names}]\n"
    if SPECS[family]:
        text += "[parameters]\n" + SPECS[family]
    path = tmp_path / "spec.toml"
    path.write_text(text)
    spec = load_campaign(path)
    assert tuple(spec.controllers) == controllers
    serial = run_campaign(spec, tmp_path / "serial", workers=1)
    with loopback_cluster(1, threads_per_worker=1) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        dask = run_campaign(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert serial.ran == dask.ran == len(controllers)
    a = pd.read_parquet(serial.table_path).drop(columns=list(TIMING), errors="ignore")
    b = pd.read_parquet(dask.table_path).drop(columns=list(TIMING), errors="ignore")
    pd.testing.assert_frame_equal(a, b)
    assert set(a["controller"]) == set(controllers)
    assert (a["status"] == "ok").all(), a.loc[a["status"] != "ok", "error"].tolist()
    files = write_report(tmp_path / "dask")
    text = files[0].read_text()
    for c in controllers:
        assert f"| {c} | 1 | 0 |" in text
