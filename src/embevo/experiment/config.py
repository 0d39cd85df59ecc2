"""Experiment configs: a TOML file, checked against one schema before anything runs.

The schema is the parameter table of `embevo.parameters`: `load_config` validates against
it, and `docs/config.md` is generated from it (`python -m embevo.experiment.config`), so
that the documentation cannot drift. Every error names the file and the key and says what
was expected.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError
from embevo.experiment.algorithms import is_external
from embevo.experiment.config_page import schema_markdown as schema_markdown
from embevo.parameters import ALGORITHM_KEYS as ALGORITHM_KEYS
from embevo.parameters import BUILTIN_TASKS as BUILTIN_TASKS
from embevo.parameters import COMPARE as COMPARE
from embevo.parameters import CONTROLLER_KEYS as CONTROLLER_KEYS
from embevo.parameters import CONTROLLER_NAMES as CONTROLLER_NAMES
from embevo.parameters import DEFAULT_TASK, PAPER_FITNESS
from embevo.parameters import EXPERIMENT_ALGORITHM_KEYS as EXPERIMENT_ALGORITHM_KEYS
from embevo.parameters import ISLAND_TYPES as ISLAND_TYPES
from embevo.parameters import MAX_CONFIG_BYTES as MAX_CONFIG_BYTES
from embevo.parameters import MAX_DEPTH as MAX_DEPTH
from embevo.parameters import MAX_NAME_LENGTH as MAX_NAME_LENGTH
from embevo.parameters import MAX_RUNS as MAX_RUNS
from embevo.parameters import MAX_SEED as MAX_SEED
from embevo.parameters import PARAMETERS as PARAMETERS
from embevo.parameters import SAFE_NAME as SAFE_NAME
from embevo.parameters import SET_BY_EXPERIMENT as SET_BY_EXPERIMENT
from embevo.parameters import TOP_LEVEL as TOP_LEVEL
from embevo.parameters import VALIDATION as VALIDATION
from embevo.parameters import Key as Key
from embevo.parameters import number as number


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
            f"{where}: key '{name}' must be >= {number(key.minimum)}, got {_show(value)}"
        )
    if key.maximum is not None and value > key.maximum:
        raise EmbevoError(
            f"{where}: key '{name}' must be <= {number(key.maximum)}, got {_show(value)}"
        )
    if key.choices is not None and value not in key.choices:
        if not key.or_import_path:
            raise EmbevoError(
                f"{where}: key '{name}' must be one of {list(key.choices)}, got {_show(value)}"
            )
        if not is_import_path(value):
            raise EmbevoError(
                f"{where}: key '{name}' must be one of {list(key.choices)} or 'module:Class',"
                f" got {_show(value)}"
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
    if not SAFE_NAME.fullmatch(name):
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
    from embevo.experiment.selection_rules import parse_selection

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
    if out["fitness"] != PAPER_FITNESS and load_code:
        from embevo.sim.user_fitness import load_fitness

        try:
            load_fitness(out["fitness"])
        except EmbevoError as error:
            raise EmbevoError(f"{where}: key 'fitness': {error}") from None
    return out


# -- the task: `task = "avoid"`, a shipped one, or `"module:Class"` -------------------------


def is_import_path(value: str) -> bool:
    """Whether `value` has the form "module:Class" (a dotted module, one name after ':')."""
    module, _, attribute = value.partition(":")
    return bool(module and attribute.isidentifier() and not module.startswith("."))


def _task(where: str, raw: dict[str, Any], data: dict[str, Any], load_code: bool) -> None:
    """The `task` key checked, in place: a user's task class imported and checked now
    (unless `load_code` is off); `arena` and `robot` left unset are the task's."""
    name = data["task"]
    fitness = raw.get("fitness", PAPER_FITNESS)
    if name != DEFAULT_TASK and fitness != PAPER_FITNESS:
        raise EmbevoError(
            f"{where}: key 'fitness' ({_show(fitness)}) replaces the fitness of the"
            f" task 'avoid' only; task {name!r} scores with its own reward (a task of your"
            " own, 'module:Class', has its own: docs/tasks.md)"
        )
    if name not in BUILTIN_TASKS and not load_code:
        return  # a stored config names its arena and robot: nothing to import
    from embevo.experiment.contract_check import load_task

    try:
        task = load_task(name)
    except EmbevoError as error:
        raise EmbevoError(f"{where}: key 'task': {error}") from None
    for key in ("arena", "robot"):
        if key not in raw:
            data[key] = getattr(task, key)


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
    sections = {k.name for k in TOP_LEVEL + CONTROLLER_KEYS} | {
        "algorithms",
        "validation",
        "compare",
    }
    for name in raw:
        if name not in sections:
            raise EmbevoError(
                f"{where}: unknown key '{_plain(str(name))}' (valid keys: {', '.join(sorted(sections))})"
            )
    top = {
        k: v
        for k, v in raw.items()
        if k not in ("algorithms", "validation", "compare") and k not in CONTROLLER_NAMES
    }
    data = _section(where, top, TOP_LEVEL)
    _task(where, raw, data, load_code)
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
    data["compare"] = _compare(where, raw.get("compare"), data["algorithms"])
    if load_code:
        check_external_algorithms(where, data)
    for label, spec in data["algorithms"].items():
        if spec["type"] == "medea" and data["robots"] < 2:
            raise EmbevoError(
                f"{where}: [algorithms.{label}] mEDEA needs robots >= 2 (key 'robots' is {data['robots']})"
            )
    return ExperimentConfig(data)


def _compare(where: str, raw: Any, algorithms: dict[str, Any]) -> dict[str, str]:
    """`[compare]` checked. Its defaults (`online`, `restart`) stand for the paper's labels,
    which a config may lack (then it gets no claims); once either key names other labels,
    both must name labels of `[algorithms]`, two different ones."""
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise EmbevoError(f"{where}: [compare] must be a table")
    out = _section(where, raw, COMPARE, "compare.")
    if all(out[k.name] == k.default for k in COMPARE):
        return out
    for key in COMPARE:
        if out[key.name] not in algorithms:
            unset = "" if key.name in raw else " (its default)"
            raise EmbevoError(
                f"{where}: key 'compare.{key.name}' must name a label of [algorithms]"
                f" ({', '.join(algorithms)}), got {_show(out[key.name])}{unset}"
            )
    if out["baseline"] == out["challenger"]:
        raise EmbevoError(
            f"{where}: keys 'compare.baseline' and 'compare.challenger' must name two"
            f" different labels, got {_show(out['baseline'])} for both"
        )
    return out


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
        "seed": 2009,  # the paper's year, the default root seed
        "algorithms": {
            "online": {"type": "online"},
            "restart": {"type": "restart", "restart_after": PARAMETERS["restart_after"].default},
        },
    }
    raw.update(changes)
    return validate(raw, where="paper protocol")


if __name__ == "__main__":
    print(schema_markdown(), end="")
