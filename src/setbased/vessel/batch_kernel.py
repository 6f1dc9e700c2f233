"""numba kernel of the vessel batch simulator (imported by :mod:`setbased.vessel.batch`).

One closed-loop vessel run per batch entry: ``observe -> VesselGuidanceController.step ->
record -> VesselPlant.step`` until the path parameter reaches the path's end or the step
budget is spent. Each function below mirrors one scalar function, named in its docstring,
with the same floating-point operations in the same order, so that a run is bit-identical
to :func:`setbased.sim.vessel.simulate` (tested over whole runs). Two CPython functions
numba does not reproduce are restated: :func:`hypot` (CPython's ``math.hypot`` is its own
compensated algorithm, not the C library's) and :func:`remainder` (not in numba).

Behaviour changes in the scalar controller (``setbased.vessel.controller``,
``setbased.vessel.rules``, ``setbased.mobile``) must be ported here function by function;
the equality test (``tests/test_vessel_batch.py``) fails until they are.

Layout: per run an integer row ``ip[b]`` and a float row ``fp[b]`` (indices ``I_*`` and
``F_*``), obstacles ``obs[b, i]`` (islands first, then targets; columns ``O_*``), the path as
a polyline (a straight path is one segment), and the recording in flat arrays with one row
per step starting at ``offsets[b]`` (the columns of :data:`setbased.sim.vessel.SERIES`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

F = TypeVar("F", bound=Callable[..., Any])


def _jit(fn: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True)(fn))


_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_INF = math.inf
_NAN = math.nan
_RAD2DEG = 180.0 / math.pi  # math.degrees multiplies by this constant
_DBL_MIN = 2.2250738585072014e-308
_HEAD_ON_HALF_ANGLE = math.radians(22.5)
_STERN_SECTOR = math.radians(112.5)
_INFEASIBLE_RATIO = 0.99
_EXIT_RATE_FRACTION = 0.05
_HANDOVER_S = 1.0
_ACTION_BAND_FRACTION = 0.1
_FORGET_RANGE_FACTOR = 2.0
_ALONE_RANGE_FACTOR = 3.0
_TRACK_SPEED_FRACTION = 0.05
_EVASION_MARGIN_FRACTION = 0.1
_EVASION_STEP_RAD = math.radians(1.0)
_SWITCH_COST_FRACTION = 0.05
_APPARENT_TURN_RAD = math.radians(35.0)
_APPARENT_MARGIN_RAD = math.radians(1.0)
_DOUBT_HEAD_ON_RAD = math.radians(22.5)
_DEFAULT_HORIZON_S = 60.0
_PRE_HOLD_LAGS = 2.0
_ESCAPE_STEP_RAD = math.radians(5.0)
_ESCAPE_DT_S = 1.0
_REVERSAL_MARGIN_RAD = math.radians(1.0)
_STARBOARD_WINDOW_RAD = math.radians(30.0)

# Situation codes (declaration order of setbased.mobile.colregs.Situation)
STATIONARY = 0
HEAD_ON = 1
CROSSING_FROM_RIGHT = 2
CROSSING_FROM_LEFT = 3
OVERTAKING = 4
OVERTAKEN = 5
NO_CONFLICT = 6

PATH_FOLLOWING = 0
OBSTACLE_AVOIDANCE = 1

# integer parameters per run
I_MODEL = 0  # 0 kinematic, 1 gunnerus
I_N_OBS = 1
I_N_SEG = 2
I_STEPS = 3
I_CLASSIFIER = 4  # 0 omega, 1 bearing
I_SLIP = 5  # 1: side_slip = "ground"
I_RULES = 6  # 0 paper, 1 colregs
I_HOLD = 7  # 1: approach = "hold-distance"
I_TURNING = 8  # 1: turning ability known
I_N_ISLANDS = 9
I_N_LAND = 10  # land polygons, the last obstacles
N_I = 11

# float parameters per run
F_DT = 0
F_U_DES = 1
F_LA_PF = 2
F_LA_OA = 3
F_ALPHA_SLIP = 4
F_K1 = 5
F_K2 = 6
F_MIN_DWELL = 7
F_LAG = 8
F_MAX_YAW = 9
F_CUR_N = 10
F_CUR_E = 11
F_THETA0 = 12
F_THETA_START = 13
F_THETA_END = 14
F_X0 = 15  # ... F_X0 + 5: the initial state
F_KIN = 21  # T_psi, T_u, r_max, a_max
F_GUN = 25  # the _GunnerusKernel constants, G_* below
G_M11_KU = 0
G_M33_KR = 1
G_K_PSI = 2
G_R_MAX = 3
G_X_MAX = 4
G_Y_MAX = 5
G_X_THR = 6
G_M = 7
G_NEG_M = 8
G_XU = 9
G_YV = 10
G_YR = 11
G_MA5 = 12
G_DL = 13  # 3
G_DQ = 16  # 3
G_MI = 19  # 9
F_TWO = F_GUN + 28  # 2.0, not a compile-time constant (see nearest_point)
F_ACT_SPEED = F_GUN + 29  # the stand-on action radius's own speed (0: the present speed)
N_F = F_GUN + 30

# obstacle columns
O_X = 0
O_Y = 1
O_VX = 2
O_VY = 3
O_RS = 4
O_RM = 5
O_UO = 6  # U_o (31), filled by the kernel
O_COURSE = 7  # beta_o (33), filled by the kernel
N_O = 8

# recorded columns (setbased.sim.vessel_outputs.SERIES)
N_REC = 24


# --- CPython math ---------------------------------------------------------------------------


@_jit
def _dl_split(x: float) -> tuple[float, float]:
    t = x * 134217729.0  # Veltkamp constant 2**27 + 1
    hi = t - (t - x)
    return hi, x - hi


@_jit
def _dl_mul(x: float, y: float) -> tuple[float, float]:
    xh, xl = _dl_split(x)
    yh, yl = _dl_split(y)
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@_jit
def hypot(x: float, y: float) -> float:
    """CPython's ``math.hypot(x, y)`` (``vector_norm`` in ``Modules/mathmodule.c``)."""
    ax, ay = abs(x), abs(y)
    mx = 0.0
    if ax > mx:
        mx = ax
    if ay > mx:
        mx = ay
    if math.isinf(mx):
        return mx
    if ax != ax or ay != ay:
        return _NAN
    if mx == 0.0:
        return mx
    post = 1.0
    _, max_e = math.frexp(mx)
    if max_e < -1023:  # subnormals: scale to normals first (CPython recurses once)
        ax /= _DBL_MIN
        ay /= _DBL_MIN
        mx /= _DBL_MIN
        post = _DBL_MIN
        _, max_e = math.frexp(mx)
    scale = math.ldexp(1.0, -max_e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for i in range(2):
        v = (ax if i == 0 else ay) * scale
        hi, lo = _dl_mul(v, v)
        s = csum + hi  # dl_fast_sum
        lo2 = hi - (s - csum)
        csum = s
        frac1 += lo
        frac2 += lo2
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _dl_mul(-h, h)
    s = csum + hi
    lo2 = hi - (s - csum)
    csum = s
    frac1 += lo
    frac2 += lo2
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)
    return post * (h / scale)


@_jit
def remainder(x: float, y: float) -> float:
    """CPython's ``math.remainder`` (``m_remainder``) for finite ``x`` and ``y > 0``."""
    if not (math.isfinite(x) and math.isfinite(y)):
        if x != x:
            return x
        if y != y:
            return y
        if math.isinf(x):
            return _NAN
        return x
    if y == 0.0:
        return _NAN
    absx = abs(x)
    absy = abs(y)
    # m = fmod(absx, absy), exact; the two common cases without the library call
    if absx < absy:
        m = absx
    elif absx < 2.0 * absy:
        m = absx - absy  # exact (Sterbenz: absy <= absx < 2 absy)
    else:
        m = absx % absy  # fmod of non-negative operands
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * ((0.5 * (absx - m)) % absy)
    return math.copysign(1.0, x) * r


# --- setbased.mobile.angles -----------------------------------------------------------------


@_jit
def wrap_to_pi(a: float) -> float:
    """:func:`setbased.mobile.angles.wrap_to_pi`."""
    return remainder(a, _TWO_PI)


@_jit
def wrap_to_2pi(a: float) -> float:
    """:func:`setbased.mobile.angles.wrap_to_2pi` (``math.fmod`` with the sign of ``a``)."""
    out = math.copysign(abs(a) % _TWO_PI, a)
    return out + _TWO_PI if out < 0.0 else out


@_jit
def angle_diff(a: float, b: float) -> float:
    """:func:`setbased.mobile.angles.angle_diff`."""
    return remainder(a - b, _TWO_PI)


@_jit
def _clip(value: float, limit: float) -> float:
    """``setbased.platforms.vessel._clip``."""
    return limit if value > limit else -limit if value < -limit else value


# --- setbased.core.tangent_cone -------------------------------------------------------------


@_jit
def in_tangent_cone(sigma: float, sigma_dot: float, sigma_min: float, sigma_max: float) -> bool:
    """:func:`setbased.core.tangent_cone.in_tangent_cone` (Algorithm 1)."""
    if sigma_min < sigma < sigma_max:
        return True
    return (sigma <= sigma_min and sigma_dot >= 0.0) or (sigma >= sigma_max and sigma_dot <= 0.0)


# --- setbased.mobile.paths (polyline, a straight path is one segment; sine) -------------------


@_jit
def _segment(seg_s: np.ndarray, n_seg: int, theta: float) -> int:
    """``PolylinePath._segment`` (``searchsorted(side="right") - 1``, clamped)."""
    i = 0
    for k in range(n_seg + 1):
        if seg_s[k] <= theta:
            i = k + 1
    i -= 1
    if i < 0:
        i = 0
    if i > n_seg - 1:
        i = n_seg - 1
    return i


@_jit
def point_xy(
    wp: np.ndarray, seg_s: np.ndarray, dirs: np.ndarray, n_seg: int, theta: float
) -> tuple[float, float]:
    """``PolylinePath.point_xy`` (``StraightPath.point_xy`` with ``s = 0``); with
    ``n_seg = 0`` ``SinePath.point_xy``, its parameters ``(A_x, A_y, w_x, w_y, x0, y0, a,
    b)`` in ``wp[:4]``."""
    if n_seg == 0:
        ax, ay, wx, wy = wp[0, 0], wp[0, 1], wp[1, 0], wp[1, 1]
        x0, y0, a, b = wp[2, 0], wp[2, 1], wp[3, 0], wp[3, 1]
        return ax * math.sin(wx * theta) + x0 + a * theta, ay * math.sin(
            wy * theta
        ) + y0 + b * theta
    i = _segment(seg_s, n_seg, theta)
    ds = theta - seg_s[i]
    return wp[i, 0] + dirs[i, 0] * ds, wp[i, 1] + dirs[i, 1] * ds


@_jit
def derivative_xy(
    wp: np.ndarray, seg_s: np.ndarray, dirs: np.ndarray, n_seg: int, theta: float
) -> tuple[float, float]:
    """``PolylinePath.derivative_xy``, or ``SinePath.derivative_xy`` (``n_seg = 0``)."""
    if n_seg == 0:
        ax, ay, wx, wy = wp[0, 0], wp[0, 1], wp[1, 0], wp[1, 1]
        a, b = wp[3, 0], wp[3, 1]
        return ax * wx * math.cos(wx * theta) + a, ay * wy * math.cos(wy * theta) + b
    i = _segment(seg_s, n_seg, theta)
    return dirs[i, 0], dirs[i, 1]


@_jit
def update_theta(
    wp: np.ndarray,
    seg_s: np.ndarray,
    dirs: np.ndarray,
    n_seg: int,
    theta_start: float,
    theta: float,
    x: float,
    y: float,
) -> float:
    """:meth:`setbased.mobile.paths.Path.update_theta` (two Gauss-Newton iterations)."""
    for _ in range(2):
        xp, yp = point_xy(wp, seg_s, dirs, n_seg, theta)
        dx, dy = derivative_xy(wp, seg_s, dirs, n_seg, theta)
        step = (dx * (x - xp) + dy * (y - yp)) / (dx * dx + dy * dy)
        t = theta + step
        theta = t if t > theta_start else theta_start  # max(theta_start, t)
    return theta


@_jit
def cross_track_xy(
    wp: np.ndarray,
    seg_s: np.ndarray,
    dirs: np.ndarray,
    n_seg: int,
    theta: float,
    x: float,
    y: float,
) -> tuple[float, float]:
    """:meth:`setbased.mobile.paths.Path.cross_track_xy`: ``(gamma_p, y_e)``."""
    xp, yp = point_xy(wp, seg_s, dirs, n_seg, theta)
    dx, dy = derivative_xy(wp, seg_s, dirs, n_seg, theta)
    norm = hypot(dx, dy)
    return math.atan2(dy, dx), (-dy * (x - xp) + dx * (y - yp)) / norm


# --- setbased.mobile.los --------------------------------------------------------------------


@_jit
def los_heading(
    gamma_p: float, cross_track: float, lookahead: float, sway: float, surge_des: float
) -> float:
    """:func:`setbased.mobile.los.los_heading`, eq. (28), with ``side_slip``."""
    return wrap_to_pi(gamma_p - math.atan(cross_track / lookahead) - math.atan2(sway, surge_des))


# --- setbased.mobile.avoidance and records --------------------------------------------------


@_jit
def obstacle_geometry(x: float, y: float, o: np.ndarray, rs: float, geo: np.ndarray) -> None:
    """:func:`setbased.mobile.avoidance.obstacle_geometry`, eqs. (31)-(35), into ``geo``:
    ``(distance, phi, U_o, course, V_o, e)``. ``U_o`` (31) and ``beta_o`` (33) depend on the
    obstacle's constant velocity only: computed once per run (:func:`obstacle_motion`)."""
    dx, dy = x - o[O_X], y - o[O_Y]
    dist = hypot(dx, dy)
    phi = math.atan2(dy, dx)
    vx, vy = o[O_VX], o[O_VY]
    v_o = (vx * dx + vy * dy) / dist if dist > 0.0 else 0.0
    geo[0] = dist
    geo[1] = phi
    geo[2] = o[O_UO]
    geo[3] = o[O_COURSE]
    geo[4] = v_o
    geo[5] = rs - dist


@_jit
def obstacle_motion(o: np.ndarray) -> None:
    """``U_o`` (31) and ``beta_o`` (33) of :func:`obstacle_geometry`, into ``o``."""
    vx, vy = o[O_VX], o[O_VY]
    u_o = hypot(vx, vy)
    o[O_UO] = u_o
    o[O_COURSE] = math.atan2(vy, vx) if u_o > 0.0 else 0.0


@_jit
def k_term(speed: float, v_o: float, e: float, lookahead: float) -> float:
    """:func:`setbased.mobile.avoidance.k_term`, eqs. (36)-(40) (``a > 0`` guaranteed by the
    caller, :func:`k_term_saturated`)."""
    if v_o == 0.0:
        return 0.0
    a = speed * speed - v_o * v_o
    v2 = v_o * v_o
    b = -2.0 * v2 * e
    c = -v2 * (lookahead * lookahead + e * e)
    root = math.sqrt(b * b - 4.0 * a * c)
    return (-b + math.copysign(root, v_o)) / (2.0 * a)


@_jit
def k_term_saturated(speed: float, v_o: float, e: float, lookahead: float) -> tuple[float, bool]:
    """:func:`setbased.mobile.avoidance.k_term_saturated`."""
    limit = _INFEASIBLE_RATIO * speed
    if abs(v_o) < limit:
        return k_term(speed, v_o, e, lookahead), True
    return k_term(speed, math.copysign(limit, v_o), e, lookahead), False


@_jit
def avoidance_heading(
    phi: float, e: float, k: float, lam: int, lookahead: float, beta: float
) -> float:
    """:func:`setbased.mobile.avoidance.avoidance_heading`, eq. (30)."""
    psi = phi + lam * (_HALF_PI - math.atan((e + k) / lookahead)) - beta
    return remainder(psi, _TWO_PI)


@_jit
def oa_heading(
    geo: np.ndarray, e: float, lam: int, speed: float, beta: float, lookahead: float
) -> tuple[float, float, bool]:
    """:func:`setbased.mobile.records.oa_heading` (``e`` given: the hold-distance geometry
    differs from ``geo`` only in ``e``)."""
    k, feasible = k_term_saturated(speed, geo[4], e, lookahead)
    return avoidance_heading(geo[1], e, k, lam, lookahead, beta), k, feasible


# --- setbased.mobile.colregs ----------------------------------------------------------------


@_jit
def contact_angle(x: float, y: float, ox: float, oy: float, vx: float, vy: float) -> float:
    """:func:`setbased.mobile.colregs.contact_angle`."""
    phi = math.atan2(y - oy, x - ox)
    return wrap_to_pi(phi - math.atan2(vy, vx))


@_jit
def classify_omega(omega: float) -> int:
    """:func:`setbased.mobile.colregs.classify_omega`."""
    if abs(omega) > _STERN_SECTOR:
        return OVERTAKING
    if omega >= _HEAD_ON_HALF_ANGLE:
        return CROSSING_FROM_LEFT
    if omega <= -_HEAD_ON_HALF_ANGLE:
        return CROSSING_FROM_RIGHT
    return HEAD_ON


@_jit
def classify_bearing(
    x: float, y: float, psi: float, speed: float, ox: float, oy: float, vx: float, vy: float
) -> int:
    """:func:`setbased.mobile.colregs.classify_bearing`."""
    beta = angle_diff(math.atan2(oy - y, ox - x), psi)
    alpha = contact_angle(x, y, ox, oy, vx, vy)
    beta360, alpha360 = wrap_to_2pi(beta) * _RAD2DEG, wrap_to_2pi(alpha) * _RAD2DEG
    beta180, alpha180 = beta * _RAD2DEG, alpha * _RAD2DEG
    u_o = hypot(vx, vy)
    if 112.5 < beta360 < 247.5 and abs(alpha180) < 45.0 and speed < u_o:
        return OVERTAKEN
    if 112.5 < alpha360 < 247.5 and abs(beta180) < 45.0 and speed > u_o:
        return OVERTAKING
    if abs(beta180) < 13.0 and abs(alpha180) < 13.0:
        return HEAD_ON
    if 0.0 < beta180 < 112.5 and -112.5 < alpha180 < 10.0:
        return CROSSING_FROM_RIGHT
    if 0.0 < alpha180 < 112.5 and -112.5 < beta180 < 10.0:
        return CROSSING_FROM_LEFT
    return NO_CONFLICT


@_jit
def classify(
    classifier: int,
    x: float,
    y: float,
    psi: float,
    speed: float,
    ox: float,
    oy: float,
    vx: float,
    vy: float,
) -> int:
    """:func:`setbased.mobile.colregs.classify` (0: ``"omega"``, 1: ``"bearing"``)."""
    if vx == 0.0 and vy == 0.0:
        return STATIONARY
    if classifier == 0:
        return classify_omega(contact_angle(x, y, ox, oy, vx, vy))
    return classify_bearing(x, y, psi, speed, ox, oy, vx, vy)


@_jit
def less_sharp_lambda(psi: float, psi_cw: float, psi_ccw: float) -> int:
    """:func:`setbased.mobile.colregs.less_sharp_lambda`."""
    cw = abs(angle_diff(psi, psi_cw))
    ccw = abs(angle_diff(psi, psi_ccw))
    return 1 if cw < ccw else -1


@_jit
def colregs_lambda(situation: int, psi: float, psi_cw: float, psi_ccw: float) -> int:
    """:func:`setbased.mobile.colregs.colregs_lambda`."""
    if situation in (HEAD_ON, CROSSING_FROM_RIGHT, CROSSING_FROM_LEFT):
        return -1
    return less_sharp_lambda(psi, psi_cw, psi_ccw)


# --- setbased.mobile.algorithms (Algorithm 4 with single_rule = "colregs") and cost ---------


@_jit
def _evaluate(
    x: float,
    y: float,
    psi_pf: float,
    speed: float,
    beta: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    rates: np.ndarray,
    engaged: np.ndarray,
) -> bool:
    """``setbased.mobile.algorithms._evaluate``: geometry, PF rates, engaged flags, verdict."""
    ok = True
    for i in range(n):
        o = obs[i]
        g = geos[i]
        obstacle_geometry(x, y, o, o[O_RS], g)
        rate = speed * math.cos(g[1] - psi_pf - beta) - g[4]  # eq. (42), PF
        sigma = g[0]
        e = sigma <= o[O_RM]
        rates[i] = rate
        engaged[i] = e
        if e and ok:
            ok = in_tangent_cone(sigma, rate, o[O_RM], _INF)  # Algorithm 1
    return ok


@_jit
def _colregs_choice(
    classifier: int,
    x: float,
    y: float,
    psi: float,
    speed: float,
    beta: float,
    o: np.ndarray,
    g: np.ndarray,
    lookahead: float,
) -> tuple[int, int]:
    """``setbased.mobile.algorithms._colregs_choice``: ``(lambda, situation)``."""
    situation = classify(classifier, x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])
    psi_cw = oa_heading(g, g[5], 1, speed, beta, lookahead)[0]
    psi_ccw = oa_heading(g, g[5], -1, speed, beta, lookahead)[0]
    return colregs_lambda(situation, psi, psi_cw, psi_ccw), situation


@_jit
def minimize_cost(
    psi: float,
    speed: float,
    beta: float,
    geos: np.ndarray,
    engaged: np.ndarray,
    n: int,
    k1: float,
    k2: float,
    lookahead: float,
) -> tuple[int, int]:
    """:func:`setbased.mobile.cost.minimize_cost` with two or more engaged obstacles
    (Algorithm 5 lines 12-16; one engaged obstacle never reaches it with
    ``single_rule = "colregs"``)."""
    best_cost = _INF
    best_j = -1
    best_lam = -1
    for j in range(n):
        if not engaged[j]:
            continue
        if best_j < 0:
            best_j = j
        for lam in (-1, 1):
            psi_j = oa_heading(geos[j], geos[j, 5], lam, speed, beta, lookahead)[0]
            total = 0.0
            for i in range(n):
                if engaged[i] and i != j:
                    total += speed * math.cos(geos[i, 1] - psi_j - beta) - geos[i, 4]
            cost = k1 * abs(angle_diff(psi, psi_j)) - k2 * total
            if cost < best_cost:
                best_cost, best_j, best_lam = cost, j, lam
    return best_j, best_lam


@_jit
def algorithm4(
    x: float,
    y: float,
    psi: float,
    psi_pf: float,
    speed: float,
    beta: float,
    obs: np.ndarray,
    n: int,
    mem: np.ndarray,
    classifier: int,
    k1: float,
    k2: float,
    lookahead: float,
    geos: np.ndarray,
    rates: np.ndarray,
    engaged: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`setbased.mobile.algorithms.algorithm4` with ``single_rule = "colregs"``.

    ``mem``: ``(last_mode, lam, active, situation)`` of :class:`~setbased.mobile.GuidanceMemory`
    (read only); ``out``: ``(psi_des, mode, active, lam, situation, k, feasible)``, the new
    memory being ``(mode, lam, active, situation)``.
    """
    ok = _evaluate(x, y, psi_pf, speed, beta, obs, n, geos, rates, engaged)
    if ok:  # lines 15-17, _path_following
        out[0], out[1], out[2], out[3], out[4], out[5], out[6] = (
            psi_pf, PATH_FOLLOWING, -1, mem[1], mem[3], 0.0, 1.0
        )  # fmt: skip
        return
    count = 0
    first = -1
    for i in range(n):
        if engaged[i]:
            count += 1
            if first < 0:
                first = i
    lam, situation = int(mem[1]), int(mem[3])
    if count == 1:
        active = first
        if mem[0] == PATH_FOLLOWING or active != mem[2]:  # line 21-22
            lam, situation = _colregs_choice(
                classifier, x, y, psi, speed, beta, obs[active], geos[active], lookahead
            )
    else:
        active, lam_new = minimize_cost(psi, speed, beta, geos, engaged, n, k1, k2, lookahead)
        if mem[0] == PATH_FOLLOWING or active != mem[2]:  # line 21-22
            lam = lam_new
            o = obs[active]
            situation = classify(classifier, x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])
    g = geos[active]
    psi_oa, k, feasible = oa_heading(g, g[5], lam, speed, beta, lookahead)  # line 23, eq. (30)
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = (
        psi_oa, OBSTACLE_AVOIDANCE, active, lam, situation, k, 1.0 if feasible else 0.0
    )  # fmt: skip


# --- setbased.vessel.derived and setbased.vessel.rules (rules = "colregs") ------------------


@_jit
def min_mode_margin_m(
    speed: float, target_speed: float, lag: float, max_yaw: float, la: float
) -> float:
    """:func:`setbased.vessel.derived.min_mode_margin_m`."""
    closing = speed + target_speed
    t_turn = lag + 0.5 * math.pi / max_yaw
    return closing * t_turn + la


@_jit
def encounter_type(
    x: float, y: float, psi: float, speed: float, ox: float, oy: float, vx: float, vy: float
) -> int:
    """:func:`setbased.vessel.rules.encounter_type`."""
    if vx == 0.0 and vy == 0.0:
        return STATIONARY
    sit = classify_bearing(x, y, psi, speed, ox, oy, vx, vy)
    alpha = contact_angle(x, y, ox, oy, vx, vy)
    if sit == NO_CONFLICT:
        sit = classify_omega(alpha)
    if sit in (CROSSING_FROM_RIGHT, CROSSING_FROM_LEFT):  # rule 14(c): in doubt, head-on
        beta = angle_diff(math.atan2(oy - y, ox - x), psi)
        if abs(alpha) < _DOUBT_HEAD_ON_RAD and abs(beta) < _DOUBT_HEAD_ON_RAD:
            sit = HEAD_ON
    return sit


@_jit
def _rule_bound(s: int) -> bool:
    """``s in setbased.vessel.rules.RULE_BOUND``."""
    return s in (HEAD_ON, CROSSING_FROM_RIGHT, CROSSING_FROM_LEFT)


@_jit
def _starboard_turn(s: int) -> bool:
    """``s in setbased.vessel.rules.STARBOARD_TURN``."""
    return s == HEAD_ON


@_jit
def _stand_on(s: int) -> bool:
    """``s in setbased.vessel.rules.STAND_ON``."""
    return s in (CROSSING_FROM_LEFT, OVERTAKEN)


@_jit
def _rel_velocity(psi: float, speed: float, beta: float, o: np.ndarray) -> tuple[float, float]:
    """``setbased.vessel.rules._rel_velocity``."""
    return speed * math.cos(psi + beta) - o[O_VX], speed * math.sin(psi + beta) - o[O_VY]


@_jit
def _circling(x: float, y: float, psi: float, speed: float, beta: float, o: np.ndarray) -> float:
    """``setbased.vessel.rules._circling``."""
    wx, wy = _rel_velocity(psi, speed, beta, o)
    return float((x - o[O_X]) * wy - (y - o[O_Y]) * wx)


@_jit
def _opening(x: float, y: float, psi: float, speed: float, beta: float, o: np.ndarray) -> float:
    """``setbased.vessel.rules._opening``."""
    wx, wy = _rel_velocity(psi, speed, beta, o)
    return float((x - o[O_X]) * wx + (y - o[O_Y]) * wy)


@_jit
def _track_frame(x: float, y: float, o: np.ndarray) -> tuple[float, float]:
    """``setbased.vessel.rules._track_frame``: ahead along the target's course, starboard."""
    speed = hypot(o[O_VX], o[O_VY])
    if speed == 0.0:
        return 0.0, 0.0
    cx, cy = o[O_VX] / speed, o[O_VY] / speed
    dx, dy = x - o[O_X], y - o[O_Y]
    return dx * cx + dy * cy, dy * cx - dx * cy


# encounter columns (setbased.vessel.rules.Encounter), per obstacle
E_ON = 0  # 1.0: an encounter is kept
E_SIT = 1
E_LAM = 2
E_TRACKED = 3
E_ACTION = 4
E_HEADING = 5
E_IN_ACTION = 6  # 1.0: acting in the last avoidance step
E_HOLD = 7  # stand-on: the heading kept until action (NaN: none)
E_ORDER = 8  # insertion order of the dict entry (hold_heading_rad: the first one counts)
E_APPARENT = 9  # 1.0: apparent_done (give-way turned APPARENT_TURN_RAD)
E_ASTERN = 10  # 1.0: astern_starboard (give-way: has been astern on its starboard side)
E_BOW = 11  # 1.0: kept off its track before engagement (rules item 26; also with E_ON 0)
E_MET = 12  # 1.0: has been in an encounter (item 26 is for the first approach; also E_ON 0)
N_E = 13

# ColregsGuidance memory (rmem)
R_MODE = 0
R_ACTIVE = 1
R_DWELL = 2
R_ACTIVE_S = 3
R_ORDER = 4  # the next E_ORDER
R_ESCAPING = 5  # 1.0: the last avoidance step took the escape heading (item 14)
N_R = 6


@_jit
def _ground_ne(psi: float, wu: float, wv: float, cn: float, ce: float) -> tuple[float, float]:
    """``setbased.vessel.rules._ground_ne``: the own velocity over ground at ``psi``."""
    c, s = math.cos(psi), math.sin(psi)
    return wu * c - wv * s + cn, wu * s + wv * c + ce


@_jit
def _miss_distance(
    x: float, y: float, psi: float, wu: float, wv: float, cn: float, ce: float, o: np.ndarray
) -> float:
    """``setbased.vessel.rules._miss_distance``: the straight-line closest approach at
    ``psi`` (water-relative surge and sway ``wu``, ``wv``, current ``cn``, ``ce``)."""
    return abs(_signed_miss(x, y, psi, wu, wv, cn, ce, o))


@_jit
def _signed_miss(
    x: float, y: float, psi: float, wu: float, wv: float, cn: float, ce: float, o: np.ndarray
) -> float:
    """``setbased.vessel.rules._signed_miss``: positive if ``o`` passes to starboard."""
    vn, ve = _ground_ne(psi, wu, wv, cn, ce)
    wx, wy = vn - o[O_VX], ve - o[O_VY]
    rx, ry = x - o[O_X], y - o[O_Y]
    w2 = wx * wx + wy * wy
    cross = rx * wy - ry * wx
    if rx * wx + ry * wy >= 0.0 or w2 == 0.0:
        return float(math.copysign(hypot(rx, ry), cross))
    return float(cross / math.sqrt(w2))


@_jit
def _evasion_port(
    x: float,
    y: float,
    psi: float,
    wu: float,
    wv: float,
    cn: float,
    ce: float,
    o: np.ndarray,
    ref: float,
) -> tuple[float, bool]:
    """``ColregsGuidance._evasion_heading`` with ``side = -1`` (rules item 24): the heading
    nearest ``psi``, not starboard of ``ref``, whose closest approach is ``(1 + m_e) R_s``."""
    keep = (1.0 + _EVASION_MARGIN_FRACTION) * o[O_RS]
    m = round(_TWO_PI / _EVASION_STEP_RAD)
    best_turn, best_miss, best_psi = _INF, -_INF, psi
    for k in range(m):
        step = (k + 1) // 2 * (1 if k % 2 else -1)  # 0, +1, -1, +2, ... grid steps
        cand = remainder(
            psi + step * _EVASION_STEP_RAD - (_REVERSAL_MARGIN_RAD if 2 * step == m else 0.0),
            _TWO_PI,
        )
        if -angle_diff(cand, ref) < 0.0:
            continue
        miss = _miss_distance(x, y, cand, wu, wv, cn, ce, o)
        if miss >= keep:
            return cand, True
        if miss > best_miss or (miss == best_miss and abs(step) < best_turn):
            best_turn, best_miss, best_psi = abs(step), miss, cand
    return best_psi, False


@_jit
def _not_alone(
    i: int,
    x: float,
    y: float,
    psi: float,
    speed: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    enc: np.ndarray,
    wu: float,
    wv: float,
    cn: float,
    ce: float,
) -> bool:
    """``ColregsGuidance._not_alone``: an obstacle other than ``i`` within three of its own
    ``R_m`` that is still, or a rule-bound ship the port evasion heading for ``i`` is no turn
    for or does not pass clear (rules items 24 and 25)."""
    cand = _NAN
    for k in range(n):
        o = obs[k]
        if k == i or geos[k, 0] > _ALONE_RANGE_FACTOR * o[O_RM]:
            continue
        if o[O_VX] == 0.0 and o[O_VY] == 0.0:
            return True
        if enc[k, E_ON] != 0.0:
            sit = int(enc[k, E_SIT])
        else:
            sit = encounter_type(x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])
        if not _rule_bound(sit):
            continue
        if cand != cand:
            cand = _evasion_port(x, y, psi, wu, wv, cn, ce, obs[i], psi)[0]
        if abs(angle_diff(cand, psi)) < 0.5 * _EVASION_STEP_RAD:
            return True  # no turn yet: every such ship counts
        now = _signed_miss(x, y, psi, wu, wv, cn, ce, o)
        then = _signed_miss(x, y, cand, wu, wv, cn, ce, o)
        if (
            abs(then) < (1.0 + _EVASION_MARGIN_FRACTION) * o[O_RS]
            or abs(then) < abs(now)
            or (sit != CROSSING_FROM_LEFT and now < 0.0 < then)
        ):
            return True  # not clear of it, closer, or head-on/give-way from port to starboard
    return False


@_jit
def _update_encounters(
    x: float,
    y: float,
    psi: float,
    speed: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    beta: float,
    psi_pf: float,
    enc: np.ndarray,
    rmem: np.ndarray,
    turning: int,
    lag: float,
    max_yaw: float,
    la: float,
    act_speed: float,
    wspeed: float,
    wbeta: float,
    pobs: np.ndarray,
    wu: float,
    wv: float,
    cn: float,
    ce: float,
) -> None:
    """``ColregsGuidance._update_encounters`` (``wspeed``, ``wbeta``, ``pobs``: the relative
    motion of item 16, :func:`setbased.vessel.rules._relative_motion`; ``wu``, ``wv``, ``cn``,
    ``ce``: the water-relative surge and sway and the current, for item 25)."""
    for i in range(n):
        o = obs[i]
        g = geos[i]
        if enc[i, E_ON] == 0.0:
            if g[0] <= o[O_RM]:
                sit = encounter_type(x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])
                if _rule_bound(sit):
                    lam = -1
                    if sit == CROSSING_FROM_RIGHT and g[2] >= _TRACK_SPEED_FRACTION * speed:
                        ahead, starboard = _track_frame(x, y, o)
                        if (
                            ahead > 0.0
                            and starboard > 0.0
                            and not _not_alone(
                                i, x, y, psi, speed, obs, n, geos, enc, wu, wv, cn, ce
                            )
                        ):
                            lam = 1  # rules item 24: across its bow, alone
                else:
                    cw = oa_heading(g, g[5], 1, speed, beta, la)[0]
                    ccw = oa_heading(g, g[5], -1, speed, beta, la)[0]
                    lam = less_sharp_lambda(psi, cw, ccw)
                act = o[O_RM]
                if _stand_on(sit) and turning == 1:
                    own = act_speed if act_speed > 0.0 else speed
                    margin = min_mode_margin_m(own, g[2], lag, max_yaw, la)
                    cand = o[O_RS] + margin
                    act = cand if cand < act else act  # min(act, ...)
                enc[i, E_ON] = 1.0
                enc[i, E_SIT] = sit
                enc[i, E_LAM] = lam
                enc[i, E_TRACKED] = g[0] if g[0] > o[O_RS] else o[O_RS]  # max(R_s, sigma)
                enc[i, E_ACTION] = act
                enc[i, E_HEADING] = _NAN
                enc[i, E_IN_ACTION] = 0.0
                enc[i, E_HOLD] = _NAN
                enc[i, E_APPARENT] = 0.0
                enc[i, E_ASTERN] = 0.0
                enc[i, E_ORDER] = rmem[R_ORDER]
                enc[i, E_MET] = 1.0
                rmem[R_ORDER] += 1.0
                if _stand_on(sit) and rmem[R_MODE] == PATH_FOLLOWING:
                    enc[i, E_HOLD] = psi  # rule 17: keep course until action
            continue
        t = enc[i, E_TRACKED]
        t = g[0] if g[0] < t else t  # min(tracked, sigma)
        enc[i, E_TRACKED] = t if t > o[O_RS] else o[O_RS]  # max(R_s, ...)
        if enc[i, E_SIT] == CROSSING_FROM_RIGHT and enc[i, E_LAM] < 0 and enc[i, E_ASTERN] == 0.0:
            ahead, starboard = _track_frame(x, y, o)
            if ahead < 0.0 and starboard > 0.0:
                enc[i, E_ASTERN] = 1.0  # rules item 22
        if (
            g[0] > o[O_RM]
            and _opening(x, y, psi, wspeed, wbeta, pobs[i]) >= 0.0
            and (
                g[0] > _FORGET_RANGE_FACTOR * o[O_RM]
                or _opening(x, y, psi_pf, wspeed, wbeta, pobs[i]) >= 0.0
            )
        ):
            enc[i, E_ON] = 0.0  # CPA passed and clear, also once back on the path


@_jit
def _before_the_bow(
    x: float,
    y: float,
    psi: float,
    speed: float,
    psi_pf: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    enc: np.ndarray,
    wu: float,
    wv: float,
    cn: float,
    ce: float,
    lead_s: float,
    max_yaw: float,
) -> float:
    """``setbased.vessel.rules._before_the_bow`` (rules item 26; the latch in ``E_BOW``; no
    faster ship here)."""
    for i in range(n):
        o = obs[i]
        g = geos[i]
        latched = enc[i, E_BOW] != 0.0
        enc[i, E_BOW] = 0.0
        if (
            enc[i, E_MET] != 0.0
            or g[2] <= 0.0
            or g[2] < _TRACK_SPEED_FRACTION * speed
            or g[0] > _ALONE_RANGE_FACTOR * o[O_RM]
        ):
            continue
        course = math.atan2(o[O_VY], o[O_VX])
        if angle_diff(psi_pf, course) <= 0.0:
            continue
        ahead, starboard = _track_frame(x, y, o)
        if ahead <= 0.0 or starboard >= 0.0:
            continue
        recip = remainder(course + math.pi, _TWO_PI)
        vn, ve = _ground_ne(psi_pf, wu, wv, cn, ce)
        lateral = (ve * o[O_VX] - vn * o[O_VY]) / g[2]
        if lateral <= 0.0:
            continue
        keep = (1.0 + _EVASION_MARGIN_FRACTION) * o[O_RS]
        t_cross = -starboard / lateral
        along = (vn * o[O_VX] + ve * o[O_VY]) / g[2] - g[2]
        if (
            abs(_signed_miss(x, y, psi_pf, wu, wv, cn, ce, o)) >= keep
            and not 0.0 < ahead + along * t_cross < o[O_RM]
        ):
            continue  # the path heading passes clear, crossing astern or beyond R_m ahead
        if not latched:
            if abs(_signed_miss(x, y, psi, wu, wv, cn, ce, o)) >= keep:
                continue
            to_engage = (g[0] - o[O_RM]) / (speed + g[2])
            if t_cross > max(to_engage, 0.0) + lead_s:
                continue
            vn, ve = _ground_ne(psi, wu, wv, cn, ce)
            now = (ve * o[O_VX] - vn * o[O_VY]) / g[2]
            if -starboard <= now * (lead_s + abs(angle_diff(recip, psi)) / max_yaw):
                continue  # too late: the turn would carry the own ship across anyway
        enc[i, E_BOW] = 1.0
        psi_pf = recip
    return psi_pf


@_jit
def _pre_hold(
    x: float,
    y: float,
    psi: float,
    speed: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    enc: np.ndarray,
    turning: int,
    lag: float,
) -> bool:
    """``ColregsGuidance._pre_hold``: a stand-on ship could engage within two lags, or is
    engaged, not yet acted on and its course not kept."""
    if turning != 1:
        return False
    lead_s = _PRE_HOLD_LAGS * lag
    for i in range(n):
        o = obs[i]
        if enc[i, E_ON] != 0.0:
            if (
                _stand_on(int(enc[i, E_SIT]))
                and enc[i, E_HEADING] != enc[i, E_HEADING]
                and enc[i, E_HOLD] != enc[i, E_HOLD]
                and geos[i, 0] <= o[O_RM]
            ):
                return True
            continue
        if o[O_VX] == 0.0 and o[O_VY] == 0.0:
            continue
        if geos[i, 0] - (speed + geos[i, 2]) * lead_s > o[O_RM]:
            continue
        if _stand_on(encounter_type(x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])):
            return True
    return False


@_jit
def _coming(
    x: float,
    y: float,
    psi: float,
    speed: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    enc: np.ndarray,
    turning: int,
    lag: float,
    coming: np.ndarray,
) -> None:
    """``ColregsGuidance._coming`` into ``coming``: moving ships not in an encounter that
    could engage within two lags and would be rule-bound now (rules item 23)."""
    lead_s = _PRE_HOLD_LAGS * lag
    for i in range(n):
        o = obs[i]
        coming[i] = (
            turning == 1
            and enc[i, E_ON] == 0.0
            and not (o[O_VX] == 0.0 and o[O_VY] == 0.0)
            and geos[i, 0] - (speed + geos[i, 2]) * lead_s <= o[O_RM]
            and _rule_bound(encounter_type(x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY]))
        )


@_jit
def _about_to_act(
    x: float,
    y: float,
    psi: float,
    speed: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    enc: np.ndarray,
    rates: np.ndarray,
    acting: np.ndarray,
) -> bool:
    """``ColregsGuidance._about_to_act`` (rules item 27; no faster ship here)."""
    for i in range(n):
        if acting[i] or rates[i] >= 0.0:
            continue
        o = obs[i]
        if enc[i, E_ON] != 0.0:
            radius = _acting_radius(enc, i, o[O_RS])
        elif _stand_on(encounter_type(x, y, psi, speed, o[O_X], o[O_Y], o[O_VX], o[O_VY])):
            continue
        else:
            radius = o[O_RM]
        if geos[i, 0] + rates[i] * _HANDOVER_S <= radius:
            return True
    return False


@_jit
def _acting_radius(enc: np.ndarray, i: int, safe_radius: float) -> float:
    """``setbased.vessel.rules._acting_radius``: ``R_act``, widened while in action."""
    if enc[i, E_IN_ACTION] != 0.0:
        return float(enc[i, E_ACTION] + _ACTION_BAND_FRACTION * (enc[i, E_ACTION] - safe_radius))
    return float(enc[i, E_ACTION])


@_jit
def _turn_time(
    turn: float, turning: int, lag: float, max_yaw: float, cap: float, unknown: float
) -> float:  # pragma: no cover - compiled
    """``ColregsGuidance._turn_time``: lag plus the turn at the largest yaw rate, at most
    ``cap`` (``min(cap, ...)``); ``unknown`` without a turning ability."""
    if turning != 1:
        return unknown
    t = lag + abs(turn) / max_yaw
    return t if t < cap else cap


@_jit
def _safe_turn_back(
    g: np.ndarray,
    safe_radius: float,
    psi: float,
    psi_pf: float,
    speed: float,
    beta: float,
    turning: int,
    lag: float,
    max_yaw: float,
) -> bool:
    """``ColregsGuidance._safe_turn_back``: turning from ``psi`` to ``psi_pf`` keeps R_s."""
    turn = angle_diff(psi_pf, psi)
    inward = angle_diff(g[1] + math.pi - beta, psi)
    if inward * turn > 0.0 and abs(inward) < abs(turn):
        least = -speed - g[4]
    else:
        now = speed * math.cos(g[1] - psi - beta) - g[4]
        then = speed * math.cos(g[1] - psi_pf - beta) - g[4]
        least = then if then < now else now  # min(now, then)
    if least >= 0.0:
        return True
    t_turn = _turn_time(turn, turning, lag, max_yaw, math.inf, _DEFAULT_HORIZON_S)
    return bool(g[0] + least * t_turn >= safe_radius)


@_jit
def _predicted_range(
    g: np.ndarray,
    psi: float,
    turn: float,
    rate: float,
    speed: float,
    beta: float,
    t_turn: float,
    horizon: float,
) -> float:
    """``setbased.vessel.rules._predicted_range``: the range at the end of the horizon."""
    inward = angle_diff(g[1] + math.pi - beta, psi)
    if inward * turn > 0.0 and abs(inward) < abs(turn):
        least = -speed - g[4]
    else:
        now = speed * math.cos(g[1] - psi - beta) - g[4]
        least = rate if rate < now else now  # min(now, rate)
    return float(g[0] + least * t_turn + rate * (horizon - t_turn))


@_jit
def _depth_on_turn(
    g: np.ndarray,
    psi: float,
    psi_to: float,
    turn: float,
    t_turn: float,
    speed: float,
    beta: float,
    safe_radius: float,
) -> float:
    """``setbased.vessel.rules._depth_on_turn`` (``g``: the obstacle's geometry row)."""
    rate = speed * math.cos(g[1] - psi_to - beta) - g[4]
    ahead = _predicted_range(g, psi, turn, rate, speed, beta, t_turn, t_turn)
    return safe_radius - ahead if ahead < safe_radius else 0.0


@_jit
def _escape_clearance(
    x: float,
    y: float,
    psi: float,
    cand: float,
    speed: float,
    beta: float,
    o: np.ndarray,
    lag: float,
    yaw: float,
) -> float:
    """``setbased.vessel.rules._escape_clearance``: the least range to ``o`` along the turn
    to ``cand`` and the straight line after it."""
    dt = _ESCAPE_DT_S
    h = psi
    rx, ry = x - o[O_X], y - o[O_Y]
    least2 = rx * rx + ry * ry
    n = math.ceil((lag + abs(angle_diff(cand, psi)) / yaw) / dt) if lag > 0.0 else 0
    for _ in range(n):
        r = angle_diff(cand, h) / lag
        r = -yaw if r < -yaw else yaw if r > yaw else r  # max(-yaw, min(yaw, r))
        h += r * dt
        rx += (speed * math.cos(h + beta) - o[O_VX]) * dt
        ry += (speed * math.sin(h + beta) - o[O_VY]) * dt
        d2 = rx * rx + ry * ry
        if d2 < least2:
            least2 = d2
    wx = speed * math.cos(cand + beta) - o[O_VX]
    wy = speed * math.sin(cand + beta) - o[O_VY]
    w2 = wx * wx + wy * wy
    closing = rx * wx + ry * wy
    if closing < 0.0 and w2 > 0.0:
        c = rx * wy - ry * wx
        d2 = c * c / w2  # the closest approach of the straight line
        if d2 < least2:
            least2 = d2
    return math.sqrt(least2)


@_jit
def _escape_heading(
    x: float,
    y: float,
    psi: float,
    speed: float,
    beta: float,
    obs: np.ndarray,
    n: int,
    geos: np.ndarray,
    engaged: np.ndarray,
    acting: np.ndarray,
    enc: np.ndarray,
    turning: int,
    lag: float,
    max_yaw: float,
    hold: int,
    la: float,
) -> tuple[float, int, float]:
    """``ColregsGuidance._escape_heading``: the heading, its conflicts and depth."""
    if turning == 1:
        lag_e, yaw = lag, max_yaw
    else:
        lag_e, yaw = 0.0, _INF
    m = round(_TWO_PI / _ESCAPE_STEP_RAD)
    have = False
    b_unsafe, b_depth, b_viol, b_step = 0, 0.0, 0, 0
    b_closer, b_closer_depth = 0, 0.0
    b_psi = psi
    for k in range(m):
        step = (k + 1) // 2 * (1 if k % 2 else -1)  # 0, +1, -1, +2, ... grid steps
        cand = remainder(
            psi + step * _ESCAPE_STEP_RAD - (_REVERSAL_MARGIN_RAD if 2 * step == m else 0.0),
            _TWO_PI,
        )  # the reversal a little short of pi (item 17)
        unsafe = 0
        depth = 0.0
        closer = 0
        closer_depth = 0.0
        for i in range(n):
            if not acting[i]:
                continue
            least = _escape_clearance(x, y, psi, cand, speed, beta, obs[i], lag_e, yaw)
            if least < obs[i, O_RS]:
                unsafe += 1
                depth += obs[i, O_RS] - least
            kept = obs[i, O_RS]  # ColregsGuidance._kept_radius: R_t or R_s, at most R_s + la
            if hold == 1 and int(enc[i, E_SIT]) != STATIONARY:
                kept = enc[i, E_TRACKED]
            cap = obs[i, O_RS] + la
            kept = cap if cap < kept else kept  # min(kept, R_s + Delta_oa)
            if least < kept:
                closer += 1
                closer_depth += kept - least
        violations = 0
        for i in range(n):
            if not engaged[i] or enc[i, E_ON] == 0.0 or not _rule_bound(int(enc[i, E_SIT])):
                continue
            rate = speed * math.cos(geos[i, 1] - cand - beta) - geos[i, 4]
            if step * enc[i, E_LAM] > 0.0 or (
                rate < 0.0 and enc[i, E_LAM] * _circling(x, y, cand, speed, beta, obs[i]) < 0.0
            ):
                violations += 1  # a turn to port (to starboard for lambda +1), or closing
                # against lambda
        a_step = abs(step)
        better = not have
        if have:  # rank = (unsafe, depth, violations, closer, closer_depth, |step|) < best
            if unsafe != b_unsafe:
                better = unsafe < b_unsafe
            elif depth != b_depth:
                better = depth < b_depth
            elif violations != b_viol:
                better = violations < b_viol
            elif closer != b_closer:
                better = closer < b_closer
            elif closer_depth != b_closer_depth:
                better = closer_depth < b_closer_depth
            else:
                better = a_step < b_step
        if better:
            have = True
            b_unsafe, b_depth, b_viol, b_step, b_psi = unsafe, depth, violations, a_step, cand
            b_closer, b_closer_depth = closer, closer_depth
    return b_psi, b_unsafe, b_depth


@_jit
def rules_step(
    x: float,
    y: float,
    psi: float,
    psi_pf: float,
    speed: float,
    beta: float,
    obs: np.ndarray,
    n: int,
    enc: np.ndarray,
    rmem: np.ndarray,
    ip: np.ndarray,
    fp: np.ndarray,
    geos: np.ndarray,
    rates: np.ndarray,
    engaged: np.ndarray,
    acting: np.ndarray,
    geo_j: np.ndarray,
    out: np.ndarray,
    water_u: float,
    water_v: float,
    moved: np.ndarray,
    moved_geos: np.ndarray,
    coming: np.ndarray,
) -> None:
    """:meth:`setbased.vessel.rules.ColregsGuidance.step`.

    ``rmem``: the memory (``R_*``); ``enc``: the encounters (``E_*`` columns);
    ``out`` as in :func:`algorithm4`; ``water_u``, ``water_v``: the water-relative surge and
    sway, ``moved``, ``moved_geos``: scratch for the obstacles relative to the water (item 16),
    ``coming``: scratch for the ships about to engage (item 23).
    """
    la = fp[F_LA_OA]
    turning, lag, max_yaw = ip[I_TURNING], fp[F_LAG], fp[F_MAX_YAW]
    k1, k2 = fp[F_K1], fp[F_K2]
    for i in range(n):
        o = obs[i]
        obstacle_geometry(x, y, o, o[O_RS], geos[i])
    cn, ce = fp[F_CUR_N], fp[F_CUR_E]
    drift = ip[I_SLIP] == 1 and (cn != 0.0 or ce != 0.0)  # drift_at_heading (item 18)
    if cn == 0.0 and ce == 0.0:  # _relative_motion: item 16
        wspeed, wbeta = speed, beta
        pobs, pgeos = obs, geos
    else:
        wspeed, wbeta = hypot(water_u, water_v), math.atan2(water_v, water_u)
        for i in range(n):
            moved[i, :] = obs[i]
            moved[i, O_VX] = obs[i, O_VX] - cn
            moved[i, O_VY] = obs[i, O_VY] - ce
            obstacle_geometry(x, y, moved[i], moved[i, O_RS], moved_geos[i])
        pobs, pgeos = moved, moved_geos
    _update_encounters(
        x,
        y,
        psi,
        speed,
        obs,
        n,
        geos,
        beta,
        psi_pf,
        enc,
        rmem,
        turning,
        lag,
        max_yaw,
        la,
        fp[F_ACT_SPEED],
        wspeed,
        wbeta,
        pobs,
        water_u,
        water_v,
        cn,
        ce,
    )
    if rmem[R_MODE] == PATH_FOLLOWING:
        first = -1.0
        psi_hold = psi_pf
        for i in range(n):  # the first in insertion order with a kept heading
            if (
                enc[i, E_ON] != 0.0
                and enc[i, E_HOLD] == enc[i, E_HOLD]
                and (first < 0.0 or enc[i, E_ORDER] < first)
            ):
                first = enc[i, E_ORDER]
                psi_hold = enc[i, E_HOLD]
        if first >= 0.0:
            psi_pf = psi_hold  # stand-on: keep course, not LOS (28)
        held = first >= 0.0
    else:
        held = False
    pre_hold = not held and _pre_hold(x, y, psi, speed, obs, n, geos, enc, turning, lag)
    if pre_hold and rmem[R_MODE] == PATH_FOLLOWING:
        psi_pf = psi  # a stand-on ship is about to engage: no turn under way (item 9)
    for i in range(n):  # no port turn back to the path while a crosser from port is kept
        ref = enc[i, E_HEADING]
        if (
            enc[i, E_ON] != 0.0
            and enc[i, E_SIT] == CROSSING_FROM_LEFT
            and ref == ref
            and angle_diff(psi_pf, ref) < 0.0
            and angle_diff(psi_pf, psi) < 0.0
        ):
            psi_pf = psi if angle_diff(psi, ref) < -0.5 * math.pi else ref
    for i in range(n):  # not back across its bow (rules item 25)
        if (
            enc[i, E_ON] != 0.0 and enc[i, E_SIT] == CROSSING_FROM_RIGHT and enc[i, E_LAM] > 0
        ):  # (no faster ship here: fast_unsupported)
            o = obs[i]
            ahead, starboard = _track_frame(x, y, o)
            course = math.atan2(o[O_VY], o[O_VX])
            if (
                ahead > 0.0
                and starboard >= (1.0 + _EVASION_MARGIN_FRACTION) * o[O_RS]
                and angle_diff(psi_pf, course) < 0.0
            ):
                psi_pf = remainder(course + math.pi, _TWO_PI)
    if turning == 1 and not held and not pre_hold:  # rules item 26
        psi_pf = _before_the_bow(
            x,
            y,
            psi,
            speed,
            psi_pf,
            obs,
            n,
            geos,
            enc,
            water_u,
            water_v,
            cn,
            ce,
            _PRE_HOLD_LAGS * lag,
            max_yaw,
        )
    n_acting = 0
    for i in range(n):
        g = geos[i]
        # eq. (42) under PF, relative to the water (item 16)
        rates[i] = wspeed * math.cos(pgeos[i, 1] - psi_pf - wbeta) - pgeos[i, 4]
        engaged[i] = g[0] <= obs[i, O_RM]
        acting[i] = (
            enc[i, E_ON] != 0.0
            and g[0] <= _acting_radius(enc, i, obs[i, O_RS])
            and not (pre_hold and g[0] > enc[i, E_ACTION])
        )  # the hysteresis band yields to a stand-on duty
        if acting[i]:
            n_acting += 1
    ok = True
    for i in range(n):
        if acting[i] and not in_tangent_cone(geos[i, 0], rates[i], enc[i, E_ACTION], _INF):
            ok = False
            break  # Algorithm 1 on sigma_a with C = [R_act, inf)
    if rmem[0] == OBSTACLE_AVOIDANCE:
        rmem[2] += fp[F_DT]
        if ok and n_acting > 0 and rmem[2] < fp[F_MIN_DWELL]:
            ok = False  # minimum dwell in avoidance (no chattering)
        if ok:
            for i in range(n):
                if acting[i] and (
                    rates[i] < _EXIT_RATE_FRACTION * speed
                    or not _safe_turn_back(
                        pgeos[i], obs[i, O_RS], psi, psi_pf, wspeed, wbeta, turning, lag, max_yaw
                    )
                ):
                    ok = False  # hysteresis, and the turn back to psi_pf keeps R_s
                    break
        if ok and pre_hold:  # item 15: path following will keep the present heading
            for i in range(n):
                g = pgeos[i]
                if acting[i] and (
                    wspeed * math.cos(g[1] - psi - wbeta) - g[4] < _EXIT_RATE_FRACTION * speed
                ):
                    ok = False
                    break
        if ok:
            for i in range(n):
                if (
                    acting[i]
                    and enc[i, E_SIT] == CROSSING_FROM_RIGHT
                    and enc[i, E_APPARENT] == 0.0
                    and enc[i, E_HEADING] == enc[i, E_HEADING]
                ):
                    ok = False  # the give-way turn is not yet apparent (rule 16)
                    break
        if ok and _about_to_act(x, y, psi, speed, obs, n, geos, enc, rates, acting):
            ok = False  # item 27: a hand-over, not a step back on the path between
    if ok or n_acting == 0:
        rmem[0], rmem[1], rmem[2] = PATH_FOLLOWING, -1.0, 0.0
        rmem[R_ESCAPING] = 0.0
        for i in range(n):
            enc[i, E_IN_ACTION] = 0.0
        out[0], out[1], out[2], out[3], out[4], out[5], out[6] = (
            psi if pre_hold else psi_pf, PATH_FOLLOWING, -1, -1, NO_CONFLICT, 0.0, 1.0
        )  # fmt: skip
        return
    if rmem[0] == PATH_FOLLOWING:
        rmem[2] = 0.0
    if turning == 1:
        horizon = lag + 0.5 * math.pi / max_yaw + la / (1e-6 if speed < 1e-6 else speed)
    else:
        horizon = _DEFAULT_HORIZON_S
    incumbent = -1
    if rmem[R_ACTIVE] >= 0.0 and acting[int(rmem[R_ACTIVE])]:
        incumbent = int(rmem[R_ACTIVE])
    margin = _SWITCH_COST_FRACTION * k2 * speed
    _coming(x, y, psi, speed, obs, n, geos, enc, turning, lag, coming)
    have = False
    b_unsafe, b_depth, b_viol, b_tier, b_cost = 0, 0.0, 0, 0, 0.0
    b_j, b_psi, b_k, b_feas, b_lam = -1, 0.0, 0.0, True, -1
    for cand in range(2 * n):  # (obstacle, side): the kept or less sharp lambda, the other
        j, other_side = cand // 2, cand % 2 == 1
        if not acting[j]:
            continue
        # self._geometry(j, ...): the tracked radius for a moving target with hold-distance
        sit_j = int(enc[j, E_SIT])
        if other_side and _rule_bound(sit_j):
            continue  # ColregsGuidance._candidates: a rule-bound target has one side
        r_s = obs[j, O_RS]
        if ip[I_HOLD] == 1 and sit_j != STATIONARY:
            r_s = enc[j, E_TRACKED]
        # obstacle_geometry(x, y, o with R_s = r_s): geos[j] but for e = r_s - sigma (35)
        geo_j[:] = geos[j]
        geo_j[5] = r_s - geos[j, 0]
        if not _rule_bound(sit_j) and j != rmem[1]:
            cw = oa_heading(geo_j, geo_j[5], 1, speed, beta, la)[0]
            ccw = oa_heading(geo_j, geo_j[5], -1, speed, beta, la)[0]
            lam_j = less_sharp_lambda(psi, cw, ccw)
        else:
            lam_j = int(enc[j, E_LAM])
        if other_side:  # rules item 19
            lam_j = -lam_j
        psi_j, k_j, feas = oa_heading(geo_j, geo_j[5], lam_j, speed, beta, la)
        if drift:  # item 18: eq. (30) at its own heading's U and beta
            u_j, v_j = _ground_body_velocity(psi_j, water_u, water_v, cn, ce)
            psi_j, k_j, feas = oa_heading(
                geo_j, geo_j[5], lam_j, hypot(u_j, v_j), math.atan2(v_j, u_j), la
            )
        if sit_j == CROSSING_FROM_RIGHT and enc[j, E_LAM] > 0.0:
            # rules item 24: across its bow, the evasion heading to port, not eq. (30)
            ref = enc[j, E_HEADING]
            psi_j, feas = _evasion_port(
                x, y, psi, water_u, water_v, cn, ce, obs[j], psi if ref != ref else ref
            )
            k_j = 0.0
        if _stand_on(sit_j):
            ref = enc[j, E_HEADING]
            ref = psi if ref != ref else ref
            if angle_diff(psi_j, ref) < 0.0 and angle_diff(psi_j, psi) < 0.0:
                # never turn to port as the stand-on ship (past ref + 180 by starboard: kept)
                psi_j = psi if angle_diff(psi, ref) < -0.5 * math.pi else ref
        elif sit_j == CROSSING_FROM_RIGHT and enc[j, E_APPARENT] == 0.0:
            ref = enc[j, E_HEADING]
            ref = psi if ref != ref else ref
            way = -enc[j, E_LAM]  # 1.0: to starboard; to port across its bow (item 24)
            if way * angle_diff(psi, ref) >= _APPARENT_TURN_RAD:
                enc[j, E_APPARENT] = 1.0
            elif way * angle_diff(psi_j, ref) < _APPARENT_TURN_RAD + _APPARENT_MARGIN_RAD:
                # rule 16: apparent action
                psi_j = remainder(ref + way * (_APPARENT_TURN_RAD + _APPARENT_MARGIN_RAD), _TWO_PI)
        if enc[j, E_ASTERN] != 0.0:  # rules item 22: passed astern, not round ahead
            course = math.atan2(obs[j, O_VY], obs[j, O_VX])
            ahead, starboard = _track_frame(x, y, obs[j])
            if (
                starboard > 0.0
                and 0.0 <= ahead < obs[j, O_RM]
                and angle_diff(psi_j, course) < 0.0
                and wspeed * math.cos(pgeos[j, 1] - course - wbeta) >= pgeos[j, 4]
            ):
                psi_j = course  # abeam or ahead of it, and its course opens the range
        if _starboard_turn(sit_j) and angle_diff(psi_j, psi) < -(math.pi - _STARBOARD_WINDOW_RAD):
            # rules item 20: nearly behind, the starboard way round
            psi_j = remainder(psi + math.pi - _REVERSAL_MARGIN_RAD, _TWO_PI)
        violations = 0
        unsafe = 0
        depth = 0.0
        cost = k1 * abs(angle_diff(psi, psi_j))
        turn = angle_diff(psi_j, psi)
        t_turn = _turn_time(turn, turning, lag, max_yaw, horizon, 0.0)
        for i in range(n):
            if i == j or not engaged[i]:
                continue
            g = pgeos[i]
            rate = wspeed * math.cos(g[1] - psi_j - wbeta) - g[4]
            if acting[i]:
                cost -= k2 * rate  # Algorithm 5 line 15
                # the range after the turn to psi_j (at the least rate swept on the way)
                # and the rest of the horizon at psi_j
                inward = angle_diff(g[1] + math.pi - wbeta, psi)
                if inward * turn > 0.0 and abs(inward) < abs(turn):
                    least = -wspeed - g[4]
                else:
                    now = wspeed * math.cos(g[1] - psi - wbeta) - g[4]
                    least = rate if rate < now else now  # min(now, rate)
                ahead = g[0] + least * t_turn + rate * (horizon - t_turn)
                if ahead < obs[i, O_RS]:
                    unsafe += 1
                    depth += obs[i, O_RS] - ahead
            if (
                enc[i, E_ON] != 0.0
                and _rule_bound(int(enc[i, E_SIT]))
                and rate < 0.0
                and enc[i, E_LAM] * _circling(x, y, psi_j, wspeed, wbeta, pobs[i]) < 0.0
            ):
                violations += 1
        moving_j = not (obs[j, O_VX] == 0.0 and obs[j, O_VY] == 0.0)
        for i in range(n):  # rules item 23: a rule-bound ship about to engage (lambda -1),
            # for a candidate that avoids a moving ship
            if not moving_j or not coming[i]:
                continue
            g = pgeos[i]
            rate = wspeed * math.cos(g[1] - psi_j - wbeta) - g[4]
            if rate < 0.0 and _circling(x, y, psi_j, wspeed, wbeta, pobs[i]) > 0.0:
                violations += 1
        if other_side:  # rules item 23: also safe for its own obstacle on the turn to it
            own = _depth_on_turn(pgeos[j], psi, psi_j, turn, t_turn, wspeed, wbeta, obs[j, O_RS])
            if own > 0.0:
                unsafe += 1
                depth += own
        tier = 0
        if other_side:  # rules item 19: the other side only for fewer conflicts
            tier = 2
        elif incumbent >= 0 and j != incumbent:  # hysteresis on the active obstacle
            if rmem[R_ACTIVE_S] < fp[F_MIN_DWELL]:
                tier = 1
            else:
                cost = cost + margin
        better = not have
        if have:  # rank = (unsafe, depth, violations, tier, cost) < best rank (tuple order)
            if unsafe != b_unsafe:
                better = unsafe < b_unsafe
            elif depth != b_depth:
                better = depth < b_depth
            elif violations != b_viol:
                better = violations < b_viol
            elif tier != b_tier:
                better = tier < b_tier
            else:
                better = cost < b_cost
        if better:
            have = True
            b_unsafe, b_depth, b_viol, b_tier, b_cost = unsafe, depth, violations, tier, cost
            b_j, b_psi, b_k, b_feas, b_lam = j, psi_j, k_j, feas, lam_j
    unsafe, depth = b_unsafe, b_depth
    if rmem[R_ESCAPING] != 0.0:
        # the escape is left only for a candidate that is also safe for its own obstacle on
        # the turn to it
        turn = angle_diff(b_psi, psi)
        t_turn = _turn_time(turn, turning, lag, max_yaw, horizon, 0.0)
        own = _depth_on_turn(pgeos[b_j], psi, b_psi, turn, t_turn, wspeed, wbeta, obs[b_j, O_RS])
        if own > 0.0:
            unsafe += 1
            depth += own
    rmem[R_ESCAPING] = 0.0
    if unsafe > 0:  # every candidate is predicted unsafe: the escape heading (item 14)
        e_psi, e_unsafe, e_depth = _escape_heading(
            x,
            y,
            psi,
            wspeed,
            wbeta,
            pobs,
            n,
            pgeos,
            engaged,
            acting,
            enc,
            turning,
            lag,
            max_yaw,
            ip[I_HOLD],
            la,
        )
        if e_unsafe < unsafe or (e_unsafe == unsafe and e_depth < depth):
            b_psi, b_k, b_feas = e_psi, 0.0, e_unsafe == 0
            rmem[R_ESCAPING] = 1.0
    rmem[R_ACTIVE_S] = rmem[R_ACTIVE_S] + fp[F_DT] if b_j == rmem[R_ACTIVE] else 0.0
    enc[b_j, E_LAM] = b_lam
    if enc[b_j, E_HEADING] != enc[b_j, E_HEADING]:
        enc[b_j, E_HEADING] = psi
    rmem[0], rmem[1] = OBSTACLE_AVOIDANCE, b_j
    for i in range(n):
        if enc[i, E_ON] != 0.0:
            enc[i, E_IN_ACTION] = 1.0 if acting[i] else 0.0
            enc[i, E_HOLD] = _NAN  # manoeuvring now: the course is no longer kept
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = (
        b_psi, OBSTACLE_AVOIDANCE, b_j, b_lam, enc[b_j, E_SIT], b_k, 1.0 if b_feas else 0.0
    )  # fmt: skip


# --- setbased.vessel.controller.VesselGuidanceController ------------------------------------


@_jit
def _ground_body_velocity(
    psi: float, u_r: float, v_r: float, cur_n: float, cur_e: float
) -> tuple[float, float]:
    """``setbased.vessel.rules._ground_body_velocity``."""
    c, s = math.cos(psi), math.sin(psi)
    return u_r + c * cur_n + s * cur_e, v_r - s * cur_n + c * cur_e


@_jit
def _guide(
    x: float,
    y: float,
    psi: float,
    psi_pf: float,
    sway: float,
    surge: float,
    obs: np.ndarray,
    n: int,
    ip: np.ndarray,
    fp: np.ndarray,
    mem: np.ndarray,
    enc: np.ndarray,
    rmem: np.ndarray,
    geos: np.ndarray,
    rates: np.ndarray,
    engaged: np.ndarray,
    acting: np.ndarray,
    geo_j: np.ndarray,
    out: np.ndarray,
    u_filt: float,
    v_filt: float,
    moved: np.ndarray,
    moved_geos: np.ndarray,
    coming: np.ndarray,
) -> None:
    """``VesselGuidanceController._guide``: Algorithm 4 or the COLREGs rules extension."""
    u = surge if ip[I_SLIP] == 1 else fp[F_U_DES]
    speed, beta = hypot(u, sway), math.atan2(sway, u)  # _speed_beta
    if ip[I_RULES] == 1:
        w_u, w_v = (u_filt, v_filt) if ip[I_SLIP] == 1 else (u, 0.0)
        rules_step(
            x, y, psi, psi_pf, speed, beta, obs, n, enc, rmem, ip, fp,
            geos, rates, engaged, acting, geo_j, out, w_u, w_v, moved, moved_geos, coming,
        )  # fmt: skip
        return
    algorithm4(
        x, y, psi, psi_pf, speed, beta, obs, n, mem, ip[I_CLASSIFIER], fp[F_K1], fp[F_K2],
        fp[F_LA_OA], geos, rates, engaged, out,
    )  # fmt: skip


# --- setbased.platforms.vessel ---------------------------------------------------------------


@_jit
def gunnerus_control(
    gk: np.ndarray, psi: float, u: float, v: float, r: float, u_des: float, psi_des: float
) -> tuple[float, float, float]:
    """``_GunnerusKernel.control`` (:func:`setbased.platforms.vessel.gunnerus_control`)."""
    coriolis_1 = gk[G_NEG_M] * v * r + (gk[G_YV] * v - gk[G_MA5] * r) * r
    x_force = _clip(
        gk[G_M11_KU] * (u_des - u) + coriolis_1 + (gk[G_DL] + gk[G_DQ] * abs(u)) * u, gk[G_X_MAX]
    )
    err = remainder(psi_des - psi, _TWO_PI)
    r_ref = _clip(gk[G_K_PSI] * err, gk[G_R_MAX])
    n_req = gk[G_M33_KR] * (r_ref - r) + (gk[G_DL + 2] + gk[G_DQ + 2] * abs(r)) * r
    x_thr = gk[G_X_THR]
    y_force = _clip(n_req / x_thr, gk[G_Y_MAX])
    return x_force, y_force, x_thr * y_force


@_jit
def _gunnerus_stage(
    gk: np.ndarray, p: float, u: float, v: float, r: float, t0: float, t1: float, t2: float,
    cn: float, ce: float,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """One right-hand side of ``_GunnerusKernel.step``: ``(x', y', u', v', r')``."""
    m, neg_m, xu, yv, yr = gk[G_M], gk[G_NEG_M], gk[G_XU], gk[G_YV], gk[G_YR]
    c, s = math.cos(p), math.sin(p)
    a13 = yv * v + yr * r
    f1 = m * v * r - a13 * r - (gk[G_DL] + gk[G_DQ] * abs(u)) * u + t0
    f2 = neg_m * u * r + xu * u * r - (gk[G_DL + 1] + gk[G_DQ + 1] * abs(v)) * v + t1
    f3 = a13 * u - xu * u * v - (gk[G_DL + 2] + gk[G_DQ + 2] * abs(r)) * r + t2
    mi = G_MI
    return (
        c * u - s * v + cn,
        s * u + c * v + ce,
        gk[mi] * f1 + gk[mi + 1] * f2 + gk[mi + 2] * f3,
        gk[mi + 3] * f1 + gk[mi + 4] * f2 + gk[mi + 5] * f3,
        gk[mi + 6] * f1 + gk[mi + 7] * f2 + gk[mi + 8] * f3,
    )


@_jit
def gunnerus_step(
    gk: np.ndarray, st: np.ndarray, t0: float, t1: float, t2: float, dt: float, cn: float, ce: float
) -> None:
    """``_GunnerusKernel.step`` (:func:`setbased.platforms.vessel.gunnerus_step`), in place."""
    x, y, psi, u, v, r = st[0], st[1], st[2], st[3], st[4], st[5]
    half = 0.5 * dt
    x1, y1, u1, v1, r1 = _gunnerus_stage(gk, psi, u, v, r, t0, t1, t2, cn, ce)
    ua, va, ra = u + half * u1, v + half * v1, r + half * r1
    x2, y2, u2, v2, r2 = _gunnerus_stage(gk, psi + half * r, ua, va, ra, t0, t1, t2, cn, ce)
    ub, vb, rb = u + half * u2, v + half * v2, r + half * r2
    x3, y3, u3, v3, r3 = _gunnerus_stage(gk, psi + half * ra, ub, vb, rb, t0, t1, t2, cn, ce)
    uc, vc, rc = u + dt * u3, v + dt * v3, r + dt * r3
    x4, y4, u4, v4, r4 = _gunnerus_stage(gk, psi + dt * rb, uc, vc, rc, t0, t1, t2, cn, ce)
    h = dt / 6.0
    st[0] = x + h * (x1 + 2.0 * x2 + 2.0 * x3 + x4)
    st[1] = y + h * (y1 + 2.0 * y2 + 2.0 * y3 + y4)
    st[2] = psi + h * (r + 2.0 * ra + 2.0 * rb + rc)
    st[3] = u + h * (u1 + 2.0 * u2 + 2.0 * u3 + u4)
    st[4] = v + h * (v1 + 2.0 * v2 + 2.0 * v3 + v4)
    st[5] = r + h * (r1 + 2.0 * r2 + 2.0 * r3 + r4)


@_jit
def _kin_rhs(
    kp: np.ndarray, psi: float, u: float, u_des: float, psi_des: float, cn: float, ce: float
) -> tuple[float, float, float, float]:
    """``setbased.platforms.vessel._kin_rhs``: ``(x', y', psi', u')`` (sway rates are 0)."""
    r = _clip(remainder(psi_des - psi, _TWO_PI) / kp[0], kp[2])
    du = _clip((u_des - u) / kp[1], kp[3])
    return math.cos(psi) * u + cn, math.sin(psi) * u + ce, r, du


@_jit
def kinematic_step(
    kp: np.ndarray, st: np.ndarray, u_des: float, psi_des: float, dt: float, cn: float, ce: float
) -> None:
    """:func:`setbased.platforms.vessel.kinematic_step`, in place."""
    x, y, psi, u, v = st[0], st[1], st[2], st[3], st[4]
    h2 = 0.5 * dt
    ax, ay, ap, au = _kin_rhs(kp, psi, u, u_des, psi_des, cn, ce)
    bx, by, bp, bu = _kin_rhs(kp, psi + h2 * ap, u + h2 * au, u_des, psi_des, cn, ce)
    cx, cy, cp, cu = _kin_rhs(kp, psi + h2 * bp, u + h2 * bu, u_des, psi_des, cn, ce)
    dx, dy, dp, du = _kin_rhs(kp, psi + dt * cp, u + dt * cu, u_des, psi_des, cn, ce)
    h = dt / 6.0
    nx = x + h * (ax + 2.0 * bx + 2.0 * cx + dx)
    ny = y + h * (ay + 2.0 * by + 2.0 * cy + dy)
    npsi = psi + h * (ap + 2.0 * bp + 2.0 * cp + dp)
    nu = u + h * (au + 2.0 * bu + 2.0 * cu + du)
    st[0], st[1], st[2], st[3], st[4] = nx, ny, npsi, nu, 0.0
    st[5] = _kin_rhs(kp, npsi, nu, u_des, psi_des, cn, ce)[2]
    _ = v


# --- setbased.vessel.land ---------------------------------------------------------------------


@_jit
def nearest_point(
    edges: np.ndarray, n_edges: int, x: float, y: float, two: float
) -> tuple[float, float, float]:
    """:meth:`setbased.vessel.land.LandSpec.nearest_point`: the nearest boundary point and the
    signed distance (negative inside); ``edges`` rows ``(a_x, a_y, c_x, c_y)``.

    CPython's ``v ** 2`` is the C library's ``pow(|v|, 2.0)``, which differs from ``v * v``
    in the last bit for about 1 in 1000 values; ``math.pow`` with an exponent the compiler
    cannot see (``two = 2.0`` read at run time) calls that same ``pow`` (LLVM would turn a
    constant 2 into a multiplication)."""
    best = _INF
    bx = by = 0.0
    inside = False
    for k in range(n_edges):
        ax, ay, cx, cy = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]
        dx, dy = cx - ax, cy - ay
        t = ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)
        t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
        px, py = ax + t * dx, ay + t * dy
        d2 = math.pow(abs(x - px), two) + math.pow(abs(y - py), two)
        if d2 < best:
            best, bx, by = d2, px, py
        if (ay > y) != (cy > y) and x < ax + (y - ay) * dx / dy:
            inside = not inside  # ray casting along +x
    d = math.sqrt(best)
    return bx, by, -d if inside else d


@_jit
def land_obstacle(qx: float, qy: float, d: float, x: float, y: float) -> tuple[float, float]:
    """:func:`setbased.vessel.land.land_obstacle`: the point obstacle's centre."""
    if d < 0.0:
        qx, qy = 2.0 * x - qx, 2.0 * y - qy
        if hypot(qx - x, qy - y) == 0.0:
            qx += 1e-9
    return qx, qy


# --- the closed loop (setbased.sim.loop.run_loop with VesselRecorder) ------------------------


@_jit
def run_one(
    b: int,
    ip_all: np.ndarray,
    fp_all: np.ndarray,
    obs_all: np.ndarray,
    wp_all: np.ndarray,
    seg_s_all: np.ndarray,
    dirs_all: np.ndarray,
    land_all: np.ndarray,
    land_edges: np.ndarray,
    offsets: np.ndarray,
    rec: np.ndarray,
    oxy: np.ndarray,
    dist: np.ndarray,
    n_steps: np.ndarray,
) -> None:
    """Run entry ``b`` of the batch into its rows of ``rec``, ``oxy``, ``dist``.

    Mirrors :func:`setbased.sim.vessel.simulate`: per step ``plant.observe``,
    ``VesselGuidanceController.step``, ``VesselRecorder.record``, ``plant.step``; stop when
    the recorded ``theta >= theta_end``. ``n_steps[b]`` receives the steps run.
    """
    ip, fp, obs0 = ip_all[b], fp_all[b], obs_all[b]
    wp, seg_s, dirs = wp_all[b], seg_s_all[b], dirs_all[b]
    n, n_isl, n_seg = ip[I_N_OBS], ip[I_N_ISLANDS], ip[I_N_SEG]
    n_land = ip[I_N_LAND]
    n_moving = n - n_land  # islands and targets
    land_xy = np.empty((max(n_land, 1), 3))  # the nearest points and signed distances
    dt, u_des, la_pf = fp[F_DT], fp[F_U_DES], fp[F_LA_PF]
    cn, ce = fp[F_CUR_N], fp[F_CUR_E]
    theta_start, theta_end = fp[F_THETA_START], fp[F_THETA_END]
    slip = ip[I_SLIP] == 1
    rules = ip[I_RULES] == 1
    dynamic = ip[I_MODEL] == 1
    alpha = fp[F_ALPHA_SLIP]
    gk = fp[F_GUN:]
    kp = fp[F_KIN : F_KIN + 4]
    st = fp[F_X0 : F_X0 + 6].copy()
    obs = obs0[:n].copy()  # this step's obstacles (targets move)
    for i in range(n):
        obstacle_motion(obs[i])
    geos = np.empty((max(n, 1), 6))
    rates = np.empty(max(n, 1))
    engaged = np.zeros(max(n, 1), dtype=np.bool_)
    acting = np.zeros(max(n, 1), dtype=np.bool_)
    coming = np.zeros(max(n, 1), dtype=np.bool_)  # rules item 23
    geo_j = np.empty(6)
    moved = np.empty((max(n, 1), obs0.shape[1]))  # item 16: obstacles relative to the water
    moved_geos = np.empty((max(n, 1), 6))
    enc = np.zeros((max(n, 1), N_E))
    enc_saved = np.zeros((max(n, 1), N_E))
    rmem = np.zeros(N_R)  # ColregsGuidance: mode, active, dwell, active_s, the entry counter
    rmem[R_MODE], rmem[R_ACTIVE] = PATH_FOLLOWING, -1.0
    rmem_saved = rmem.copy()
    mem = np.array([PATH_FOLLOWING, -1.0, -1.0, NO_CONFLICT])  # GuidanceMemory
    out = np.empty(7)
    theta = fp[F_THETA0]
    u_filt = _NAN
    v_filt = _NAN
    trial = slip and (cn != 0.0 or ce != 0.0)
    row0 = offsets[b]
    steps = ip[I_STEPS]
    done = steps
    for k in range(steps):
        t_s = k * dt
        # VesselPlant.observe
        x, y, psi, u_r, v_r, r = st[0], st[1], st[2], st[3], st[4], st[5]
        c, s = math.cos(psi), math.sin(psi)
        u_g = u_r + c * cn + s * ce
        v_g = v_r - s * cn + c * ce
        for i in range(n_isl, n_moving):
            obs[i, O_X] = obs0[i, O_X] + obs0[i, O_VX] * t_s
            obs[i, O_Y] = obs0[i, O_Y] + obs0[i, O_VY] * t_s
        for q in range(n_land):  # VesselGuidanceController.obstacles: land last
            qx, qy, d = nearest_point(land_all[b, q], land_edges[b, q], x, y, fp[F_TWO])
            land_xy[q, 0], land_xy[q, 1], land_xy[q, 2] = qx, qy, d
            obs[n_moving + q, O_X], obs[n_moving + q, O_Y] = land_obstacle(qx, qy, d, x, y)
        # VesselGuidanceController.step
        theta = update_theta(wp, seg_s, dirs, n_seg, theta_start, theta, x, y)
        gamma, y_e = cross_track_xy(wp, seg_s, dirs, n_seg, theta, x, y)
        surge = u_des
        sway = 0.0
        if slip:
            # c, s = cos(psi), sin(psi): the values observe() computed (the same psi)
            u_rr = u_g - (c * cn + s * ce)
            v_rr = v_g - (-s * cn + c * ce)
            if u_filt != u_filt:
                u_filt, v_filt = u_rr, v_rr
            else:
                u_filt += alpha * (u_rr - u_filt)
                v_filt += alpha * (v_rr - v_filt)
            # _ground_body_velocity(psi, ...) with the same cos(psi), sin(psi) once more (rules.py)
            surge, sway = u_filt + c * cn + s * ce, v_filt - s * cn + c * ce
        psi_pf = los_heading(gamma, y_e, la_pf, sway, surge)  # eq. (28)
        if rules and trial:  # rules.snapshot()
            enc_saved[:] = enc
            rmem_saved[:] = rmem
        _guide(
            x, y, psi, psi_pf, sway, surge, obs, n, ip, fp, mem, enc, rmem,
            geos, rates, engaged, acting, geo_j, out, u_filt, v_filt, moved, moved_geos, coming,
        )  # fmt: skip
        # at the heading just commanded; leaving avoidance, once more (rules item 21)
        for again in range(2 if trial else 0):
            if rules:  # rules.restore(saved)
                enc[:] = enc_saved
                rmem[:] = rmem_saved
            surge, sway = _ground_body_velocity(out[0], u_filt, v_filt, cn, ce)
            psi_pf = los_heading(gamma, y_e, la_pf, sway, surge)
            _guide(
                x, y, psi, psi_pf, sway, surge, obs, n, ip, fp, mem, enc, rmem,
                geos, rates, engaged, acting, geo_j, out, u_filt, v_filt, moved, moved_geos,
                coming,
            )  # fmt: skip
            leaving = (
                rules and rmem_saved[R_MODE] == OBSTACLE_AVOIDANCE and out[1] != OBSTACLE_AVOIDANCE
            )
            if again == 1 or not leaving:
                break
        psi_des = out[0]
        if not rules:  # self.memory = out.memory
            mem[0], mem[1], mem[2], mem[3] = out[1], out[3], out[2], out[4]
        # VesselRecorder.record
        if dynamic:
            t0, t1, t2 = gunnerus_control(gk, psi, u_r, v_r, r, u_des, psi_des)
        else:
            t0, t1, t2 = _NAN, _NAN, _NAN
        row = rec[row0 + k]
        row[0], row[1], row[2], row[3], row[4], row[5], row[6] = t_s, x, y, psi, u_r, v_r, r
        row[7], row[8], row[9], row[10], row[11] = u_des, psi_des, psi_pf, theta, y_e
        row[12], row[13], row[14], row[15] = out[1], out[2], out[3], out[4]
        row[16], row[17], row[18], row[19], row[20] = out[5], out[6], t0, t1, t2
        row[21], row[22], row[23] = _NAN, _NAN, _NAN
        for i in range(n_moving):
            oxy[row0 + k, i, 0] = obs[i, O_X]
            oxy[row0 + k, i, 1] = obs[i, O_Y]
            dist[row0 + k, i] = geos[i, 0]  # = hypot(x - x_o, y - y_o), as the recorder
        for q in range(n_land):  # the recorder: the nearest point, the signed distance
            i = n_moving + q
            oxy[row0 + k, i, 0], oxy[row0 + k, i, 1] = land_xy[q, 0], land_xy[q, 1]
            dist[row0 + k, i] = land_xy[q, 2]
        # VesselPlant.step
        if dynamic:
            gunnerus_step(gk, st, t0, t1, t2, dt, cn, ce)
        else:
            kinematic_step(kp, st, u_des, psi_des, dt, cn, ce)
        if theta >= theta_end:
            done = k + 1
            break
    n_steps[b] = done


@numba.njit(cache=True, nogil=True)
def run_batch(
    ip: np.ndarray,
    fp: np.ndarray,
    obs: np.ndarray,
    wp: np.ndarray,
    seg_s: np.ndarray,
    dirs: np.ndarray,
    land: np.ndarray,
    land_edges: np.ndarray,
    offsets: np.ndarray,
    rec: np.ndarray,
    oxy: np.ndarray,
    dist: np.ndarray,
    n_steps: np.ndarray,
) -> None:
    """Every entry of the batch, one after the other (:func:`run_one`)."""
    for b in range(ip.shape[0]):
        run_one(b, ip, fp, obs, wp, seg_s, dirs, land, land_edges, offsets, rec, oxy, dist, n_steps)


@numba.njit(cache=True, nogil=True, parallel=True)
def run_batch_parallel(
    ip: np.ndarray,
    fp: np.ndarray,
    obs: np.ndarray,
    wp: np.ndarray,
    seg_s: np.ndarray,
    dirs: np.ndarray,
    land: np.ndarray,
    land_edges: np.ndarray,
    offsets: np.ndarray,
    rec: np.ndarray,
    oxy: np.ndarray,
    dist: np.ndarray,
    n_steps: np.ndarray,
) -> None:
    """:func:`run_batch` with the entries spread over numba's threads (``prange``)."""
    for b in numba.prange(ip.shape[0]):
        run_one(b, ip, fp, obs, wp, seg_s, dirs, land, land_edges, offsets, rec, oxy, dist, n_steps)
