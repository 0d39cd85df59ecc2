"""`embevo check TYPE`: run the algorithm contract's checks on an algorithm and say what fails."""

from __future__ import annotations

import argparse
import tomllib
from typing import Any

from embevo.errors import EmbevoError


def _setting(text: str) -> tuple[str, Any]:
    """`KEY=VALUE` with VALUE as TOML (a bare word is a string)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected KEY=VALUE, e.g. step=0.3")
    try:
        return key.strip(), tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key.strip(), value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an int >= 1")
    return value


def cmd_check(args: argparse.Namespace) -> int:
    from embevo.experiment.contract_check import check_algorithm

    params = dict(args.set or [])
    seed = args.seed
    if seed < 0:
        raise EmbevoError(f"--seed {seed}: expected an int >= 0")
    print(f"embevo check {args.type} (n_genes {args.n_genes}, seed {seed}, {args.slots} slots)")
    findings = check_algorithm(args.type, params, n_genes=args.n_genes, seed=seed, slots=args.slots)
    for finding in findings:
        mark = {True: "ok  ", False: "FAIL", None: "skip"}[finding.ok]
        print(f"  {mark}  {finding.check}: {finding.detail}")
    failed = [f for f in findings if f.ok is False]
    if failed:
        print(
            f"{len(failed)} of {len(findings)} checks failed: {', '.join(f.check for f in failed)}"
        )
        return 1
    skipped = [f for f in findings if f.ok is None]
    print(f"all {len(findings)} checks passed" if not skipped else "no check failed")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "check",
        help="check that an algorithm keeps the plugin contract (as a config's type names it)",
        description="Build the algorithm a config's `type` names (module:Class, a peer or a"
        " core algorithm), drive it on a made-up fitness, and print each check of the"
        " contract (docs/platform.md): the ask/tell cycle, genome length and bounds, event"
        " names, the hall of fame, the checkpoint round trip, determinism for a seed."
        " Exit status 1 if one fails.",
    )
    p.add_argument("type", metavar="TYPE", help="e.g. my_search:HillClimber, cma-es, restart")
    p.add_argument("--n-genes", type=_count, default=18, metavar="N", help="genome length (18)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="the algorithm's seed (0)")
    p.add_argument("--slots", type=_count, default=200, metavar="K", help="slots per check (200)")
    p.add_argument(
        "--set",
        type=_setting,
        action="append",
        metavar="KEY=VALUE",
        help="a constructor key, as in the config's table (TOML value; repeatable)",
    )
    p.set_defaults(func=cmd_check)
