"""embevo: embodied evolutionary robotics. Imports nothing heavy, so that MicroPython can load embevo.core."""

__version__ = "0.1.0"
