"""One front door: a config run by `embevo run --set runs=1` and by `embevo hil CONFIG` on
the generic MicroPython board (the unix port) gives the same slots (kind, fitness, event,
champion's fitness, sigma, re-evaluations), the same start pose and seed, and the same hall
of fame. The config has sensor and motor noise, so that the noise streams count too."""

import pytest
from hil_helpers import MICROPYTHON, needs_micropython

from embevo.cli.main import main
from embevo.experiment.store import Store
from embevo.hil.firmware import write_bundle

CONFIG = """
name = "same"
seed = 5
slots = 12
recovery_steps = 3
evaluation_steps = 4
sensor_noise = 0.02
motor_noise = 0.01
checkpoint_every = 5
{extra}

[algorithms.{label}]
{table}
"""
CASES = {
    "perceptron, restart": ("", "restart", 'type = "restart"\nrestart_after = 3'),
    "a 7-sensor robot, MLP, (mu+1)": (
        'robot = "bioloid"\ncontroller = "mlp"\nhidden = [4]',
        "mu",
        'type = "mu-plus-one"\nmu = 3',
    ),
}


def logged(folder, label):
    with Store(folder) as store:
        (run,) = store.runs()
        rows = [row[1:] for row in store.slot_rows(run["run_id"])]
        start = (run["seed"], run["start_x"], run["start_y"], run["start_heading"])
        return rows, start, store.hall_of_fame(label)


@needs_micropython
@pytest.mark.parametrize("case", CASES)
def test_embevo_run_and_embevo_hil_give_the_same_run(case, tmp_path, monkeypatch, capsys):
    extra, label, table = CASES[case]
    config = tmp_path / "exp.toml"
    config.write_text(
        CONFIG.format(extra=extra, label=label, table=table + "\nhall_of_fame_size = 3")
    )
    assert (
        main(["run", str(config), "--set", "runs=1", "--out", str(tmp_path / "run"), "--quiet"])
        == 0
    )
    board = tmp_path / "board"
    write_bundle(board, mpy=True)
    monkeypatch.chdir(board)  # the board's journal
    spawn = f"{MICROPYTHON} -X heapsize=96k main.py"
    assert (
        main(["hil", str(config), "--spawn", spawn, "--out", str(tmp_path / "hil"), "--quiet"]) == 0
    )
    rows, start, hall = logged(tmp_path / "run", label)
    assert logged(tmp_path / "hil", label) == (rows, start, hall)
    assert len(rows) == 12 and len({row[3] for row in rows}) >= 2 and hall


@pytest.mark.parametrize(
    "text,args,message",
    [
        ("robots = 2\n", [], "key 'robots' is 2: a HIL run has one robot"),
        ('fitness = "x:y"\n', [], "key 'fitness'"),
        ('task = "forage"\n', [], "key 'task' is 'forage': the board scores the paper's"),
        ("", ["--slots", "0"], "--slots must be >= 1, got 0"),
        ("", ["--set", "slots=0"], "key 'slots' must be >= 1, got 0"),
        ("", ["--label", "b"], "--label b: no such algorithm (its algorithms: a)"),
        ("[algorithms.b]\ntype = 'online'\n", [], "pick one with --label (its algorithms: b, a)"),
        ("", ["--resume", "x"], "--resume takes the run's settings from its folder: drop CONFIG"),
    ],
)
def test_a_config_that_no_board_runs_is_one_clear_line(text, args, message, tmp_path, capsys):
    config = tmp_path / "exp.toml"
    config.write_text(text + "[algorithms.a]\ntype = 'restart'\n")
    out = tmp_path / "out"
    where = [] if "--resume" in args else ["--out", str(out)]
    assert main(["hil", str(config), "--spawn", "no-such-board", *args, *where]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()
