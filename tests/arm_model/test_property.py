"""Property: a collision pair that starts valid stays valid in the kinematic loop."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from setbased.bench.arm_model import placement_scenario
from setbased.errors import UnsafeStartError
from setbased.sim import arm_model


def test_pairs_stay_valid_over_random_placements() -> None:
    reached = {"runs": 0, "frozen": 0}

    @settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(seed=st.integers(min_value=0, max_value=2**31 - 1))
    def run(seed: int) -> None:
        sc = placement_scenario(np.random.default_rng(seed), duration_s=1.0)
        try:
            result = arm_model.simulate(sc)
        except UnsafeStartError:
            return  # a sphere that touches the start is not a valid start
        reached["runs"] += 1
        reached["frozen"] += int(np.any(result.frozen))
        assert np.min(result.clearance_m) >= -1e-3

    run()
    assert reached["runs"] >= 12
    assert reached["frozen"] >= 6  # the sphere engaged the arm in most placements
