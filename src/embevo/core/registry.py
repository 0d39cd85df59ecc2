"""The algorithms by name, as their state dicts and configs call them."""

from embevo.core.medea import MEDEA
from embevo.core.online import OnePlusOneOnline, RestartOnline
from embevo.core.population import MuPlusOneOnline

ALGORITHMS = {
    OnePlusOneOnline.algorithm_name: OnePlusOneOnline,
    RestartOnline.algorithm_name: RestartOnline,
    MuPlusOneOnline.algorithm_name: MuPlusOneOnline,
    MEDEA.algorithm_name: MEDEA,
}


def algorithm_from_state_dict(state):
    """Rebuild whichever algorithm `state` (from `state_dict()`) belongs to."""
    name = state.get("algorithm") if isinstance(state, dict) else None
    if name not in ALGORITHMS:
        raise ValueError(
            "state names no known algorithm (expected one of %r)" % (sorted(ALGORITHMS),)
        )
    return ALGORITHMS[name].from_state_dict(state)
