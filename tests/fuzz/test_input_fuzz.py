"""Seeded fuzz of configs, --set, ASCII and TOML arenas (input_fuzz.py): every input ends
in a success or a clean one-line EmbevoError, never another exception, never a hang, and
a refusal leaves no folder. `python tests/fuzz/input_fuzz.py N` runs more and prints the
counts."""

import random
import subprocess
import sys

import pytest
from input_fuzz import (
    Tally,
    config_bytes,
    fuzz_arenas,
    fuzz_cli,
    fuzz_configs,
    fuzz_overrides,
    fuzz_plans,
    random_config,
)

CASES = 500  # per kind of file: 2,000 inputs, and 200 command lines


def assert_clean(tally: Tally, n: int) -> None:
    assert tally.counts["inputs"] == n, tally.summary()
    assert tally.bad() == 0, tally.summary()
    assert tally.counts["success"] + tally.counts["clean errors"] == n, tally.summary()
    # Both outcomes reached: the fuzz is neither all garbage nor all valid.
    assert tally.counts["success"] > n // 50 and tally.counts["clean errors"] > n // 50


@pytest.mark.slow
def test_configs_fuzzed():
    tally = fuzz_configs(random.Random(11), CASES)
    assert_clean(tally, CASES)
    assert tally.counts["success: created"] > 0  # real experiments were made too
    print("\nconfigs:", dict(tally.counts))


def test_overrides_fuzzed():
    tally = fuzz_overrides(random.Random(12), CASES)
    assert_clean(tally, CASES)
    print("\n--set:", dict(tally.counts))


@pytest.mark.slow
def test_ascii_arenas_fuzzed():
    tally = fuzz_arenas(random.Random(13), CASES, ".txt")
    assert_clean(tally, CASES)
    print("\nASCII arenas:", dict(tally.counts))


def test_toml_arenas_fuzzed():
    tally = fuzz_arenas(random.Random(14), CASES, ".toml")
    assert_clean(tally, CASES)
    print("\nTOML arenas:", dict(tally.counts))


@pytest.mark.slow
def test_command_lines_fuzzed():
    tally = fuzz_cli(random.Random(16), 200)
    assert_clean(tally, 200)
    print("\ncommand lines:", dict(tally.counts))


def test_plans_fuzzed():
    """--grid and --seeds of sweeps and reproduces, and damaged plan.json files: each a
    plan written and read back or a clean one-line refusal, each checked quickly."""
    tally = fuzz_plans(random.Random(17), 300)
    assert_clean(tally, 300)
    assert tally.counts["slow plans"] == 0, tally.summary()
    print("\nplans:", dict(tally.counts))


def test_the_tally_catches_tracebacks_and_hangs(monkeypatch):
    import input_fuzz

    monkeypatch.setattr(input_fuzz, "TIME_LIMIT", 0.2)
    tally = Tally()
    tally.run("x", lambda: str(1 / 0), "1/0")
    tally.run("x", lambda: [None for _ in iter(int, 1)], "forever")
    assert tally.counts["tracebacks"] == 1 and tally.counts["hangs"] == 1
    assert tally.bad() == 2 and "ZeroDivisionError" in tally.summary()


VALID = (
    'name = "ok"\nruns = 1\nslots = 2\nrecovery_steps = 1\nevaluation_steps = 1\n'
    'arena = "open"\n[algorithms.a]\ntype = "restart"\n'
)


def test_real_embevo_run_on_fuzzed_configs(tmp_path):
    """A handful of configs through the real command: a valid one, one with an unsafe
    --set name, and fuzzed ones: exit 0 or 2, never a traceback, and a refusal leaves no
    folder."""
    rng = random.Random(15)
    outcomes = set()
    for k in range(4):
        config = tmp_path / f"c{k}.toml"
        if k < 2:
            config.write_text(VALID)
        else:
            config.write_bytes(config_bytes(rng, random_config(rng)))
        out = tmp_path / f"out{k}"
        argv = [sys.executable, "-m", "embevo.cli.main", "run", str(config), "--out", str(out)]
        if k == 1:
            argv += ["--set", "name=../../escape"]
        result = subprocess.run(argv + ["--quiet"], capture_output=True, text=True, timeout=300)
        assert result.returncode in (0, 2), result.stderr
        assert "Traceback" not in result.stderr, result.stderr
        if result.returncode == 2:
            assert result.stderr.startswith("embevo run: error: "), result.stderr
            assert result.stderr.count("\n") == 1, result.stderr
            assert not out.exists(), f"a refusal left {out}"
        else:
            assert (out / "results.sqlite").is_file()
        outcomes.add(result.returncode)
    assert outcomes == {0, 2}
    assert not (tmp_path.parent / "escape").exists()
