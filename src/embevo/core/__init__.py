"""The on-board core: plain Python that runs unchanged on CPython and MicroPython.

It imports nothing from the rest of embevo. Modules: `rng` (the deterministic
generator), `online` (OnePlusOneOnline, RestartOnline, the hall of fame), `controller`
(Perceptron), `networks` (MLP, Elman: the other controllers), `adapter` (OnlineAdapter, the control-loop driver, and the obstacle-avoidance
fitness, also reachable as `fitness.obstacle_avoidance`), `checkpoint` (state dicts),
`journal` (each slot's fitness in a file, to rebuild a run by replaying them),
`population` (MuPlusOneOnline), `medea` (MEDEA), `variation` (their mutation),
`registry` (the algorithms by name) and `toy` (a tiny world for demos and self-tests).

The names below load their module on first use (a module `__getattr__`, which MicroPython
supports too), so that a board's heap holds only the modules it actually uses.
"""

# Each module (with a colon), then the names it gives the package. One string rather than
# a dict or a list: their names would be interned, and the dict kept, on a board's heap.
_WHERE = (
    "online: OnePlusOneOnline RestartOnline HallOfFameEntry"
    " adapter: OnlineAdapter obstacle_avoidance"
    " population: MuPlusOneOnline"
    " medea: MEDEA"
    " controller: Perceptron"
    " networks: MLP Elman make_controller"
    " rng: Rng"
    " registry: ALGORITHMS algorithm_from_state_dict"
    " toy: ToyBox"
)


def __getattr__(name):
    everything = []
    for word in _WHERE.split():
        if word[-1] == ":":
            module = word[:-1]
        elif word == name:
            return getattr(__import__("embevo.core." + module, None, None, [name]), name)
        else:
            everything.append(word)
    if name == "__all__":  # made on demand too, for `from embevo.core import *`
        return everything
    if name[0] != "_":
        # A submodule: for `from embevo.core import online`, MicroPython asks the package
        # before it looks for a submodule, and this function answers first.
        try:
            return __import__("embevo.core." + name, None, None, [name])
        except ImportError:
            pass
    raise AttributeError("module 'embevo.core' has no attribute %r" % name)
