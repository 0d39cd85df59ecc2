"""reproduce's default --jobs: a pool only when the plan's runs pay for the workers' start-up."""

from embevo.cli import experiment_commands as ec
from embevo.cli.main import build_parser
from embevo.experiment.config import paper_config


def _plan(config, seeds: int) -> dict:
    return {"seeds": list(range(seeds)), "cells": [{"config": config.to_dict()}]}


def test_a_small_plan_runs_in_one_process_a_large_one_on_every_core(monkeypatch) -> None:
    monkeypatch.setattr(ec, "usable_cpus", lambda: 2)
    quick = paper_config(name="paper-quick", runs=3, slots=60, validation={"top": 50})
    assert ec.jobs_for_work(None, _plan(quick, 3)) == 1
    assert ec.jobs_for_work(None, _plan(paper_config(), 1)) == 1  # 0.74 s of runs < 2 starts
    assert ec.jobs_for_work(None, _plan(paper_config(), 10)) == 2
    assert ec.jobs_for_work(2, _plan(quick, 3)) == 2  # as given
    assert ec.jobs_for_work(1, _plan(paper_config(), 10)) == 1


def test_the_default_is_resolved_once_the_plan_is_known() -> None:
    assert build_parser().parse_args(["reproduce", "--quick"]).jobs is None
    assert build_parser().parse_args(["reproduce", "--jobs", "2"]).jobs == 2
