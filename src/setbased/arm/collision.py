"""Whole-body and self-collision set-based tasks between MuJoCo geoms (extension).

One set-based task per geometry pair: sigma is the signed distance between the two geoms
(``mujoco.mj_geomDistance``, negative when they penetrate), its valid set is
[safe distance, inf) as for the paper's obstacles (eq. (5)), and its Jacobian follows from the
witness points p1 (on geom 1) and p2 (on geom 2) that MuJoCo returns with the distance:

    d sigma / d q = n^T (J_p2 - J_p1),    n = (p2 - p1) / |p2 - p1|,

where J_pi is the linear Jacobian of the point p_i fixed on geom i's body (``mj_jac``). It is
the paper's eq. (7) with the obstacle's closest point replaced by a witness pair (for a sphere
against a point it is eq. (7) exactly).

Broad phase (:class:`BroadPhase`): a lower bound of every pair's distance from the geoms'
bounding spheres (``geom_rbound``; a plane's half-space is exact), vectorised over all pairs,
tells which pairs can be within ``activation_m`` of their bound; only those are measured by
MuJoCo's narrow phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from setbased._validation import FloatArray, nonnegative_float
from setbased.arm.collision_kernel import kernel
from setbased.arm.mjmodel import MjArm, MjArmState
from setbased.core.tasks import SetBasedTask
from setbased.errors import InvalidParameterError

__all__ = [
    "DISTMAX_M",
    "BroadPhase",
    "CollisionPairTask",
    "GeomPair",
    "PairDistance",
    "pair_distance",
    "pair_jacobian",
]

#: Distances are computed up to this value; beyond it MuJoCo returns DISTMAX_M [m].
DISTMAX_M = 10.0

#: Witness segments shorter than this use the geom centres for the normal [m].
_TINY_M = 1e-9


@dataclass(frozen=True)
class GeomPair:
    """A pair of geoms kept apart.

    Attributes:
        name: Task label, e.g. ``"link4|shelf-top"``.
        geom1: The robot geom (moved by the arm).
        geom2: The obstacle geom, or a second robot geom for a self-collision pair.
        safe_distance_m: Lower bound of the distance [m].
        kind: ``"obstacle"`` or ``"self"``.
    """

    name: str
    geom1: int
    geom2: int
    safe_distance_m: float
    kind: Literal["obstacle", "self"] = "obstacle"


@dataclass(frozen=True)
class PairDistance:
    """The narrow phase of one pair.

    Attributes:
        distance_m: Signed distance (negative: penetration depth) [m].
        point1_m: Witness point on geom 1 [m], shape (3,).
        point2_m: Witness point on geom 2 [m], shape (3,).
        normal: Unit vector along which the distance grows when geom 2 moves, shape (3,).
    """

    distance_m: float
    point1_m: FloatArray
    point2_m: FloatArray
    normal: FloatArray


def pair_distance(arm: MjArm, pair: GeomPair, *, distmax_m: float = DISTMAX_M) -> PairDistance:
    """Signed distance and witness points of ``pair`` at the arm's current kinematics."""
    fromto = np.zeros(6)
    m, d = arm.model, arm.data
    dist = float(arm.mujoco.mj_geomDistance(m, d, pair.geom1, pair.geom2, distmax_m, fromto))
    p1, p2 = fromto[:3].copy(), fromto[3:].copy()
    seg = p2 - p1
    length = math.sqrt(float(seg @ seg))
    if length > _TINY_M:
        normal = seg / length
        if dist < 0.0:  # penetrating: the witness segment points into geom 1
            normal = -normal
    else:  # touching: the centre line is the best available direction
        seg = d.geom_xpos[pair.geom2] - d.geom_xpos[pair.geom1]
        length = math.sqrt(float(seg @ seg))
        normal = seg / length if length > _TINY_M else np.array([0.0, 0.0, 1.0])
    return PairDistance(dist, p1, p2, normal)


def pair_jacobian(arm: MjArm, pair: GeomPair, witness: PairDistance) -> FloatArray:
    """n^T (J_p2 - J_p1): the distance Jacobian of a pair, shape (n,)."""
    b1 = int(arm.model.geom_bodyid[pair.geom1])
    b2 = int(arm.model.geom_bodyid[pair.geom2])
    j1 = arm.jacobian_columns(b1, witness.point1_m)[0]
    if b2 == 0 or arm.model.body_mocapid[b2] >= 0:
        out: FloatArray = -(witness.normal @ j1)
        return out
    j2 = arm.jacobian_columns(b2, witness.point2_m)[0]
    out = witness.normal @ (j2 - j1)
    return out


class CollisionPairTask(SetBasedTask[MjArmState]):
    """A geom pair as a set-based task: sigma = signed distance, valid set [d_safe, inf).

    The narrow phase runs once per state (value and Jacobian share it).

    Args:
        pair: The geoms and the safe distance.
    """

    def __init__(self, pair: GeomPair) -> None:
        super().__init__(pair.name, lower=pair.safe_distance_m, upper=math.inf)
        self.pair = pair
        self._state: MjArmState | None = None
        self._witness: PairDistance | None = None

    def witness(self, state: MjArmState) -> PairDistance:
        """The pair's distance and witness points at ``state`` (cached per state)."""
        if self._state is not state or self._witness is None:
            self._witness = pair_distance(state.arm, self.pair)
            self._state = state
        return self._witness

    def value(self, state: MjArmState) -> float:
        """Signed distance [m]."""
        return self.witness(state).distance_m

    def jacobian(self, state: MjArmState) -> FloatArray:
        """d sigma / d q, shape (n,)."""
        return pair_jacobian(state.arm, self.pair, self.witness(state))


class BroadPhase:
    """Lower bounds of every pair's distance, vectorised over the pairs.

    Geom 1 is covered by spheres (a capsule by three spheres along its axis, any other geom
    by its bounding sphere ``geom_rbound``); geom 2 is its oriented bounding box
    (``geom_aabb`` in the geom's frame; exact for a box), or a half-space for a plane. The
    distance from a sphere (c, r) to a box is ``|c - clamp(c)| - r`` in the box frame, so
    each bound is an exact lower bound of the pair's distance: a pair whose bound exceeds its
    safe distance by more than ``activation_m`` is certainly that far from its bound.

    Args:
        arm: The arm (its model gives the sizes and types).
        pairs: The pairs.
        activation_m: Margin [m] above the safe distance within which a pair is measured.
        backend: ``"auto"`` (the numba kernel of :mod:`setbased.arm.collision_kernel` when
            numba is installed) or ``"numpy"`` (the reference it is tested against).
    """

    def __init__(
        self,
        arm: MjArm,
        pairs: list[GeomPair],
        *,
        activation_m: float,
        backend: Literal["auto", "numpy"] = "auto",
    ) -> None:
        self.arm = arm
        self._kernel = kernel() if backend == "auto" else None
        self.backend = "numba" if self._kernel is not None else "numpy"
        self._out = np.zeros(len(pairs))
        self.activation_m = nonnegative_float("activation_m", activation_m)
        if not pairs:
            raise InvalidParameterError("pairs", pairs, "must hold at least one pair")
        m = arm.model
        geom = arm.mujoco.mjtGeom
        self.g1: NDArray[np.int64] = np.array([p.geom1 for p in pairs], dtype=np.int64)
        self.g2: NDArray[np.int64] = np.array([p.geom2 for p in pairs], dtype=np.int64)
        self.safe_m: FloatArray = np.array([p.safe_distance_m for p in pairs])
        if np.any(m.geom_type[self.g1] == int(geom.mjGEOM_PLANE)):
            raise InvalidParameterError("pairs", "plane", "geom 1 of a pair may not be a plane")
        # three covering spheres per geom 1, as offsets along the geom's local z axis
        capsule = m.geom_type[self.g1] == int(geom.mjGEOM_CAPSULE)
        half = np.where(capsule, m.geom_size[self.g1, 1], 0.0)
        self.offsets: FloatArray = half[:, None] * np.array([-2.0 / 3.0, 0.0, 2.0 / 3.0])
        self.r1: FloatArray = np.where(
            capsule, m.geom_size[self.g1, 0] + half / 3.0, m.geom_rbound[self.g1]
        )
        self.plane2: NDArray[np.bool_] = np.array(m.geom_type[self.g2] == int(geom.mjGEOM_PLANE))
        aabb = np.array(m.geom_aabb[self.g2], dtype=np.float64)
        self.box_center: FloatArray = aabb[:, :3]
        self.box_half: FloatArray = aabb[:, 3:]
        body2 = m.geom_bodyid[self.g2]
        # geom 2 fixed in the world (not on a moving or mocap body) has a constant frame
        static = ~arm.moving_bodies()[body2] & (m.body_mocapid[body2] < 0)
        self._dynamic2: NDArray[np.int64] = np.flatnonzero(~static)
        self._x2: FloatArray | None = None
        self._r2: FloatArray = np.zeros((len(pairs), 3, 3))

    def lower_bounds_m(self) -> FloatArray:
        """Lower bound of each pair's distance at the arm's current kinematics [m], (P,)."""
        d = self.arm.data
        x1 = d.geom_xpos[self.g1]
        if self._x2 is None:
            self._x2 = np.array(d.geom_xpos[self.g2])
            self._r2 = np.array(d.geom_xmat[self.g2]).reshape(-1, 3, 3)
        elif self._dynamic2.size:
            dyn = self._dynamic2
            self._x2[dyn] = d.geom_xpos[self.g2[dyn]]
            self._r2[dyn] = d.geom_xmat[self.g2[dyn]].reshape(-1, 3, 3)
        x2, r2 = self._x2, self._r2
        if self._kernel is not None:
            self._kernel(
                x1,
                d.geom_xmat[self.g1],
                self.offsets,
                self.r1,
                x2,
                r2,
                self.box_center,
                self.box_half,
                self.plane2,
                self._out,
            )
            fast: FloatArray = self._out.copy()
            return fast
        z1 = d.geom_xmat[self.g1][:, [2, 5, 8]]
        centres = x1[:, None, :] + self.offsets[:, :, None] * z1[:, None, :]  # (P, 3, 3)
        local = np.einsum("pji,pkj->pki", r2, centres - x2[:, None, :])  # R^T (c - x2)
        rel = local - self.box_center[:, None, :]
        outside = np.maximum(np.abs(rel) - self.box_half[:, None, :], 0.0)
        dist = np.sqrt(np.einsum("pki,pki->pk", outside, outside))  # (P, 3)
        if np.any(self.plane2):
            dist[self.plane2] = local[self.plane2, :, 2]
        bound: FloatArray = np.min(dist, axis=1) - self.r1
        return bound

    def near(self, bounds_m: FloatArray) -> NDArray[np.bool_]:
        """Pairs whose bound is within ``activation_m`` of their safe distance, (P,)."""
        out: NDArray[np.bool_] = bounds_m - self.safe_m < self.activation_m
        return out
