"""Checkpoints: the algorithms' and the adapter's state as JSON-serialisable plain data.

Kept apart from the algorithms so that a board that never checkpoints never loads it.
A state is refused, with a ValueError saying what is wrong, when its format version is
not this one or when any field is missing, of the wrong type or out of range.
"""

from array import array

from embevo.core.online import (
    HallOfFameEntry,
    check_choice,
    check_int,
    check_number,
)

ALGORITHM_FORMAT = "embevo.core.online/1"
ADAPTER_FORMAT = "embevo.core.adapter/1"

_MASK = 0xFFFFFFFF
_ENDED_BY = ("replaced", "restart", "end")
_KINDS = ("initial", "reevaluation", "challenger", "migrant")  # of a pending slot


def state_dict(owner):
    """The state of `owner`: an OnlineAdapter (its algorithm's included) or an algorithm.

    Named like the methods that call it, so that their module spends no other name on it
    (each name costs a board's heap for as long as the module is loaded).
    """
    if hasattr(owner, "controller"):
        return adapter_state(owner)
    return algorithm_state(owner)


def from_state_dict(cls, state, *adapter_args):
    """`cls` (an algorithm class, or OnlineAdapter and its `controller, algorithm_classes`) rebuilt in `state`."""
    if adapter_args:
        return rebuild_adapter(cls, state, *adapter_args)
    return rebuild_algorithm(cls, state)


def _entry_dict(entry):
    return {
        "genome": list(entry.genome),
        "score": entry.score,
        "evaluations": entry.evaluations,
        "adopted_at": entry.adopted_at,
        "ended_by": entry.ended_by,
    }


def algorithm_state(algo):
    """The state of a OnePlusOneOnline or RestartOnline."""
    return {
        "format": ALGORITHM_FORMAT,
        "algorithm": algo.algorithm_name,
        "params": algo.get_params(),
        "rng": algo._rng.get_state(),
        "champion": list(algo._champion),
        "champion_fitness": algo._champion_fitness,
        "sigma": algo._sigma,
        "reevaluations": algo._reevaluations,
        "slots": algo._slots,
        "restarts": algo._restarts,
        "pending_kind": algo._pending_kind,
        "pending": None if algo._pending is None else list(algo._pending),
        "proposal": None if algo._proposal is None else list(algo._proposal),
        "hall_of_fame": [_entry_dict(e) for e in algo._hall],
        "reigning": None if algo._reign is None else _entry_dict(algo._reign),
    }


def _get(state, key, what):
    if key not in state:
        raise ValueError("%s lacks the key %r" % (what, key))
    return state[key]


def _genome(value, n, what):
    if not isinstance(value, list) or len(value) != n:
        raise ValueError("%s must be a list of %d numbers" % (what, n))
    genome = array("d")
    for x in value:
        genome.append(check_number(what, x))
    return genome


def _entry(d, n_genes):
    if not isinstance(d, dict):
        raise ValueError("a hall-of-fame entry must be a dict, got %r" % (d,))
    what = "hall-of-fame entry"
    genome = _genome(_get(d, "genome", what), n_genes, what + " 'genome'")
    score = check_number(what + " 'score'", _get(d, "score", what))
    evaluations = check_int(what + " 'evaluations'", _get(d, "evaluations", what), 1)
    adopted_at = check_int(what + " 'adopted_at'", _get(d, "adopted_at", what), 0)
    ended_by = _get(d, "ended_by", what)
    if ended_by is not None:
        check_choice(what + " 'ended_by'", ended_by, _ENDED_BY)
    return HallOfFameEntry(genome, score, evaluations, adopted_at, ended_by)


def _rng_state(value):
    if not isinstance(value, list) or len(value) != 5:
        raise ValueError("state 'rng' must be a list [s0, s1, s2, s3, spare]")
    for k in range(4):
        w = value[k]
        if not isinstance(w, int) or isinstance(w, bool) or w < 0 or w > _MASK:
            raise ValueError("state 'rng' word %d must be a 32-bit unsigned int, got %r" % (k, w))
    if value[0] == value[1] == value[2] == value[3] == 0:
        raise ValueError("state 'rng' must not be all zero")
    if value[4] is not None:
        check_number("state 'rng' spare", value[4])
    return value


def rebuild_algorithm(cls, state):
    """An algorithm of class `cls` in the state `state` (from `algorithm_state`)."""
    if not isinstance(state, dict):
        raise ValueError("state must be a dict, got %r" % (type(state),))
    if state.get("format") != ALGORITHM_FORMAT:
        raise ValueError(
            "state format %r is not supported (expected %r)"
            % (state.get("format"), ALGORITHM_FORMAT)
        )
    if state.get("algorithm") != cls.algorithm_name:
        raise ValueError(
            "state is of algorithm %r, not %r" % (state.get("algorithm"), cls.algorithm_name)
        )
    what = "state"
    params = _get(state, "params", what)
    if not isinstance(params, dict):
        raise ValueError("state 'params' must be a dict")
    try:
        algo = cls(**params)
    except TypeError as error:
        raise ValueError("state 'params' are not this algorithm's parameters: %s" % error) from None
    n = algo.n_genes
    algo._rng.set_state(_rng_state(_get(state, "rng", what)))
    algo._champion = _genome(_get(state, "champion", what), n, "state 'champion'")
    fitness = _get(state, "champion_fitness", what)
    algo._champion_fitness = (
        None if fitness is None else check_number("state 'champion_fitness'", fitness)
    )
    algo._sigma = check_number(
        "state 'sigma'", _get(state, "sigma", what), algo.sigma_min, algo.sigma_max
    )
    algo._reevaluations = check_int("state 'reevaluations'", _get(state, "reevaluations", what), 0)
    algo._slots = check_int("state 'slots'", _get(state, "slots", what), 0)
    algo._restarts = check_int("state 'restarts'", _get(state, "restarts", what), 0)
    kind = _get(state, "pending_kind", what)
    pending = _get(state, "pending", what)
    if kind is None:
        if pending is not None:
            raise ValueError("state has a 'pending' genome but no 'pending_kind'")
    else:
        check_choice("state 'pending_kind'", kind, _KINDS)
        pending = _genome(pending, n, "state 'pending'")
    if kind == "challenger" or kind == "migrant":
        algo._challenger = pending  # the pending challenger lives there
    elif kind is not None:
        if list(pending) != list(algo._champion):
            raise ValueError("state 'pending' must be the champion for a %r slot" % kind)
        pending = algo._champion
    algo._pending_kind = kind
    algo._pending = pending
    proposal = state.get("proposal")  # absent from states written before the island model
    algo._proposal = None if proposal is None else _genome(proposal, n, "state 'proposal'")
    closed = _get(state, "hall_of_fame", what)
    if not isinstance(closed, list):
        raise ValueError("state 'hall_of_fame' must be a list of entries")
    size = algo.hall_of_fame_size
    if size is not None and len(closed) > size:
        raise ValueError("state 'hall_of_fame' holds more than hall_of_fame_size=%d entries" % size)
    for d in closed:
        algo._keep(_entry(d, n))
    reigning = _get(state, "reigning", what)
    if (algo._champion_fitness is None) != (reigning is None):
        raise ValueError("state 'champion_fitness' and 'reigning' disagree")
    if reigning is not None:
        reigning = _entry(reigning, n)
        if list(reigning.genome) != list(algo._champion):
            raise ValueError("state 'reigning' genome must be the champion's")
        # The reigning entry shares the champion's genome, as in a run never interrupted.
        reigning = HallOfFameEntry(
            algo._champion, reigning.score, reigning.evaluations, reigning.adopted_at, None
        )
    algo._reign = reigning
    return algo


def adapter_state(adapter):
    """The state of an OnlineAdapter, its algorithm's included (valid after any step)."""
    return {
        "format": ADAPTER_FORMAT,
        "algorithm": adapter.algorithm.state_dict(),
        "recovery_steps": adapter.recovery_steps,
        "evaluation_steps": adapter.evaluation_steps,
        "recovery": adapter.recovery,
        "phase": adapter.phase,
        "last_event": adapter.last_event,
        "last_fitness": adapter.last_fitness,
        "fitness": adapter.fitness,
        "steps": adapter.steps,
        "slot_step": adapter._slot_step,
        "recovery_len": adapter._recovery_len,
        "scoring": adapter._scoring,
    }


def rebuild_adapter(cls, state, controller, algorithm_classes):
    """An adapter of class `cls` driving `controller`, in the state `state`."""
    if not isinstance(state, dict) or state.get("format") != ADAPTER_FORMAT:
        raise ValueError("adapter state format must be %r" % ADAPTER_FORMAT)
    what = "adapter state"
    algo_state = _get(state, "algorithm", what)
    name = algo_state.get("algorithm") if isinstance(algo_state, dict) else None
    if name not in algorithm_classes:
        raise ValueError("adapter state names an unknown algorithm %r" % (name,))
    algorithm = algorithm_classes[name].from_state_dict(algo_state)
    adapter = cls(
        algorithm,
        controller,
        recovery_steps=_get(state, "recovery_steps", what),
        evaluation_steps=_get(state, "evaluation_steps", what),
        recovery=_get(state, "recovery", what),
    )
    phase = _get(state, "phase", what)
    if phase is not None:
        check_choice("adapter state 'phase'", phase, ("recovery", "evaluation"))
    adapter.phase = phase
    adapter.last_event = _get(state, "last_event", what)
    last = _get(state, "last_fitness", what)
    adapter.last_fitness = (
        None if last is None else check_number("adapter state 'last_fitness'", last)
    )
    adapter.fitness = check_number("adapter state 'fitness'", _get(state, "fitness", what))
    adapter.steps = check_int("adapter state 'steps'", _get(state, "steps", what), 0)
    adapter._slot_step = check_int("adapter state 'slot_step'", _get(state, "slot_step", what), -1)
    adapter._recovery_len = check_int(
        "adapter state 'recovery_len'", _get(state, "recovery_len", what), 0
    )
    adapter._scoring = _get(state, "scoring", what) is True
    if adapter._slot_step >= 0:
        if algorithm.candidate_kind is None:
            raise ValueError("adapter state is inside a slot but its algorithm has no pending ask")
        controller.set_weights(algorithm.ask())
    return adapter
