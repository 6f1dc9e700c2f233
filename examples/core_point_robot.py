"""Build your own task stack: a point robot passes a spherical obstacle on its way to a goal.

The robot's configuration is its position q in R^3 (so the Jacobians are trivial) and the
stack is [collision avoidance (set-based, high priority), position (equality)]: the same
structure as the paper's UR5 experiment, without the arm. Run it with

    python examples/core_point_robot.py
"""

from __future__ import annotations

import numpy as np

from setbased.core import EqualityTask, SetBasedTask, TaskStack

FloatArray = np.ndarray


class Position(EqualityTask[FloatArray]):
    """sigma = q (the position), desired value = the goal."""

    def value(self, state: FloatArray) -> FloatArray:
        return state

    def jacobian(self, state: FloatArray) -> FloatArray:
        return np.eye(3)


class KeepOut(SetBasedTask[FloatArray]):
    """sigma = |q - centre| in [radius, inf) (eq. (5)-(7))."""

    def __init__(self, centre: FloatArray, radius: float) -> None:
        super().__init__("keep-out", lower=radius, upper=np.inf)
        self.centre = centre

    def value(self, state: FloatArray) -> float:
        return float(np.linalg.norm(state - self.centre))

    def jacobian(self, state: FloatArray) -> FloatArray:
        d = state - self.centre
        return d / np.linalg.norm(d)


def main() -> dict[str, float]:
    """Simulate 10 s at 100 Hz; return the goal error and the closest approach."""
    obstacle = KeepOut(np.array([0.5, 0.02, 0.0]), 0.2)
    goal = Position("position", desired=np.array([1.0, 0.0, 0.0]), gain=1.0)
    # dt_s turns on the one-step prediction, so the band only absorbs the drift of a frozen task.
    stack = TaskStack([obstacle, goal], n=3, band=0.001, dt_s=0.01)
    q = np.zeros(3)
    dt = 0.01
    closest = np.inf
    modes = []
    for _ in range(1000):
        step = stack.step(q)
        q = q + dt * step.q_dot
        closest = min(closest, obstacle.value(q))
        modes.append(step.mode)
    switches = int(np.count_nonzero(np.diff(modes)))
    return {
        "goal_error_m": float(np.linalg.norm(q - goal.desired)),
        "closest_m": closest,
        "radius_m": obstacle.lower,
        "mode_switches": switches,
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value:.4g}")
