"""Figures of an arm run: Fig. 5 (3-D end-effector path) and Fig. 6 (task errors, active
mode, set-based tasks with their bounds), plus an optional GIF of the arm moving."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from setbased._validation import FloatArray
from setbased.plotting.style import MODE_COLORS, new_figure, save_figure, write_gif
from setbased.scenarios.arm import CapsuleObstacle, ColumnObstacle, SphereObstacle
from setbased.sim.arm import ArmResult

__all__ = [
    "plot_equality_error",
    "plot_modes",
    "plot_set_task",
    "plot_top_view",
    "write_figures",
]

#: Number of frames of the GIF.
GIF_FRAMES = 60


def _unit_frame(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    a = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(a, u)


def _draw_obstacles(ax: Any, result: ArmResult, z_range: tuple[float, float]) -> None:
    theta = np.linspace(0.0, 2.0 * np.pi, 40)
    for spec in result.scenario.obstacles:
        r = spec.radius_m
        style = {"color": "tab:red", "alpha": 0.25, "linewidth": 0}
        if isinstance(spec, SphereObstacle):
            phi = np.linspace(0.0, np.pi, 20)
            c = np.array(spec.center_m)
            x = c[0] + r * np.outer(np.cos(theta), np.sin(phi))
            y = c[1] + r * np.outer(np.sin(theta), np.sin(phi))
            z = c[2] + r * np.outer(np.ones_like(theta), np.cos(phi))
            ax.plot_surface(x, y, z, **style)
            continue
        a = np.array(spec.axis) / np.linalg.norm(spec.axis)
        p0 = np.array(spec.point_m)
        u, v = _unit_frame(a)
        if isinstance(spec, ColumnObstacle):  # infinite: draw it over the plotted z range
            if abs(a[2]) > 1e-6:
                ks = np.linspace((z_range[0] - p0[2]) / a[2], (z_range[1] - p0[2]) / a[2], 2)
            else:
                ks = np.array([-0.5, 0.5])
        else:
            ks = np.array([0.0, spec.length_m])
        ring = np.outer(np.cos(theta), u) + np.outer(np.sin(theta), v)
        pts = p0[None, None, :] + ks[:, None, None] * a + r * ring[None, :, :]
        ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], **style)
        if isinstance(spec, CapsuleObstacle):
            phi = np.linspace(0.0, np.pi / 2, 8)
            for end, sign in ((p0, -1.0), (p0 + a * spec.length_m, 1.0)):
                cap = (
                    end[None, None, :]
                    + r * np.cos(phi)[:, None, None] * ring[None, :, :]
                    + sign * r * np.sin(phi)[:, None, None] * a
                )
                ax.plot_surface(cap[..., 0], cap[..., 1], cap[..., 2], **style)


def _obstacle_extent(spec: SphereObstacle | ColumnObstacle | CapsuleObstacle) -> FloatArray:
    """Corner points bounding an obstacle (an infinite column only in its cross-section)."""
    r = spec.radius_m
    if isinstance(spec, SphereObstacle):
        c = np.array(spec.center_m)
        return np.vstack([c - r, c + r])
    p0 = np.array(spec.point_m)
    if isinstance(spec, ColumnObstacle):  # unbounded along its axis: only the cross-section
        a = np.abs(np.array(spec.axis)) / np.linalg.norm(spec.axis)
        pad = r * np.sqrt(np.clip(1.0 - a * a, 0.0, 1.0))
        return np.vstack([p0 - pad, p0 + pad])
    end = p0 + np.array(spec.axis) / np.linalg.norm(spec.axis) * spec.length_m
    return np.vstack([np.minimum(p0, end) - r, np.maximum(p0, end) + r])


def _fig5(result: ArmResult, out_dir: Path) -> Path:
    fig = new_figure(figsize=(12.0, 6.0))[0]
    fig.clf()
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    p = result.ee_position_m
    goal = np.array(result.scenario.task.goal_m)
    n = result.q.shape[1]
    extent = [p, goal[None, :]] + [_obstacle_extent(o) for o in result.scenario.obstacles]
    watched = [(j, o) for j, o in enumerate(result.scenario.obstacles) if o.link not in (-1, n)]
    extent += [result.obstacle_points_m[:, j] for j, _ in watched]
    points = np.vstack(extent)
    lo = points.min(axis=0) - 0.05
    hi = points.max(axis=0) + 0.05
    lo[2] = min(lo[2], float(p[:, 2].min()) - 0.15)
    hi[2] = max(hi[2], float(p[:, 2].max()) + 0.15)
    _draw_obstacles(ax, result, (float(lo[2]), float(hi[2])))
    ax.plot(*p.T, color=MODE_COLORS["free"], label="end effector (mode 1)")
    avoid = result.mode != 1
    if np.any(avoid):
        masked = np.where(avoid[:, None], p, np.nan)
        ax.plot(*masked.T, color=MODE_COLORS["avoid"], linewidth=2.5, label="frozen (mode > 1)")
    for j, spec in watched:
        path = result.obstacle_points_m[:, j]
        ax.plot(*path.T, ":", color="0.4", label=f"link {spec.link} point ({spec.name})")
    ax.scatter(*p[0], color="k", marker="o", label="start")
    ax.scatter(*goal, color="tab:green", marker="*", s=120, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.view_init(elev=35, azim=-120)
    ax.set_title("end-effector trajectory (cf. Fig. 5)")
    ax.legend(loc="upper right", fontsize=8)
    _top_view(fig.add_subplot(1, 2, 2), result, lo, hi)
    fig.suptitle(result.scenario.name)
    return save_figure(fig, out_dir / "fig5_trajectory.png")


def plot_top_view(
    result: ArmResult,
    *,
    ax: Any = None,
    lo: FloatArray | None = None,
    hi: FloatArray | None = None,
) -> Any:
    """The end-effector path and the obstacles seen from above (x-y); returns the axes.

    Args:
        result: The run.
        ax: Axes to draw into (None: a new figure).
        lo, hi: Corners of the shown box [m], shape (>= 2,) (None: the path's extent).
    """
    ax = _axes(ax)
    p_all = result.ee_position_m
    lo = p_all.min(axis=0) - 0.1 if lo is None else lo
    hi = p_all.max(axis=0) + 0.1 if hi is None else hi
    _top_view(ax, result, lo, hi)
    return ax


def _top_view(ax: Any, result: ArmResult, lo: FloatArray, hi: FloatArray) -> None:
    """The x-y plane seen from above: vertical columns appear as their safe circles."""
    theta = np.linspace(0.0, 2.0 * np.pi, 100)
    for spec in result.scenario.obstacles:
        if isinstance(spec, SphereObstacle):
            c = spec.center_m
        elif abs(spec.axis[2]) / float(np.linalg.norm(spec.axis)) > 0.99:
            c = spec.point_m  # vertical column or capsule: a circle from above
        else:
            continue
        ax.fill(
            c[0] + spec.radius_m * np.cos(theta),
            c[1] + spec.radius_m * np.sin(theta),
            color="tab:red",
            alpha=0.25,
            linewidth=0,
        )
        ax.annotate(spec.name, (c[0], c[1]), ha="center", fontsize=8)
    p = result.ee_position_m
    ax.plot(p[:, 0], p[:, 1], color=MODE_COLORS["free"], label="mode 1")
    masked = np.where((result.mode != 1)[:, None], p, np.nan)
    ax.plot(masked[:, 0], masked[:, 1], color=MODE_COLORS["avoid"], linewidth=2.5, label="frozen")
    goal = result.scenario.task.goal_m
    ax.plot(p[0, 0], p[0, 1], "ko", label="start")
    ax.plot(goal[0], goal[1], "*", color="tab:green", markersize=12, label="goal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("seen from above (x-y plane)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")


def _axes(ax: Any) -> Any:
    if ax is None:
        _, ax = new_figure()
    return ax


def plot_equality_error(result: ArmResult, *, ax: Any = None) -> Any:
    """Position error per axis [m] and the FOV error [-] over time; returns the axes."""
    ax = _axes(ax)
    t, err = result.time_s, result.equality_error
    for i, label in enumerate(("x", "y", "z")):
        ax.plot(t, err[:, i], label=f"position error {label} [m]")
    ax.plot(t, np.linalg.norm(err[:, 3:], axis=1), "k--", label="FOV error [-]")
    ax.axhline(0.0, color="0.7", linewidth=0.8)
    ax.set_ylabel("equality task error")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_modes(result: ArmResult, *, ax: Any = None) -> Any:
    """The active mode over time (1: all free); returns the axes."""
    ax = _axes(ax)
    ax.step(result.time_s, result.mode, where="post", color=MODE_COLORS["avoid"])
    ax.set_ylabel("active mode")
    ax.set_title("mode = 1 + sum of 2^k over frozen set-based tasks k (1: all free)", fontsize=8)
    ax.set_yticks(sorted(set(result.mode.tolist()) | {1}))
    return ax


def plot_set_task(result: ArmResult, task: int | str, *, ax: Any = None) -> Any:
    """One set-based task's value, its frozen stretches and its bounds; returns the axes.

    Args:
        result: The run.
        task: Index (stack order) or name of the set-based task.
        ax: Axes to draw into (None: a new figure).
    """
    j = result.set_names.index(task) if isinstance(task, str) else int(task)
    name = result.set_names[j]
    ax = _axes(ax)
    t = result.time_s
    ax.plot(t, result.set_values[:, j], color=MODE_COLORS["free"], label=name)
    frozen = np.where(result.frozen[:, j], result.set_values[:, j], np.nan)
    ax.plot(t, frozen, color=MODE_COLORS["avoid"], linewidth=2.5, label="frozen")
    values = result.set_values[:, j]
    span = float(values.max() - values.min()) + 1e-3
    shown = [float(values.min()), float(values.max())]
    for bound in (result.set_lower[j], result.set_upper[j]):
        # Draw a bound when it is finite and near the data (a +-180 deg joint limit
        # far from the motion would squash the curve).
        if np.isfinite(bound) and min(abs(bound - v) for v in shown) < 2.0 * span:
            bound_label = "bound" if len(shown) == 2 else None
            ax.axhline(bound, color=MODE_COLORS["bound"], linestyle="--", label=bound_label)
            shown.append(float(bound))
    ax.set_ylim(min(shown) - 0.08 * span, max(shown) + 0.08 * span)
    unit = "[m]" if result.is_obstacle[j] else "[rad]"
    ax.set_ylabel(f"{name} {unit}")
    ax.legend(fontsize=7, loc="best")
    return ax


def _fig6(result: ArmResult, out_dir: Path) -> Path:
    k = len(result.set_names)
    fig, axes = new_figure(
        2 + k, 1, figsize=(7.0, 1.9 * (2 + k)), sharex=True, layout="constrained"
    )
    plot_equality_error(result, ax=axes[0])
    plot_modes(result, ax=axes[1])
    for j in range(k):
        plot_set_task(result, j, ax=axes[2 + j])
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{result.scenario.name}: tasks and modes (cf. Fig. 6)")
    return save_figure(fig, out_dir / "fig6_tasks.png")


def _gif(result: ArmResult, out_dir: Path) -> Path:
    fig = new_figure(figsize=(5.0, 5.0))[0]
    fig.clf()
    ax = fig.add_subplot(projection="3d")
    frames = result.frames_m
    lo = frames.reshape(-1, 3).min(axis=0) - 0.1
    hi = frames.reshape(-1, 3).max(axis=0) + 0.1
    _draw_obstacles(ax, result, (float(lo[2]), float(hi[2])))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.view_init(elev=30, azim=-120)
    (arm_line,) = ax.plot([], [], [], "o-", color="0.3", linewidth=3)
    (trail,) = ax.plot([], [], [], color=MODE_COLORS["free"])
    title = ax.set_title("")
    index = np.linspace(0, frames.shape[0] - 1, GIF_FRAMES).astype(int)

    def update(frame: int) -> Any:
        i = int(index[frame])
        arm_line.set_data_3d(*frames[i].T)
        trail.set_data_3d(*result.ee_position_m[: i + 1].T)
        title.set_text(f"t = {result.time_s[i]:.1f} s, mode {int(result.mode[i])}")
        return arm_line, trail

    return write_gif(fig, update, GIF_FRAMES, out_dir / "animation.gif", fps=12, dpi=70)


def write_figures(result: ArmResult, out_dir: Path, *, animate: bool) -> list[Path]:
    """Write ``fig5_trajectory.png``, ``fig6_tasks.png`` and (animate) ``animation.gif``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_fig5(result, out_dir), _fig6(result, out_dir)]
    if animate:
        paths.append(_gif(result, out_dir))
    return paths
