"""A figure kind's fixed layout is kept when its texts fit, and replaced by tight_layout
when one would be cut off (a wide tick label)."""

from pathlib import Path

import matplotlib.pyplot as plt
from PIL import Image

from embevo.analysis import plots


def _figure(ylabels_wide: bool) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 4))
    scale = 1e9 if ylabels_wide else 1.0
    ax.plot([0, 1, 2], [0, 0.5 * scale, 1.0 * scale])
    ax.ticklabel_format(axis="y", style="plain")  # 1000000000, not an offset
    ax.set_ylabel("density")
    ax.set_xlabel("validation fitness")
    return fig


def _laid_out(fig: plt.Figure, path: Path) -> tuple[float, float]:
    seen = {}
    original = plt.close

    def close(figure=None):
        seen["left"], seen["bottom"] = figure.subplotpars.left, figure.subplotpars.bottom
        original(figure)

    plt.close = close
    try:
        plots._save(fig, path, plots.DENSITY)
    finally:
        plt.close = original
    return seen["left"], seen["bottom"]


def test_fitting_texts_keep_the_fixed_layout(tmp_path):
    left, bottom = _laid_out(_figure(False), tmp_path / "a.png")
    assert left == plots.DENSITY.left / 7 and bottom == plots.DENSITY.bottom / 4
    assert Image.open(tmp_path / "a.png").size == (770, 440)


def test_a_text_cut_off_falls_back_to_tight_layout(tmp_path):
    fig = _figure(True)
    plots.DENSITY.apply(fig)
    fig.savefig(tmp_path / "cut.png", dpi=plots.DPI)
    assert not plots._texts_inside(fig)  # the fixed margin cuts "1000000000" off
    left, _ = _laid_out(_figure(True), tmp_path / "b.png")
    assert left > plots.DENSITY.left / 7 + 0.05  # tight_layout's wider margin
    plt.close(fig)
