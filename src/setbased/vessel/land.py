"""Land as polygons: islands and shorelines of any shape (extension).

A land polygon (shapely, NED coordinates ``(north, east)`` [m]) enters the guidance as the
set-based task ``sigma = signed distance from the own ship to the polygon's nearest edge``
(negative inside), with the valid set ``sigma >= R_s`` and the mode-change distance ``R_m``.
Each step the polygon is presented to Algorithms 3-5 as a stationary point obstacle at the
nearest point of its boundary with ``safe_radius_m = R_s``: then eq. (41) is exactly that
distance, ``phi`` (32) the bearing from the nearest point to the ship (the outward normal of
the nearest edge), and eq. (30) follows the offset curve at ``R_s`` around the polygon.

Polygons come from a scenario's ``[[land]]`` tables (``polygon_m``: vertices north, east) or
from a GeoJSON file (``geojson``: Polygon / MultiPolygon features in a local metric frame, each
coordinate ``[east, north]`` in metres, the GeoJSON ``[x, y]`` order).
"""

from __future__ import annotations

import importlib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from setbased.errors import InvalidParameterError
from setbased.mobile.avoidance import ObstacleState

__all__ = ["LandSpec", "land_obstacle", "polygons_from_geojson"]


@dataclass(frozen=True)
class LandSpec:
    """One land polygon known to the controller.

    Attributes:
        vertices_ne_m: Exterior ring (north, east) [m], at least 3 points.
        safe_distance_m: ``R_s`` from the nearest edge [m].
        mode_distance_m: ``R_m > R_s`` [m].
        name: For records and figures.
    """

    vertices_ne_m: tuple[tuple[float, float], ...]
    safe_distance_m: float
    mode_distance_m: float
    name: str = ""
    _poly: Any = field(init=False, repr=False, compare=False)
    _ring: Any = field(init=False, repr=False, compare=False)
    _edges: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        if self.mode_distance_m <= self.safe_distance_m or self.safe_distance_m <= 0.0:
            raise InvalidParameterError(
                f"land {self.name!r}.mode_distance_m",
                self.mode_distance_m,
                f"must exceed safe_distance_m = {self.safe_distance_m} > 0",
            )
        poly = _polygon(self.vertices_ne_m, self.name)
        object.__setattr__(self, "_poly", poly)
        object.__setattr__(self, "_ring", poly.exterior)
        ring = [(float(a), float(b)) for a, b in poly.exterior.coords]
        object.__setattr__(self, "_edges", tuple(itertools.pairwise(ring)))

    def nearest_point(self, x_m: float, y_m: float) -> tuple[float, float, float]:
        """Nearest boundary point ``(north, east)`` [m] and the signed distance [m] (negative
        inside). Pure-Python scalar loop over the edges; shapely is the reference (tested)."""
        best = math.inf
        bx = by = 0.0
        inside = False
        for (ax, ay), (cx, cy) in self._edges:
            dx, dy = cx - ax, cy - ay
            t = ((x_m - ax) * dx + (y_m - ay) * dy) / (dx * dx + dy * dy)
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            px, py = ax + t * dx, ay + t * dy
            d2 = (x_m - px) ** 2 + (y_m - py) ** 2
            if d2 < best:
                best, bx, by = d2, px, py
            if (ay > y_m) != (cy > y_m) and x_m < ax + (y_m - ay) * dx / dy:
                inside = not inside  # ray casting along +x
        d = math.sqrt(best)
        return bx, by, -d if inside else d

    def signed_distance_m(self, x_m: float, y_m: float) -> float:
        """Distance to the nearest edge [m], negative inside the polygon."""
        return self.nearest_point(x_m, y_m)[2]

    def signed_distance_reference_m(self, x_m: float, y_m: float) -> float:
        """:meth:`signed_distance_m` computed by shapely (the reference)."""
        shapely = _shapely()
        p = shapely.Point(x_m, y_m)
        d = float(self._ring.distance(p))
        return -d if self._poly.contains(p) else d


def _shapely() -> Any:
    """shapely, imported when land is used (a dependency of the package)."""
    return importlib.import_module("shapely")


def _polygon(vertices: Sequence[Sequence[float]], name: str) -> Any:
    shapely = _shapely()
    if len(vertices) < 3:
        raise InvalidParameterError(f"land {name!r}.polygon_m", len(vertices), "needs 3 vertices")
    poly = shapely.Polygon([(float(v[0]), float(v[1])) for v in vertices])
    if not poly.is_valid or poly.area <= 0.0:
        raise InvalidParameterError(
            f"land {name!r}.polygon_m", shapely.is_valid_reason(poly), "is not a simple polygon"
        )
    return poly


def land_obstacle(land: LandSpec, x_m: float, y_m: float) -> ObstacleState:
    """The point obstacle standing for ``land`` at the ship's position (module docstring)."""
    qx, qy, d = land.nearest_point(x_m, y_m)
    if d < 0.0:
        # inside: reflect the nearest point through the ship, so that sigma = |p - q| and
        # phi (from the obstacle to the ship) points out of the land
        qx, qy = 2.0 * x_m - qx, 2.0 * y_m - qy
        if math.hypot(qx - x_m, qy - y_m) == 0.0:
            qx += 1e-9
    return ObstacleState(qx, qy, 0.0, 0.0, land.safe_distance_m, land.mode_distance_m)


def polygons_from_geojson(path: str | Path) -> list[list[tuple[float, float]]]:
    """Exterior rings (north, east) [m] of every Polygon / MultiPolygon in a GeoJSON file.

    Raises:
        InvalidParameterError: unreadable file or no polygon in it.
    """
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise InvalidParameterError("land.geojson", str(path), f"cannot be read: {exc}") from None
    feats = data.get("features", [data]) if isinstance(data, dict) else []
    rings: list[list[tuple[float, float]]] = []
    for f in feats:
        geom = f.get("geometry", f) if isinstance(f, dict) else None
        if not isinstance(geom, dict):
            continue
        kind, coords = geom.get("type"), geom.get("coordinates")
        polys: list[Any] = []
        if kind == "Polygon" and isinstance(coords, list):
            polys = [coords]
        elif kind == "MultiPolygon" and isinstance(coords, list):
            polys = coords
        for poly in polys:
            rings.append([(float(c[1]), float(c[0])) for c in poly[0]])
    if not rings:
        raise InvalidParameterError("land.geojson", str(path), "has no Polygon feature")
    return rings
