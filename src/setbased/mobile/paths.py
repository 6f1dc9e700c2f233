"""Parametrised planar paths, the path-tangential frame and the path-parameter update.

A path is ``C = (x_p(theta), y_p(theta))`` (Section 5.1, Fig. 7b). At a parameter ``theta`` the
path-tangential frame has orientation ``gamma_p(theta) = atan2(y_p'(theta), x_p'(theta))`` and a
point ``(x, y)`` has the along-track and cross-track errors

    x_e =  cos(gamma_p) (x - x_p) + sin(gamma_p) (y - y_p)
    y_e = -sin(gamma_p) (x - x_p) + cos(gamma_p) (y - y_p)

``y_e > 0`` means the robot is on the side the +90 deg rotated tangent points to (left of the
path in the x-right/y-up frame, right of it in NED). With this sign the LOS law (28) steers
back to the path. (Eq. (57) of the paper prints the first entry as ``+sin``; this is the
standard form of [33] that (58) needs to converge.)

The path parameter is updated by projecting the robot onto the path (Gauss-Newton on the
along-track error, :meth:`Path.update_theta`), so ``x_e`` stays near zero and ``y_e`` is the
distance to the closest nearby path point. All methods are pure; scalar methods (``*_xy``)
return plain floats for use in fast loops.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array, finite_float, positive_float
from setbased.errors import InvalidParameterError

__all__ = ["Path", "PathErrors", "PolylinePath", "SinePath", "StraightPath"]


@dataclass(frozen=True)
class PathErrors:
    """The robot's position in the path-tangential frame at ``theta``.

    Attributes:
        theta: Path parameter (units of the path's parametrisation; metres of arc length for
            straight paths and polylines).
        x_p_m, y_p_m: Path point ``p(theta)`` [m].
        gamma_p_rad: Path tangent angle ``gamma_p(theta)`` [rad].
        along_track_m: ``x_e`` [m].
        cross_track_m: ``y_e`` [m] (see the module docstring for the sign).
    """

    theta: float
    x_p_m: float
    y_p_m: float
    gamma_p_rad: float
    along_track_m: float
    cross_track_m: float


class Path(ABC):
    """A planar path ``p(theta)`` with ``theta`` in ``[theta_start, theta_end]``.

    Subclasses implement :meth:`point_xy` and :meth:`derivative_xy`; beyond the end points the
    path is the continuation of the same formula (straight paths and polylines extend their
    first/last segment), so LOS guidance stays defined after the goal.
    """

    #: First and last path parameter (the path's start and goal).
    theta_start: float = 0.0
    theta_end: float = 1.0

    @abstractmethod
    def point_xy(self, theta: float) -> tuple[float, float]:
        """Path point ``(x_p, y_p)`` [m] at ``theta``."""

    @abstractmethod
    def derivative_xy(self, theta: float) -> tuple[float, float]:
        """Path derivative ``(x_p', y_p')`` [m per unit theta] at ``theta`` (never zero)."""

    def point(self, theta: float) -> FloatArray:
        """Path point ``p(theta)``, shape (2,) [m]."""
        return np.array(self.point_xy(theta))

    def derivative(self, theta: float) -> FloatArray:
        """Path derivative ``dp/dtheta``, shape (2,)."""
        return np.array(self.derivative_xy(theta))

    def gamma_p(self, theta: float) -> float:
        """Path tangent angle ``gamma_p(theta)`` [rad] (eq. (56) for straight lines)."""
        dx, dy = self.derivative_xy(theta)
        return math.atan2(dy, dx)

    def points(self, thetas: FloatArray) -> FloatArray:
        """Path points for many parameters, shape (n, 2) [m] (for plotting)."""
        return np.array([self.point_xy(float(t)) for t in thetas]).reshape(-1, 2)

    def errors(self, theta: float, x_m: float, y_m: float) -> PathErrors:
        """Along- and cross-track errors of the point ``(x, y)`` at ``theta`` (eq. (57))."""
        xp, yp = self.point_xy(theta)
        dx, dy = self.derivative_xy(theta)
        gamma = math.atan2(dy, dx)
        c, s = math.cos(gamma), math.sin(gamma)
        ex, ey = x_m - xp, y_m - yp
        return PathErrors(theta, xp, yp, gamma, c * ex + s * ey, -s * ex + c * ey)

    def cross_track_xy(self, theta: float, x_m: float, y_m: float) -> tuple[float, float]:
        """Fast ``(gamma_p [rad], y_e [m])`` at ``theta``, without building a record."""
        xp, yp = self.point_xy(theta)
        dx, dy = self.derivative_xy(theta)
        norm = math.hypot(dx, dy)
        return math.atan2(dy, dx), (-dy * (x_m - xp) + dx * (y_m - yp)) / norm

    def update_theta(
        self, theta: float, x_m: float, y_m: float, *, iterations: int = 2, max_step: float = 0.0
    ) -> float:
        """Path-parameter update: move ``theta`` to the projection of ``(x, y)`` onto the path.

        Gauss-Newton on the along-track error, ``theta += x_e / |p'(theta)|``, starting at the
        previous ``theta`` so that the projection follows the robot continuously (it never jumps
        to a far branch of a curved path). Called once per control step.

        Args:
            theta: Previous path parameter.
            x_m, y_m: Robot position [m].
            iterations: Gauss-Newton iterations (2 is plenty at 10 Hz).
            max_step: If positive, the largest change of theta per iteration.

        Returns:
            The new path parameter; never below :attr:`theta_start`.
        """
        for _ in range(iterations):
            xp, yp = self.point_xy(theta)
            dx, dy = self.derivative_xy(theta)
            step = (dx * (x_m - xp) + dy * (y_m - yp)) / (dx * dx + dy * dy)
            if max_step > 0.0:
                step = max(-max_step, min(max_step, step))
            theta = max(self.theta_start, theta + step)
        return theta

    def project(self, x_m: float, y_m: float, *, samples: int = 400) -> float:
        """Global projection: the parameter of the closest path point (for initialisation).

        Samples ``[theta_start, theta_end]`` and refines the best sample with
        :meth:`update_theta`. Use once at start-up; use :meth:`update_theta` in loops.
        """
        thetas = np.linspace(self.theta_start, self.theta_end, samples)
        pts = self.points(thetas)
        best = int(np.argmin((pts[:, 0] - x_m) ** 2 + (pts[:, 1] - y_m) ** 2))
        return self.update_theta(float(thetas[best]), x_m, y_m, iterations=5)

    @property
    def end_xy(self) -> tuple[float, float]:
        """The goal point ``p(theta_end)`` [m]."""
        return self.point_xy(self.theta_end)


class StraightPath(Path):
    """Straight line from ``start`` to ``end`` parametrised by arc length (eqs. (56)-(57)).

    Args:
        start: Start point, shape (2,) [m].
        end: Goal point, shape (2,) [m]; must differ from ``start``.
    """

    def __init__(self, start: ArrayLike, end: ArrayLike) -> None:
        p0 = finite_array("path.start", start, (2,))
        p1 = finite_array("path.end", end, (2,))
        length = float(np.hypot(*(p1 - p0)))
        if length < 1e-9:
            raise InvalidParameterError("path.end", p1.tolist(), "must differ from path.start")
        self.x0, self.y0 = float(p0[0]), float(p0[1])
        self.ux, self.uy = float(p1[0] - p0[0]) / length, float(p1[1] - p0[1]) / length
        self.theta_start, self.theta_end = 0.0, length

    def point_xy(self, theta: float) -> tuple[float, float]:
        return self.x0 + self.ux * theta, self.y0 + self.uy * theta

    def derivative_xy(self, theta: float) -> tuple[float, float]:
        return self.ux, self.uy


class SinePath(Path):
    """The general sine path of eqs. (59)-(60) with ``theta`` in ``[0, theta_end]``.

    ``x_p = A_x sin(omega_x theta) + x0 + a theta``,
    ``y_p = A_y sin(omega_y theta) + y0 + b theta``. Build the paper's eq. (45)-(46) family
    with :meth:`from_heading`.

    Args:
        amplitude_x_m, amplitude_y_m: ``A_x``, ``A_y`` [m].
        omega_x, omega_y: ``omega_x``, ``omega_y`` [rad per unit theta].
        x0_m, y0_m: Offset [m].
        a, b: Drift rates [m per unit theta]; not both zero.
        theta_end: Last path parameter (> 0).
    """

    def __init__(
        self,
        *,
        amplitude_x_m: float = 0.0,
        amplitude_y_m: float = 0.0,
        omega_x: float = 0.0,
        omega_y: float = 0.0,
        x0_m: float = 0.0,
        y0_m: float = 0.0,
        a: float = 1.0,
        b: float = 0.0,
        theta_end: float = 1000.0,
    ) -> None:
        self.ax = finite_float("path.amplitude_x_m", amplitude_x_m)
        self.ay = finite_float("path.amplitude_y_m", amplitude_y_m)
        self.wx = finite_float("path.omega_x", omega_x)
        self.wy = finite_float("path.omega_y", omega_y)
        self.x0, self.y0 = finite_float("path.x0_m", x0_m), finite_float("path.y0_m", y0_m)
        self.a, self.b = finite_float("path.a", a), finite_float("path.b", b)
        if math.hypot(self.a, self.b) < 1e-9:
            raise InvalidParameterError("path.a", (a, b), "a and b must not both be zero")
        if math.hypot(self.a, self.b) <= abs(self.ax * self.wx) + abs(self.ay * self.wy):
            raise InvalidParameterError(
                "path.amplitude_x_m",
                (amplitude_x_m, amplitude_y_m),
                "the sine term may not reverse the path (need |(a, b)| > |A_x w_x| + |A_y w_y|)",
            )
        self.theta_start, self.theta_end = 0.0, positive_float("path.theta_end", theta_end)

    @classmethod
    def from_heading(
        cls,
        *,
        alpha_rad: float,
        amplitude_m: float,
        omega: float,
        x0_m: float = 0.0,
        y0_m: float = 0.0,
        length_m: float = 1000.0,
    ) -> SinePath:
        """The paper's eq. (45)-(46): a sine of amplitude ``A`` about a line of heading alpha.

        ``x_p = cos(alpha) theta - A sin(alpha) sin(omega theta) + x0``,
        ``y_p = sin(alpha) theta + A cos(alpha) sin(omega theta) + y0``; ``theta`` is the
        distance [m] along the mean line, ``length_m`` its last value. ``A = 0`` is a line.
        """
        alpha = finite_float("path.alpha_rad", alpha_rad)
        amp = finite_float("path.amplitude_m", amplitude_m)
        return cls(
            amplitude_x_m=-amp * math.sin(alpha),
            amplitude_y_m=amp * math.cos(alpha),
            omega_x=omega,
            omega_y=omega,
            x0_m=x0_m,
            y0_m=y0_m,
            a=math.cos(alpha),
            b=math.sin(alpha),
            theta_end=length_m,
        )

    def point_xy(self, theta: float) -> tuple[float, float]:
        return (
            self.ax * math.sin(self.wx * theta) + self.x0 + self.a * theta,
            self.ay * math.sin(self.wy * theta) + self.y0 + self.b * theta,
        )

    def derivative_xy(self, theta: float) -> tuple[float, float]:
        return (
            self.ax * self.wx * math.cos(self.wx * theta) + self.a,
            self.ay * self.wy * math.cos(self.wy * theta) + self.b,
        )


class PolylinePath(Path):
    """Waypoint polyline parametrised by arc length; the ends extend the first/last segment.

    Args:
        waypoints: Shape (n, 2) [m]; repeated consecutive waypoints are dropped and at least
            two distinct waypoints must remain.
    """

    def __init__(self, waypoints: ArrayLike) -> None:
        pts = finite_array("path.waypoints", waypoints, (None, 2))
        keep = [0] + [i for i in range(1, len(pts)) if np.hypot(*(pts[i] - pts[i - 1])) > 1e-9]
        pts = pts[keep] if len(pts) else pts
        if len(pts) < 2:
            raise InvalidParameterError(
                "path.waypoints", np.asarray(waypoints).tolist(), "needs two distinct waypoints"
            )
        seg = np.diff(pts, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.waypoints = pts
        self._s = np.concatenate(([0.0], np.cumsum(lengths)))
        self._dirs = seg / lengths[:, None]
        self.theta_start, self.theta_end = 0.0, float(self._s[-1])

    def _segment(self, theta: float) -> int:
        i = int(np.searchsorted(self._s, theta, side="right")) - 1
        return min(max(i, 0), len(self._dirs) - 1)

    def point_xy(self, theta: float) -> tuple[float, float]:
        i = self._segment(theta)
        ds = theta - float(self._s[i])
        return (
            float(self.waypoints[i, 0] + self._dirs[i, 0] * ds),
            float(self.waypoints[i, 1] + self._dirs[i, 1] * ds),
        )

    def derivative_xy(self, theta: float) -> tuple[float, float]:
        i = self._segment(theta)
        return float(self._dirs[i, 0]), float(self._dirs[i, 1])
