"""Figures of multi-agent unicycle runs, after the paper's Fig. 16-19.

* ``trajectories.png`` (Fig. 16/18): arena, paths (green), each agent's trajectory dashed while
  path following and solid while avoiding, a snapshot at the closest approach with R_m circles,
  agent indices in black and, for avoiding agents, the active obstacle's index in red.
* ``distances.png`` (Fig. 17/19): pair distances against R_s and R_m (top) and each agent's
  mode over time (0 = path following, otherwise the active obstacle's number).
* ``animation.gif`` (``animate=True``): about 60 frames of the run.

Agents are numbered from 1 in the figures, as in the paper (index 0 in arrays is agent 1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from setbased.plotting.style import MODE_COLORS, new_figure, save_figure, write_gif
from setbased.sim.unicycle import UnicycleResult
from setbased.unicycle.kernel import PATH_FOLLOWING

__all__ = [
    "plot_distances",
    "plot_modes",
    "plot_trajectories",
    "write_animation",
    "write_figures",
]

#: Above this many agents the figures switch to their swarm form (no per-agent detail).
DETAIL_MAX_AGENTS = 12


def _colors(n: int) -> list[Any]:
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10" if n <= 10 else "viridis")
    return [cmap(k % 10) if n <= 10 else cmap(k / max(n - 1, 1)) for k in range(n)]


def _draw_arena(ax: Any, result: UnicycleResult) -> None:
    s = result.setup
    if s.robotarium:
        (x0, x1), (y0, y1) = s.preset.robot.arena_x_m, s.preset.robot.arena_y_m
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.3", lw=1.0)
    for path in s.paths:
        pts = path.points(np.linspace(path.theta_start, path.theta_end, 200))
        ax.plot(pts[:, 0], pts[:, 1], color=MODE_COLORS["path"], lw=1.2, alpha=0.8)


def _axes(ax: Any, figsize: tuple[float, float]) -> Any:
    if ax is not None:
        return ax
    _, new = new_figure(figsize=figsize)
    return new


def plot_trajectories(result: UnicycleResult, *, ax: Any = None) -> Any:
    """Fig. 16/18: arena, paths, trajectories (dashed following, solid avoiding), snapshot.

    Args:
        result: A recorded run.
        ax: Matplotlib axes to draw into (None: a new figure).

    Returns:
        The axes.
    """
    s = result.setup
    n = s.n_agents
    ax = _axes(ax, (8.0, 5.4))
    _draw_arena(ax, result)
    colors = _colors(n)
    xy = result.poses[:-1, :2]
    avoiding = result.active != PATH_FOLLOWING
    for a in range(n):
        for mask, style in ((~avoiding[:, a], "--"), (avoiding[:, a], "-")):
            x = np.where(mask, xy[:, 0, a], np.nan)
            y = np.where(mask, xy[:, 1, a], np.nan)
            ax.plot(x, y, style, color=colors[a], lw=1.4 if n <= DETAIL_MAX_AGENTS else 0.6)
    if n <= DETAIL_MAX_AGENTS:
        k = int(np.argmin(result.min_pair_distance_m[:-1]))
        pose = result.poses[k]
        for a in range(n):
            ax.add_patch(_circle(pose[:2, a], s.params.mode_radius_m, "k", ":"))
            ax.add_patch(_circle(pose[:2, a], 0.5 * s.preset.robot.diameter_m, colors[a], "-"))
            ax.annotate(str(a + 1), pose[:2, a], ha="center", va="center", fontsize=9)
            if result.active[k, a] != PATH_FOLLOWING:
                o = int(result.active[k, a])
                ax.annotate(
                    str(o + 1), pose[:2, o] + 0.06, color="red", fontsize=10, fontweight="bold"
                )
        ax.set_title(
            f"{s.name}: trajectories (dashed: path following, solid: avoiding); "
            f"snapshot t = {result.t_s[k]:.1f} s",
            fontsize=9,
        )
    else:
        ax.set_title(f"{s.name}: {n} agents (dashed: path following, solid: avoiding)", fontsize=9)
    ax.plot(result.poses[0, 0], result.poses[0, 1], "k.", ms=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def _trajectories(result: UnicycleResult, path: Path) -> Path:
    ax = plot_trajectories(result)
    return save_figure(ax.figure, path)


def _circle(center: Any, radius: float, color: Any, style: str) -> Any:
    from matplotlib.patches import Circle

    return Circle(
        (float(center[0]), float(center[1])), radius, fill=False, ec=color, ls=style, lw=0.8
    )


def plot_distances(result: UnicycleResult, *, ax: Any = None) -> Any:
    """Fig. 17/19 (top): pair distances against R_s (red) and R_m (dashed).

    Up to 10 pairs every pair; up to ``DETAIL_MAX_AGENTS`` agents each agent's distance to
    its closest higher-priority agent; otherwise the closest pair.

    Args:
        result: A recorded run.
        ax: Matplotlib axes to draw into (None: a new figure).

    Returns:
        The axes.
    """
    s = result.setup
    n = s.n_agents
    detail = n <= DETAIL_MAX_AGENTS
    ax = _axes(ax, (8.0, 3.0))
    t = result.t_s
    if detail and 0 < result.pairs.shape[0] <= 10:
        for col, (i, j) in enumerate(result.pairs):
            ax.plot(t, result.pair_distance_m[:, col], lw=1.0, label=f"{j + 1}-{i + 1}")
        ax.legend(fontsize=7, ncol=min(5, result.pairs.shape[0]), loc="upper right")
    elif detail and result.pairs.shape[0]:
        # many pairs: each agent's distance to its closest higher-priority agent
        for a in range(1, n):
            cols = np.flatnonzero(result.pairs[:, 0] == a)
            ax.plot(t, result.pair_distance_m[:, cols].min(axis=1), lw=1.0, label=f"{a + 1}")
        ax.legend(
            title="agent (to closest higher)",
            fontsize=7,
            title_fontsize=7,
            ncol=4,
            loc="upper right",
        )
    else:
        ax.plot(t, result.min_pair_distance_m, color="k", lw=1.0, label="closest pair")
    ax.axhline(s.params.safe_radius_m, color="red", lw=1.2, label="R_s")
    ax.axhline(s.params.mode_radius_m, color="k", ls="--", lw=1.0, label="R_m")
    top = max(3.0 * s.params.mode_radius_m, s.params.mode_radius_m + 0.1)
    ax.set_ylim(0.0, top)
    ax.set_ylabel("distance [m]")
    ax.set_title(f"{s.name}: distances (R_s red, R_m dashed) and modes", fontsize=9)
    return ax


def plot_modes(result: UnicycleResult, agent: int | None = None, *, ax: Any = None) -> Any:
    """Fig. 17/19 (bottom): an agent's mode (0 = path following, else the active obstacle's
    number, 1-based), or with ``agent=None`` the fraction of agents avoiding.

    Args:
        result: A recorded run.
        agent: 0-based agent index, or None.
        ax: Matplotlib axes to draw into (None: a new figure).

    Returns:
        The axes.
    """
    n = result.setup.n_agents
    ax = _axes(ax, (8.0, 1.6))
    t = result.t_s
    if agent is None:
        frac = np.mean(result.active != PATH_FOLLOWING, axis=1)
        ax.plot(t[:-1], frac, color=MODE_COLORS["avoid"])
        ax.set_ylabel("fraction avoiding")
        return ax
    mode = np.where(result.active[:, agent] == PATH_FOLLOWING, 0, result.active[:, agent] + 1)
    ax.step(t[:-1], mode, where="post", color=MODE_COLORS["avoid"], lw=1.0)
    ax.set_ylim(-0.3, n - 0.7)
    ax.set_yticks(range(n))
    ax.set_ylabel(f"agent {agent + 1}", fontsize=8)
    return ax


def _distances(result: UnicycleResult, path: Path) -> Path:
    n = result.setup.n_agents
    detail = n <= DETAIL_MAX_AGENTS
    rows = 1 + (n - 1 if detail and n > 1 else 1)
    fig, axes = new_figure(rows, 1, figsize=(8.0, 2.2 + 1.0 * rows), sharex=True, squeeze=False)
    plot_distances(result, ax=axes[0, 0])
    if detail:
        for a in range(1, n):
            plot_modes(result, a, ax=axes[a, 0])
    else:
        plot_modes(result, None, ax=axes[1, 0])
    axes[-1, 0].set_xlabel("t [s]")
    return save_figure(fig, path)


def write_animation(result: UnicycleResult, path: Path, *, frames: int = 60) -> Path:
    """Write a GIF of the run with ``frames`` frames (agents red while avoiding)."""
    s = result.setup
    n = s.n_agents
    fig, ax = new_figure(figsize=(6.4, 4.4))
    _draw_arena(ax, result)
    ax.set_aspect("equal")
    xy = result.poses[:, :2]
    pad = s.params.mode_radius_m
    ax.set_xlim(float(np.min(xy[:, 0])) - pad, float(np.max(xy[:, 0])) + pad)
    ax.set_ylim(float(np.min(xy[:, 1])) - pad, float(np.max(xy[:, 1])) + pad)
    dots = ax.scatter(xy[0, 0], xy[0, 1], s=12 if n > DETAIL_MAX_AGENTS else 40)
    title = ax.set_title("")
    steps = result.active.shape[0]
    idx = np.linspace(0, steps - 1, frames).astype(int)

    def update(f: int) -> Any:
        k = int(idx[f])
        dots.set_offsets(xy[k].T)
        avoid = result.active[k] != PATH_FOLLOWING
        dots.set_color([MODE_COLORS["avoid"] if a else MODE_COLORS["free"] for a in avoid])
        title.set_text(f"{s.name}  t = {result.t_s[k]:.1f} s  (red: avoiding)")
        return dots

    return write_gif(fig, update, frames, path, fps=12)


def write_figures(result: UnicycleResult, out_dir: Path, *, animate: bool) -> list[Path]:
    """Write the figures of a run (and the GIF when ``animate``) into ``out_dir``."""
    out = Path(out_dir)
    files = [
        _trajectories(result, out / "trajectories.png"),
        _distances(result, out / "distances.png"),
    ]
    if animate:
        files.append(write_animation(result, out / "animation.gif"))
    return files
