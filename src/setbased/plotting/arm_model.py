"""Figures of a model-file arm run: per-pair task and mode plots (paper Fig. 6 style) for
every pair that was ever frozen, the whole-body clearance, and an animation rendered by
MuJoCo's offscreen renderer (``MUJOCO_GL=egl`` headless), or by matplotlib without GL."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from setbased.plotting.style import MODE_COLORS, new_figure, save_figure, write_gif
from setbased.sim.arm_model import MjArmResult

__all__ = ["plot_clearance", "plot_pair", "write_animation", "write_figures"]

log = logging.getLogger(__name__)

#: Frames of the animation.
GIF_FRAMES = 60


def plot_pair(result: MjArmResult, pair: int, *, ax: Any = None) -> Any:
    """One pair's distance (measured at q, and as the controller saw it) with its safe
    distance, frozen intervals shaded (the paper's task-and-mode plot)."""
    if ax is None:
        _, ax = new_figure(figsize=(7.0, 3.0))
    t = result.time_s
    safe = result.safe_distance_m[pair]
    ax.plot(t, result.clearance_m[:, pair] + safe, color=MODE_COLORS["free"], label="distance at q")
    seen = result.controller_distance_m[:, pair]
    ax.plot(t, seen, color="tab:orange", linestyle="--", linewidth=0.8, label="controller (q_des)")
    ax.axhline(safe, color=MODE_COLORS["bound"], linestyle=":", label="safe distance")
    frozen = result.frozen[:, pair]
    if np.any(frozen):
        ax.fill_between(
            t,
            0,
            1,
            where=frozen,
            transform=ax.get_xaxis_transform(),
            color=MODE_COLORS["avoid"],
            alpha=0.15,
            label="frozen (mode 2)",
        )
    top = float(np.nanmax(np.minimum(seen, safe + 0.3))) if np.any(np.isfinite(seen)) else safe
    ax.set_ylim(min(0.0, float(np.min(result.clearance_m[:, pair] + safe))), max(top, safe) + 0.02)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title(result.pair_names[pair])
    ax.legend(loc="upper right", fontsize=7)
    return ax


def plot_clearance(result: MjArmResult, *, ax: Any = None) -> Any:
    """Whole-body minimum clearance (every pair, measured by MuJoCo at q) and the mode."""
    if ax is None:
        _, ax = new_figure(figsize=(7.0, 3.0))
    t = result.time_s
    obstacle = np.array([k == "obstacle" for k in result.pair_kinds])
    if np.any(obstacle):
        ax.plot(t, np.min(result.clearance_m[:, obstacle], axis=1), label="robot vs obstacles")
    if np.any(~obstacle):
        ax.plot(t, np.min(result.clearance_m[:, ~obstacle], axis=1), label="self pairs")
    ax.axhline(0.0, color=MODE_COLORS["bound"], linestyle=":", label="safe distance")
    frozen = np.any(result.frozen, axis=1)
    if np.any(frozen):
        ax.fill_between(
            t,
            0,
            1,
            where=frozen,
            transform=ax.get_xaxis_transform(),
            color=MODE_COLORS["avoid"],
            alpha=0.15,
            label="a pair frozen",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("clearance (distance - safe) [m]")
    ax.set_title(f"{result.scenario.name}: whole-body clearance ({result.scenario.model.plant})")
    ax.legend(loc="upper right", fontsize=7)
    return ax


def _render_frames(result: MjArmResult, frames: list[int]) -> list[Any] | None:
    try:
        import mujoco

        from setbased.sim.arm_model_scene import build_scene

        scene = build_scene(result.scenario)
        model = scene.arm.model
        data = mujoco.MjData(model)
        renderer = mujoco.Renderer(model, height=360, width=480)
    except Exception as exc:  # no GL context on this machine: fall back to matplotlib
        log.info("MuJoCo renderer unavailable (%s); animating with matplotlib", exc)
        return None
    camera = mujoco.MjvCamera()
    pts = result.body_positions_m[:, 1:].reshape(-1, 3)
    camera.lookat[:] = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    camera.distance = 1.6 * float(np.max(pts.max(axis=0) - pts.min(axis=0))) + 0.8
    camera.azimuth, camera.elevation = 135.0, -25.0
    images = []
    try:
        for k in frames:
            data.qpos[:] = scene.arm.qpos0
            data.qpos[scene.arm.qpos_adr] = result.q[k]
            data.mocap_pos[:] = result.mocap_positions_m[k]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return images


def write_animation(result: MjArmResult, path: Path) -> Path:
    """A GIF of the run: MuJoCo's renderer, or a matplotlib side view without GL."""
    T = result.time_s.shape[0]
    frames = sorted(set(np.linspace(0, T - 1, min(GIF_FRAMES, T)).astype(int).tolist()))
    images = _render_frames(result, frames)
    if images is not None:
        from PIL import Image

        pictures = [Image.fromarray(img) for img in images]
        pictures[0].save(path, save_all=True, append_images=pictures[1:], duration=66, loop=0)
        return path
    fig, ax = new_figure(figsize=(5.0, 5.0))
    pts = result.body_positions_m
    (line,) = ax.plot([], [], "o-", color=MODE_COLORS["free"])
    ax.set_xlim(float(np.min(pts[..., 0])) - 0.2, float(np.max(pts[..., 0])) + 0.2)
    ax.set_ylim(float(np.min(pts[..., 2])) - 0.2, float(np.max(pts[..., 2])) + 0.2)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")

    def update(i: int) -> Any:
        k = frames[i]
        line.set_data(pts[k, 1:, 0], pts[k, 1:, 2])
        line.set_color(MODE_COLORS["avoid"] if np.any(result.frozen[k]) else MODE_COLORS["free"])
        return (line,)

    return write_gif(fig, update, len(frames), path)


def write_figures(result: MjArmResult, out_dir: Path, *, animate: bool = False) -> list[Path]:
    """``clearance.png``, ``pair_<k>.png`` for every pair ever frozen, and optionally
    ``animation.gif``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = new_figure(figsize=(7.0, 3.0))
    plot_clearance(result, ax=ax)
    files = [save_figure(fig, out_dir / "clearance.png")]
    ever = np.flatnonzero(np.any(result.frozen, axis=0))
    if ever.size:
        fig, axes = new_figure(len(ever), 1, figsize=(7.0, 2.4 * len(ever)), squeeze=False)
        for row, pair in zip(axes[:, 0], ever):
            plot_pair(result, int(pair), ax=row)
        fig.tight_layout()
        files.append(save_figure(fig, out_dir / "frozen_pairs.png"))
    if animate:
        files.append(write_animation(result, out_dir / "animation.gif"))
    return files
