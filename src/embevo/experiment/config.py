"""Experiment configs: a TOML file, checked against one schema before anything runs.

The schema below is the single source of truth: `load_config` validates against it, and
`docs/config.md` is generated from it (`python -m embevo.experiment.config`), so that
the documentation cannot drift. Every error names the file and the key and says what
was expected.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError
from embevo.experiment.algorithms import is_external
from embevo.experiment.limits import MAX_VALIDATION_TOP

# Documented limits (docs/config.md): beyond them a run cannot fit in memory or time, or a
# number overflows the compiled kernels' 64-bit integers.
MAX_SEED = 2**63 - 1  # TOML's integers are signed 64-bit
MAX_RUNS = 100_000  # runs x robots x algorithms, the whole experiment
MAX_ROBOTS = 10_000
MAX_SLOTS = 10**9
MAX_STEPS = 10**9  # recovery_steps, evaluation_steps: a slot's steps (10**9: minutes a slot)
MAX_VALIDATION_STEPS = 10**6  # a validation trajectory is drawn, so it is held in memory
MAX_HALL_OF_FAME = 100_000
MAX_MU = 10_000
MAX_COUNT = 10**9  # checkpoint_every, migration_every, restart_after
MAX_NOISE = 1.0  # sensor_noise, motor_noise: std. dev. on readings in [0, 1], speeds in [-1, 1]
GENE_LIMIT = 1e300  # |gene_min|, |gene_max|, sigma: far from overflow when genes are reflected
MAX_CONFIG_BYTES = 1_000_000
MAX_DEPTH = 8  # tables within tables, and arrays: a config needs 3
MAX_NAME_LENGTH = 100
_SAFE_NAME = re.compile(r"\w[\w.+-]*")


@dataclass(frozen=True)
class Key:
    """One config key: its type, default, allowed range or choices, and what it means.

    Numbers must be finite; `name_like` strings must be a single safe folder name."""

    name: str
    kind: type | tuple[type, ...]
    default: Any
    doc: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None
    name_like: bool = False

    def allowed(self) -> str:
        """The allowed values, as the docs state them."""
        if self.choices:
            return ", ".join(f"`{c}`" for c in self.choices)
        if self.name_like:
            return (
                f"a folder name: letters, digits, `_`, `.`, `+`, `-`, starting with a letter,"
                f" digit or `_`, at most {MAX_NAME_LENGTH} characters"
            )
        low = "" if self.minimum is None else _number(self.minimum)
        high = "" if self.maximum is None else _number(self.maximum)
        if low and high:
            return f"{low} to {high}"
        return f">= {low}" if low else (f"<= {high}" if high else "")


def _number(value: float) -> str:
    """A limit as the docs and errors write it: 10**9 as 1e+09, 2**63 - 1 as such."""
    if value == MAX_SEED:
        return "2**63 - 1"
    if isinstance(value, int) and value >= 10**6 and str(value).rstrip("0") == "1":
        return f"1e+{len(str(value)) - 1:02d}"
    return f"{value:g}" if isinstance(value, float) else f"{value:,}"


TOP_LEVEL = [
    Key(
        "name",
        str,
        "experiment",
        "Name of the experiment (the default output folder is runs/<name>-<timestamp>).",
        name_like=True,
    ),
    Key(
        "seed",
        int,
        2009,
        "Root seed: every run's seeds are spawned from it (numpy SeedSequence).",
        minimum=0,
        maximum=MAX_SEED,
    ),
    Key(
        "arena",
        str,
        "maze",
        "A shipped arena name (see `embevo arenas`) or a path to a .toml or .txt arena file"
        " (limits: docs/sim.md).",
    ),
    Key(
        "robot",
        str,
        "paper-sim",
        "Robot preset.",
        choices=("paper-sim", "bioloid", "epuck", "thymio"),
    ),
    Key(
        "runs",
        int,
        14,
        f"Independent runs per algorithm (runs x robots x algorithms at most {MAX_RUNS:,}).",
        minimum=1,
        maximum=MAX_RUNS,
    ),
    Key(
        "slots",
        int,
        600,
        "Evaluation slots per run (a run refuses to start when its slots would not fit on the disk).",
        minimum=1,
        maximum=MAX_SLOTS,
    ),
    Key(
        "recovery_steps",
        int,
        60,
        "Unscored steps at the start of each slot.",
        minimum=0,
        maximum=MAX_STEPS,
    ),
    Key(
        "evaluation_steps",
        int,
        60,
        "Scored steps of each slot.",
        minimum=1,
        maximum=MAX_STEPS,
    ),
    Key(
        "start",
        str,
        "random",
        "Where each run starts: 'random' (a free pose drawn from the run's seed) or an arena pose name.",
    ),
    Key(
        "sensor_noise",
        (int, float),
        0.0,
        "Std. dev. of Gaussian noise on the normalised sensor readings (which are in [0, 1]).",
        minimum=0,
        maximum=MAX_NOISE,
    ),
    Key(
        "motor_noise",
        (int, float),
        0.0,
        "Std. dev. of Gaussian noise on the normalised motor outputs (which are in [-1, 1]).",
        minimum=0,
        maximum=MAX_NOISE,
    ),
    Key(
        "robots",
        int,
        1,
        "Robots per run. With more than one, they share one arena (they see and bump into each other).",
        minimum=1,
        maximum=MAX_ROBOTS,
    ),
    Key(
        "radio_range",
        (int, float),
        1.0,
        "Radio range in metres: a robot hears the robots this close.",
        minimum=0,
    ),
    Key(
        "checkpoint_every",
        int,
        50,
        "Slots between checkpoints in the database (a killed run resumes from its last one).",
        minimum=1,
        maximum=MAX_COUNT,
    ),
]

# The robot's brain and its task (issue 11): kept apart from TOP_LEVEL, as `hidden` is a list
# and `fitness` is compiled when checked (`_controller_and_fitness`).
CONTROLLER_KEYS = [
    Key(
        "controller",
        str,
        "perceptron",
        "The controller whose weights the genome holds: 'perceptron' (the paper's), 'mlp' (tanh"
        " hidden layers) or 'elman' (one recurrent hidden layer); the genome length follows from"
        " the robot and the controller (docs/platform.md).",
        choices=("perceptron", "mlp", "elman"),
    ),
    Key(
        "hidden",
        list,
        None,
        "Hidden layer sizes: unset for the default ([] for the perceptron, [8] for 'mlp', [6] for"
        " 'elman'); 'mlp' takes 1 to 4 layers, 'elman' one; 1 to 256 units each.",
    ),
    Key(
        "fitness",
        str,
        "obstacle-avoidance",
        "The fitness of a scored step: 'obstacle-avoidance' (the paper's) or 'module:function',"
        " a numba-compilable function of (readings, speeds, pose, start, step) (docs/platform.md).",
    ),
]
CONTROLLER_NAMES = tuple(k.name for k in CONTROLLER_KEYS)

VALIDATION = [
    Key(
        "top",
        int,
        628,
        "Validate the best K hall-of-fame entries of each algorithm by score (0: all).",
        minimum=0,
        maximum=MAX_VALIDATION_TOP,
    ),
    Key(
        "steps",
        int,
        120,
        "Scored steps from each reference pose.",
        minimum=1,
        maximum=MAX_VALIDATION_STEPS,
    ),
    Key(
        "selection",
        (str, list),
        "paper,fraction,all,final,best-per-run",
        "The selection rules `embevo reproduce` and `embevo sweep` judge no_validation_loss"
        " under, the first the headline: `paper` (the best `top`), `fraction` (the same share"
        " of each hall of fame, 30%, or `fraction:F`), `all`, `final` (each run's final"
        " champion), `best-per-run`; comma-separated. They validate every entry these rules"
        " need (`fraction` and `all`: every entry).",
    ),
]

ALGORITHM_KEYS = [
    Key(
        "type",
        str,
        None,
        "Which algorithm: a core one, `cma-es`, `nevergrad`, or `module:Class` (below).",
        choices=tuple(sorted(ALGORITHMS)),
    ),
    Key(
        "exchange",
        str,
        "none",
        "With several robots: 'none' (isolated islands) or 'island' (every `migration_every` slots each robot"
        " sends its champion to the robots in range, where it is the next challenger). mEDEA always broadcasts.",
        choices=("none", "island"),
    ),
    Key(
        "migration_every",
        int,
        10,
        "Slots between migrations of the island model.",
        minimum=1,
        maximum=MAX_COUNT,
    ),
]
EXPERIMENT_ALGORITHM_KEYS = tuple(k.name for k in ALGORITHM_KEYS)
ISLAND_TYPES = ("online", "restart", "mu-plus-one")  # the algorithms that take a migrant
SET_BY_EXPERIMENT = ("seed", "n_genes")  # every algorithm's, never in a config

# The algorithms' constructor parameters that a config may set, by name (shared by every
# algorithm that has one). The schema checks type and range; the constructor then checks
# how they relate (gene_min < gene_max, sigma_min <= sigma_init <= sigma_max, ...). An
# algorithm's parameter missing here is checked by its constructor alone.
PARAMETERS = {
    k.name: k
    for k in [
        Key(
            "gene_min",
            (int, float),
            None,
            "Lower bound of every gene; the first genomes are uniform in [gene_min, gene_max).",
            minimum=-GENE_LIMIT,
            maximum=GENE_LIMIT,
        ),
        Key(
            "gene_max",
            (int, float),
            None,
            "Upper bound of every gene (> gene_min).",
            minimum=-GENE_LIMIT,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_init",
            (int, float),
            None,
            "Mutation step size at the start (sigma_min <= sigma_init <= sigma_max).",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_min",
            (int, float),
            None,
            "Step size after an adoption.",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_max",
            (int, float),
            None,
            "Bound of the step size, which doubles after each rejection (>= sigma_min).",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key("sigma", (int, float), None, "Mutation step size.", minimum=0, maximum=GENE_LIMIT),
        Key(
            "p_reevaluate",
            (int, float),
            None,
            "Probability that a slot re-evaluates the champion.",
            minimum=0,
            maximum=1,
        ),
        Key(
            "reevaluation",
            str,
            None,
            "What a re-evaluation does: 'overwrite' (the new fitness replaces the champion's) or"
            " 'average' (the champion's fitness is the mean of its evaluations as champion).",
            choices=("overwrite", "average"),
        ),
        Key(
            "bounds",
            str,
            None,
            "A mutated gene out of [gene_min, gene_max]: 'bounce' (reflected back in) or 'clip'.",
            choices=("bounce", "clip"),
        ),
        Key(
            "hall_of_fame_size",
            int,
            None,
            "Keep the best K hall-of-fame entries of each run (unset: keep every entry).",
            minimum=1,
            maximum=MAX_HALL_OF_FAME,
        ),
        Key(
            "restart_after",
            int,
            None,
            "Re-evaluations of a champion without a replacement before a restart.",
            minimum=1,
            maximum=MAX_COUNT,
        ),
        Key(
            "restart_sigma",
            str,
            None,
            "Step size after a restart: 'init' (sigma_init) or 'min' (sigma_min).",
            choices=("init", "min"),
        ),
        Key("mu", int, None, "Population size.", minimum=2, maximum=MAX_MU),
        Key(
            "rho",
            (int, float),
            None,
            "Probability that a slot re-evaluates a member.",
            minimum=0,
            maximum=1,
        ),
    ]
}


@dataclass(frozen=True)
class ExperimentConfig:
    """A validated config: plain data, so that it round-trips through TOML, JSON and the database."""

    data: dict[str, Any]

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    @property
    def algorithms(self) -> dict[str, dict[str, Any]]:
        """Label -> {"type": ..., parameters...}, in the order of the file."""
        return self.data["algorithms"]

    def to_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self.data)


def _check(where: str, key: Key, value: Any, prefix: str = "") -> Any:
    name = prefix + key.name
    kinds = key.kind if isinstance(key.kind, tuple) else (key.kind,)
    if isinstance(value, bool) or not isinstance(value, kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise EmbevoError(f"{where}: key '{name}' must be {names}, got {_show(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise EmbevoError(f"{where}: key '{name}' must be a finite number, got {value!r}")
    if key.minimum is not None and value < key.minimum:
        raise EmbevoError(
            f"{where}: key '{name}' must be >= {_number(key.minimum)}, got {_show(value)}"
        )
    if key.maximum is not None and value > key.maximum:
        raise EmbevoError(
            f"{where}: key '{name}' must be <= {_number(key.maximum)}, got {_show(value)}"
        )
    if key.choices is not None and value not in key.choices:
        raise EmbevoError(
            f"{where}: key '{name}' must be one of {list(key.choices)}, got {_show(value)}"
        )
    if key.name_like:
        problem = name_problem(value)
        if problem:
            raise EmbevoError(f"{where}: key '{name}' {problem}")
    return float(value) if key.kind == (int, float) else value


def check_option(option: str, name: str, value: Any) -> Any:
    """The value of a command-line option that sets top-level key or algorithm parameter
    `name`, checked as that key (`embevo hil --slots 0`: "--slots must be >= 1, got 0")."""
    key = {k.name: k for k in TOP_LEVEL}.get(name) or PARAMETERS[name]
    try:
        return _check(option, key, value)
    except EmbevoError as error:
        raise EmbevoError(str(error).replace(f"{option}: key '{name}'", option, 1)) from None


def _show(value: Any) -> str:
    """`value` for an error message: its repr, cut short (a value may be a whole file)."""
    if isinstance(value, int) and abs(value) > 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"


def name_problem(name: str) -> str:
    """Why `name` is not a single safe folder name ('' when it is one).

    Experiment names and algorithm labels become folder and file names, so they may not
    climb out of their folder ("../x"), be absolute ("/x"), hold a separator ("a/b") or be
    longer than a file system allows."""
    if not isinstance(name, str) or not name:
        return "must be a non-empty folder name"
    if len(name) > MAX_NAME_LENGTH or len(name.encode("utf-8", "replace")) > 2 * MAX_NAME_LENGTH:
        return f"must be at most {MAX_NAME_LENGTH} characters, got {len(name)}"
    if not _SAFE_NAME.fullmatch(name):
        return (
            "must be a single folder name of letters, digits, '_', '.', '+' and '-' starting"
            f" with a letter, digit or '_' (no '/', no '..'), got {_show(name)}"
        )
    return ""


def _section(where: str, raw: dict[str, Any], keys: list[Key], section: str = "") -> dict[str, Any]:
    known = {k.name: k for k in keys}
    out: dict[str, Any] = {}
    for name in raw:
        if name not in known:
            valid = ", ".join(sorted(known))
            raise EmbevoError(
                f"{where}: unknown key '{section}{_plain(name)}' (valid keys: {valid})"
            )
    for key in keys:
        out[key.name] = (
            _check(where, key, raw[key.name], section) if key.name in raw else key.default
        )
    return out


def _selection(where: str, value: Any) -> str:
    """`validation.selection` checked, as its canonical comma-separated text."""
    from embevo.analysis.selection import parse_selection

    if isinstance(value, list) and not all(isinstance(v, str) for v in value):
        raise EmbevoError(
            f"{where}: key 'validation.selection' must be a string or a list of strings,"
            f" got {_show(value)}"
        )
    return ",".join(parse_selection(value, where=f"{where}: key 'validation.selection'"))


def _plain(name: str) -> str:
    """A key name from a file, safe to print: cut short, control characters escaped."""
    text = name if len(name) <= 60 else name[:60] + "..."
    return text.encode("unicode_escape").decode("ascii") if not text.isprintable() else text


def _algorithm(where: str, label: str, raw: Any, load_code: bool = True) -> dict[str, Any]:
    problem = name_problem(label)
    if problem:
        raise EmbevoError(f"{where}: algorithm label '{_plain(label)}' {problem}")
    prefix = f"algorithms.{label}"
    if not isinstance(raw, dict):
        raise EmbevoError(f"{where}: [{prefix}] must be a table with at least 'type'")
    if "type" not in raw:
        raise EmbevoError(f"{where}: [{prefix}] lacks 'type' (one of {sorted(ALGORITHMS)})")
    if is_external(raw["type"]):  # a peer optimizer or a user's "module:Class"
        return _external_algorithm(where, prefix, raw, load_code)
    kind = _check(where, ALGORITHM_KEYS[0], raw["type"], prefix + ".")
    cls = ALGORITHMS[kind]
    settings = _section(
        where,
        {k: v for k, v in raw.items() if k in EXPERIMENT_ALGORITHM_KEYS},
        ALGORITHM_KEYS,
        prefix + ".",
    )
    params = {k: v for k, v in raw.items() if k not in EXPERIMENT_ALGORITHM_KEYS}
    for name, value in params.items():
        if name not in cls.param_names or name in SET_BY_EXPERIMENT:
            valid = ", ".join(
                list(EXPERIMENT_ALGORITHM_KEYS)
                + [n for n in cls.param_names if n not in SET_BY_EXPERIMENT]
            )
            raise EmbevoError(
                f"{where}: unknown key '{prefix}.{_plain(name)}' for type '{kind}' (valid keys: {valid})"
            )
        if name in PARAMETERS:
            params[name] = _check(where, PARAMETERS[name], value, prefix + ".")
    if settings["exchange"] == "island" and kind not in ISLAND_TYPES:
        raise EmbevoError(
            f"{where}: [{prefix}] exchange = 'island' needs an algorithm that takes proposals, not '{kind}'"
        )
    try:
        cls(**params)
    except (ValueError, TypeError, OverflowError) as error:
        raise EmbevoError(f"{where}: [{prefix}] {error}") from None
    return {**settings, **params}


# -- the controller and the fitness: `controller`, `hidden`, `fitness` ------------------------


def _controller_and_fitness(where: str, raw: dict[str, Any], load_code: bool) -> dict[str, Any]:
    """The controller keys, checked; `hidden` filled in with its kind's default, and a user
    fitness imported and compiled now (unless `load_code` is off), so that one numba
    refuses is reported before a run."""
    from embevo.sim.controllers import DEFAULT_HIDDEN, controller_spec

    out = _section(where, {k: raw[k] for k in CONTROLLER_NAMES if k in raw}, CONTROLLER_KEYS)
    if out["hidden"] is None:
        out["hidden"] = list(DEFAULT_HIDDEN[out["controller"]])
    try:
        controller_spec(out["controller"], 1, 1, out["hidden"])
    except EmbevoError as error:
        raise EmbevoError(f"{where}: key 'hidden': {error}") from None
    if out["fitness"] != CONTROLLER_KEYS[2].default and load_code:
        from embevo.sim.user_fitness import load_fitness

        try:
            load_fitness(out["fitness"])
        except EmbevoError as error:
            raise EmbevoError(f"{where}: key 'fitness': {error}") from None
    return out


# -- algorithms outside the core: `type = "cma-es"`, `"nevergrad"` or `"module:Class"` ------


def _external_algorithm(
    where: str, prefix: str, raw: dict[str, Any], load_code: bool
) -> dict[str, Any]:
    """A table whose `type` is a peer or an import path: the class must import and follow
    the protocol of `embevo.experiment.algorithms`; its keys are checked when it is built
    (`check_external_algorithms`), once the genome length is known. With `load_code` off,
    nothing is imported (`embevo.plugins`)."""
    from embevo.experiment.algorithms import resolve

    kind = raw["type"]
    try:
        if load_code:
            resolve(kind)
    except EmbevoError as error:
        raise EmbevoError(f"{where}: [{prefix}] {error}") from None
    settings = _section(
        where,
        {k: v for k, v in raw.items() if k in EXPERIMENT_ALGORITHM_KEYS and k != "type"},
        ALGORITHM_KEYS[1:],
        prefix + ".",
    )
    if settings["exchange"] != "none":
        raise EmbevoError(
            f"{where}: [{prefix}] exchange = {settings['exchange']!r} needs an algorithm that"
            f" takes proposals, not {kind!r}"
        )
    params = {k: v for k, v in raw.items() if k not in EXPERIMENT_ALGORITHM_KEYS}
    return {"type": kind, **settings, **params}


def check_external_algorithms(where: str, data: dict[str, Any]) -> None:
    """Build each external algorithm once with the run's genome length and seed 0, so that
    a key it refuses is reported now, naming the file and the table."""
    from embevo.experiment.algorithms import construct, genome_length

    for label, spec in data["algorithms"].items():
        if not is_external(spec["type"]):
            continue
        params = {k: v for k, v in spec.items() if k not in EXPERIMENT_ALGORITHM_KEYS}
        try:
            construct(
                spec["type"], params, n_genes=genome_length(data), seed=0, slots=data["slots"]
            )
        except EmbevoError as error:
            raise EmbevoError(f"{where}: [algorithms.{label}] {error}") from None


def validate(
    raw: dict[str, Any], where: str = "config", *, load_code: bool = True
) -> ExperimentConfig:
    """Check a raw config (as parsed from TOML) and fill in the defaults.

    The one entry point for every config (files, --set, sweeps, the database's copy).
    `load_code=False` checks everything but the code a config names (a user fitness or
    algorithm class), which is then not imported: what reading results needs."""
    if not isinstance(raw, dict):
        raise EmbevoError(f"{where}: expected a table of config keys, got {_show(raw)}")
    _check_depth(where, raw)
    sections = {k.name for k in TOP_LEVEL + CONTROLLER_KEYS} | {"algorithms", "validation"}
    for name in raw:
        if name not in sections:
            raise EmbevoError(
                f"{where}: unknown key '{_plain(str(name))}' (valid keys: {', '.join(sorted(sections))})"
            )
    top = {
        k: v
        for k, v in raw.items()
        if k not in ("algorithms", "validation") and k not in CONTROLLER_NAMES
    }
    data = _section(where, top, TOP_LEVEL)
    data.update(_controller_and_fitness(where, raw, load_code))
    validation = raw.get("validation", {})
    if not isinstance(validation, dict):
        raise EmbevoError(f"{where}: [validation] must be a table")
    data["validation"] = _section(where, validation, VALIDATION, "validation.")
    data["validation"]["selection"] = _selection(where, data["validation"]["selection"])
    algorithms = raw.get("algorithms")
    if not isinstance(algorithms, dict) or not algorithms:
        raise EmbevoError(f"{where}: needs at least one [algorithms.<label>] table with a 'type'")
    data["algorithms"] = {
        label: _algorithm(where, label, spec, load_code) for label, spec in algorithms.items()
    }
    total = data["runs"] * data["robots"] * len(data["algorithms"])
    if total > MAX_RUNS:
        raise EmbevoError(
            f"{where}: {data['runs']} runs x {data['robots']} robots x {len(data['algorithms'])}"
            f" algorithms make {total:,} robot runs, more than the limit {MAX_RUNS:,}"
            " (keys 'runs', 'robots')"
        )
    if load_code:
        check_external_algorithms(where, data)
    for label, spec in data["algorithms"].items():
        if spec["type"] == "medea" and data["robots"] < 2:
            raise EmbevoError(
                f"{where}: [algorithms.{label}] mEDEA needs robots >= 2 (key 'robots' is {data['robots']})"
            )
    return ExperimentConfig(data)


def _check_depth(where: str, raw: Any) -> None:
    """Refuse tables and arrays nested deeper than MAX_DEPTH (without recursing)."""
    stack = [(raw, 1, "")]
    while stack:
        value, depth, path = stack.pop()
        if depth > MAX_DEPTH:
            raise EmbevoError(
                f"{where}: key '{_plain(path)}' is nested {depth} tables or arrays deep,"
                f" expected at most {MAX_DEPTH}"
            )
        if isinstance(value, dict):
            for name, item in value.items():
                stack.append((item, depth + 1, f"{path}.{name}" if path else str(name)))
        elif isinstance(value, list):
            stack.extend((item, depth + 1, f"{path}[{k}]") for k, item in enumerate(value))


def parse_value(text: str) -> Any:
    """A --set value: TOML syntax (1, 0.5, true, "text"), or a bare word taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except RecursionError:
        raise EmbevoError(
            f"--set value {_show(text)}: nested too deeply (at most {MAX_DEPTH} levels)"
        ) from None
    except ValueError:  # TOMLDecodeError, or an integer too long to convert
        if "\n" in text or "\r" in text:
            raise EmbevoError(f"--set value {_show(text)}: expected one line") from None
        return text


def apply_overrides(raw: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply `--set a.b=value` overrides to a raw config."""
    raw = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise EmbevoError(f"--set {_show(item)}: expected KEY=VALUE, e.g. --set slots=100")
        path, text = item.split("=", 1)
        parts = path.strip().split(".")
        if len(parts) > MAX_DEPTH or not all(part.strip() for part in parts):
            raise EmbevoError(
                f"--set {_show(item)}: expected KEY as name or table.name (at most"
                f" {MAX_DEPTH} parts, none empty), e.g. --set validation.top=50"
            )
        parts = [part.strip() for part in parts]
        node = raw
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise EmbevoError(f"--set {_show(item)}: '{_plain(part)}' is not a table")
        node[parts[-1]] = parse_value(text.strip())
    return raw


def load_config(path: str | Path, overrides: list[str] | None = None) -> ExperimentConfig:
    """Read and validate a TOML config file, with optional --set overrides."""
    path = Path(path)
    try:
        if path.is_dir():
            raise EmbevoError(f"{path}: is a folder, expected a TOML config file")
        data = path.read_bytes() if path.stat().st_size <= MAX_CONFIG_BYTES else None
    except FileNotFoundError:
        raise EmbevoError(f"{path}: no such config file") from None
    except OSError as error:
        raise EmbevoError(f"{path}: cannot read the config file ({error.strerror})") from None
    if data is None:
        raise EmbevoError(
            f"{path}: is larger than {MAX_CONFIG_BYTES:,} bytes, expected a small TOML config file"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise EmbevoError(
            f"{path}: not UTF-8 text (byte {error.start}: {error.reason}), expected a TOML config file"
        ) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise EmbevoError(f"{path}: not valid TOML: {error}") from None
    except RecursionError:
        raise EmbevoError(
            f"{path}: not valid TOML: nested too deeply (at most {MAX_DEPTH} levels)"
        ) from None
    except ValueError as error:  # e.g. an integer of more digits than Python converts
        raise EmbevoError(f"{path}: not valid TOML: {error}") from None
    raw = apply_overrides(raw, overrides or [])
    from embevo.plugins import look_near

    look_near(path.resolve().parent)  # named in a refusal of a module found there
    return validate(raw, where=str(path))


def paper_config(**changes: Any) -> ExperimentConfig:
    """The paper's protocol (docs/algorithms.md, section 6): both algorithms, 14 runs x 600 slots."""
    raw: dict[str, Any] = {
        "name": "paper",
        "seed": 2009,
        "algorithms": {
            "online": {"type": "online"},
            "restart": {"type": "restart", "restart_after": 7},
        },
    }
    raw.update(changes)
    return validate(raw, where="paper protocol")


def schema_markdown() -> str:
    """The config reference page, generated from the schema."""
    lines = [
        "# Config keys",
        "",
        "Generated from `embevo.experiment.config` (`python -m embevo.experiment.config > docs/config.md`).",
        "",
        "Every number must be finite (no `nan`, no `inf`) and within its allowed range. A config",
        "that breaks a rule is refused, with the file, the key and what was expected, before any",
        "folder or database exists. So is one whose runs would not fit: `embevo run` estimates the",
        "memory a run needs and the disk its slots take, and refuses (saying how much) what this",
        "machine cannot hold.",
        "",
    ]

    def table(title: str, keys: list[Key], prefix: str = "", defaults: dict | None = None) -> None:
        lines.extend(
            [
                f"## {title}",
                "",
                "| key | type | default | allowed | meaning |",
                "|---|---|---|---|---|",
            ]
        )
        for k in keys:
            kinds = k.kind if isinstance(k.kind, tuple) else (k.kind,)
            kind = " or ".join(t.__name__ for t in kinds)
            default = k.default if defaults is None else defaults[k.name]
            shown = "unset" if default is None else f"`{default!r}`"
            lines.append(f"| `{prefix}{k.name}` | {kind} | {shown} | {k.allowed()} | {k.doc} |")
        lines.append("")

    table("Top level", TOP_LEVEL)
    lines.extend(
        [
            f"The whole experiment holds at most {MAX_RUNS:,} robot runs (runs x robots x",
            "algorithms). Algorithm labels follow the rule of `name`: they name figure files.",
            "",
        ]
    )
    table("Controller and fitness", CONTROLLER_KEYS)
    table("[validation]", VALIDATION, "validation.")
    lines.extend(
        [
            "## [algorithms.LABEL]",
            "",
            "One table per algorithm to compare; `type` picks it, `exchange` and `migration_every` say how",
            "several robots share genomes, and every other key is a parameter of that algorithm's",
            "constructor (`seed` and `n_genes` are set by the experiment: seeds are spawned from the root",
            "seed, the genome length comes from the robot).",
            "",
        ]
    )
    table("[algorithms.LABEL] experiment keys", ALGORITHM_KEYS, "algorithms.LABEL.")
    for name in sorted(ALGORITHMS):
        cls = ALGORITHMS[name]
        defaults = cls().get_params()
        names = [p for p in cls.param_names if p not in SET_BY_EXPERIMENT]
        keys = [
            PARAMETERS.get(p, Key(p, object, None, "(checked by the algorithm)")) for p in names
        ]
        table(f'type = "{name}" ({cls.__name__})', keys, "", defaults)
    lines.extend(
        [
            "## Algorithms outside the core",
            "",
            "- `type = \"cma-es\"` (pycma, needs `pip install 'embevo[peers]'`): `sigma0` = `1.0`,"
            " `popsize` = pycma's default (4 + 3 ln n), `gene_min` = `-4.0`, `gene_max` = `4.0`, and"
            " any pycma option (`cma.CMAOptions()`) by its name. One candidate per slot; a"
            " generation spans `popsize` slots.",
            '- `type = "nevergrad"` (needs `pip install \'embevo[peers]\'`): `optimizer` = `"NGOpt"`'
            " (any name of `nevergrad.optimizers.registry`, e.g. `OnePlusOne`, `TBPSA`), `gene_min` ="
            " `-4.0`, `gene_max` = `4.0`; its budget is the run's `slots`.",
            '- `type = "module:Class"`: a class of your own, imported from an installed module, one'
            " on `PYTHONPATH` or one in a folder named with `--plugins DIR` (below); every other"
            " key of the table goes to its constructor. The protocol: docs/platform.md.",
            "",
        ]
    )
    lines.extend(SECURITY)
    lines.append("")
    return "\n".join(lines)


# The rule of `embevo.plugins` and the other guards, as docs/config.md states them.
SECURITY = [
    "## Security",
    "",
    'A config may name code of its own: `type = "module:Class"` and `fitness = "module:function"`.',
    "Importing a module runs it, so embevo imports such a module only where you chose it:",
    "",
    "- from an installed package or a folder on `PYTHONPATH`,",
    "- from the folder of a script you run (`python my_script.py` calling",
    '  `gymnasium.make("embevo/Maze-v0", fitness="my_task:score")`: its code runs already), or',
    "- from a folder you name: `--plugins DIR` (repeatable; `run`, `sweep`, `validate`, `report`,",
    "  `plot`) or the environment variable `EMBEVO_PLUGINS` (folders separated by `:`).",
    "",
    "Never from the working folder, the config's folder or a results folder unless you name",
    "it (even when `python -m embevo` puts the working folder on Python's path). The worker",
    "processes and the local Ray that a command starts follow the same rule.",
    "",
    "Commands that only read results import nothing: `export` and `plot` never run a config's",
    "code (`plot` skips a trajectory figure that needs a fitness of the config's own), nor do",
    "`validate` and `report` unless they must run the fitness to validate; `run --resume` and",
    "`sweep --resume` must build the algorithms. A command that must run code it may not",
    "import refuses in one line, naming the module, where it is and how to allow it:",
    "`fitness 'pwn:score': module 'pwn' is in /home/me/downloads, a folder embevo imports code",
    "from only when named (it runs the module): if you trust it, give --plugins",
    "/home/me/downloads or set EMBEVO_PLUGINS=/home/me/downloads`.",
    "",
    "A results database (`results.sqlite`) that is a symbolic link is refused: an experiment's",
    "database is a file of its own folder. A local Ray (`--backend ray`) listens on 127.0.0.1",
    "only, without its dashboard.",
]


if __name__ == "__main__":
    print(schema_markdown(), end="")
