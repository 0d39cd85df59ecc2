"""Simulator subcommands: ``embevo arenas``, ``embevo show ARENA --out FILE.png``, ``embevo bench``.

Heavy imports (matplotlib, numba) happen inside the commands, so that ``embevo --help`` stays
quick.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from embevo.errors import EmbevoError


def _cmd_arenas(args: argparse.Namespace) -> int:
    from embevo.sim import list_arenas, load_arena
    from embevo.sim.tasks import TASKS

    names = list_arenas()
    made_for = {}  # arena -> the built-in tasks whose arena it is
    for task in TASKS.values():
        made_for.setdefault(task.arena, []).append(task.name)
    if args.json:
        rows = []
        for name in names:
            arena = load_arena(name)
            rows.append(
                {
                    "name": name, "walls": arena.n_walls, "poses": arena.pose_names,
                    "items": int(arena.items.shape[0]), "lights": int(arena.lights.shape[0]),
                    "tasks": made_for.get(name, []),
                }
            )  # fmt: skip
        print(json.dumps(rows))
        return 0
    print(
        f"{'arena':<12} {'size (m)':<11} {'walls':>5} {'discs':>5} {'items':>5} {'lights':>6}"
        f"  {'task':<10}  poses  description"
    )
    for name in names:
        arena = load_arena(name)
        xmin, ymin, xmax, ymax = arena.bounds
        size = f"{xmax - xmin:g} x {ymax - ymin:g}"
        print(
            f"{name:<12} {size:<11} {arena.n_walls:>5} {arena.obstacles.shape[0]:>5}"
            f" {arena.items.shape[0]:>5} {arena.lights.shape[0]:>6}"
            f"  {','.join(made_for.get(name, [])) or '-':<10}"
            f"  {','.join(arena.pose_names):<5}  {arena.description}"
        )
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from embevo.experiment.preflight import check_out_path
    from embevo.sim import get_robot, load_arena
    from embevo.sim.render import save_picture

    arena = load_arena(args.arena)
    robot = get_robot(args.robot)
    if not str(args.out).lower().endswith(".png"):
        raise EmbevoError(f"--out {args.out}: expected a .png file name")
    check_out_path(args.out)
    if Path(args.out).is_dir():
        raise EmbevoError(f"--out {args.out}: is a folder, expected a .png file name")
    robots = arena.poses if args.rays else None
    try:
        path = save_picture(args.out, arena, robots=robots, rays=args.rays, robot=robot)
    except OSError as error:
        raise EmbevoError(
            f"--out {args.out}: cannot write the picture ({error.strerror})"
        ) from None
    print(
        f"wrote {path} ({arena.name}: {arena.n_walls} walls, poses {', '.join(arena.pose_names)})"
    )
    return 0


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        sizes = []
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"expected robot counts like 1,100,1024, got {text!r}")
    return sizes


def _cmd_bench(args: argparse.Namespace) -> int:
    from embevo.sim.arena import DEFAULT_ARENA
    from embevo.sim.bench import (
        DEFAULT_SIZES,
        SWARM_ARENA,
        SWARM_SIZES,
        cold_compile,
        profile,
        run_bench,
        scaling,
    )
    from embevo.sim.tasks import get_task

    task = get_task(args.task) if args.task else None
    if args.items is not None and args.items < 0:
        raise EmbevoError(f"--items: expected a count >= 0, got {args.items}")
    world = {"task": args.task, "items": args.items}
    if args.swarm:
        sizes = args.sizes or list(SWARM_SIZES)
        result = run_bench(
            sizes=sizes, min_time=args.min_time, repeats=args.repeats,
            arena=args.arena or SWARM_ARENA, shared=True, **world,
        )  # fmt: skip
    else:
        sizes = args.sizes or list(DEFAULT_SIZES)
        arena = args.arena or (task.arena if task is not None else DEFAULT_ARENA)
        result = run_bench(
            sizes=sizes, min_time=args.min_time, repeats=args.repeats, arena=arena, **world
        )
    if args.cold_compile:
        result["conditions"].update(cold_compile())
    if args.profile:
        result["profile_ns_per_robot_step"] = profile(repeats=args.repeats)
    if args.scaling:
        result["scaling_ns_per_robot_step"] = scaling(min_time=args.min_time)
    if args.controllers:
        from embevo.sim.controller_bench import controller_costs

        result["controllers"] = controller_costs(min_time=args.min_time, repeats=args.repeats)
    if args.json:
        print(json.dumps(result))
        return 0
    cond = result["conditions"]
    where = (
        f"all robots of a size sharing '{cond['arena']}'"
        if cond["shared"]
        else f"each robot in its own copy of '{cond['arena']}'"
    )
    objects = f", {cond['items']} items" if cond["items"] else ""
    objects += f", {cond['lights']} lights" if cond["lights"] else ""
    print(
        f"embevo bench: task {cond['task']}, {cond['robot']} robot ({cond['sensors']} sensors),"
        f" {where} ({cond['walls']} walls, {cond['walls_per_grid_cell']} per grid cell"
        f"{objects}), {cond['steps_per_slot']} steps per slot"
    )
    print(
        f"threads {cond['threads']}, CPUs {cond['cpu_count']}, numba {cond['numba']};"
        f" first call {cond['first_call_s']} s ({'cached kernels' if cond['from_cache'] else 'compiled'})"
        + (
            f"; cold compile {cond['cold_compile_s']} s ({cond['cold_compile_cpu_s']} s CPU)"
            if "cold_compile_s" in cond
            else ""
        )
        + f"; load average {cond['load_average_1min']}"
    )
    ns, vs = result["ns_per_robot_step"], result.get("vs_floor")
    print(
        f"{'robots':>7} {'slot path':>31} {'step path':>31}   (robot-steps/s, ns per robot-step"
        + (", x the floor)" if vs else ")")
    )
    for n in sizes:
        slot, step = f"slot.{n}", f"step.{n}"
        times = (f"{vs[slot]:>4.1f}x", f"{vs[step]:>4.1f}x") if vs else ("", "")
        print(
            f"{n:>7} {result[slot]:>14,} {ns[slot]:>7.0f} ns {times[0]:>5}"
            f" {result[step]:>14,} {ns[step]:>7.0f} ns {times[1]:>5}"
        )
    if vs:
        floor = result["floor_ns_per_robot_step"]
        print(
            f"floor: {floor['scalar']:.0f} ns per robot-step (the work a step cannot do"
            f" without, alone, one thread, at {floor['walls_per_step']} walls a step; docs/sim.md)"
        )
    if args.profile:
        parts = result["profile_ns_per_robot_step"]
        print(
            "where a step goes (CPU ns per robot-step, 256 robots, one thread): "
            + ", ".join(f"{key} {value:g}" for key, value in parts.items())
        )
    if args.scaling:
        print("ns per robot-step:", json.dumps(result["scaling_ns_per_robot_step"]))
    if args.controllers:
        costs = dict(result["controllers"])
        cond = costs.pop("conditions")
        print(
            f"controllers (CPU ns, {cond['robots']} robots, one thread, median of"
            f" {cond['repeats']} interleaved repeats; load average"
            f" {cond['load_average_before'][0]} -> {cond['load_average_after'][0]}):"
        )
        print(
            f"{'controller':>14} {'genes':>6} {'slot/robot-step':>16} {'controller part':>16}"
            f" {'per weight':>11} {'vs perceptron':>14}"
        )
        for name, row in costs.items():
            print(
                f"{name:>14} {row['genes']:>6} {row['slot_ns_per_robot_step']:>16,}"
                f" {row['controller_ns_per_robot_step']:>16,} {row['controller_ns_per_weight']:>11}"
                f" {row['per_weight_vs_perceptron']:>14}"
            )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``arenas``, ``show`` and ``bench`` subcommands."""
    arenas = subparsers.add_parser("arenas", help="list the shipped arenas")
    arenas.add_argument("--json", action="store_true", help="print a JSON list")
    arenas.set_defaults(func=_cmd_arenas)

    show = subparsers.add_parser("show", help="draw an arena with its start poses to a PNG")
    show.add_argument("arena", help="a shipped arena name or a .toml/.txt arena file")
    show.add_argument("--out", required=True, metavar="FILE.png", help="the picture to write")
    show.add_argument("--robot", default="paper-sim", help="robot preset for --rays (paper-sim)")
    show.add_argument(
        "--rays", action="store_true", help="also draw a robot with its sensor rays at each pose"
    )
    show.set_defaults(func=_cmd_show)

    bench = subparsers.add_parser(
        "bench", help="robot-steps per second of the simulator (slot and step paths)"
    )
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument(
        "--sizes", type=_sizes, default=None, metavar="N,N,...",
        help="robot counts to measure (default 1,100,1024; with --swarm 10,50)",
    )  # fmt: skip
    bench.add_argument(
        "--min-time", type=float, default=0.5, metavar="S",
        help="seconds per measurement, at least (default 0.5)",
    )  # fmt: skip
    bench.add_argument(
        "--repeats", type=int, default=3, help="measurements per figure; the best counts"
    )
    bench.add_argument(
        "--cold-compile", action="store_true",
        help="also time the first call with an empty numba cache (a fresh process)",
    )  # fmt: skip
    bench.add_argument(
        "--scaling", action="store_true", help="also time steps as robots and walls grow"
    )
    bench.add_argument(
        "--controllers",
        action="store_true",
        help="also time the slot path with each controller (perceptron, mlp, elman)",
    )
    bench.add_argument(
        "--profile", action="store_true",
        help="also time the parts of a step: controller, collision, rays, fitness",
    )  # fmt: skip
    bench.add_argument(
        "--swarm", action="store_true",
        help="robots sharing one arena (the 8 m 'field'), seeing and bumping into each other",
    )  # fmt: skip
    bench.add_argument(
        "--arena", metavar="NAME",
        help="a shipped arena name or an arena file (default maze, the task's, or with --swarm"
        " the field: copies of it side by side for large swarms)",
    )  # fmt: skip
    bench.add_argument(
        "--task", metavar="NAME",
        help="the task the robots are scored on (default avoid), with its robot",
    )  # fmt: skip
    bench.add_argument(
        "--items", type=int, metavar="N", default=None,
        help="lay N energy items at random in the arena instead of its own (--swarm: N per"
        " copy of the field)",
    )  # fmt: skip
    bench.set_defaults(func=_cmd_bench)
