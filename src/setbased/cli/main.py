"""The ``setbased`` command line: argument parsing, logging, progress bars; nothing else.

Exit status: 0 success, 1 a check that ran and failed (e.g. a Robotarium verdict of "will not
run") or a bug in setbased (one line; ``-v`` logs the traceback), 2 invalid input or
arguments (one readable line on stderr naming the file, field and problem; no traceback),
130 interrupted. A failed run leaves no outputs (:mod:`setbased.sim.outputs`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from setbased.errors import (
    MAX_MESSAGE_CHARS,
    InvalidParameterError,
    ScenarioError,
    SetbasedError,
    _one_line,
)

__all__ = ["build_parser", "main"]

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


#: Most timed steps of ``setbased bench``: medians need a few hundred (the default is 200);
#: 100 000 steps of the slowest per-step target (about 1 ms) already take minutes.
MAX_BENCH_STEPS = 100_000
#: Most agents of ``setbased bench unicycle-crowd``: ten times the default crowd of 1000; its
#: warm-up alone takes about 15 s at 10 000 agents.
MAX_BENCH_AGENTS = 10_000
#: Most agent-steps of one swarm benchmark (about 10 us each: under four minutes).
MAX_BENCH_AGENT_STEPS = 20_000_000


def _cmd_bench(args: argparse.Namespace) -> int:
    from setbased.bench import run_bench

    for flag, value, most in (
        ("--steps", args.steps, MAX_BENCH_STEPS),
        ("--agents", args.agents, MAX_BENCH_AGENTS),
    ):
        if value is not None and not 1 <= value <= most:
            return _fail(f"{flag} {value}: must be between 1 and {most}")
    agent_steps = (args.agents or 1000) * (args.steps or 200)
    if args.target == "unicycle-crowd" and agent_steps > MAX_BENCH_AGENT_STEPS:
        return _fail(
            f"--agents x --steps = {agent_steps}: at most {MAX_BENCH_AGENT_STEPS} agent-steps"
        )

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
            spec,
            out_dir,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=bar,
            batch=not args.no_batch,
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
    from setbased.scenarios import load_scenario
    from setbased.sim.outputs import staged_directory
    from setbased.sim.robotarium import export_robotarium

    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    with staged_directory(out) as stage:  # checks --out first; files appear only on success
        files = export_robotarium(scenario, stage)
    for path in files:
        print(f"wrote {out / path.relative_to(stage)}")
    return 0


def _cmd_robotarium_check(args: argparse.Namespace) -> int:
    from setbased.unicycle.judge import check_run_dir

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


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line too (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        hint = f"see '{self.prog} --help'"
        self.exit(2, _one_line(f"{self.prog}: error: {message} ({hint})", MAX_MESSAGE_CHARS) + "\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = _Parser(
        prog="setbased",
        description="Set-based collision avoidance: UR5 arm, surface vessel, unicycle swarms.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("--version", action="version", version=f"setbased {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("list", help="list the built-in scenarios")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("validate", help="validate a scenario file or built-in name")
    p.add_argument("scenario")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("run", help="run a scenario; write metrics, series and figures")
    p.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    p.add_argument("--out", type=_out_dir, help="output directory (default: runs/NAME)")
    p.add_argument("--animate", action="store_true", help="also write animation.gif")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("bench", help="time a controller step (prints medians)")
    p.add_argument(
        "target", help="ur5-column, core, vessel, vessel-batch, arm-model or unicycle-crowd"
    )
    p.add_argument("--steps", type=int, default=None, help="timed steps")
    p.add_argument("--agents", type=int, default=None, help="agents (unicycle-crowd only)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--peer", action="store_true", help="also time the peer (mink / ORCA) if installed"
    )
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("campaign", help="run a campaign: many scenarios, a table, a report")
    p.add_argument("spec", help="campaign file (.toml) or built-in campaign name")
    p.add_argument(
        "--out", type=_out_dir, required=True, help="output directory (resumed if it has a table)"
    )
    p.add_argument("--workers", type=int, default=None, help="local processes (default: CPUs)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p.add_argument(
        "--no-batch",
        action="store_true",
        help="run every vessel run on the scalar loop (default: the batch simulator where it can)",
    )
    p.set_defaults(func=_cmd_campaign)

    p = sub.add_parser("export-robotarium", help="write an uploadable Robotarium script")
    p.add_argument("scenario")
    p.add_argument("--out", type=_out_dir, required=True, help="output directory")
    p.set_defaults(func=_cmd_export_robotarium)

    p = sub.add_parser("robotarium-check", help="judge a simulated run as the Robotarium would")
    p.add_argument("run_dir", help="directory written by 'setbased run' for a unicycle scenario")
    p.set_defaults(func=_cmd_robotarium_check)
    return parser


def _out_dir(text: str) -> str:
    """``--out``: a non-empty path (an empty string would silently mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a directory (got an empty string)")
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``setbased`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        code: int = args.func(args)
    except ScenarioError as exc:
        return _fail(str(exc))
    except InvalidParameterError as exc:
        if exc.field == "out_dir":  # the --out argument, not the scenario
            return _fail(f"--out {_one_line(str(exc.value), 160)}: {exc.problem}")
        return _fail(_with_source(args, str(exc)))
    except SetbasedError as exc:
        return _fail(_with_source(args, str(exc)))
    except MemoryError:
        return _fail(_with_source(args, "not enough memory for this run"))
    except BrokenPipeError:  # `setbased list | head -1`: the reader left; nothing to report
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # disk full, permission denied, ... while writing outputs
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}")
    except KeyboardInterrupt:
        print("setbased: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, and the traceback only with -v
        pydantic = sys.modules.get("pydantic")  # not imported by commands that need no schema
        if pydantic is not None and isinstance(exc, pydantic.ValidationError):
            # a record built from the input broke its schema
            first = exc.errors()[0] if exc.errors() else {"loc": (), "msg": str(exc)}
            field = ".".join(str(part) for part in first["loc"])
            return _fail(_with_source(args, f"{field}: {first['msg']}"))
        log.info("internal error", exc_info=True)  # shown with -v
        print(
            _one_line(
                f"setbased: internal error: {type(exc).__name__}: {exc} (a bug in setbased; "
                "run with -v for the traceback)",
                MAX_MESSAGE_CHARS,
            ),
            file=sys.stderr,
        )
        return 1
    return code


def _with_source(args: argparse.Namespace, message: str) -> str:
    """Prefix ``message`` with the scenario argument (errors raised after the file parsed)."""
    source = getattr(args, "scenario", None)
    if source and not message.startswith(str(source)):
        return f"{_one_line(str(source), 160)}: {message}"
    return message


def _fail(message: str) -> int:
    print(_one_line(f"setbased: error: {message}", MAX_MESSAGE_CHARS), file=sys.stderr)
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
