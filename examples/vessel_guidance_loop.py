"""Write your own guidance loop with :mod:`setbased.mobile`: a kinematic ship meets two targets.

No scenario file and no simulator: a path, LOS (eq. (28)), Algorithm 4 with the COLREGs rule
for one engaged obstacle (= Algorithm 3) and a first-order heading response, in 40 lines.
The same functions drive the built-in vessel scenarios and the unicycle swarms. Run it with

    python examples/vessel_guidance_loop.py
"""

from __future__ import annotations

import math

from setbased.mobile import (
    GuidanceMemory,
    GuidanceParams,
    Mode,
    ObstacleState,
    StraightPath,
    algorithm4,
    angle_diff,
    los_guidance,
)


def main() -> dict[str, float]:
    path = StraightPath([0.0, 0.0], [0.0, 4000.0])  # NED: eastbound
    params = GuidanceParams(lookahead_oa_m=60.0, surge_des_mps=3.0, single_rule="colregs")
    targets = [((0.0, 2000.0), (0.0, -1.0)), ((-900.0, 2600.0), (0.8, 0.0))]  # head-on, crossing
    x, y, psi, theta, dt = 0.0, 0.0, math.pi / 2, 0.0, 0.1
    memory, closest, switches, situations = GuidanceMemory(), math.inf, 0, set()
    for k in range(14000):
        t = k * dt
        obstacles = [
            ObstacleState(p[0] + v[0] * t, p[1] + v[1] * t, v[0], v[1], 250.0, 450.0)
            for p, v in targets
        ]
        los = los_guidance(path, theta, x, y, lookahead_m=100.0, surge_des_mps=3.0)
        theta = los.theta
        out = algorithm4(
            x_m=x,
            y_m=y,
            psi_rad=psi,
            psi_pf_rad=los.psi_pf_rad,
            sway_mps=0.0,
            obstacles=obstacles,
            memory=memory,
            params=params,
        )
        switches += out.mode != memory.last_mode
        if out.mode is Mode.OBSTACLE_AVOIDANCE:
            situations.add(f"{out.situation.value} (lambda={out.lam:+d})")
        memory = out.memory
        closest = min(closest, *(s - 250.0 for s in out.sigma_m))
        psi += max(-0.2, min(0.2, angle_diff(out.psi_des_rad, psi))) * dt  # heading response
        x, y = x + 3.0 * math.cos(psi) * dt, y + 3.0 * math.sin(psi) * dt
        if theta >= path.theta_end:
            break
    print(
        f"closest approach {closest:+.1f} m from R_s, {switches} mode switches, "
        f"final cross-track {los.cross_track_m:.2f} m; encounters: {sorted(situations)}"
    )
    return {"closest_m": closest, "switches": float(switches), "y_e_m": los.cross_track_m}


if __name__ == "__main__":
    main()
