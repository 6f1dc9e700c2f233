"""The arm's kinematics cache: every frame computed once per control step.

All arm tasks read an :class:`ArmState`, so the forward kinematics of one step is shared by
the position, field-of-view, obstacle and joint-limit tasks. Points on links are named by a
:class:`LinkPoint` (a link index and an offset in that link's frame), so an obstacle task can
watch the elbow as easily as the end effector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array
from setbased.arm.dh import DHChain
from setbased.errors import InvalidParameterError

__all__ = ["ArmState", "LinkPoint", "cross_rows", "end_effector"]


class LinkPoint(NamedTuple):
    """A point fixed in frame ``link`` of the chain.

    Attributes:
        link: Frame index 0..n (0 = base, n = end effector; ``-1`` also means n).
        offset_m: Position of the point in that frame [m], shape (3,).
    """

    link: int
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


def cross_rows(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise cross product of (k, 3) arrays (or a (3,) broadcast), shape (k, 3).

    Written out because ``np.cross`` costs tens of microseconds per call on small arrays.
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def end_effector() -> LinkPoint:
    """The end-effector origin (the last frame, zero offset)."""
    return LinkPoint(-1)


@dataclass(frozen=True, eq=False)
class ArmState:
    """Joint angles and every frame of a :class:`DHChain` at one configuration.

    Attributes:
        chain: The kinematic chain.
        q: Joint angles [rad], shape (n,).
        frames: Poses of frames 0..n in the base frame, shape (n+1, 4, 4).
        ee_jacobian: Geometric Jacobian of the end-effector origin, shape (6, n)
            (linear velocity rows first, then angular velocity; base frame).
    """

    chain: DHChain
    q: FloatArray
    frames: FloatArray
    ee_jacobian: FloatArray

    @classmethod
    def compute(cls, chain: DHChain, q: ArrayLike) -> ArmState:
        """Forward kinematics and the end-effector Jacobian at ``q`` (eq. (2))."""
        qv = chain.check_q(q)
        frames = chain.frames(qv)
        n = chain.n
        z = frames[:n, :3, 2]
        o = frames[:n, :3, 3]
        p = frames[n, :3, 3]
        jac = np.empty((6, n))
        jac[:3] = cross_rows(z, p - o).T
        jac[3:] = z.T
        return cls(chain=chain, q=qv, frames=frames, ee_jacobian=jac)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.chain.n

    @property
    def ee_position(self) -> FloatArray:
        """End-effector position p [m], shape (3,) (eq. (15))."""
        return self.frames[-1, :3, 3]

    @property
    def ee_axis(self) -> FloatArray:
        """Outgoing end-effector axis nu = z_n (unit), shape (3,) (eq. (17))."""
        return self.frames[-1, :3, 2]

    def _link(self, point: LinkPoint) -> int:
        link = self.n if point.link == -1 else int(point.link)
        if not 0 <= link <= self.n:
            raise InvalidParameterError("point.link", point.link, f"must be in 0..{self.n}")
        return link

    def point_position(self, point: LinkPoint) -> FloatArray:
        """Base-frame position of a point fixed on a link [m], shape (3,)."""
        link = self._link(point)
        frame = self.frames[link]
        offset = np.asarray(point.offset_m, dtype=np.float64)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            finite_array("point.offset_m", point.offset_m, (3,))  # raises with the details
        out: FloatArray = frame[:3, :3] @ offset + frame[:3, 3]
        return out

    def point_jacobian(self, point: LinkPoint) -> FloatArray:
        """Linear-velocity Jacobian of a point fixed on a link, shape (3, n).

        Joints after the link do not move the point, so their columns are zero.
        """
        link = self._link(point)
        p = self.point_position(point)
        jac = np.zeros((3, self.n))
        if link > 0:
            z = self.frames[:link, :3, 2]
            o = self.frames[:link, :3, 3]
            jac[:, :link] = cross_rows(z, p - o).T
        return jac

    def axis_jacobian(self) -> FloatArray:
        """d nu / d q of the end-effector axis, shape (3, n) (eq. (18)).

        nu_dot = omega x nu, so column i is z_{i-1} x nu.
        """
        out: FloatArray = cross_rows(self.ee_jacobian[3:].T, self.ee_axis).T
        return out
