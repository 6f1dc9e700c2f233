"""Equality and joint-limit tasks over a model-file arm (:class:`MjArmState`) (extension).

The same tasks as :mod:`setbased.arm.tasks` and :mod:`setbased.arm.obstacles` for arms given
by a model file: a site's position (eq. (15)-(16)), a site's z axis (the field-of-view axis,
eq. (17)-(18)), and joint limits as set-based tasks. Pair lists for whole-body and
self-collision avoidance are built here from geom and body names.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, unit_vector
from setbased.arm.collision import GeomPair
from setbased.arm.kinematics import cross_rows
from setbased.arm.mjmodel import MjArm, MjArmState
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError

__all__ = [
    "MjJointLimitTask",
    "SiteAxisTask",
    "SitePositionTask",
    "StackedMjTask",
    "robot_geoms",
    "self_pairs",
    "whole_body_pairs",
]


class SitePositionTask(EqualityTask[MjArmState]):
    """Position of a site, sigma = p (eq. (15)), Jacobian its linear Jacobian (eq. (16)).

    Args:
        site: Site index (see :meth:`MjArm.site_id`).
        goal_m: Desired position [m], shape (3,); :meth:`set_goal` changes it at run time.
        gain: Lambda [1/s].
        name: Task label.
    """

    def __init__(
        self, site: int, goal_m: ArrayLike, *, gain: float | FloatArray, name: str = "position"
    ) -> None:
        super().__init__(name, desired=finite_array(f"{name}.goal_m", goal_m, (3,)), gain=gain)
        self.site = int(site)

    def set_goal(self, goal_m: ArrayLike) -> None:
        """Move the goal [m], shape (3,)."""
        self.desired = finite_array(f"{self.name}.goal_m", goal_m, (3,))

    def value(self, state: MjArmState) -> FloatArray:
        """p [m], shape (3,)."""
        return state.site_position(self.site)

    def jacobian(self, state: MjArmState) -> FloatArray:
        """dp/dq, shape (3, n)."""
        return state.site_jacobian(self.site)[0]


class SiteAxisTask(EqualityTask[MjArmState]):
    """A site's z axis, sigma = nu, desired nu_des (eq. (17)); d nu/dq = -[nu]x J_omega
    (eq. (18)).

    Args:
        site: Site index.
        direction: nu_des (normalised), shape (3,).
        gain: Lambda [1/s].
        name: Task label.
    """

    def __init__(
        self, site: int, direction: ArrayLike, *, gain: float | FloatArray, name: str = "axis"
    ) -> None:
        unit = unit_vector(f"{name}.direction", direction)
        super().__init__(name, desired=unit, gain=gain)
        self.site = int(site)

    def value(self, state: MjArmState) -> FloatArray:
        """nu, shape (3,)."""
        return state.site_axis(self.site)

    def jacobian(self, state: MjArmState) -> FloatArray:
        """omega x nu per column, shape (3, n)."""
        nu = state.site_axis(self.site)
        jr = state.site_jacobian(self.site)[1]
        out: FloatArray = cross_rows(jr.T, nu).T
        return out


class StackedMjTask(EqualityTask[MjArmState]):
    """Equality tasks stacked into one level (rows concatenated, gains block-diagonal).

    Args:
        tasks: The tasks, in row order (their goals stay live: :meth:`desired` reads them).
        name: Task label.
    """

    def __init__(self, tasks: list[EqualityTask[MjArmState]], *, name: str) -> None:
        dims = [t.dim for t in tasks]
        gain = np.zeros((sum(dims), sum(dims)))
        start = 0
        for task, dim in zip(tasks, dims):
            gain[start : start + dim, start : start + dim] = task.gain
            start += dim
        super().__init__(name, desired=np.concatenate([t.desired for t in tasks]), gain=gain)
        self.tasks = tuple(tasks)

    def error(self, state: MjArmState) -> FloatArray:
        """sigma_tilde with each part's live desired value, shape (m,)."""
        return np.concatenate([t.error(state) for t in self.tasks])

    def value(self, state: MjArmState) -> FloatArray:
        """Concatenated values."""
        return np.concatenate([t.value(state) for t in self.tasks])

    def jacobian(self, state: MjArmState) -> FloatArray:
        """Stacked Jacobians, shape (m, n)."""
        return np.vstack([t.jacobian(state) for t in self.tasks])


class MjJointLimitTask(SetBasedTask[MjArmState]):
    """Joint limit as a set-based task: sigma = q_i, valid set [lower, upper].

    Args:
        joint: Column index 0..n-1 of the controlled joint.
        lower_rad: Lower bound [rad].
        upper_rad: Upper bound [rad].
        name: Task label.
    """

    def __init__(self, joint: int, *, lower_rad: float, upper_rad: float, name: str) -> None:
        super().__init__(name, lower=lower_rad, upper=upper_rad)
        self.joint = int(joint)

    def value(self, state: MjArmState) -> float:
        """q_i [rad]."""
        return float(state.q[self.joint])

    def jacobian(self, state: MjArmState) -> FloatArray:
        """e_i, shape (n,)."""
        out = np.zeros(state.n)
        out[self.joint] = 1.0
        return out


def robot_geoms(arm: MjArm) -> list[int]:
    """Geoms on bodies the controlled joints move."""
    moving = arm.moving_bodies()
    return [g for g in range(arm.model.ngeom) if moving[int(arm.model.geom_bodyid[g])]]


def whole_body_pairs(
    arm: MjArm, obstacle_geoms: list[int], *, safe_distance_m: float
) -> list[GeomPair]:
    """One pair per (robot geom, obstacle geom)."""
    if not math.isfinite(safe_distance_m) or safe_distance_m < 0.0:
        raise InvalidParameterError("safe_distance_m", safe_distance_m, "must be >= 0")
    out = []
    for g1 in robot_geoms(arm):
        for g2 in obstacle_geoms:
            name = f"{arm.geom_label(g1)}|{arm.geom_label(g2)}"
            out.append(GeomPair(name, g1, g2, float(safe_distance_m), "obstacle"))
    return out


def self_pairs(
    arm: MjArm, body_pairs: list[tuple[str, str]], *, safe_distance_m: float
) -> list[GeomPair]:
    """One pair per geom of body A times geom of body B, for each listed (A, B).

    Raises:
        InvalidParameterError: an unknown body name, or a body without geoms.
    """
    m = arm.model
    out = []
    for k, (a, b) in enumerate(body_pairs):
        ids = []
        for j, body in enumerate((a, b)):
            bid = arm.body_id(body, field=f"self_collision.{k}.{j}")
            start, count = int(m.body_geomadr[bid]), int(m.body_geomnum[bid])
            if count == 0:
                raise InvalidParameterError(f"self_collision.{k}.{j}", body, "body has no geom")
            ids.append(range(start, start + count))
        for g1 in ids[0]:
            for g2 in ids[1]:
                name = f"{arm.geom_label(g1)}|{arm.geom_label(g2)}"
                out.append(GeomPair(name, g1, g2, float(safe_distance_m), "self"))
    return out
