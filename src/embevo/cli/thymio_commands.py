"""`embevo thymio`: the algorithm on this computer driving a Thymio II in real time.

The results database, its logging and `--resume` are `embevo hil`'s (the functions of
`hil_commands`), so a Thymio run sits in a results folder like any HIL run.
"""

from __future__ import annotations

import argparse
import math
import signal
import time
from typing import Any

from embevo.cli.hil_commands import add_folder_options, add_run_options
from embevo.errors import EmbevoError

UNKNOWN_START = (0.0, 0.0, 0.0)  # a real robot's start pose, which nobody measured

# The options that shape a run besides the config's (None in argparse, so that --resume
# can refuse them), with their defaults.
RUN_DEFAULTS = {"rate": 10.0, "watchdog": 0.5}
# The config's keys of a run on the Thymio: the options that set them.
RUN_OPTIONS = ("slots", "seed", "recovery_steps", "evaluation_steps", "algorithm")
RUN_OPTIONS += ("hall_of_fame_size",)


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "thymio",
        help="the algorithm driving a Thymio II (USB serial, or Aseba Playground over TCP)",
        description=(
            "Run (1+1)-online or (1+1)-restart-online on this computer, driving a Thymio II"
            " over its Aseba protocol at a fixed control rate, and log the slots to a results"
            " database as `embevo hil` does (docs/commands/thymio.md). CONFIG is a config of"
            ' `embevo run` with robot = "thymio". The centre button pauses and resumes the'
            " run."
        ),
    )
    link = p.add_mutually_exclusive_group(required=True)
    link.add_argument("--port", metavar="DEVICE", help="serial port of the Thymio (USB cable)")
    link.add_argument("--tcp", metavar="HOST:PORT", help="TCP address (Aseba Playground)")
    run = add_run_options(p, board="kept in memory")
    run.add_argument("--rate", type=float, help="control steps per second (10)")
    run.add_argument(
        "--watchdog", type=float, help="seconds without a command before the robot stops (0.5)"
    )
    p.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for the robot (1)")
    p.add_argument("--retries", type=int, default=2, help="asks again before giving up (2)")
    add_folder_options(
        p, resume="go on with the unfinished Thymio run logged in DIR", label="thymio-ALGO"
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="connect, print the robot's readings and the link's round trip, stop, exit",
    )
    p.set_defaults(func=run_thymio)


def _link(args: argparse.Namespace, watchdog: float) -> Any:
    from embevo.thymio.link import ThymioLink

    options = {"timeout": args.timeout, "retries": args.retries, "watchdog": watchdog}
    if args.port:
        return ThymioLink.serial(args.port, **options)
    return ThymioLink.tcp(args.tcp, **options)


def run_check(args: argparse.Namespace) -> int:
    """`--check`: what the controller would see, and how fast the link answers."""
    from embevo.thymio.model import ThymioModel
    from embevo.thymio.run import median_round_trip

    model = ThymioModel()
    with _link(args, RUN_DEFAULTS["watchdog"]) as link:
        for _ in range(10):  # spaced as in a 10 Hz control loop (a busy link answers faster)
            state = link.read()
            time.sleep(0.1)
        rtt = median_round_trip(link)
    readings = ", ".join(f"{r:.2f}" for r in model.readings(state.prox))
    print(f"{link.description}: node {link.node_name!r}")
    print(f"prox.horizontal {state.prox} -> readings [{readings}] (1 = nothing in range)")
    print(
        f"motor speeds {state.left_speed} {state.right_speed}; button.center {state.button_center}"
    )
    print(
        f"round trip {1000 * rtt:.1f} ms (median of 10 reads at 10 Hz):"
        f" up to about {1 / rtt:.0f} control steps/s"
    )
    return 0


def run_thymio(args: argparse.Namespace) -> int:
    from embevo.cli import hil_commands as hil

    if args.timeout <= 0 or args.retries < 0:
        raise EmbevoError("--timeout must be > 0 and --retries >= 0")
    if args.check:
        return run_check(args)
    # `embevo hil`'s store functions read these.
    args.spawn, args.baud = None, 115200
    # The database: `embevo hil`'s, made at the first logged slot (a start that fails,
    # no robot on the port say, leaves nothing).
    db: dict[str, Any] = {"store": None, "run_id": None, "open": None}
    if args.resume:
        hil.refuse_with_resume(args, RUN_OPTIONS + tuple(RUN_DEFAULTS))
        db["store"], db["run_id"], settings, label, resume = hil._resumable_run(args, thymio=True)
        extra = db["store"].get_meta(f"thymio-run:{db['run_id']}")
        rate, watchdog = extra["rate"], extra["watchdog"]
    else:
        settings, config, label = _settings(args)
        rate, watchdog = args.rate, args.watchdog
        resume = None
        if args.out:
            hil._check_out(args.out)

            def open_store() -> None:
                db["store"], db["run_id"] = hil._open_store(
                    args, settings, label, config, UNKNOWN_START
                )
                db["store"].set_meta(
                    f"thymio-run:{db['run_id']}", {"rate": rate, "watchdog": watchdog}
                )

            db["open"] = open_store
    try:
        result, link = _drive(args, settings, rate, watchdog, db, label, resume)
        if db["store"] is not None:
            hil._finish_store(db["store"], db["run_id"], result)
    finally:
        if db["store"] is not None:
            db["store"].close()
    from embevo.thymio.run import median_round_trip

    rtt = median_round_trip(link)
    print(
        f"{len(result.slots)} slots, {result.steps} control steps in {result.seconds:.1f} s"
        f" ({result.steps_per_second:.1f} steps/s, asked {rate:g}) on {link.description};"
        f" round trip {1000 * rtt:.1f} ms (median); champion fitness"
        f" {result.champion_fitness:.2f}; last event {result.slots[-1].event}"
    )
    if result.warnings:
        print(f"{len(result.warnings)} notices (pauses, stalls): see above")
    if db["store"] is not None:
        print(f"logged to {args.out or args.resume} as algorithm {label!r} (run id {db['run_id']})")
    return 0


def _drive(
    args: argparse.Namespace,
    settings: Any,
    rate: float,
    watchdog: float,
    db: dict[str, Any],
    label: str,
    resume: list[Any] | None,
) -> tuple[Any, Any]:
    """Open the link, run, close the link (motors 0) whatever happens."""
    from embevo.cli.progress import Progress
    from embevo.cli.stopping import resumable
    from embevo.thymio.link import ThymioLinkError
    from embevo.thymio.run import ThymioHost

    progress = Progress(label, 1, quiet=args.quiet)

    def on_slot(report: Any) -> None:
        if db["store"] is None and db["open"] is not None:
            db["open"]()
        store, run_id = db["store"], db["run_id"]
        if store is not None:
            resumable("thymio", args.out or args.resume)  # an interrupt says how to go on
            state = {"hil": True, "thymio": True, "step": report.step, "world": report.world}
            store.save_chunk(run_id, [report.row(run_id)], report.slot + 1, state, [], None)
        progress(report.slot + 1, settings.slots, int(report.slot + 1 == settings.slots))

    def on_signal(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt  # the clean stop: motors 0, database closed

    # SIGINT too, as `embevo run` does: a process started in the background by a shell
    # without job control inherits SIGINT ignored, and Python then keeps it ignored, so
    # that a SIGINT (a Ctrl-C sent with kill) would not stop the robot
    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
    link = _link(args, watchdog)
    try:
        link.open()
        host = ThymioHost(link, settings, rate=rate, on_slot=on_slot)
        result = host.run(resume=resume)
    except ThymioLinkError as error:
        where = (args.out or args.resume) if db["store"] is not None else None
        hint = f"; the slots done are in {where}: go on with `embevo thymio --resume {where}`"
        raise ThymioLinkError(f"{error}{hint if where else ''}") from None
    finally:
        link.close()
        progress.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return result, link


def _settings(args: argparse.Namespace) -> tuple[Any, Any, str]:
    """The run's settings, its config and its algorithm's label (`hil_commands.run_config`:
    a config of robot "thymio")."""
    from embevo.cli import hil_commands as hil
    from embevo.hil.host import HilSettings

    for name, default in RUN_DEFAULTS.items():
        value = getattr(args, name)
        if value is None:
            setattr(args, name, value := default)
        if not (value > 0 and math.isfinite(value)):
            raise EmbevoError(f"--{name} must be a finite number > 0, got {value!r}")
    config, label = hil.run_config(args, command="thymio", fixed={"robot": "thymio"})
    if config["robot"] != "thymio":
        raise EmbevoError(
            f"{args.config}: key 'robot' is {config['robot']!r}: `embevo thymio` drives a"
            ' Thymio II (robot = "thymio")'
        )
    return HilSettings.from_config(config, label), config, label
