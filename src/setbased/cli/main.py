"""The ``setbased`` command line: argument parsing, logging, progress bars; nothing else.

Exit status: 0 success, 1 a check that ran and failed (e.g. a Robotarium verdict of "will not
run"), 2 invalid input (one readable line on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from setbased.errors import ScenarioError, SetbasedError

__all__ = ["main"]

log = logging.getLogger("setbased")


def _cmd_list(args: argparse.Namespace) -> int:
    from setbased.scenarios import builtin_scenarios

    rows = builtin_scenarios()
    width = max(len(s.name) for s in rows)
    for s in rows:
        print(f"{s.name:<{width}}  {s.platform:<8}  {s.description}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from setbased.scenarios import load_scenario
    from setbased.sim import check_scenario

    scenario = load_scenario(args.scenario)
    check_scenario(scenario)
    print(f"{args.scenario}: valid {scenario.platform} scenario '{scenario.name}'")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from setbased.cli.progress import ProgressBar
    from setbased.scenarios import load_scenario
    from setbased.sim import run_to_directory

    scenario = load_scenario(args.scenario)
    out_dir = Path(args.out) if args.out else Path("runs") / scenario.name
    bar = ProgressBar(scenario.name)
    try:
        output = run_to_directory(
            scenario, out_dir, animate=args.animate, figures=not args.no_figures, progress=bar
        )
    finally:
        bar.close()
    m = output.metrics
    summary = ", ".join(
        f"{key}={_fmt(m[key])}"
        for key in ("steps", "min_clearance_m", "safe_set_violations", "mode_switches", "converged")
        if key in m
    )
    print(f"{scenario.name}: {summary}")
    print(f"wrote {len(output.files)} files to {out_dir}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from setbased.bench import run_bench

    result = run_bench(args.target, steps=args.steps, agents=args.agents, peer=args.peer)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>24}: {_fmt(value)}")
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from setbased.campaign import load_campaign, run_campaign, write_report
    from setbased.cli.progress import ProgressBar

    spec = load_campaign(args.spec)
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(args.spec, "--workers", f"must be at least 1, got {args.workers}")
    out_dir = Path(args.out)
    bar = ProgressBar(spec.name)
    try:
        run = run_campaign(
            spec, out_dir, workers=args.workers, scheduler=args.scheduler, progress=bar
        )
    finally:
        bar.close()
    files = write_report(out_dir)
    print(
        f"{spec.name}: {run.ran} runs ({run.skipped} already in the table, "
        f"{run.errors} errors); {run.rows} rows in {run.table_path}"
    )
    print(f"wrote {files[0]} and {len(files) - 1} figures")
    return 0


def _cmd_export_robotarium(args: argparse.Namespace) -> int:
    from setbased.multiagent.export import export_robotarium
    from setbased.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    files = export_robotarium(scenario, Path(args.out))
    for path in files:
        print(f"wrote {path}")
    return 0


def _cmd_robotarium_check(args: argparse.Namespace) -> int:
    from setbased.multiagent.judge import check_run_dir

    verdict = check_run_dir(Path(args.run_dir))
    for line in verdict.summary_lines():
        print(line)
    return 0 if verdict.accepted else 1


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _version() -> str:
    from setbased import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = argparse.ArgumentParser(
        prog="setbased",
        description="Set-based collision avoidance: UR5 arm, surface vessel, unicycle swarms.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("--version", action="version", version=f"setbased {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the built-in scenarios")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("validate", help="validate a scenario file or built-in name")
    p.add_argument("scenario")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("run", help="run a scenario; write metrics, series and figures")
    p.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    p.add_argument("--out", help="output directory (default: runs/NAME)")
    p.add_argument("--animate", action="store_true", help="also write animation.gif")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("bench", help="time a controller step (prints medians)")
    p.add_argument("target", help="ur5-column, vessel or swarm")
    p.add_argument("--steps", type=int, default=None, help="timed steps")
    p.add_argument("--agents", type=int, default=None, help="agents (swarm only)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--peer", action="store_true", help="also time the peer (mink / ORCA) if installed"
    )
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("campaign", help="run a campaign: many scenarios, a table, a report")
    p.add_argument("spec", help="campaign file (.toml) or built-in campaign name")
    p.add_argument("--out", required=True, help="output directory (resumed if it has a table)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: CPUs)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p.set_defaults(func=_cmd_campaign)

    p = sub.add_parser("export-robotarium", help="write an uploadable Robotarium script")
    p.add_argument("scenario")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=_cmd_export_robotarium)

    p = sub.add_parser("robotarium-check", help="judge a simulated run as the Robotarium would")
    p.add_argument("run_dir", help="directory written by 'setbased run' for a unicycle scenario")
    p.set_defaults(func=_cmd_robotarium_check)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``setbased`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        code: int = args.func(args)
    except ScenarioError as exc:
        print(f"setbased: error: {exc}", file=sys.stderr)
        return 2
    except SetbasedError as exc:
        # Raised after the file parsed (e.g. a start inside an obstacle): name the file too.
        source = getattr(args, "scenario", None)
        prefix = f"{source}: " if source and not str(exc).startswith(str(source)) else ""
        print(f"setbased: error: {prefix}{exc}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
