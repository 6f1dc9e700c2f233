"""Bad input gives a clear message naming the field, never a traceback."""

import pytest

from setbased.cli.main import main
from setbased.errors import ScenarioError, UnsafeStartError
from setbased.scenarios import parse_scenario
from setbased.sim.vessel import simulate

from .helpers import scenario

ISLAND = {"center_m": [0.0, 1000.0], "safe_radius_m": 100.0, "mode_radius_m": 200.0}
LAND = {
    "polygon_m": [[1000.0, 1000.0], [1000.0, 1200.0], [1200.0, 1200.0]],
    "safe_radius_m": 50.0,
    "mode_radius_m": 300.0,
}
SHIP = {
    "name": "ship",
    "position_m": [0.0, 2000.0],
    "course_deg": 180.0,
    "speed_mps": 0.5,
    "safe_radius_m": 100.0,
    "mode_radius_m": 300.0,
}


@pytest.mark.parametrize(
    ("changes", "field", "text"),
    [
        (
            {"path": {"kind": "polyline", "waypoints_m": [[0.0, 0.0], [0.0, 0.0]]}},
            "path",
            "two distinct waypoints",
        ),
        (
            {"islands": [{**ISLAND, "safe_radius_m": -5.0}]},
            "islands.0.safe_radius_m",
            "greater than 0",
        ),
        (
            {"islands": [{**ISLAND, "safe_radius_m": 0.0}]},
            "islands.0.safe_radius_m",
            "greater than 0",
        ),
        ({"islands": [{**ISLAND, "mode_radius_m": 100.0}]}, "islands.0", "must exceed"),
        ({"islands": [{**ISLAND, "center_m": [10.0, 20.0]}]}, "islands", "starts inside the safe"),
        ({"speed_mps": float("nan")}, "speed_mps", "finite"),
        (
            {"islands": [{**ISLAND, "center_m": [float("inf"), 0.0]}]},
            "islands.0.center_m",
            "finite",
        ),
        ({"colregs_classifier": "woerner"}, "colregs_classifier", "omega"),
        (
            {
                "targets": [
                    {
                        "position_m": [0.0, 2000.0],
                        "course_deg": 270.0,
                        "speed_mps": 3.5,
                        "safe_radius_m": 100.0,
                        "mode_radius_m": 200.0,
                    }
                ]
            },
            "targets",
            "cannot keep the safe radius",
        ),
        ({"overlap_handling": "union"}, "overlap_handling", "cost"),
        ({"duration_s": 1e12}, "duration_s", r"exceeds 1e\+07"),  # was a MemoryError
        ({"duration_s": 0.01}, "duration_s", "between 1 and"),  # not even one step
        ({"current": {"speed_mps": 2.5}}, "current", r"current.speed_mps .* below 0.8"),
        ({"current": {"speed_mps": 3.5}}, "current", "current.speed_mps"),  # was silent
        (
            {
                "current": {"speed_mps": 1.0},
                "targets": [
                    {
                        "position_m": [0.0, 2000.0],
                        "speed_mps": 2.0,  # < 95 % of 3 m/s, not of 3 - 1 m/s over ground
                        "safe_radius_m": 100.0,
                        "mode_radius_m": 200.0,
                    }
                ],
            },
            "targets",
            "worst-case ground speed",
        ),
        ({"side_slip_filter_s": 0.5}, "side_slip_filter_s", "greater than or equal to 15"),
        (
            {
                "path": {
                    "kind": "sine",
                    "alpha_rad": 1.57,
                    "amplitude_m": 200.0,
                    "omega_radpm": 0.01,
                }
            },
            "path",
            r"amplitude_m \* omega_radpm",
        ),
        (
            {
                "path": {
                    "kind": "sine",
                    "general": True,
                    "amplitude_y_m": 200.0,
                    "omega_y_radpm": 0.01,
                    "a": 1.0,
                }
            },
            "path",
            r"amplitude_y_m \* omega_y_radpm",
        ),
        ({"bogus_key": 1}, "bogus_key", "unknown key"),
        # reported by an adversarial review: 0.1 m validated and Gunnerus spun in place
        ({"lookahead_pf_m": 5.0}, "lookahead_pf_m", "below the turning radius"),
        # two ships called "ship": the result's columns of the first were overwritten
        ({"targets": [SHIP, {**SHIP, "position_m": [500.0, 2000.0]}]}, "targets", "distinct"),
        ({"islands": [{**ISLAND, "name": "ship"}], "targets": [SHIP]}, "targets", "distinct"),
        ({"targets": [SHIP], "land": [{**LAND, "name": "ship"}]}, "land", "distinct"),
        (
            {"targets": [{**SHIP, "name": ""}, {**SHIP, "name": "obstacle-0"}]},
            "targets",
            "'obstacle-0' more than once",  # the default name of an unnamed one
        ),
    ],
)
def test_bad_scenarios_are_rejected_with_field(changes, field, text):
    with pytest.raises(ScenarioError, match=text) as info:
        parse_scenario(scenario(**changes), source="bad.toml")
    assert info.value.field.startswith(field)
    assert "bad.toml" in str(info.value)


def test_unsafe_start_from_library_call():
    sc = parse_scenario(scenario(islands=[ISLAND]))
    moved = sc.model_copy(update={"start_m": [0.0, 950.0]})  # bypasses the validator
    with pytest.raises(UnsafeStartError, match="start_m"):
        simulate(moved)


def test_cli_exit_status_2_and_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'platform = "vessel"\nname = "bad"\ndescription = "x"\ncolregs_classifier = "nope"\n'
        '[path]\nkind = "straight"\nstart_m = [0.0, 0.0]\nend_m = [0.0, 1000.0]\n'
    )
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "colregs_classifier" in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
