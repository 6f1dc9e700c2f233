"""The common result base and the one way to turn named fields into a table."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.errors import InvalidParameterError
from setbased.sim.results import Metrics, SimulationResult, series_columns, series_frame


def test_the_naming_rule():
    t = np.arange(4) * 0.5
    frame = series_frame(
        t,
        {
            "mode": np.array([1, 1, 2, 2]),
            "q_rad": np.arange(8.0).reshape(4, 2),
            "set_values": np.arange(8.0).reshape(4, 2),
            "frames_m": np.arange(24.0).reshape(4, 2, 3),
        },
        labels={"set_values": ["column", "sphere"]},
    )
    assert frame.index.name == "time_s"
    assert list(frame.index) == [0.0, 0.5, 1.0, 1.5]
    assert list(frame.columns) == [
        "mode",
        "q_rad.0",
        "q_rad.1",
        "set_values.column",
        "set_values.sphere",
        *[f"frames_m.{i}.{j}" for i in range(2) for j in range(3)],
    ]
    assert frame["frames_m.1.2"].tolist() == [5.0, 11.0, 17.0, 23.0]
    assert frame["mode"].dtype == np.int64


@pytest.mark.parametrize(
    ("fields", "labels", "match"),
    [
        ({"q_rad": np.zeros((3, 2))}, None, "4 samples"),
        ({"q_rad": np.zeros((4, 2))}, {"q_rad": ["a"]}, "labels.q_rad"),
        ({"mode": np.zeros(4)}, {"mode": ["a"]}, "labels.mode"),
        ({"q_rad": np.zeros((4, 2))}, {"typo": ["a", "b"]}, "name no field"),
        ({"a": np.zeros((4, 1)), "a.0": np.zeros(4)}, None, "two fields"),
        ({"scalar": np.float64(1.0)}, None, "4 samples"),
    ],
)
def test_bad_fields_name_the_field(fields, labels, match):
    with pytest.raises(InvalidParameterError, match=match):
        series_frame(np.arange(4.0), fields, labels=labels)


def test_every_value_lands_in_exactly_one_column():
    reached = {"ndim3": 0}

    @settings(max_examples=60, deadline=None, database=None)
    @given(
        samples=st.integers(1, 12),
        tail=st.lists(st.integers(1, 4), min_size=0, max_size=2),
        seed=st.integers(0, 2**32 - 1),
    )
    def check(samples: int, tail: list[int], seed: int) -> None:
        values = np.random.default_rng(seed).normal(size=(samples, *tail))
        columns = series_columns("x", values, samples=samples)
        assert len(columns) == math.prod(tail)
        stacked = np.stack(list(columns.values()), axis=1)
        assert np.array_equal(stacked.reshape(values.shape), values)
        reached["ndim3"] += len(tail) == 2

    check()
    assert reached["ndim3"] >= 10, reached  # enough (T, a, b) fields were tried


@dataclass(frozen=True)
class _Toy(SimulationResult):
    platform: ClassVar[str] = "toy"
    time_s: np.ndarray
    x_m: np.ndarray

    def metrics(self) -> Metrics:
        return {"platform": self.platform, "steps": int(self.time_s.shape[0] - 1)}

    def to_dataframe(self) -> pd.DataFrame:
        return series_frame(self.time_s, {"x_m": self.x_m})


def test_a_result_derives_from_the_base():
    toy = _Toy(time_s=np.arange(3.0), x_m=np.ones((3, 2)))
    assert toy.metrics() == {"platform": "toy", "steps": 2}
    assert list(toy.to_dataframe().columns) == ["x_m.0", "x_m.1"]

    class Incomplete(SimulationResult):
        platform = "none"

    with pytest.raises(TypeError, match="abstract"):
        Incomplete()  # type: ignore[abstract]


@pytest.mark.parametrize(
    ("name", "platform"),
    [
        ("ur5-column", "arm"),
        ("ur5-column-mj", "arm"),
        ("gunnerus-head-on", "vessel"),
        ("robotarium-straight-4", "unicycle"),
    ],
)
def test_every_platforms_result_derives_from_the_base(name, platform):
    """Reported by an adversarial review: the module docstring promised the base, and no
    result derived from it; the vessel's and the model-file arm's had no ``metrics()``."""
    from setbased.platform import platform_of
    from setbased.scenarios import load_scenario

    scenario = load_scenario(name)
    short = scenario.model_copy(update={"duration_s": 20 * _period(scenario)})
    entry = platform_of(short)
    result = entry.simulate(short)
    assert isinstance(result, SimulationResult)
    assert type(result).platform == platform == entry.name
    metrics = result.metrics()
    assert metrics == entry.compute_metrics(result)
    assert metrics["platform"] == platform
    frame = result.to_dataframe()
    assert isinstance(frame, pd.DataFrame)
    assert len(frame) > 0


def _period(scenario) -> float:
    dt = getattr(scenario, "dt_s", None)
    return float(dt) if dt is not None else 1.0 / 30.0
