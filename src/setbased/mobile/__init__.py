"""Mobile-robot guidance shared by surface vessels and unicycles (Sections 5-8 of the paper).

* :mod:`~setbased.mobile.paths`: straight, sine (eqs. (45)-(46), (59)-(60)) and polyline paths,
  the path-tangential frame and the path-parameter update;
* :mod:`~setbased.mobile.los`: LOS path following, eq. (28), with the side-slip term;
* :mod:`~setbased.mobile.avoidance`: the avoidance law (30)-(40) and distance rate (42);
* :mod:`~setbased.mobile.colregs`: COLREGs classification (Fig. 9b, and by relative bearing)
  and the lambda rule of Section 6.2;
* :mod:`~setbased.mobile.algorithms`: Algorithms 3, 4 and 5 as pure scalar functions;
* :mod:`~setbased.mobile.merge`: the merge-into-a-virtual-obstacle alternative (Fig. 15).

Planar convention: heading from the x axis towards the y axis; ``lambda = +1`` circles an
obstacle with increasing bearing (clockwise in NED), ``-1`` the other way (a COLREGs
starboard turn). See ``docs/architecture.md``.
"""

from setbased.mobile.algorithms import (
    GuidanceMemory,
    GuidanceOutput,
    GuidanceParams,
    Mode,
    algorithm3,
    algorithm4,
    minimize_cost,
)
from setbased.mobile.angles import angle_diff, bearing, wrap_to_2pi, wrap_to_pi
from setbased.mobile.avoidance import (
    KTerm,
    ObstacleGeometry,
    ObstacleState,
    avoidance_heading,
    distance_rate,
    k_term,
    k_term_saturated,
    make_obstacle,
    obstacle_geometry,
)
from setbased.mobile.colregs import (
    CLASSIFIERS,
    HEAD_ON_HALF_ANGLE_RAD,
    Situation,
    check_classifier,
    classify,
    classify_bearing,
    classify_omega,
    colregs_lambda,
    contact_angle,
    less_sharp_lambda,
)
from setbased.mobile.los import LosOutput, los_guidance, los_heading, side_slip
from setbased.mobile.merge import MergedObstacles, enclosing_obstacle, merge_engaged
from setbased.mobile.paths import Path, PathErrors, PolylinePath, SinePath, StraightPath

__all__ = [
    "CLASSIFIERS",
    "HEAD_ON_HALF_ANGLE_RAD",
    "GuidanceMemory",
    "GuidanceOutput",
    "GuidanceParams",
    "KTerm",
    "LosOutput",
    "MergedObstacles",
    "Mode",
    "ObstacleGeometry",
    "ObstacleState",
    "Path",
    "PathErrors",
    "PolylinePath",
    "SinePath",
    "Situation",
    "StraightPath",
    "algorithm3",
    "algorithm4",
    "angle_diff",
    "avoidance_heading",
    "bearing",
    "check_classifier",
    "classify",
    "classify_bearing",
    "classify_omega",
    "colregs_lambda",
    "contact_angle",
    "distance_rate",
    "enclosing_obstacle",
    "k_term",
    "k_term_saturated",
    "less_sharp_lambda",
    "los_guidance",
    "los_heading",
    "make_obstacle",
    "merge_engaged",
    "minimize_cost",
    "obstacle_geometry",
    "side_slip",
    "wrap_to_2pi",
    "wrap_to_pi",
]
