"""The campaign table: one Parquet file, one row per (run, controller).

The file's schema metadata holds the campaign's identity (a hash of everything that decides a
row: family, seed, parameters) and the campaign file as JSON; resuming into a directory whose
table belongs to another campaign is refused. Writes go to a temporary file that replaces the
table in one rename, so an interrupted campaign never leaves a half-written table.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from setbased.campaign.spec import CampaignError, CampaignSpec

__all__ = ["KEY", "TIMING", "campaign_of", "read_table", "write_table"]

#: Columns identifying a row.
KEY = ("family", "seed", "index", "controller")
#: The columns that are measured wall times, the only ones that differ between two runs of a
#: campaign: the whole run (generation, simulation, metrics) and, where the platform records
#: it, the median time of one ``controller.step`` over the run's steps.
TIMING = ("wall_time_s", "controller_time_per_step_s")
_META_ID = b"setbased.campaign.identity"
_META_SPEC = b"setbased.campaign.spec"


def read_table(path: Path, spec: CampaignSpec | None = None) -> pd.DataFrame:
    """The table at ``path`` (empty when missing).

    Raises:
        CampaignError: unreadable, or ``spec`` given and the table is another campaign's.
    """
    if not path.is_file():
        empty: pd.DataFrame = pd.DataFrame()
        return empty
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowInvalid) as exc:
        raise CampaignError(str(path), "", f"not a readable campaign table: {exc}") from None
    meta = table.schema.metadata or {}
    if spec is not None and meta.get(_META_ID, b"").decode() != spec.identity():
        raise CampaignError(
            str(path),
            "",
            "this table belongs to a different campaign (family, seed or parameters differ): "
            "choose another --out",
        )
    frame: pd.DataFrame = table.to_pandas()
    return frame


def campaign_of(path: Path) -> dict[str, Any]:
    """The campaign file (as a mapping) stored with the table."""
    meta = pq.read_schema(path).metadata or {}
    data: dict[str, Any] = json.loads(meta.get(_META_SPEC, b"{}").decode())
    return data


def _sorted(frame: pd.DataFrame, spec: CampaignSpec) -> pd.DataFrame:
    order = {c: i for i, c in enumerate(spec.controllers)}
    rank = frame["controller"].map(lambda c: order.get(c, len(order)))
    frame = frame.assign(_rank=rank).sort_values(["index", "_rank", "controller"], kind="stable")
    out: pd.DataFrame = frame.drop(columns="_rank").reset_index(drop=True)
    return out


def write_table(
    path: Path, existing: pd.DataFrame, rows: list[dict[str, Any]], spec: CampaignSpec
) -> pd.DataFrame:
    """Write ``existing`` plus ``rows`` (sorted by index, controller) atomically."""
    new = pd.DataFrame.from_records(rows)
    frame = new if existing.empty else pd.concat([existing, new], ignore_index=True)
    frame = _sorted(frame, spec)
    front = [*KEY, "status", "error", *TIMING]
    params = sorted(c for c in frame.columns if c.startswith("param."))
    rest = sorted(c for c in frame.columns if c not in front and c not in params)
    frame = frame[[c for c in front if c in frame.columns] + params + rest]
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[_META_ID] = spec.identity().encode()
    meta[_META_SPEC] = spec.model_dump_json().encode()
    table = table.replace_schema_metadata(meta)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    written: pd.DataFrame = frame
    return written
