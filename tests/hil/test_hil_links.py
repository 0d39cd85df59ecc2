"""The links and the commands: `embevo firmware`, `embevo hil` logging to the results
database, the TCP bridge and a serial line (a pseudo-terminal through pyserial)."""

import os
import subprocess
import sys
import tty

import pytest
from hil_helpers import MPY_CROSS, SETTINGS, needs_micropython

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil.firmware import BOARD_MAIN, PACKAGE_STUB, ROBOT_TEMPLATE, write_bundle
from embevo.hil.host import HilHost, SerialTransport, TcpTransport


def same_run(result, reference):
    return result.trace() == reference.trace() and result.champion == reference.champion


@pytest.mark.skipif(not MPY_CROSS.exists(), reason="needs mpy-cross")
@pytest.mark.parametrize("source", [BOARD_MAIN, ROBOT_TEMPLATE], ids=lambda p: p.name)
def test_board_files_are_micropython_syntax(tmp_path, source):
    result = subprocess.run(
        [str(MPY_CROSS), "-o", str(tmp_path / "out.mpy"), str(source)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr


@pytest.mark.skipif(not MPY_CROSS.exists(), reason="needs mpy-cross")
def test_firmware_command_writes_the_bundle(tmp_path, capsys):
    assert main(["firmware", "--out", str(tmp_path / "fw"), "--mpy"]) == 0
    names = sorted(str(p.relative_to(tmp_path / "fw")) for p in (tmp_path / "fw").rglob("*.*"))
    assert {"main.py", "hil_board.mpy", "robot.py", "embevo/__init__.py"} <= set(names)
    core = [n for n in names if n.startswith("embevo/core/")]
    assert {"embevo/core/adapter.mpy", "embevo/core/__init__.mpy"} <= set(core)
    assert all(n.endswith(".mpy") for n in core)  # the core's __init__ too: its lazy names
    assert (tmp_path / "fw" / "embevo" / "__init__.py").read_text() == PACKAGE_STUB
    assert "bytes" in capsys.readouterr().out
    # written again as sources, no stale .mpy stays behind
    assert main(["firmware", "--out", str(tmp_path / "fw")]) == 0
    assert not list((tmp_path / "fw").rglob("*.mpy"))
    assert (tmp_path / "fw" / "main.py").read_text() == BOARD_MAIN.read_text()


def test_hil_command_logs_to_the_results_database(py_board, tmp_path, capsys, monkeypatch):
    folder, argv = py_board
    monkeypatch.chdir(folder)  # where the board keeps its checkpoint
    out = tmp_path / "results"
    args = ["hil", "--spawn", " ".join(argv), "--slots", "12", "--out", str(out)]
    args += ["--recovery-steps", "5", "--evaluation-steps", "5"]
    assert main(args) == 0
    assert "12 slots" in capsys.readouterr().out
    with Store(out) as store:
        (run,) = store.runs()
        assert run["slots_done"] == 12 and run["finished"] == 1
        assert [row[1] for row in store.slot_rows(run["run_id"])] == list(range(12))
        assert store.get_meta("config")["algorithms"]["hil-restart"]["type"] == "restart"


def test_hil_command_says_clearly_when_the_board_is_not_there(capsys):
    assert main(["hil", "--tcp", "127.0.0.1:1", "--slots", "2"]) == 2
    assert "cannot connect to 127.0.0.1:1" in capsys.readouterr().err
    assert main(["hil", "--spawn", "/nonexistent/board", "--slots", "2"]) == 2
    assert "cannot start" in capsys.readouterr().err
    # A board that dies at boot: what it printed is in the message.
    dying = (
        f"{sys.executable} -c \"print('MemoryError: out of heap at boot'); raise SystemExit(1)\""
    )
    assert main(["hil", "--spawn", dying, "--slots", "2"]) == 2
    err = capsys.readouterr().err
    assert "exit status 1" in err and "the board printed: MemoryError: out of heap at boot" in err


def board_for_links(tmp_path):
    from hil_helpers import BOARD_HEAP_KB, MICROPYTHON

    folder = tmp_path / "board"
    if MICROPYTHON.exists() and MPY_CROSS.exists():
        write_bundle(folder, mpy=True)
        return folder, [str(MICROPYTHON), "-X", f"heapsize={BOARD_HEAP_KB}k", "main.py"]
    write_bundle(folder)
    return folder, [sys.executable, "main.py"]


def test_tcp_bridge_serves_a_board(tmp_path, reference):
    folder, argv = board_for_links(tmp_path)
    bridge = subprocess.Popen(
        [sys.executable, "-m", "embevo.hil.bridge", "--once", "--cwd", str(folder), "--"] + argv,
        stdout=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        first = bridge.stdout.readline()
        assert first.startswith("listening on 127.0.0.1:"), first
        transport = TcpTransport(first.split()[-1])
        try:
            result = HilHost(transport, SETTINGS, warn=lambda m: None).run()
        finally:
            transport.close()
        assert same_run(result, reference)
    finally:
        bridge.wait(timeout=10)


@needs_micropython
def test_serial_line_through_a_pseudo_terminal(tmp_path, reference):
    folder, argv = board_for_links(tmp_path)
    master, slave = os.openpty()
    tty.setraw(slave)
    board = subprocess.Popen(argv, stdin=master, stdout=master, cwd=folder)
    os.close(master)
    try:
        transport = SerialTransport(os.ttyname(slave))
        try:
            result = HilHost(transport, SETTINGS, warn=lambda m: None).run()
        finally:
            transport.close()
        assert same_run(result, reference)
    finally:
        os.close(slave)
        board.kill()
        board.wait()
