"""Subcommands `new` (a commented config to start from) and `replay` (watch a controller)."""

from __future__ import annotations

import argparse
import sys


def cmd_new(args: argparse.Namespace) -> int:
    from embevo.experiment.templates import write_template

    path = write_template(args.file, args.template, force=args.force)
    print(f"wrote {path} (template {args.template}); run it with: embevo run {path} --out DIR")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from embevo.analysis.replay import write
    from embevo.cli.experiment_commands import _readable, _usable
    from embevo.experiment.replay import choose, parse_start, replay_of
    from embevo.experiment.store import Store

    start = parse_start(args.start) if args.start is not None else None
    with Store(_usable(args.dir)) as store, _readable(store):
        choice = choose(store, entry=args.entry, run=args.run, slot=args.slot, best=args.best)
        if sys.stderr.isatty():
            print(f"replaying {choice.label}, {choice.what} ...", file=sys.stderr)
        replay = replay_of(
            store, choice, pose=args.pose, start=start, arena_name=args.arena, steps=args.steps
        )
    path = write(replay, args.out)
    final = ", ".join(
        f"{name} {f:.2f}" for name, f in zip(replay.names, replay.fitness[:, -1], strict=True)
    )
    print(f"wrote {path}: {replay.poses.shape[1] - 1} steps of {replay.title}; fitness {final}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    from embevo.experiment.templates import DEFAULT, TEMPLATES

    p = subparsers.add_parser(
        "new",
        help="write a commented config to start from",
        description="Write a commented experiment config that runs as written: "
        + "; ".join(f"{name}: {t.about.splitlines()[0]}" for name, t in TEMPLATES.items()),
    )
    p.add_argument("file", metavar="FILE.toml", help="the config file to write")
    p.add_argument(
        "--from",
        dest="template",
        choices=tuple(TEMPLATES),
        default=DEFAULT,
        help=f"the template (default {DEFAULT})",
    )
    p.add_argument("--force", action="store_true", help="overwrite FILE.toml if it exists")
    p.set_defaults(func=cmd_new)

    from embevo.cli.experiment_commands import _count

    p = subparsers.add_parser(
        "replay",
        help="watch an evolved controller: a GIF, an MP4 or an HTML page with controls",
        description="Run a hall-of-fame genome again in the simulator and write what it does: "
        ".gif, .mp4 (needs ffmpeg) or .html (one self-contained page with play, pause, scrub "
        "and speed). A swarm experiment replays every robot of the swarm.",
    )
    p.add_argument("dir", help="an experiment folder")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--entry", type=_count(1), metavar="ID", help="a hall-of-fame entry_id")
    which.add_argument(
        "--run", type=_count(1), metavar="R", help="run R's champion (its run_id) at --slot"
    )
    which.add_argument(
        "--best", type=_count(1), metavar="K", help="the K-th best validated entry (1: the best)"
    )
    p.add_argument(
        "--slot", type=_count(0), metavar="S", help="with --run: the slot (default its last)"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--pose", metavar="N", help="start at the arena's pose N (default its first)"
    )
    where.add_argument(
        "--start", metavar="X,Y,HEADING", help="start here (metres, heading in degrees)"
    )
    p.add_argument("--arena", metavar="A", help="replay in arena A (default the experiment's)")
    p.add_argument(
        "--steps", type=_count(1), metavar="N", help="steps to run (default the validation's)"
    )
    p.add_argument("--out", required=True, metavar="FILE", help="a .gif, .mp4 or .html file")
    p.set_defaults(func=cmd_replay)
