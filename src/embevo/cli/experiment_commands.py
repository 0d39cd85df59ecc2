"""Subcommands `run`, `validate`, `plot`, `export`, `report` and `reproduce`."""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
import time
from pathlib import Path

from embevo.cli.stopping import resumable, stoppable
from embevo.errors import EmbevoError
from embevo.experiment.limits import MAX_SEEDS, MAX_VALIDATION_TOP
from embevo.machine import usable_cpus
from embevo.text import plural

MAX_JOBS = 1024  # worker processes: each holds its own compiled simulator (~200 MB)


def _count(minimum: int, maximum: int | None = None):
    """An argparse type: an int in [`minimum`, `maximum`], else a clear usage error."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            shown = text if len(text) <= 40 else text[:30] + "..."
            raise argparse.ArgumentTypeError(f"expected an integer, got {shown!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"expected an integer <= {maximum}, got {value}")
        return value

    return parse


def _usable(folder: str, option: str = "DIR") -> str:
    """`folder` if the system can look it up, else a clear error (a name too long, ...).
    A module of the experiment's found there is named in a refusal (`embevo.plugins`)."""
    from embevo.plugins import look_near

    try:
        Path(folder).exists()
    except OSError as error:
        shown = folder if len(folder) <= 80 else folder[:60] + f"... ({len(folder)} characters)"
        raise EmbevoError(f"{option} {shown}: not a usable path ({error.strerror})") from None
    look_near(folder)
    return folder


def add_plugins(p: argparse.ArgumentParser) -> None:
    """`--plugins DIR`: a folder the config's own code (module:Class, module:function) may
    be imported from (docs/config.md, "Security")."""
    p.add_argument(
        "--plugins",
        action="append",
        default=[],
        metavar="DIR",
        help="import the config's own code (type = 'module:Class', fitness = 'module:function')"
        " from DIR too, as EMBEVO_PLUGINS does; never from the working folder unless named",
    )


def allow_plugins(args: argparse.Namespace) -> None:
    from embevo.plugins import allow

    allow(getattr(args, "plugins", []))


def _default_folder(name: str) -> Path:
    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


def _say(args: argparse.Namespace, text: str) -> None:
    if not getattr(args, "quiet", False) and sys.stderr.isatty():
        print(text, file=sys.stderr)


def _estimate(args: argparse.Namespace, seconds: float, what: str) -> None:
    """Print a plan's compute estimate when it exceeds an hour (unless --quiet)."""
    from embevo.experiment.preflight import estimate_note

    note = estimate_note(seconds, args.jobs, what)
    if note and not args.quiet:
        print(f"embevo {args.command}: {note}", file=sys.stderr)


def seeds_option(text: str) -> int:
    """An argparse type for --seeds (`embevo.experiment.sweep.seed_count`)."""
    from embevo.experiment.sweep import seed_count

    try:
        return seed_count(text)
    except EmbevoError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix("--seeds: ")) from None


def _reign_text(reign: dict | None) -> str:
    if reign is None:
        return "none"
    return (
        f"{plural(reign['slots'], 'slot')} from slot {reign['from_slot']}, "
        f"{plural(reign['reevaluations'], 're-evaluation')}"
    )


def _execute(store, args: argparse.Namespace) -> None:
    from embevo.cli.progress import Progress
    from embevo.experiment.runner import execute

    progress = Progress(store.config()["name"], len(store.runs()), quiet=args.quiet)
    try:
        with stoppable("run", store.folder):
            execute(store, jobs=args.jobs, backend=args.backend, progress=progress)
    finally:
        progress.close()


@contextlib.contextmanager
def _readable(store):
    """A damaged or foreign database is a clear error naming it, not a traceback."""
    import sqlite3

    try:
        yield
    except sqlite3.DatabaseError as error:
        raise EmbevoError(f"{store.path}: not a readable embevo database ({error})") from None


def cmd_run(args: argparse.Namespace) -> int:
    from embevo.experiment.config import load_config
    from embevo.experiment.creation import new_experiment
    from embevo.experiment.preflight import check_out_path, compute_seconds
    from embevo.experiment.store import Store

    allow_plugins(args)

    if args.resume:
        if args.config or args.set:
            raise EmbevoError(
                "--resume takes the config from the experiment's database; give no CONFIG or --set"
            )
        store = Store(_usable(args.resume, "--resume"), lock=True)
        resumable("run", store.folder)
        with _readable(store):
            runs = store.runs()
        if runs and all(run["finished"] for run in runs) and not args.quiet:
            print(f"nothing to resume: all {plural(len(runs), 'run')} of {args.resume} had ended")
    else:
        if not args.config:
            raise EmbevoError("give a CONFIG.toml to run, or --resume DIR")
        config = load_config(args.config, args.set)
        folder = Path(args.out) if args.out else _default_folder(config["name"])
        check_out_path(folder)
        _estimate(args, compute_seconds(config), "this run")
        # an interrupt says how to go on once the database exists (made whole or not at all)
        resumable("run", folder, when=(folder / "results.sqlite").is_file)
        store = new_experiment(folder, config)
    with store, _readable(store):
        _execute(store, args)
        if not args.quiet:
            from embevo.analysis.report import build_report

            config = store.config()
            robots = config["robots"]
            print(
                f"{plural(config['runs'] * len(config.algorithms), 'run')} done "
                f"({config['runs']} per algorithm"
                f"{f', {robots} robots each' if robots > 1 else ''}): {store.folder}"
            )
            for label, algo in build_report(store)["algorithms"].items():
                print(
                    f"  {label}: hall of fame {algo['hall_of_fame_size']}, "
                    f"longest reign {_reign_text(algo['longest_reign'])}"
                )
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from embevo.cli import elsewhere
    from embevo.experiment.store import Store
    from embevo.experiment.validate import validate_experiment

    allow_plugins(args)
    if elsewhere.wanted(args):  # a named validation, beside the paper's
        return elsewhere.cmd_validate_elsewhere(args)

    with Store(_usable(args.dir)) as store, _readable(store):
        runs = store.runs()
        ended = sum(1 for run in runs if run["finished"])
        if ended < len(runs):  # the hall of fame is made when the last run ends
            raise EmbevoError(
                f"{args.dir}: nothing to validate yet: {ended} of {len(runs)} runs have ended,"
                " and the hall of fame is made when the last one ends (go on with"
                f" `embevo run --resume {args.dir}`)"
            )
        counts = validate_experiment(store, top=args.top, progress=lambda t: _say(args, t))
        for label, n in counts.items():
            # The median of the entries validated now (the best n), not of every entry
            # some earlier, larger --top validated.
            now = set(store.hall_of_fame_ids(label, top=n)) if n else set()
            values = [v for entry_id, v in store.validation(label) if entry_id in now]
            median = f"{statistics.median(values):.2f}" if values else "-"
            beyond = (
                f" (--top {args.top:,} is more than its {plural(n, 'entry', 'entries')}: all"
                " validated)"
                if args.top and args.top > n
                else ""
            )
            if not args.quiet:
                print(
                    f"{label}: {plural(n, 'entry', 'entries')} validated, "
                    f"median validation fitness {median}{beyond}"
                )
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from embevo.analysis.plots import all_figures
    from embevo.experiment.store import Store

    allow_plugins(args)

    with Store(_usable(args.dir)) as store:
        paths = all_figures(
            store,
            Path(args.out or args.dir),
            on_skip=lambda name, why: print(f"skipped {name}: {why}"),
        )
        for path in paths:
            print(path)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from embevo.experiment.export import export, export_folder
    from embevo.experiment.store import Store
    from embevo.experiment.sweep import PLAN

    if (Path(_usable(args.dir)) / PLAN).exists():  # a reproduce or sweep: combined tables
        for path in export_folder(
            Path(args.dir), Path(args.out or Path(args.dir) / "export"), args.format
        ):
            print(path)
        return 0
    with Store(args.dir) as store, _readable(store):
        store.config()  # refuse a database that holds no experiment before writing anything
        for path in export(store, Path(args.out or Path(args.dir) / "export"), args.format):
            print(path)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from embevo.analysis.compare import write_comparison
    from embevo.analysis.plots import all_figures
    from embevo.experiment.store import Store
    from embevo.experiment.sweep import PLAN
    from embevo.experiment.validate import validate_experiment, validation_is_current

    allow_plugins(args)

    if (Path(_usable(args.dir)) / PLAN).exists():
        return _report_set(args)
    with Store(args.dir) as store:
        if not validation_is_current(store):  # never validated, or of another hall of fame
            meta = store.get_meta("validation")
            top = meta.get("top") if isinstance(meta, dict) else None
            validate_experiment(store, top=top, progress=lambda t: _say(args, t))
        figures = all_figures(store, store.folder)
        report = write_comparison(store, store.folder, figures)
    if args.quiet:
        return 0
    partial = (
        f" (partial: {report['runs_finished']} of {report['runs_total']} runs ended)"
        if report["partial"]
        else ""
    )
    print(f"report: {Path(args.dir) / 'report.md'}{partial}")
    for label, algo in report["algorithms"].items():
        median = algo["validation"]["median"]
        shown = "-" if median is None else f"{median:.2f}"
        print(f"  {label}: hall of fame {algo['hall_of_fame_size']}, validation median {shown}")
    return 0


def _report_set(args: argparse.Namespace) -> int:
    """`embevo report` on a reproduce or sweep folder: its own report, from what has finished."""
    import json

    from embevo.analysis.summary import summarise
    from embevo.experiment import sweep as sets

    folder = Path(args.dir)
    plan = sets.load_plan(folder)
    if plan["kind"] == "sweep":
        from embevo.analysis.sweep_report import write_sweep_report

        sweep = write_sweep_report(folder, plan)
        if not args.quiet:
            _print_sweep(folder, sweep)
        return 0
    from embevo.analysis.report import write_reproduce_report

    old = folder / "report.json"
    wall = json.loads(old.read_text()).get("wall_seconds") if old.exists() else None
    summaries = dict(sets.finished_summaries(folder, plan, summarise)).get(0, [])
    sequential = None
    if "auto" in plan and summaries:  # the looks again, from the seeds that have finished
        previous = json.loads(old.read_text()).get("sequential") if old.exists() else None
        seconds = (previous or {}).get("seconds", wall or 0.0)
        sequential = _next_look(plan, summaries, seconds)[0]
    report = write_reproduce_report(
        folder, plan, summaries, wall_seconds=wall, sequential=sequential
    )
    if not args.quiet:
        _print_verdicts(folder, report)
    return 0


# A verdict over fewer root seeds rests on too little: the claims' 95% percentile bootstrap
# over seeds has few distinct resamples (10 for 3 seeds, 35 for 4, 126 for 5), and with 3
# seeds or fewer its bounds are the seeds' own extreme values.
MIN_VERDICT_SEEDS = 5


def few_seeds(n: int) -> str:
    """The mark of a verdict from fewer than MIN_VERDICT_SEEDS seeds ('' from enough)."""
    if n >= MIN_VERDICT_SEEDS:
        return ""
    return f" (from {plural(n, 'seed')}: a verdict needs at least {MIN_VERDICT_SEEDS})"


def _print_verdicts(folder: Path, report: dict) -> None:
    hall = report["claims"]["larger_hall_of_fame"]
    loss = report["claims"]["no_validation_loss"]
    partial = " (partial)" if report.get("partial") else ""
    few = few_seeds(len(report["seeds"]))
    print(f"report: {folder / 'report.md'}{partial}, {plural(len(report['seeds']), 'seed')}")
    print(
        f"  larger_hall_of_fame: {hall['verdict']}{few}, mean ratio {hall['ratio_mean']:.2f} "
        f"[{hall['ci95'][0]:.2f}, {hall['ci95'][1]:.2f}], holds in {hall['holds_in']} of {hall['of']}"
    )
    if loss["effect"] is not None:
        print(
            f"  no_validation_loss: {loss['verdict']}{few}, effect {loss['effect']:.2f} "
            f"[{loss['ci95'][0]:.2f}, {loss['ci95'][1]:.2f}], margin {loss['margin']:.2f}, "
            f"holds in {loss['holds_in']} of {loss['of']}"
        )


def _print_sweep(folder: Path, sweep: dict) -> None:
    partial = " (partial)" if sweep.get("partial") else ""
    print(f"sweep: {folder / 'sweep.json'}, report {folder / 'report.md'}{partial}")
    for cell in sweep["cells"]:
        params = ", ".join(f"{k}={v}" for k, v in cell["params"].items())
        few = few_seeds(len(cell.get("seeds") or sweep["seeds"]))  # a cell judged on all seeds
        verdicts = ", ".join(f"{name} {c['verdict']}{few}" for name, c in cell["claims"].items())
        print(f"  {params}: {verdicts}")


QUICK_SEEDS = 3
DEFAULT_SEEDS = 10
MAX_AUTO_SEEDS = 60


def cmd_reproduce(args: argparse.Namespace) -> int:
    from embevo.analysis.claims import DEFAULT_MARGIN
    from embevo.experiment import sweep as sets
    from embevo.experiment.config import paper_config
    from embevo.experiment.preflight import check_out_path

    start = time.perf_counter()
    given_jobs = args.jobs
    if args.resume:
        given = (args.out, args.quick, args.seeds, args.margin, args.margin_abs, args.selection)
        if any(g is not None and g is not False for g in given) or args.max_seeds is not None:
            raise EmbevoError(
                "--resume takes the protocol from the folder's plan; give no --out, --quick, "
                "--seeds, --max-seeds, --margin, --margin-abs or --selection"
            )
        folder = Path(_usable(args.resume, "--resume"))
        plan = sets.load_plan(folder, "reproduce")
        args.jobs = jobs_for_work(given_jobs, plan)
        _say_if_done(args, folder, plan)
    else:
        if args.margin is not None and args.margin_abs is not None:
            raise EmbevoError(
                "give --margin (a fraction) or --margin-abs (fitness units), not both"
            )
        if args.max_seeds is not None and args.seeds != "auto":
            raise EmbevoError("--max-seeds goes with --seeds auto")
        validation = {"selection": args.selection} if args.selection else {}
        if args.quick:
            config = paper_config(
                name="paper-quick", runs=3, slots=60, validation={"top": 50, **validation}
            )
        else:
            config = paper_config(validation=validation) if validation else paper_config()
        auto = args.seeds == "auto"
        default = QUICK_SEEDS if args.quick else DEFAULT_SEEDS
        n = default if args.seeds is None or auto else args.seeds
        cap = args.max_seeds if args.max_seeds is not None else MAX_AUTO_SEEDS
        folder = Path(args.out) if args.out else _default_folder(config["name"])
        check_out_path(folder)
        plan = {
            "kind": "reproduce",
            "seeds": sets.seed_list(config["seed"], min(n, cap) if auto else n),
            "margin": DEFAULT_MARGIN if args.margin is None else args.margin,
            "margin_abs": args.margin_abs,
            "grid": {},
            "cells": [{"params": {}, "folder": "", "config": config.to_dict()}],
        }
        if auto:
            plan["auto"] = {"batch": min(n, cap), "max_seeds": cap}
        args.jobs = jobs_for_work(given_jobs, plan)
        _estimate(args, sets.check_plan(folder, plan), "this reproduce")
        sets.write_plan(folder, plan)
    # The workers start as soon as the plan is known, while this process imports the rest.
    pool = None
    if args.jobs > 1:
        unfinished = sum(not sets.has_summary(t) for t in sets.tasks_of(folder, plan))
        if sets.runs_in_pool(unfinished, args.jobs, args.backend):
            pool = sets.start_pool(args.jobs)
    from embevo.analysis.report import SeedDrafts, write_reproduce_report
    from embevo.analysis.summary import summarise
    from embevo.cli.set_runs import run_set

    if args.jobs > 1:  # the workers compute; meanwhile this process loads what the report needs
        import threading

        threading.Thread(target=_load_report_modules, daemon=True).start()
    # Each seed's own figures are drawn here as the seed ends, while the workers run the
    # others: the end draws only what needs every seed.
    drafts = SeedDrafts(folder, plan)
    sequential = None
    resumable("reproduce", folder)
    with stoppable("reproduce", folder):
        while True:
            run_set(
                folder,
                plan,
                jobs=args.jobs,
                backend=args.backend,
                quiet=args.quiet,
                on_ended=lambda task: drafts.seed_ended(task.seed),
                pool=pool,
            )
            pool = None  # run_set shut it down: a further look starts its own
            summaries = dict(sets.finished_summaries(folder, plan, summarise))[0]
            if "auto" not in plan:
                break
            sequential, more = _next_look(plan, summaries, time.perf_counter() - start)
            if not more:
                break
            plan["seeds"] = sets.seed_list(plan["seeds"][0], more)
            sets.write_json(folder / sets.PLAN, plan)
            args.jobs = jobs_for_work(given_jobs, plan)
            _say(args, f"undecided at {len(summaries)} seeds: going on to {more}")
        report = write_reproduce_report(
            folder, plan, summaries, started=start, sequential=sequential, drafts=drafts
        )
    if not args.quiet:
        _print_verdicts(folder, report)
        if sequential is not None:
            print(
                f"  seeds auto: {sequential['seeds_used']} seeds, stopped because "
                f"{sequential['stopped']}; {sequential['seconds']:.0f} s"
            )
        print(f"  wall time {report['wall_seconds']:.1f} s")
    return 0


def _next_look(plan: dict, summaries: list, seconds: float) -> tuple[dict, int]:
    """The sequential design of `--seeds auto` at its latest look: (what report.json records
    in `sequential`, how many seeds to run next; 0 to stop). Every look judges the two
    claims at its alpha-spending level; it stops when neither is inconclusive or at the cap."""
    from embevo.analysis.claims import spending_levels
    from embevo.analysis.report import apply_level, judge_plan

    auto = plan["auto"]
    batch, cap = auto["batch"], auto["max_seeds"]
    looks_at = list(range(batch, len(summaries) + 1, batch))
    if looks_at[-1] != len(summaries):
        looks_at.append(len(summaries))
    levels = spending_levels(looks_at, cap)
    looks = []
    for n, level in zip(looks_at, levels, strict=True):
        claims = judge_plan(plan, summaries[:n])
        apply_level(claims, level)
        looks.append(
            {"seeds": n, "level": level, "verdicts": {k: c["verdict"] for k, c in claims.items()}}
        )
    decided = all(v != "inconclusive" for v in looks[-1]["verdicts"].values())
    at_cap = len(summaries) >= cap
    stopped = (
        "every verdict is decided" if decided else (f"the cap of {cap} seeds" if at_cap else "")
    )
    record = {
        "batch": batch,
        "max_seeds": cap,
        "seeds_used": len(summaries),
        "stopped": stopped or "not yet",
        "looks": looks,
        "seconds": seconds,
        "method": (
            "Each look judges both claims at its own confidence level, O'Brien-Fleming-type "
            "alpha spending (Lan-DeMets) over the looks up to the cap: the levels' alphas add "
            "up to at most 5%, so the chance of any wrong verdict over the looks stays at most "
            "5% per claim."
        ),
    }
    more = 0 if stopped else min(len(summaries) + batch, cap)
    return record, more


def _say_if_done(args: argparse.Namespace, folder: Path, plan: dict) -> None:
    """--resume of a set whose every experiment has ended: say so (its report is rebuilt)."""
    from embevo.experiment import sweep as sets

    if not args.quiet and all(
        (Path(t.folder) / sets.SUMMARY).exists() for t in sets.tasks_of(folder, plan)
    ):
        print(f"nothing to resume: every experiment of {folder} had ended; its report follows")


def _load_report_modules() -> None:
    import scipy.special  # noqa: F401  (the report's statistics: embevo.analysis.light_stats)

    import embevo.analysis.claim_figures  # noqa: F401  (matplotlib)
    import embevo.analysis.plots  # noqa: F401


def _fraction(text: str) -> float:
    """An argparse type: a number in [0, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {value}")
    return value


def _seeds(text: str) -> int | str:
    """An argparse type for reproduce's --seeds: a count (`seeds_option`'s bounds), or `auto`."""
    return "auto" if text.strip() == "auto" else seeds_option(text)


def _selection(text: str) -> str:
    """An argparse type: RULE[,RULE...] (embevo.experiment.selection_rules)."""
    from embevo.experiment.selection_rules import parse_selection

    try:
        return ",".join(parse_selection(text, where="--selection"))
    except EmbevoError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix("--selection: ")) from None


def _number(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def _add_claim_options(p: argparse.ArgumentParser, baseline: str) -> None:
    """--margin, --margin-abs and --selection of reproduce and sweep."""
    p.add_argument(
        "--margin",
        type=_fraction,
        help="non-inferiority margin of no_validation_loss, a fraction of "
        f"{baseline} pooled median validation fitness (default 0.1)",
    )
    p.add_argument(
        "--margin-abs",
        type=_number,
        metavar="UNITS",
        help="the non-inferiority margin in fitness units instead of --margin",
    )
    p.add_argument(
        "--selection",
        type=_selection,
        metavar="RULE[,RULE...]",
        help="the selection rules of no_validation_loss, the first the headline: paper, "
        "fraction[:F], all, final, best-per-run (default all five, paper first)",
    )


# A worker's start-up (spawn, imports, the kernels' loading) in CPU seconds: `embevo
# reproduce --seeds 1 --jobs 2` cost 1.1 s of CPU more than --jobs 1 in its two workers'.
WORKER_START_SECONDS = 1.0


def jobs_for_work(given: int | None, plan: dict) -> int:
    """--jobs as given; by default every core when the plan's compute (its runs' estimate,
    `preflight.compute_seconds`) is at least a worker's start-up per worker, else 1: one
    process, no pool (`--quick`'s three seeds are about 0.05 s of runs, a tenth of what
    each worker costs to start). The results are the same whatever the choice."""
    from embevo.experiment.config import ExperimentConfig
    from embevo.experiment.preflight import compute_seconds

    if given is not None:
        return given
    jobs = min(usable_cpus(), MAX_JOBS)
    work = len(plan["seeds"]) * sum(
        compute_seconds(ExperimentConfig(cell["config"])) for cell in plan["cells"]
    )
    return jobs if work >= jobs * WORKER_START_SECONDS else 1


def _add_execution(
    p: argparse.ArgumentParser, *, all_cores: bool = False, by_work: bool = False
) -> None:
    """--jobs, --backend, --quiet; `by_work`: --jobs defaults to None, resolved by
    `jobs_for_work` once the plan is known."""
    default = usable_cpus() if all_cores else 1
    shown = "every core this process may use" if all_cores else "1"
    if by_work:
        shown += " when the work pays for the workers' start-up, else 1"
    p.add_argument(
        "--jobs",
        type=_count(1, MAX_JOBS),
        default=None if by_work else min(default, MAX_JOBS),
        help=f"processes (or Ray CPUs) to use (default {shown}, at most {MAX_JOBS})",
    )
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help="run the experiment a config describes")
    p.add_argument("config", nargs="?", help="the experiment's TOML config")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key"
    )
    p.add_argument("--out", help="the experiment's folder (default runs/<name>-<timestamp>)")
    p.add_argument(
        "--resume", metavar="DIR", help="continue the unfinished runs of the experiment in DIR"
    )
    _add_execution(p)
    add_plugins(p)
    p.set_defaults(func=cmd_run)

    p = subparsers.add_parser(
        "validate", help="validate hall-of-fame entries from the reference poses"
    )
    p.add_argument("dir")
    p.add_argument(
        "--top",
        type=_count(0, MAX_VALIDATION_TOP),
        help=f"validate the best K entries of each algorithm (0: all; at most {MAX_VALIDATION_TOP:,})",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    add_plugins(p)
    from embevo.cli.elsewhere import add_arguments

    add_arguments(p)
    p.set_defaults(func=cmd_validate)

    p = subparsers.add_parser("plot", help="draw the paper's figures of an experiment")
    p.add_argument("dir")
    p.add_argument("--out", help="folder for the PNG files (default: the experiment's folder)")
    add_plugins(p)
    p.set_defaults(func=cmd_plot)

    p = subparsers.add_parser(
        "export", help="export the tables of an experiment, reproduce or sweep to CSV or Parquet"
    )
    p.add_argument("dir")
    p.add_argument("--format", choices=("csv", "parquet"), default="csv")
    p.add_argument("--out", help="folder for the tables (default: DIR/export)")
    p.set_defaults(func=cmd_export)

    p = subparsers.add_parser(
        "report",
        help="validate (if not yet), plot and compare the algorithms of DIR",
        description="Validate (if not yet), plot and compare the algorithms of an experiment; "
        "on a reproduce or sweep folder, write its own report from the seeds that have finished.",
    )
    p.add_argument("dir", help="an experiment, reproduce or sweep folder")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    add_plugins(p)
    p.set_defaults(func=cmd_report)

    p = subparsers.add_parser("reproduce", help="reproduce the paper end to end, with a report")
    p.add_argument("--out", help="the report's folder (default runs/paper-<timestamp>)")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a reduced protocol for smoke tests (3 runs x 60 slots, {QUICK_SEEDS} seeds)",
    )
    p.add_argument(
        "--seeds",
        type=_seeds,
        help=f"root seeds to run: 2009, 2010, ... (default {DEFAULT_SEEDS}, with --quick "
        f"{QUICK_SEEDS}; at most {MAX_SEEDS:,}); `auto`: batches of that many until every verdict is "
        "decided",
    )
    p.add_argument(
        "--max-seeds",
        type=seeds_option,
        help=f"with --seeds auto, the most seeds to run (default {MAX_AUTO_SEEDS})",
    )
    _add_claim_options(p, "online's")
    p.add_argument(
        "--resume", metavar="DIR", help="finish the unfinished reproduce in DIR, then report"
    )
    _add_execution(p, all_cores=True, by_work=True)
    p.set_defaults(func=cmd_reproduce)
