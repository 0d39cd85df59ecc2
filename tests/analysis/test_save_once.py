"""`plots._save` draws a figure of fixed margins once, its titles fixed at the top of the
axes, and writes the same PNG as `savefig` with matplotlib's own title placement; where
that placement would move a title (an offset text beneath it), it is used."""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from embevo.analysis import plots


def _figure(offset: bool) -> plt.Figure:
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 5))
    y = np.linspace(0, 1, 50) + (1e5 if offset else 0)  # 1e5 + small: a "+1e5" above
    top.plot(np.arange(50), y)
    bottom.plot(np.arange(50), -np.arange(50.0))
    top.set_title("run 3 (the longest champion reign)", loc="left")
    top.set_ylabel("champion fitness")
    bottom.set_xlabel("evaluation slot")
    return fig


def _reference(fig: plt.Figure, path: Path) -> np.ndarray:
    """The figure written by `savefig` with the titles placed by matplotlib."""
    fig.set_dpi(plots.DPI)
    plots.DYNAMICS.apply(fig)
    fig.savefig(path, dpi=plots.DPI, pil_kwargs=plots.PNG)
    plt.close(fig)
    return np.asarray(Image.open(path))


def test_a_title_fixed_at_the_top_draws_the_same_pixels(tmp_path):
    expected = _reference(_figure(offset=False), tmp_path / "ref.png")
    fig = _figure(offset=False)
    plots._save(fig, tmp_path / "new.png", plots.DYNAMICS)
    assert not fig.axes[0]._autotitlepos  # fixed: matplotlib did not place it
    assert np.array_equal(np.asarray(Image.open(tmp_path / "new.png")), expected)
    assert Image.open(tmp_path / "new.png").info == Image.open(tmp_path / "ref.png").info


def test_a_title_above_an_offset_text_is_placed_by_matplotlib(tmp_path):
    expected = _reference(_figure(offset=True), tmp_path / "ref.png")
    fig = _figure(offset=True)
    plots.DYNAMICS.apply(fig)
    fixed = plots._fixed_titles(fig)
    fig.canvas.draw()
    assert fixed == [fig.axes[0]] and not plots._titles_clear(fig, fixed)  # on "+1e5"
    plt.close(fig)
    plots._save(_figure(offset=True), tmp_path / "new.png", plots.DYNAMICS)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "new.png")), expected)
