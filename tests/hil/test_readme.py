"""The README's board snippets run as written: "The core in ten lines" on the MicroPython
unix port from the bundle of `embevo firmware` (with its robot's functions stubbed in), and
the `embevo firmware` / `embevo hil --spawn` commands of "On a board"."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from hil_helpers import MICROPYTHON, needs_micropython

from embevo.cli.main import main
from embevo.hil.firmware import write_bundle

README = (Path(__file__).resolve().parents[2] / "README.md").read_text()
# The robot's side of the snippet: constant readings and speeds, and a stop after 500 steps
# (4 slots of 60 + 60) that prints what the algorithm did.
ROBOT = """
import sys
steps = [0]
def read_sensors():
    return [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3]
def measured_speeds():
    return 0.5, 0.25
def set_motors(left, right):
    steps[0] += 1
    if steps[0] == 500:
        print("slots", algorithm.slots, "champion", algorithm.champion_fitness)
        sys.exit(0)
"""


def snippet(title):
    """The first python block after the README's heading `title`."""
    section = README[README.index(f"## {title}") :]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@needs_micropython
@pytest.mark.parametrize("mpy", [True, False], ids=["mpy", "py"])
def test_the_core_in_ten_lines_runs_on_micropython_from_the_bundle(tmp_path, mpy):
    script = ROBOT + snippet("The core in ten lines")
    (tmp_path / "board").mkdir()
    write_bundle(tmp_path / "board", mpy=mpy)
    (tmp_path / "board" / "snippet.py").write_text(script)
    board = subprocess.run(
        [str(MICROPYTHON), "-X", "heapsize=128k", "snippet.py"],
        cwd=tmp_path / "board",
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert board.returncode == 0, board.stdout + board.stderr
    (tmp_path / "snippet.py").write_text(script)  # the installed embevo, on CPython
    here = subprocess.run(
        [sys.executable, "snippet.py"], cwd=tmp_path, capture_output=True, text=True
    )
    assert board.stdout.startswith("slots 4 champion ") and board.stdout == here.stdout


@needs_micropython
def test_the_readmes_hil_spawn_command_runs_with_the_bundle_it_builds(
    tmp_path, monkeypatch, capsys
):
    lines = [line for line in README.splitlines() if line.startswith("embevo ")]
    build = next(line for line in lines if line.startswith("embevo firmware --out board"))
    run = next(line for line in lines if line.startswith('embevo hil --spawn "micropython'))
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(build.split("#")[0])[1:]) == 0
    argv = shlex.split(run.split("#")[0])[1:]
    argv[2] = argv[2].replace("micropython", str(MICROPYTHON), 1)
    shorter = ["--slots", "3", "--recovery-steps", "2", "--evaluation-steps", "2", "--quiet"]
    assert main([*argv, *shorter]) == 0
    assert "3 slots" in capsys.readouterr().out


@needs_micropython
def test_a_board_out_of_heap_at_boot_is_told_what_to_do(tmp_path, monkeypatch, capsys):
    # the README's command with a bundle of sources (no --mpy): the compiler's parse trees
    # do not fit 40 KB
    monkeypatch.chdir(tmp_path)
    assert main(["firmware", "--out", "board"]) == 0
    spawn = f"{MICROPYTHON} -X heapsize=40k board/main.py"
    assert main(["hil", "--spawn", spawn, "--slots", "3", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "MemoryError" in err and "build its folder with `embevo firmware --mpy`" in err
    assert err.count("\n") == 1
