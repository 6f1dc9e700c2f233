"""Issue 9 item 7: land as polygons (shapely), distance to the nearest edge as the task."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.errors import InvalidParameterError, ScenarioError
from setbased.mobile import obstacle_geometry
from setbased.scenarios import parse_scenario
from setbased.vessel.land import LandSpec, land_obstacle, polygons_from_geojson

from .conftest import run_builtin

SQUARE = ((0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0))
BUMPY = ((0.0, 0.0), (30.0, 60.0), (0.0, 100.0), (100.0, 120.0), (80.0, 40.0), (100.0, 0.0))


def test_nearest_edge_of_a_square_worked_example():
    land = LandSpec(SQUARE, 10.0, 30.0, "square")
    assert land.signed_distance_m(-30.0, 50.0) == pytest.approx(30.0)  # south of the edge
    assert land.signed_distance_m(130.0, 140.0) == pytest.approx(50.0)  # off a corner
    assert land.signed_distance_m(50.0, 80.0) == pytest.approx(-20.0)  # inside
    o = land_obstacle(land, -30.0, 50.0)
    assert (o.x_m, o.y_m) == pytest.approx((0.0, 50.0))
    geo = obstacle_geometry(-30.0, 50.0, o)
    assert geo.distance_m == pytest.approx(30.0)  # eq. (41) is the distance to the edge
    assert geo.phi_rad == pytest.approx(math.pi)  # the outward normal (south)


INSIDE_OUTSIDE = {"inside": 0, "outside": 0}


@settings(max_examples=200, deadline=None)
@given(st.floats(-200.0, 300.0), st.floats(-200.0, 300.0))
def test_the_point_obstacle_gives_the_distance_and_an_outward_bearing(x, y):
    land = LandSpec(SQUARE, 10.0, 30.0)
    d = land.signed_distance_m(x, y)
    assert d == pytest.approx(land.signed_distance_reference_m(x, y), abs=1e-9)  # vs shapely
    if abs(d) < 1e-6:
        return
    INSIDE_OUTSIDE["inside" if d < 0 else "outside"] += 1
    o = land_obstacle(land, x, y)
    geo = obstacle_geometry(x, y, o)
    assert geo.distance_m == pytest.approx(abs(d), rel=1e-9, abs=1e-6)
    # one metre along phi (away from the obstacle point) goes out of the land: d increases
    step = land.signed_distance_m(x + math.cos(geo.phi_rad), y + math.sin(geo.phi_rad))
    assert step > d


@settings(max_examples=200, deadline=None)
@given(st.floats(-100.0, 200.0), st.floats(-100.0, 200.0))
def test_fast_nearest_edge_matches_shapely_on_a_concave_polygon(x, y):
    land = LandSpec(BUMPY, 10.0, 30.0)
    assert land.signed_distance_m(x, y) == pytest.approx(
        land.signed_distance_reference_m(x, y), abs=1e-9
    )


def test_the_property_reached_both_sides():
    assert INSIDE_OUTSIDE["inside"] >= 10
    assert INSIDE_OUTSIDE["outside"] >= 50


def test_geojson_polygons_in_east_north_order(tmp_path):
    f = tmp_path / "coast.geojson"
    ring = [[0.0, 1000.0], [500.0, 1000.0], [500.0, 2000.0], [0.0, 2000.0], [0.0, 1000.0]]
    f.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}}
                ],
            }
        )
    )
    (rings,) = polygons_from_geojson(f)
    assert rings[1] == (1000.0, 500.0)  # (north, east)
    data = {
        "platform": "vessel",
        "name": "geo",
        "vessel_model": "kinematic",
        "speed_mps": 3.0,
        "kinematic": {"heading_time_constant_s": 1.0, "max_yaw_rate_deg_s": 20.0},
        "path": {"kind": "straight", "start_m": [0.0, 250.0], "end_m": [3000.0, 250.0]},
        "land": [{"geojson": str(f), "safe_radius_m": 50.0, "mode_radius_m": 200.0}],
    }
    sc = parse_scenario(data)
    assert sc.land[0].rings()[0][0] == (1000.0, 0.0)
    with pytest.raises(InvalidParameterError, match="no Polygon"):
        polygons_from_geojson(_write(tmp_path, {"type": "FeatureCollection", "features": []}))


def _write(tmp_path, obj):
    f = tmp_path / "empty.geojson"
    f.write_text(json.dumps(obj))
    return f


@pytest.mark.parametrize(
    ("land", "text"),
    [
        ({"safe_radius_m": 50.0, "mode_radius_m": 200.0}, "exactly one of polygon_m"),
        (
            {
                "polygon_m": [[1000.0, -10.0], [2000.0, 10.0], [1000.0, 10.0], [2000.0, -10.0]],
                "safe_radius_m": 50.0,
                "mode_radius_m": 200.0,
            },
            "not a simple polygon",
        ),
        (
            {
                "polygon_m": [[-100.0, -100.0], [100.0, -100.0], [100.0, 100.0]],
                "safe_radius_m": 50.0,
                "mode_radius_m": 200.0,
            },
            "starts",
        ),
    ],
)
def test_bad_land_is_refused_naming_it(land, text):
    data = {
        "platform": "vessel",
        "name": "bad",
        "vessel_model": "kinematic",
        "speed_mps": 3.0,
        "kinematic": {"heading_time_constant_s": 1.0, "max_yaw_rate_deg_s": 20.0},
        "path": {"kind": "straight", "start_m": [0.0, 0.0], "end_m": [3000.0, 0.0]},
        "land": [land],
    }
    with pytest.raises(ScenarioError, match=text):
        parse_scenario(data)


def test_strait_with_traffic_keeps_every_distance_and_colregs():
    res, m = run_builtin("gunnerus-strait")
    assert m["safe_set_violations"] == 0
    kinds = {o["name"]: o for o in m["obstacles"]}
    shore = kinds["east shore"]
    assert shore["kind"] == "land"
    assert shore["avoidance_activations"] >= 1  # the land task was engaged and acted on
    assert shore["min_distance_m"] >= shore["safe_radius_m"] - 1.0
    assert all(j["passed"] for j in m["colregs"]), m["colregs"]
    assert {j["encounter"] for j in m["colregs"]} == {"head-on", "crossing-from-right"}
    assert m["reached_path_end"]
    j = res.names.index("east shore")
    assert np.all(res.distance_m[:, j] > 0.0)
