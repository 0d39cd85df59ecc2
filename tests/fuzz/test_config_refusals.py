"""The issue's reproducers against configs and --set: each a clear EmbevoError naming the
file or key and what was expected, never another exception."""

from pathlib import Path

import pytest

from embevo.errors import EmbevoError
from embevo.experiment.config import (
    apply_overrides,
    load_config,
    name_problem,
    validate,
)

BASE = '[algorithms.a]\ntype = "restart"\n'


def write(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "exp.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


@pytest.mark.parametrize(
    "text,match",
    [
        ("sensor_noise = nan\n" + BASE, r"exp.toml: key 'sensor_noise' must be a finite number"),
        ("motor_noise = inf\n" + BASE, r"key 'motor_noise' must be a finite number, got inf"),
        ("radio_range = nan\n" + BASE, r"key 'radio_range' must be a finite number"),
        ("radio_range = -inf\n" + BASE, r"key 'radio_range' must be a finite number"),
        ("recovery_steps = 100000000000000000000\n" + BASE, r"'recovery_steps' must be <= 1e\+09"),
        ("evaluation_steps = 10000000000000\n" + BASE, r"'evaluation_steps' must be <= 1e\+09"),
        ("runs = 1000000000\n" + BASE, r"key 'runs' must be <= 100,000"),
        ("slots = 10000000000\n" + BASE, r"key 'slots' must be <= 1e\+09"),
        ("runs = 20000\nrobots = 10\n" + BASE, r"200,000 robot runs, more than the limit"),
        ("seed = -1\n" + BASE, r"key 'seed' must be >= 0"),
        (BASE + "gene_min = -1e308\ngene_max = 1e308\n", r"'algorithms.a.gene_min' must be >="),
        (BASE + "mu = 3\n", r"unknown key 'algorithms.a.mu'"),
        (
            '[algorithms.a]\ntype = "mu-plus-one"\nmu = 1000000000\n',
            r"key 'algorithms.a.mu' must be <= 10,000",
        ),
        (BASE + "hall_of_fame_size = 1000000000\n", r"'algorithms.a.hall_of_fame_size' must be <="),
        (BASE + "sigma_init = 1e301\nsigma_max = 1e301\n", r"'algorithms.a.sigma_init' must be <="),
        (BASE + 'bounds = "wrap"\n', r"'algorithms.a.bounds' must be one of \['bounce', 'clip'\]"),
        (BASE + 'reevaluation = "mean"\n', r"'algorithms.a.reevaluation' must be one of"),
        (BASE + 'restart_sigma = "max"\n', r"'algorithms.a.restart_sigma' must be one of"),
        (BASE + "p_reevaluate = nan\n", r"'algorithms.a.p_reevaluate' must be a finite number"),
        (BASE + "sigma_min = 2.0\nsigma_init = 1.0\n", r"\[algorithms.a\] sigma_init must be in"),
        ('name = "../../x"\n' + BASE, r"key 'name' must be a single folder name"),
        ('name = "/abs"\n' + BASE, r"key 'name' must be a single folder name"),
        ('name = "a/b"\n' + BASE, r"key 'name' must be a single folder name"),
        ('name = ".."\n' + BASE, r"key 'name' must be a single folder name"),
        ('name = ""\n' + BASE, r"key 'name' must be a non-empty folder name"),
        (f'name = "{"x" * 300}"\n' + BASE, r"key 'name' must be at most 100 characters"),
        ('[algorithms."../up"]\ntype = "online"\n', r"algorithm label '../up' must be a single"),
        ("a = " + "[" * 5000 + "]" * 5000 + "\n", r"not valid TOML: nested too deeply"),
        ("a = " + "{b = " * 900 + "1" + "}" * 900 + "\n", r"exp.toml: .*nested"),
        ("slots = 1" + "0" * 5000 + "\n" + BASE, r"exp.toml: not valid TOML"),
        (
            "validation = {top = {a = {b = {c = {d = {e = {f = {g = 1}}}}}}}}\n" + BASE,
            r"nested 9 tables or arrays deep",
        ),
    ],
)
def test_bad_configs_are_refused_with_the_file_and_key(tmp_path, text, match):
    with pytest.raises(EmbevoError, match=match):
        load_config(write(tmp_path, text))


def test_a_folder_given_as_config(tmp_path):
    with pytest.raises(EmbevoError, match=r"is a folder, expected a TOML config file"):
        load_config(tmp_path)


def test_a_non_utf8_config(tmp_path):
    with pytest.raises(EmbevoError, match=r"exp.toml: not UTF-8 text \(byte 7"):
        load_config(write(tmp_path, b"slots= \xff\xfe\n"))


def test_a_huge_config(tmp_path):
    with pytest.raises(EmbevoError, match=r"larger than 1,000,000 bytes"):
        load_config(write(tmp_path, "# " + "x" * 1_000_001 + "\n" + BASE))


@pytest.mark.parametrize(
    "item,match",
    [
        ("name=a/b", r"key 'name' must be a single folder name"),
        ("name=../../x", r"key 'name' must be a single folder name"),
        ("sensor_noise=nan", r"key 'sensor_noise' must be a finite number"),
        ("radio_range=inf", r"key 'radio_range' must be a finite number"),
        ("slots=" + "[" * 3000 + "]" * 3000, r"--set value .*nested too deeply"),
        ("validation" + ".a" * 5000 + "=1", r"at most 8 parts"),
        ("validation..top=1", r"none empty"),
        ("recovery_steps=100000000000000000000", r"'recovery_steps' must be <= 1e\+09"),
        ("algorithms.a.hall_of_fame_size=1000000000", r"hall_of_fame_size' must be <= 100,000"),
        ("algorithms.a=3", r"\[algorithms.a\] must be a table"),
        ("slots.x=3", r"'slots' is not a table"),
    ],
)
def test_bad_overrides_are_refused(tmp_path, item, match):
    with pytest.raises(EmbevoError, match=match):
        load_config(write(tmp_path, "slots = 3\n" + BASE), [item])


def test_a_long_arena_name_is_kept_as_a_string_for_the_arena_check():
    raw = apply_overrides({}, ["arena=" + "x" * 300])
    assert raw == {"arena": "x" * 300}


def test_safe_names_pass():
    for name in ("paper", "mu-plus-one", "run_2.b+c", "expérience", "_x"):
        assert name_problem(name) == ""
    for name in ("", ".", "..", ".hidden", "-rf", "a b", "a\\b", "a\x00b", "x" * 101):
        assert name_problem(name)


def test_non_table_configs():
    with pytest.raises(EmbevoError, match="expected a table"):
        validate([1, 2])  # type: ignore[arg-type]
