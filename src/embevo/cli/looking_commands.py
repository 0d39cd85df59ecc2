"""Subcommands `new` (a commented config to start from) and `replay` (watch a controller)."""

from __future__ import annotations

import argparse


def cmd_new(args: argparse.Namespace) -> int:
    from embevo.experiment.templates import write_template

    path = write_template(args.file, args.template, force=args.force)
    print(f"wrote {path} (template {args.template}); run it with: embevo run {path} --out DIR")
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
