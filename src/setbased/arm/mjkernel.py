"""numba kernels of the model-file arm's controller step (the compiled hot path).

Three kernels, each replacing a chain of small numpy and MuJoCo calls with one call:

* :func:`point_jacobians`: linear and angular Jacobians of world points fixed on bodies,
  over the controlled joints, from the joint anchors and axes ``mj_kinematics`` leaves in
  ``MjData`` (hinge: ``axis x (p - anchor)`` and ``axis``; slide: ``axis`` and 0). It is
  what ``mj_jac`` computes, restricted to the controlled columns, without ``mj_comPos``
  (``tests/arm_model/test_mjkernel.py`` compares both to 1e-12).
* :func:`screen`: the broad phase's lower bound of every pair's distance (the same bound as
  :class:`~setbased.arm.collision.BroadPhase`, reading ``geom_xpos`` / ``geom_xmat``
  directly), the joint-limit sides, their gaps to the bounds and which items are near.
* :func:`fill_slots`: for the items holding a stack slot, the set-based value (clearance
  ``d - d_safe``, optionally one period ahead for a moving obstacle) and the gradient
  ``n^T (J_p2 - J_p1)`` of a pair from MuJoCo's witness points, or ``+-e_i`` of a joint-limit
  side (the same numbers as :func:`~setbased.arm.collision.pair_distance` and
  :func:`~setbased.arm.collision.pair_jacobian`).

Needs numba (a required dependency). Arrays are float64 / int64 / bool, C-contiguous.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

from setbased._validation import FloatArray

__all__ = [
    "HINGE",
    "NOT_FINITE",
    "REASSIGN",
    "SLIDE",
    "TINY_M",
    "UNCHANGED",
    "fill_slots",
    "finish",
    "point_jacobians",
    "screen",
]

F = TypeVar("F", bound=Callable[..., Any])

#: Joint kinds in the kernels' ``kind`` arrays.
HINGE = 0
SLIDE = 1

#: Results of :func:`screen`.
NOT_FINITE = 0
UNCHANGED = 1
REASSIGN = 2

#: Witness segments shorter than this use the geom centres for the normal [m].
TINY_M = 1e-9


def _jit(fn: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True)(fn))


@_jit
def _point_jacobian(
    anchor: FloatArray,
    axis: FloatArray,
    kind: Any,
    moves: Any,
    body: int,
    p0: float,
    p1: float,
    p2: float,
    jacp: FloatArray,
    jacr: FloatArray,
) -> None:  # pragma: no cover - compiled
    n = kind.shape[0]
    for k in range(n):
        if not moves[body, k]:
            for i in range(3):
                jacp[i, k] = 0.0
                jacr[i, k] = 0.0
            continue
        a0, a1, a2 = axis[k, 0], axis[k, 1], axis[k, 2]
        if kind[k] == HINGE:
            r0, r1, r2 = p0 - anchor[k, 0], p1 - anchor[k, 1], p2 - anchor[k, 2]
            jacp[0, k] = a1 * r2 - a2 * r1
            jacp[1, k] = a2 * r0 - a0 * r2
            jacp[2, k] = a0 * r1 - a1 * r0
            jacr[0, k], jacr[1, k], jacr[2, k] = a0, a1, a2
        else:
            jacp[0, k], jacp[1, k], jacp[2, k] = a0, a1, a2
            jacr[0, k] = 0.0
            jacr[1, k] = 0.0
            jacr[2, k] = 0.0


@_jit
def point_jacobians(
    xanchor: FloatArray,
    xaxis: FloatArray,
    joints: Any,
    kind: Any,
    moves: Any,
    bodies: Any,
    points: FloatArray,
    jacp: FloatArray,
    jacr: FloatArray,
    anchor: FloatArray,
    axis: FloatArray,
) -> None:  # pragma: no cover - compiled
    """Jacobians of points fixed on bodies, controlled columns only.

    Args:
        xanchor: ``MjData.xanchor``, shape (njnt, 3).
        xaxis: ``MjData.xaxis``, shape (njnt, 3).
        joints: Joint index of each controlled column, shape (n,).
        kind: :data:`HINGE` or :data:`SLIDE` per column, shape (n,).
        moves: ``moves[b, k]``: column k's joint is on body b or one of its ancestors,
            shape (nbody, n).
        bodies: Body of each point, shape (k,).
        points: World points [m], shape (k, 3).
        jacp: Out: linear Jacobians, shape (k, 3, n).
        jacr: Out: angular Jacobians, shape (k, 3, n).
        anchor: Scratch, shape (n, 3).
        axis: Scratch, shape (n, 3).
    """
    for k in range(joints.shape[0]):
        for i in range(3):
            anchor[k, i] = xanchor[joints[k], i]
            axis[k, i] = xaxis[joints[k], i]
    for p in range(bodies.shape[0]):
        _point_jacobian(
            anchor,
            axis,
            kind,
            moves,
            bodies[p],
            points[p, 0],
            points[p, 1],
            points[p, 2],
            jacp[p],
            jacr[p],
        )


@_jit
def screen(
    geom_xpos: FloatArray,
    geom_xmat: FloatArray,
    g1: Any,
    g2: Any,
    offsets: FloatArray,
    r1: FloatArray,
    center: FloatArray,
    half: FloatArray,
    plane: Any,
    safe: FloatArray,
    activation_m: float,
    q: FloatArray,
    limit_joint: Any,
    limit_lower: FloatArray,
    limit_upper: FloatArray,
    activation_rad: float,
    last_frozen: Any,
    occupied: Any,
    slots: int,
    bounds: FloatArray,
    gap: FloatArray,
    near: Any,
) -> int:  # pragma: no cover - compiled
    """Broad phase and joint-limit sides, and whether the slots must be reassigned.

    Items 0..P-1 are the pairs, then each limited joint's lower and upper side.

    Returns:
        :data:`NOT_FINITE` when ``q`` is not finite; :data:`UNCHANGED` when every near or
        frozen item already holds a slot, no other item does and the near items that are not
        frozen fit the free slots (the assignment would not move anything);
        :data:`REASSIGN` otherwise.

    Args:
        geom_xpos: ``MjData.geom_xpos``, shape (ngeom, 3).
        geom_xmat: ``MjData.geom_xmat``, shape (ngeom, 9).
        g1, g2: The pairs' geoms, shape (P,).
        offsets, r1, center, half, plane: :class:`BroadPhase`'s covering spheres of geom 1
            and boxes (or half-spaces) of geom 2.
        safe: Safe distances [m], shape (P,).
        activation_m: Margin of a near pair [m].
        q: Controlled joints [rad], shape (n,).
        limit_joint, limit_lower, limit_upper: Joint-limit tasks' columns and bounds.
        activation_rad: Margin of a near joint-limit side [rad].
        last_frozen: Item frozen at the previous step, shape (P + 2 L,).
        occupied: Item holding a slot, shape (P + 2 L,).
        slots: Number of slots.
        bounds: Out: lower bound of each pair's distance [m], shape (P,).
        gap: Out: distance of each item to its bound, shape (P + 2 L,).
        near: Out: item within its activation margin, shape (P + 2 L,).
    """
    for k in range(q.shape[0]):
        if not math.isfinite(q[k]):
            return NOT_FINITE
    npairs = g1.shape[0]
    for p in range(npairs):
        a, b = g1[p], g2[p]
        best = 1e300
        for k in range(3):
            c0 = geom_xpos[a, 0] + offsets[p, k] * geom_xmat[a, 2]
            c1 = geom_xpos[a, 1] + offsets[p, k] * geom_xmat[a, 5]
            c2 = geom_xpos[a, 2] + offsets[p, k] * geom_xmat[a, 8]
            d0, d1, d2 = c0 - geom_xpos[b, 0], c1 - geom_xpos[b, 1], c2 - geom_xpos[b, 2]
            # local = R^T (c - x2), R row-major (3, 3)
            l0 = geom_xmat[b, 0] * d0 + geom_xmat[b, 3] * d1 + geom_xmat[b, 6] * d2
            l1 = geom_xmat[b, 1] * d0 + geom_xmat[b, 4] * d1 + geom_xmat[b, 7] * d2
            l2 = geom_xmat[b, 2] * d0 + geom_xmat[b, 5] * d1 + geom_xmat[b, 8] * d2
            if plane[p]:
                dist = l2
            else:
                e0 = max(abs(l0 - center[p, 0]) - half[p, 0], 0.0)
                e1 = max(abs(l1 - center[p, 1]) - half[p, 1], 0.0)
                e2 = max(abs(l2 - center[p, 2]) - half[p, 2], 0.0)
                dist = (e0 * e0 + e1 * e1 + e2 * e2) ** 0.5
            best = min(best, dist)
        bounds[p] = best - r1[p]
        gap[p] = bounds[p] - safe[p]
        near[p] = gap[p] < activation_m
    for t in range(limit_joint.shape[0]):
        value = q[limit_joint[t]]
        lo = npairs + 2 * t
        gap[lo] = value - limit_lower[t]
        gap[lo + 1] = limit_upper[t] - value
        near[lo] = gap[lo] < activation_rad
        near[lo + 1] = gap[lo + 1] < activation_rad
    frozen = 0
    others = 0
    same = True
    for i in range(near.shape[0]):
        frozen += last_frozen[i]
        others += near[i] and not last_frozen[i]
        same = same and (near[i] or last_frozen[i]) == occupied[i]
    return UNCHANGED if same and others <= slots - frozen else REASSIGN


@_jit
def fill_slots(
    items: Any,
    distance: FloatArray,
    fromto: FloatArray,
    g1: Any,
    g2: Any,
    body1: Any,
    body2: Any,
    safe: FloatArray,
    mocap2: Any,
    mocap_velocity: FloatArray,
    lookahead_s: float,
    geom_xpos: FloatArray,
    xanchor: FloatArray,
    xaxis: FloatArray,
    joints: Any,
    kind: Any,
    moves: Any,
    gap: FloatArray,
    limit_joint: Any,
    empty_value: float,
    values: FloatArray,
    gradients: FloatArray,
    obstacle_rate: FloatArray,
    jacp: FloatArray,
    jacr: FloatArray,
    anchor: FloatArray,
    axis: FloatArray,
) -> None:  # pragma: no cover - compiled
    """Value and gradient of every slot.

    Args:
        items: Item of each slot (-1: empty), shape (S,).
        distance: MuJoCo's signed distance of each pair slot [m], shape (S,).
        fromto: MuJoCo's witness points of each pair slot [m], shape (S, 6).
        g1, g2, body1, body2, safe: The pairs' geoms, their bodies and safe distances.
        mocap2: Mocap index of geom 2's body (-1: none), shape (P,).
        mocap_velocity: Velocity of each mocap body [m/s], shape (nmocap, 3).
        lookahead_s: The value of a pair with a moving geom 2 is its clearance this far
            ahead, ``d - d_safe + (n . v) lookahead_s`` [s] (0: the clearance now).
        geom_xpos: ``MjData.geom_xpos`` (the centre-line normal of touching geoms).
        xanchor, xaxis, joints, kind, moves: See :func:`point_jacobians`.
        gap: Gaps of the items (a joint side's value is its gap), see :func:`screen`.
        limit_joint: Column of each joint-limit task, shape (L,).
        empty_value: Value of an empty slot.
        values: Out: slot values, shape (S,).
        gradients: Out: slot gradients, shape (S, n).
        obstacle_rate: Out: ``n . v`` of a moving geom 2 [m/s], else 0, shape (S,).
        jacp, jacr: Scratch, shape (2, 3, n).
        anchor, axis: Scratch, shape (n, 3).
    """
    n = joints.shape[0]
    npairs = g1.shape[0]
    for k in range(n):
        for i in range(3):
            anchor[k, i] = xanchor[joints[k], i]
            axis[k, i] = xaxis[joints[k], i]
    for s in range(items.shape[0]):
        item = items[s]
        obstacle_rate[s] = 0.0
        for k in range(n):
            gradients[s, k] = 0.0
        if item < 0:
            values[s] = empty_value
            continue
        if item >= npairs:  # a joint-limit side: +e_i (lower) or -e_i (upper)
            side = item - npairs
            values[s] = gap[item]
            gradients[s, limit_joint[side // 2]] = 1.0 if side % 2 == 0 else -1.0
            continue
        dist = distance[s]
        s0 = fromto[s, 3] - fromto[s, 0]
        s1 = fromto[s, 4] - fromto[s, 1]
        s2 = fromto[s, 5] - fromto[s, 2]
        length = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        if length > TINY_M:
            sign = -1.0 if dist < 0.0 else 1.0  # penetrating: the segment points into geom 1
            n0, n1, n2 = sign * s0 / length, sign * s1 / length, sign * s2 / length
        else:  # touching: the centre line is the best available direction
            a, b = g1[item], g2[item]
            s0 = geom_xpos[b, 0] - geom_xpos[a, 0]
            s1 = geom_xpos[b, 1] - geom_xpos[a, 1]
            s2 = geom_xpos[b, 2] - geom_xpos[a, 2]
            length = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
            if length > TINY_M:
                n0, n1, n2 = s0 / length, s1 / length, s2 / length
            else:
                n0, n1, n2 = 0.0, 0.0, 1.0
        _point_jacobian(
            anchor,
            axis,
            kind,
            moves,
            body1[item],
            fromto[s, 0],
            fromto[s, 1],
            fromto[s, 2],
            jacp[0],
            jacr[0],
        )
        _point_jacobian(
            anchor,
            axis,
            kind,
            moves,
            body2[item],
            fromto[s, 3],
            fromto[s, 4],
            fromto[s, 5],
            jacp[1],
            jacr[1],
        )
        for k in range(n):
            gradients[s, k] = (
                n0 * (jacp[1, 0, k] - jacp[0, 0, k])
                + n1 * (jacp[1, 1, k] - jacp[0, 1, k])
                + n2 * (jacp[1, 2, k] - jacp[0, 2, k])
            )
        value = dist - safe[item]
        mocap = mocap2[item]
        if mocap >= 0:
            v = mocap_velocity[mocap]
            obstacle_rate[s] = n0 * v[0] + n1 * v[1] + n2 * v[2]
            value += obstacle_rate[s] * lookahead_s
        values[s] = value


@_jit
def finish(
    joints: FloatArray,
    limits: FloatArray,
    items: Any,
    frozen: Any,
    npairs: int,
    gradients: FloatArray,
    obstacle_rate: FloatArray,
    bounds: FloatArray,
    distance: FloatArray,
    q_dot: FloatArray,
    frozen_items: Any,
    distances: FloatArray,
    measured: Any,
    rates: FloatArray,
    joint_frozen: Any,
) -> float:  # pragma: no cover - compiled
    """Saturate the stack's velocity and map the slots back to the pairs; returns the scale.

    Args:
        joints: The stack's joint velocity [rad/s], shape (n,).
        limits: Joint speed limits [rad/s] (inf: none), shape (n,).
        items, frozen: Item and frozen flag of each slot, shape (S,).
        npairs: Number of pairs P.
        gradients, obstacle_rate: The slots' gradients (S, n) and obstacle rates (S,).
        bounds: Broad-phase bounds [m], shape (P,).
        distance: Measured distance of each pair slot [m], shape (S,).
        q_dot: Out: joints scaled so every |q_dot_i| <= limit_i, shape (n,).
        frozen_items: Out: frozen flag per item, shape (P + 2 L,).
        distances: Out: measured distance where measured, else the bound [m], shape (P,).
        measured: Out: pair measured this step, shape (P,).
        rates: Out: J q_dot (+ n . v) of the measured pairs, else 0 [m/s], shape (P,).
        joint_frozen: Out: either side of each joint-limit task frozen, shape (L,).
    """
    n = joints.shape[0]
    ratio = 0.0
    for k in range(n):
        ratio = max(ratio, abs(joints[k]) / limits[k])
    scale = 1.0 if ratio <= 1.0 else 1.0 / ratio
    for k in range(n):
        q_dot[k] = joints[k] * scale
    for i in range(frozen_items.shape[0]):
        frozen_items[i] = False
    for p in range(npairs):
        distances[p] = bounds[p]
        measured[p] = False
        rates[p] = 0.0
    for s in range(items.shape[0]):
        item = items[s]
        if item < 0:
            continue
        frozen_items[item] = frozen[s]
        if item < npairs:
            distances[item] = distance[s]
            measured[item] = True
            rate = obstacle_rate[s]
            for k in range(n):
                rate += gradients[s, k] * q_dot[k]
            rates[item] = rate
    for t in range(joint_frozen.shape[0]):
        joint_frozen[t] = frozen_items[npairs + 2 * t] or frozen_items[npairs + 2 * t + 1]
    return scale
