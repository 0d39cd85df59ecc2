"""Configs are validated before anything runs, with errors that name the file and key."""

from pathlib import Path

import pytest

from embevo.errors import EmbevoError
from embevo.experiment.config import apply_overrides, load_config, paper_config, schema_markdown

ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.toml"
    path.write_text(text)
    return path


BASE = '[algorithms.a]\ntype = "restart"\n'


@pytest.mark.parametrize(
    "text,match",
    [
        ("slotz = 3\n" + BASE, r"exp.toml: unknown key 'slotz' \(valid keys: .*slots"),
        ('slots = "many"\n' + BASE, r"key 'slots' must be int"),
        ("slots = 0\n" + BASE, r"key 'slots' must be >= 1"),
        ('robot = "roomba"\n' + BASE, r"key 'robot' must be one of"),
        ("[validation]\ntopp = 3\n" + BASE, r"unknown key 'validation.topp'"),
        (
            '[algorithms.a]\ntype = "restart"\nrestart_afterr = 3\n',
            r"unknown key 'algorithms.a.restart_afterr'.*restart_after",
        ),
        (
            '[algorithms.a]\ntype = "restart"\nrestart_after = 0\n',
            r"key 'algorithms.a.restart_after' must be >= 1",
        ),
        ('[algorithms.a]\ntype = "annealing"\n', r"key 'algorithms.a.type' must be one of"),
        ('[algorithms.a]\ntype = "online"\nseed = 3\n', r"unknown key 'algorithms.a.seed'"),
        ("slots = 5\n", r"needs at least one \[algorithms.<label>\]"),
        ("slots = [\n", r"not valid TOML"),
    ],
)
def test_bad_configs_name_the_file_and_key(tmp_path, text, match):
    with pytest.raises(EmbevoError, match=match):
        load_config(write(tmp_path, text))


def test_missing_file(tmp_path):
    with pytest.raises(EmbevoError, match="no such config file"):
        load_config(tmp_path / "nope.toml")


def test_overrides_parse_toml_values():
    raw = apply_overrides(
        {"slots": 3}, ["slots=10", "validation.top=5", "arena=open", "sensor_noise=0.5"]
    )
    assert raw == {"slots": 10, "validation": {"top": 5}, "arena": "open", "sensor_noise": 0.5}
    with pytest.raises(EmbevoError, match="KEY=VALUE"):
        apply_overrides({}, ["slots"])


def test_override_is_validated(tmp_path):
    with pytest.raises(EmbevoError, match="key 'runs' must be >= 1"):
        load_config(write(tmp_path, BASE), ["runs=-3"])


def test_shipped_paper_config_is_the_reproduce_protocol():
    assert load_config(ROOT / "examples" / "paper.toml").to_dict() == paper_config().to_dict()


def test_every_shipped_example_is_valid(monkeypatch):
    # run as their comments say: `--plugins examples` (distance.toml's fitness is there)
    monkeypatch.setenv("EMBEVO_PLUGINS", str(ROOT / "examples"))
    paths = sorted((ROOT / "examples").glob("*.toml"))
    assert {p.name for p in paths} >= {"paper.toml", "islands.toml", "mu-plus-one.toml"}
    for path in paths:
        config = load_config(path)  # raises EmbevoError, naming the file and key, if not
        assert config.algorithms and config["name"] == path.stem


def test_config_docs_are_generated_from_the_schema():
    assert (ROOT / "docs" / "config.md").read_text() == schema_markdown()
