"""Entry point of the `embevo` command: builds the parser from the subcommand modules.

Each subcommand lives in its own module of `embevo.cli` and exposes
`register(subparsers) -> None`, which adds its parser and sets `func` (a callable taking
the parsed arguments and returning an exit code). Heavy imports stay inside `func`, so
that `embevo --help` is fast.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import signal
import sys

from embevo import __version__
from embevo.cli import stopping
from embevo.errors import EmbevoError
from embevo.experiment.lifecycle import fewer_collections

# Subcommand modules, in the order `embevo --help` lists them.
COMMAND_MODULES = [
    "embevo.cli.demo",
    "embevo.cli.sim_commands",
    "embevo.cli.experiment_commands",
    "embevo.cli.sweep_commands",
    "embevo.cli.hil_commands",
    "embevo.cli.thymio_commands",
    "embevo.cli.looking_commands",
    "embevo.cli.watch_commands",
    "embevo.cli.compare_commands",
    "embevo.cli.check_commands",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="embevo",
        description="Embodied evolutionary robotics: on-board online adaptation and its experiments.",
    )
    parser.add_argument("--version", action="version", version=f"embevo {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name == name:  # that part of embevo is not written yet
                continue
            raise
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    stopping.forget()
    previous = signal.signal(signal.SIGTERM, stopping.on_terminate)  # as Ctrl-C, from the start
    thresholds = fewer_collections()  # restored after: a caller's own process is its own
    try:
        return _command(argv)
    except KeyboardInterrupt:  # before the command began (while the parser was built)
        print("embevo: interrupted", file=sys.stderr)
        return 130
    finally:
        gc.set_threshold(*thresholds)
        signal.signal(signal.SIGTERM, previous)


def _command(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except EmbevoError as error:
        print(f"embevo {args.command}: error: {error}", file=sys.stderr)
        return 2
    except stopping.Interrupted as stop:  # the folder and the command that goes on
        print(f"embevo {args.command}: {stop}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"embevo {args.command}: {stopping.said()}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
