"""`embevo watch` on a HIL folder: its plan is the runs it holds, each of its own length."""

import io

from rich.console import Console

from embevo.analysis.watch import watch
from embevo.cli.main import main


def test_a_finished_hil_folder_is_shown_once_as_finished(py_board, tmp_path, monkeypatch):
    folder, argv = py_board
    monkeypatch.chdir(folder)  # where the board keeps its checkpoint
    out = tmp_path / "results"
    args = ["hil", "--spawn", " ".join(argv), "--slots", "12", "--out", str(out), "--quiet"]
    args += ["--recovery-steps", "5", "--evaluation-steps", "5"]
    assert main(args) == 0
    text = io.StringIO()
    view = watch(out, console=Console(file=text, width=200), idle=0.5)
    assert view.finished and view.frames == 1  # no waiting for progress: it has ended
    assert view.planned == view.done == 12  # not the config's runs x slots
    assert "finished, 12 of 12 slots done (100%)" in text.getvalue()
    assert "hil-restart" in text.getvalue()
