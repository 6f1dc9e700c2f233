"""The campaign report: ``report.md`` with figures, written from the table alone.

Figures (PNG, next to the report):

* ``violation_rate.png``: per controller, the fraction of runs with at least one safe-set
  violation (``safe_set_violations > 0``), with its 95 % Wilson score interval;
* ``clearance.png``: the empirical distribution (ECDF) of ``min_clearance_m`` per controller
  and, for vessel families, of the closest point of approach reached (``cpa_m``, else the
  targets' ``obstacles.min_distance_m.min``);
* ``compliance.png`` (when the table has ``colregs_compliant``): the compliant fraction per
  encounter type and controller, with Wilson intervals;
* ``time_per_run.png``: wall time per run per controller (box plot).

Tables: the violation summary; per-run metrics side by side (CPA, extra path length,
arrival, path length, closest pair, final error, wall time per simulated step:
whichever the family records); the Robotarium verdict and arrival (unicycles); COLREGs
compliance by encounter type (vessels); COLREGs verdicts per target ship by encounter type
(multi-ship vessel families).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from setbased.campaign.table import campaign_of, read_table

__all__ = ["wilson_interval", "write_report"]

_Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, *, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default); (nan, nan) if n = 0."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def _controllers(frame: pd.DataFrame, spec: dict[str, Any]) -> list[str]:
    listed = [c for c in spec.get("controllers", []) if c in set(frame["controller"])]
    return listed + sorted(set(frame["controller"]) - set(listed))


def _rate_plot(ax: Any, labels: list[str], k: list[int], n: list[int], ylabel: str) -> None:
    x = np.arange(len(labels))
    p = np.array([ki / ni if ni else np.nan for ki, ni in zip(k, n)])
    lo, hi = zip(*(wilson_interval(ki, ni) for ki, ni in zip(k, n))) if labels else ((), ())
    err = np.clip(np.array([p - np.array(lo), np.array(hi) - p]), 0.0, None)
    ax.bar(x, p, color="tab:blue", alpha=0.6)
    ax.errorbar(x, p, yerr=err, fmt="none", ecolor="k", capsize=6)
    for xi, pi, ki, ni in zip(x, p, k, n):
        ax.annotate(
            f"{ki}/{ni}",
            (xi, 0.0),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            fontsize=8,
        )
        del pi
    ax.set_xticks(x, labels)
    ax.set_ylim(0.0, 1.0)
    ax.set_ylabel(ylabel)


def _ecdf(ax: Any, frame: pd.DataFrame, column: str, controllers: list[str], label: str) -> None:
    for c in controllers:
        v = np.sort(frame.loc[frame["controller"] == c, column].dropna().to_numpy(float))
        if v.size:
            ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=f"{c} (n={v.size})")
    ax.set_xlabel(label)
    ax.set_ylabel("fraction of runs <= x")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _fmt(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


#: The per-run metrics of the report's side-by-side table (column, heading, statistics), each
#: shown when the table has it: medians, and the worst value where one side is worse.
_METRICS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("cpa_m", "CPA [m]", ("median", "min")),
    ("extra_path_length_m", "extra path length [m]", ("median", "max")),
    ("arrival_time_s.max", "last arrival [s]", ("median", "max")),
    ("path_length_per_agent_m.mean", "path length per agent [m]", ("median",)),
    ("min_pair_distance_m", "closest pair [m]", ("median", "min")),
    ("final_position_error_m", "final position error [m]", ("median", "max")),
)


def _metric_lines(ok: pd.DataFrame, controllers: list[str]) -> list[str]:
    """The side-by-side table of per-run metrics (medians over the runs; ``/`` the worst),
    with the simulated time per step (wall time per run / steps: the whole step of the
    campaign's loop, plant and recording included, not a benchmark) and, where the platform
    times it, the controller's own time per step (the median over the runs of each run's
    median ``controller.step`` time; campaign workers share the machine, so a benchmark
    measures it better)."""
    present = [m for m in _METRICS if m[0] in ok]
    per_step = "steps" in ok
    own = "controller_time_per_step_s" in ok
    if not present and not per_step and not own:
        return []
    head = [
        label + (" (median / worst)" if len(stats) > 1 else " (median)")
        for _, label, stats in present
    ]
    if own:
        head.append("controller time per step [ms] (median / worst)")
    if per_step:
        head.append("wall time per step [ms] (median)")
    lines = [
        "## Per-run metrics, side by side",
        "",
        "| controller | " + " | ".join(head) + " |",
        "| --- |" + " --- |" * len(head),
    ]
    for c in controllers:
        sub = ok[ok["controller"] == c]
        cells = []
        for column, _, stats in present:
            values = pd.to_numeric(sub[column], errors="coerce").dropna()
            if not len(values):
                cells.append("-")
                continue
            cells.append(" / ".join(_fmt(float(getattr(values, stat)())) for stat in stats))
        if own:
            times = pd.to_numeric(sub["controller_time_per_step_s"], errors="coerce").dropna()
            cells.append(
                f"{_fmt(1e3 * float(times.median()))} / {_fmt(1e3 * float(times.max()))}"
                if len(times)
                else "-"
            )
        if per_step:
            steps = pd.to_numeric(sub["steps"], errors="coerce")
            rate = (sub["wall_time_s"] / steps.where(steps > 0)).dropna()
            cells.append(_fmt(1e3 * float(rate.median())) if len(rate) else "-")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def _target_verdict_lines(ok: pd.DataFrame, controllers: list[str]) -> list[str]:
    """COLREGs verdicts per target ship by encounter type (multi-ship families:
    ``targets_<type>_passed`` / ``_failed`` columns), and stand-on port turns."""
    kinds = [
        c[len("targets_") : -len("_passed")]
        for c in ok.columns
        if c.startswith("targets_") and c.endswith("_passed") and f"{c[:-7]}_failed" in ok
    ]
    if not kinds:
        return []
    lines = [
        "## COLREGs verdicts per target ship (type at first engagement)",
        "",
        "| controller | " + " | ".join(k.replace("_", "-") for k in kinds) + " | "
        "stand-on first turns to port (alone) |",
        "| --- |" + " --- |" * (len(kinds) + 1),
    ]
    for c in controllers:
        sub = ok[ok["controller"] == c]
        cells = []
        for k in kinds:
            passed = int(sub[f"targets_{k}_passed"].sum())
            total = passed + int(sub[f"targets_{k}_failed"].sum())
            cells.append(f"{passed}/{total}")
        port = int(sub["stand_on_port_turns"].sum()) if "stand_on_port_turns" in sub else "-"
        lines.append(f"| {c} | " + " | ".join(cells) + f" | {port} |")
    return [*lines, ""]


def write_report(out_dir: Path, *, title: str | None = None) -> list[Path]:
    """Write ``report.md`` and its figures from ``out_dir/runs.parquet``; returns the files.

    Raises:
        CampaignError: the table is missing or unreadable.
    """
    from setbased.campaign.spec import CampaignError
    from setbased.plotting.style import new_figure, save_figure

    table_path = Path(out_dir) / "runs.parquet"
    if not table_path.is_file():
        raise CampaignError(str(table_path), "", "no campaign table here")
    frame = read_table(table_path)
    spec = campaign_of(table_path)
    controllers = _controllers(frame, spec)
    ok = frame[frame["status"] == "ok"]
    files: list[Path] = []
    lines = [
        f"# Campaign report: {title or spec.get('name', '?')}",
        "",
        f"Family `{spec.get('family')}`, seed {spec.get('seed')}, {frame['index'].nunique()} "
        f"scenarios x {len(controllers)} controllers = {len(frame)} rows "
        f"({int((frame['status'] != 'ok').sum())} could not be built or run). "
        "Intervals are 95 % Wilson score intervals.",
        "",
    ]
    # violation rate (not claimed when the campaign's ``metrics`` filtered the column out)
    measured = "safe_set_violations" in ok
    k, n = [], []
    for c in controllers:
        sub = ok[ok["controller"] == c]
        n.append(len(sub))
        k.append(int((sub["safe_set_violations"] > 0).sum()) if measured else 0)
    if measured:
        fig, ax = new_figure(figsize=(6.0, 4.0))
        _rate_plot(ax, controllers, k, n, "runs with a safe-set violation")
        ax.set_title("Violation rate per controller (95 % Wilson interval)")
        files.append(save_figure(fig, Path(out_dir) / "violation_rate.png"))
    # summary table
    lines += [
        "| controller | runs | errors | runs with violation | rate [95 % CI] | "
        "median min clearance [m] | worst min clearance [m] | median time per run [s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c, ki, ni in zip(controllers, k, n):
        sub = ok[ok["controller"] == c]
        errs = int(((frame["controller"] == c) & (frame["status"] != "ok")).sum())
        lo, hi = wilson_interval(ki, ni)
        clear = sub["min_clearance_m"].dropna() if "min_clearance_m" in sub else pd.Series([])
        rate = (
            f"{ki} | {_fmt(ki / ni if ni else math.nan)} [{_fmt(lo)}, {_fmt(hi)}]"
            if measured
            else "- | -"
        )
        lines.append(
            f"| {c} | {ni} | {errs} | {rate} "
            f"| {_fmt(float(clear.median()) if len(clear) else None)} | "
            f"{_fmt(float(clear.min()) if len(clear) else None)} | "
            f"{_fmt(float(sub['wall_time_s'].median()) if len(sub) else None)} |"
        )
    lines += (
        ["", "![violation rate](violation_rate.png)", ""]
        if measured
        else ["", "`safe_set_violations` is not in the table (the campaign's `metrics`).", ""]
    )
    # clearance / CPA
    cpa_col = next((c for c in ("cpa_m", "obstacles.min_distance_m.min") if c in ok), None)
    panels = [("min_clearance_m", "min clearance (distance - R_s) [m]")]
    if cpa_col is not None:
        panels.append((cpa_col, "closest point of approach reached [m]"))
    if "min_clearance_m" in ok:
        fig, axes = new_figure(1, len(panels), figsize=(6.0 * len(panels), 4.0), squeeze=False)
        for ax, (col, label) in zip(axes[0], panels):
            _ecdf(ax, ok, col, controllers, label)
        axes[0][0].axvline(0.0, color="tab:red", lw=1)
        fig.suptitle("Clearance distributions")
        files.append(save_figure(fig, Path(out_dir) / "clearance.png"))
        lines += ["## Clearance", "", "![clearance](clearance.png)", ""]
    lines += _metric_lines(ok, controllers)
    # unicycle extras
    if "robotarium.accepted" in ok:
        within = "arrived_within_limit" in ok
        arrival = (
            "runs where every agent arrived within the stated limit (`param.time_limit_s`)"
            if within
            else "runs where every agent arrived"
        )
        lines += [
            "## Robotarium verdict and arrival",
            "",
            "| controller | runs the Robotarium would accept | collision-pair steps (sum) | "
            f"boundary steps (sum) | actuator warnings (sum) | {arrival} |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for c in controllers:
            sub = ok[ok["controller"] == c]
            acc = int(sub["robotarium.accepted"].astype(bool).sum())
            column = "arrived_within_limit" if within else "all_arrived"
            arrived = f"{int(sub[column].astype(bool).sum())}/{len(sub)}" if column in sub else "-"
            actuator = (
                str(int(sub["robotarium.actuator_warnings"].sum()))
                if "robotarium.actuator_warnings" in sub
                else "-"
            )
            lines.append(
                f"| {c} | {acc}/{len(sub)} | "
                f"{int(sub['robotarium.collision_pair_steps'].sum())} | "
                f"{int(sub['robotarium.boundary_steps'].sum())} | {actuator} | {arrived} |"
            )
        lines.append("")
    lines += _target_verdict_lines(ok, controllers)
    # compliance
    if "colregs_compliant" in ok and "param.encounter" in ok:
        types = [t for t in dict.fromkeys(ok["param.encounter"])]
        fig, ax = new_figure(figsize=(max(6.0, 1.6 * len(types) * len(controllers)), 4.0))
        width = 0.8 / max(1, len(controllers))
        lines += [
            "## COLREGs compliance by encounter type",
            "",
            "| encounter | " + " | ".join(controllers) + " |",
            "| --- |" + " --- |" * len(controllers),
        ]
        cells: dict[str, list[str]] = {t: [] for t in types}
        for j, c in enumerate(controllers):
            ks, ns = [], []
            for t in types:
                sub = ok[(ok["controller"] == c) & (ok["param.encounter"] == t)]
                kk, nn = int(sub["colregs_compliant"].astype(bool).sum()), len(sub)
                ks.append(kk)
                ns.append(nn)
                lo, hi = wilson_interval(kk, nn)
                cells[t].append(f"{kk}/{nn} [{_fmt(lo)}, {_fmt(hi)}]")
            x = np.arange(len(types)) + (j - (len(controllers) - 1) / 2) * width
            p = np.array([a / b if b else np.nan for a, b in zip(ks, ns)])
            lo_hi = np.array([wilson_interval(a, b) for a, b in zip(ks, ns)])
            ax.bar(x, p, width=width, label=c, alpha=0.7)
            ax.errorbar(
                x,
                p,
                yerr=np.clip([p - lo_hi[:, 0], lo_hi[:, 1] - p], 0.0, None),
                fmt="none",
                ecolor="k",
                capsize=4,
            )
        for t in types:
            lines.append(f"| {t} | " + " | ".join(cells[t]) + " |")
        ax.set_xticks(np.arange(len(types)), types, rotation=15)
        ax.set_ylim(0.0, 1.05)
        ax.set_ylabel("compliant fraction")
        ax.legend(fontsize=8)
        ax.set_title("COLREGs compliance by encounter type (95 % Wilson interval)")
        files.append(save_figure(fig, Path(out_dir) / "compliance.png"))
        lines += ["", "![compliance](compliance.png)", ""]
    # time per run
    fig, ax = new_figure(figsize=(6.0, 4.0))
    data = [ok.loc[ok["controller"] == c, "wall_time_s"].to_numpy(float) for c in controllers]
    if any(len(d) for d in data):
        ax.boxplot([d if len(d) else [np.nan] for d in data])
        ax.set_xticks(np.arange(1, len(controllers) + 1), controllers)
    ax.set_ylabel("wall time per run [s]")
    ax.set_title("Time per run (build + simulate + metrics, one worker)")
    files.append(save_figure(fig, Path(out_dir) / "time_per_run.png"))
    lines += ["## Time per run", "", "![time per run](time_per_run.png)", ""]
    report = Path(out_dir) / "report.md"
    report.write_text("\n".join(lines))
    files.insert(0, report)
    return files
