"""Checkpoints: a run interrupted after any slot and rebuilt from JSON goes on exactly."""

import json

import pytest

from embevo.core import (
    ALGORITHMS,
    OnePlusOneOnline,
    OnlineAdapter,
    Perceptron,
    RestartOnline,
    algorithm_from_state_dict,
)
from embevo.core.toy import ToyBox


def fitness_of(genome):
    """A deterministic, rugged stand-in for a slot's fitness."""
    return (
        sum((i % 3 - 1) * g for i, g in enumerate(genome)) + (hash(round(genome[0], 6)) % 7) * 0.01
    )


def trace(algo, slots):
    out = []
    for _ in range(slots):
        genome = algo.ask()
        out.append((genome, algo.tell(fitness_of(genome))))
    return out


@pytest.mark.parametrize("cls", [OnePlusOneOnline, RestartOnline])
def test_interrupt_after_every_slot(cls):
    slots = 60
    reference_algo = cls(seed=21, p_reevaluate=0.4, hall_of_fame_size=5)
    reference = trace(reference_algo, slots)
    reference_algo.finish()
    for cut in range(slots + 1):
        algo = cls(seed=21, p_reevaluate=0.4, hall_of_fame_size=5)
        first = trace(algo, cut)
        if cut % 2:
            algo.ask()  # a pending ask must survive the checkpoint too
        state = json.loads(json.dumps(algo.state_dict()))
        resumed = algorithm_from_state_dict(state)
        rest = trace(resumed, slots - cut)
        assert first + rest == reference
        resumed.finish()
        assert resumed.state_dict() == reference_algo.state_dict()


def test_adapter_resumes_mid_slot():
    def make():
        return OnlineAdapter(
            RestartOnline(seed=4), Perceptron(8, 2), recovery_steps=6, evaluation_steps=6
        )

    def drive(adapter, box, steps, outputs):
        events = []
        for _ in range(steps):
            box.step(outputs[0], outputs[1])
            outputs = adapter.step(box.readings, box.translational, box.rotational)
            if adapter.slot_ended:
                events.append(adapter.last_event)
        return events, list(outputs)

    box = ToyBox()
    ref = make()
    out = ref.step(box.readings)
    ref_events, _ = drive(ref, box, 500, out)

    box = ToyBox()
    adapter = make()
    out = adapter.step(box.readings)
    events, out = drive(adapter, box, 203, out)
    state = json.loads(json.dumps(adapter.state_dict()))
    resumed = OnlineAdapter.from_state_dict(state, Perceptron(8, 2), ALGORITHMS)
    more, _ = drive(resumed, box, 297, out)
    assert events + more == ref_events
    assert resumed.algorithm.state_dict() == ref.algorithm.state_dict()


def test_other_format_version_is_refused():
    state = RestartOnline().state_dict()
    state["format"] = "embevo.core.online/999"
    with pytest.raises(ValueError, match="format"):
        RestartOnline.from_state_dict(state)


def test_state_of_another_algorithm_is_refused():
    with pytest.raises(ValueError, match="algorithm"):
        OnePlusOneOnline.from_state_dict(RestartOnline().state_dict())


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda s: s.pop("sigma"), "sigma"),
        (lambda s: s.__setitem__("sigma", "big"), "sigma"),
        (lambda s: s.__setitem__("champion", [0.0] * 3), "champion"),
        (lambda s: s.__setitem__("rng", [0, 0, 0, 0, None]), "rng"),
        (lambda s: s.__setitem__("rng", [1, 2, 3, 2**40, None]), "rng"),
        (lambda s: s.__setitem__("slots", -2), "slots"),
        (lambda s: s.__setitem__("pending_kind", "mystery"), "pending_kind"),
        (lambda s: s["params"].__setitem__("colour", "red"), "params"),
        (lambda s: s["hall_of_fame"].append({"genome": [0.0] * 18}), "score"),
        (lambda s: s.__setitem__("reigning", None), "reigning"),
    ],
)
def test_malformed_state_is_refused(mutate, match):
    algo = RestartOnline(seed=1)
    trace(algo, 30)
    state = json.loads(json.dumps(algo.state_dict()))
    mutate(state)
    with pytest.raises(ValueError, match=match):
        RestartOnline.from_state_dict(state)
