"""Starting `embevo hil`: a named start pose, a start that fails leaves no folder behind, the
board's own text reaches the terminal escaped, and the host's cost per slot is flat."""

import dataclasses
import json
import re
import sys

from hil_helpers import SETTINGS

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil.host import HilHost, SpawnTransport, run_in_process

SHAPE = ["--recovery-steps", "5", "--evaluation-steps", "5"]


def test_start_at_a_named_pose(py_board, tmp_path, monkeypatch, capsys):
    folder, argv = py_board
    monkeypatch.chdir(folder)
    out = tmp_path / "results"
    args = ["hil", "--spawn", " ".join(argv), "--start", "1", "--slots", "6", *SHAPE]
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    with Store(out) as store:
        (run,) = store.runs()
        assert (run["start_x"], run["start_y"]) == (0.3, 1.0)  # maze pose 1
        rows = store.slot_rows(run["run_id"])
    expected = run_in_process(dataclasses.replace(SETTINGS, slots=6, start="1"))
    assert [(r[1], r[2], r[4], r[3]) for r in rows] == expected.trace()
    assert expected.trace() != run_in_process(dataclasses.replace(SETTINGS, slots=6)).trace()


def test_an_unknown_pose_is_refused_before_anything_starts(tmp_path, capsys):
    out = tmp_path / "results"
    never = f"{sys.executable} -c \"open('{tmp_path / 'started'}', 'w')\""
    assert main(["hil", "--spawn", never, "--start", "9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "arena 'maze' has no pose '9' (it has 1, 2, 3, 4, 5, 6, or use 'random')" in err
    assert not out.exists() and not (tmp_path / "started").exists()


def test_a_failed_start_leaves_no_database(tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["hil", "--tcp", "127.0.0.1:1", "--out", str(out)]) == 2
    assert "cannot connect" in capsys.readouterr().err
    assert main(["hil", "--port", str(tmp_path / "no-such-port"), "--out", str(out)]) == 2
    assert "cannot open" in capsys.readouterr().err
    dying = f'{sys.executable} -c "raise SystemExit(1)"'
    assert main(["hil", "--spawn", dying, "--out", str(out)]) == 2
    assert "exit status 1" in capsys.readouterr().err
    assert not out.exists()
    (tmp_path / "file").write_text("")
    assert main(["hil", "--spawn", dying, "--out", str(tmp_path / "file")]) == 2
    assert "is a file, expected a folder" in capsys.readouterr().err


def test_the_boards_text_is_escaped_in_error_messages(capsys):
    # A board that prints a terminal title sequence and a screen clear, then dies.
    evil = "\\x1b]0;owned\\x07\\x1b[2J\\xff"
    board = f"{sys.executable} -c \"import sys; sys.stdout.buffer.write(b'{evil}\\n')\""
    assert main(["hil", "--spawn", board, "--slots", "2"]) == 2
    err = capsys.readouterr().err
    assert "the board printed: \\x1b]0;owned\\x07\\x1b[2J\\xff" in err
    assert "\x1b" not in err and "\x07" not in err


def test_the_hosts_work_per_slot_does_not_grow_with_the_run(py_board, tmp_path, monkeypatch):
    """Each slot commits one slot row, one checkpoint of constant size and the run's count:
    nothing re-reads or rewrites the history (counted in rows changed and statements run)."""
    folder, argv = py_board
    monkeypatch.chdir(folder)
    per_slot = []
    save_chunk = Store.save_chunk

    def counting(self, run_id, rows, slot, state, pose, hall, *rest):
        statements = []
        self.db.set_trace_callback(statements.append)
        changes = self.db.total_changes
        try:
            save_chunk(self, run_id, rows, slot, state, pose, hall, *rest)
        finally:
            self.db.set_trace_callback(None)
        if hall is None:
            kinds = sorted(s.split()[0] for s in statements)
            shape = re.sub(r"-?[0-9][0-9.e+-]*", "0", json.dumps(state))  # numbers as 0
            per_slot.append((len(rows), self.db.total_changes - changes, kinds, shape))

    monkeypatch.setattr(Store, "save_chunk", counting)
    args = ["hil", "--spawn", " ".join(argv), "--slots", "60", *SHAPE, "--quiet"]
    assert main([*args, "--out", str(tmp_path / "results")]) == 0
    assert len(per_slot) == 60
    first, last = per_slot[1], per_slot[-1]
    assert first == last and first[0] == 1 and first[1] == 3  # a slot, a checkpoint, the run
    assert "SELECT" not in first[2]
    assert len({p[3] for p in per_slot}) == 1  # one checkpoint shape, whatever the slot


def test_the_host_keeps_the_robots_state_of_the_last_slot_only(py_board):
    folder, argv = py_board
    transport = SpawnTransport(argv, cwd=str(folder))
    logged = []
    try:
        host = HilHost(transport, SETTINGS, warn=lambda m: None, on_slot=logged.append)
        host.run()
    finally:
        transport.close()
    assert [r.world is None for r in logged] == [True] * (SETTINGS.slots - 1) + [False]
