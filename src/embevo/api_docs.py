"""Parameter docs for `help()` on the on-board core's classes, attached on CPython only.

The core's classes carry comments instead of long docstrings: a board compiling their source
would hold every docstring on its heap. A PC has room, so `import embevo` attaches these
texts to the classes' ``__doc__`` (the board's bundle never contains this module). Each
parameter's entry (type, range, default, meaning) is made from the parameter table,
`embevo.parameters`.
See docs/algorithms.md for what the algorithms do.

`attach` also gives the package its CPython-only name `embevo.load` (the tables of an
experiment as data frames): a board compiles `embevo/__init__.py`, whose every line
costs heap there, so the name is set from here.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

from embevo.parameters import (
    ADAPTER_KEYS,
    PERCEPTRON_KEYS,
    Key,
    algorithm_parameters,
    number,
)


def _spec(key: Key) -> str:
    """A key's type and the core's range as help() states it: `int >= 1`, `float in [0, 1]`,
    `"a" | "b"` (a config's upper limits, docs/config.md, are not the core's)."""
    if key.choices:
        return " | ".join(f'"{c}"' for c in key.choices)
    kinds = key.kind if isinstance(key.kind, tuple) else (key.kind,)
    kind = "float" if float in kinds else " or ".join(k.__name__ for k in kinds)
    if key.default is None:
        kind = f"None | {kind}"
    low, high = key.minimum, key.maximum
    if low is not None and high == 1:
        return f"{kind} in [{number(low)}, {number(high)}]"
    return f"{kind} >= {number(low)}" if low is not None and low > -1e300 else kind


def _parameters(keys: list[Key]) -> str:
    """One entry a key, from the parameter table: `name : spec, default X` and its doc."""
    return "".join(
        f"{k.name} : {_spec(k)}, default {k.default!r}\n"
        + textwrap.fill(k.doc, 88, initial_indent="    ", subsequent_indent="    ")
        + "\n"
        for k in keys
    )


def _table(kind: str, *names: str) -> str:
    """The entries of algorithm `kind`'s parameters (all of them without `names`)."""
    table = algorithm_parameters(kind)
    return _parameters([table[n] for n in names or table])


_ONE_PLUS_ONE = (
    "\nParameters (all keywords; `get_params()` gives them back, so a config round-trips):\n\n"
    + _table("online")
    + """
Slot by slot: ``genome = algo.ask()``, run it, then ``event = algo.tell(fitness)``, one of
"initial", "adopted", "rejected", "reevaluated" (and "restart" for RestartOnline).
"""
)

_RESTART = _ONE_PLUS_ONE + "\n" + _table("restart", "restart_after", "restart_sigma")

_SHARED = "n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size : as for OnePlusOneOnline\n"

_MU_PLUS_ONE = (
    "\nParameters (all keywords):\n\n"
    + _SHARED
    + _table("mu-plus-one", "mu", "rho", "sigma_init", "sigma_min", "sigma_max")
    + """
A slot re-evaluates a member (picked by binary tournament) with probability `rho`; its
fitness becomes the mean of the old and the new value. Otherwise an offspring (averaging
crossover of two tournament winners, then Gaussian mutation) is evaluated; the step is reset
to sigma_min when it enters the population and doubled (up to sigma_max) when it does not.
"""
)

_MEDEA = (
    "\nParameters (all keywords):\n\n"
    + _SHARED
    + "    (every lifetime of a robot is a hall-of-fame entry).\n"
    + _table("medea", "sigma")
    + """
A robot broadcasts the genome it runs (`ask()`) and takes others' with
`receive(sender, genome)`; `ask()` is None while the robot is inactive (it received
nothing in its last lifetime).
"""
)

_PERCEPTRON = (
    "\nParameters:\n\n"
    + _parameters(PERCEPTRON_KEYS)
    + """
Weight layout: output o uses ``genome[o * (n_inputs + 1) : (o + 1) * (n_inputs + 1)]``,
bias last.
"""
)

_ADAPTER = (
    """
Parameters:

algorithm
    Any ask/tell algorithm of embevo.core.
controller
    A controller with `n_weights` equal to the algorithm's `n_genes` (e.g. Perceptron).
"""
    + _parameters(ADAPTER_KEYS)
    + """
Call ``adapter.step(readings, v, w)`` once per control step with the sensor readings and
the measured speeds of the last move (normalised by v_max and w_max); it returns the
controller's outputs.
"""
)


def attach() -> None:
    """Append the parameter docs to the core classes' docstrings (once)."""
    from embevo.core.adapter import OnlineAdapter
    from embevo.core.controller import Perceptron
    from embevo.core.medea import MEDEA
    from embevo.core.online import OnePlusOneOnline, RestartOnline
    from embevo.core.population import MuPlusOneOnline

    for cls, text in (
        (OnePlusOneOnline, _ONE_PLUS_ONE),
        (RestartOnline, _RESTART),
        (MuPlusOneOnline, _MU_PLUS_ONE),
        (MEDEA, _MEDEA),
        (Perceptron, _PERCEPTRON),
        (OnlineAdapter, _ADAPTER),
    ):
        doc = cls.__doc__ or ""
        if text not in doc:
            cls.__doc__ = doc.rstrip() + "\n" + text
    import embevo

    embevo.load = load


def load(folder: str | Path, **options: Any) -> dict[str, Any]:
    """The tables of an experiment, reproduce or sweep folder as pandas data frames, by
    name (`frames="polars"` for polars): `embevo.load(DIR)`, see
    `embevo.experiment.export.load` (imported when called: `import embevo` stays light)."""
    from embevo.experiment.export import load as tables

    return tables(folder, **options)
