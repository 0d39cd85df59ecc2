"""`embevo check`: every shipped algorithm passes; each broken one fails the named check."""

from __future__ import annotations

import re

import pytest

from embevo.cli.main import main
from embevo.core.online import HallOfFameEntry, RestartOnline
from embevo.experiment import contract_check
from embevo.experiment.contract_check import check_algorithm

CHECKS = ["construct", "ask/tell", "genome", "events", "determinism", "hall of fame", "checkpoint"]


@pytest.mark.parametrize(
    "type_name",
    ["online", "restart", "mu-plus-one", "medea", "plugin_algos:Hill", "plugin_algos:Saving"],
)
def test_every_shipped_algorithm_passes(type_name):
    findings = check_algorithm(type_name, n_genes=6, slots=80)
    assert [f.check for f in findings] == CHECKS
    assert [f.detail for f in findings if not f.ok] == []


@pytest.mark.parametrize("peer", ["cma-es", "nevergrad"])
def test_the_peers_pass(peer):
    pytest.importorskip("cma" if peer == "cma-es" else "nevergrad")
    findings = check_algorithm(peer, n_genes=4, slots=40)
    assert [f.detail for f in findings if not f.ok] == []


@pytest.mark.parametrize(
    "name,check,message",
    [
        ("Short", "genome", r"returned 5 genes at slot 0; expected 6 \(n_genes\)"),
        ("NaNGene", "genome", r"NaN or infinite gene at slot 10 \(gene 2\)"),
        ("Bounded", "genome", r"outside its declared range \[gene_min, gene_max\] = \[-1.0, 1.0\]"),
        ("Boasting", "events", r"returned 'better' at slot \d+; expected one of initial, adopted"),
        ("Eager", "events", r"'reevaluated' at slot 0 but no champion reigns"),
        (
            "Crashing",
            "ask/tell",
            r"tell\(\) raised KeyError: 'missing' \(at plugin_algos.py:\d+\) at slot 4",
        ),
        (
            "Global",
            "determinism",
            r"same seed differ at slot 1 .*draw every random number from `seed`",
        ),
        ("Forgetful", "checkpoint", r"after 40 slots, it went on differently at slot 4\d"),
        ("NotJson", "checkpoint", r"state_dict\(\) is not JSON-able"),
        ("NoTell", "construct", r"NoTell has no tell\(\)"),
    ],
)
def test_each_broken_algorithm_fails_the_check_it_breaks(name, check, message):
    findings = check_algorithm(f"plugin_algos:{name}", n_genes=6, slots=80)
    failed = {f.check: f.detail for f in findings if f.ok is False}
    assert check in failed, findings
    assert re.search(message, failed[check]), failed[check]
    if check in ("genome", "events"):  # what rests on them is skipped, not failed again
        assert set(failed) == {check}
        skipped = [f.check for f in findings if f.ok is None]
        assert skipped == ["hall of fame", "checkpoint"]


class WrongHall(RestartOnline):
    """A full Algorithm whose closed entries have the wrong genome length."""

    def take_closed(self):
        return [HallOfFameEntry(e.genome[:-1], *e[1:]) for e in super().take_closed()]


def test_a_broken_hall_of_fame_is_named(monkeypatch):
    monkeypatch.setitem(contract_check.ALGORITHMS, "wrong-hall", WrongHall)
    monkeypatch.setattr(
        contract_check.algorithms,
        "make",
        lambda type_name, params, **kw: WrongHall(n_genes=kw["n_genes"], seed=kw["seed"]),
    )
    findings = {f.check: f for f in check_algorithm("wrong-hall", n_genes=6, slots=60)}
    assert not findings["hall of fame"].ok
    assert "has 5 genes; expected 6" in findings["hall of fame"].detail
    assert all(f.ok for name, f in findings.items() if name != "hall of fame")


def test_the_command_prints_each_check_and_exits_1_on_a_failure(capsys):
    assert main(["check", "plugin_algos:Boasting", "--n-genes", "6", "--slots", "50"]) == 1
    out = capsys.readouterr().out
    assert "  ok    genome: 6 finite genes in every slot" in out
    assert "  FAIL  events: tell() returned 'better'" in out
    assert "  skip  hall of fame: skipped: needs events" in out
    assert out.rstrip().endswith("1 of 7 checks failed: events")
    assert main(["check", "plugin_algos:Hill", "--set", "step=0.2", "--slots", "50"]) == 0
    assert capsys.readouterr().out.rstrip().endswith("all 7 checks passed")


def test_bad_input_is_one_line(capsys):
    assert main(["check", "nothing-like-this"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("embevo check: error: type 'nothing-like-this': expected one of online")
    assert main(["check", "plugin_algos:Hill", "--set", "step=-"]) == 1  # a string step breaks it
    assert "FAIL  ask/tell: ask() raised TypeError" in capsys.readouterr().out
