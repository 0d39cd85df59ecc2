"""embevo: embodied evolutionary robotics. Imports nothing heavy, so that MicroPython can load embevo.core."""

import sys

__version__ = "0.1.0"

if sys.implementation.name == "cpython":  # help() on the core's classes (see api_docs)
    from embevo.api_docs import attach as _attach_docs

    _attach_docs()
