"""`embevo new`: each template writes a commented config that validates and runs as written."""

import tomllib
from pathlib import Path

import pytest

from embevo.cli.main import main
from embevo.experiment.config import load_config, validate
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store
from embevo.experiment.templates import TEMPLATES, render

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# A tiny run of a template: the same keys, a few short slots.
TINY = [
    "runs=1",
    "slots=3",
    "recovery_steps=2",
    "evaluation_steps=4",
    "validation.top=2",
    "validation.steps=4",
]


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_each_template_is_commented_and_holds_its_values(name, tmp_path):
    path = tmp_path / f"{name}.toml"
    assert main(["new", str(path), "--from", name]) == 0
    text = path.read_text()
    config = load_config(path)
    assert config.to_dict() == validate(TEMPLATES[name].values).to_dict()
    # every top-level key is written with its meaning above it
    raw = tomllib.loads(text)
    lines = text.splitlines()
    for key in ("seed", "arena", "runs", "slots", "sensor_noise"):
        assert key in raw
        at = next(i for i, line in enumerate(lines) if line.startswith(f"{key} = "))
        assert lines[at - 1].startswith("# ")


@pytest.mark.parametrize(
    "name", ["paper", "islands", "mu-plus-one", "noisy-sensors", "forage", "phototaxis", "explore"]
)
def test_a_template_is_the_example_of_the_same_name(name):
    example = EXAMPLES / f"{name}.toml"
    if not example.exists():
        pytest.skip(f"no examples/{name}.toml")
    assert validate(TEMPLATES[name].values).to_dict() == load_config(example).to_dict()


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_a_tiny_run_of_each_template_works(name, tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(render(name))
    config = load_config(path, TINY)
    with new_experiment(tmp_path / "out", config) as store:
        execute(store, jobs=1)
    with Store(tmp_path / "out") as store:
        runs = store.runs()
        assert len(runs) == len(config.algorithms) * config["robots"]
        assert all(r["finished"] and r["slots_done"] == 3 for r in runs)


def test_new_refuses_to_overwrite_and_names_bad_input(tmp_path, capsys):
    path = tmp_path / "c.toml"
    assert main(["new", str(path)]) == 0
    assert main(["new", str(path)]) == 2
    assert "already exists (give --force" in capsys.readouterr().err
    assert main(["new", str(path), "--force", "--from", "quick"]) == 0
    assert load_config(path)["name"] == "quick"
    assert main(["new", str(tmp_path / "c.txt")]) == 2
    assert "expected a .toml file name" in capsys.readouterr().err
