"""Subcommand `sweep`: a config's full factorial grid of changes, each cell over N seeds."""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path
from typing import Any

from embevo.cli.experiment_commands import (
    _add_claim_options,
    _add_execution,
    _default_folder,
    _estimate,
    _print_sweep,
    _say_if_done,
    _usable,
    add_plugins,
    allow_plugins,
    seeds_option,
)
from embevo.cli.stopping import resumable, stoppable
from embevo.errors import EmbevoError
from embevo.experiment.limits import MAX_EXPERIMENTS, MAX_SEEDS

DEFAULT_SEEDS = 5


def _compared(config: Any, source: str) -> tuple[str, str]:
    """The labels the sweep's claims compare, refused before anything runs (naming the file)."""
    from embevo.experiment.comparison import compared_labels

    try:
        return compared_labels(config)
    except EmbevoError as error:
        raise EmbevoError(f"{source}: {error}") from None


def cmd_sweep(args: argparse.Namespace) -> int:
    from embevo.analysis.claims import DEFAULT_MARGIN
    from embevo.analysis.sweep_report import write_sweep_report
    from embevo.cli.set_runs import run_set
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import load_config, parse_value
    from embevo.experiment.preflight import check_out_path

    allow_plugins(args)
    if args.resume:
        if (
            args.config
            or args.grid
            or args.set
            or args.seeds is not None
            or args.margin is not None
            or args.margin_abs is not None
            or args.selection
            or args.out
        ):
            raise EmbevoError(
                "--resume takes the sweep from the folder's plan; give no CONFIG, --grid, --set, --seeds, --margin, --margin-abs, --selection or --out"
            )
        folder = Path(_usable(args.resume, "--resume"))
        plan = sets.load_plan(folder, "sweep")
        _say_if_done(args, folder, plan)
    else:
        if not args.config:
            raise EmbevoError("give a CONFIG.toml to sweep, or --resume DIR")
        grid = sets.parse_grid(args.grid)
        if args.margin is not None and args.margin_abs is not None:
            raise EmbevoError(
                "give --margin (a fraction) or --margin-abs (fitness units), not both"
            )
        if args.selection:
            args.set = [*args.set, f"validation.selection={args.selection}"]
        base = load_config(args.config, args.set)  # the errors `embevo run` gives
        raw = tomllib.loads(Path(args.config).read_text())
        folder = Path(args.out) if args.out else _default_folder(f"sweep-{base['name']}")
        check_out_path(folder)
        n = DEFAULT_SEEDS if args.seeds is None else args.seeds
        sets.check_experiments(math.prod(len(v) for v in grid.values()), n)
        cells = sets.sweep_cells(raw, str(args.config), args.set, grid, folder)
        plan = {
            "kind": "sweep",
            "source": str(args.config),
            "seeds": sets.seed_list(base["seed"], n),
            "margin": DEFAULT_MARGIN if args.margin is None else args.margin,
            "margin_abs": args.margin_abs,
            "grid": {key: [parse_value(t) for t in texts] for key, texts in grid.items()},
            "compared": list(_compared(base, args.config)),
            "cells": cells,
        }
        _estimate(args, sets.check_plan(folder, plan), "this sweep")
        sets.write_plan(folder, plan)
    resumable("sweep", folder)
    with stoppable("sweep", folder):
        run_set(folder, plan, jobs=args.jobs, backend=args.backend, quiet=args.quiet)
        sweep = write_sweep_report(folder, plan)
    if not args.quiet:
        _print_sweep(folder, sweep)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a config over a grid of changes, each cell over N seeds, and judge the claims",
        description="Run the full factorial grid of the --grid keys (a top-level key such as "
        "sensor_noise, or algorithms.LABEL.PARAM), each cell over N root seeds, in one folder; "
        "writes sweep.json and report.md (each claim across the grid).",
    )
    p.add_argument("config", nargs="?", help="the experiment's TOML config")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a key and its values (repeat for more keys)",
    )
    p.add_argument(
        "--seeds",
        type=seeds_option,
        help=f"root seeds per cell: the config's seed and the next ones (default {DEFAULT_SEEDS},"
        f" at most {MAX_SEEDS:,}; cells x seeds at most {MAX_EXPERIMENTS:,})",
    )
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key"
    )
    _add_claim_options(p, "the baseline's")
    p.add_argument("--out", help="the sweep's folder (default runs/sweep-<name>-<timestamp>)")
    p.add_argument("--resume", metavar="DIR", help="finish the unfinished sweep in DIR")
    _add_execution(p, all_cores=True)
    add_plugins(p)
    p.set_defaults(func=cmd_sweep)
