"""Experiment configs: a TOML file, checked against one schema before anything runs.

The schema below is the single source of truth: `load_config` validates against it, and
`docs/config.md` is generated from it (`python -m embevo.experiment.config`), so that
the documentation cannot drift. Every error names the file and the key and says what
was expected.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError


@dataclass(frozen=True)
class Key:
    """One config key: its type, default, allowed range or choices, and what it means."""

    name: str
    kind: type | tuple[type, ...]
    default: Any
    doc: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None


TOP_LEVEL = [
    Key(
        "name",
        str,
        "experiment",
        "Name of the experiment (the default output folder is runs/<name>-<timestamp>).",
    ),
    Key(
        "seed",
        int,
        2009,
        "Root seed: every run's seeds are spawned from it (numpy SeedSequence).",
        minimum=0,
    ),
    Key(
        "arena",
        str,
        "maze",
        "A shipped arena name (see `embevo arenas`) or a path to a .toml or .txt arena file.",
    ),
    Key(
        "robot",
        str,
        "paper-sim",
        "Robot preset.",
        choices=("paper-sim", "bioloid", "epuck", "thymio"),
    ),
    Key("runs", int, 14, "Independent runs per algorithm.", minimum=1),
    Key("slots", int, 600, "Evaluation slots per run.", minimum=1),
    Key("recovery_steps", int, 60, "Unscored steps at the start of each slot.", minimum=0),
    Key("evaluation_steps", int, 60, "Scored steps of each slot.", minimum=1),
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
        "Std. dev. of Gaussian noise on the normalised sensor readings.",
        minimum=0,
    ),
    Key(
        "motor_noise",
        (int, float),
        0.0,
        "Std. dev. of Gaussian noise on the normalised motor outputs.",
        minimum=0,
    ),
    Key(
        "robots",
        int,
        1,
        "Robots per run. With more than one, they share one arena (they see and bump into each other).",
        minimum=1,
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
    ),
]

VALIDATION = [
    Key(
        "top",
        int,
        628,
        "Validate the best K hall-of-fame entries of each algorithm by score (0: all).",
        minimum=0,
    ),
    Key("steps", int, 120, "Scored steps from each reference pose.", minimum=1),
]

ALGORITHM_KEYS = [
    Key("type", str, None, "Which algorithm.", choices=tuple(sorted(ALGORITHMS))),
    Key(
        "exchange",
        str,
        "none",
        "With several robots: 'none' (isolated islands) or 'island' (every `migration_every` slots each robot"
        " sends its champion to the robots in range, where it is the next challenger). mEDEA always broadcasts.",
        choices=("none", "island"),
    ),
    Key("migration_every", int, 10, "Slots between migrations of the island model.", minimum=1),
]
EXPERIMENT_ALGORITHM_KEYS = tuple(k.name for k in ALGORITHM_KEYS)
ISLAND_TYPES = ("online", "restart", "mu-plus-one")  # the algorithms that take a migrant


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


def _check(where: str, key: Key, value: Any) -> Any:
    kinds = key.kind if isinstance(key.kind, tuple) else (key.kind,)
    if isinstance(value, bool) or not isinstance(value, kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise EmbevoError(f"{where}: key '{key.name}' must be {names}, got {value!r}")
    if key.minimum is not None and value < key.minimum:
        raise EmbevoError(f"{where}: key '{key.name}' must be >= {key.minimum}, got {value!r}")
    if key.maximum is not None and value > key.maximum:
        raise EmbevoError(f"{where}: key '{key.name}' must be <= {key.maximum}, got {value!r}")
    if key.choices is not None and value not in key.choices:
        raise EmbevoError(
            f"{where}: key '{key.name}' must be one of {list(key.choices)}, got {value!r}"
        )
    return float(value) if key.kind == (int, float) else value


def _section(where: str, raw: dict[str, Any], keys: list[Key], section: str = "") -> dict[str, Any]:
    known = {k.name: k for k in keys}
    out: dict[str, Any] = {}
    for name in raw:
        if name not in known:
            valid = ", ".join(sorted(known))
            raise EmbevoError(f"{where}: unknown key '{section}{name}' (valid keys: {valid})")
    for key in keys:
        out[key.name] = _check(where, key, raw[key.name]) if key.name in raw else key.default
    return out


def _algorithm(where: str, label: str, raw: Any) -> dict[str, Any]:
    prefix = f"algorithms.{label}"
    if not isinstance(raw, dict):
        raise EmbevoError(f"{where}: [{prefix}] must be a table with at least 'type'")
    if "type" not in raw:
        raise EmbevoError(f"{where}: [{prefix}] lacks 'type' (one of {sorted(ALGORITHMS)})")
    kind = _check(where, ALGORITHM_KEYS[0], raw["type"])
    cls = ALGORITHMS[kind]
    settings = _section(
        where,
        {k: v for k, v in raw.items() if k in EXPERIMENT_ALGORITHM_KEYS},
        ALGORITHM_KEYS,
        prefix + ".",
    )
    params = {k: v for k, v in raw.items() if k not in EXPERIMENT_ALGORITHM_KEYS}
    for name in params:
        if name not in cls.param_names or name in ("seed", "n_genes"):
            valid = ", ".join(
                list(EXPERIMENT_ALGORITHM_KEYS)
                + [n for n in cls.param_names if n not in ("seed", "n_genes")]
            )
            raise EmbevoError(
                f"{where}: unknown key '{prefix}.{name}' for type '{kind}' (valid keys: {valid})"
            )
    if settings["exchange"] == "island" and kind not in ISLAND_TYPES:
        raise EmbevoError(
            f"{where}: [{prefix}] exchange = 'island' needs an algorithm that takes proposals, not '{kind}'"
        )
    try:
        cls(**params)
    except ValueError as error:
        raise EmbevoError(f"{where}: [{prefix}] {error}") from None
    return {**settings, **params}


def validate(raw: dict[str, Any], where: str = "config") -> ExperimentConfig:
    """Check a raw config (as parsed from TOML) and fill in the defaults."""
    sections = {k.name for k in TOP_LEVEL} | {"algorithms", "validation"}
    for name in raw:
        if name not in sections:
            raise EmbevoError(
                f"{where}: unknown key '{name}' (valid keys: {', '.join(sorted(sections))})"
            )
    top = {k: v for k, v in raw.items() if k not in ("algorithms", "validation")}
    data = _section(where, top, TOP_LEVEL)
    validation = raw.get("validation", {})
    if not isinstance(validation, dict):
        raise EmbevoError(f"{where}: [validation] must be a table")
    data["validation"] = _section(where, validation, VALIDATION, "validation.")
    algorithms = raw.get("algorithms")
    if not isinstance(algorithms, dict) or not algorithms:
        raise EmbevoError(f"{where}: needs at least one [algorithms.<label>] table with a 'type'")
    data["algorithms"] = {
        label: _algorithm(where, label, spec) for label, spec in algorithms.items()
    }
    for label, spec in data["algorithms"].items():
        if spec["type"] == "medea" and data["robots"] < 2:
            raise EmbevoError(
                f"{where}: [algorithms.{label}] mEDEA needs robots >= 2 (key 'robots' is {data['robots']})"
            )
    return ExperimentConfig(data)


def parse_value(text: str) -> Any:
    """A --set value: TOML syntax (1, 0.5, true, "text"), or a bare word taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(raw: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply `--set a.b=value` overrides to a raw config."""
    raw = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise EmbevoError(f"--set {item!r}: expected KEY=VALUE, e.g. --set slots=100")
        path, text = item.split("=", 1)
        parts = path.strip().split(".")
        node = raw
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise EmbevoError(f"--set {item!r}: '{part}' is not a table")
        node[parts[-1]] = parse_value(text.strip())
    return raw


def load_config(path: str | Path, overrides: list[str] | None = None) -> ExperimentConfig:
    """Read and validate a TOML config file, with optional --set overrides."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise EmbevoError(f"{path}: no such config file") from None
    except tomllib.TOMLDecodeError as error:
        raise EmbevoError(f"{path}: not valid TOML: {error}") from None
    return validate(apply_overrides(raw, overrides or []), where=str(path))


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
    ]

    def table(title: str, keys: list[Key], prefix: str = "") -> None:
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
            allowed = (
                ", ".join(map(str, k.choices))
                if k.choices
                else (f">= {k.minimum}" if k.minimum is not None else "")
            )
            kind = " or ".join(t.__name__ for t in kinds)
            lines.append(f"| `{prefix}{k.name}` | {kind} | `{k.default!r}` | {allowed} | {k.doc} |")
        lines.append("")

    table("Top level", TOP_LEVEL)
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
        params = ", ".join(
            f"`{p}` = `{defaults[p]!r}`" for p in cls.param_names if p not in ("seed", "n_genes")
        )
        lines.append(f'- `type = "{name}"` ({cls.__name__}): {params}')
    lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    print(schema_markdown(), end="")
