"""`embevo validate DIR --arena A [--robot R] [--poses random:K] [--name NAME]`: a named
validation elsewhere, beside the paper's (which it leaves as it is)."""

from __future__ import annotations

import argparse
import statistics


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of a validation elsewhere, on `embevo validate`'s parser."""
    p.add_argument(
        "--arena",
        metavar="A",
        help="validate in arena A (a shipped name, see `embevo arenas`, or a file), kept as a "
        "named validation beside the paper's",
    )
    p.add_argument("--robot", metavar="R", help="validate with robot preset R (named too)")
    p.add_argument(
        "--poses",
        metavar="random:K",
        help="start from K free poses drawn from the experiment's seed (named too)",
    )
    p.add_argument(
        "--name",
        metavar="NAME",
        help="the named validation's name (default from the arena, robot and poses)",
    )


def wanted(args: argparse.Namespace) -> bool:
    return any(getattr(args, key, None) for key in ("arena", "robot", "poses", "name"))


def cmd_validate_elsewhere(args: argparse.Namespace) -> int:
    from embevo.cli.experiment_commands import _say, _usable
    from embevo.experiment.store import Store
    from embevo.experiment.validate import named_validation, validate_elsewhere
    from embevo.text import plural

    with Store(_usable(args.dir)) as store:
        name, counts = validate_elsewhere(
            store,
            arena_name=args.arena,
            robot_name=args.robot,
            poses=args.poses,
            name=args.name,
            top=args.top,
            progress=lambda t: _say(args, t),
        )
        for label, n in counts.items():
            values = [v for _, v in named_validation(store, name, label)]
            median = f"{statistics.median(values):.2f}" if values else "-"
            if not args.quiet:
                print(
                    f"{name}: {label}: {plural(n, 'entry', 'entries')} validated, "
                    f"median validation fitness {median}"
                )
    return 0
