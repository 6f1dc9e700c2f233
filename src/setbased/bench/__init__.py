"""Benchmarks behind ``setbased bench``: they print figures, they assert nothing."""

from setbased.bench.timing import BENCH_TARGETS, TimingStats, measure, run_bench

__all__ = ["BENCH_TARGETS", "TimingStats", "measure", "run_bench"]
