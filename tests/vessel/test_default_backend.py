"""``simulate`` runs the compiled loop by default and falls back to the reference loop, with
the reason logged, where the compiled loop cannot run a scenario; both give the same result
bit for bit, over whole runs of every built-in vessel scenario."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

from setbased.errors import InvalidParameterError
from setbased.scenarios import load_scenario
from setbased.scenarios.base import builtin_scenarios
from setbased.sim import vessel_batch
from setbased.sim.vessel import VesselResult, compute_metrics, fast_unsupported, simulate

VESSEL_BUILTINS = [b.name for b in builtin_scenarios() if b.platform == "vessel"]
SUPPORTED = [n for n in VESSEL_BUILTINS if fast_unsupported(load_scenario(n)) is None]
UNSUPPORTED = [n for n in VESSEL_BUILTINS if n not in SUPPORTED]


def _assert_identical(a: VesselResult, b: VesselResult) -> None:
    """Every field of the two results equal: arrays bit for bit (NaN where NaN, same dtype
    and shape), the rest with ``==``; the path by its type and attributes."""
    for field in dataclasses.fields(VesselResult):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray), field.name
            assert x.dtype == y.dtype, field.name
            assert x.shape == y.shape, field.name
            np.testing.assert_array_equal(x, y, err_msg=field.name)
            assert np.array_equal(np.isnan(x), np.isnan(y)), field.name
        elif field.name == "path":
            assert type(x) is type(y)
            assert repr(vars(x)) == repr(vars(y))
        else:
            assert x == y, field.name
    assert repr(compute_metrics(a)) == repr(compute_metrics(b))  # exact, NaN too


def test_the_built_in_scenarios_split_as_documented():
    """Every vessel built-in but the merge one (several obstacles merged) runs compiled."""
    assert len(VESSEL_BUILTINS) >= 8
    assert UNSUPPORTED == ["usv-overlapping-merge"]


@pytest.mark.parametrize("name", SUPPORTED)
def test_the_default_is_the_compiled_loop_and_equals_the_reference(name, caplog):
    sc = load_scenario(name)
    with caplog.at_level(logging.DEBUG, logger="setbased.sim.vessel"):
        default = simulate(sc)
    assert "compiled loop" in caplog.text
    assert "reference loop" not in caplog.text
    reference = simulate(sc, backend="reference")
    _assert_identical(default, reference)
    _assert_identical(simulate(sc, backend="fast"), reference)
    assert reference.steps > 1000


@pytest.mark.parametrize("name", UNSUPPORTED)
def test_an_unsupported_scenario_falls_back_and_says_why(name, caplog):
    sc = load_scenario(name)
    with caplog.at_level(logging.INFO, logger="setbased.sim.vessel"):
        result = simulate(sc)
    assert f"vessel {sc.name}: reference loop (overlap_handling 'merge'" in caplog.text
    _assert_identical(result, simulate(sc, backend="reference"))
    with pytest.raises(InvalidParameterError, match=r"backend.*merge") as err:
        simulate(sc, backend="fast")
    assert err.value.field == "backend"


def test_a_baseline_and_a_controller_object_fall_back(caplog):
    sc = load_scenario("gunnerus-head-on").model_copy(update={"duration_s": 60.0})
    baseline = sc.model_copy(update={"controller": "none"})
    with caplog.at_level(logging.INFO, logger="setbased.sim.vessel"):
        result = simulate(baseline)
    assert "reference loop (controller 'none'" in caplog.text
    assert result.controller == "none"
    from setbased.sim.vessel import make_controller

    caplog.clear()
    with caplog.at_level(logging.INFO, logger="setbased.sim.vessel"):
        own = simulate(sc, controller=make_controller(sc))
    assert "a controller object given by the caller" in caplog.text
    assert own.controller == "VesselGuidanceController"
    with pytest.raises(InvalidParameterError, match="controller object"):
        simulate(sc, controller=make_controller(sc), backend="fast")


def test_numba_disabled_falls_back(monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    assert fast_unsupported(load_scenario("gunnerus-head-on")) == "NUMBA_DISABLE_JIT is set"


def test_a_bad_backend_is_refused_naming_it():
    with pytest.raises(InvalidParameterError, match="backend") as err:
        simulate(load_scenario("gunnerus-head-on"), backend="numba")  # type: ignore[arg-type]
    assert err.value.value == "numba"


@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_progress_ends_at_the_total_on_both_backends(backend):
    sc = load_scenario("gunnerus-head-on").model_copy(update={"duration_s": 120.0})
    calls: list[tuple[int, int]] = []
    simulate(sc, backend=backend, progress=lambda done, total: calls.append((done, total)))
    total = round(120.0 / sc.dt_s) + 1
    assert calls[-1] == (total, total)
    assert all(t == total and 0 <= d <= total for d, t in calls)


def test_an_unsafe_start_is_refused_on_the_compiled_loop_too():
    from setbased.errors import UnsafeStartError

    sc = load_scenario("gunnerus-munkholmen")
    island = sc.islands[0]
    inside = sc.model_copy(update={"start_m": list(island.center_m)})
    with pytest.raises(UnsafeStartError):
        simulate(inside, backend="fast")


def test_a_short_run_on_the_compiled_loop_equals_the_reference():
    """Runs shorter than the encounter (one step, a few) end where the reference ends."""
    sc = load_scenario("gunnerus-current")
    for duration in (sc.dt_s, 5 * sc.dt_s, 33.3):
        short = sc.model_copy(update={"duration_s": duration})
        _assert_identical(simulate(short), simulate(short, backend="reference"))
    assert vessel_batch.supports(sc) is None
