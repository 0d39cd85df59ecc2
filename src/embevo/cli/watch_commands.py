"""Subcommand `watch`: a live terminal dashboard of a running experiment (read-only)."""

from __future__ import annotations

import argparse


def cmd_watch(args: argparse.Namespace) -> int:
    from embevo.analysis.watch import watch
    from embevo.cli.experiment_commands import _usable

    view = watch(_usable(args.dir), interval=args.interval, idle=args.idle)
    if view.finished:
        print(f"{args.dir}: finished ({view.done:,} slots)")
    else:
        print(f"{args.dir}: not finished ({view.done:,} of {view.planned:,} slots done)")
    return 0


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "watch",
        help="a live dashboard of a running experiment, sweep, reproduce or HIL run",
        description="Follow a run while it goes: slots done per run, the champion's fitness "
        "as a sparkline, recent events and the time left. Reads the database read-only "
        "(never locks or writes it), refreshes about once a second, and exits when the run "
        "ends (at once on a finished folder) or at Ctrl-C.",
    )
    p.add_argument("dir", help="an experiment, reproduce, sweep or HIL folder")
    p.add_argument(
        "--interval", type=_seconds, default=1.0, metavar="S", help="seconds between refreshes"
    )
    p.add_argument(
        "--idle",
        type=_seconds,
        default=60.0,
        metavar="S",
        help="a HIL run (which holds no lock) counts as stopped after S seconds without "
        "progress (default 60)",
    )
    p.set_defaults(func=cmd_watch)
