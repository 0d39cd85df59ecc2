"""The sweep heatmap paints no inconclusive cell, and the validation axis says its sum."""

import numpy as np

from embevo.analysis.claim_figures import _heatmap, heatmap_cells
from embevo.analysis.learning_curves import validation_label
from embevo.experiment.config import paper_config


def _cell(noise: float, after: int, effect: float | None, verdict: str) -> dict:
    claim = {"effect": effect, "ci95": None if effect is None else [effect - 1, effect + 1]}
    return {
        "params": {"sensor_noise": noise, "restart_after": after},
        "claims": {"no_validation_loss": {**claim, "verdict": verdict}},
    }


SWEEP = {
    "grid": {"sensor_noise": [0.0, 0.1], "restart_after": [3, 7]},
    "cells": [
        _cell(0.0, 3, -4.0, "refuted"),
        _cell(0.0, 7, -1.0, "inconclusive"),
        _cell(0.1, 3, 2.5, "holds"),
        _cell(0.1, 7, None, "inconclusive"),
    ],
}
KEYS = ["sensor_noise", "restart_after"]


def test_an_inconclusive_or_empty_cell_is_masked_and_a_decided_one_painted():
    shown, marks = heatmap_cells(SWEEP, KEYS, "no_validation_loss", "effect")
    assert shown.mask.tolist() == [[False, True], [False, True]]
    assert shown[0, 0] == -4.0 and shown[1, 0] == 2.5
    assert marks[0][1].endswith("inconclusive")  # the text still says what it was
    assert marks[1][1] == ""


def test_the_colour_scale_spans_the_decided_cells_only(tmp_path):
    # the inconclusive -1.0 cell must not set the scale; a grid of only inconclusive cells
    # still draws (grey everywhere) with its colour bar labelled
    shown, _ = heatmap_cells(SWEEP, KEYS, "no_validation_loss", "effect")
    assert np.max(np.abs(shown.compressed())) == 4.0
    undecided = {**SWEEP, "cells": [_cell(0.0, 3, -1.0, "inconclusive")]}
    shown, _ = heatmap_cells(undecided, KEYS, "no_validation_loss", "effect")
    assert shown.compressed().size == 0
    path = _heatmap(undecided, KEYS, "no_validation_loss", "effect", "effect", tmp_path / "h.png")
    assert path.stat().st_size > 0


def test_the_validation_axis_names_the_steps_summed_and_the_maximum():
    config = paper_config()
    label = validation_label(config)
    steps = config["validation"]["steps"]
    assert f"sum over {steps:,} steps" in label and f"max {steps:,}" in label
