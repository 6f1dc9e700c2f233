"""Figures of a vessel run: the north-east map (Figs. 11a-14a, 15), distance against R_s and
R_m over time (Fig. 11b), mode / lambda / cross-track error over time, and a GIF.

Maps are drawn east to the right and north up (``x`` north is the vertical axis), as a chart.
"""

from __future__ import annotations

from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.patches import Circle

from setbased.plotting.style import MODE_COLORS, new_figure, save_figure, write_gif

if TYPE_CHECKING:
    from setbased.sim.vessel_outputs import VesselResult

__all__ = ["plot_distance", "plot_map", "plot_modes", "write_animation", "write_figures"]

#: Frames of the GIF animation.
GIF_FRAMES = 60


def _instants(res: VesselResult) -> list[int]:
    """Steps worth drawing the circles at: avoidance on, closest approach, avoidance off."""
    mode = res.mode
    change = [int(i) for i in np.flatnonzero(mode[1:] != mode[:-1]) + 1]
    picks: list[int] = [0, *change]
    if res.distance_m.size:
        picks.append(int(np.argmin(np.min(res.distance_m - res.safe_radius_m, axis=1))))
    picks.append(res.steps - 1)
    return sorted(set(picks))[:6]


def _draw_circles(ax: Any, res: VesselResult, k: int, alpha: float) -> list[Any]:
    artists = []
    for j in range(len(res.names)):
        if res.kinds[j] == "land":
            continue
        ox, oy = res.obstacle_xy_m[k, j]
        for radius, style in (
            (res.safe_radius_m[j], dict(ec="tab:red", ls="-")),
            (res.mode_radius_m[j], dict(ec="k", ls="--")),
        ):
            c = Circle((oy, ox), radius, fill=False, lw=1.0, alpha=alpha, **style)
            ax.add_patch(c)
            artists.append(c)
    vx, vy, vr = res.virtual_x_m[k], res.virtual_y_m[k], res.virtual_safe_radius_m[k]
    if np.isfinite(vr):
        c = Circle((vy, vx), vr, fill=False, lw=1.5, ec="tab:purple", ls="-.", alpha=alpha)
        ax.add_patch(c)
        artists.append(c)
    return artists


def _base_map(res: VesselResult, ax: Any) -> None:
    x, y = res.x_m, res.y_m
    pts = res.path.points(np.linspace(res.path.theta_start, res.path.theta_end, 800))
    ax.plot(pts[:, 1], pts[:, 0], color=MODE_COLORS["path"], lw=1.5, label="desired path")
    for area in res.scenario.land:
        for ring in area.rings():
            east = [v[1] for v in ring]
            north = [v[0] for v in ring]
            ax.fill(east, north, color="tan", alpha=0.7, ec="saddlebrown", lw=1.0)
    for j, _name in enumerate(res.names):
        if res.kinds[j] == "land":
            continue
        track = res.obstacle_xy_m[:, j]
        ax.plot(track[:, 1], track[:, 0], color="tab:orange", lw=1.0, ls=":")
        ax.plot(
            track[0, 1],
            track[0, 0],
            "s",
            color="tab:orange",
            ms=4,
            label="obstacle start" if j == 0 else None,
        )
    ax.plot(y[0], x[0], "o", color="k", ms=4, label="start")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def _new_ax(ax: Any, figsize: tuple[float, float]) -> Any:
    return new_figure(figsize=figsize)[1] if ax is None else ax


def _mark_colregs(ax: Any, res: VesselResult) -> None:
    """Mark each judged target at the own ship's CPA: green circle passed, red cross failed."""
    from setbased.sim.vessel_outputs import judge_colregs

    for j in judge_colregs(res):
        if j.engaged_at_s is None:
            continue
        k = min(res.steps - 1, round(j.cpa_time_s / res.scenario.dt_s))
        ok = j.passed
        ax.plot(
            res.y_m[k],
            res.x_m[k],
            "o" if ok else "X",
            ms=9,
            mfc="none" if ok else "tab:red",
            mec="tab:green" if ok else "tab:red",
            mew=2,
            zorder=5,
        )
        rules = ",".join(j.rules[1:]) or "safety"
        ax.annotate(
            f"{j.name}: {j.encounter}\nrules {rules} {'passed' if ok else 'FAILED'}",
            (res.y_m[k], res.x_m[k]),
            fontsize=7,
            color="tab:green" if ok else "tab:red",
            xytext=(8, -14),
            textcoords="offset points",
        )


def plot_map(res: VesselResult, *, ax: Any = None, colregs: bool = True) -> Any:
    """Trajectory on a north-east map with R_s / R_m circles at a few instants.

    Args:
        res: The run.
        ax: Matplotlib axes to draw into (None: a new figure).
        colregs: Mark each target's COLREGs verdict at the CPA
            (:func:`setbased.sim.vessel_outputs.judge_colregs`).

    Returns:
        The axes.
    """
    ax = _new_ax(ax, (8.0, 7.0))
    _base_map(res, ax)
    x, y, mode = res.x_m, res.y_m, res.mode
    pf = np.where(mode == 0, 1.0, np.nan)
    oa = np.where(mode == 1, 1.0, np.nan)
    ax.plot(y * pf, x * pf, color=MODE_COLORS["free"], ls="--", lw=1.5, label="path following")
    ax.plot(y * oa, x * oa, color=MODE_COLORS["avoid"], lw=2.0, label="collision avoidance")
    instants = _instants(res)
    for i, k in enumerate(instants):
        alpha = 0.35 + 0.65 * (i + 1) / len(instants)
        _draw_circles(ax, res, k, alpha)
        ax.plot(y[k], x[k], "^", color="k", ms=6, alpha=alpha)
        ax.annotate(
            f"{res.t_s[k]:.0f} s",
            (y[k], x[k]),
            fontsize=7,
            xytext=(4, 4),
            textcoords="offset points",
        )
    ax.plot([], [], color="tab:red", label="$R_s$")
    ax.plot([], [], color="k", ls="--", label="$R_m$")
    if np.isfinite(res.virtual_safe_radius_m).any():
        ax.plot([], [], color="tab:purple", ls="-.", label="virtual obstacle $R_s$ (merged)")
    if colregs and "target" in res.kinds:
        _mark_colregs(ax, res)
        ax.plot([], [], "o", mfc="none", mec="tab:green", mew=2, label="COLREGs passed (CPA)")
        ax.plot([], [], "X", color="tab:red", label="COLREGs failed (CPA)")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{res.scenario.name}: trajectory (east-north)")
    return ax


def plot_distance(res: VesselResult, *, ax: Any = None) -> Any:
    """Distance to each obstacle against its R_s and R_m over time (Fig. 11b); returns ax."""
    ax = _new_ax(ax, (8.0, 4.0))
    t = res.t_s
    for j, name in enumerate(res.names):
        line = ax.plot(t, res.distance_m[:, j], lw=1.5, label=f"distance to {name}")[0]
        ax.axhline(res.safe_radius_m[j], color="tab:red", lw=1.0, label="$R_s$" if j == 0 else None)
        ax.axhline(
            res.mode_radius_m[j], color="k", ls="--", lw=1.0, label="$R_m$" if j == 0 else None
        )
        line.set_zorder(3)
    _shade_avoidance(ax, res)
    top = 2.5 * float(np.max(res.mode_radius_m)) if len(res.names) else 1.0
    ax.set_ylim(0.0, top)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


def _shade_avoidance(ax: Any, res: VesselResult) -> None:
    t, mode = res.t_s, res.mode
    ax.fill_between(
        t,
        0,
        1,
        where=mode == 1,
        color=MODE_COLORS["avoid"],
        alpha=0.08,
        transform=ax.get_xaxis_transform(),
        label="avoidance active",
    )


def plot_modes(res: VesselResult, *, axes: Any = None) -> Any:
    """Mode, lambda, headings and cross-track error over time.

    Args:
        res: The run.
        axes: Four matplotlib axes (None: a new figure with four rows).

    Returns:
        The axes.
    """
    if axes is None:
        axes = new_figure(4, 1, figsize=(8.0, 7.5), sharex=True)[1]
    t = res.t_s
    mode = res.mode
    axes[0].step(t, mode, where="post", color="k")
    axes[0].set_yticks([0, 1], ["path following", "avoidance"])
    axes[0].set_title("active mode")
    lam = np.where(mode == 1, res.lam, np.nan)
    axes[1].step(t, lam, where="post", color="tab:purple")
    axes[1].set_yticks([-1, 1], ["-1 (ccw)", "+1 (cw)"])
    axes[1].set_ylim(-1.5, 1.5)
    axes[1].set_title("direction lambda (in avoidance)")
    axes[2].plot(t, np.degrees(res.psi_rad), label="heading psi")
    axes[2].plot(t, np.degrees(res.psi_des_rad), lw=0.8, label="psi_des")
    axes[2].set_ylabel("[deg]")
    axes[2].legend(fontsize=8, loc="best")
    axes[3].plot(t, res.cross_track_m, color="tab:green")
    axes[3].set_ylabel("y_e [m]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return axes


def write_animation(res: VesselResult, path: FsPath, *, frames: int = GIF_FRAMES) -> FsPath:
    """A ~60-frame GIF of the encounter (ship, obstacles with R_s / R_m, trail)."""
    fig, ax = new_figure(figsize=(6.0, 6.0))
    _base_map(res, ax)
    x, y = res.x_m, res.y_m
    trail = ax.plot([], [], color=MODE_COLORS["free"], lw=1.5)[0]
    ship = ax.plot([], [], "^", color="k", ms=7)[0]
    title = ax.set_title("")
    ax.set_aspect("equal", adjustable="box")  # fixed limits below; the box adapts
    pad = float(np.max(res.mode_radius_m)) if len(res.names) else 100.0
    east = np.concatenate((y, res.obstacle_xy_m[..., 1].ravel()))
    north = np.concatenate((x, res.obstacle_xy_m[..., 0].ravel()))
    half = 0.5 * max(np.ptp(east), np.ptp(north)) + pad  # square view, equal aspect
    ce, cn = 0.5 * (east.min() + east.max()), 0.5 * (north.min() + north.max())
    ax.set_xlim(ce - half, ce + half)
    ax.set_ylim(cn - half, cn + half)
    steps = np.linspace(0, res.steps - 1, frames).astype(int)
    live: list[Any] = []

    def update(i: int) -> Any:
        k = int(steps[i])
        for a in live:
            a.remove()
        live.clear()
        live.extend(_draw_circles(ax, res, k, 0.9))
        trail.set_data(y[: k + 1], x[: k + 1])
        ship.set_data([y[k]], [x[k]])
        mode = "avoidance" if res.mode[k] == 1 else "path following"
        title.set_text(f"{res.scenario.name}  t = {res.t_s[k]:.0f} s  ({mode})")
        return trail, ship

    return write_gif(fig, update, frames, path, fps=12)


def write_figures(result: VesselResult, out_dir: FsPath, *, animate: bool) -> list[FsPath]:
    """``map.png``, ``distance.png``, ``modes.png`` (and ``animation.gif``) in ``out_dir``."""
    files = [
        save_figure(plot_map(result).figure, out_dir / "map.png"),
        save_figure(plot_distance(result).figure, out_dir / "distance.png"),
        save_figure(plot_modes(result)[0].figure, out_dir / "modes.png"),
    ]
    if animate:
        files.append(write_animation(result, out_dir / "animation.gif"))
    return files
