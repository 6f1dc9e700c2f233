"""Run the set-based arm controller in a loop of your own, without the simulator.

This is what a robot driver does: read the joint angles, call ``controller.step``, send the
joint velocity. Here the "robot" is q += q_dot dt (the paper's kinematic loop, Fig. 4b), and the
goal moves every step through ``set_target`` (as mink's tasks do); the controller reads it
live, on the numba path as on the reference one.
Run: python examples/arm_controller_loop.py
"""

from __future__ import annotations

import numpy as np

from setbased.arm import ArmController, ArmState, ColumnTask, PositionFovTask, ur5
from setbased.contract import ArmObservation


def main() -> None:
    robot = ur5()
    dt_s = 1.0 / 125.0  # the UR5's RTDE rate
    column = ColumnTask([0.52, 0.0, 0.15], [0, 0, -1], radius_m=0.10, band_m=0.005)
    goal = PositionFovTask([0.55, 0.40, 0.30], [1, 0, 0], gain=1.0)
    controller = ArmController(robot, [column, goal], dt_s=dt_s)  # fast path by default
    q = np.array([-0.5739, -2.1979, -1.5648, 0.6211, 2.1447, -1.5708])
    closest, frozen_steps = np.inf, 0
    for k in range(int(15.0 / dt_s)):
        t_s = k * dt_s
        # the goal drifts 5 cm up and down along z at 0.1 Hz; its rate is the feed-forward
        w = 2 * np.pi * 0.1
        goal.set_target([0.55, 0.40, 0.30 + 0.05 * np.sin(w * t_s)])
        goal.set_desired_rate([0.0, 0.0, 0.05 * w * np.cos(w * t_s), 0.0])
        command, record = controller.step(ArmObservation(t_s=t_s, q_rad=q))
        q = q + command.q_dot_radps * dt_s  # send to the robot; here: integrate
        frozen_steps += record.mode != 1
        closest = min(closest, column.clearance_m(ArmState.compute(robot, q)))
    error = float(np.linalg.norm(record.equality_error[:3]))
    print(f"backend={controller.backend} frozen steps={frozen_steps}")
    print(f"min clearance={closest * 1e3:.2f} mm (band 5 mm), tracking error={error * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
