"""Any robot, any controller: the board learns the sensor count and the genome length at
INIT. Every robot preset, the perceptron, the MLP and the Elman network, (1+1)-restart
and (mu+1)-online, on the generic MicroPython board (the unix port), each a short run that
must end as the same run in process."""

import dataclasses

import pytest
from hil_helpers import MICROPYTHON, needs_micropython

from embevo.cli.main import main
from embevo.hil.firmware import write_bundle
from embevo.hil.host import HilHost, HilSettings, SpawnTransport, run_in_process
from embevo.sim.robot import PRESETS

SHORT = HilSettings(slots=8, recovery_steps=2, evaluation_steps=2, hall_of_fame_size=3, seed=3)
CASES = [(robot, "perceptron", "restart") for robot in PRESETS]
CASES += [
    ("paper-sim", kind, algorithm)
    for kind in ("mlp", "elman")
    for algorithm in ("restart", "mu-plus-one")
]
CASES += [("paper-sim", "perceptron", "mu-plus-one"), ("thymio", "elman", "online")]


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    folder = tmp_path_factory.mktemp("any")
    write_bundle(folder, mpy=True)
    return folder


def summary(result):
    return (result.trace(), result.champion, result.champion_fitness, result.hall_of_fame)


@needs_micropython
@pytest.mark.parametrize("robot,controller,algorithm", CASES)
def test_a_robot_and_controller_on_the_board(board, robot, controller, algorithm):
    settings = dataclasses.replace(SHORT, robot=robot, controller=controller, algorithm=algorithm)
    if algorithm == "mu-plus-one":
        settings = dataclasses.replace(settings, params={"mu": 3})
    command = [str(MICROPYTHON), "-X", "heapsize=96k", "main.py"]
    transport = SpawnTransport(command, cwd=str(board))
    try:
        result = HilHost(transport, settings, warn=lambda m: None).run()
    finally:
        transport.close()
    assert summary(result) == summary(run_in_process(settings))
    assert len(result.champion) == settings.shape()[2]


@needs_micropython
def test_embevo_hil_robot_thymio(board, monkeypatch, capsys):
    # 7 sensors: the host hard-coded 8 until protocol v4
    monkeypatch.chdir(board)
    spawn = f"{MICROPYTHON} -X heapsize=40k main.py"
    shape = ["--slots", "3", "--recovery-steps", "2", "--evaluation-steps", "2", "--quiet"]
    assert main(["hil", "--spawn", spawn, "--robot", "thymio", *shape]) == 0
    assert "3 slots" in capsys.readouterr().out
