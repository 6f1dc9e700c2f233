"""The vessel batch simulator against the scalar (reference) loop, step for step over whole
runs (``simulate`` runs the compiled loop by default, so the reference is asked for)."""

import json

import numpy as np
import pytest

from setbased.cli.main import main
from setbased.errors import InvalidParameterError
from setbased.scenarios.base import read_scenario
from setbased.scenarios.vessel import VesselScenario
from setbased.sim.vessel import SERIES, compute_metrics, simulate
from setbased.sim.vessel_batch import simulate_batch, supports
from setbased.vessel.encounters import current_family_encounter, random_encounter
from tests.vessel.helpers import found_with


def _variant(i: int) -> VesselScenario:
    """Run ``i`` of a seeded random family: 1-3 targets, both models, both rules, both
    classifiers, with and without side slip, currents of 0-0.5 m/s from every direction."""
    rng = np.random.default_rng(1000 + i)
    model = ("kinematic", "gunnerus")[i % 2]
    sc, _ = random_encounter(rng, n_targets=1 + i % 3, speed_mps=3.0 + 0.5 * (i % 4), model=model)
    d = sc.model_dump()
    d["current"] = {"speed_mps": 0.25 * (i % 3), "direction_deg": 47.0 * i}
    if i % 4 == 3:
        d.update(rules="paper", approach="paper", min_dwell_s=0.0)
    if i % 5 == 4:
        d.update(colregs_classifier="bearing")
    if i % 6 == 5:
        d.update(side_slip="off")
    if i % 4 == 2:  # a polyline with a kink and an island near it
        length = d["path"]["end_m"][0]
        d["path"] = {
            "kind": "polyline",
            "waypoints_m": [[0.0, 0.0], [0.4 * length, 300.0], [length, 0.0]],
        }
        d["islands"] = [
            {"name": "i0", "center_m": [0.25 * length, 900.0], "safe_radius_m": 150.0,
             "mode_radius_m": 800.0}
        ]  # fmt: skip
    return VesselScenario.model_validate(d)


def _seed(seed: int, speed: float, model: str) -> VesselScenario:
    """A regression seed of the COLREGs extension (tests/vessel/test_colregs_seeds.py)."""
    rng = np.random.default_rng(seed)
    return random_encounter(
        rng, n_targets=1 + seed % 3, speed_mps=speed, model=model, turning_ability=found_with(model)
    )[0]


#: the regression seeds: give-way exit, hysteresis, apparent turn, in-doubt head-on ...,
#: the escape heading (215; 539 takes it at 10 m/s), the exit test at the held heading (680, 427),
#: kept off a ship's track before it engages (rules item 26: 908, and 744 with its latch)
SEEDS = [(0, 10.0, "kinematic"), (11, 10.0, "kinematic"), (14, 10.0, "kinematic"),
         (85, 4.0, "gunnerus"), (35, 4.0, "gunnerus"), (112, 4.0, "gunnerus"),
         (135, 4.0, "gunnerus"), (1, 8.0, "gunnerus"), (46, 10.0, "kinematic"),
         (244, 4.0, "gunnerus"), (427, 4.0, "gunnerus"),
         (380, 10.0, "kinematic"), (215, 4.0, "gunnerus"),
         (539, 10.0, "kinematic"), (680, 10.0, "kinematic"), (427, 4.0, "gunnerus"),
         (908, 4.0, "gunnerus"), (744, 4.0, "gunnerus")]  # fmt: skip
#: seeds of docs/scripts/vessel_encounters.py --current: turns across a current (item 16),
#: eq. (30) at its own heading (176, item 18)
CURRENT_SEEDS = [(46, 4.0, "gunnerus"), (215, 4.0, "gunnerus"), (176, 4.0, "gunnerus")]


def _in_current(seed: int, speed: float, model: str) -> VesselScenario:
    """Seed ``seed`` of ``docs/scripts/vessel_encounters.py --current`` (2-3 targets)."""
    return current_family_encounter(
        seed, speed_mps=speed, model=model, turning_ability=found_with(model)
    )[0]


SCENARIOS = (
    [_variant(i) for i in range(8)]
    + [_seed(*s) for s in SEEDS]
    + [_in_current(*s) for s in CURRENT_SEEDS]
)


def _assert_same(batch, scalar) -> None:
    assert batch.steps == scalar.steps
    for name in SERIES:
        a, b = getattr(batch, name), getattr(scalar, name)
        np.testing.assert_array_equal(a, b, err_msg=name)  # NaN == NaN here, bit for bit
    np.testing.assert_array_equal(batch.distance_m, scalar.distance_m)
    np.testing.assert_array_equal(batch.obstacle_xy_m, scalar.obstacle_xy_m)
    assert batch.names == scalar.names
    assert batch.kinds == scalar.kinds
    np.testing.assert_array_equal(batch.velocity_ne_mps, scalar.velocity_ne_mps)
    assert repr(compute_metrics(batch)) == repr(compute_metrics(scalar))  # exact, NaN too


@pytest.fixture(scope="module")
def batch_results():
    return simulate_batch(SCENARIOS)


@pytest.mark.parametrize("i", range(len(SCENARIOS)))
def test_bit_identical_to_the_scalar_loop(batch_results, i):
    scalar = simulate(SCENARIOS[i], backend="reference")
    _assert_same(batch_results[i], scalar)
    assert (scalar.mode == 1).any()  # the run avoided something
    assert (
        scalar.theta[-1] >= scalar.path.theta_end
        or scalar.steps == round(SCENARIOS[i].duration_s / SCENARIOS[i].dt_s) + 1
    )


#: the built-in vessel scenarios the batch supports (sine paths and land among them)
BUILTINS = ["gunnerus-head-on", "gunnerus-overtaking", "gunnerus-crossing-right",
            "gunnerus-current", "gunnerus-munkholmen", "usv-overlapping",
            "gunnerus-strait"]  # fmt: skip


def _island_in_current(side: float) -> VesselScenario:
    """The island beside the path in a 1 m/s current towards west (test_colregs_seeds.py)."""
    data = read_scenario("gunnerus-munkholmen", VesselScenario).model_dump(exclude_none=True)
    for key in ("rules", "approach", "min_dwell_s", "lookahead_pf_m", "lookahead_oa_m"):
        data.pop(key, None)
    data["duration_s"] = 2400.0
    data["islands"][0]["center_m"][0] = side * abs(data["islands"][0]["center_m"][0])
    data["current"] = {"speed_mps": 1.0, "direction_deg": 270.0}
    return VesselScenario.model_validate(data)


def test_the_built_in_scenarios_are_bit_identical():
    scenarios = [read_scenario(name, VesselScenario) for name in BUILTINS]
    scenarios += [_island_in_current(1.0), _island_in_current(-1.0)]
    assert {s.path.kind for s in scenarios} == {"straight", "sine"}
    assert any(s.land for s in scenarios)
    for sc, batch in zip(scenarios, simulate_batch(scenarios)):
        _assert_same(batch, simulate(sc, backend="reference"))


def test_the_family_covers_what_the_batch_claims():
    kinds = {
        (s.vessel_model, s.rules, len(s.targets) > 1, s.current.speed_mps > 0) for s in SCENARIOS
    }
    for model in ("kinematic", "gunnerus"):
        assert any(k[0] == model and k[2] for k in kinds)
        assert any(k[0] == model and k[3] for k in kinds)
    assert {s.rules for s in SCENARIOS} == {"paper", "colregs"}
    assert {s.path.kind for s in SCENARIOS} == {"straight", "polyline"}
    assert {s.colregs_classifier for s in SCENARIOS} == {"omega", "bearing"}
    assert {s.side_slip for s in SCENARIOS} == {"ground", "off"}


def test_the_family_exercises_the_decisions(batch_results):
    """Stand-on and give-way encounters, several active obstacles in one run."""
    situations = set()
    switched = False
    for r in batch_results:
        avoiding = r.mode == 1
        situations |= set(r.situation[avoiding].astype(int).tolist())
        switched |= len(set(r.active[avoiding].astype(int).tolist())) > 1
    assert {2, 3} <= situations  # crossing from right (give way) and from left (stand on)
    assert switched


def test_parallel_gives_the_same_results(batch_results):
    par = simulate_batch(SCENARIOS[:3], parallel=True)
    for a, b in zip(par, batch_results[:3]):
        _assert_same(a, b)


def test_supports_names_what_it_cannot_run():
    base = SCENARIOS[0].model_dump()
    assert supports(SCENARIOS[0]) is None
    merge = read_scenario("usv-overlapping-merge", VesselScenario)
    assert "merge" in supports(merge)
    assert "controller" in supports(VesselScenario.model_validate({**base, "controller": "vo"}))
    twin = {**base["targets"][0], "name": "twin"}  # names must be distinct
    two = {**base, "targets": [*base["targets"], twin], "overlap_handling": "merge",
           "rules": "paper", "approach": "paper"}  # fmt: skip
    assert "merge" in supports(VesselScenario.model_validate(two))
    with pytest.raises(InvalidParameterError, match="not supported"):
        simulate_batch([SCENARIOS[0], merge])


def test_bench_prints_the_step_rates(capsys):
    assert main(["bench", "vessel-batch", "--agents", "2", "--steps", "300", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out.strip())
    assert figures["encounters"] == 2
    assert figures["vessel_steps"] == 2 * 301
    for key in ("batch_steps_per_s", "batch_parallel_steps_per_s", "scalar_steps_per_s"):
        assert figures[key] > 0.0
    assert main(["bench", "vessel-batch", "--agents", "100000"]) == 2


def test_the_kernel_constants_are_the_rules_constants():
    """Each ``_NAME`` tuning constant of the batch kernel equals ``NAME`` of
    ``setbased.vessel.rules`` (the kernel mirrors the rules; a constant changed in one place
    only would make the backends differ on cases the bit-identity seeds may not reach)."""
    from setbased.vessel import batch_kernel, rules

    twins = [
        name
        for name in vars(batch_kernel)
        if name.startswith("_") and name[1:].isupper() and hasattr(rules, name[1:])
    ]
    assert len(twins) >= 12
    for name in twins:
        assert getattr(batch_kernel, name) == getattr(rules, name[1:]), name


#: a helper's stress run for rules item 26 (2026-12-21): a ship 21 deg on the starboard bow
#: heading nearly at the own ship (Gunnerus at 6.9 m/s, 120 m off the path), in a current:
#: the latch is set while the controller decides twice per step (snapshot and restore)
_ITEM_26_CURRENT = {
    "platform": "vessel", "name": "item26-current", "vessel_model": "gunnerus",
    "speed_mps": 6.8817942629809385, "dt_s": 0.2, "rules": "colregs",
    "approach": "hold-distance", "min_dwell_s": 10.0,
    "current": {"speed_mps": 0.3596697311124258, "direction_deg": 317.6723823783163},
    "start_m": [0.0, -119.92699022149816], "start_heading_deg": 0.0,
    "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [6237.928438677614, 0.0]},
    "duration_s": 2266.0,
    "targets": [
        {"name": "t0", "position_m": [2670.784700327732, 1009.8933645015405],
         "course_deg": 205.78157433349787, "speed_mps": 5.067961085902786,
         "safe_radius_m": 500.0, "mode_radius_m": 1169.0},
    ],
}  # fmt: skip


def test_item_26_latched_in_a_current_is_bit_identical(monkeypatch):
    from setbased.vessel import rules

    sc = VesselScenario.model_validate(_ITEM_26_CURRENT)
    latched: list[bool] = []
    kept_off = rules._before_the_bow

    def recording(*args):
        out = kept_off(*args)
        latched.append(bool(out[1]))
        return out

    monkeypatch.setattr(rules, "_before_the_bow", recording)
    scalar = simulate(sc, backend="reference")
    assert sum(latched) > 100  # the rule acted (two decisions per step under the current)
    _assert_same(simulate_batch([sc])[0], scalar)
    assert compute_metrics(scalar)["safe_set_violations"] == 0
