"""Configs to start from: `embevo new FILE.toml --from NAME` writes one, commented.

Each template is a small set of values (the rest are the schema's defaults); the file is
written from the schema (the parameter table, `embevo.parameters`), every key with its
meaning as a comment, so it runs as written and says what each key does. An algorithm's
parameters that the template leaves at their defaults are written commented out, with their
default (the table's).
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.parameters import ALGORITHM_PARAMETERS, PARAMETERS, algorithm_parameters


@dataclass(frozen=True)
class Template:
    about: str  # the file's first comment lines
    values: dict[str, Any]  # config values besides the schema's defaults


# The paper's restart_after is the default; it is written out, as the paper's protocol.
_PAPER_ALGORITHMS = {
    "online": {"type": "online"},
    "restart": {"type": "restart", "restart_after": PARAMETERS["restart_after"].default},
}

TEMPLATES: dict[str, Template] = {
    "paper": Template(
        "The paper's protocol (Montanier & Bredeche 2009): (1+1)-online against\n"
        "(1+1)-restart-online, 14 runs x 600 evaluation slots in the maze, then the\n"
        "validation of each hall of fame from the arena's reference poses.",
        {"name": "paper", "seed": 2009, "algorithms": _PAPER_ALGORITHMS},
    ),
    "quick": Template(
        "The paper's two algorithms on a protocol small enough to try in seconds: 3 runs x\n"
        "60 slots. Grow `runs` and `slots` (or start from the `paper` template) for results.",
        {
            "name": "quick",
            "runs": 3,
            "slots": 60,
            "validation": {"top": 50},
            "algorithms": _PAPER_ALGORITHMS,
        },
    ),
    "islands": Template(
        "10 robots sharing the 8 m `field` arena, each with its own on-board\n"
        "(1+1)-restart-online, isolated or exchanging champions (island model), against mEDEA.",
        {
            "name": "islands",
            "seed": 2010,
            "arena": "field",
            "runs": 4,
            "robots": 10,
            "slots": 300,
            "radio_range": 3.0,
            "validation": {"top": 300},
            "algorithms": {
                "isolated": {"type": "restart", "exchange": "none"},
                "islands": {"type": "restart", "exchange": "island", "migration_every": 10},
                "medea": {"type": "medea", "sigma": 0.5},
            },
        },
    ),
    "mu-plus-one": Template(
        "(mu+1)-online (Haasdijk, Eiben & Karafotias 2010) against the two (1+1) algorithms\n"
        "on the paper's protocol.",
        {
            "name": "mu-plus-one",
            "algorithms": {
                **_PAPER_ALGORITHMS,
                "mu-plus-one": {"type": "mu-plus-one", "mu": 5, "rho": 0.2},
            },
        },
    ),
    "noisy-sensors": Template(
        "The paper's comparison with noisy sensors and motors (Gaussian, on the normalised\n"
        "readings and outputs) and shorter runs, with restart-online averaging its\n"
        "re-evaluations as a third algorithm: a base for `embevo sweep --grid sensor_noise=...`.",
        {
            "name": "noisy-sensors",
            "seed": 7,
            "runs": 8,
            "slots": 300,
            "sensor_noise": 0.05,
            "motor_noise": 0.05,
            "algorithms": {
                **_PAPER_ALGORITHMS,
                "restart-average": {"type": "restart", "reevaluation": "average"},
            },
        },
    ),
    "forage": Template(
        "Foraging (docs/tasks.md): robots that must find and eat energy items to keep\n"
        "going, 10 sharing the task's arena; mEDEA (genomes spread by radio, a robot out of\n"
        "energy takes no part) against isolated (1+1)-restart-online robots.",
        {
            "name": "forage",
            "seed": 2011,
            "task": "forage",
            "runs": 4,
            "robots": 10,
            "slots": 300,
            "radio_range": 3.0,
            "validation": {"top": 300},
            "algorithms": {
                "isolated": {"type": "restart", "exchange": "none"},
                "medea": {"type": "medea", "sigma": 0.5},
            },
        },
    ),
    "phototaxis": Template(
        "Phototaxis (docs/tasks.md): one robot learns to reach the light, (1+1)-online\n"
        "against (1+1)-restart-online, in the task's arena.",
        {
            "name": "phototaxis",
            "seed": 2012,
            "task": "phototaxis",
            "runs": 6,
            "slots": 300,
            "validation": {"top": 100},
            "algorithms": _PAPER_ALGORITHMS,
        },
    ),
    "explore": Template(
        "Exploration (docs/tasks.md): one robot learns to cover new ground each slot,\n"
        "(1+1)-online against (1+1)-restart-online, in the task's arena.",
        {
            "name": "explore",
            "seed": 2013,
            "task": "explore",
            "runs": 6,
            "slots": 300,
            "validation": {"top": 100},
            "algorithms": _PAPER_ALGORITHMS,
        },
    ),
}
DEFAULT = "paper"
WIDTH = 96  # comment lines are wrapped to this width


def toml_value(value: Any) -> str:
    """A value as TOML writes it (the types a config holds: bool, int, float, str, list)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise EmbevoError(f"a config value must be finite, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: the same escapes
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise EmbevoError(f"cannot write {value!r} as a TOML value")


def _comment(text: str, indent: str = "") -> list[str]:
    return textwrap.wrap(
        text,
        WIDTH,
        initial_indent=indent + "# ",
        subsequent_indent=indent + "# ",
        break_on_hyphens=False,
    ) or [indent + "#"]


def _key_lines(key: Any, value: Any, *, commented: bool = False) -> list[str]:
    """`key = value` under its meaning and allowed values; `commented`: a default left
    unset, written commented out (with no value when its default is unset)."""
    allowed = key.allowed()
    lines = _comment(key.doc + (f" Allowed: {allowed}." if allowed and not commented else ""))
    if commented:
        shown = "(unset)" if value is None else toml_value(value)
        return lines + [f"# {key.name} = {shown}"]
    return lines + [f"{key.name} = {toml_value(value)}"]


def render(name: str) -> str:
    """The commented TOML text of template `name`."""
    from embevo.experiment import config as schema

    if name not in TEMPLATES:
        raise EmbevoError(f"--from {name!r}: unknown template (choose from {', '.join(TEMPLATES)})")
    template = TEMPLATES[name]
    values = template.values
    checked = schema.validate(values, where=f"template {name!r}")  # the defaults filled in
    lines = [*(f"# {line}" for line in template.about.splitlines())]
    lines += [
        "#",
        f"# Written by `embevo new --from {name}`; every key is set to the value it runs with.",
        "# Run it with `embevo run FILE.toml --out DIR`, then `embevo report DIR`.",
        "",
    ]
    for key in schema.TOP_LEVEL + schema.CONTROLLER_KEYS:
        if key.default is None and key.name not in values:  # `hidden`: its default follows
            lines += _key_lines(key, None, commented=True)  # from the controller
        else:
            lines += _key_lines(key, checked[key.name])
        lines.append("")
    lines += ["[validation]"]
    for key in schema.VALIDATION:
        lines += _key_lines(key, checked["validation"][key.name])
    lines += ["", "[compare]"]
    compared = checked["compare"]
    paper = all(label in checked.algorithms for label in compared.values())
    for key in schema.COMPARE:  # commented out where the labels are not the template's
        lines += _key_lines(key, compared[key.name], commented=not paper)
    for label, spec in checked.algorithms.items():
        given = values["algorithms"][label]
        lines += ["", f"[algorithms.{label}]"]
        for key in schema.ALGORITHM_KEYS:
            if key.name == "type" or key.name in given:
                lines += _key_lines(key, spec[key.name])
        if spec["type"] not in ALGORITHM_PARAMETERS:  # a peer's or a user's class
            continue
        for param, key in algorithm_parameters(spec["type"]).items():
            if param in schema.SET_BY_EXPERIMENT:
                continue
            if param in given:
                lines += _key_lines(key, given[param])
            else:
                lines += _key_lines(key, key.default, commented=True)
    return "\n".join(lines) + "\n"


def write_template(path: str | Path, name: str = DEFAULT, *, force: bool = False) -> Path:
    """Write template `name` to `path` (a .toml file; an existing one only with `force`)."""
    target = Path(path)
    if target.suffix.lower() != ".toml":
        raise EmbevoError(f"{target}: expected a .toml file name")
    if target.is_dir():
        raise EmbevoError(f"{target}: is a folder, expected a .toml file name")
    if target.exists() and not force:
        raise EmbevoError(f"{target}: already exists (give --force to overwrite it)")
    text = render(name)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    except OSError as error:
        raise EmbevoError(f"{target}: cannot write the config ({error.strerror})") from None
    return target
