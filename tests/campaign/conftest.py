"""Tiny campaigns shared by the campaign tests."""

from pathlib import Path
from typing import Any

import pytest

ARENA = """
name = "tiny-arena"
family = "unicycle-arena"
seed = 11
count = COUNT
controllers = ["setbased"]
[parameters]
agents = { min = 2, max = 4 }
paths = ["straight", "sine", "mixed"]
duration_s = 2.0
"""

ENCOUNTERS = """
name = "tiny-encounters"
family = "vessel-encounters"
seed = 5
count = COUNT
[parameters]
encounter = ["head-on", "crossing-give-way", "crossing-stand-on", "overtaking"]
tcpa_s = { min = 150.0, max = 250.0 }
dt_s = 1.0
current_speed_mps = { min = 0.0, max = 0.5 }
"""


@pytest.fixture
def write_spec(tmp_path: Path):
    def write(text: str, count: int = 4, name: str = "spec.toml") -> Path:
        path = tmp_path / name
        path.write_text(text.replace("COUNT", str(count)))
        return path

    return write


def loopback_cluster(n_workers: int, **kwargs: Any) -> Any:
    """A real Dask ``LocalCluster`` whose scheduler (and workers) talk TCP on 127.0.0.1 (a
    context manager); ``kwargs`` go to ``LocalCluster``."""
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(
        n_workers=n_workers,
        processes=False,
        protocol="tcp://",
        dashboard_address=None,
        scheduler_kwargs={"host": "127.0.0.1"},
        **kwargs,
    )
