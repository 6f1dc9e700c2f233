"""Build your own set-based task stack for the UR5 and run it for a few seconds.

Two obstacles (a capped column for the end effector, a sphere for the wrist), one joint
limit, and the paper's stacked position + field-of-view task.
Run: python examples/arm_custom_stack.py
"""

from __future__ import annotations

import numpy as np

from setbased.arm import (
    UR5_JOINT_SPEED_LIMITS_RPS,
    ArmController,
    ArmState,
    CapsuleTask,
    JointLimitTask,
    LinkPoint,
    PositionFovTask,
    SphereTask,
    ur5,
)


def main() -> None:
    robot = ur5()  # paper Table 1 (ur5("nominal") for UR's published values)
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])  # EE at (0.5, -0.4, 0.3)
    post = CapsuleTask([0.52, 0.0, -0.1], [0, 0, 1], length_m=0.35, radius_m=0.08, name="post")
    wrist = SphereTask([0.33, 0.10, 0.10], radius_m=0.15, point=LinkPoint(3), name="wrist")
    limit = JointLimitTask(3, lower_rad=-np.pi, upper_rad=np.radians(42.0))
    goal = PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=0.8)
    dt_s = 1.0 / 125.0  # the UR5's 125 Hz
    controller = ArmController(
        robot,
        [post, wrist, limit, goal],  # set-based tasks above the equality task: guaranteed
        band=0.005,
        dt_s=dt_s,  # one-step prediction of the tangent cone: freeze before the band is crossed
        speed_limits_rps=UR5_JOINT_SPEED_LIMITS_RPS,  # the default; None turns saturation off
        backend="auto",  # numba kernel when installed, the reference TaskStack otherwise
    )
    closest = np.inf
    modes = set()
    for _ in range(int(12.0 / dt_s)):
        step = controller.compute(q)
        q = q + step.q_dot * dt_s  # q = q_des, as in the paper
        modes.add(step.mode)
        state = ArmState.compute(robot, q)
        closest = min(closest, post.clearance_m(state), wrist.clearance_m(state))
    error = float(np.linalg.norm(step.equality_error[:3]))
    print(f"backend={controller.backend} modes={sorted(modes)} min clearance={closest:.4f} m")
    print(f"position error={error:.2e} m, converged={error < 1e-3}")


if __name__ == "__main__":
    main()
