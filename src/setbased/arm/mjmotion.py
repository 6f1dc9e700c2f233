"""Constant-velocity motion of the moving obstacles (mocap bodies) of a scene (extension)."""

from __future__ import annotations

from dataclasses import dataclass

from setbased._validation import FloatArray

__all__ = ["ObstacleMotion"]


@dataclass(frozen=True)
class ObstacleMotion:
    """Constant-velocity motion of the mocap obstacles: p(t) = p0 + v t.

    Attributes:
        start_m: Positions at t = 0 [m], shape (nmocap, 3).
        velocity_mps: Velocities [m/s], shape (nmocap, 3).
    """

    start_m: FloatArray
    velocity_mps: FloatArray

    def __call__(self, t_s: float) -> FloatArray:
        """Positions at ``t_s`` [m], shape (nmocap, 3)."""
        out: FloatArray = self.start_m + self.velocity_mps * t_s
        return out
