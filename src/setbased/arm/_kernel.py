"""numba kernel of one arm controller step (imported only by :mod:`setbased.arm.fast`).

Specialised for: a standard-DH chain; the stacked position + field-of-view equality task of
Section 4.2 (eq. (15)-(23)); any number of high-priority set-based tasks (sphere eq. (6)-(7),
infinite column eq. (10)-(13), capsule, joint limit). Mode selection is the same as
:func:`setbased.core.stack.select_mode` with the paper's order: prune tasks not near a bound,
try the subsets of the candidates fewest-frozen first (itertools.combinations order) and take
the first admissible one (the last subset, every candidate frozen, always is); with a period
dt > 0 the test includes the one-step prediction, a task the chosen velocity would carry into
the band joins the candidates and the search repeats, and ``modes_tried`` counts the distinct
modes solved in the step. Needs numba.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from setbased._validation import FloatArray
from setbased.core._compiled import damped_cholesky_solve

F = TypeVar("F", bound=Callable[..., Any])

KIND_SPHERE = 0
KIND_COLUMN = 1
KIND_CAPSULE = 2
KIND_JOINT = 3


def _jit(fn: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True)(fn))


@_jit
def forward_frames(q: FloatArray, dh: FloatArray, frames: FloatArray) -> None:
    """Fill frames (n+1, 4, 4) with the base-frame poses; dh rows are (a, alpha, d, offset,
    cos alpha, sin alpha) (the constant cosines precomputed once)."""
    n = q.shape[0]
    for r in range(4):
        for c in range(4):
            frames[0, r, c] = 1.0 if r == c else 0.0
    for i in range(n):
        a, d = dh[i, 0], dh[i, 2]
        ct, st = math.cos(q[i] + dh[i, 3]), math.sin(q[i] + dh[i, 3])
        ca, sa = dh[i, 4], dh[i, 5]
        for r in range(3):
            x, y, z, t = frames[i, r, 0], frames[i, r, 1], frames[i, r, 2], frames[i, r, 3]
            frames[i + 1, r, 0] = x * ct + y * st
            frames[i + 1, r, 1] = -x * st * ca + y * ct * ca + z * sa
            frames[i + 1, r, 2] = x * st * sa - y * ct * sa + z * ca
            frames[i + 1, r, 3] = x * a * ct + y * a * st + z * d + t
        frames[i + 1, 3, 0] = 0.0
        frames[i + 1, 3, 1] = 0.0
        frames[i + 1, 3, 2] = 0.0
        frames[i + 1, 3, 3] = 1.0


@_jit
def point_jacobian(frames: FloatArray, link: int, p: FloatArray, out: FloatArray) -> None:
    """Linear Jacobian (3, n) of the point p fixed on ``link``: z_{i-1} x (p - o_{i-1})."""
    n = out.shape[1]
    for i in range(n):
        if i < link:
            zx, zy, zz = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
            dx, dy, dz = p[0] - frames[i, 0, 3], p[1] - frames[i, 1, 3], p[2] - frames[i, 2, 3]
            out[0, i] = zy * dz - zz * dy
            out[1, i] = zz * dx - zx * dz
            out[2, i] = zx * dy - zy * dx
        else:
            out[0, i] = 0.0
            out[1, i] = 0.0
            out[2, i] = 0.0


@_jit
def point_jacobian_xyz(
    frames: FloatArray, link: int, px: float, py: float, pz: float, out: FloatArray
) -> None:
    """:func:`point_jacobian` of the point (px, py, pz)."""
    n = out.shape[1]
    for i in range(n):
        if i < link:
            zx, zy, zz = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
            dx, dy, dz = px - frames[i, 0, 3], py - frames[i, 1, 3], pz - frames[i, 2, 3]
            out[0, i] = zy * dz - zz * dy
            out[1, i] = zz * dx - zx * dz
            out[2, i] = zx * dy - zy * dx
        else:
            out[0, i] = 0.0
            out[1, i] = 0.0
            out[2, i] = 0.0


@_jit
def damped_solve(jac: FloatArray, ref: FloatArray, damping: float, out: FloatArray) -> None:
    """out = J^T (J J^T + mu^2 I)^-1 r via Cholesky (mu > 0), or pinv(J) r (mu = 0)."""
    n = jac.shape[1]
    if damping == 0.0:
        sol = np.linalg.pinv(jac) @ ref
        for i in range(n):
            out[i] = sol[i]
        return
    damped_cholesky_solve(jac, ref, damping, out)


@_jit
def project_out(u: FloatArray, set_jac: FloatArray, frozen: Any, out: FloatArray) -> None:
    """out = (I - pinv(J_f) J_f) u for the rows of set_jac whose ``frozen`` flag is set."""
    n = u.shape[0]
    count = 0
    last = -1
    for k in range(frozen.shape[0]):
        if frozen[k]:
            count += 1
            last = k
    for i in range(n):
        out[i] = u[i]
    if count == 0:
        return
    if count == 1:
        nn = 0.0
        ju = 0.0
        for i in range(n):
            nn += set_jac[last, i] * set_jac[last, i]
            ju += set_jac[last, i] * u[i]
        if nn > 0.0:
            for i in range(n):
                out[i] -= set_jac[last, i] * (ju / nn)
        return
    jf = np.empty((count, n))
    r = 0
    for k in range(frozen.shape[0]):
        if frozen[k]:
            jf[r, :] = set_jac[k, :]
            r += 1
    corr = np.linalg.pinv(jf, 1e-9) @ (jf @ np.ascontiguousarray(u))
    for i in range(n):
        out[i] -= corr[i]


@_jit
def in_cone_band(sigma: float, rate: float, lo: float, hi: float, eps: float) -> bool:
    """Algorithm 1 on the set shrunk by the band eps (infinite bounds stay infinite)."""
    lo_b = lo + eps if math.isfinite(lo) else lo
    hi_b = hi - eps if math.isfinite(hi) else hi
    if lo_b < sigma < hi_b:
        return True
    return (sigma <= lo_b and rate >= 0.0) or (sigma >= hi_b and rate <= 0.0)


@_jit
def in_cone_discrete(
    sigma: float, rate: float, lo: float, hi: float, eps: float, dt: float
) -> bool:
    """:func:`in_cone_band` on sigma and on the one-step prediction sigma + rate dt."""
    return in_cone_band(sigma, rate, lo, hi, eps) and in_cone_band(
        sigma + rate * dt, rate, lo, hi, eps
    )


@_jit
def on_bound(sigma: float, rate: float, lo: float, hi: float) -> bool:
    """core.tangent_cone.in_tangent_cone_on_bound: may a frozen task be released?"""
    if sigma - lo <= hi - sigma:
        return rate >= 0.0
    return rate <= 0.0


@_jit
def _rate(set_jac: FloatArray, k: int, q_dot: FloatArray) -> float:
    """Rate J_k q_dot of set task k."""
    s = 0.0
    for i in range(q_dot.shape[0]):
        s += set_jac[k, i] * q_dot[i]
    return s


@_jit
def set_task_row(
    frames: FloatArray,
    q: FloatArray,
    kind: int,
    link: int,
    geom: FloatArray,
    jp: FloatArray,
    out_row: FloatArray,
    want_jac: bool,
) -> float:
    """Value of one set-based task and (want_jac) its Jacobian row, written into out_row.

    geom = (offset(3), p0 or centre(3), axis(3), length, lower, upper).
    """
    n = out_row.shape[0]
    if kind == KIND_JOINT:
        if want_jac:
            for i in range(n):
                out_row[i] = 0.0
            out_row[link] = 1.0
        return float(q[link])
    px = frames[link, 0, 0] * geom[0] + frames[link, 0, 1] * geom[1]
    px += frames[link, 0, 2] * geom[2] + frames[link, 0, 3]
    py = frames[link, 1, 0] * geom[0] + frames[link, 1, 1] * geom[1]
    py += frames[link, 1, 2] * geom[2] + frames[link, 1, 3]
    pz = frames[link, 2, 0] * geom[0] + frames[link, 2, 1] * geom[1]
    pz += frames[link, 2, 2] * geom[2] + frames[link, 2, 3]
    d0, d1, d2 = px - geom[3], py - geom[4], pz - geom[5]
    if kind == KIND_COLUMN:
        ax, ay, az = geom[6], geom[7], geom[8]
        al = ay * d0 - ax * d1  # eq. (13)
        be = az * d0 - ax * d2
        ga = az * d1 - ay * d2
        sigma = math.sqrt(al * al + be * be + ga * ga)  # eq. (11)
        if not want_jac:
            return sigma
        point_jacobian_xyz(frames, link, px, py, pz, jp)
        for i in range(n):  # eq. (12)
            if sigma < 1e-12:
                out_row[i] = 0.0
            else:
                out_row[i] = (
                    al * (ay * jp[0, i] - ax * jp[1, i])
                    + be * (az * jp[0, i] - ax * jp[2, i])
                    + ga * (az * jp[1, i] - ay * jp[2, i])
                ) / sigma
        return sigma
    if kind == KIND_CAPSULE:
        k_bar = d0 * geom[6] + d1 * geom[7] + d2 * geom[8]  # eq. (10), clipped
        k_bar = min(max(k_bar, 0.0), geom[9])
        d0 -= geom[6] * k_bar
        d1 -= geom[7] * k_bar
        d2 -= geom[8] * k_bar
    sigma = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)  # eq. (6)
    if not want_jac:
        return sigma
    point_jacobian_xyz(frames, link, px, py, pz, jp)
    for i in range(n):  # eq. (7)
        if sigma < 1e-12:
            out_row[i] = 0.0
        else:
            out_row[i] = (d0 * jp[0, i] + d1 * jp[1, i] + d2 * jp[2, i]) / sigma
    return sigma


@_jit
def _set_values(
    q: FloatArray,
    dh: FloatArray,
    kinds: Any,
    geom: FloatArray,
    frames: FloatArray,
    jp: FloatArray,
    row: FloatArray,
    out: FloatArray,
) -> None:
    """Values of every set-based task at q (frames, jp and row are scratch)."""
    forward_frames(q, dh, frames)
    for k in range(kinds.shape[0]):
        out[k] = set_task_row(frames, q, kinds[k, 0], kinds[k, 1], geom[k], jp, row, False)


@_jit
def _solve(
    u: FloatArray,
    set_jac: FloatArray,
    frozen: Any,
    refs: FloatArray,
    damping: float,
    scratch_mask: Any,
    tmp: FloatArray,
    tmp2: FloatArray,
    out: FloatArray,
) -> None:
    """solve_priority for the arm stacks: the frozen rows (in stack order) with their hold
    references, each through the damped pseudo-inverse and projected onto the null space of
    the frozen rows above it, then the equality task's u projected onto the null space of
    every frozen row (core.priority.solve_priority with the set tasks above the equality)."""
    n = u.shape[0]
    k_tasks = frozen.shape[0]
    for i in range(n):
        out[i] = 0.0
    for k in range(k_tasks):
        scratch_mask[k] = False
    for k in range(k_tasks):
        if not frozen[k]:
            continue
        if refs[k] != 0.0:
            nn = 0.0
            for i in range(n):
                nn += set_jac[k, i] * set_jac[k, i]
            if damping == 0.0:
                inv = 1.0 / nn if nn > 1e-30 else 0.0
            else:
                inv = 1.0 / (nn + damping * damping)
            for i in range(n):
                tmp[i] = set_jac[k, i] * (refs[k] * inv)
            project_out(tmp, set_jac, scratch_mask, tmp2)
            for i in range(n):
                out[i] += tmp2[i]
        scratch_mask[k] = True
    project_out(u, set_jac, frozen, tmp2)
    for i in range(n):
        out[i] += tmp2[i]


@_jit
def _admissible(
    sigma: float,
    rate: float,
    predicted: float,
    lo: float,
    hi: float,
    band: float,
    dt: float,
    held: bool,
) -> bool:
    """The free-task test of core.stack._select: exit condition if held, band test on the
    value and (dt > 0) on the linear and on the predicted next value."""
    if held and not on_bound(sigma, rate, lo, hi):
        return False
    if not in_cone_band(sigma, rate, lo, hi, band):
        return False
    if dt <= 0.0:
        return True
    if not in_cone_band(sigma + rate * dt, rate, lo, hi, band):  # linear prediction
        return False
    return in_cone_band(predicted, rate, lo, hi, band)  # exact (= linear without predictor)


@_jit
def _apply(
    raw: FloatArray,
    limits: FloatArray,
    q: FloatArray,
    dt: float,
    exact: bool,
    dh: FloatArray,
    kinds: Any,
    geom: FloatArray,
    frames: FloatArray,
    jp: FloatArray,
    row: FloatArray,
    q_next: FloatArray,
    out_qdot: FloatArray,
    out_next: FloatArray,
) -> float:
    """Saturate raw into out_qdot and (exact) predict the set values; returns the scale."""
    n = raw.shape[0]
    scale = 1.0
    if limits.shape[0] == n:
        scale = saturation_scale(raw, limits)
    for i in range(n):
        out_qdot[i] = raw[i] * scale
    if exact:
        for i in range(n):
            q_next[i] = q[i] + dt * out_qdot[i]
        _set_values(q_next, dh, kinds, geom, frames, jp, row, out_next)
    return scale


@_jit
def arm_step(
    q: FloatArray,
    dh: FloatArray,
    desired: FloatArray,
    desired_rate: FloatArray,
    view: FloatArray,
    fov_offset: float,
    gain: FloatArray,
    kinds: Any,
    geom: FloatArray,
    bands: FloatArray,
    hold_gains: FloatArray,
    hold_track: bool,
    exact: bool,
    limits: FloatArray,
    high: Any,
    damping: float,
    dt: float,
    held: Any,
    out_qdot: FloatArray,
    out_values: FloatArray,
    out_rates: FloatArray,
    out_frozen: Any,
    out_error: FloatArray,
    out_stats: FloatArray,
) -> tuple[int, bool, int]:
    """One controller step; returns (mode, fallback, modes_tried), or (0, False, 0) when q
    holds a NaN or an infinite value (nothing is written then).

    Mirrors core.stack.TaskStack.step with the arm predictor (``exact``: the set values at
    q + dt q_dot) or the linear prediction. desired (4,) = (goal, 0), desired_rate (4,), view
    (3,) and gain (4, 4) are the equality task's live arrays; kinds (k, 2) = (kind, link or
    joint); geom (k, 12) as in :func:`set_task_row`; bands, hold_gains (k,); limits (n,) or
    (0,) for none; high (k,) high-priority flags; held (k,) frozen at the previous step.
    out_stats = (scale, backtracks). Outputs are written in place.
    """
    n = q.shape[0]
    for i in range(n):
        if not math.isfinite(q[i]):
            return 0, False, 0
    k_tasks = kinds.shape[0]
    # one allocation per type for every scratch array of the step
    nf = (n + 1) * 16
    sizes = 2 * nf + 4 * n + 6 * n + k_tasks * n + 8 * n + 4 * k_tasks + 8
    work = np.empty(sizes)
    at = 0
    frames = work[at : at + nf].reshape((n + 1, 4, 4))
    at += nf
    frames2 = work[at : at + nf].reshape((n + 1, 4, 4))
    at += nf
    jac = work[at : at + 4 * n].reshape((4, n))
    at += 4 * n
    jp = work[at : at + 3 * n].reshape((3, n))
    at += 3 * n
    jp2 = work[at : at + 3 * n].reshape((3, n))
    at += 3 * n
    set_jac = work[at : at + k_tasks * n].reshape((k_tasks, n))
    at += k_tasks * n
    u = work[at : at + n]
    at += n
    row2 = work[at : at + n]
    at += n
    q_next = work[at : at + n]
    at += n
    raw = work[at : at + n]
    at += n
    tmp = work[at : at + n]
    at += n
    tmp2 = work[at : at + n]
    at += n
    at += 2 * n
    refs = work[at : at + k_tasks]
    at += k_tasks
    nxt = work[at : at + k_tasks]
    at += k_tasks
    offsets = work[at : at + k_tasks]
    at += k_tasks
    total = work[at : at + k_tasks]
    at += k_tasks
    ref = work[at : at + 4]
    at += 4
    p_ee = work[at : at + 3]
    flags = np.zeros(2 * k_tasks, dtype=np.bool_)
    is_cand = flags[:k_tasks]
    mask_scr = flags[k_tasks:]
    ints = np.empty(2 * k_tasks + 1 + 16, dtype=np.int64)
    cand = ints[:k_tasks]
    idx = ints[k_tasks : 2 * k_tasks + 1]
    solved = ints[2 * k_tasks + 1 :]  # bit masks of the modes solved this step
    forward_frames(q, dh, frames)
    nu = frames[n, :3, 2]
    dfx, dfy, dfz = view[0] - nu[0], view[1] - nu[1], view[2] - nu[2]
    s_fov = math.sqrt(dfx * dfx + dfy * dfy + dfz * dfz)  # eq. (19)
    for r in range(3):
        p_ee[r] = frames[n, r, 3]
    point_jacobian(frames, n, p_ee, jp)
    for i in range(n):
        jac[0, i], jac[1, i], jac[2, i] = jp[0, i], jp[1, i], jp[2, i]
        zx, zy, zz = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
        gx = zy * nu[2] - zz * nu[1]  # eq. (18): z_{i-1} x nu
        gy = zz * nu[0] - zx * nu[2]
        gz = zx * nu[1] - zy * nu[0]
        jac[3, i] = -(dfx * gx + dfy * gy + dfz * gz) / (s_fov + fov_offset)  # eq. (20)
    for r in range(3):
        out_error[r] = desired[r] - p_ee[r]
    out_error[3] = desired[3] - s_fov
    nonzero = False
    for r in range(4):
        t = desired_rate[r]
        for c2 in range(4):
            t += gain[r, c2] * out_error[c2]
        ref[r] = t
        nonzero = nonzero or t != 0.0
    u[:] = 0.0
    if nonzero:
        damped_solve(jac, ref, damping, u)
    refs[:] = 0.0
    for k in range(k_tasks):
        sigma = set_task_row(frames, q, kinds[k, 0], kinds[k, 1], geom[k], jp, set_jac[k], True)
        out_values[k] = sigma
        lo, hi, band = geom[k, 10], geom[k, 11], bands[k]
        if held[k] or not (lo + band < sigma < hi - band):
            is_cand[k] = True  # held, or near_bound
        if hold_track:
            target = lo + band if sigma - lo <= hi - sigma else hi - band
            refs[k] = hold_gains[k] * (target - sigma)
    n_solved = 0
    c = 0
    scale = 1.0
    smaller = False
    while True:
        c = 0
        for k in range(k_tasks):  # candidates in stack order, as sorted() in the core
            if is_cand[k]:
                cand[c] = k
                c += 1
        found = False
        smaller = False
        for size in range(c + 1):
            for j in range(size):  # first combination of this size
                idx[j] = j
            while True:
                mask = 0
                for k in range(k_tasks):
                    out_frozen[k] = False
                for j in range(size):
                    out_frozen[cand[idx[j]]] = True
                    mask |= 1 << cand[idx[j]]
                _solve(u, set_jac, out_frozen, refs, damping, mask_scr, tmp, tmp2, raw)
                scale = _apply(
                    raw,
                    limits,
                    q,
                    dt,
                    exact,
                    dh,
                    kinds,
                    geom,
                    frames2,
                    jp2,
                    row2,
                    q_next,
                    out_qdot,
                    nxt,
                )
                seen = False
                for s in range(n_solved):
                    if solved[s] == mask:
                        seen = True
                        break
                if not seen:
                    if n_solved == solved.shape[0]:
                        grown = np.empty(2 * n_solved, dtype=np.int64)
                        grown[:n_solved] = solved
                        solved = grown
                    solved[n_solved] = mask
                    n_solved += 1
                ok = True
                for j in range(c):
                    k = cand[j]
                    if out_frozen[k]:
                        continue
                    rate = _rate(set_jac, k, out_qdot)
                    pred = nxt[k] if exact else out_values[k] + rate * dt
                    if not _admissible(
                        out_values[k], rate, pred, geom[k, 10], geom[k, 11], bands[k], dt, held[k]
                    ):
                        ok = False
                        break
                if ok:
                    found = True
                    smaller = size < c
                    break
                pos = size - 1  # next combination in itertools order
                while pos >= 0 and idx[pos] == pos + c - size:
                    pos -= 1
                if pos < 0:
                    break
                idx[pos] += 1
                for j in range(pos + 1, size):
                    idx[j] = idx[j - 1] + 1
            if found:
                break
        # The last subset freezes every candidate and is always admissible (no free
        # candidate left to fail), so each search ends. A task outside the candidates that
        # the chosen velocity would carry into the band joins them, and the search repeats.
        late = False
        for k in range(k_tasks):
            if is_cand[k]:
                continue
            rate = _rate(set_jac, k, out_qdot)
            pred = nxt[k] if exact else out_values[k] + rate * dt
            if not _admissible(
                out_values[k], rate, pred, geom[k, 10], geom[k, 11], bands[k], dt, False
            ):
                is_cand[k] = True
                late = True
        if not late:
            break
    # "fallback": two or more candidates and no mode with fewer frozen was admissible.
    fallback = c >= 2 and not smaller
    backtracks = 0
    if exact:
        any_frozen = False
        for k in range(k_tasks):
            if out_frozen[k]:
                any_frozen = True
        if hold_track and any_frozen:  # core.stack._cancel_drift
            offsets[:] = 0.0
            for _ in range(8):
                if scale <= 0.0:
                    break
                worst = 0.0
                for k in range(k_tasks):
                    if not out_frozen[k]:
                        continue
                    sigma = out_values[k]
                    drift = nxt[k] - (sigma + dt * scale * refs[k])
                    worst = max(worst, abs(drift) / (1.0 + abs(sigma)))
                    offsets[k] -= drift / (dt * scale)
                if worst <= 1e-13:
                    break
                for k in range(k_tasks):
                    total[k] = refs[k] + offsets[k]
                _solve(u, set_jac, out_frozen, total, damping, mask_scr, tmp, tmp2, raw)
                scale = _apply(
                    raw,
                    limits,
                    q,
                    dt,
                    exact,
                    dh,
                    kinds,
                    geom,
                    frames2,
                    jp2,
                    row2,
                    q_next,
                    out_qdot,
                    nxt,
                )
        # core.stack._guard: halve while a high-priority task inside its set would leave it
        while True:
            leaves = False
            for k in range(k_tasks):
                lo, hi = geom[k, 10], geom[k, 11]
                if high[k] > 0.5 and lo <= out_values[k] <= hi and not lo <= nxt[k] <= hi:
                    leaves = True
                    break
            if not leaves:
                break
            backtracks += 1
            if backtracks > 30:
                for i in range(n):
                    out_qdot[i] = 0.0
                scale = 0.0
                break
            scale *= 0.5
            for i in range(n):
                out_qdot[i] *= 0.5
                q_next[i] = q[i] + dt * out_qdot[i]
            _set_values(q_next, dh, kinds, geom, frames2, jp2, row2, nxt)
    mode = 1
    for k in range(k_tasks):
        if out_frozen[k]:
            mode += 1 << k
        out_rates[k] = _rate(set_jac, k, out_qdot)
    out_stats[0] = scale
    out_stats[1] = backtracks
    return mode, fallback, n_solved


@_jit
def arm_step_packed(
    q: FloatArray,
    live: FloatArray,
    static: FloatArray,
    held: Any,
    out: FloatArray,
    out_frozen: Any,
) -> tuple[int, bool, int, float, int]:
    """:func:`arm_step` with its arguments packed into few arrays (a numba call pays about
    0.1 us per argument): live = PositionFovTask.live; static = (damping, dt, hold_track,
    exact, n, k, has_limits, dh (n x 6: a, alpha, d, offset, cos alpha, sin alpha), limits
    (n), geom (k x 12), bands (k), hold gains (k), high (k), kinds (k x 2: kind, link or
    joint)); out = (q_dot (n), error (4), values (k), rates (k)). Returns (mode, fallback,
    modes_tried, scale, backtracks); mode 0 when q is not finite."""
    n = int(static[4])
    k = int(static[5])
    at = 7
    dh = static[at : at + 6 * n].reshape((n, 6))
    at += 6 * n
    limits = static[at : at + n] if static[6] > 0.5 else static[at:at]
    at += n
    geom = static[at : at + 12 * k].reshape((k, 12))
    at += 12 * k
    bands = static[at : at + k]
    at += k
    hold_gains = static[at : at + k]
    at += k
    high = static[at : at + k]
    at += k
    kinds = np.empty((k, 2), dtype=np.int64)
    for r in range(k):
        kinds[r, 0] = int(static[at + 2 * r])
        kinds[r, 1] = int(static[at + 2 * r + 1])
    stats = np.zeros(2)
    mode, fallback, tried = arm_step(
        q,
        dh,
        live[0:4],
        live[4:8],
        live[8:11],
        live[11],
        live[12:28].reshape((4, 4)),
        kinds,
        geom,
        bands,
        hold_gains,
        static[2] > 0.5,
        static[3] > 0.5,
        limits,
        high,
        static[0],
        static[1],
        held,
        out[0:n],
        out[n + 4 : n + 4 + k],
        out[n + 4 + k : n + 4 + 2 * k],
        out_frozen,
        out[n : n + 4],
        stats,
    )
    return mode, fallback, tried, stats[0], int(stats[1])


@_jit
def saturation_scale(q_dot: FloatArray, limits: FloatArray) -> float:
    """Factor in (0, 1] that brings every |q_dot_i| within limits_i (1 when none exceeds)."""
    ratio = 0.0
    for i in range(q_dot.shape[0]):
        r = abs(q_dot[i]) / limits[i]
        if r > ratio:
            ratio = r
    return 1.0 / ratio if ratio > 1.0 else 1.0
