"""Headless figure helpers shared by all platforms (matplotlib Agg; never plt.show())."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.animation import FuncAnimation, PillowWriter

__all__ = ["MODE_COLORS", "new_figure", "save_figure", "write_gif"]

#: Colours used for modes across platforms: path following / free vs. avoidance / frozen.
MODE_COLORS = {"free": "tab:blue", "avoid": "tab:red", "path": "tab:green", "bound": "k"}


def new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] = (7.0, 5.0), **kw: Any
) -> tuple[Any, Any]:
    """A new figure and axes (``plt.subplots``) with a consistent look."""
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, **kw)
    return fig, axes


@contextlib.contextmanager
def _missing_glyphs_drawn_as_boxes() -> Iterator[None]:
    """A name in a script the font lacks (CJK, emoji) is drawn as a box, not warned about:
    the library is silent (warnings would break the CLI's one-line contract)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"Glyph \d+ .*missing from", category=UserWarning)
        yield


def save_figure(fig: Any, path: Path, *, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG and close it (also when saving fails)."""
    try:
        with _missing_glyphs_drawn_as_boxes():
            fig.savefig(path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def write_gif(
    fig: Any,
    update: Callable[[int], Any],
    n_frames: int,
    path: Path,
    *,
    fps: int = 15,
    dpi: int = 80,
) -> Path:
    """Animate ``fig`` by calling ``update(frame)`` and write a GIF with Pillow (no ffmpeg)."""
    anim = FuncAnimation(fig, update, frames=n_frames, blit=False, repeat=False)
    try:
        with _missing_glyphs_drawn_as_boxes():
            anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    finally:
        plt.close(fig)
    return path
