"""`embevo hil` (the simulated robot, the algorithm on a board) and `embevo firmware`."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from typing import Any

from embevo.errors import EmbevoError

# The options that shape a run. Each overrides the config key of its name (--algorithm and
# --hall-of-fame-size the algorithm's table); all are None in argparse, so that one given
# with --resume, which takes the run's own settings, is refused rather than ignored.
TOP_OPTIONS = (
    "slots",
    "seed",
    "recovery_steps",
    "evaluation_steps",
    "arena",
    "robot",
    "start",
    "sensor_noise",
    "motor_noise",
)
RUN_OPTIONS = (*TOP_OPTIONS, "algorithm", "hall_of_fame_size")
# The algorithms a board runs (and `embevo thymio` on this computer): the core's for one robot.
BOARD_ALGORITHMS = ("restart", "online", "mu-plus-one")
HALL_OF_FAME = 4  # the hall of fame of a run made without CONFIG (a board's heap keeps it)


def config_defaults() -> dict[str, Any]:
    """The top-level config keys' defaults (the parameter table's), which the help states."""
    from embevo.parameters import TOP_LEVEL

    return {k.name: k.default for k in TOP_LEVEL}


def add_run_options(parser: argparse.ArgumentParser, *, board: str) -> Any:
    """CONFIG, --set and the run's options, shared by `embevo hil` and `embevo thymio`: the
    same names, each default the config's. Returns the group, for the command's own options."""
    default = config_defaults()
    parser.add_argument(
        "config",
        nargs="?",
        metavar="CONFIG.toml",
        help="an experiment config, as `embevo run` takes it (docs/config.md): its one"
        " algorithm (or --label's), its first run; the options below override its keys",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key, as with `embevo run` (e.g. --set slots=100)",
    )
    run = parser.add_argument_group("the run (over CONFIG's keys; taken from DIR with --resume)")
    run.add_argument("--slots", type=int, help=f"evaluation slots ({default['slots']})")
    run.add_argument("--algorithm", choices=BOARD_ALGORITHMS, help="the algorithm's type (restart)")
    run.add_argument("--seed", type=int, help=f"the root seed ({default['seed']})")
    run.add_argument("--recovery-steps", type=int, help=f"({default['recovery_steps']})")
    run.add_argument("--evaluation-steps", type=int, help=f"({default['evaluation_steps']})")
    run.add_argument(
        "--hall-of-fame-size",
        type=int,
        help=f"hall of fame {board} ({HALL_OF_FAME} without CONFIG; CONFIG's otherwise)",
    )
    return run


def add_folder_options(parser: argparse.ArgumentParser, *, resume: str, label: str) -> None:
    """Where the run is logged (--out, or --resume of an unfinished one), its label, --quiet."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--out", metavar="DIR", help="results folder (its results database)")
    where.add_argument("--resume", metavar="DIR", help=resume)
    parser.add_argument(
        "--label",
        default=None,
        help=f"the algorithm's label ({label}; with CONFIG: which of its algorithms)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def refuse_with_resume(args: argparse.Namespace, options: tuple[str, ...]) -> None:
    """--resume takes the run's settings from its folder: CONFIG, --set and the run's
    options with it are refused, naming them."""
    given = (["CONFIG"] if args.config else []) + (["--set"] if args.set else [])
    given += ["--" + key.replace("_", "-") for key in options if getattr(args, key) is not None]
    if given:
        raise EmbevoError(
            f"--resume takes the run's settings from its folder: drop {', '.join(given)}"
        )


def run_config(
    args: argparse.Namespace, *, command: str, fixed: dict[str, Any] | None = None
) -> tuple[Any, str]:
    """The run's experiment config and its algorithm's label: CONFIG with --set (or, without
    CONFIG, a config of one algorithm of `command`-ALGORITHM, `fixed` keys and --set), then
    the run's options over its keys, checked by `embevo.experiment.config` (as `embevo run`
    checks a config); then what a HIL run cannot do (several robots, a fitness of one's own,
    a task other than 'avoid', an algorithm a board does not run) is refused. It holds the one run (runs = 1)."""
    from embevo.experiment.config import apply_overrides, check_option, load_config, validate
    from embevo.parameters import DEFAULT_TASK, PAPER_FITNESS

    for name in (*TOP_OPTIONS, "hall_of_fame_size"):  # each named as the option it is
        if getattr(args, name, None) is not None:
            check_option("--" + name.replace("_", "-"), name, getattr(args, name))
    if args.config:
        data = load_config(args.config, args.set).to_dict()
        where = f"{args.config} (with the command line's options)"
        labels = list(data["algorithms"])
        label = args.label or (labels[0] if len(labels) == 1 else "")
        if label not in data["algorithms"]:
            pick = f"--label {label}: no such algorithm" if label else "pick one with --label"
            raise EmbevoError(f"{args.config}: {pick} (its algorithms: {', '.join(labels)})")
    else:
        algorithm = args.algorithm or "restart"
        label = args.label or f"{command}-{algorithm}"
        table = {"type": algorithm, "hall_of_fame_size": HALL_OF_FAME}
        raw = {"name": command, **(fixed or {}), "algorithms": {label: table}}
        data, where = apply_overrides(raw, args.set), "the command line"
    for name in TOP_OPTIONS:
        if getattr(args, name, None) is not None:
            data[name] = getattr(args, name)
    table = data["algorithms"].get(label) if isinstance(data.get("algorithms"), dict) else None
    if isinstance(table, dict):
        if args.algorithm is not None:
            table["type"] = args.algorithm
        if args.hall_of_fame_size is not None:
            table["hall_of_fame_size"] = args.hall_of_fame_size
        data["algorithms"] = {label: table}
    data["runs"] = 1
    config = validate(data, where=where)
    kind = config.algorithms[label]["type"]
    if config["robots"] != 1:
        raise EmbevoError(f"{where}: key 'robots' is {config['robots']}: a HIL run has one robot")
    if config["fitness"] != PAPER_FITNESS:
        raise EmbevoError(
            f"{where}: key 'fitness' is {config['fitness']!r}: the board scores the paper's"
            f" fitness, {PAPER_FITNESS!r}"
        )
    if config["task"] != DEFAULT_TASK:
        raise EmbevoError(
            f"{where}: key 'task' is {config['task']!r}: the board scores the paper's"
            f" obstacle avoidance, task {DEFAULT_TASK!r} (other tasks run in `embevo run`)"
        )
    if kind not in BOARD_ALGORITHMS:
        raise EmbevoError(
            f"{where}: [algorithms.{label}] type is {kind!r}: a board runs"
            f" {', '.join(BOARD_ALGORITHMS)}"
        )
    return config, label


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "hil",
        help="hardware in the loop: the robot in the simulator, the algorithm on a board",
        description=(
            "Run the simulated robot against a board running `embevo firmware`'s main.py,"
            " over a serial port, a TCP socket or a child process's stdin/stdout, and log"
            " the slots to the results database of `embevo run` (docs/hil-protocol.md)."
            " CONFIG is a config of `embevo run`: the same config gives the same run."
        ),
    )
    link = p.add_mutually_exclusive_group(required=True)
    link.add_argument("--port", metavar="DEVICE", help="serial port of the board (pyserial)")
    link.add_argument("--tcp", metavar="HOST:PORT", help="TCP address of the board")
    link.add_argument(
        "--spawn", metavar="COMMAND", help='run COMMAND as the board (e.g. "micropython main.py")'
    )
    link.add_argument(
        "--emulate",
        action="store_true",
        help="with --board microbit: the hex of `embevo firmware --board microbit` on QEMU's"
        " emulated micro:bit (qemu-system-arm -M microbit; not a real board's speed)",
    )
    p.add_argument(
        "--board",
        choices=("generic", "microbit"),
        default="generic",
        help="the board --emulate emulates (microbit)",
    )
    p.add_argument("--baud", type=int, default=115200, help="serial baud rate (115200)")
    run = add_run_options(p, board="kept on the board")
    default = config_defaults()
    run.add_argument("--arena", help=f"arena name or file ({default['arena']})")
    run.add_argument("--robot", help=f"robot preset ({default['robot']}; `embevo robots`)")
    run.add_argument("--start", help=f"'random' or an arena pose name ({default['start']})")
    run.add_argument(
        "--sensor-noise", type=float, help=f"as in a config ({default['sensor_noise']:g})"
    )
    run.add_argument(
        "--motor-noise", type=float, help=f"as in a config ({default['motor_noise']:g})"
    )
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for an answer (2)")
    p.add_argument("--retries", type=int, default=3, help="asks again before giving up (3)")
    add_folder_options(
        p,
        resume="go on with the unfinished HIL run logged in DIR (its settings are DIR's; the"
        " board must still hold its journal)",
        label="hil-ALGO",
    )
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
    f.add_argument(
        "--board",
        choices=("generic", "microbit"),
        default="generic",
        help="generic: the MicroPython folder (default); microbit: DIR/embevo-microbit.hex,"
        " the BBC micro:bit v1 runtime with the board program (needs uflash 1.3.0)",
    )
    f.add_argument("--mpy", action="store_true", help="precompile with mpy-cross (less heap)")
    f.set_defaults(func=run_firmware)


def run_firmware(args: argparse.Namespace) -> int:
    from embevo.hil.firmware import bundle_size, write_bundle

    if args.board == "microbit":
        from embevo.hil.microbit.firmware import board_files, board_script, write_hex

        if args.mpy:
            raise EmbevoError("--mpy: the micro:bit firmware imports no .mpy (drop --mpy)")
        target = write_hex(args.out)
        print(
            f"wrote {target} ({target.stat().st_size} bytes; board program"
            f" {len(board_script()) + sum(len(t) for t in board_files().values())} bytes):"
            " copy it onto the micro:bit's USB drive (at its first boot, `embevo hil`"
            " installs the board's files from it: README, On a micro:bit)"
        )
        return 0

    files = write_bundle(args.out, mpy=args.mpy)
    print(f"wrote {len(files)} files, {bundle_size(files)} bytes, to {args.out}")
    print(f"copy it onto the board with: mpremote cp -r {args.out}/. :")
    return 0


def run_hil(args: argparse.Namespace) -> int:
    """The run; a new run's database is made at its first logged slot, so that a start that
    fails (no port, a refused connection, a board that dies at boot) leaves nothing."""
    from embevo.cli.stopping import resumable
    from embevo.experiment.lifecycle import reap_with_us
    from embevo.hil.host import HilHost, HilResult, HilSettings, SlotReport, start_pose

    if args.timeout <= 0 or args.retries < 0:
        raise EmbevoError("--timeout must be > 0 and --retries >= 0")
    resume: list[SlotReport] | None = None
    db: dict[str, Any] = {"store": None, "run_id": None}
    if args.resume:
        refuse_with_resume(args, RUN_OPTIONS)
        db["store"], db["run_id"], settings, label, resume = _resumable_run(args)
        config = start = None
    else:
        config, label = run_config(args, command="hil")
        settings = HilSettings.from_config(config, label)
        start = start_pose(settings)  # an unknown pose is refused before any connection
        config = config if args.out else None
        _check_out(args.out)
    from embevo.cli.progress import Progress

    progress = Progress(label, 1, quiet=args.quiet)

    def on_slot(report: SlotReport) -> None:
        if args.out and db["store"] is None:
            db["store"], db["run_id"] = _open_store(args, settings, label, config, start)
        if db["store"] is not None:
            resumable("hil", args.out or args.resume)  # an interrupt says how to go on
            run_id = db["run_id"]
            state = {"hil": True, "step": report.step, "world": report.world}
            db["store"].save_chunk(run_id, [report.row(run_id)], report.slot + 1, state, [], None)
        progress(report.slot + 1, settings.slots, int(report.slot + 1 == settings.slots))

    def on_finish(result: HilResult) -> None:  # before the board may forget the run
        if db["store"] is not None:
            _finish_store(db["store"], db["run_id"], result)

    if args.spawn:
        reap_with_us()  # the board process ends with this one, however it ends
    try:
        transport = _transport(args)
        try:
            host = HilHost(
                transport,
                settings,
                timeout=args.timeout,
                retries=args.retries,
                on_slot=on_slot,
                on_finish=on_finish,
            )
            result = host.run(resume=resume)
        finally:
            transport.close()
            progress.close()
    finally:
        if db["store"] is not None:
            db["store"].close()
    store, run_id = db["store"], db["run_id"]
    last = result.slots[-1]
    print(
        f"{len(result.slots)} slots, {result.steps} control steps in {result.seconds:.1f} s"
        f" ({result.steps_per_second:.0f} steps/s) over {transport.description};"
        f" champion fitness {result.champion_fitness!r}; last event {last.event}"
    )
    if result.warnings:
        print(f"{len(result.warnings)} line faults recovered, {result.resets} board resets")
    if getattr(transport, "min_free_heap", None) is not None:
        print(f"the board's smallest free heap: {transport.min_free_heap} bytes (gc.mem_free())")
    if store is not None:
        print(f"logged to {args.out or args.resume} as algorithm {label!r} (run id {run_id})")
    return 0


def _transport(args: argparse.Namespace) -> Any:
    from embevo.hil.microbit.link import CompactLink
    from embevo.hil.transports import SerialTransport, SpawnTransport, TcpTransport

    # CompactLink passes a generic board's lines through, and speaks the compact mb3 to a
    # micro:bit (it says HELLO mb3).
    if args.port:
        return CompactLink(SerialTransport(args.port, args.baud))
    if args.tcp:
        return CompactLink(TcpTransport(args.tcp))
    if getattr(args, "emulate", False):
        import shutil
        from pathlib import Path

        from embevo.hil.microbit.emulator import IMAGE_NAME, QEMU, EmulatedMicrobit
        from embevo.hil.microbit.firmware import microbit_hex

        if args.board != "microbit":
            raise EmbevoError("--emulate emulates a micro:bit: add --board microbit")
        if shutil.which(QEMU) is None:
            raise EmbevoError(f"--emulate needs {QEMU} (apt-get install qemu-system-arm)")
        # the board's flash is kept in the run's folder, and restored from there
        folder = args.out or args.resume
        image = Path(folder) / IMAGE_NAME if folder else None
        return CompactLink(EmulatedMicrobit(microbit_hex(), image=image, restore=bool(args.resume)))
    return CompactLink(SpawnTransport(args.spawn))


def _resumable_run(
    args: argparse.Namespace, *, thymio: bool = False
) -> tuple[Any, int, Any, str, list[Any]]:
    """The store, run id, settings, label and logged slots of the unfinished run in --resume:
    a HIL run, or with `thymio` a Thymio run (both are logged alike, so the two are told apart
    by the Thymio's own entry)."""
    from embevo.experiment.store import Store

    store = Store(args.resume)
    try:
        return (store, *_logged_run(store, args, thymio=thymio))
    except BaseException:
        store.close()
        raise


def _logged_run(
    store: Any, args: argparse.Namespace, *, thymio: bool
) -> tuple[int, Any, str, list[Any]]:
    from embevo.hil.host import HilSettings, SlotReport

    def is_thymio(run: dict[str, Any]) -> bool:
        return store.get_meta(f"thymio-run:{run['run_id']}") is not None

    runs = [r for r in store.runs() if store.get_meta(f"hil-run:{r['run_id']}") is not None]
    if args.label is not None:
        runs = [r for r in runs if r["algorithm"] == args.label]
    unfinished = [r for r in runs if not r["finished"] and is_thymio(r) == thymio]
    if not unfinished:
        what = f" of label {args.label!r}" if args.label else ""
        kind, other, command = ("Thymio", "HIL", "hil") if thymio else ("HIL", "Thymio", "thymio")
        hint = ""
        if any(not r["finished"] for r in runs):  # only runs of the other kind are unfinished
            hint = f" (it holds an unfinished {other} run: `embevo {command} --resume` goes on"
            hint += " with it)"
        raise EmbevoError(f"--resume {args.resume}: no unfinished {kind} run{what} to resume{hint}")
    run = unfinished[-1]
    run_id, label = run["run_id"], run["algorithm"]
    settings = HilSettings(**store.get_meta(f"hil-run:{run_id}")["settings"])
    reports = [
        SlotReport(slot, kind, event, fitness, sigma, reevaluations, champion, step=-1)
        for _, slot, kind, fitness, event, champion, sigma, reevaluations in store.slot_rows(run_id)
    ]
    checkpoint = store.checkpoint(run_id)
    if reports:
        if checkpoint is None or checkpoint[0] != len(reports) or "world" not in checkpoint[1]:
            raise EmbevoError(
                f"--resume {args.resume}: run {label!r} has {len(reports)} slots but no"
                " matching checkpoint"
            )
        reports[-1].step = checkpoint[1]["step"]
        reports[-1].world = checkpoint[1]["world"]
    print(
        f"resuming run {label!r} (run id {run_id}) after {len(reports)} of {settings.slots} slots"
    )
    return run_id, settings, label, reports


def _check_out(out: str | None) -> None:
    """Refuse an --out that cannot hold a results database, before anything is made."""
    from pathlib import Path

    if out is not None and Path(out).exists() and not Path(out).is_dir():
        raise EmbevoError(f"--out {out}: is a file, expected a folder")


def _open_store(
    args: argparse.Namespace, settings: Any, label: str, config: Any, start: Any
) -> tuple[Any, int]:
    """The results database of --out with this run registered in it."""
    from embevo.experiment.store import Store

    store = Store(args.out, create=True)
    if store.get_meta("config") is None:
        store.set_meta("config", config.to_dict())
    store.set_meta(f"hil:{label}", {"config": config.to_dict(), "link": _link(args)})
    index = sum(1 for r in store.runs() if r["algorithm"] == label)
    run_id = store.add_run(label, index, settings.algorithm_seed(), start)
    # Per run: two runs of one label in one folder may differ (--resume reads this).
    store.set_meta(f"hil-run:{run_id}", {"settings": asdict(settings)})
    return store, run_id


def _link(args: argparse.Namespace) -> str:
    if args.port:
        return f"serial {args.port} at {args.baud} baud"
    if getattr(args, "emulate", False):  # (the Thymio's commands share this)
        return "an emulated micro:bit (QEMU)"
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
