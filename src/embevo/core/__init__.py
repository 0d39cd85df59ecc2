"""The on-board core: plain Python that runs unchanged on CPython and MicroPython.

It imports nothing from the rest of embevo. Modules: `rng` (the deterministic
generator), `online` (OnePlusOneOnline, RestartOnline), `hall_of_fame`, `controller`
(Perceptron), `fitness` (obstacle avoidance), `adapter` (OnlineAdapter, the control-loop
driver), `checkpoint` (state dicts) and `toy` (a tiny world for demos and self-tests).

The names below load their module on first use (a module `__getattr__`, which MicroPython
supports too), so that a board's heap holds only the modules it actually uses.
"""

_WHERE = {
    "OnePlusOneOnline": "online",
    "RestartOnline": "online",
    "OnlineAdapter": "adapter",
    "Perceptron": "controller",
    "obstacle_avoidance": "fitness",
    "HallOfFameEntry": "hall_of_fame",
    "Rng": "rng",
    "ToyBox": "toy",
    "ALGORITHMS": "registry",
    "algorithm_from_state_dict": "registry",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError("module 'embevo.core' has no attribute %r" % name)
    return getattr(__import__("embevo.core." + module, None, None, [name]), name)
