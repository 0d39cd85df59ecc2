"""A host that stops (an exception, or kill -9 of `embevo hil`) resumes from what it logged,
and the run ends as an uninterrupted one: the board replays its journal up to there."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hil_helpers import SETTINGS, needs_micropython

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil.host import HilHost, SpawnTransport


class HostStopped(Exception):
    pass


def run_until(folder, argv, stop_after, settings=SETTINGS, **options):
    """Run the board until the host has logged `stop_after` slots; returns those reports."""
    logged = []

    def on_slot(report):
        logged.append(report)
        if len(logged) == stop_after:
            raise HostStopped

    transport = SpawnTransport(argv, cwd=str(folder))
    try:
        with pytest.raises(HostStopped):
            HilHost(transport, settings, warn=lambda m: None, on_slot=on_slot, **options).run()
    finally:
        transport.close()
    return logged


def resume(folder, argv, logged):
    transport = SpawnTransport(argv, cwd=str(folder))
    try:
        return HilHost(transport, SETTINGS, warn=lambda m: None).run(resume=logged)
    finally:
        transport.close()


@pytest.mark.parametrize("stop_after", [1, 57])
def test_a_stopped_host_resumes_from_the_slots_it_logged(py_board, reference, stop_after):
    folder, argv = py_board
    logged = run_until(folder, argv, stop_after)
    for report in logged:  # a database keeps them as JSON
        report.world = json.loads(json.dumps(report.world))
    result = resume(folder, argv, logged)
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion
    assert result.hall_of_fame == reference.hall_of_fame


@needs_micropython
def test_a_stopped_host_resumes_with_a_micropython_board(mpy_board, reference):
    folder, argv = mpy_board
    result = resume(folder, argv, run_until(folder, argv, 40))
    assert result.trace() == reference.trace()
    assert result.champion == reference.champion


def test_a_board_without_the_journal_is_a_clear_error(py_board, reference):
    folder, argv = py_board
    logged = run_until(folder, argv, 20)
    (folder / "hil_journal.txt").unlink()
    with pytest.raises(Exception, match="cannot resume at slot 20: no journal"):
        resume(folder, argv, logged)


def slots_logged(db_path):
    try:
        db = sqlite3.connect(db_path, timeout=5)
        try:
            return db.execute("SELECT COUNT(*) FROM slots").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def children(pid: int) -> set[int]:
    """The live processes whose parent is `pid`, from /proc."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and not zombie(int(entry.name)):
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.add(int(entry.name))
    return found


def zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


@pytest.mark.slow
def test_hil_command_killed_and_resumed_gives_the_uninterrupted_run(
    py_board, reference, tmp_path, monkeypatch, capsys
):
    folder, argv = py_board
    monkeypatch.chdir(folder)  # where the board keeps its journal
    out = tmp_path / "results"
    link = ["--spawn", " ".join(argv), "--timeout", "5"]
    shape = ["--slots", str(SETTINGS.slots), "--recovery-steps", "5", "--evaluation-steps", "5"]
    # The console script, not `python -m`: the board folder (the cwd) holds a bundle's
    # `embevo` package, which would shadow the installed one.
    command = [str(Path(sys.executable).parent / "embevo"), "hil", *link, *shape, "--out", str(out)]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None:
        if slots_logged(out / "results.sqlite") >= 30:
            break
        time.sleep(0.02)
    board = children(proc.pid)  # the board process (and the command's reaper)
    assert board
    os.kill(proc.pid, signal.SIGKILL)  # the command alone: its board process must end too
    proc.wait()
    gone = time.time() + 2
    while any(Path(f"/proc/{pid}").exists() and not zombie(pid) for pid in board):
        assert time.time() < gone, "the board process outlived the killed command"
        time.sleep(0.05)
    done = slots_logged(out / "results.sqlite")
    assert 0 < done < SETTINGS.slots, "the kill should land mid-run"
    assert main(["hil", *link, "--resume", str(out)]) == 0
    assert f"after {done} of {SETTINGS.slots} slots" in capsys.readouterr().out
    with Store(out) as store:
        (run,) = store.runs()
        assert run["finished"] == 1
        rows = store.slot_rows(run["run_id"])
        assert [(r[1], r[2], r[4], r[3]) for r in rows] == reference.trace()
        assert len(store.hall_of_fame(run["algorithm"])) == len(reference.hall_of_fame)
    assert main(["hil", *link, "--resume", str(out)]) == 2  # nothing left to resume
    assert "no unfinished HIL run" in capsys.readouterr().err
    assert main(["hil", *link, "--resume", str(out), "--slots", "9", "--seed", "1"]) == 2
    assert "drop --slots, --seed" in capsys.readouterr().err


def test_resume_takes_the_unfinished_runs_own_settings(py_board, tmp_path, monkeypatch, capsys):
    import dataclasses

    from embevo.hil.host import run_in_process

    folder, argv = py_board
    monkeypatch.chdir(folder)
    out = str(tmp_path / "results")
    shape = ["--slots", "20", "--recovery-steps", "5", "--evaluation-steps", "5"]
    proxy = str(Path(__file__).resolve().parent / "fault_proxy.py")
    stalling = f"{sys.executable} {proxy} stall 95 -- {' '.join(argv)}"
    # Run 1 (seed 1): the board stalls at step 95, so the host gives up after 9 slots.
    stalled = ["hil", "--spawn", stalling, "--timeout", "1", "--retries", "0", "--seed", "1"]
    assert main([*stalled, *shape, "--out", out]) == 2
    assert "the board stalled" in capsys.readouterr().err
    # Run 2 (seed 2), same label, same folder: it runs to its end, and its journal is gone.
    assert main(["hil", "--spawn", " ".join(argv), "--seed", "2", *shape, "--out", out]) == 0
    # No board holds run 1's journal now: the resume says so.
    assert main(["hil", "--spawn", " ".join(argv), "--resume", out]) == 2
    assert "cannot resume at slot 9: no journal" in capsys.readouterr().err
    with Store(out) as store:
        first, second = store.runs()
        assert (first["finished"], first["slots_done"], second["finished"]) == (0, 9, 1)
    # With run 1's journal back (as a board that kept it would hold it), it goes on with
    # seed 1, its own settings, not run 2's.
    settings = dataclasses.replace(SETTINGS, slots=20, seed=1)
    reference = run_in_process(settings)
    journal = folder / "hil_journal.txt"
    run_until(folder, argv, 9, settings=settings)  # writes run 1's journal of 9 slots
    assert journal.exists()
    assert main(["hil", "--spawn", " ".join(argv), "--resume", out]) == 0
    with Store(out) as store:
        rows = store.slot_rows(store.runs()[0]["run_id"])
        assert [(r[1], r[2], r[4], r[3]) for r in rows] == reference.trace()


def test_hil_and_thymio_resume_only_their_own_runs(py_board, tmp_path, monkeypatch, capsys):
    # Both are logged alike; a Thymio run has its own entry besides. Neither command may pick
    # up the other's unfinished run, and each says which command would.
    folder, argv = py_board
    monkeypatch.chdir(folder)
    out = str(tmp_path / "results")
    proxy = str(Path(__file__).resolve().parent / "fault_proxy.py")
    stalling = f"{sys.executable} {proxy} stall 35 -- {' '.join(argv)}"
    shape = ["--slots", "20", "--recovery-steps", "5", "--evaluation-steps", "5"]
    stalled = ["hil", "--spawn", stalling, "--timeout", "1", "--retries", "0", *shape]
    assert main([*stalled, "--out", out]) == 2
    capsys.readouterr()
    assert main(["thymio", "--tcp", "127.0.0.1:1", "--resume", out]) == 2
    err = capsys.readouterr().err
    assert "no unfinished Thymio run to resume" in err
    assert "it holds an unfinished HIL run: `embevo hil --resume`" in err
    with Store(out) as store:  # now the run is a Thymio run
        (run,) = store.runs()
        store.set_meta(f"thymio-run:{run['run_id']}", {"rate": 10.0, "watchdog": 1.0})
    assert main(["hil", "--spawn", " ".join(argv), "--resume", out]) == 2
    err = capsys.readouterr().err
    assert "no unfinished HIL run to resume" in err
    assert "it holds an unfinished Thymio run: `embevo thymio --resume`" in err
