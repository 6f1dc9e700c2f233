"""Campaigns: many generated scenarios, several controllers, one table and one report.

``setbased campaign SPEC --out DIR`` and the library calls behind it::

    from setbased.campaign import load_campaign, run_campaign, write_report

    spec = load_campaign("arena-crowds")          # a built-in campaign or a TOML file
    run = run_campaign(spec, Path("out"), workers=2)   # or scheduler="tcp://host:8786"
    write_report(Path("out"))                     # out/report.md and its PNG figures

See ``docs/campaign.md`` for the file format, the families and the report.
"""

from setbased.campaign.execute import CampaignRun, Task, flatten_metrics, run_campaign, run_task
from setbased.campaign.families import FAMILIES, Family
from setbased.campaign.report import wilson_interval, write_report
from setbased.campaign.spec import (
    CampaignError,
    CampaignSpec,
    builtin_campaigns,
    load_campaign,
    parse_campaign,
)
from setbased.campaign.table import read_table

__all__ = [
    "FAMILIES",
    "CampaignError",
    "CampaignRun",
    "CampaignSpec",
    "Family",
    "Task",
    "builtin_campaigns",
    "flatten_metrics",
    "load_campaign",
    "parse_campaign",
    "read_table",
    "run_campaign",
    "run_task",
    "wilson_interval",
    "write_report",
]
