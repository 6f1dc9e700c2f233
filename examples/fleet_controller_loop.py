"""Run the set-based fleet controller in a loop of your own: poses in, (v, omega) out.

No simulator: the loop below is what a Robotarium script or a ROS node does each period.
Measure the poses, ask the controller, send the commands to the robots. Here a "robot
driver" integrates the unicycles itself (forward Euler, each wheel clipped at its limit, as
the GTernal does), so the program stands alone. The paths and constants come from the
built-in ``robotarium-straight-4`` scenario (Fig. 16-17 on today's robots). Run it with

    python examples/fleet_controller_loop.py
"""

from __future__ import annotations

import math

import numpy as np

from setbased.contract import FleetObservation
from setbased.platforms.unicycle import GTERNAL
from setbased.scenarios import load_scenario
from setbased.unicycle.controller import FleetController


def drive(poses: np.ndarray, v: np.ndarray, omega: np.ndarray, dt_s: float) -> np.ndarray:
    """A stand-in for the robots: clip each wheel, then one forward-Euler step; poses (N, 3)."""
    r, half, limit = GTERNAL.wheel_radius_m, 0.5 * GTERNAL.axle_length_m, 12.5
    left = np.clip((v - half * omega) / r, -limit, limit)
    right = np.clip((v + half * omega) / r, -limit, limit)
    v, omega = 0.5 * r * (left + right), r * (right - left) / (2.0 * half)
    x, y, th = poses.T
    th = th + omega * dt_s
    return np.stack(
        (
            x + v * np.cos(poses[:, 2]) * dt_s,
            y + v * np.sin(poses[:, 2]) * dt_s,
            np.arctan2(np.sin(th), np.cos(th)),
        ),
        axis=1,
    )


def main() -> dict[str, float]:
    scenario = load_scenario("robotarium-straight-4")
    controller = FleetController.from_scenario(scenario)
    safe_radius_m = controller.params.safe_radius_m
    # agents start on their paths, heading along them
    starts = [a.path for a in scenario.agents]
    poses = np.array(
        [
            (*p.start_m, math.atan2(p.end_m[1] - p.start_m[1], p.end_m[0] - p.start_m[0]))
            for p in starts
        ]
    )
    dt_s, closest, avoiding_steps, arrived_at = GTERNAL.dt_s, math.inf, 0, math.nan
    for k in range(int(50.0 / dt_s)):
        command, record = controller.step(FleetObservation(t_s=k * dt_s, poses=poses))
        avoiding_steps += int(np.count_nonzero(record.active >= 0))
        if record.arrived.all() and math.isnan(arrived_at):
            arrived_at = k * dt_s
        poses = drive(poses, command.v_mps, command.omega_radps, dt_s)
        d = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        closest = min(closest, float(d[np.triu_indices(len(poses), 1)].min()))
    print(
        f"4 GTernal robots: closest pair {closest:.3f} m (R_s = {safe_radius_m} m), "
        f"{avoiding_steps} agent-steps avoiding, all arrived at t = {arrived_at:.1f} s"
    )
    return {"closest_m": closest, "safe_radius_m": safe_radius_m, "arrived_s": arrived_at}


if __name__ == "__main__":
    main()
