"""The host side of hardware in the loop: the simulated robot, talking to a board.

`HilHost(transport, settings).run()` places the simulated robot, hands the board the run's
parameters (INIT), then every control step sends the sensor readings and the measured
speeds (STEP) and applies the motor outputs the board answers (OUT), logging each slot the
board reports (END). Faults are told apart and said clearly (see `protocol`): a corrupted
line or a missing answer is asked again (`retries` times, `timeout` seconds each); a line
that says what no honest board can (`checks`) stops the run before it is logged. A board
that says HELLO again has reset: the run goes on from the last slot the host logged. The
board replays its journal up to there, and the simulated robot is set back to its state at
the step that closed that slot. Each slot's report carries that state, so a host that
stopped can resume too (`run(resume=...)`, `embevo hil --resume DIR`). At the end, FINISH
gets the board's hall of fame and champion; only once they pass the checks and `on_finish`
has kept them does the host send CLOSE, on which the board deletes its journal.

`run_in_process(settings)` is the same loop with the adapter on this CPython, for
comparison: a board gives the same event trace and champion.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from embevo.hil import checks
from embevo.hil import protocol as P
from embevo.hil.protocol import (
    BoardClosed,
    BoardError,
    BoardTimeout,
    CorruptedLine,
    Message,
    ProtocolError,
)
from embevo.hil.transports import (  # the transports, importable from here as before
    SerialTransport,
    SpawnTransport,
    TcpTransport,
    Transport,
)

__all__ = [
    "HilHost",
    "HilResult",
    "HilSettings",
    "SerialTransport",
    "SlotReport",
    "SpawnTransport",
    "TcpTransport",
    "Transport",
    "run_in_process",
]

# --------------------------------------------------------------------------- settings


@dataclass
class HilSettings:
    """What a HIL run does. `params` are extra algorithm keywords (e.g. restart_after).

    The board learns the robot's sensor count and the genome length at INIT: any robot
    preset, and the perceptron, the MLP or the Elman network (`controller`, `hidden`).
    `seed` is the experiment's root seed: the algorithm's seed, the start pose and the noise
    come from its streams (`embevo.experiment.seeding`) for run `run_index` of algorithm
    `label` (by default hil-ALGORITHM), as in `embevo run`. `from_config` makes the settings
    of an experiment config's run."""

    algorithm: str = "restart"
    seed: int = 2009
    slots: int = 100
    recovery_steps: int = 60
    evaluation_steps: int = 60
    hall_of_fame_size: int | None = 4
    arena: str = "maze"
    robot: str = "paper-sim"
    start: str = "random"
    sensor_noise: float = 0.0
    motor_noise: float = 0.0
    params: dict[str, Any] = field(default_factory=dict)
    controller: str = "perceptron"
    hidden: list[int] | None = None
    label: str | None = None
    run_index: int = 0

    @classmethod
    def from_config(cls, config: Any, label: str, run_index: int = 0) -> HilSettings:
        """The settings of run `run_index` of algorithm `label` of a validated
        `ExperimentConfig` (which `embevo.experiment.config` has checked)."""
        from embevo.experiment.config import EXPERIMENT_ALGORITHM_KEYS

        spec = config.algorithms[label]
        skip = (*EXPERIMENT_ALGORITHM_KEYS, "hall_of_fame_size")
        return cls(
            algorithm=spec["type"],
            seed=config["seed"],
            slots=config["slots"],
            recovery_steps=config["recovery_steps"],
            evaluation_steps=config["evaluation_steps"],
            hall_of_fame_size=spec.get("hall_of_fame_size"),
            arena=config["arena"],
            robot=config["robot"],
            start=config["start"],
            sensor_noise=config["sensor_noise"],
            motor_noise=config["motor_noise"],
            params={k: v for k, v in spec.items() if k not in skip},
            controller=config["controller"],
            hidden=list(config["hidden"]) if config["controller"] != "perceptron" else None,
            label=label,
            run_index=run_index,
        )

    @property
    def run_label(self) -> str:
        """The algorithm's label, which keys the run's seed streams."""
        return self.label or f"hil-{self.algorithm}"

    def algorithm_seed(self) -> int:
        from embevo.experiment.seeding import algorithm_seed

        return algorithm_seed(self.seed, self.run_label, self.run_index)

    def shape(self) -> tuple[int, int, int]:
        """(sensors, outputs, genes) of the robot and the controller."""
        from embevo.sim import get_robot
        from embevo.sim.controllers import controller_spec, spec_genes

        robot = get_robot(self.robot)
        spec = controller_spec(self.controller, robot.n_sensors, robot.n_outputs, self.hidden)
        return robot.n_sensors, robot.n_outputs, spec_genes(spec)

    def algorithm_params(self) -> dict[str, Any]:
        out: dict[str, Any] = {"n_genes": self.shape()[2], "seed": self.algorithm_seed()}
        if self.hall_of_fame_size is not None:
            out["hall_of_fame_size"] = self.hall_of_fame_size
        out.update(self.params)
        return out

    def init_fields(self, slots: int, step: int) -> list[str]:
        """INIT's fields: a new run (0 slots, step 0), or a resume after `slots` slots, from
        the `step` that closed the last of them."""
        sensors, outputs, _ = self.shape()
        fields = [str(P.PROTOCOL_VERSION), str(sensors), str(outputs), self.algorithm]
        fields += [str(slots), str(step)]
        for key, value in self.algorithm_params().items():
            fields.append(f"{key}={P.encode_param(value)}")
        fields.append(f"recovery_steps={self.recovery_steps}")
        fields.append(f"evaluation_steps={self.evaluation_steps}")
        if self.controller != "perceptron":
            fields.append(f"controller={self.controller}")
            if self.hidden is not None:
                fields.append("hidden=" + "_".join(str(h) for h in self.hidden))
        return fields


@dataclass
class SlotReport:
    slot: int
    kind: str
    event: str
    fitness: float
    sigma: float
    reevaluations: int
    champion_fitness: float | None
    step: int  # the control step that closed the slot
    # The simulated robot's state (`BatchWorld.get_state()` as plain data) when the host
    # sent that step: where a resume after this slot starts from.
    world: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    def row(self, run_id: int) -> tuple:
        return (
            run_id,
            self.slot,
            self.kind,
            self.fitness,
            self.event,
            self.champion_fitness,
            self.sigma,
            self.reevaluations,
        )


@dataclass
class HilResult:
    slots: list[SlotReport]
    champion: list[float]
    champion_fitness: float | None
    steps: int
    seconds: float
    start: tuple[float, float, float]
    hall_of_fame: list[dict[str, Any]] = field(default_factory=list)  # the board's, best first
    warnings: list[str] = field(default_factory=list)
    resets: int = 0
    timed_steps: int | None = None  # the steps `seconds` covers (default: all)

    @property
    def steps_per_second(self) -> float:
        steps = self.steps if self.timed_steps is None else self.timed_steps
        return steps / self.seconds if self.seconds > 0 else float("inf")

    def trace(self) -> list[tuple[int, str, str, float]]:
        return [(r.slot, r.kind, r.event, r.fitness) for r in self.slots]


def start_pose(settings: HilSettings) -> tuple[float, float, float]:
    """The simulated robot's start pose for `settings`, as `embevo run` places the run
    (`planning.start_poses`; a clear error for an unknown pose)."""
    from embevo.experiment.chunks import arena_and_robot
    from embevo.experiment.planning import start_poses

    arena, robot = arena_and_robot(settings.arena, settings.robot)
    pose = start_poses(
        settings.seed, settings.start, 1, arena, robot, settings.run_label, settings.run_index
    )[0]
    return (float(pose[0]), float(pose[1]), float(pose[2]))


def make_world(settings: HilSettings):
    """The simulated robot's world and its start pose for `settings`: its noise stream is
    the run's, as in `embevo run`."""
    from embevo.experiment.chunks import arena_and_robot
    from embevo.experiment.seeding import noise_sequence
    from embevo.sim import BatchWorld

    start = start_pose(settings)
    arena, robot = arena_and_robot(settings.arena, settings.robot)
    world = BatchWorld(
        arena,
        robot,
        1,
        sensor_noise=settings.sensor_noise,
        motor_noise=settings.motor_noise,
        noise_seeds=[noise_sequence(settings.seed, settings.run_label, settings.run_index)],
    )
    return world, start


# --------------------------------------------------------------------------- the host loop


def _stderr_warn(message: str) -> None:
    print(f"embevo hil: {message}", file=sys.stderr, flush=True)


class HilHost:
    """One HIL run over `transport`; see the module docstring."""

    def __init__(
        self,
        transport: Transport,
        settings: HilSettings,
        *,
        timeout: float = 2.0,
        retries: int = 3,
        hello_timeout: float = 10.0,
        warn: Callable[[str], None] = _stderr_warn,
        on_slot: Callable[[SlotReport], None] | None = None,
        on_finish: Callable[[HilResult], None] | None = None,
    ) -> None:
        self.transport = transport
        self.settings = settings
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.hello_timeout = float(hello_timeout)
        self._warn = warn
        self.on_slot = on_slot
        self.on_finish = on_finish
        self.limits = checks.limits_for(settings)
        self.warnings: list[str] = []
        self.slots: list[SlotReport] = []
        self.resets = 0

    def warn(self, message: str) -> None:
        self.warnings.append(message)
        self._warn(message)

    # -- lines ------------------------------------------------------------------

    def send(self, type_: str, *fields: object) -> None:
        self.transport.write(P.encode(type_, *fields))

    def receive(self, timeout: float) -> Message:
        return P.parse_line(self.transport.readline(timeout))

    def wait_hello(self) -> Message:
        """Wait for the board's HELLO, asking with a HELLO of our own every second.

        A board that booted before the host opened the line said its HELLO to nobody; lines
        that do not parse before HELLO (a boot banner, a REPL prompt) are skipped.
        """
        deadline = time.monotonic() + self.hello_timeout
        said: list[str] = []  # what the board printed that is not the protocol's
        while True:
            try:
                self.send("HELLO", P.PROTOCOL_VERSION, "host")
            except BoardClosed as error:
                raise BoardClosed(_with_output(str(error), said + self._last_words())) from None
            left = deadline - time.monotonic()
            if left <= 0:
                raise BoardTimeout(
                    _with_output(
                        f"{self.transport.description} did not say HELLO within"
                        f" {self.hello_timeout:g} s (is main.py of `embevo firmware` running?)",
                        said,
                    )
                )
            try:  # asked again every second (every quarter of a shorter wait)
                line = self.transport.readline(min(left, 1.0, self.hello_timeout / 4))
            except BoardTimeout:
                continue
            except BoardClosed as error:
                raise BoardClosed(_with_output(str(error), said)) from None
            try:
                msg = P.parse_line(line)
            except CorruptedLine:
                said = (said + [P.printable(line.strip())])[-4:]
                continue
            if msg.type == "HELLO":
                if msg.int(0) != P.PROTOCOL_VERSION:
                    raise ProtocolError(
                        f"the board speaks protocol version {msg.fields[0]}, this host"
                        f" version {P.PROTOCOL_VERSION}: update the board with `embevo firmware`"
                    )
                return msg

    def _last_words(self) -> list[str]:
        """The lines a board that closed the line still had in it (a traceback, say)."""
        lines: list[str] = []
        try:
            while True:
                lines.append(P.printable(self.transport.readline(0.5).strip()))
        except ProtocolError:
            return lines[-4:]

    def init(self, slots: int, step: int) -> Message:
        """INIT the board at `slots` slots (0: a new run) and `step`; returns its READY.

        INIT is sent again when its answer is lost or corrupted (a board that reset before it
        answered: no READY within `hello_timeout`), when the board says NAK, and NORUN (a
        board that has just reset answers a line sent before the INIT); a READY to another
        INIT is passed over (a repeated INIT is harmless: it starts the same run again)."""
        mode = "new" if slots == 0 else f"resume at slot {slots}"
        line = P.frame("INIT " + " ".join(self.settings.init_fields(slots, step)))
        if len(line) > P.HOST_MAX_LINE:
            raise ProtocolError(
                f"INIT is {len(line)} bytes, longer than a board reads ({P.HOST_MAX_LINE})"
            )
        self.transport.write(line)
        deadline = time.monotonic() + self.hello_timeout
        tries = 0
        norun = 0
        other = ""  # a READY to another INIT, for the error if no right one comes

        def again(why: str) -> None:
            nonlocal tries, deadline
            tries += 1
            if tries > self.retries:
                raise ProtocolError(
                    f"the board did not answer INIT {mode}: {why} ({tries} tries){other}"
                )
            self.warn(f"INIT {mode}: {why}; sending it again")
            self.transport.write(line)
            deadline = time.monotonic() + self.hello_timeout

        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                again(f"no answer within {self.hello_timeout:g} s")
                continue
            try:
                msg = self.receive(left)
            except CorruptedLine as error:
                again(f"corrupted answer ({error})")
                continue
            except BoardTimeout:
                continue  # (the deadline above)
            if msg.type == "READY":
                if (msg.int(0), msg.int(1)) == (slots, step):
                    return msg
                other = f"; it answered READY {msg.fields[0]} {msg.fields[1]}"
            elif msg.type == "ERR":
                raise BoardError(f"the board refused INIT {mode}: {' '.join(msg.fields)}")
            elif msg.type == "NAK":
                again(f"the board could not read it ({' '.join(msg.fields)})")
            elif msg.type == "HELLO" and msg.int(0) != P.PROTOCOL_VERSION:
                raise ProtocolError("the reset board speaks another protocol version")
            elif msg.type == "NORUN":
                # The answer of a board that has just reset to a line sent before, which may
                # have cost it the INIT too (a micro:bit resets for such a line): INIT again
                # (at most a few times more than `retries`).
                norun += 1
                if norun > self.retries + 3:
                    raise ProtocolError(f"the board keeps saying NORUN to INIT {mode}")
                self.transport.write(line)
                deadline = time.monotonic() + self.hello_timeout
            # HELLO: the answer to one of our HELLOs, or the boot HELLO of a board that reset
            # before it answered (then no READY comes, and INIT is sent again at the
            # deadline: sent at once, it could make a micro:bit reset once more, for
            # nothing, when the HELLO only answered ours); OUT, END, HOF, FINAL, CLOSED:
            # late answers to lines sent before the INIT

    # -- slots ------------------------------------------------------------------

    def _accept_end(self, msg: Message, step: int) -> None:
        slot = msg.int(1)
        if slot < len(self.slots):
            return  # a repeat of an END already logged
        if msg.int(0) != step:
            raise ProtocolError(
                f"step {step}: the board reports the end of a slot at step {msg.int(0)}"
            )
        if slot > len(self.slots):
            raise ProtocolError(
                f"the board reports slot {slot} but slot {len(self.slots)} was never reported"
                " (lines lost)"
            )
        fitness = msg.float(4)
        sigma = msg.float(5)
        checks.end(
            f"END of slot {slot}",
            self.limits,
            kind=msg.fields[2],
            event=msg.fields[3],
            fitness=fitness,
            sigma=sigma,
            reevaluations=msg.int(6),
            champion_fitness=msg.float(7),
        )
        assert fitness is not None and sigma is not None  # (checked)
        report = SlotReport(
            slot=slot,
            kind=msg.fields[2],
            event=msg.fields[3],
            fitness=fitness,
            sigma=sigma,
            reevaluations=msg.int(6),
            champion_fitness=msg.float(7),
            step=step,
            world=_plain(self.world.get_state()),
        )
        if self.slots:
            self.slots[-1].world = None  # only the last slot's state is ever resumed from
        self.slots.append(report)
        if self.on_slot is not None:
            self.on_slot(report)

    def _exchange(self, step: int, line: bytes) -> list[float] | Message:
        """The board's outputs for STEP `step`, or the READY message after a board reset."""
        self.transport.write(line)
        attempts = 0
        trouble = None

        def again(message: str) -> None:
            nonlocal attempts, trouble
            attempts += 1
            if attempts > self.retries:
                raise type(trouble_error)(
                    f"{message}; gave up after {self.retries} retries"
                ) from None
            trouble = message
            self.transport.write(line)

        while True:
            try:
                msg = self.receive(self.timeout)
            except CorruptedLine as error:
                trouble_error = error
                self.warn(f"step {step}: corrupted line from the board ({error}); asking again")
                again(f"step {step}: corrupted lines from the board ({error})")
                continue
            except BoardTimeout as error:
                trouble_error = error
                self.warn(
                    f"step {step}: no answer within {self.timeout:g} s (a dropped line or a"
                    " stalled board); asking again"
                )
                again(
                    f"step {step}: the board stalled: no answer within {self.timeout:g} s"
                    f" to {attempts + 1} tries"
                )
                continue
            if msg.type == "END":
                self._accept_end(msg, step)
            elif msg.type == "OUT":
                got = msg.int(0)
                if got < step:
                    continue  # the late answer to an earlier try
                if got > step:
                    raise ProtocolError(f"step {step}: the board answered step {got}")
                if msg.int(1) != len(self.slots):
                    trouble_error = ProtocolError("")
                    self.warn(
                        f"step {step}: dropped line: the board ended slot {len(self.slots)}"
                        " but its END line never arrived; asking again"
                    )
                    again(f"step {step}: END lines lost")
                    continue
                if trouble is not None:
                    self.warn(f"step {step}: recovered after {attempts} retries")
                values = [msg.float(k) for k in range(2, len(msg.fields))]
                return checks.outputs(f"OUT of step {step}", self.limits, values)
            elif msg.type in ("HELLO", "NORUN"):
                self.resets += 1
                said = "said HELLO" if msg.type == "HELLO" else "has no run"
                self.warn(
                    f"step {step}: the board has reset (it {said} instead of answering);"
                    f" resuming at slot {len(self.slots)}, the first one not logged"
                )
                if msg.type == "HELLO" and msg.int(0) != P.PROTOCOL_VERSION:
                    raise ProtocolError("the reset board speaks another protocol version")
                return self.init(*self._resume_point())
            elif msg.type == "READY":
                continue  # a repeated answer to an INIT
            elif msg.type == "NAK":
                trouble_error = CorruptedLine("")
                self.warn(
                    f"step {step}: the board could not read the step ({' '.join(msg.fields)});"
                    " sending it again"
                )
                again(f"step {step}: the board keeps rejecting the line")
            elif msg.type == "ERR":
                raise BoardError(f"step {step}: the board failed: {' '.join(msg.fields)}")
            else:
                raise ProtocolError(f"step {step}: unexpected {msg.type} line from the board")

    def _resume_point(self) -> tuple[int, int]:
        """(slots, step) of the last logged slot, for INIT; (0, 0) before the first."""
        if not self.slots:
            return 0, 0
        return len(self.slots), self.slots[-1].step

    # -- the run ------------------------------------------------------------------

    def run(self, resume: list[SlotReport] | None = None) -> HilResult:
        """The whole run; `resume`: the slots an earlier host logged (the last with its `world`)."""
        settings = self.settings
        world, start = make_world(settings)
        self.world = world
        world.reset(np.array([start]))
        first = _plain(world.get_state())
        self.slots = list(resume or [])
        if self.slots and self.slots[-1].world is None:
            raise ValueError("resume: the last slot report has no world state")
        self.wait_hello()
        ready: Message | None = self.init(*self._resume_point())
        t0 = time.perf_counter()
        step = 0
        steps_done = 0
        while True:
            if ready is not None:  # (re)start at the last logged slot
                state = self.slots[-1].world if self.slots else first
                world.set_state(state)  # type: ignore[arg-type]
                readings, speeds = world.readings, np.array(state["speeds"])  # type: ignore[index]
                step = ready.int(1)
                ready = None
            if len(self.slots) >= settings.slots:
                break
            values = [float(x) for x in readings[0]] + [float(v) for v in speeds[0]]
            answer = self._exchange(step, P.encode("STEP", step, *values))
            if isinstance(answer, Message):
                ready = answer
                continue
            readings, speeds, _ = world.step(np.array([answer], dtype=np.float64))
            step += 1
            steps_done += 1
            if steps_done == 1:  # time from here on: the first step compiles the simulator
                t0 = time.perf_counter()
        seconds = time.perf_counter() - t0
        champion_fitness, champion, hall = self.finish()
        result = HilResult(
            slots=list(self.slots),
            champion=champion,
            champion_fitness=champion_fitness,
            hall_of_fame=hall,
            steps=steps_done,
            seconds=seconds,
            timed_steps=max(steps_done - 1, 0),
            start=start,
            warnings=list(self.warnings),
            resets=self.resets,
        )
        if self.on_finish is not None:
            self.on_finish(result)
        self.close_board()
        result.warnings = list(self.warnings)
        return result

    def finish(self) -> tuple[float | None, list[float], list[dict[str, Any]]]:
        """FINISH the run: the board's final champion and its hall of fame (HOF lines),
        checked (`BoardLied` if they make no sense); the board keeps its journal.

        Every HOF line says its index and how many there are, and FINAL says how many: a
        line lost, repeated or out of order is seen, and FINISH is asked again (the board
        sends the same lines again). A board that resets meanwhile is INITed again at the
        run's last slot, and asked again."""
        entries: dict[int, tuple[str, ...]] = {}
        tries = 0

        def again(why: str) -> None:
            nonlocal tries
            tries += 1
            if tries > self.retries:
                raise ProtocolError(f"FINISH: {why}; gave up after {self.retries} retries")
            self.warn(f"FINISH: {why}; asking again")
            entries.clear()  # the board sends its whole answer again
            self.send("FINISH")

        self.send("FINISH")
        while True:
            try:
                msg = self.receive(self.hello_timeout)
            except CorruptedLine as error:
                self.warn(f"FINISH: corrupted line from the board ({error})")
                continue  # FINAL tells what is missing
            except BoardTimeout:
                again(f"no FINAL within {self.hello_timeout:g} s")
                continue
            if msg.type == "HOF":
                index = msg.int(0)
                if entries.get(index, msg.fields) != msg.fields:
                    self.warn(f"FINISH: two different HOF lines {index}; asking again")
                    entries.clear()
                entries[index] = msg.fields
            elif msg.type == "FINAL":
                count = msg.int(1)
                have = sorted(k for k, f in entries.items() if k < count and int(f[1]) == count)
                if have != list(range(count)) or len(entries) != count:
                    missing = sorted(set(range(count)) - set(have))
                    again(
                        f"lines lost: FINAL counts {count} HOF lines, HOF line"
                        f"{'s' if len(missing) != 1 else ''} {_spans(missing)} never arrived"
                        if missing
                        else f"HOF lines of another answer (FINAL counts {count})"
                    )
                    continue
                hall = [_entry(entries[k]) for k in range(count)]
                checks.hall_of_fame(self.limits, hall)
                if not _best_first(hall):  # (a link that numbers the lines: see microbit)
                    again("HOF lines out of order (or one repeated)")
                    continue
                genes = [msg.float(k) for k in range(3, len(msg.fields))]
                checks.final(self.limits, msg.int(0), msg.float(2), genes)
                return msg.float(2), genes, hall  # type: ignore[return-value]
            elif msg.type in ("HELLO", "NORUN"):
                self.resets += 1
                self.warn(
                    f"FINISH: the board has reset; resuming at slot {len(self.slots)}, then"
                    " asking again"
                )
                if msg.type == "HELLO" and msg.int(0) != P.PROTOCOL_VERSION:
                    raise ProtocolError("the reset board speaks another protocol version")
                entries.clear()
                self.init(*self._resume_point())
                tries -= 1  # (a reset is no lost line)
                again("the board has reset")
            elif msg.type == "NAK":
                again(f"the board could not read FINISH ({' '.join(msg.fields)})")
            elif msg.type == "ERR":
                raise BoardError(f"FINISH: the board failed: {' '.join(msg.fields)}")
            # OUT, END, READY, CLOSED: late answers to lines sent before

    def close_board(self) -> None:
        """CLOSE: the board may delete its journal (the run is kept). A board that does not
        confirm is only warned about: its journal is harmless, a new run replaces it."""
        for _ in range(self.retries + 1):
            try:
                self.send("CLOSE")
                deadline = time.monotonic() + self.timeout
                while (left := deadline - time.monotonic()) > 0:
                    msg = self.receive(left)
                    if msg.type == "CLOSED":
                        return
                    if msg.type in ("ERR", "NAK", "HELLO"):
                        break
            except BoardClosed:
                break
            except ProtocolError:
                continue
        self.warn("the board did not confirm CLOSE: it may still hold the run's journal")


def _entry(fields: tuple[str, ...]) -> dict[str, Any]:
    """A hall-of-fame entry from a HOF line's fields."""
    return {
        "score": P.decode_float(fields[2]),
        "evaluations": P.decode_int(fields[3]),
        "adopted_at": P.decode_int(fields[4]),
        "ended_by": fields[5],
        "genome": [P.decode_float(g) for g in fields[6:]],
    }


def _best_first(hall: list[dict[str, Any]]) -> bool:
    """Whether the entries are in the order an honest board keeps them: the higher score
    first, then the earlier reign (no two reigns begin at the same slot)."""
    return all(
        a["score"] > b["score"] or (a["score"] == b["score"] and a["adopted_at"] < b["adopted_at"])
        for a, b in zip(hall, hall[1:], strict=False)
    )


def _spans(numbers: list[int]) -> str:
    """1, 2, 3, 5 as '1-3, 5'."""
    out: list[str] = []
    for n in numbers:
        if out and n == int(out[-1].split("-")[-1]) + 1:
            out[-1] = f"{out[-1].split('-')[0]}-{n}"
        else:
            out.append(str(n))
    return ", ".join(out)


# What a board that ran out of heap at boot (before its HELLO) is told to do.
BOOT_MEMORY_HINT = (
    "the board ran out of heap at boot: build its folder with `embevo firmware --mpy`"
    " (precompiled, it needs less heap), or give it more heap (micropython -X heapsize=64k)"
)


def _with_output(message: str, said: list[str]) -> str:
    """`message`, and the last lines the board printed that were not the protocol's (and
    what to do, if they say MemoryError)."""
    said = [line[:200] for line in said if line]
    hint = f" ({BOOT_MEMORY_HINT})" if any("MemoryError" in line for line in said) else ""
    return message + ("; the board printed: " + " | ".join(said) if said else "") + hint


def _plain(state: dict[str, np.ndarray]) -> dict[str, Any]:
    """The one robot's world state as JSON-able plain data (for the results database)."""
    return {key: value.tolist() for key, value in state.items()}


def run_in_process(settings: HilSettings) -> HilResult:
    """The same run as `HilHost(...).run()` with the adapter on this CPython."""
    from embevo.core.adapter import OnlineAdapter
    from embevo.core.networks import make_controller
    from embevo.core.registry import ALGORITHMS

    algorithm = ALGORITHMS[settings.algorithm](**settings.algorithm_params())
    sensors, outputs, _ = settings.shape()
    adapter = OnlineAdapter(
        algorithm,
        make_controller(settings.controller, sensors, outputs, settings.hidden),
        recovery_steps=settings.recovery_steps,
        evaluation_steps=settings.evaluation_steps,
    )
    world, start = make_world(settings)
    readings = world.reset(np.array([start]))
    speeds = np.zeros((1, 2))
    slots: list[SlotReport] = []
    kind = None
    steps = 0
    t0 = time.perf_counter()
    while len(slots) < settings.slots:
        outputs = adapter.step(
            [float(x) for x in readings[0]], float(speeds[0, 0]), float(speeds[0, 1])
        )
        if adapter.slot_ended:
            slots.append(
                SlotReport(
                    slot=algorithm.slots - 1,
                    kind=kind or "",
                    event=adapter.last_event,
                    fitness=adapter.last_fitness,
                    sigma=algorithm.sigma,
                    reevaluations=algorithm.reevaluations,
                    champion_fitness=algorithm.champion_fitness,
                    step=steps,
                )
            )
        kind = algorithm.candidate_kind
        readings, speeds, _ = world.step(np.array([list(outputs)], dtype=np.float64))
        steps += 1
    seconds = time.perf_counter() - t0
    algorithm.finish()
    return HilResult(
        slots=slots,
        champion=list(algorithm.champion),
        champion_fitness=algorithm.champion_fitness,
        hall_of_fame=[
            {
                "score": e.score,
                "evaluations": e.evaluations,
                "adopted_at": e.adopted_at,
                "ended_by": e.ended_by,
                "genome": list(e.genome),
            }
            for e in algorithm.hall_of_fame
        ],
        steps=steps,
        seconds=seconds,
        start=start,
    )
