"""Surface-vessel dynamics as pure functions plus parameter records (NED, SI units).

Two models share one state layout, a 6-tuple ``(x_m, y_m, psi_rad, u_r_mps, v_r_mps, r_radps)``
(north, east, heading clockwise from north, surge and sway *relative to the water*, yaw rate):

* :class:`GunnerusParams`: the 3-DOF manoeuvring model of R/V Gunnerus with the figures of
  the NTNU SFI-AutoShip COLAV simulator (from NTNU's MCSim models, MIT licence)::

      eta_dot = R(psi) nu_r + v_c                                   (v_c: NED current)
      M nu_r_dot = -C_RB(nu_r) nu_r - C_A(nu_r) nu_r - D(nu_r) nu_r + tau

  integrating the water-relative velocity (for a constant, irrotational current this equals
  the ``nu_r = nu - nu_c`` formulation of the reference). One equivalent azimuth thruster at
  ``x = -15.56 m`` gives ``tau = (X, Y, l_x Y)`` with ``|X| <= 154.273 kN``,
  ``|Y| <= 0.6 * 154.273 kN``; :func:`gunnerus_control` is a surge-speed controller
  (feedback linearising, saturated) and a cascaded heading autopilot (heading error ->
  rate-limited yaw-rate reference -> yaw moment) that track ``(u_des, psi_des)``.
* :class:`KinematicVesselParams`: first-order heading and speed responses with rate limits
  (no sway), for fast studies.

Both step with fixed-step RK4 (default ``dt = 0.1 s``); the control input is held constant
over a step (zero-order hold). All functions are pure and return new tuples.

:class:`VesselPlant` is the platform's :class:`~setbased.contract.Plant`: one of the two
models with its autopilot (surge controller and heading autopilot inside, fed by a
:class:`~setbased.contract.VesselCommand`), the constant current and the target ships moving
at constant velocity over ground; its state is a :class:`VesselState`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from setbased._validation import positive_float
from setbased.contract import VesselCommand, VesselObservation
from setbased.errors import InvalidParameterError

__all__ = [
    "AutopilotGains",
    "GunnerusParams",
    "KinematicVesselParams",
    "State",
    "VesselPlant",
    "VesselState",
    "course_turning",
    "gunnerus_control",
    "gunnerus_rhs",
    "gunnerus_step",
    "kinematic_step",
    "steady_top_speed_mps",
]

#: ``(x_m, y_m, psi_rad, u_r_mps, v_r_mps, r_radps)``.
State = tuple[float, float, float, float, float, float]

_M_RB = np.diag([574127.69, 574127.69, 41237080.0])
_M_A = np.array([[26599.25, 0.0, 0.0], [0.0, 132619.44, -473277.78], [0.0, -571162.06, 13320142.0]])


@dataclass(frozen=True)
class GunnerusParams:
    """R/V Gunnerus 3-DOF manoeuvring model (LOA 31.25 m, beam 9.6 m; ``marine.md``).

    Attributes:
        mass_kg: Rigid-body mass ``m`` (``M_RB[0,0]``) [kg].
        inertia_kgm2: ``I_z`` [kg m^2].
        added_mass: ``M_A``, shape (3, 3) row-major tuple (not symmetric, as published).
        linear_damping: ``diag(D_l)`` [N s/m, N s/m, N m s].
        quadratic_damping: ``D_u[0,0], D_v[1,1], D_r[2,2]`` (times |u_r|, |v_r|, |r|).
        max_surge_force_n: Thruster surge-force limit [N].
        max_sway_force_n: Thruster sway-force limit [N].
        thruster_x_m: Thruster position along the hull [m] (negative: aft), ``N = x Y``.
    """

    mass_kg: float = 574127.69
    inertia_kgm2: float = 41237080.0
    added_mass: tuple[float, ...] = tuple(float(v) for v in _M_A.ravel())
    linear_damping: tuple[float, float, float] = (1117.598, 22288.64, 1949686.56)
    quadratic_damping: tuple[float, float, float] = (1671.600, 23611.351, 3.65427334e8)
    max_surge_force_n: float = 154273.0
    max_sway_force_n: float = 0.6 * 154273.0
    thruster_x_m: float = -15.56
    #: ``(M_RB + M_A)^-1`` row-major, derived.
    m_inv: tuple[float, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = np.diag([self.mass_kg, self.mass_kg, self.inertia_kgm2]) + np.reshape(
            np.array(self.added_mass, dtype=float), (3, 3)
        )
        object.__setattr__(self, "m_inv", tuple(float(v) for v in np.linalg.inv(m).ravel()))


@dataclass(frozen=True)
class AutopilotGains:
    """Gains of :func:`gunnerus_control`.

    Attributes:
        surge_bandwidth_radps: First-order surge-speed response rate ``k_u`` [1/s].
        heading_gain_radps: Heading error -> yaw-rate reference gain [1/s].
        yaw_rate_gain_radps: Yaw-rate tracking rate [1/s].
        max_yaw_rate_radps: Yaw-rate reference limit [rad/s] (about 6 deg/s for Gunnerus).
    """

    surge_bandwidth_radps: float = 0.1
    heading_gain_radps: float = 0.15
    yaw_rate_gain_radps: float = 0.8
    max_yaw_rate_radps: float = math.radians(6.0)

    def __post_init__(self) -> None:
        for name in (
            "surge_bandwidth_radps",
            "heading_gain_radps",
            "yaw_rate_gain_radps",
            "max_yaw_rate_radps",
        ):
            positive_float(f"autopilot.{name}", getattr(self, name))


@dataclass(frozen=True)
class KinematicVesselParams:
    """First-order kinematic vessel: ``psi_dot = sat(wrap(psi_des - psi) / T_psi, r_max)``,
    ``u_dot = sat((u_des - u) / T_u, a_max)``, no sway.

    Attributes:
        heading_time_constant_s: ``T_psi`` [s].
        speed_time_constant_s: ``T_u`` [s].
        max_yaw_rate_radps: ``r_max`` [rad/s].
        max_accel_mps2: ``a_max`` [m/s^2].
    """

    heading_time_constant_s: float = 10.0
    speed_time_constant_s: float = 20.0
    max_yaw_rate_radps: float = math.radians(3.0)
    max_accel_mps2: float = 0.1

    def __post_init__(self) -> None:
        for name in (
            "heading_time_constant_s",
            "speed_time_constant_s",
            "max_yaw_rate_radps",
            "max_accel_mps2",
        ):
            positive_float(f"kinematic.{name}", getattr(self, name))


def _clip(value: float, limit: float) -> float:
    return limit if value > limit else -limit if value < -limit else value


def gunnerus_control(
    state: State, u_des_mps: float, psi_des_rad: float, p: GunnerusParams, g: AutopilotGains
) -> tuple[float, float, float]:
    """Surge-speed controller and heading autopilot: ``tau = (X [N], Y [N], N [N m])``.

    Surge: ``X = m_11 k_u (u_des - u_r) + (C nu)_1 + d_1(u_r)`` (exact feedback linearisation
    of the decoupled surge row), saturated. Heading: ``r_ref = sat(k_psi wrap(psi_des - psi),
    r_max)``, ``N = m_33 k_r (r_ref - r) + d_3(r)``, realised by the thruster's sway force
    ``Y = N / x_thr`` within its limit (which also pushes the hull sideways, as a real
    azimuth thruster does).
    """
    _, _, psi, u, v, r = state
    ma = p.added_mass
    m11 = p.mass_kg + ma[0]
    # surge row of -C_RB nu - C_A nu: m v r - (Y_vdot v + Y_rdot r) r, Y_vdot = -M_A[1,1] ...
    coriolis_1 = -p.mass_kg * v * r + (-ma[4] * v - ma[5] * r) * r
    d1 = (p.linear_damping[0] + p.quadratic_damping[0] * abs(u)) * u
    x_force = _clip(
        m11 * g.surge_bandwidth_radps * (u_des_mps - u) + coriolis_1 + d1, p.max_surge_force_n
    )
    err = math.remainder(psi_des_rad - psi, 2.0 * math.pi)
    r_ref = _clip(g.heading_gain_radps * err, g.max_yaw_rate_radps)
    m33 = p.inertia_kgm2 + ma[8]
    d3 = (p.linear_damping[2] + p.quadratic_damping[2] * abs(r)) * r
    n_req = m33 * g.yaw_rate_gain_radps * (r_ref - r) + d3
    y_force = _clip(n_req / p.thruster_x_m, p.max_sway_force_n)
    return x_force, y_force, p.thruster_x_m * y_force


def gunnerus_rhs(
    state: State,
    tau: tuple[float, float, float],
    p: GunnerusParams,
    current_ne_mps: tuple[float, float] = (0.0, 0.0),
) -> State:
    """Time derivative of the state under generalised force ``tau`` and a constant current."""
    _, _, psi, u, v, r = state
    c, s = math.cos(psi), math.sin(psi)
    m = p.mass_kg
    ma = p.added_mass
    xu, yv, yr = -ma[0], -ma[4], -ma[5]  # added-mass derivatives X_udot, Y_vdot, Y_rdot
    a13 = yv * v + yr * r
    dl, dq = p.linear_damping, p.quadratic_damping
    # right-hand side: -C_RB nu - C_A nu - D nu + tau
    f1 = m * v * r - a13 * r - (dl[0] + dq[0] * abs(u)) * u + tau[0]
    f2 = -m * u * r + xu * u * r - (dl[1] + dq[1] * abs(v)) * v + tau[1]
    f3 = a13 * u - xu * u * v - (dl[2] + dq[2] * abs(r)) * r + tau[2]
    mi = p.m_inv
    return (
        c * u - s * v + current_ne_mps[0],
        s * u + c * v + current_ne_mps[1],
        r,
        mi[0] * f1 + mi[1] * f2 + mi[2] * f3,
        mi[3] * f1 + mi[4] * f2 + mi[5] * f3,
        mi[6] * f1 + mi[7] * f2 + mi[8] * f3,
    )


def _axpy(a: State, h: float, k: State) -> State:
    return (
        a[0] + h * k[0],
        a[1] + h * k[1],
        a[2] + h * k[2],
        a[3] + h * k[3],
        a[4] + h * k[4],
        a[5] + h * k[5],
    )


def _rk4(state: State, k1: State, k2: State, k3: State, k4: State, dt: float) -> State:
    h = dt / 6.0
    return tuple(  # type: ignore[return-value]
        s + h * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)
    )


def gunnerus_step(
    state: State,
    tau: tuple[float, float, float],
    dt_s: float,
    p: GunnerusParams,
    current_ne_mps: tuple[float, float] = (0.0, 0.0),
) -> State:
    """One RK4 step of :func:`gunnerus_rhs` with ``tau`` held constant [s]."""
    k1 = gunnerus_rhs(state, tau, p, current_ne_mps)
    k2 = gunnerus_rhs(_axpy(state, 0.5 * dt_s, k1), tau, p, current_ne_mps)
    k3 = gunnerus_rhs(_axpy(state, 0.5 * dt_s, k2), tau, p, current_ne_mps)
    k4 = gunnerus_rhs(_axpy(state, dt_s, k3), tau, p, current_ne_mps)
    return _rk4(state, k1, k2, k3, k4, dt_s)


def _kin_rhs(
    state: State,
    u_des: float,
    psi_des: float,
    p: KinematicVesselParams,
    current: tuple[float, float],
) -> State:
    _, _, psi, u, _, _ = state
    r = _clip(
        math.remainder(psi_des - psi, 2.0 * math.pi) / p.heading_time_constant_s,
        p.max_yaw_rate_radps,
    )
    du = _clip((u_des - u) / p.speed_time_constant_s, p.max_accel_mps2)
    return (math.cos(psi) * u + current[0], math.sin(psi) * u + current[1], r, du, 0.0, 0.0)


def kinematic_step(
    state: State,
    u_des_mps: float,
    psi_des_rad: float,
    dt_s: float,
    p: KinematicVesselParams,
    current_ne_mps: tuple[float, float] = (0.0, 0.0),
) -> State:
    """One RK4 step of the kinematic vessel; the returned state carries ``r`` in slot 5."""
    f = _kin_rhs
    k1 = f(state, u_des_mps, psi_des_rad, p, current_ne_mps)
    k2 = f(_axpy(state, 0.5 * dt_s, k1), u_des_mps, psi_des_rad, p, current_ne_mps)
    k3 = f(_axpy(state, 0.5 * dt_s, k2), u_des_mps, psi_des_rad, p, current_ne_mps)
    k4 = f(_axpy(state, dt_s, k3), u_des_mps, psi_des_rad, p, current_ne_mps)
    x, y, psi, u, _, _ = _rk4(state, k1, k2, k3, k4, dt_s)
    return (
        x,
        y,
        psi,
        u,
        0.0,
        f((x, y, psi, u, 0.0, 0.0), u_des_mps, psi_des_rad, p, current_ne_mps)[2],
    )


def steady_top_speed_mps(p: GunnerusParams | None = None) -> float:
    """The Gunnerus model's steady top speed in calm water [m/s].

    The surge speed at which the full surge force balances the damping,
    ``X_max = (d_l + d_u u) u``: ``u = (-d_l + sqrt(d_l^2 + 4 d_u X_max)) / (2 d_u)``
    (9.28 m/s with the published figures; straight ahead, no current).
    """
    p = GunnerusParams() if p is None else p
    d_l, d_u = p.linear_damping[0], p.quadratic_damping[0]
    return (-d_l + math.sqrt(d_l * d_l + 4.0 * d_u * p.max_surge_force_n)) / (2.0 * d_u)


@lru_cache(maxsize=256)
def course_turning(
    speed_mps: float, p: GunnerusParams | None = None, g: AutopilotGains | None = None
) -> tuple[float, float]:
    """How fast the Gunnerus model's course over ground turns at ``speed_mps`` [m/s] (calm
    water): ``(r_max [rad/s], T [s])`` of its response to a 90 deg heading step.

    The azimuth thruster that turns the hull also pushes it sideways, so the course
    ``chi = psi + atan2(v_r, u_r)`` first swings the wrong way and lags the heading, the more
    the slower the ship (course lag 16.7 s at 1.5 m/s, 12.3 s at 4 m/s, against the heading
    autopilot's ``1 / k_psi + 1 / k_r = 7.9 s``). From a straight run at ``speed_mps`` the
    step is simulated (the surge controller holding the speed, RK4 at 0.1 s) until the course
    has turned 85 deg (at most 400 s); ``r_max`` is the largest course rate and ``T`` the
    apparent dead time of the tangent at that point, ``T = t* - chi(t*) / r_max`` (the
    tangent method of step-response identification). Used for the derived look-aheads and
    margins (``docs/vessel.md``, "Derived parameters"; extension of the paper).
    """
    u = positive_float("speed_mps", speed_mps)
    p = GunnerusParams() if p is None else p
    g = AutopilotGains() if g is None else g
    dt, target = 0.1, 0.5 * math.pi
    state: State = (0.0, 0.0, 0.0, u, 0.0, 0.0)
    course = [0.0]
    while course[-1] < math.radians(85.0) and len(course) < 4000:
        state = gunnerus_step(state, gunnerus_control(state, u, target, p, g), dt, p)
        chi = state[2] + math.atan2(state[4], state[3])
        chi += 2.0 * math.pi * round((course[-1] - chi) / (2.0 * math.pi))  # unwrap
        course.append(chi)
    chi_a = np.asarray(course)
    rate = np.gradient(chi_a, dt)
    k = int(np.argmax(rate))
    r_max = float(rate[k])
    return r_max, k * dt - float(chi_a[k]) / r_max


class VesselState(NamedTuple):
    """State of :class:`VesselPlant`.

    Attributes:
        t_s: Time [s] (the target ships' positions are ``p0 + v t``).
        own: The own ship's :data:`State` ``(x, y, psi, u_r, v_r, r)``.
    """

    t_s: float
    own: State


_NO_TAU = (math.nan, math.nan, math.nan)
_TWO_PI = 2.0 * math.pi
_new = object.__new__
_array = np.array


class _GunnerusKernel:
    """:func:`gunnerus_control` and :func:`gunnerus_step` with the parameters unpacked once.

    The same floating-point operations in the same order (bit-identical results, tested over
    whole runs against the reference functions); only the attribute and tuple look-ups are
    hoisted, the four stages are written out (no calls) and the RK4 stage positions, which the
    right-hand side never reads, are skipped.
    """

    def __init__(self, p: GunnerusParams, g: AutopilotGains, current: tuple[float, float]) -> None:
        ma = p.added_mass
        m11 = p.mass_kg + ma[0]
        m33 = p.inertia_kgm2 + ma[8]
        self.m11_ku = m11 * g.surge_bandwidth_radps
        self.m33_kr = m33 * g.yaw_rate_gain_radps
        self.k_psi, self.r_max = g.heading_gain_radps, g.max_yaw_rate_radps
        self.x_max, self.y_max = p.max_surge_force_n, p.max_sway_force_n
        self.x_thr = p.thruster_x_m
        self.m, self.neg_m = p.mass_kg, -p.mass_kg
        self.xu, self.yv, self.yr, self.ma5 = -ma[0], -ma[4], -ma[5], ma[5]
        self.dl, self.dq = p.linear_damping, p.quadratic_damping
        self.mi = p.m_inv
        self.current = current

    def control(self, own: State, u_des: float, psi_des: float) -> tuple[float, float, float]:
        """:func:`gunnerus_control`."""
        _, _, psi, u, v, r = own
        dl0, _, dl2 = self.dl
        dq0, _, dq2 = self.dq
        coriolis_1 = self.neg_m * v * r + (self.yv * v - self.ma5 * r) * r
        x_force = _clip(
            self.m11_ku * (u_des - u) + coriolis_1 + (dl0 + dq0 * abs(u)) * u, self.x_max
        )
        err = math.remainder(psi_des - psi, _TWO_PI)
        r_ref = _clip(self.k_psi * err, self.r_max)
        n_req = self.m33_kr * (r_ref - r) + (dl2 + dq2 * abs(r)) * r
        x_thr = self.x_thr
        y_force = _clip(n_req / x_thr, self.y_max)
        return x_force, y_force, x_thr * y_force

    def step(self, own: State, tau: tuple[float, float, float], dt: float) -> State:
        """:func:`gunnerus_step` (one RK4 step, ``tau`` held)."""
        m, neg_m, xu, yv, yr = self.m, self.neg_m, self.xu, self.yv, self.yr
        dl0, dl1, dl2 = self.dl
        dq0, dq1, dq2 = self.dq
        mi0, mi1, mi2, mi3, mi4, mi5, mi6, mi7, mi8 = self.mi
        cn, ce = self.current
        t0, t1, t2 = tau
        cos, sin = math.cos, math.sin
        x, y, psi, u, v, r = own
        half = 0.5 * dt
        # stage 1 (the psi rate of a stage is its r)
        c, s = cos(psi), sin(psi)
        a13 = yv * v + yr * r
        f1 = m * v * r - a13 * r - (dl0 + dq0 * abs(u)) * u + t0
        f2 = neg_m * u * r + xu * u * r - (dl1 + dq1 * abs(v)) * v + t1
        f3 = a13 * u - xu * u * v - (dl2 + dq2 * abs(r)) * r + t2
        x1 = c * u - s * v + cn
        y1 = s * u + c * v + ce
        u1 = mi0 * f1 + mi1 * f2 + mi2 * f3
        v1 = mi3 * f1 + mi4 * f2 + mi5 * f3
        r1 = mi6 * f1 + mi7 * f2 + mi8 * f3
        # stage 2 at own + dt/2 k1
        p2, ua, va, ra = psi + half * r, u + half * u1, v + half * v1, r + half * r1
        c, s = cos(p2), sin(p2)
        a13 = yv * va + yr * ra
        f1 = m * va * ra - a13 * ra - (dl0 + dq0 * abs(ua)) * ua + t0
        f2 = neg_m * ua * ra + xu * ua * ra - (dl1 + dq1 * abs(va)) * va + t1
        f3 = a13 * ua - xu * ua * va - (dl2 + dq2 * abs(ra)) * ra + t2
        x2 = c * ua - s * va + cn
        y2 = s * ua + c * va + ce
        u2 = mi0 * f1 + mi1 * f2 + mi2 * f3
        v2 = mi3 * f1 + mi4 * f2 + mi5 * f3
        r2 = mi6 * f1 + mi7 * f2 + mi8 * f3
        # stage 3 at own + dt/2 k2
        p3, ub, vb, rb = psi + half * ra, u + half * u2, v + half * v2, r + half * r2
        c, s = cos(p3), sin(p3)
        a13 = yv * vb + yr * rb
        f1 = m * vb * rb - a13 * rb - (dl0 + dq0 * abs(ub)) * ub + t0
        f2 = neg_m * ub * rb + xu * ub * rb - (dl1 + dq1 * abs(vb)) * vb + t1
        f3 = a13 * ub - xu * ub * vb - (dl2 + dq2 * abs(rb)) * rb + t2
        x3 = c * ub - s * vb + cn
        y3 = s * ub + c * vb + ce
        u3 = mi0 * f1 + mi1 * f2 + mi2 * f3
        v3 = mi3 * f1 + mi4 * f2 + mi5 * f3
        r3 = mi6 * f1 + mi7 * f2 + mi8 * f3
        # stage 4 at own + dt k3
        p4, uc, vc, rc = psi + dt * rb, u + dt * u3, v + dt * v3, r + dt * r3
        c, s = cos(p4), sin(p4)
        a13 = yv * vc + yr * rc
        f1 = m * vc * rc - a13 * rc - (dl0 + dq0 * abs(uc)) * uc + t0
        f2 = neg_m * uc * rc + xu * uc * rc - (dl1 + dq1 * abs(vc)) * vc + t1
        f3 = a13 * uc - xu * uc * vc - (dl2 + dq2 * abs(rc)) * rc + t2
        x4 = c * uc - s * vc + cn
        y4 = s * uc + c * vc + ce
        u4 = mi0 * f1 + mi1 * f2 + mi2 * f3
        v4 = mi3 * f1 + mi4 * f2 + mi5 * f3
        r4 = mi6 * f1 + mi7 * f2 + mi8 * f3
        h = dt / 6.0
        return (
            x + h * (x1 + 2.0 * x2 + 2.0 * x3 + x4),
            y + h * (y1 + 2.0 * y2 + 2.0 * y3 + y4),
            psi + h * (r + 2.0 * ra + 2.0 * rb + rc),
            u + h * (u1 + 2.0 * u2 + 2.0 * u3 + u4),
            v + h * (v1 + 2.0 * v2 + 2.0 * v3 + v4),
            r + h * (r1 + 2.0 * r2 + 2.0 * r3 + r4),
        )


class VesselPlant:
    """The vessel plant: model + autopilot + current + target ships (pure; see module doc).

    Args:
        model: ``"gunnerus"`` (3-DOF, :func:`gunnerus_control` + :func:`gunnerus_step`) or
            ``"kinematic"`` (:func:`kinematic_step`).
        current_ne_mps: Constant current (north, east) [m/s].
        target_positions_ne_m: Target positions at ``t = 0``, shape (K, 2) [m].
        target_velocities_ne_mps: Target velocities over ground, shape (K, 2) [m/s].
        gunnerus: Model parameters (``"gunnerus"``).
        gains: Autopilot gains (``"gunnerus"``).
        kinematic: Kinematic-model parameters (``"kinematic"``).
    """

    def __init__(
        self,
        *,
        model: str,
        current_ne_mps: tuple[float, float] = (0.0, 0.0),
        target_positions_ne_m: Sequence[Sequence[float]] = (),
        target_velocities_ne_mps: Sequence[Sequence[float]] = (),
        gunnerus: GunnerusParams | None = None,
        gains: AutopilotGains | None = None,
        kinematic: KinematicVesselParams | None = None,
    ) -> None:
        if model not in ("gunnerus", "kinematic"):
            raise InvalidParameterError("vessel_model", model, "must be 'gunnerus' or 'kinematic'")
        self.model = model
        self.dynamic = model == "gunnerus"
        self.gunnerus = GunnerusParams() if gunnerus is None else gunnerus
        self.gains = AutopilotGains() if gains is None else gains
        self.kinematic = KinematicVesselParams() if kinematic is None else kinematic
        self.current_ne_mps = (float(current_ne_mps[0]), float(current_ne_mps[1]))
        p0 = np.array(target_positions_ne_m, dtype=float).reshape(-1, 2)
        v = np.array(target_velocities_ne_mps, dtype=float).reshape(-1, 2)
        if p0.shape != v.shape:
            raise InvalidParameterError(
                "target_velocities_ne_mps", v.shape, f"must match the positions {p0.shape}"
            )
        self.target_p0_ne_m, self.target_v_ne_mps = p0, v
        self._p0, self._v = p0.tolist(), v.tolist()
        self._v_array = v.copy()
        self._v_array.setflags(write=False)
        self._current = np.array(self.current_ne_mps)
        self._current.setflags(write=False)
        # memo of the last forces(): step() of the same (state, command) reuses them
        self._memo: tuple[object, object, tuple[float, float, float]] = (None, None, _NO_TAU)
        self._kernel = _GunnerusKernel(self.gunnerus, self.gains, self.current_ne_mps)

    def forces(self, state: VesselState, command: VesselCommand) -> tuple[float, float, float]:
        """``tau = (X [N], Y [N], N [N m])`` the autopilot applies (NaN for the kinematic)."""
        if not self.dynamic:
            return _NO_TAU
        memo = self._memo
        if memo[0] is state and memo[1] is command:
            return memo[2]
        tau = self._kernel.control(state.own, command.surge_mps, command.heading_rad)
        self._memo = (state, command, tau)
        return tau

    def step(self, state: VesselState, command: VesselCommand, dt_s: float, /) -> VesselState:
        """The state ``dt_s`` later: autopilot forces held over one RK4 step."""
        if self.dynamic:
            memo = self._memo
            if memo[0] is state and memo[1] is command:
                tau = memo[2]
            else:
                tau = self.forces(state, command)
            own = self._kernel.step(state.own, tau, dt_s)
        else:
            own = kinematic_step(
                state.own,
                command.surge_mps,
                command.heading_rad,
                dt_s,
                self.kinematic,
                self.current_ne_mps,
            )
        return VesselState(state.t_s + dt_s, own)

    def target_positions(self, t_s: float) -> list[tuple[float, float]]:
        """Target positions (north, east) at ``t_s`` [m]."""
        return [(p[0] + v[0] * t_s, p[1] + v[1] * t_s) for p, v in zip(self._p0, self._v)]

    def observe(self, state: VesselState, t_s: float, /) -> VesselObservation:
        """Own pose, body velocity over ground, targets and the current at ``t_s``."""
        x, y, psi, u_r, v_r, r = state.own
        cn, ce = self.current_ne_mps
        c, s = math.cos(psi), math.sin(psi)
        # the frozen dataclass's generated __init__ sets each field through
        # object.__setattr__; filling __dict__ directly makes the same record in half the time
        obs = _new(VesselObservation)
        obs.__dict__.update(
            t_s=t_s,
            eta=_array([x, y, psi]),
            nu=_array([u_r + c * cn + s * ce, v_r - s * cn + c * ce, r]),
            target_positions_ne_m=self.target_p0_ne_m + self.target_v_ne_mps * t_s,
            target_velocities_ne_mps=self._v_array,
            current_ne_mps=self._current,
        )
        return obs
