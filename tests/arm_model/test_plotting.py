"""Figures of a model-file arm run: frozen pairs, clearance, animation (renderer or fallback)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from PIL import Image

from setbased.plotting import arm_model as plots
from setbased.plotting.style import new_figure
from setbased.scenarios import load_scenario
from setbased.sim import arm_model


@pytest.fixture(scope="module")
def result() -> arm_model.MjArmResult:
    sc = load_scenario("arm7-shelf").model_copy(update={"duration_s": 1.2})
    return arm_model.simulate(sc)


def test_figures_and_both_animation_paths(
    result: arm_model.MjArmResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(plots, "GIF_FRAMES", 3)
    files = plots.write_figures(result, tmp_path / "auto", animate=True)
    names = {f.name for f in files}
    assert {"clearance.png", "frozen_pairs.png", "animation.gif"} <= names
    with Image.open(tmp_path / "auto" / "animation.gif") as gif_auto:
        assert gif_auto.n_frames == 3
    monkeypatch.setattr(plots, "_render_frames", lambda *_: None)  # no GL: matplotlib
    gif = plots.write_animation(result, tmp_path / "fallback.gif")
    with Image.open(gif) as gif_mpl:
        assert gif_mpl.n_frames == 3


def test_plot_functions_accept_an_axis(result: arm_model.MjArmResult) -> None:
    fig, axes = new_figure(2, 1)
    assert plots.plot_clearance(result, ax=axes[0]) is axes[0]
    frozen = int(result.frozen.any(axis=0).nonzero()[0][0])
    assert plots.plot_pair(result, frozen, ax=axes[1]) is axes[1]
    plt.close(fig)
