"""`embevo watch` follows a run read-only while it is written and exits when it ends."""

import hashlib
import io
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rich.console import Console

from embevo.analysis import watch as live
from embevo.cli.main import main
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

SMALL = {
    "name": "small",
    "seed": 3,
    "arena": "field",
    "runs": 2,
    "slots": 300,
    "recovery_steps": 5,
    "evaluation_steps": 20,
    "validation": {"top": 2, "steps": 10},
    "algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}},
}

TOML = """name = "live"
seed = 3
arena = "field"
runs = 2
slots = 3000
recovery_steps = 5
evaluation_steps = 20
[validation]
top = 2
steps = 10
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
"""


def _console() -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, width=200), out


def test_sparkline_scales_between_the_extremes():
    assert live.sparkline([0.0, 5.0, 10.0, None]) == "▁▅█ "
    assert live.sparkline([2.0, 2.0]) == "▁▁"
    assert live.sparkline([None]) == ""


def test_it_follows_a_run_in_another_process_and_exits_when_it_ends(tmp_path):
    config, folder = tmp_path / "live.toml", tmp_path / "live"
    config.write_text(TOML)
    run = subprocess.Popen(
        [sys.executable, "-m", "embevo.cli.main", "run", str(config), "--out", str(folder)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while not (folder / "results.sqlite").is_file():
            assert run.poll() is None and time.monotonic() < deadline, run.stderr.read()
            time.sleep(0.02)
        console, out = _console()
        view = live.watch(folder, console=console, interval=0.2)
        ended = time.monotonic()
        assert run.wait(timeout=60) == 0  # the watcher never got in the writer's way
    finally:
        run.kill()
        run.wait()
    assert time.monotonic() - ended < 20  # it left by itself, as the run ended (a loaded machine)
    assert view.finished and view.done == 4 * 3000
    assert view.first_done < view.done and view.frames >= 2  # it saw the run go
    text = out.getvalue()
    assert "finished, 12,000 of 12,000 slots done (100%)" in text
    assert "3000 / 3000 / 3000 of 3000" in text and "2 / 2" in text
    for algorithm in ("online", "restart"):
        assert any(line.startswith(f"│ {algorithm}") for line in text.splitlines())


def test_a_finished_folder_prints_once_and_is_not_changed(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    folder = tmp_path / "done"
    with new_experiment(folder, validate(SMALL)) as store:
        execute(store)
    db = folder / "results.sqlite"
    files = sorted(folder.glob("results.sqlite*"))
    before = [hashlib.sha256(f.read_bytes()).hexdigest() for f in files]
    assert main(["watch", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.count("finished, 1,200 of 1,200 slots done") == 1
    assert out.rstrip().endswith("finished (1,200 slots)")
    assert sorted(folder.glob("results.sqlite*")) == files  # nothing written, not even a WAL
    assert [hashlib.sha256(f.read_bytes()).hexdigest() for f in files] == before
    # the events are the database's latest adoptions and restarts, oldest first
    import sqlite3

    with sqlite3.connect(db) as con:
        latest = con.execute(
            "SELECT MAX(slot) FROM slots WHERE event IN ('adopted', 'restart')"
        ).fetchone()[0]
    view = live.watch(folder, console=_console()[0])
    slots = [event[3] for event in view.events]
    assert slots == sorted(slots) and slots[-1] == latest and len(slots) == live.EVENTS


def test_a_stopped_run_is_told_and_left(tmp_path, monkeypatch):
    folder = tmp_path / "stopped"
    with new_experiment(folder, validate(SMALL)):
        pass  # registered, never run, and its lock released
    monkeypatch.setattr(live, "GRACE", 0.0)
    console, out = _console()
    view = live.watch(folder, console=console, interval=0.05)
    assert not view.finished and view.running is False
    assert "not running, 0 of 1,200 slots done (0%)" in out.getvalue()


def test_no_experiment_is_a_one_line_error(tmp_path, capsys):
    assert main(["watch", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no experiment here" in err


@pytest.mark.parametrize("value", ["0", "-1", "x"])
def test_bad_interval_is_refused(value, capsys):
    with pytest.raises(SystemExit):
        main(["watch", "somewhere", "--interval", value])
    assert "expected a positive number of seconds" in capsys.readouterr().err


def _sleeps(pid: int) -> int:
    """How many times process `pid` has given up the CPU of its own accord (a sleep)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("voluntary_ctxt_switches:"):
            return int(line.split()[1])
    raise AssertionError(f"/proc/{pid}/status has no voluntary_ctxt_switches")


def _wait_until_watching(watcher: subprocess.Popen, folder, timeout: float = 60.0) -> None:
    """Until the watcher has the run's database open and then has slept between refreshes
    five times: in its view's loop. A Ctrl-C sent before (during its imports or its first
    refresh, which take seconds on a loaded machine) interrupts the command itself (exit
    130), not the view. Imports and refreshes read cached files and do not sleep."""
    deadline = time.monotonic() + timeout
    fds = f"/proc/{watcher.pid}/fd"
    opened = None
    while time.monotonic() < deadline and watcher.poll() is None:
        if opened is None:
            try:
                targets = [os.readlink(os.path.join(fds, fd)) for fd in os.listdir(fds)]
            except OSError:
                targets = []
            if any(t.startswith(str(folder)) and t.endswith(".sqlite") for t in targets):
                opened = _sleeps(watcher.pid)
        elif _sleeps(watcher.pid) >= opened + 5:
            return
        time.sleep(0.05)
    raise AssertionError("the watcher never settled into its view")


def test_ctrl_c_ends_it_quietly(tmp_path):
    import signal

    from embevo.experiment.lock import FolderLock

    folder = tmp_path / "held"
    with new_experiment(folder, validate(SMALL)):
        pass
    lock = FolderLock(folder)  # a writer (this test) holds it: the view waits
    try:
        watcher = subprocess.Popen(
            [sys.executable, "-m", "embevo.cli.main", "watch", str(folder), "--interval", "0.1"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "COLUMNS": "200"},
            # Ctrl-C as a terminal sends it, even when pytest runs as a background job (whose
            # children inherit SIGINT ignored)
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        _wait_until_watching(watcher, folder)
        assert watcher.poll() is None  # still watching a locked, unfinished run
        watcher.send_signal(signal.SIGINT)
        out, err = watcher.communicate(timeout=20)
    finally:
        lock.release()
    assert watcher.returncode == 0 and err == ""
    assert "running, 0 of 1,200 slots done" in out
    assert out.rstrip().endswith("not finished (0 of 1,200 slots done)")


TINY = """name = "tiny"
seed = 3
arena = "field"
runs = 1
slots = 10
recovery_steps = 2
evaluation_steps = 5
[validation]
top = 1
steps = 5
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
"""


def test_a_sweep_shows_each_experiment_and_counts_those_not_started(tmp_path, monkeypatch):
    import shutil

    config, folder = tmp_path / "tiny.toml", tmp_path / "sweep"
    config.write_text(TINY)
    argv = [
        "sweep",
        str(config),
        "--grid",
        "slots=10,20",
        "--seeds",
        "2",
        "--out",
        str(folder),
        "--jobs",
        "1",
    ]
    assert main(argv) == 0
    console, out = _console()
    view = live.watch(folder, console=console)
    assert view.finished and view.frames == 1 and view.done == view.planned == 2 * 2 * 30
    text = out.getvalue()
    for cell in ("slots=10 seed 3", "slots=10 seed 4", "slots=20 seed 3", "slots=20 seed 4"):
        assert f"│ {cell} │ online" in text and f"│ {cell} │ restart" in text
    shutil.rmtree(folder / "cells" / "0001" / "seed-4")  # as if not started yet
    monkeypatch.setattr(live, "GRACE", 0.0)
    console, out = _console()
    view = live.watch(folder, console=console, interval=0.05)
    assert not view.finished and view.planned == 120 and view.done == 80
    assert "not running, 80 of 120 slots done (67%)" in out.getvalue()
    assert "│ slots=20 seed 4 │ -" in out.getvalue() and "not started" in out.getvalue()
