"""No process outlives its command: the main process alone is killed (kill -9 or SIGTERM,
never its process group, which would hide orphans) at several moments; 2 s later nothing
of it lives, an immediate --resume is accepted and ends identical to an uninterrupted run.
(`embevo sweep` killed so: test_sweep.py; `embevo run --jobs 2`: test_integrity.py.)"""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_integrity import alive, descendants

from embevo.cli.main import main


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "embevo.cli.main", *args, "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # away from pytest's group; only the main process is killed
    )


def kill_main(proc: subprocess.Popen, how: int, when) -> str:
    """Send `how` to the main process once `when()` holds; return what it said, after
    checking that none of the processes it started (noted until then) lives 2 s later."""
    below: set[int] = set()
    deadline = time.monotonic() + 120
    while not when():
        assert proc.poll() is None and time.monotonic() < deadline, "ended before the kill"
        below |= descendants(proc.pid)
        time.sleep(0.01)
    below |= descendants(proc.pid)
    proc.send_signal(how)
    proc.wait(timeout=30)
    gone = time.monotonic() + 2.0
    while any(alive(p) for p in below) and time.monotonic() < gone:
        time.sleep(0.05)
    assert not [p for p in below if alive(p)], "a process outlived its command"
    said = proc.stderr.read()
    assert "Traceback" not in said
    return said


def report(folder: Path) -> dict:
    data = json.loads((folder / "report.json").read_text())
    data.pop("wall_seconds")
    for seed in data["per_seed"]:
        seed.pop("wall_seconds")
    return data


@pytest.mark.slow
def test_reproduce_killed_or_stopped_leaves_no_process_and_resumes_identical(
    tmp_path, quick_reproduce
):
    quick = quick_reproduce.args[1:]
    expected = report(quick_reproduce.out)  # the uninterrupted run of the same command
    moments = {  # the workers being spawned; a seed's experiment under way
        signal.SIGKILL: lambda proc, out: len(descendants(proc.pid)) >= 2,
        signal.SIGTERM: lambda proc, out: any(out.glob("seed-*/results.sqlite")),
    }
    for how, moment in moments.items():
        out = tmp_path / how.name
        proc = start("reproduce", *quick, "--out", str(out))
        said = kill_main(proc, how, lambda p=proc, o=out, m=moment: m(p, o))
        if how == signal.SIGTERM:
            assert proc.returncode == 130
            assert said == (
                f"embevo reproduce: interrupted; go on with embevo reproduce --resume {out}\n"
            )
        assert main(["reproduce", "--resume", str(out), "--quiet"]) == 0
        assert report(out) == expected
