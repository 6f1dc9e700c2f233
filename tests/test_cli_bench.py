"""`setbased bench TARGET --json` prints one JSON object with the figures (never asserted)."""

import json
import math

import pytest

from setbased.cli.main import main


@pytest.mark.parametrize(
    ("argv", "extra"),
    [
        (["bench", "ur5-column", "--steps", "50", "--json"], "backend"),
        (["bench", "vessel", "--steps", "50", "--json"], "scenario"),
        (["bench", "unicycle-crowd", "--agents", "30", "--steps", "3", "--json"], "agents"),
    ],
)
def test_bench_prints_one_json_object(capsys, argv, extra):
    assert main(argv) == 0
    out = capsys.readouterr().out.strip()
    figures = json.loads(out)
    assert {"median_us", "p99_us", "steps", extra} <= set(figures)
    assert figures["median_us"] > 0.0
    assert figures["p99_us"] >= figures["median_us"]


def test_bench_rejects_bad_counts(capsys):
    assert main(["bench", "unicycle-crowd", "--agents", "0"]) == 2
    assert "agents" in capsys.readouterr().err


def test_bench_core_times_both_stacks_and_both_backends(capsys):
    """The core target's figures: the 2-task and the 8-task stack, compiled and numpy (only
    their presence is checked; figures are never asserted)."""
    assert main(["bench", "core", "--steps", "5", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out.strip())
    for prefix in ("", "reference_", "eight_", "eight_reference_"):
        assert figures[prefix + "total_median_us"] > 0.0
        assert figures[prefix + "stack_median_us"] > 0.0
        assert math.isfinite(figures[prefix + "tasks_median_us"])
        assert figures[prefix.replace("reference_", "") + "stack_warm_median_us"] > 0.0
    for prefix in ("", "eight_"):
        assert 0.0 < figures[prefix + "kernel_median_us"] <= figures[prefix + "kernel_p99_us"]
        assert figures[prefix + "floor_median_us"] > 0.0  # made exactly the recorded calls
        assert figures[prefix + "floor_warm_median_us"] > 0.0
        assert math.isfinite(figures[prefix + "floor_net_median_us"])
        assert figures[prefix + "empty_call_median_us"] > 0.0
        assert figures[prefix + "empty_call_warm_median_us"] > 0.0
    assert figures["tasks"] == 2
    assert figures["eight_tasks"] == 8
    assert figures["eight_user_calls_per_step"] > figures["user_calls_per_step"]


def test_bench_core_floor_checks_it_made_exactly_the_recorded_calls():
    """The floor figure is the same calls as the recorded step: an output left over is an
    error, not a faster floor."""
    import pytest

    from setbased.bench.core import _exhausted, _Feed

    feed = _Feed()
    feed.next = iter([0.5]).__next__
    with pytest.raises(RuntimeError, match="fewer calls"):
        _exhausted(feed)
    feed.next = iter(()).__next__
    _exhausted(feed)
