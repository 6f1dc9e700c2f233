"""Benchmarks behind ``setbased bench``: they print figures, they assert nothing."""

from setbased.bench.targets import STANDALONE_TARGETS, bench_targets, run_bench
from setbased.bench.timing import TimingStats, measure

__all__ = ["STANDALONE_TARGETS", "TimingStats", "bench_targets", "measure", "run_bench"]
