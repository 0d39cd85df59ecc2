"""The commands and their workers collect cyclic garbage less often (results unchanged)."""

import gc
import os
import subprocess
import sys

from embevo.cli import main as cli
from embevo.experiment.lifecycle import GC_FIRST_THRESHOLD


def test_a_command_runs_at_the_commands_threshold_and_restores_the_callers(monkeypatch) -> None:
    seen = []
    monkeypatch.setattr(cli, "_command", lambda argv: seen.append(gc.get_threshold()) or 0)
    before = gc.get_threshold()
    assert before[0] != GC_FIRST_THRESHOLD
    assert cli.main([]) == 0
    assert seen == [(GC_FIRST_THRESHOLD, *before[1:])]
    assert gc.get_threshold() == before


def test_a_worker_collects_as_the_commands_do() -> None:
    code = (
        "import gc, os; from embevo.experiment.lifecycle import worker_init;"
        "worker_init(os.getppid()); print(gc.get_threshold()[0])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=os.environ
    )
    assert int(out.stdout) == GC_FIRST_THRESHOLD
