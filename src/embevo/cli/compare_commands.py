"""Subcommand `compare`: the algorithms of several experiments in one table and one figure."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def cmd_compare(args: argparse.Namespace) -> int:
    from embevo.analysis import compare_experiments as ce
    from embevo.cli.experiment_commands import _usable

    folders = [_usable(d) for d in args.dirs]
    groups = ce.gather(folders, args.label)
    result = ce.compare(groups)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    picture = ce.figure(groups, result, out / "compare.png")
    text = ce.markdown(result, picture)
    (out / "compare.md").write_text(text)
    (out / "compare.json").write_text(json.dumps(result, indent=2) + "\n")
    print(text, end="")
    print(f"wrote {out / 'compare.md'}, {out / 'compare.json'}, {picture}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare",
        help="the algorithms of several experiments in one table and one figure",
        description="Compare the algorithms of several experiments (single experiments, "
        "reproduce or sweep folders) with the report's statistics: runs as the units, seeds "
        "as replicates, 95% CIs of each against the first. Writes compare.md, compare.json "
        "and compare.png.",
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", help="experiment, reproduce or sweep folders")
    p.add_argument(
        "--label",
        action="append",
        metavar="NAME",
        help="a name for each DIR, in order (default the folder's name); repeat per DIR",
    )
    p.add_argument(
        "--out", default="comparison", metavar="DIR", help="where to write (default comparison)"
    )
    p.set_defaults(func=cmd_compare)
