"""How many times one `embevo run` checks its config, and builds an algorithm, in this process.

Runs `embevo run` (then `embevo run --resume` of the finished folder) in-process under
cProfile on a small config and counts the calls of `embevo.experiment.config.validate` and of
`embevo.experiment.algorithms.make` (each a whole optimizer for `cma-es` or `nevergrad`):

    python benchmarks/config_checks.py [--jobs N]

With --jobs N the worker processes are not counted here (each receives the checked config).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
from pathlib import Path

from embevo.cli.main import main

CONFIG = """\
name = "checks"
slots = 6
runs = 2
checkpoint_every = 3
evaluation_steps = 5
recovery_steps = 2
[validation]
top = 2
steps = 5
[algorithms.online]
type = "online"
[algorithms.restart]
type = "restart"
"""


def counts(argv: list[str]) -> dict[str, int]:
    """The calls of each counted function while `embevo ARGV` runs."""
    profile = cProfile.Profile()
    profile.enable()
    try:
        main(argv)
    except SystemExit:
        pass
    finally:
        profile.disable()
    stats = pstats.Stats(profile).stats  # (file, line, name) -> (cc, nc, tt, ct, callers)
    wanted = {("config.py", "validate"): "validate", ("algorithms.py", "make"): "make"}
    out = dict.fromkeys(wanted.values(), 0)
    for (file, _line, name), (_cc, calls, *_rest) in stats.items():
        key = (Path(file).name, name)
        if key in wanted and "experiment" in file:
            out[wanted[key]] += calls
    return out


def run() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=1)
    jobs = str(parser.parse_args().jobs)
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "c.toml"
        config.write_text(CONFIG)
        out = Path(tmp) / "out"
        fresh = counts(["run", str(config), "--out", str(out), "--jobs", jobs])
        resume = counts(["run", "--resume", str(out), "--jobs", jobs])
    for what, found in (("embevo run", fresh), ("embevo run --resume", resume)):
        print(f"{what}: validate() {found['validate']} times, algorithms.make() {found['make']}")


if __name__ == "__main__":
    run()
