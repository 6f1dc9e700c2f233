"""The tangent cone test that decides when a set-based task must be frozen (Algorithm 1).

A set-based task sigma with valid set C = [sigma_min, sigma_max] may evolve freely while the
rate produced by the other tasks keeps it inside C. Algorithm 1 (``in_T_C``) answers "is the
rate ``sigma_dot`` in the tangent cone of C at ``sigma``?".

Why a discrete-time variant is needed
-------------------------------------
Algorithm 1 is exact in continuous time: a task strictly inside C cannot leave it in zero time,
so the test only looks at the rate on the boundary. A controller sampled with period dt moves
the task by about ``sigma_dot * dt`` per step, so a task a hair inside the bound with an outward
rate passes line 1 and crosses the bound before the next sample; the next step then finds it
outside, where holding the current value (mode 2) keeps it outside. The discrete variant treats
the band ``[sigma_min, sigma_min + epsilon]`` (and likewise below ``sigma_max``) as "on the
bound", so freezing starts before the crossing. ``epsilon`` should be at least the largest
``|sigma_dot| * dt`` the task can see; it is the documented tolerance of the safety invariant.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "in_tangent_cone",
    "in_tangent_cone_array",
    "in_tangent_cone_band",
    "in_tangent_cone_discrete",
    "in_tangent_cone_on_bound",
    "near_bound",
]


def in_tangent_cone(sigma: float, sigma_dot: float, sigma_min: float, sigma_max: float) -> bool:
    """Algorithm 1 of the paper, exactly: the boolean function ``in_T_C``.

    Args:
        sigma: Task value.
        sigma_dot: Task rate under the candidate velocity.
        sigma_min: Lower bound of the valid set (may be ``-inf``).
        sigma_max: Upper bound of the valid set (may be ``+inf``).

    Returns:
        True when sigma is strictly inside (line 1), or on/below the lower bound with a
        non-negative rate, or on/above the upper bound with a non-positive rate (line 3).
    """
    if sigma_min < sigma < sigma_max:
        return True
    return (sigma <= sigma_min and sigma_dot >= 0.0) or (sigma >= sigma_max and sigma_dot <= 0.0)


def in_tangent_cone_band(
    sigma: float, sigma_dot: float, sigma_min: float, sigma_max: float, epsilon: float
) -> bool:
    """Discrete-time variant of Algorithm 1 with a band ``epsilon`` >= 0 inside each bound.

    Identical to :func:`in_tangent_cone` applied to the shrunk set
    ``[sigma_min + epsilon, sigma_max - epsilon]``; with ``epsilon = 0`` it is Algorithm 1.
    Infinite bounds stay infinite.
    """
    lo = sigma_min + epsilon if math.isfinite(sigma_min) else sigma_min
    hi = sigma_max - epsilon if math.isfinite(sigma_max) else sigma_max
    return in_tangent_cone(sigma, sigma_dot, lo, hi)


def in_tangent_cone_discrete(
    sigma: float,
    sigma_dot: float,
    sigma_min: float,
    sigma_max: float,
    epsilon: float,
    dt_s: float,
) -> bool:
    """Band test on the current value and on the one-step prediction ``sigma + sigma_dot dt``.

    With ``dt_s = 0`` it is :func:`in_tangent_cone_band`.

    Args:
        sigma: Task value.
        sigma_dot: Task rate under the candidate velocity.
        sigma_min, sigma_max: Valid set.
        epsilon: Band inside each finite bound (>= 0).
        dt_s: Control period [s] (>= 0).
    """
    return in_tangent_cone_band(
        sigma, sigma_dot, sigma_min, sigma_max, epsilon
    ) and in_tangent_cone_band(sigma + sigma_dot * dt_s, sigma_dot, sigma_min, sigma_max, epsilon)


def in_tangent_cone_on_bound(
    sigma: float, sigma_dot: float, sigma_min: float, sigma_max: float
) -> bool:
    """Algorithm 1 with sigma placed on its nearer bound: may a frozen task be released?

    True when the rate points into the set from the nearer bound (``sigma_dot >= 0`` near
    ``sigma_min``, ``<= 0`` near ``sigma_max``).
    """
    lower_is_nearer = sigma - sigma_min <= sigma_max - sigma
    bound = sigma_min if lower_is_nearer else sigma_max
    return in_tangent_cone(bound, sigma_dot, sigma_min, sigma_max)


def near_bound(sigma: float, sigma_min: float, sigma_max: float, epsilon: float) -> bool:
    """True when sigma is within ``epsilon`` of a bound or outside the set.

    Only such tasks can fail :func:`in_tangent_cone_band`; the others pass for any rate, which
    is what lets the mode search prune them.
    """
    return not (sigma_min + epsilon < sigma < sigma_max - epsilon)


def in_tangent_cone_array(
    sigma: ArrayLike, sigma_dot: ArrayLike, sigma_min: ArrayLike, sigma_max: ArrayLike
) -> NDArray[np.bool_]:
    """Algorithm 1 element-wise over arrays (broadcast), for many tasks or agents at once.

    Same truth table as :func:`in_tangent_cone`; used by the vectorised multi-agent step.
    """
    s = np.asarray(sigma, dtype=np.float64)
    r = np.asarray(sigma_dot, dtype=np.float64)
    lo = np.asarray(sigma_min, dtype=np.float64)
    hi = np.asarray(sigma_max, dtype=np.float64)
    inside = (lo < s) & (s < hi)
    return np.asarray(inside | ((s <= lo) & (r >= 0.0)) | ((s >= hi) & (r <= 0.0)))
