"""A board that lies (well-framed lines with NaN, infinities, out-of-range values, genomes
of the wrong length) is a named fault, `BoardLied`, caught before anything is logged or
acknowledged; a lie at FINISH leaves a run that `--resume` finishes."""

import dataclasses
import math
import sys
from pathlib import Path

import pytest
from hil_helpers import SETTINGS

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil import checks
from embevo.hil import protocol as P
from embevo.hil.host import HilHost, SpawnTransport

PROXY = Path(__file__).resolve().parent / "fault_proxy.py"
LIMITS = checks.limits_for(SETTINGS)
GENOME = [0.5] * 18
NAN, INF = math.nan, math.inf


def liar(argv, fault, step=0):
    return [sys.executable, str(PROXY), fault, str(step), "--"] + argv


@pytest.mark.parametrize(
    "values,expected",
    [
        ({"fitness": NAN}, "fitness is nan"),
        ({"fitness": INF}, "fitness is inf"),
        ({"fitness": -0.5}, "fitness is -0.5"),
        ({"fitness": 6.0}, r"fitness is 6.0 \(expected a number in \[0, 5\]\)"),
        ({"sigma": NAN}, "sigma is nan"),
        ({"sigma": 0.0}, "sigma is 0.0"),
        ({"champion_fitness": INF}, "champion fitness is inf"),
        ({"kind": "\x1b]0;x\x07"}, r"kind is '\\\\x1b\]0;x\\\\x07'"),
        ({"event": "won"}, "event is 'won'"),
        ({"reevaluations": -1}, "re-evaluations is -1"),
    ],
)
def test_an_end_line_that_lies(values, expected):
    honest = {
        "kind": "challenger",
        "event": "rejected",
        "fitness": 2.5,
        "sigma": 0.5,
        "reevaluations": 0,
        "champion_fitness": 3.0,
    }
    checks.end("END of slot 3", LIMITS, **honest)  # passes
    with pytest.raises(P.BoardLied, match=expected):
        checks.end("END of slot 3", LIMITS, **{**honest, **values})


@pytest.mark.parametrize(
    "outputs,expected",
    [([NAN, 0.0], "output 1 is nan"), ([0.0, 1.5], "output 2 is 1.5"), ([0.1], "1 outputs")],
)
def test_outputs_that_lie(outputs, expected):
    assert checks.outputs("OUT of step 4", LIMITS, [1.0, -1.0]) == [1.0, -1.0]
    with pytest.raises(P.BoardLied, match=expected):
        checks.outputs("OUT of step 4", LIMITS, outputs)


def entry(**change):
    honest = {"score": 9.0, "evaluations": 3, "adopted_at": 5, "ended_by": "restart"}
    return {**honest, "genome": list(GENOME), **change}


@pytest.mark.parametrize(
    "entries,expected",
    [
        ([entry(score=NAN)], "HOF line 1 score is nan"),
        (
            [entry(), entry(score=16.0)],
            r"HOF line 2 score is 16.0 \(expected a number in \[0, 15\]\)",
        ),
        ([entry(genome=[0.5] * 17)], "HOF line 1 has 17 genes"),
        ([entry(genome=[0.5] * 17 + [9.0])], "HOF line 1 gene 18 is 9.0"),
        ([entry(evaluations=0)], "evaluations is 0"),
        ([entry(adopted_at=100)], "adopted at slot 100"),
        ([entry(ended_by="bored")], "end of reign is 'bored'"),
        ([entry()] * 5, "5 hall-of-fame entries"),
    ],
)
def test_a_hall_of_fame_that_lies(entries, expected):
    checks.hall_of_fame(LIMITS, [entry(), entry()])
    with pytest.raises(P.BoardLied, match=expected):
        checks.hall_of_fame(LIMITS, entries)


@pytest.mark.parametrize(
    "slots,fitness,genes,expected",
    [
        (99, 1.0, GENOME, "FINAL says 99 slots"),
        (100, NAN, GENOME, "champion fitness is nan"),
        (100, 1.0, [], "has 0 genes"),
        (100, 1.0, GENOME + [0.0, 0.0], "has 20 genes"),
        (100, 1.0, [INF] * 18, "gene 1 is inf"),
    ],
)
def test_a_final_line_that_lies(slots, fitness, genes, expected):
    checks.final(LIMITS, 100, 1.0, GENOME)
    with pytest.raises(P.BoardLied, match=expected):
        checks.final(LIMITS, slots, fitness, genes)


@pytest.mark.parametrize(
    "fault,step,expected,honest_slots",
    [
        ("lie-end", 340, "END of slot 33 fitness is nan", 33),  # step 340 ends slot 33
        ("lie-out", 341, "OUT of step 341 output 1 is 1e\\+308", 34),
    ],
)
def test_a_lie_in_a_slot_stops_the_run_before_it_is_logged(
    py_board, fault, step, expected, honest_slots
):
    folder, argv = py_board
    logged = []
    transport = SpawnTransport(liar(argv, fault, step), cwd=str(folder))
    try:
        host = HilHost(transport, SETTINGS, warn=lambda m: None, on_slot=logged.append)
        with pytest.raises(P.BoardLied, match=expected) as info:
            host.run()
    finally:
        transport.close()
    assert info.value.kind == "lie" and isinstance(info.value, P.ProtocolError)
    assert len(logged) == honest_slots and all(math.isfinite(r.fitness) for r in logged)


@pytest.mark.parametrize(
    "fault,expected", [("lie-hof", "HOF line 1 score is nan"), ("lie-final", "has 17 genes")]
)
def test_a_lie_at_finish_leaves_a_run_that_resume_finishes(
    py_board, reference, tmp_path, monkeypatch, capsys, fault, expected
):
    folder, argv = py_board
    monkeypatch.chdir(folder)  # where the board keeps its journal
    out = str(tmp_path / "results")
    shape = ["--slots", "20", "--recovery-steps", "5", "--evaluation-steps", "5"]
    lying = " ".join(liar(argv, fault))
    assert main(["hil", "--spawn", lying, *shape, "--out", out, "--quiet"]) == 2
    assert expected in capsys.readouterr().err
    assert (folder / "hil_journal.txt").exists()  # the board did not forget the run
    with Store(out) as store:
        (run,) = store.runs()
        assert (run["slots_done"], run["finished"]) == (20, 0)
        assert store.hall_of_fame(run["algorithm"]) == []
    honest = " ".join(argv)
    assert main(["hil", "--spawn", honest, "--resume", out, "--quiet"]) == 0
    assert not (folder / "hil_journal.txt").exists()  # CLOSE, after the run was kept
    from embevo.hil.host import run_in_process

    expected_run = run_in_process(dataclasses.replace(SETTINGS, slots=20))
    with Store(out) as store:
        (run,) = store.runs()
        assert run["finished"] == 1
        rows = store.slot_rows(run["run_id"])
        assert [(r[1], r[2], r[4], r[3]) for r in rows] == expected_run.trace()
        kept = store.hall_of_fame(run["algorithm"])
        assert [e["score"] for e in kept] == [e["score"] for e in expected_run.hall_of_fame]
