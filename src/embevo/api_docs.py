"""Parameter docs for `help()` on the on-board core's classes, attached on CPython only.

The core's classes carry comments instead of long docstrings: a board compiling their source
would hold every docstring on its heap. A PC has room, so `import embevo` attaches these
texts to the classes' ``__doc__`` (the board's bundle never contains this module).
See docs/algorithms.md for what the algorithms do.

`attach` also gives the package its CPython-only name `embevo.load` (the tables of an
experiment as data frames): a board compiles `embevo/__init__.py`, whose every line
costs heap there, so the name is set from here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

_ONE_PLUS_ONE = """
Parameters (all keywords; `get_params()` gives them back, so a config round-trips):

n_genes : int >= 1, default 18
    Genome length: the controller's weights (8 sensors + bias -> 2 outputs = 18).
seed : int >= 0, default 0
    Seeds the algorithm's own generator: one seed, one run, on CPython and MicroPython.
gene_min, gene_max : float, default -4.0, 4.0
    The gene range; the first champion (and every restart genome) is uniform in it.
sigma_init, sigma_min, sigma_max : float, default 1.0, 0.01, 4.0
    Mutation step at the start, after an adopted challenger, and its bound when it doubles
    after a rejected one.
p_reevaluate : float in [0, 1], default 0.2
    Probability that a slot re-evaluates the champion instead of trying a challenger.
reevaluation : "overwrite" (default) | "average"
    A re-evaluation's fitness replaces the champion's, or the champion's fitness becomes
    the mean of all its evaluations as champion.
bounds : "bounce" (default) | "clip"
    A mutated gene outside the range is reflected back into it, or clipped to it.
hall_of_fame_size : None (default) | int >= 1
    Keep every reign in the hall of fame, or only the best K by score (bounded memory).

Slot by slot: ``genome = algo.ask()``, run it, then ``event = algo.tell(fitness)``, one of
"initial", "adopted", "rejected", "reevaluated" (and "restart" for RestartOnline).
"""

_RESTART = (
    _ONE_PLUS_ONE
    + """
restart_after : int >= 1, default 7
    After this many re-evaluations of one champion without a replacement, its reign ends
    ("restart") and a new uniformly random genome becomes the champion.
restart_sigma : "init" (default) | "min"
    The mutation step after a restart: sigma_init or sigma_min.
"""
)

_MU_PLUS_ONE = """
Parameters (all keywords):

n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size : as for OnePlusOneOnline
mu : int >= 2, default 5
    Population size: the first `mu` slots evaluate the random initial members.
rho : float in [0, 1], default 0.2
    Probability that a slot re-evaluates a member (picked by binary tournament); its
    fitness becomes the mean of the old and the new value.
sigma_init, sigma_min, sigma_max : float, default 1.0, 0.01, 4.0
    Mutation step of the offspring (averaging crossover of two tournament winners, then
    Gaussian mutation), reset to sigma_min when an offspring enters the population and
    doubled (up to sigma_max) when it does not.
"""

_MEDEA = """
Parameters (all keywords):

n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size : as for OnePlusOneOnline
    (every lifetime of a robot is a hall-of-fame entry).
sigma : float >= 0, default 0.5
    Mutation step applied to the received genome a robot picks at the end of a lifetime.

A robot broadcasts the genome it runs (`ask()`) and takes others' with
`receive(sender, genome)`; `ask()` is None while the robot is inactive (it received
nothing in its last lifetime).
"""

_PERCEPTRON = """
Parameters:

n_inputs : int >= 1, default 8
    Sensor readings (1 = nothing in range, 0 = touching); a bias input of 1 is added.
n_outputs : int >= 1, default 2
    Outputs, each tanh of its weighted sum, in [-1, 1].

Weight layout: output o uses ``genome[o * (n_inputs + 1) : (o + 1) * (n_inputs + 1)]``,
bias last.
"""

_ADAPTER = """
Parameters:

algorithm
    Any ask/tell algorithm of embevo.core.
controller
    A controller with `n_weights` equal to the algorithm's `n_genes` (e.g. Perceptron).
recovery_steps : int >= 0, default 60
    Unscored steps at the start of a slot: the candidate drives the robot out of wherever
    the previous controller left it.
evaluation_steps : int >= 1, default 60
    Scored steps of a slot; their obstacle-avoidance fitness is summed and told.
recovery : "always" (default) | "reevaluation"
    A recovery period before every candidate, or only before re-evaluations.

Call ``adapter.step(readings, v, w)`` once per control step with the sensor readings and
the measured speeds of the last move (normalised by v_max and w_max); it returns the
controller's outputs.
"""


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
