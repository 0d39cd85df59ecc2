"""A reproduce draws each seed's own figures as the seed ends (`SeedDrafts`): its report
and figures are the same files as a report that draws everything at the end."""

import json
import shutil

from embevo.analysis import plots, report
from embevo.analysis.summary import summarise
from embevo.cli.set_runs import run_set
from embevo.experiment import sweep as sets
from embevo.experiment.config import paper_config

SMALL = {"runs": 2, "slots": 20, "recovery_steps": 4, "evaluation_steps": 4}


def _plan(seeds: list[int]) -> dict:
    config = paper_config(validation={"top": 5, "steps": 8}, **SMALL)
    return {
        "kind": "reproduce",
        "seeds": seeds,
        "margin": 0.1,
        "margin_abs": None,
        "grid": {},
        "cells": [{"params": {}, "folder": "", "config": config.to_dict()}],
    }


def _without_times(path):
    data = json.loads(path.read_text())
    data.pop("wall_seconds")
    for seed in data["per_seed"]:
        seed.pop("wall_seconds")
    return data


def test_figures_drawn_as_seeds_end_are_the_files_the_end_draws(tmp_path, monkeypatch):
    early, late = tmp_path / "early", tmp_path / "late"
    plan = _plan([7, 8])
    sets.write_plan(early, plan)
    drafts = report.SeedDrafts(early, plan)
    ended = []

    def on_ended(task):
        ended.append(task.seed)
        drafts.seed_ended(task.seed)

    run_set(early, plan, jobs=1, backend="local", quiet=True, on_ended=on_ended)
    assert ended == [7, 8] and set(drafts.curves) == {7, 8}
    assert {p.name for p in drafts.first_figures} >= {"dynamics-online.png", "learning-curves.png"}
    shutil.copytree(early, late)
    summaries = dict(sets.finished_summaries(early, plan, summarise))[0]

    drawn_at_end = []
    every_figure = plots.all_figures
    monkeypatch.setattr(
        plots, "all_figures", lambda *a, **k: drawn_at_end.append(1) or every_figure(*a, **k)
    )
    report.write_reproduce_report(early, plan, summaries, drafts=drafts)
    assert drawn_at_end == []  # the first seed's figures were the drafts'
    for png in late.glob("*.png"):  # the copied drafts: drawn anew at the end
        png.unlink()
    report.write_reproduce_report(late, plan, summaries)
    assert drawn_at_end == [1]
    pngs = sorted(p.name for p in late.glob("*.png"))
    assert "learning-curves-seeds.png" in pngs
    for name in pngs:
        assert (early / name).read_bytes() == (late / name).read_bytes(), name
    assert _without_times(early / "report.json") == _without_times(late / "report.json")
