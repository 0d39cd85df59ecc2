"""`embevo check TYPE`: run the algorithm contract's checks on an algorithm and say what fails;
`embevo check --task NAME`: the same for a task (docs/tasks.md)."""

from __future__ import annotations

import argparse

from embevo.cli.experiment_commands import _count, add_plugins, allow_plugins


def cmd_check(args: argparse.Namespace) -> int:
    from embevo.errors import EmbevoError
    from embevo.experiment.config import apply_overrides
    from embevo.experiment.contract_check import check_algorithm, check_task

    allow_plugins(args)  # TYPE's module: installed, on PYTHONPATH or in a --plugins DIR
    if (args.type is None) == (args.task is None):
        raise EmbevoError("embevo check: give an algorithm TYPE or --task NAME (one of them)")
    seed = args.seed
    if args.task is not None:
        print(f"embevo check --task {args.task} (seed {seed})")
        findings = check_task(args.task, seed=seed)
    else:
        params = apply_overrides({}, args.set)  # the keys of the algorithm's table, as --set
        print(f"embevo check {args.type} (n_genes {args.n_genes}, seed {seed}, {args.slots} slots)")
        findings = check_algorithm(
            args.type, params, n_genes=args.n_genes, seed=seed, slots=args.slots
        )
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
    p.add_argument(
        "type", metavar="TYPE", nargs="?", help="e.g. my_search:HillClimber, cma-es, restart"
    )
    p.add_argument(
        "--task",
        metavar="NAME",
        help="check a task instead (a config's `task`: forage, my_tasks:Forage, ...): its"
        " attributes, its fitness range, a slot scored within it, the same again after reset",
    )
    p.add_argument("--n-genes", type=_count(1), default=18, metavar="N", help="genome length (18)")
    p.add_argument(
        "--seed", type=_count(0), default=0, metavar="S", help="the algorithm's seed (0)"
    )
    p.add_argument(
        "--slots", type=_count(2), default=200, metavar="K", help="slots per check (200)"
    )
    p.add_argument(
        "--set",
        default=[],
        action="append",
        metavar="KEY=VALUE",
        help="a constructor key, as in the config's table (TOML value; repeatable)",
    )
    add_plugins(p)
    p.set_defaults(func=cmd_check)
