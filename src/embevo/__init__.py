"""embevo: embodied evolutionary robotics. Imports nothing heavy, so that MicroPython can load embevo.core."""

import sys

__version__ = "0.1.0"

if sys.implementation.name == "cpython":  # help() on the core's classes (see api_docs)
    from embevo.api_docs import attach as _attach_docs

    _attach_docs()


def load(folder, **options):  # no annotations: MicroPython reads this file
    """The tables of an experiment, reproduce or sweep folder as pandas data frames, by
    name (`frames="polars"` for polars): see `embevo.experiment.export.load`."""
    from embevo.experiment.export import load as _load

    return _load(folder, **options)
