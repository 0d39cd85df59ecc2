"""Data integrity against real processes: kills at any moment, two writers, orphans,
Ctrl-C inside a long compiled slot, and crafted databases."""

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_runs import results

from embevo.cli.main import main
from embevo.experiment.config import load_config
from embevo.experiment.runner import new_experiment

CONFIG = (
    'name = "integrity"\nseed = 4\nruns = 2\nslots = {slots}\nrecovery_steps = 20\n'
    "evaluation_steps = {evaluation}\ncheckpoint_every = 3\n"
    '[algorithms.online]\ntype = "online"\n[algorithms.restart]\ntype = "restart"\n'
)


def write_config(folder: Path, *, slots: int = 60, evaluation: int = 20) -> Path:
    path = folder / f"c{slots}-{evaluation}.toml"
    path.write_text(CONFIG.format(slots=slots, evaluation=evaluation))
    return path


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "embevo.cli.main", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def slots_done(folder: Path) -> int:
    try:
        db = sqlite3.connect(f"file:{folder / 'results.sqlite'}?mode=ro", uri=True, timeout=5)
        try:
            return db.execute("SELECT SUM(slots_done) FROM runs").fetchone()[0] or 0
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def wait_for(predicate, timeout: float = 60.0, every: float = 0.02) -> None:
    deadline = time.time() + timeout
    while not predicate():
        assert time.time() < deadline, "timed out"
        time.sleep(every)


def descendants(pid: int) -> set[int]:
    """Every live process below `pid`, from /proc."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        children = {p for p, parent in parents.items() if parent in frontier}
        frontier = children - found
        found |= children
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.slow
def test_kill_9_at_any_moment_then_resume_gives_the_uninterrupted_results(tmp_path):
    """Killed in the creation window (polled for the folder) or at random moments later,
    a start leaves nothing or a resumable experiment; resumed, it ends identical."""
    config = write_config(tmp_path)
    reference = tmp_path / "reference"
    assert main(["run", str(config), "--out", str(reference), "--quiet"]) == 0
    expected = results(reference)
    rng = random.Random(13)
    outcomes = []
    for k in range(8):
        folder = tmp_path / f"killed{k}"
        proc = start("run", str(config), "--out", str(folder), "--quiet")
        if k < 5:  # the creation window: right after the folder appears
            wait_for(folder.exists, every=0.0005)
            time.sleep(rng.uniform(0, 0.03))
        else:  # mid-run
            target = rng.randint(1, 150)
            wait_for(lambda f=folder, t=target: slots_done(f) >= t)
        proc.kill()
        proc.wait()
        if (folder / "results.sqlite").exists():
            outcomes.append("resumed")
            assert main(["run", "--resume", str(folder), "--quiet"]) == 0
        else:  # nothing was made: a fresh start into the same folder is accepted
            outcomes.append("nothing")
            assert not any(p.name == "results.sqlite" for p in folder.glob("*"))
            assert main(["run", str(config), "--out", str(folder), "--quiet"]) == 0
        assert results(folder) == expected
    assert "resumed" in outcomes


@pytest.mark.slow
def test_a_second_writer_is_refused(tmp_path, capsys):
    config = write_config(tmp_path, slots=100000)
    folder = tmp_path / "x"
    proc = start("run", str(config), "--out", str(folder), "--quiet")
    try:
        wait_for(lambda: slots_done(folder) > 0)
        assert main(["run", "--resume", str(folder), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "another embevo process is writing this experiment" in err
        assert str(folder) in err and "Traceback" not in err
        assert main(["run", str(config), "--out", str(folder), "--quiet"]) == 2
        assert "already holds an experiment" in capsys.readouterr().err
    finally:
        proc.kill()
        proc.wait()
    # killed, the lock is gone: one --resume runs, a second one at once is refused
    first = start("run", "--resume", str(folder), "--quiet")
    try:
        before = slots_done(folder)
        wait_for(lambda: slots_done(folder) > before)
        assert main(["run", "--resume", str(folder), "--quiet"]) == 2
        assert "another embevo process is writing" in capsys.readouterr().err
    finally:
        first.kill()
        first.wait()


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_no_process_is_left_when_a_run_with_two_jobs_is_stopped(tmp_path, how):
    config = write_config(tmp_path, slots=100000)
    folder = tmp_path / "x"
    proc = start("run", str(config), "--out", str(folder), "--quiet", "--jobs", "2")
    wait_for(lambda: slots_done(folder) > 0)
    below = descendants(proc.pid)
    assert len(below) >= 2  # the two workers (and multiprocessing's resource tracker)
    proc.send_signal(how)  # the main process only
    proc.wait(timeout=20)
    wait_for(lambda: not any(alive(p) for p in below), timeout=2)  # its workers die with it
    if how == signal.SIGTERM:
        assert proc.returncode == 130
        assert f"interrupted; go on with embevo run --resume {folder}" in proc.stderr.read()


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of a live process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def interrupt_inside_the_first_slot(busy: float, *args: str) -> tuple[subprocess.Popen, float, str]:
    """Start `embevo ARGS`; once it has worked `busy` CPU seconds (past its start-up, into
    its first, endless slot), send it SIGINT. Return the stopped process, how many seconds
    it took to say it stopped (its database closed: the interpreter's own exit comes
    after) and what it said."""
    proc = start(*args)
    try:
        wait_for(lambda: cpu_seconds(proc.pid) > busy, timeout=120)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        said = ""
        while "interrupted" not in said and (line := proc.stderr.readline()):
            said += line
        took = time.perf_counter() - sent
        proc.wait(timeout=30)
    finally:
        proc.kill()  # a run that did not stop is not left behind
    return proc, took, said


@pytest.mark.slow
def test_ctrl_c_inside_a_long_compiled_slot_stops_at_once(tmp_path):
    """A slot of 10**9 steps runs in compiled pieces in this process (no worker): Ctrl-C
    stops it between two pieces, and the experiment resumes (and stops again)."""
    warm = start(
        "run", str(write_config(tmp_path, slots=1)), "--out", str(tmp_path / "w"), "--quiet"
    )
    _, status, usage = os.wait4(warm.pid, 0)  # the start-up and a slot, as the run below
    assert os.waitstatus_to_exitcode(status) == 0
    busy = usage.ru_utime + usage.ru_stime + 1.0
    config = write_config(tmp_path, slots=2, evaluation=10**9)
    folder = tmp_path / "x"
    proc, took, said = interrupt_inside_the_first_slot(
        busy, "run", str(config), "--out", str(folder), "--quiet"
    )
    assert took < 1.5  # a piece of compiled work: about 0.05 s on an idle machine
    assert proc.returncode == 130
    assert f"embevo run: interrupted; go on with embevo run --resume {folder}" in said
    assert not descendants(proc.pid)
    db = sqlite3.connect(folder / "results.sqlite")
    assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    assert db.execute("SELECT SUM(slots_done), COUNT(*) FROM runs").fetchone() == (0, 4)
    db.close()
    proc, took, said = interrupt_inside_the_first_slot(
        busy, "run", "--resume", str(folder), "--quiet"
    )
    assert took < 1.5 and proc.returncode == 130
    assert f"interrupted; go on with embevo run --resume {folder}" in said


# -- crafted databases -----------------------------------------------------------------------


def made(tmp_path: Path) -> Path:
    """A small experiment made but not run (so that --resume has work to do)."""
    folder = tmp_path / "crafted"
    new_experiment(folder, load_config(write_config(tmp_path, slots=9), [])).close()
    return folder


def _sql(*statements):
    def change(path: Path) -> None:
        db = sqlite3.connect(path)
        with db:
            for s in statements:
                db.execute(s)
        db.close()

    return change


def _raw(data: bytes):
    return lambda path: path.write_bytes(data)


def _state(edit):
    def change(path: Path) -> None:
        db = sqlite3.connect(path)
        state = json.loads(
            db.execute("SELECT state FROM checkpoints WHERE run_id = 1").fetchone()[0]
        )
        edit(state)
        with db:
            db.execute("UPDATE checkpoints SET state = ? WHERE run_id = 1", (json.dumps(state),))
        db.close()

    return change


CRAFTED = {
    "empty file": _raw(b""),
    "garbage": _raw(b"this is not a database at all" * 100),
    "truncated header": _raw(b"SQLite format 3\x00" + b"\x00" * 50),
    "another program's database": lambda p: (p.unlink(), _sql("CREATE TABLE other (x)")(p)),
    "config not JSON": _sql("UPDATE meta SET value = '{not json' WHERE key = 'config'"),
    "config a list": _sql("UPDATE meta SET value = '[1, 2]' WHERE key = 'config'"),
    "config with a bad key": _sql(
        "UPDATE meta SET value = json_set(value, '$.slots', 'many') WHERE key = 'config'"
    ),
    "no meta table": _sql("DROP TABLE meta"),
    "no runs table": _sql("DROP TABLE runs"),
    "checkpoint not JSON": _sql("UPDATE checkpoints SET state = '{' WHERE run_id = 1"),
    "checkpoint missing": _sql("DELETE FROM checkpoints WHERE run_id = 1"),
    "algorithm state missing": _state(lambda s: s.pop("algorithm")),
    "algorithm state lacks a key": _state(lambda s: s["algorithm"].pop("rng")),
    "algorithm state of a wrong type": _state(lambda s: s["algorithm"].update(sigma="big")),
    "unknown algorithm": _state(lambda s: s["algorithm"].update(algorithm="magic")),
    "pose of a wrong length": _sql("UPDATE checkpoints SET pose = '[1, 2]' WHERE run_id = 1"),
    "world state of a wrong shape": _state(lambda s: s.update(world={"poses": [1.0]})),
    "runs columns missing": _sql(
        "CREATE TABLE r2 AS SELECT run_id, algorithm FROM runs",
        "DROP TABLE runs",
        "ALTER TABLE r2 RENAME TO runs",
    ),  # fmt: skip
}


@pytest.mark.parametrize("variant", sorted(CRAFTED))
def test_a_crafted_database_is_refused_with_a_clear_line(tmp_path, capsys, variant):
    folder = made(tmp_path)
    database = folder / "results.sqlite"
    CRAFTED[variant](database)
    capsys.readouterr()
    codes = {
        "resume": main(["run", "--resume", str(folder), "--quiet"]),
        "export": main(["export", str(folder), "--out", str(tmp_path / "out")]),
    }
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line]
    for line in lines:
        assert line.startswith(("embevo run: error: ", "embevo export: error: ")), line
        assert str(folder) in line
    if variant in ("empty file", "garbage", "truncated header", "another program's database"):
        assert set(codes.values()) == {2}
        assert not (tmp_path / "out").exists()  # export refused and wrote nothing
    else:
        assert codes["resume"] == 2, err
    assert not list(tmp_path.glob(".export-*"))
