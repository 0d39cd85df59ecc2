"""The (1+1)-online algorithms driving a Thymio II in real time, `embevo.core` as it is.

`ThymioHost(link, settings, rate=10).run()` is the robot's control loop at a fixed rate:
read the robot (one round trip), turn its variables into the controller's inputs
(`model.ThymioModel`), `OnlineAdapter.step`, write the motor targets, sleep until the next
tick. Each completed slot is reported (`on_slot`) with the adapter's state after the step
that closed it, from which `run(resume=...)` goes on after the host stopped.

Safety: the motors stop when the run ends, fails or is interrupted (`link.close()` in the
caller, `stop()` here), and, whatever happens to this process, on the robot's own watchdog
(`link`). A step that comes more than `stall` seconds late is a stalled loop: it is said,
and the schedule starts again from now rather than racing to catch up. The centre button
(`button.center`) pauses the run: motors at 0, the adapter untouched; pressed again, the
run goes on where it was.
"""

from __future__ import annotations

import contextlib
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

from embevo.core.adapter import OnlineAdapter
from embevo.core.networks import make_controller
from embevo.core.registry import ALGORITHMS
from embevo.hil.host import HilResult, HilSettings, SlotReport
from embevo.thymio.model import N_PROX, ThymioModel


def _stderr_warn(message: str) -> None:
    print(f"embevo thymio: {message}", file=sys.stderr, flush=True)


class ThymioHost:
    """One run on one Thymio; see the module docstring. `link` is a `ThymioLink` (opened)."""

    def __init__(
        self,
        link: Any,
        settings: HilSettings,
        *,
        rate: float = 10.0,
        stall: float | None = None,
        model: ThymioModel | None = None,
        on_slot: Callable[[SlotReport], None] | None = None,
        on_pause: Callable[[bool], None] | None = None,
        warn: Callable[[str], None] = _stderr_warn,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not rate > 0:
            raise ValueError(f"rate must be > 0, got {rate!r}")
        self.link = link
        self.settings = settings
        self.period = 1.0 / float(rate)
        self.stall = float(stall) if stall is not None else max(0.5, 5 * self.period)
        self.model = model or ThymioModel()
        self.on_slot = on_slot
        self.on_pause = on_pause
        self._warn = warn
        self.clock = clock
        self.sleep = sleep
        self.warnings: list[str] = []
        self.pauses = 0
        self.stalls = 0

    def warn(self, message: str) -> None:
        self.warnings.append(message)
        self._warn(message)

    def _adapter(self, resume: list[SlotReport]) -> OnlineAdapter:
        settings = self.settings
        controller = make_controller(settings.controller, N_PROX, 2, settings.hidden)
        if resume:
            state = (resume[-1].world or {}).get("thymio")
            if state is None:
                raise ValueError("resume: the last slot report has no adapter state")
            return OnlineAdapter.from_state_dict(state, controller, ALGORITHMS)
        params = settings.algorithm_params()
        params["n_genes"] = controller.n_weights
        algorithm = ALGORITHMS[settings.algorithm](**params)
        return OnlineAdapter(
            algorithm,
            controller,
            recovery_steps=settings.recovery_steps,
            evaluation_steps=settings.evaluation_steps,
        )

    def run(self, resume: list[SlotReport] | None = None) -> HilResult:
        """The whole run (or its rest, after the slots `resume` logged); motors 0 at the end."""
        slots = list(resume or [])
        adapter = self._adapter(slots)
        algorithm = adapter.algorithm
        step = slots[-1].step if slots else 0
        steps_done = 0
        paused_for = 0.0  # seconds
        pause_began = 0.0
        kind = algorithm.candidate_kind
        paused = False
        pressed_before = True  # a button held down at the start is no press
        link, clock = self.link, self.clock
        next_tick = first = last = clock()
        try:
            while len(slots) < self.settings.slots:
                started = clock()
                state = link.read()
                pressed = bool(state.button_center)
                if pressed and not pressed_before:
                    paused = not paused
                    self.pauses += paused
                    if paused:
                        pause_began = started
                    else:
                        paused_for += started - pause_began
                    self.warn(
                        f"step {step}: centre button: "
                        + (
                            "paused, motors stopped (press it again to go on)"
                            if paused
                            else "going on"
                        )
                    )
                    if self.on_pause is not None:
                        self.on_pause(paused)
                pressed_before = pressed
                if paused:
                    link.stop()
                else:
                    readings = self.model.readings(state.prox)
                    translational, rotational = self.model.speeds(
                        state.left_speed, state.right_speed
                    )
                    outputs = adapter.step(readings, translational, rotational)
                    last = started
                    step += 1
                    steps_done += 1
                    if adapter.slot_ended:
                        report = SlotReport(
                            slot=algorithm.slots - 1,
                            kind=kind or "",
                            event=adapter.last_event,
                            fitness=adapter.last_fitness,
                            sigma=algorithm.sigma,
                            reevaluations=algorithm.reevaluations,
                            champion_fitness=algorithm.champion_fitness,
                            step=step,
                            world={"thymio": adapter.state_dict()},
                        )
                        slots.append(report)
                        if self.on_slot is not None:
                            self.on_slot(report)
                    kind = algorithm.candidate_kind
                    if len(slots) >= self.settings.slots:
                        break
                    link.set_motors(*self.model.targets(outputs))
                next_tick += self.period
                now = clock()
                if now - next_tick > self.stall:
                    self.stalls += 1
                    self.warn(
                        f"step {step}: the loop stalled {now - next_tick + self.period:.2f} s"
                        " (the robot's watchdog stops its motors meanwhile); going on from now"
                    )
                    next_tick = now
                elif next_tick > now:
                    self.sleep(next_tick - now)
        finally:
            # A link that is gone raises: the robot's watchdog stops the motors then.
            with contextlib.suppress(Exception):
                link.stop()
        algorithm.finish()
        return HilResult(
            slots=slots,
            champion=list(algorithm.champion),
            champion_fitness=algorithm.champion_fitness,
            hall_of_fame=[_entry(e) for e in algorithm.hall_of_fame],
            steps=steps_done,
            seconds=last - first - paused_for,  # from the first step's start to the last's
            timed_steps=max(steps_done - 1, 0),
            start=(0.0, 0.0, 0.0),
            warnings=list(self.warnings),
        )


def _entry(entry: Any) -> dict[str, Any]:
    """A hall-of-fame entry as the results database stores it."""
    keys = ("score", "evaluations", "adopted_at", "ended_by")
    return {"genome": list(entry.genome), **{key: getattr(entry, key) for key in keys}}


def median_round_trip(link: Any) -> float | None:
    """The median of the link's measured round trips (seconds), None before the first."""
    return statistics.median(link.round_trips) if link.round_trips else None
