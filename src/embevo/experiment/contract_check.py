"""`embevo check TYPE`: the algorithm contract's checks run on one algorithm, each named.

As Gymnasium's `env_checker` does for environments: build the algorithm a config's `type`
names (a core one, a peer, or a user's "module:Class", imported by `algorithms.resolve`
under the project's plugin policy), drive it on a made-up fitness for some slots, and say
which rule of the contract (`embevo.contract`, docs/platform.md) it breaks: the ask/tell
cycle, the genome's length and bounds, the event names and their order, the hall of fame's
entries, the checkpoint round trip, determinism for a seed.
"""

from __future__ import annotations

import json
import math
import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from embevo import contract
from embevo.core.online import next_reign
from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError
from embevo.experiment import algorithms
from embevo.plugins import where_raised


@dataclass(frozen=True)
class Finding:
    """One check's outcome: its name, whether it passed (None: skipped), what it found."""

    check: str
    ok: bool | None
    detail: str


class _Broken(Exception):
    """A rule broken while driving the algorithm: the message says which and where."""


@dataclass
class _Trace:
    genomes: list[list[float]]
    events: list[str]


def _fitness(n_genes: int, seed: int) -> Callable[[list[float], int], float]:
    """A made-up deterministic fitness: closeness to a target, plus a little fixed noise
    (so that champions are adopted, rejected and re-evaluated)."""
    rng = np.random.default_rng([seed, 2026])
    target = rng.uniform(-2.0, 2.0, n_genes)
    noise = rng.normal(0.0, 0.05, 100_000)

    def fitness(genome: list[float], slot: int) -> float:
        # (a genome of the wrong length is scored too: the genome check names it)
        padded = np.zeros(n_genes)
        padded[: min(len(genome), n_genes)] = genome[:n_genes]
        return float(-np.mean((padded - target) ** 2) + noise[slot % len(noise)])

    return fitness


def _where(error: BaseException) -> str:
    """The error and the user's line that raised it: `KeyError: 'x' (at my_algo.py:14)`."""
    return f"{type(error).__name__}: {error}{where_raised(error)}"


def _drive(algo: Any, slots: int, fitness: Callable, start: int = 0) -> _Trace:
    """Run `algo` for `slots`: the raw genomes asked and events told (mEDEA hears a genome
    each slot). Raises _Broken naming the call that raised."""
    trace = _Trace([], [])
    hears = callable(getattr(algo, "receive", None))
    for slot in range(start, start + slots):
        try:
            raw = algo.ask()
        except Exception as error:
            raise _Broken(f"ask() raised {_where(error)} at slot {slot}") from None
        try:
            genome = None if raw is None else [float(g) for g in raw]
        except (TypeError, ValueError):
            raise _Broken(
                f"ask() returned {type(raw).__name__} at slot {slot}; expected a sequence of floats"
            ) from None
        if hears:
            algo.receive(1, [0.0] * algo.n_genes)
        try:
            event = algo.tell(0.0 if genome is None else fitness(genome, slot))
        except Exception as error:
            raise _Broken(f"tell() raised {_where(error)} at slot {slot}") from None
        trace.genomes.append(genome)
        trace.events.append(event)
    return trace


def _bounds(algo: Any, params: dict[str, Any]) -> tuple[float, float] | None:
    """The gene range the algorithm declares (its gene_min/gene_max), if it does."""
    low = params.get("gene_min", getattr(algo, "gene_min", None))
    high = params.get("gene_max", getattr(algo, "gene_max", None))
    if isinstance(low, int | float) and isinstance(high, int | float):
        return float(low), float(high)
    return None


def _check_genomes(trace: _Trace, n_genes: int, bounds: tuple[float, float] | None) -> str:
    for slot, genome in enumerate(trace.genomes):
        if genome is None:
            continue
        if len(genome) != n_genes:
            raise _Broken(
                f"ask() returned {len(genome)} genes at slot {slot}; expected {n_genes} (n_genes)"
            )
        bad = [k for k, g in enumerate(genome) if not math.isfinite(g)]
        if bad:
            raise _Broken(f"ask() returned a NaN or infinite gene at slot {slot} (gene {bad[0]})")
        if bounds is not None:
            out = [k for k, g in enumerate(genome) if not bounds[0] <= g <= bounds[1]]
            if out:
                raise _Broken(
                    f"ask() returned gene {out[0]} = {genome[out[0]]!r} at slot {slot}, outside"
                    f" its declared range [gene_min, gene_max] = [{bounds[0]}, {bounds[1]}]"
                )
    where = "" if bounds is None else f", within [{bounds[0]}, {bounds[1]}]"
    return f"{n_genes} finite genes in every slot{where}"


def _check_events(trace: _Trace, allowed: tuple[str, ...]) -> str:
    reign = None
    for slot, event in enumerate(trace.events):
        if event not in allowed:
            raise _Broken(
                f"tell() returned {event!r} at slot {slot}; expected one of {', '.join(allowed)}"
                " (embevo.contract.EVENTS)"
            )
        if event in contract.REEVALUATES and reign is None:
            raise _Broken(
                f"tell() returned {event!r} at slot {slot} but no champion reigns (a reign"
                f" starts with {contract.INITIAL!r} or {contract.ADOPTED!r})"
            )
        reign, _ = next_reign(reign, event, None, 0.0, slot)
    counts = {e: trace.events.count(e) for e in allowed if e in trace.events}
    return ", ".join(f"{n} {e}" for e, n in counts.items())


def _check_hall(algo: Any, slots: int, n_genes: int) -> str:
    algo.finish()
    entries = list(algo.take_closed()) + list(algo.hall_of_fame)
    if not entries:
        raise _Broken(f"no hall-of-fame entry after {slots} slots and finish()")
    for k, e in enumerate(entries):
        if not isinstance(e, tuple) or len(e) != len(contract.HallOfFameEntry._fields):
            raise _Broken(f"entry {k} is {e!r}; expected a HallOfFameEntry")
        e = contract.HallOfFameEntry(*e)
        if len(e.genome) != n_genes:
            raise _Broken(f"entry {k} has {len(e.genome)} genes; expected {n_genes}")
        if not (isinstance(e.score, int | float) and math.isfinite(e.score)):
            raise _Broken(f"entry {k} has score {e.score!r}; expected a finite number")
        if not (isinstance(e.evaluations, int) and e.evaluations >= 1):
            raise _Broken(f"entry {k} has evaluations {e.evaluations!r}; expected an int >= 1")
        if not (isinstance(e.adopted_at, int) and 0 <= e.adopted_at < slots):
            raise _Broken(
                f"entry {k} has adopted_at {e.adopted_at!r}; expected a slot 0..{slots - 1}"
            )
        if e.ended_by not in contract.ENDED_BY:
            raise _Broken(
                f"entry {k} has ended_by {e.ended_by!r} after finish(); expected one of"
                f" {', '.join(contract.ENDED_BY)}"
            )
    if algo.take_closed():
        raise _Broken("take_closed() handed over entries a second time")
    return f"{len(entries)} entries, all closed, take_closed() hands them over once"


def _same(a: _Trace, b: _Trace) -> int | None:
    """The first slot where two traces differ (None: equal)."""
    for slot, pair in enumerate(zip(a.genomes, b.genomes, strict=False)):
        # repr: NaN genes (the genome check's business) compare equal here
        if repr(pair[0]) != repr(pair[1]) or a.events[slot] != b.events[slot]:
            return slot
    return None if len(a.genomes) == len(b.genomes) else min(len(a.genomes), len(b.genomes))


def _check_checkpoint(
    make: Callable[[], Any], raw: Callable[[Any], Any], slots: int, fitness
) -> str:
    algo = make()
    half = slots // 2
    _drive(raw(algo), half, fitness)
    if not callable(getattr(algo, "state_dict", None)):
        return "no state_dict(): not checkpointed"
    try:
        text = json.dumps(algo.state_dict())
    except EmbevoError:
        raise
    except (TypeError, ValueError) as error:
        raise _Broken(f"state_dict() is not JSON-able plain data ({error})") from None
    try:
        restored = type(algo).from_state_dict(json.loads(text))
    except EmbevoError as error:
        raise _Broken(f"from_state_dict(state_dict()) refused: {error}") from None
    except Exception as error:
        raise _Broken(f"from_state_dict(state_dict()) raised {_where(error)}") from None
    went_on = _drive(raw(algo), slots - half, fitness, start=half)
    resumed = _drive(raw(restored), slots - half, fitness, start=half)
    slot = _same(went_on, resumed)
    if slot is not None:
        raise _Broken(
            f"rebuilt from its state_dict() after {half} slots, it went on differently at slot"
            f" {half + slot} (the state misses something)"
        )
    inner = getattr(algo, "inner", algo)
    how = "its own state_dict()" if algorithms._checkpoints(inner) else "replay of its seed"
    return f"stopped after {half} slots and rebuilt from JSON, it went on the same (by {how})"


def _check_determinism(
    make: Callable[[], Any], raw: Callable[[Any], Any], slots: int, fitness
) -> str:
    saved = random.getstate(), np.random.get_state()
    try:
        random.seed(1)
        np.random.seed(1)
        one = _drive(raw(make()), slots, fitness)
        random.seed(2)
        np.random.seed(2)
        two = _drive(raw(make()), slots, fitness)
    finally:
        random.setstate(saved[0])
        np.random.set_state(saved[1])
    slot = _same(one, two)
    if slot is not None:
        raise _Broken(
            f"two instances with the same seed differ at slot {slot} (with Python's and NumPy's"
            " global generators seeded differently): draw every random number from `seed`"
        )
    return "two instances with the same seed ask the same genomes and tell the same events"


def check_algorithm(
    type_name: str,
    params: dict[str, Any] | None = None,
    *,
    n_genes: int = 18,
    seed: int = 0,
    slots: int = 200,
) -> list[Finding]:
    """Every check of the contract on the algorithm a config's `type` names, in order; a
    construction that fails is the only finding."""
    params = dict(params or {})
    external = algorithms.is_external(type_name)
    if not external and type_name not in ALGORITHMS:
        known = ", ".join([*ALGORITHMS, *algorithms.PEERS])
        raise EmbevoError(f"type {type_name!r}: expected one of {known}, or 'module:Class'")

    def make() -> Any:
        try:
            return algorithms.make(type_name, params, n_genes=n_genes, seed=seed, slots=slots)
        except (TypeError, ValueError) as error:
            if isinstance(error, EmbevoError):
                raise
            raise EmbevoError(f"type {type_name!r}: {error}") from None

    def raw(algo: Any) -> Any:  # what the rules are checked on: the user's own object
        return algo.inner if isinstance(algo, algorithms.External) else algo

    try:
        first = make()
    except EmbevoError as error:
        return [Finding("construct", False, str(error))]
    name = type(raw(first)).__name__
    findings = [Finding("construct", True, f"{name}(n_genes={n_genes}, seed={seed}, ...)")]
    fitness = _fitness(n_genes, seed)
    try:
        trace = _drive(raw(first), slots, fitness)
        findings.append(Finding("ask/tell", True, f"{slots} slots"))
    except _Broken as broken:
        findings.append(Finding("ask/tell", False, str(broken)))
        return findings
    allowed = contract.EVENTS if external else contract.CORE_EVENTS
    steps: list[tuple[str, Callable[[], str]]] = [
        ("genome", lambda: _check_genomes(trace, n_genes, _bounds(raw(first), params))),
        ("events", lambda: _check_events(trace, allowed)),
        ("determinism", lambda: _check_determinism(make, raw, slots, fitness)),
        ("hall of fame", lambda: _hall_run(make, slots, n_genes, fitness)),
        ("checkpoint", lambda: _check_checkpoint(make, lambda a: a, slots, fitness)),
    ]
    for check, run in steps:
        # The hall of fame and the checkpoint are checked as a run makes them, through the
        # runner's checks of genomes and events: with those broken they say nothing new.
        needed = [f.check for f in findings if f.ok is False and f.check in ("genome", "events")]
        if check in ("hall of fame", "checkpoint") and needed:
            findings.append(Finding(check, None, f"skipped: needs {' and '.join(needed)}"))
            continue
        try:
            findings.append(Finding(check, True, run()))
        except (_Broken, EmbevoError) as broken:
            findings.append(Finding(check, False, str(broken)))
    return findings


def _hall_run(make: Callable[[], Any], slots: int, n_genes: int, fitness) -> str:
    algo = make()
    _drive(algo, slots, fitness)  # through External's checks, as a run drives it
    return _check_hall(algo, slots, n_genes)


# -- tasks: `task = "module:Class"` (embevo.sim.tasks.Task's attributes) ----------------------

# What a task must have, each with what it is (the messages say it when it is missing).
_TASK_TEXT = {
    "name": "a non-empty str",
    "description": "a str",
    "fitness_name": "a non-empty str naming a slot's fitness",
    "arena": "a shipped arena name or an arena file",
    "robot": "a robot preset",
    "senses": "a tuple of names from embevo.sim.tasks.SENSES",
    "energy": "None or an embevo.sim.tasks.EnergyModel",
    "reward": "a numba function reward(state, i, step) -> float",
    "fitness_range": "a method fitness_range(evaluation_steps) -> (lo, hi)",
    "reset": "a method reset(world, robots)",
}


def _task_attribute(task: Any, attribute: str) -> Any:
    """`task.attribute`, or _Broken saying that it lacks it or that reading it raised."""
    try:
        value = getattr(task, attribute)
    except AttributeError:
        value = None
        missing = True
    except NotImplementedError:
        missing = True
    except Exception as error:
        raise _Broken(f"reading {attribute!r} raised {_where(error)}") from None
    else:
        missing = False
    if missing or value is None and attribute != "energy":
        raise _Broken(f"lacks {attribute!r} ({_TASK_TEXT[attribute]})")
    return value


def _check_task_attributes(task: Any) -> str:
    """Every attribute of the Task type present, of its kind, and the arena and robot known."""
    import numba

    from embevo.sim import tasks as sim_tasks
    from embevo.sim.arena import load_arena
    from embevo.sim.robot import get_robot

    for attribute in ("name", "description", "fitness_name"):
        value = _task_attribute(task, attribute)
        if not isinstance(value, str) or (attribute != "description" and not value):
            raise _Broken(f"{attribute!r} is {value!r}; expected {_TASK_TEXT[attribute]}")
    for attribute, load in (("arena", load_arena), ("robot", get_robot)):
        value = _task_attribute(task, attribute)
        if not isinstance(value, str):
            raise _Broken(f"{attribute!r} is {value!r}; expected {_TASK_TEXT[attribute]} (a str)")
        try:
            load(value)
        except EmbevoError as error:
            raise _Broken(f"{attribute!r}: {error}") from None
    senses = _task_attribute(task, "senses")
    if not isinstance(senses, tuple | list) or not set(senses) <= set(sim_tasks.SENSES):
        raise _Broken(
            f"'senses' is {senses!r}; expected {_TASK_TEXT['senses']}"
            f" ({', '.join(sim_tasks.SENSES)})"
        )
    energy = _task_attribute(task, "energy")
    if energy is not None and not isinstance(energy, sim_tasks.EnergyModel):
        raise _Broken(f"'energy' is {energy!r}; expected {_TASK_TEXT['energy']}")
    reward = _task_attribute(task, "reward")
    reward = getattr(reward, "__func__", reward)  # a class attribute reads as a bound method
    if not isinstance(reward, numba.core.registry.CPUDispatcher):
        raise _Broken(
            f"'reward' is {type(reward).__name__}; expected {_TASK_TEXT['reward']}"
            " (decorated with numba.njit)"
        )
    for attribute in ("fitness_range", "reset"):
        if not callable(_task_attribute(task, attribute)):
            raise _Broken(f"{attribute!r} is not callable; expected {_TASK_TEXT[attribute]}")
    return f"task {task.name!r}: arena {task.arena!r}, robot {task.robot!r}"


def _task_range(task: Any, steps: int) -> tuple[float, float]:
    """`task.fitness_range(steps)`, checked: two finite numbers, lo <= hi."""
    try:
        got = task.fitness_range(steps)
        lo, hi = (float(v) for v in got)
    except _Broken:
        raise
    except (TypeError, ValueError):
        raise _Broken(
            f"fitness_range({steps}) returned {got!r}; expected two numbers (lo, hi)"
        ) from None
    except Exception as error:
        raise _Broken(f"fitness_range({steps}) raised {_where(error)}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise _Broken(f"fitness_range({steps}) returned {got!r}; expected finite lo <= hi")
    return lo, hi


def _task_slots(task: Any, steps: int, seed: int) -> str:
    """Two robots of random genomes for a slot of `steps` scored steps, twice: each slot's
    fitness finite and within the task's range, the same both times (reset applied)."""
    from embevo.sim.world import BatchWorld

    lo, hi = _task_range(task, steps)
    world = BatchWorld(task.arena, task.robot, 2, task=task)
    genomes = np.random.default_rng(seed).uniform(-4.0, 4.0, (2, world.n_genes))
    if world.arena.poses:  # the reference poses, the first two (or the one twice)
        poses = (list(world.arena.poses) * 2)[:2]
    else:
        from embevo.sim.radio import free_start_poses

        poses = free_start_poses(world.arena, 2, np.random.default_rng(seed), world.robot.radius)
    runs = []
    for _ in range(2):
        try:
            world.reset(poses)  # which calls the task's reset(world, None)
        except EmbevoError:
            raise
        except Exception as error:
            raise _Broken(f"reset(world, None) raised {_where(error)}") from None
        try:
            runs.append(world.run_slot(genomes, 2, steps))
        except Exception as error:  # numba's typing errors among them: one line
            from embevo.sim.user_fitness import _numba_reason

            raise _Broken(f"its reward does not run in a slot: {_numba_reason(error)}") from None
    fitness = runs[0]
    if not np.all(np.isfinite(fitness)):
        raise _Broken(f"a slot's fitness is {fitness.tolist()}; expected finite numbers")
    slack = 1e-9 * max(1.0, abs(lo), abs(hi))
    if np.any(fitness < lo - slack) or np.any(fitness > hi + slack):
        raise _Broken(
            f"a slot of {steps} steps scored {fitness.tolist()}, outside"
            f" fitness_range({steps}) = ({lo}, {hi})"
        )
    if not np.array_equal(runs[0], runs[1]):
        raise _Broken(
            f"the same genomes from the same poses scored {runs[0].tolist()}, then"
            f" {runs[1].tolist()} after reset(): the reset misses something"
        )
    return f"2 slots of {steps} steps scored {', '.join(f'{f:.3g}' for f in fitness)} in ({lo:g}, {hi:g})"


def _task_label(name: str) -> str:
    """How a task's messages begin: `task 'my_tasks:Forage' (class 'Forage' of module
    'my_tasks')` for a user's task, `task 'forage'` for a shipped one."""
    module, _, attribute = name.partition(":")
    if not attribute:
        return f"task {name!r}"
    return f"task {name!r} (class {attribute!r} of module {module!r})"


def load_task(name: str) -> Any:
    """The task a config's `task` names, built and checked (its attributes, its range): a
    user's class that misses something is refused in one line naming its module and what it
    lacks. (`check_task` also runs it in a slot.) A shipped task is built only: the test
    suite checks each (tests/experiment/test_shipped_tasks.py), and its check would load the
    simulator's kernels into every process that reads a config (0.1 s of `embevo
    reproduce`'s start, before it starts its workers)."""
    from embevo.parameters import BUILTIN_TASKS
    from embevo.sim.tasks import get_task

    task = get_task(name)
    if name in BUILTIN_TASKS:
        return task
    try:
        _check_task_attributes(task)
        _task_range(task, 60)
    except _Broken as broken:
        raise EmbevoError(f"{_task_label(name)}: {broken}") from None
    return task


def check_task(name: str, *, steps: int = 20, seed: int = 0) -> list[Finding]:
    """Every check of the task contract on the task `name` names, in order: it builds, has
    the Task type's attributes, gives a range, and scores a slot within it, the same again
    after its reset. A construction that fails is the only finding."""
    from embevo.sim.tasks import get_task

    try:
        task = get_task(name)
    except EmbevoError as error:
        return [Finding("construct", False, str(error))]
    findings = [Finding("construct", True, f"{type(task).__name__}()")]
    checks: list[tuple[str, Callable[[], str]]] = [
        ("attributes", lambda: _check_task_attributes(task)),
        (
            "fitness range",
            lambda: "({:g}, {:g}) for {} steps".format(*_task_range(task, steps), steps),
        ),
        ("slot", lambda: _task_slots(task, steps, seed)),
    ]
    for check, run in checks:
        if check == "slot" and any(f.ok is False for f in findings):
            findings.append(Finding(check, None, "skipped: needs the checks above"))
            continue
        try:
            findings.append(Finding(check, True, run()))
        except (_Broken, EmbevoError) as broken:
            findings.append(Finding(check, False, f"{_task_label(name)}: {broken}"))
    return findings
