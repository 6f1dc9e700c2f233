"""A tiny kinematic unicycle for guidance tests (first-order heading, rate limit, Euler)."""

from __future__ import annotations

import math

from setbased.mobile import angle_diff


def step(
    x: float,
    y: float,
    psi: float,
    psi_des: float,
    *,
    u: float,
    dt: float,
    t_psi: float = 1.0,
    r_max: float = 10.0,
) -> tuple[float, float, float]:
    r = max(-r_max, min(r_max, angle_diff(psi_des, psi) / t_psi))
    return x + u * math.cos(psi) * dt, y + u * math.sin(psi) * dt, psi + r * dt
