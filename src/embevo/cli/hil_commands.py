"""`embevo hil` (the simulated robot, the algorithm on a board) and `embevo firmware`."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "hil",
        help="hardware in the loop: the robot in the simulator, the algorithm on a board",
        description=(
            "Run the simulated robot against a board running `embevo firmware`'s main.py,"
            " over a serial port, a TCP socket or a child process's stdin/stdout, and log"
            " the slots to the results database of `embevo run` (docs/hil-protocol.md)."
        ),
    )
    link = p.add_mutually_exclusive_group(required=True)
    link.add_argument("--port", metavar="DEVICE", help="serial port of the board (pyserial)")
    link.add_argument("--tcp", metavar="HOST:PORT", help="TCP address of the board")
    link.add_argument(
        "--spawn", metavar="COMMAND", help='run COMMAND as the board (e.g. "micropython main.py")'
    )
    p.add_argument("--baud", type=int, default=115200, help="serial baud rate (115200)")
    p.add_argument("--arena", default="maze", help="arena name or file (maze)")
    p.add_argument("--robot", default="paper-sim", help="robot preset (paper-sim)")
    p.add_argument("--start", default="random", help="'random' or an arena pose name")
    p.add_argument("--slots", type=int, default=600, help="evaluation slots (600)")
    p.add_argument("--algorithm", choices=("restart", "online"), default="restart")
    p.add_argument("--seed", type=int, default=2009)
    p.add_argument("--recovery-steps", type=int, default=60)
    p.add_argument("--evaluation-steps", type=int, default=60)
    p.add_argument(
        "--hall-of-fame-size", type=int, default=4, help="hall of fame kept on the board (4)"
    )
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for an answer (2)")
    p.add_argument("--retries", type=int, default=3, help="asks again before giving up (3)")
    p.add_argument("--out", metavar="DIR", help="results folder (its results database)")
    p.add_argument("--label", default=None, help="algorithm label in the database (hil-ALGO)")
    p.set_defaults(func=run_hil)

    f = subparsers.add_parser(
        "firmware",
        help="write the folder to copy onto a MicroPython board",
        description=(
            "Write main.py (the HIL board on the USB serial line), robot.py (a template for a"
            " real robot, no host) and the on-board core into DIR; copy it with"
            " `mpremote cp -r DIR/. :`."
        ),
    )
    f.add_argument("--out", metavar="DIR", required=True)
    f.add_argument("--mpy", action="store_true", help="precompile with mpy-cross (less heap)")
    f.set_defaults(func=run_firmware)


def run_firmware(args: argparse.Namespace) -> int:
    from embevo.hil.firmware import bundle_size, write_bundle

    files = write_bundle(args.out, mpy=args.mpy)
    print(f"wrote {len(files)} files, {bundle_size(files)} bytes, to {args.out}")
    print(f"copy it onto the board with: mpremote cp -r {args.out}/. :")
    return 0


def run_hil(args: argparse.Namespace) -> int:
    from embevo.errors import EmbevoError
    from embevo.hil.host import (
        HilHost,
        HilSettings,
        SerialTransport,
        SlotReport,
        SpawnTransport,
        TcpTransport,
    )

    for name in ("slots", "evaluation_steps", "hall_of_fame_size"):
        if getattr(args, name) < 1:
            raise EmbevoError(f"--{name.replace('_', '-')} must be >= 1")
    if args.recovery_steps < 0 or args.timeout <= 0 or args.retries < 0:
        raise EmbevoError("--recovery-steps and --retries must be >= 0, --timeout > 0")
    settings = HilSettings(
        algorithm=args.algorithm,
        seed=args.seed,
        slots=args.slots,
        recovery_steps=args.recovery_steps,
        evaluation_steps=args.evaluation_steps,
        hall_of_fame_size=args.hall_of_fame_size,
        arena=args.arena,
        robot=args.robot,
        start=args.start,
    )
    label = args.label or f"hil-{args.algorithm}"
    store = run_id = None
    on_slot = None
    if args.out:
        store, run_id = _open_store(args, settings, label)

        def on_slot(report: SlotReport) -> None:
            store.save_chunk(run_id, [report.row(run_id)], report.slot + 1, {"hil": True}, [], None)

    if args.port:
        transport = SerialTransport(args.port, args.baud)
    elif args.tcp:
        transport = TcpTransport(args.tcp)
    else:
        transport = SpawnTransport(args.spawn)
    try:
        host = HilHost(
            transport, settings, timeout=args.timeout, retries=args.retries, on_slot=on_slot
        )
        result = host.run()
    finally:
        transport.close()
    if store is not None:
        _finish_store(store, run_id, result)
        store.close()
    last = result.slots[-1]
    print(
        f"{len(result.slots)} slots, {result.steps} control steps in {result.seconds:.1f} s"
        f" ({result.steps_per_second:.0f} steps/s) over {transport.description};"
        f" champion fitness {result.champion_fitness!r}; last event {last.event}"
    )
    if result.warnings:
        print(f"{len(result.warnings)} line faults recovered, {result.resets} board resets")
    if args.out:
        print(f"logged to {args.out} as algorithm {label!r} (run id {run_id})")
    return 0


def _open_store(args: argparse.Namespace, settings: Any, label: str) -> tuple[Any, int]:
    from embevo.experiment.config import validate
    from embevo.experiment.store import Store

    algorithm: dict[str, Any] = {"type": settings.algorithm}
    algorithm["hall_of_fame_size"] = settings.hall_of_fame_size
    config = validate(
        {
            "name": "hil",
            "seed": settings.seed,
            "arena": settings.arena,
            "robot": settings.robot,
            "runs": 1,
            "slots": settings.slots,
            "recovery_steps": settings.recovery_steps,
            "evaluation_steps": settings.evaluation_steps,
            "start": settings.start,
            "algorithms": {label: algorithm},
        },
        where="embevo hil",
    )
    store = Store(args.out, create=True)
    if store.get_meta("config") is None:
        store.set_meta("config", config.to_dict())
    store.set_meta(f"hil:{label}", {"config": config.to_dict(), "link": _link(args)})
    index = sum(1 for r in store.runs() if r["algorithm"] == label)
    from embevo.hil.host import make_world

    _, start = make_world(settings)
    return store, store.add_run(label, index, settings.seed, start)


def _link(args: argparse.Namespace) -> str:
    if args.port:
        return f"serial {args.port} at {args.baud} baud"
    return f"tcp {args.tcp}" if args.tcp else f"spawn {args.spawn}"


def _finish_store(store: Any, run_id: int, result: Any) -> None:
    """Mark the run finished, with the hall of fame the board kept (its best entries)."""
    store.save_chunk(
        run_id,
        [],
        len(result.slots),
        {"hil": True, "steps": result.steps, "steps_per_second": result.steps_per_second},
        list(result.start),
        result.hall_of_fame,
    )
