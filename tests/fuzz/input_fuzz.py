"""Seeded fuzzing of embevo's inputs: configs, --set overrides, ASCII and TOML arenas, and
the plans of `embevo sweep` and `embevo reproduce` (--grid, --seeds, plan.json).

Each `fuzz_*` function makes `n` inputs from a `random.Random`, feeds each to the real entry
point (`load_config`, `load_arena`, and for what they accept the checks `embevo run` makes
before it writes: `check_resources` and `new_experiment`), and counts the outcomes: a
success, a clean error (an `EmbevoError`), a traceback (any other exception) or a hang (a
case over the time limit). A refusal must leave no folder. Run as a script for more cases:
`python tests/fuzz/input_fuzz.py 10000` prints the counts.
"""

from __future__ import annotations

import json
import math
import random
import signal
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

TIME_LIMIT = 30.0  # seconds per case (the simulator is compiled before the first)
EXAMPLES = 5  # tracebacks and hangs kept, with their inputs, for the failure message


class Hang(Exception):
    """A case ran past the time limit."""


def _on_alarm(signum: int, frame: Any) -> None:
    raise Hang(f"over {TIME_LIMIT} s")


class Tally:
    """Counts of outcomes, with the first few tracebacks and hangs and their inputs."""

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self.examples: list[str] = []

    def run(self, label: str, case: Callable[[], str], shown: Any) -> None:
        """Run one case; `case` returns what a success was (counted as 'success: <what>')."""
        self.counts["inputs"] += 1
        previous = signal.signal(signal.SIGALRM, _on_alarm)
        signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT)
        try:
            what = case()
            self.counts["success"] += 1
            self.counts[f"success: {what}"] += 1
        except EmbevoError as error:
            self.counts["clean errors"] += 1
            if "\n" in str(error) or not str(error).strip():
                self._bad("multi-line or empty errors", label, shown, repr(error))
        except Hang as error:
            self._bad("hangs", label, shown, str(error))
        except Exception as error:  # noqa: BLE001 - counting them is the point
            self._bad("tracebacks", label, shown, f"{type(error).__name__}: {error}")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)

    def _bad(self, kind: str, label: str, shown: Any, what: str) -> None:
        self.counts[kind] += 1
        if len(self.examples) < EXAMPLES:
            self.examples.append(f"{kind} in {label}: {what[:300]}\n    input: {shown!r:.600}")

    def summary(self) -> str:
        lines = [f"{k}: {v}" for k, v in sorted(self.counts.items())]
        return "\n".join(lines + self.examples)

    def bad(self) -> int:
        return sum(self.counts[k] for k in ("tracebacks", "hangs", "multi-line or empty errors"))


# -- values ----------------------------------------------------------------------------------

WORDS = [
    "", "maze", "open", "field", "loop", "labyrinth", "random", "1", "4", "paper-sim", "epuck",
    "thymio", "bioloid", "online", "restart", "mu-plus-one", "medea", "bounce", "clip",
    "overwrite", "average", "init", "min", "none", "island", "../../x", "/abs", "a/b", "..",
    ".", "x" * 300, "nul\x00byte", "tab\tname", "é", "\u202e", "\x1b]0;title\x07", "a b",
    "C:\\x", "-rf", "name.toml", "arena.txt", "nope.toml",
]  # fmt: skip
INTS = [0, 1, 2, 3, -1, 7, 60, 600, 2**31, 2**63 - 1, 2**63, -(2**63), 10**9, 10**12, 10**20]
FLOATS = [0.0, -0.0, 0.5, 1.0, 1e-320, 1e-300, 4.0, 1e300, 1e308, -1e308, math.inf, -math.inf,
          math.nan]  # fmt: skip


def random_value(rng: random.Random, depth: int = 0) -> Any:
    kind = rng.random()
    if kind < 0.3:
        return rng.choice(INTS) if rng.random() < 0.7 else rng.randint(-(10**6), 10**6)
    if kind < 0.5:
        return rng.choice(FLOATS) if rng.random() < 0.7 else rng.uniform(-10, 10)
    if kind < 0.75:
        return rng.choice(WORDS)
    if kind < 0.8:
        return rng.random() < 0.5
    if kind < 0.9 and depth < 3:
        return [random_value(rng, depth + 1) for _ in range(rng.randint(0, 3))]
    if depth < 3:
        return {rng.choice(WORDS[:20]) or "k": random_value(rng, depth + 1)}
    return 1


def toml_key(key: str) -> str:
    return key if key and all(c.isalnum() or c in "_-" for c in key) else json.dumps(key)


def toml_value(value: Any) -> str:
    """A TOML literal for `value` (strings through JSON's escapes, which TOML shares)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml_text(data: dict[str, Any]) -> str:
    """A TOML document: plain keys first, then one [table] per dict value (one level)."""
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{toml_key(key)}]")
            for k, v in table.items():
                lines.append(f"{toml_key(k)} = {toml_value(v)}")
    return "\n".join(lines) + "\n"


def corrupt(rng: random.Random, data: bytes) -> bytes:
    """`data` with a few random byte edits (inserts, deletions, replacements, non-UTF-8)."""
    data = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        at = rng.randint(0, len(data))
        what = rng.random()
        piece = rng.choice([b"\xff", b"\xc3", b"[", b"]", b"{", b"=", b'"', b"\n", b"\x00",
                            b"#", b".", b"1e999", b"[[[[[[[[", b",", b"'''", bytes([rng.randint(0, 255)])])  # fmt: skip
        if what < 0.4:
            data[at:at] = piece
        elif what < 0.7:
            del data[at : at + rng.randint(1, 5)]
        else:
            data[at : at + len(piece)] = piece
    return bytes(data)


# -- configs ---------------------------------------------------------------------------------


def random_config(rng: random.Random) -> dict[str, Any]:
    from embevo.experiment.config import ALGORITHM_KEYS, PARAMETERS, TOP_LEVEL, VALIDATION

    data: dict[str, Any] = {"name": "fuzz", "runs": 1, "slots": 2, "recovery_steps": 1,
                            "evaluation_steps": 2, "arena": "open"}  # fmt: skip
    kind = rng.choice(["online", "restart", "mu-plus-one", "medea"])
    if kind == "medea":
        data["robots"] = 2
    algorithms: dict[str, Any] = {"a": {"type": kind}}
    for _ in range(rng.randint(0, 4)):
        where = rng.random()
        if where < 0.4:
            key = rng.choice(TOP_LEVEL).name if rng.random() < 0.9 else rng.choice(WORDS)
            data[key] = random_value(rng)
        elif where < 0.55:
            key = rng.choice(VALIDATION).name if rng.random() < 0.9 else rng.choice(WORDS)
            data.setdefault("validation", {})[key] = random_value(rng)
        elif where < 0.9:
            names = list(PARAMETERS) + [k.name for k in ALGORITHM_KEYS] + ["seed", "n_genes"]
            algorithms["a"][rng.choice(names)] = random_value(rng)
        elif where < 0.95:
            algorithms[rng.choice(WORDS)] = {"type": rng.choice(WORDS[:20])}
        else:
            data.pop(rng.choice(list(data)), None)
    # Keep most accepted configs small, so that their checks run in the time limit.
    if rng.random() < 0.8:
        for key in ("runs", "slots", "robots"):
            if isinstance(data.get(key), int) and not isinstance(data[key], bool):
                data[key] = max(-3, min(data[key], 3))
    data["algorithms"] = algorithms
    return data


def config_bytes(rng: random.Random, data: dict[str, Any]) -> bytes:
    text = toml_text({k: v for k, v in data.items() if k != "algorithms"})
    for label, spec in data["algorithms"].items():
        text += f"[algorithms.{toml_key(label)}]\n" + toml_text(spec)
    raw = text.encode("utf-8", "surrogatepass")
    return corrupt(rng, raw) if rng.random() < 0.25 else raw


def _check_accepted(config: Any, folder: Path) -> str:
    """What `embevo run` does with an accepted config before and while writing: the
    resource checks, then (for small experiments) the experiment's creation."""
    from embevo.experiment.preflight import check_resources
    from embevo.experiment.runner import new_experiment, plan_runs

    check_resources(config, folder)
    if config["runs"] * config["robots"] * len(config.algorithms) > 20:
        return "checked"
    plan_runs(config)  # start poses and algorithms: refused before anything is written
    if sum(map(ord, folder.name)) % 8:  # one in 8 is made (making is slow: it syncs the disk)
        return "planned"
    try:
        store = new_experiment(folder, config)
    except EmbevoError:
        if folder.exists():
            raise AssertionError(f"a refused experiment left its folder {folder}") from None
        raise
    store.close()
    return "created"


def fuzz_configs(rng: random.Random, n: int, tally: Tally | None = None) -> Tally:
    """`n` fuzzed config files through load_config and the checks before writing."""
    from embevo.experiment.config import load_config

    tally = tally or Tally()
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        for k in range(n):
            raw = config_bytes(rng, random_config(rng))
            path = Path(tmp) / f"c{k}.toml"
            path.write_bytes(raw)
            folder = Path(tmp) / f"out{k}"

            def case(path: Path = path, folder: Path = folder) -> str:
                return _check_accepted(load_config(path), folder)

            tally.run("config", case, raw)
            path.unlink()
    return tally


# -- --set -----------------------------------------------------------------------------------


SENSIBLE = ["slots=3", "runs=2", "seed=5", "sensor_noise=0.1", "validation.top=3", "start=1",
            "algorithms.a.restart_after=3", "algorithms.a.bounds=clip", "arena=maze",
            "name=other", "algorithms.a.hall_of_fame_size=4", "checkpoint_every=1"]  # fmt: skip


def random_override(rng: random.Random) -> str:
    from embevo.experiment.config import PARAMETERS, TOP_LEVEL, VALIDATION

    if rng.random() < 0.3:  # a sensible one, so that some lists of overrides are accepted
        return rng.choice(SENSIBLE)
    paths = [k.name for k in TOP_LEVEL] + [f"validation.{k.name}" for k in VALIDATION]
    paths += [f"algorithms.a.{name}" for name in PARAMETERS] + ["algorithms.a", "algorithms"]
    roll = rng.random()
    if roll < 0.7:
        path = rng.choice(paths)
    elif roll < 0.8:
        path = ".".join(rng.choice(WORDS[:25]) for _ in range(rng.randint(1, 12)))
    elif roll < 0.9:
        path = rng.choice(["", ".", "..", "a..b", " slots ", "slots.", "=", "validation." * 20])
    else:
        path = rng.choice(WORDS)
    roll = rng.random()
    if roll < 0.6:
        text = toml_value(random_value(rng))
    elif roll < 0.8:
        text = rng.choice(WORDS)
    else:
        text = rng.choice(["[" * 2000, "[" * 3000 + "]" * 3000, "{a = " * 600, '"', "'", "1e",
                           "nan", "-inf", "0x10", "1_000", "true", "[1, 2", "a\nb", "="])  # fmt: skip
    return f"{path}={text}" if rng.random() < 0.95 else path


def fuzz_overrides(rng: random.Random, n: int, tally: Tally | None = None) -> Tally:
    """`n` fuzzed lists of --set items over a valid config."""
    from embevo.experiment.config import load_config

    tally = tally or Tally()
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        base = Path(tmp) / "base.toml"
        base.write_text(
            'name = "fuzz"\nruns = 1\nslots = 2\narena = "open"\n[algorithms.a]\ntype = "restart"\n'
        )
        for k in range(n):
            items = [random_override(rng) for _ in range(rng.randint(1, 3))]
            folder = Path(tmp) / f"out{k}"

            def case(items: list[str] = items, folder: Path = folder) -> str:
                return _check_accepted(load_config(base, items), folder)

            tally.run("--set", case, items)
    return tally


# -- arenas ----------------------------------------------------------------------------------


def random_ascii_arena(rng: random.Random) -> bytes:
    rows, cols = rng.randint(1, 14), rng.randint(1, 14)
    valid = rng.random() < 0.6
    grid = []
    for r in range(rows):
        row = ""
        for c in range(cols):
            border = r in (0, rows - 1) or c in (0, cols - 1)
            if valid and border:
                row += "#"
            elif rng.random() < 0.97 or not valid:
                row += rng.choice("....#o") if valid else rng.choice("#.o123456789 x\t")
            else:
                row += rng.choice("123456789")
        grid.append(row)
    if valid and rows > 2 and cols > 2:
        r, c = rng.randint(1, rows - 2), rng.randint(1, cols - 2)
        grid[r] = grid[r][:c] + "1" + grid[r][c + 1 :]
    header = []
    if valid:
        header.append(f"cell = {rng.choice(['0.5', '0.25', '0.3'])}")
        for _ in range(rng.randint(0, 2)):
            key = rng.choice(["name", "clearance", "heading 1"])
            header.append(f"{key} = {rng.choice(['0.05', '90', '-30', '0.1'])}")
    elif rng.random() < 0.95:
        header.append(
            f"cell = {rng.choice(['0.5', '0.25', '1', '0', '-1', 'nan', 'inf', '1e300', '1e-300', 'x', ''])}"
        )
    for _ in range(0 if valid else rng.randint(0, 3)):
        key = rng.choice(["name", "clearance", "heading 1", "heading 2", "heading 0", "cel", "x"])
        value = rng.choice(["0.05", "90", "nan", "-inf", "1e308", "abc", "", "0.001", "720"])
        header.append(f"{key} = {value}")
    if rng.random() < 0.2:
        header.append("; a comment")
    raw = ("\n".join(header + grid) + "\n").encode()
    return corrupt(rng, raw) if not valid and rng.random() < 0.4 else raw


def _point(rng: random.Random) -> Any:
    if rng.random() < 0.9:
        return [rng.choice([0, 1, 2, 0.5, 1.5, 3, -1]), rng.choice([0, 1, 2, 0.5, 1.5, 3, -1])]
    return rng.choice([[rng.choice(FLOATS), 0], [0], [0, 0, 0], "p", [True, 1], [1e5, 1e5 + 1e-9]])


def random_toml_arena(rng: random.Random) -> bytes:
    data: dict[str, Any] = {}
    valid = rng.random() < 0.6
    if valid or rng.random() < 0.5:
        data["boundary"] = [[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
        if not valid and rng.random() < 0.5:
            at = rng.randint(0, 4)
            data["boundary"].insert(at, data["boundary"][at])  # a repeated point
    elif rng.random() < 0.9:
        data["boundary"] = [_point(rng) for _ in range(rng.randint(0, 6))]
    if valid:
        data["walls"] = [
            [[round(rng.uniform(0.1, 1.9), 2), round(rng.uniform(0.1, 1.9), 2)] for _ in range(2)]
            for _ in range(rng.randint(0, 3))
        ]
        data["obstacles"] = [[rng.uniform(0.2, 1.8), rng.uniform(0.2, 1.8), 0.1]] * rng.randint(
            0, 1
        )
    else:
        if rng.random() < 0.6:
            data["walls"] = [[_point(rng) for _ in range(rng.randint(0, 4))] for _ in range(3)]
        if rng.random() < 0.4:
            data["obstacles"] = [
                [rng.choice([0.5, 1, 1.5]), 1, rng.choice([0.1, 0, -1, 1e-300, 5])]
            ]
        if rng.random() < 0.2:
            data["clearance"] = rng.choice(FLOATS + [0.05, "x"])
        if rng.random() < 0.2:
            data["name"] = rng.choice(WORDS)
        if rng.random() < 0.1:
            data[rng.choice(WORDS) or "k"] = random_value(rng)
    poses: dict[str, Any] = {}
    for _ in range(rng.randint(0 if rng.random() < 0.1 else 1, 3)):
        x, y = rng.choice([0.3, 0.5, 1, 1.5, 1.9, 3]), rng.choice([0.3, 0.5, 1, 1.5])
        heading = (
            rng.choice([0, 90, -45, 1e308, math.nan, math.inf, 400]) if rng.random() < 0.3 else 0
        )
        poses[rng.choice(["a", "b", "1", "c d", ""])] = [x, y, heading]
    data["poses"] = poses
    raw = toml_text(data).encode("utf-8", "surrogatepass")
    return corrupt(rng, raw) if rng.random() < 0.25 else raw


def _check_arena(path: Path) -> str:
    """Load the arena as `embevo run` and `embevo show` do; what loads must also step."""
    import numpy as np

    from embevo.experiment.preflight import grid_bytes
    from embevo.sim import BatchWorld, get_robot, load_arena

    arena = load_arena(str(path))
    robot = get_robot("paper-sim")
    if grid_bytes(arena, robot) > 2e6:
        return "loaded (a world for it is slow to build)"
    world = BatchWorld(arena, robot, len(arena.poses))
    world.reset(arena.poses)
    genomes = np.linspace(-1, 1, len(arena.poses) * robot.n_genes).reshape(len(arena.poses), -1)
    fitness = world.run_slot(genomes, 1, 3)
    if not np.all(np.isfinite(fitness)):
        raise AssertionError(f"non-finite fitness {fitness} in arena {path}")
    return "loaded and stepped"


def fuzz_arenas(rng: random.Random, n: int, suffix: str, tally: Tally | None = None) -> Tally:
    """`n` fuzzed arena files (".txt" ASCII or ".toml") through load_arena and a world."""
    tally = tally or Tally()
    make = random_ascii_arena if suffix == ".txt" else random_toml_arena
    _check_arena(Path(__file__).parents[2] / "src" / "embevo" / "sim" / "arenas" / "open.toml")
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        for k in range(n):
            raw = make(rng)
            path = Path(tmp) / f"a{k}{suffix}"
            path.write_bytes(raw)
            tally.run(f"arena{suffix}", lambda path=path: _check_arena(path), raw)
            path.unlink()
    return tally


# -- command lines -----------------------------------------------------------------------


def _main_exit(argv: list[str]) -> str:
    """`embevo ARGV` in this process: 'success' on exit 0, EmbevoError on exit 2 (a usage
    error or a refusal, which must leave its --out missing)."""
    import contextlib
    import io

    from embevo.cli.main import main

    out = argv[argv.index("--out") + 1] if "--out" in argv else None
    existed = out is not None and _exists(out)
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as stop:  # argparse
            code = stop.code
    if code == 0:
        return "exit 0"
    if code != 2:
        raise AssertionError(f"exit status {code}: {stderr.getvalue()[-300:]}")
    message = stderr.getvalue().strip().splitlines()[-1]
    if out is not None and not existed and _exists(out) and argv[0] == "run":
        raise AssertionError(f"a refusal left {out}: {message}")
    raise EmbevoError(message)


def _exists(path: str) -> bool:
    try:
        return Path(path).exists()
    except OSError:  # a name too long to be a file
        return False


def fuzz_cli(rng: random.Random, n: int, tally: Tally | None = None) -> Tally:
    """`n` fuzzed command lines of `embevo run`, `validate` and `show`, in this process."""
    tally = tally or Tally()
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        root = Path(tmp)
        (root / "file").write_text("x")
        (root / "folder").mkdir()
        (root / "bad.toml").write_bytes(b"slots = \xff\n")
        (root / "ok.toml").write_text(
            'runs = 1\nslots = 1\nrecovery_steps = 1\nevaluation_steps = 1\narena = "open"\n'
            '[algorithms.a]\ntype = "online"\n'
        )
        places = [str(root / p) for p in ("file", "folder", "file/x", "new", "x" * 300, "")]
        places += ["/proc/x", str(root / ("y" * 300) / "z")]
        for k in range(n):
            command = rng.choice(["run", "validate", "show"])
            if command == "show":
                arena = rng.choice(["open", "maze", "nope", "x" * 300, str(root / "file"),
                                    str(root / "folder"), str(root / "bad.toml"), ""])  # fmt: skip
                out = rng.choice(places) + rng.choice([".png", "", "/a.png", ".PNG"])
                argv = ["show", arena, "--out", out] + rng.choice(
                    [[], ["--rays"], ["--robot", "zz"]]
                )
            elif command == "validate":
                argv = ["validate", rng.choice(places)]
                argv += rng.choice([[], ["--top", rng.choice(["0", "-1", "3", "x", "9" * 5000])]])
            else:
                config = rng.choice([str(root / "ok.toml"), str(root / "bad.toml"),
                                     str(root / "folder"), str(root / "nope.toml")])  # fmt: skip
                out = rng.choice(places) + (f"-{k}" if rng.random() < 0.5 else "")
                argv = ["run", config, "--out", out, "--quiet"]
                argv += rng.choice([[], ["--jobs", rng.choice(["0", "2000", "x", "1"])]])
                if rng.random() < 0.5:
                    argv += ["--set", random_override(rng)]
            tally.run(f"embevo {command}", lambda argv=argv: _main_exit(argv), argv)
    return tally


# -- plans: --grid, --seeds, plan.json ---------------------------------------------------------

GRID_KEYS = ["sensor_noise", "motor_noise", "runs", "slots", "recovery_steps", "seed", "name",
             "validation.top", "algorithms.a.restart_after", "algorithms.a.sigma_init", "arena",
             "algorithms.b.mu", "checkpoint_every", "start", " ", "a..b"]  # fmt: skip
SEEDS = ["1", "2", "3", "0", "-1", "1000", "1001", "10000", "x", "", "auto", "1.5", "9" * 60,
         "2" * 5000, " 2", "1e3"]  # fmt: skip
PLAN_CASE_LIMIT = 2.0  # seconds: a plan is checked in under a second on an idle machine


def random_grid_item(rng: random.Random) -> str:
    """A --grid item: mostly KEY=V1,V2,... with sensible or random values, some of them
    grids of thousands of cells."""
    key = rng.choice(GRID_KEYS) if rng.random() < 0.9 else rng.choice(WORDS)
    roll = rng.random()
    if roll < 0.5:
        count = rng.choice([1, 2, 3, 5, 40, 1001, 3000])
        values = [
            f"{rng.random() * 0.5:.4f}" if rng.random() < 0.5 else str(k + 1) for k in range(count)
        ]
    elif roll < 0.8:
        values = [toml_value(random_value(rng)) for _ in range(rng.randint(1, 4))]
    else:
        values = [rng.choice(WORDS) for _ in range(rng.randint(0, 3))]
    item = f"{key}={','.join(values)}"
    return item if rng.random() < 0.95 else rng.choice(["", "=", key, f"{key}=", "a=1,,2"])


def _plan(rng: random.Random, root: Path, base: Path, k: int) -> str:
    """A sweep or reproduce plan made as the commands make it, checked, written and read
    back (nothing runs)."""
    import tomllib

    from embevo.experiment import sweep as sets
    from embevo.experiment.config import load_config, paper_config

    folder = root / f"plan{k}"
    seeds = sets.seed_count(rng.choice(SEEDS))
    if rng.random() < 0.3:
        config = paper_config()
        plan = {"kind": "reproduce", "seeds": sets.seed_list(config["seed"], seeds), "grid": {},
                "cells": [{"params": {}, "folder": "", "config": config.to_dict()}]}  # fmt: skip
    else:
        grid = sets.parse_grid([random_grid_item(rng) for _ in range(rng.randint(1, 3))])
        sets.check_experiments(math.prod(len(v) for v in grid.values()), seeds)
        config = load_config(base)
        raw = tomllib.loads(base.read_text())
        cells = sets.sweep_cells(raw, str(base), [], grid, folder)
        plan = {"kind": "sweep", "seeds": sets.seed_list(config["seed"], seeds), "grid": {},
                "cells": cells}  # fmt: skip
    sets.check_plan(folder, plan)
    sets.write_plan(folder, plan)
    return f"{len(sets.tasks_of(folder, sets.load_plan(folder, plan['kind'])))} tasks"


def _damaged_plan(rng: random.Random, root: Path, good: bytes, k: int) -> str:
    """A plan.json changed here and there: read back as `--resume` reads it."""
    from embevo.experiment import sweep as sets

    folder = root / f"damaged{k}"
    folder.mkdir()
    data = json.loads(good)
    if rng.random() < 0.5:
        target = data
        path = [rng.choice(["kind", "seeds", "cells", "grid", "margin"])]
        if path[0] == "cells" and rng.random() < 0.7:
            target = data["cells"][0]
            path = [rng.choice(["folder", "config", "params"])]
            if path[0] == "config" and rng.random() < 0.7:
                target = target["config"]
                path = [rng.choice(list(target))]
        target[path[0]] = random_value(rng)
        text = json.dumps(data).encode()
    else:
        text = corrupt(rng, good)
    (folder / "plan.json").write_bytes(text)
    return f"{len(sets.tasks_of(folder, sets.load_plan(folder)))} tasks"


def fuzz_plans(rng: random.Random, n: int, tally: Tally | None = None) -> Tally:
    """`n` fuzzed plans: --grid and --seeds of sweeps and reproduces, and damaged plan.json
    files; each case must end within PLAN_CASE_LIMIT (a 'slow plans' count otherwise)."""
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import load_config

    tally = tally or Tally()
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        root = Path(tmp)
        base = root / "base.toml"
        base.write_text(
            'name = "fuzz"\nruns = 1\nslots = 2\narena = "open"\n[algorithms.a]\ntype = "restart"\n'
            '[algorithms.b]\ntype = "mu-plus-one"\n'
        )
        grid = sets.parse_grid(["sensor_noise=0,0.1"])
        config = load_config(base)
        cells = sets.sweep_cells(config.to_dict(), "base", [], grid, root)
        good = json.dumps({"kind": "sweep", "seeds": [1, 2], "grid": {}, "cells": cells}).encode()
        for k in range(n):
            damaged = rng.random() < 0.3
            start = time.perf_counter()
            if damaged:
                tally.run("plan.json", lambda k=k: _damaged_plan(rng, root, good, k), k)
            else:
                tally.run("--grid/--seeds", lambda k=k: _plan(rng, root, base, k), k)
            if time.perf_counter() - start > PLAN_CASE_LIMIT:
                tally.counts["slow plans"] += 1
    return tally


def fuzz_all(seed: int, n: int, report: Callable[[str], None] | None = None) -> Tally:
    """`n` cases of each kind of file and `n` command lines, from one seed; `report` is told
    the counts so far after each kind."""
    tally = Tally()
    rng = random.Random(seed)
    steps: list[tuple[str, Callable[[], Any]]] = [
        ("configs", lambda: fuzz_configs(rng, n, tally)),
        ("--set", lambda: fuzz_overrides(rng, n, tally)),
        ("ASCII arenas", lambda: fuzz_arenas(rng, n, ".txt", tally)),
        ("TOML arenas", lambda: fuzz_arenas(rng, n, ".toml", tally)),
        ("command lines", lambda: fuzz_cli(rng, n, tally)),
        ("plans", lambda: fuzz_plans(rng, n, tally)),
    ]
    for name, step in steps:
        before = Counter(tally.counts)
        step()
        if report:
            done = {
                k: v - before.get(k, 0) for k, v in tally.counts.items() if v > before.get(k, 0)
            }
            report(f"{name}: {done}")
    return tally


if __name__ == "__main__":
    cases = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    start = time.perf_counter()
    result = fuzz_all(
        int(sys.argv[2]) if len(sys.argv) > 2 else 1, cases, lambda t: print(t, flush=True)
    )
    print(result.summary())
    print(f"{time.perf_counter() - start:.1f} s")
