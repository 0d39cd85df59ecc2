"""`docs/config.md`, the config reference page, made from the parameter table.

`python -m embevo.experiment.config > docs/config.md` writes it; a test compares the file
with `schema_markdown()`, so that the page cannot drift from the table (`embevo.parameters`).
"""

from __future__ import annotations

from embevo.core.registry import ALGORITHMS
from embevo.parameters import (
    ALGORITHM_KEYS,
    COMPARE,
    CONTROLLER_KEYS,
    MAX_RUNS,
    SET_BY_EXPERIMENT,
    TOP_LEVEL,
    VALIDATION,
    Key,
    algorithm_parameters,
)


def schema_markdown() -> str:
    """The config reference page, generated from the schema."""
    lines = [
        "# Config keys",
        "",
        "Generated from the parameter table `embevo.parameters`"
        " (`python -m embevo.experiment.config > docs/config.md`).",
        "",
        "Every number must be finite (no `nan`, no `inf`) and within its allowed range. A config",
        "that breaks a rule is refused, with the file, the key and what was expected, before any",
        "folder or database exists. So is one whose runs would not fit: `embevo run` estimates the",
        "memory a run needs and the disk its slots take, and refuses (saying how much) what this",
        "machine cannot hold.",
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
            kind = " or ".join(t.__name__ for t in kinds)
            shown = "unset" if k.default is None else f"`{k.default!r}`"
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
    table("[compare]", COMPARE, "compare.")
    lines.extend(
        [
            "The two labels of `[algorithms]` that the paper's claims compare. A config without",
            "the labels `online` and `restart` sets them to get the claims (with the defaults it",
            "gets none); once either key names another label, both must name labels of",
            "`[algorithms]`, two different ones.",
            "",
        ]
    )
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
        keys = [k for k in algorithm_parameters(name).values() if k.name not in SET_BY_EXPERIMENT]
        table(f'type = "{name}" ({ALGORITHMS[name].__name__})', keys)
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
