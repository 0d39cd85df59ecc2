"""Every parameter and config key, declared once: name, type, range, default, one-line doc.

The table is the single source of truth (CPython only: the on-board core keeps its own small
checks, and a test compares its constructors' defaults and ranges with this table). Made from
it: the config schema (`embevo.experiment.config` checks against it), `docs/config.md`
(`embevo.experiment.config_page`), the core classes' `help()`
(`embevo.api_docs`), the CLI's help, `embevo new`'s templates and the micro:bit link's
defaults.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from embevo.core.registry import ALGORITHMS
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
SAFE_NAME = re.compile(r"\w[\w.+-]*")
# The shipped tasks (`embevo.sim.tasks`), by name; any other `task` is a "module:Class".
# The paper's task and fitness, the defaults of `task` and `fitness`: the simulator's own
# names (`embevo.sim.tasks.DEFAULT_TASK`, `embevo.sim.user_fitness.DEFAULT`), restated so
# that reading this table loads no simulator (a test holds them equal).
DEFAULT_TASK = "avoid"
PAPER_FITNESS = "obstacle-avoidance"
BUILTIN_TASKS = (DEFAULT_TASK, "forage", "phototaxis", "explore")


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
    or_import_path: bool = False  # besides the choices, a "module:Class" of the user's

    def allowed(self) -> str:
        """The allowed values, as the docs state them."""
        if self.choices:
            listed = ", ".join(f"`{c}`" for c in self.choices)
            return f"{listed} or `module:Class`" if self.or_import_path else listed
        if self.name_like:
            return (
                f"a folder name: letters, digits, `_`, `.`, `+`, `-`, starting with a letter,"
                f" digit or `_`, at most {MAX_NAME_LENGTH} characters"
            )
        low = "" if self.minimum is None else number(self.minimum)
        high = "" if self.maximum is None else number(self.maximum)
        if low and high:
            return f"{low} to {high}"
        return f">= {low}" if low else (f"<= {high}" if high else "")


def number(value: float) -> str:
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
        "task",
        str,
        DEFAULT_TASK,
        "What the robots learn (docs/tasks.md): 'avoid' (the paper's obstacle avoidance),"
        " 'forage' (energy gathered), 'phototaxis' (light reached), 'explore' (new cells"
        " covered per slot), or 'module:Class', a task of your own. Unset `arena` and `robot`"
        " are the task's.",
        choices=BUILTIN_TASKS,
        or_import_path=True,
    ),
    Key(
        "arena",
        str,
        "maze",
        "A shipped arena name (see `embevo arenas`) or a path to a .toml or .txt arena file"
        " (limits: docs/sim.md); unset: the task's arena (the maze for 'avoid').",
    ),
    Key(
        "robot",
        str,
        "paper-sim",
        "Robot preset (the `paper-sim-*` ones add the senses of a task: docs/tasks.md); unset:"
        " the task's robot (paper-sim for 'avoid').",
        choices=(
            "paper-sim",
            "bioloid",
            "epuck",
            "thymio",
            "paper-sim-forage",
            "paper-sim-light",
            "paper-sim-explore",
        ),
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
        PAPER_FITNESS,
        "The fitness of a scored step: 'obstacle-avoidance' (the paper's) or 'module:function',"
        " a numba-compilable function of (readings, speeds, pose, start, step) (docs/platform.md).",
    ),
]
CONTROLLER_NAMES = tuple(k.name for k in CONTROLLER_KEYS)


def setting(data: Mapping[str, Any], name: str) -> Any:
    """Top-level or controller key `name` of a stored config's data, or the key's default
    where the config predates the key (an older database's)."""
    return data[name] if name in data else _SETTINGS[name].default


_SETTINGS = {k.name: k for k in TOP_LEVEL + CONTROLLER_KEYS}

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

# The core algorithms' constructor parameters, by name (shared by every algorithm that has
# one), each with the core's default: the schema checks type and range; the constructor then
# checks how they relate (gene_min < gene_max, sigma_min <= sigma_init <= sigma_max, ...).
# `n_genes` and `seed` are set by the experiment, never by a config.
PARAMETERS = {
    k.name: k
    for k in [
        Key(
            "n_genes",
            int,
            18,
            "Genome length: the controller's weights (8 sensors + bias -> 2 outputs = 18).",
            minimum=1,
        ),
        Key(
            "seed",
            int,
            0,
            "Seeds the algorithm's own generator: one seed, one run, on CPython and MicroPython.",
            minimum=0,
            maximum=MAX_SEED,
        ),
        Key(
            "gene_min",
            (int, float),
            -4.0,
            "Lower bound of every gene; the first genomes are uniform in [gene_min, gene_max).",
            minimum=-GENE_LIMIT,
            maximum=GENE_LIMIT,
        ),
        Key(
            "gene_max",
            (int, float),
            4.0,
            "Upper bound of every gene (> gene_min).",
            minimum=-GENE_LIMIT,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_init",
            (int, float),
            1.0,
            "Mutation step size at the start (sigma_min <= sigma_init <= sigma_max).",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_min",
            (int, float),
            0.01,
            "Step size after an adoption.",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma_max",
            (int, float),
            4.0,
            "Bound of the step size, which doubles after each rejection (>= sigma_min).",
            minimum=1e-300,
            maximum=GENE_LIMIT,
        ),
        Key(
            "sigma",
            (int, float),
            0.5,
            "Mutation step size (mEDEA: applied to the received genome a robot picks at the"
            " end of a lifetime).",
            minimum=0,
            maximum=GENE_LIMIT,
        ),
        Key(
            "p_reevaluate",
            (int, float),
            0.2,
            "Probability that a slot re-evaluates the champion.",
            minimum=0,
            maximum=1,
        ),
        Key(
            "reevaluation",
            str,
            "overwrite",
            "What a re-evaluation does: 'overwrite' (the new fitness replaces the champion's) or"
            " 'average' (the champion's fitness is the mean of its evaluations as champion).",
            choices=("overwrite", "average"),
        ),
        Key(
            "bounds",
            str,
            "bounce",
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
            7,
            "Re-evaluations of a champion without a replacement before a restart (its reign"
            " ends and a new uniformly random genome becomes the champion).",
            minimum=1,
            maximum=MAX_COUNT,
        ),
        Key(
            "restart_sigma",
            str,
            "init",
            "Step size after a restart: 'init' (sigma_init) or 'min' (sigma_min).",
            choices=("init", "min"),
        ),
        Key("mu", int, 5, "Population size.", minimum=2, maximum=MAX_MU),
        Key(
            "rho",
            (int, float),
            0.2,
            "Probability that a slot re-evaluates a member.",
            minimum=0,
            maximum=1,
        ),
    ]
}


# Each core algorithm's parameters, in its constructor's order: the names are the core's own
# (`param_names`, which its `get_params()` needs on a board too); their keys are above.
ALGORITHM_PARAMETERS: dict[str, tuple[str, ...]] = {
    kind: cls.param_names for kind, cls in ALGORITHMS.items()
}


def algorithm_parameters(kind: str) -> dict[str, Key]:
    """The table of core algorithm `kind`: its parameters' keys, in its constructor's order."""
    return {name: PARAMETERS[name] for name in ALGORITHM_PARAMETERS[kind]}


def defaults(kind: str) -> dict[str, Any]:
    """The default of every parameter of core algorithm `kind` (as `cls().get_params()`)."""
    return {name: key.default for name, key in algorithm_parameters(kind).items()}


# The controller driver's keys (`embevo.core.adapter.OnlineAdapter`): the slot's two periods
# are top-level config keys; `recovery` is not (an experiment recovers before every slot).
RECOVERY = Key(
    "recovery",
    str,
    "always",
    "A recovery period before every candidate ('always') or only before re-evaluations.",
    choices=("always", "reevaluation"),
)
ADAPTER_KEYS = [*(k for k in TOP_LEVEL if k.name.endswith("_steps")), RECOVERY]

# The paper's perceptron (`embevo.core.controller.Perceptron`).
PERCEPTRON_KEYS = [
    Key(
        "n_inputs",
        int,
        8,
        "Sensor readings (1 = nothing in range, 0 = touching); a bias input of 1 is added.",
        minimum=1,
    ),
    Key("n_outputs", int, 2, "Outputs, each tanh of its weighted sum, in [-1, 1].", minimum=1),
]

# Which two labels of [algorithms] the paper's claims compare (`compared_labels`).
COMPARE = [
    Key(
        "baseline",
        str,
        "online",
        "A label of [algorithms]: the algorithm the claims compare against (the paper's"
        " (1+1)-online).",
    ),
    Key(
        "challenger",
        str,
        "restart",
        "A label of [algorithms]: the algorithm the claims are about (the paper's"
        " (1+1)-restart-online).",
    ),
]
