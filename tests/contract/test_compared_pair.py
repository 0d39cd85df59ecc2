"""Comparisons by name: the claims compare the config's [compare] pair, whatever the labels."""

from __future__ import annotations

import json

import pytest

from embevo.analysis.report import build_report, markdown
from embevo.cli.main import main
from embevo.errors import EmbevoError
from embevo.experiment import comparison
from embevo.experiment.comparison import compared_labels
from embevo.experiment.store import Store

TINY = """name = "tiny"
seed = 5
runs = 2
slots = 24
recovery_steps = 5
evaluation_steps = 5
[validation]
top = 6
steps = 10
[algorithms.cma]
type = "cma-es"
popsize = 4
[algorithms.restart]
type = "restart"
restart_after = 2
"""


def _config(compare=None, labels=("online", "restart")):
    data = {"algorithms": {label: {"type": "restart"} for label in labels}}
    return data if compare is None else {**data, "compare": compare}


def test_the_pair_is_the_config_s_and_the_paper_s_by_default():
    assert compared_labels(_config()) == ("online", "restart")
    pair = {"baseline": "cma", "challenger": "restart"}
    assert compared_labels(_config(pair, ("restart", "cma"))) == ("cma", "restart")


@pytest.mark.parametrize(
    "config,message",
    [
        (
            _config(labels=("cma", "restart")),
            r"compare baseline = 'online', challenger = 'restart' by default, and the config has"
            r" no \[algorithms.online\] table \(its algorithms: cma, restart\); set \[compare\]",
        ),
        (
            _config({"baseline": "cma", "challenger": "mine"}, ("cma", "restart")),
            r"\[compare\] baseline = 'cma', challenger = 'mine' names no \[algorithms.mine\] table",
        ),
        (
            _config({"baseline": "restart", "challenger": "restart"}),
            r"are both 'restart'; the claims compare two different algorithms",
        ),
    ],
)
def test_a_pair_the_config_lacks_is_named(config, message):
    with pytest.raises(EmbevoError, match=message):
        compared_labels(config)


@pytest.fixture
def config(tmp_path):
    pytest.importorskip("cma")
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_a_sweep_without_the_pair_is_refused_before_it_runs(tmp_path, config, capsys):
    out = tmp_path / "s"
    argv = ["sweep", str(config), "--grid", "sensor_noise=0,0.05", "--seeds", "2"]
    assert main([*argv, "--out", str(out), "--quiet"]) == 2
    assert "tiny.toml: the claims compare baseline = 'online'" in capsys.readouterr().err
    assert not out.exists()


def test_cma_against_restart_gets_claims(tmp_path, config, monkeypatch):
    pair = {"baseline": "cma", "challenger": "restart"}
    config.write_text(TINY + '[compare]\nbaseline = "cma"\nchallenger = "restart"\n')
    out = tmp_path / "s"
    argv = ["sweep", str(config), "--grid", "sensor_noise=0,0.05", "--seeds", "2"]
    assert main([*argv, "--out", str(out), "--quiet", "--margin-abs", "1"]) == 0
    sweep = json.loads((out / "sweep.json").read_text())
    assert sweep["compared"] == pair
    assert len(sweep["cells"]) == 2
    for cell in sweep["cells"]:
        hall = cell["claims"]["larger_hall_of_fame"]
        assert hall["verdict"] in ("holds", "refuted", "inconclusive")
        assert hall["ratio_mean"] is not None and hall["of"] == 2
    text = (out / "report.md").read_text()
    assert "The claims compare `restart` with `cma`" in text
    assert "ratio restart/cma lies" in text and "(restart minus cma)" in text
    with Store(out / "cells" / "0000" / "seed-5") as store:  # one experiment's report
        report = build_report(store)
        assert report["compared"] == pair and report["hall_of_fame_ratio"] is not None
        assert "| ratio restart / cma |" in markdown(report, [])
        # without the pair (the stored config as one made before [compare] said it): a
        # message, no claims about another pair
        monkeypatch.setattr(comparison, "compare_table", lambda config: comparison.DEFAULT)
        report = build_report(store)
    assert report["compared"] is None and "hall_of_fame_ratio" not in report
    assert "No claims: the claims compare baseline = 'online'" in markdown(report, [])
