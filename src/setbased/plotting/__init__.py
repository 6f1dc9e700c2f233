"""Figures and GIF animations, rendered headless (Agg)."""

from setbased.plotting.style import MODE_COLORS, new_figure, save_figure, write_gif

__all__ = ["MODE_COLORS", "new_figure", "save_figure", "write_gif"]
