"""Run the set-based vessel guidance controller in a loop of your own (no simulator).

The :class:`~setbased.vessel.VesselGuidanceController` is what you would put on a ship: give
it the path and the radii to keep about each target at construction; each control period,
hand it a :class:`~setbased.contract.VesselObservation` (your navigation system's pose and
velocity over ground, the AIS targets, the current estimate) and send the returned surge and
heading references to the ship's own autopilots. Here a crude first-order ship stands in for
the real one. Run it with

    python examples/vessel_controller_loop.py
"""

from __future__ import annotations

import math

import numpy as np

from setbased.contract import VesselObservation
from setbased.mobile import StraightPath, angle_diff
from setbased.vessel import TargetSpec, VesselGuidanceController, VesselGuidanceParams


def main() -> dict[str, float]:
    controller = VesselGuidanceController(
        StraightPath([0.0, 0.0], [0.0, 4000.0]),  # NED: eastbound
        params=VesselGuidanceParams(surge_des_mps=3.0, lookahead_pf_m=100.0, lookahead_oa_m=60.0),
        targets=[TargetSpec(250.0, 450.0, "head-on"), TargetSpec(250.0, 450.0, "crosser")],
    )
    p0 = np.array([[0.0, 2000.0], [-900.0, 2600.0]])  # targets at t = 0 (north, east) [m]
    v = np.array([[0.0, -1.0], [0.8, 0.0]])  # their velocities over ground [m/s]
    x, y, psi, u, dt = 0.0, 0.0, math.pi / 2, 3.0, 0.1
    closest, switches, last_mode = math.inf, 0, 0
    for k in range(20000):
        t = k * dt
        targets = p0 + v * t
        obs = VesselObservation(
            t_s=t,
            eta=np.array([x, y, psi]),
            nu=np.array([u, 0.0, 0.0]),
            target_positions_ne_m=targets,
            target_velocities_ne_mps=v,
            current_ne_mps=np.zeros(2),
        )
        command, record = controller.step(obs)
        switches += record.mode != last_mode
        last_mode = record.mode
        closest = min(closest, float(np.min(np.hypot(*(targets - [x, y]).T))) - 250.0)
        # your ship: here a first-order heading response with a rate limit
        psi += max(-0.2, min(0.2, angle_diff(command.heading_rad, psi))) * dt
        u = command.surge_mps
        x, y = x + u * math.cos(psi) * dt, y + u * math.sin(psi) * dt
        if record.theta >= controller.path.theta_end:
            break
    print(
        f"closest approach {closest:+.1f} m from R_s, {switches} mode switches, "
        f"final cross-track {record.cross_track_m:.2f} m after {t:.0f} s"
    )
    return {"closest_m": closest, "switches": float(switches), "y_e_m": record.cross_track_m}


if __name__ == "__main__":
    main()
