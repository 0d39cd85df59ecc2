"""Where `embevo reproduce`'s CPU time goes: the shares of imports, kernels, core, database,
figures and statistics.

Each repeat runs `embevo reproduce --jobs 1` (every seed in one process, one numba thread,
so that the process's CPU is one thread's) in a fresh interpreter, after one warm-up run
that fills the kernel cache. A sampling thread of that interpreter reads, every
`--interval` ms, the main thread's CPU clock and its Python stack, and charges the CPU time
since the last sample to the stack's category, the first that applies (every thread
likewise, each with its own CPU clock):

- imports: an import is running (`importlib._bootstrap` on the stack);
- kernel loading: numba's own Python code (typing the first call, loading the cached
  machine code);
- kernels: the numba code (the innermost frame is a world's entry into its kernels,
  `BatchWorld._call` or `_run_ranges`, or code of `sim/kernels.py`);
- statistics: the claims and their resampling (`analysis/claims.py`, `analysis/selection.py`);
- figures: matplotlib, or embevo's figure modules (`plots`, `learning_curves`,
  `claim_figures`, `sim/render`);
- database: the innermost frame is in `experiment/store.py` or on a line that calls SQLite
  (`execute`, `executemany`, `fetch...`, `commit`);
- core: the rest of `embevo/core/` and `embevo/experiment/` (the algorithms, the loop over
  slots, validation's Python side);
- other: the rest (the CLI, JSON, the interpreter's own modules).

The sampler's own CPU is the measurement's and is left out of the shares; what it did not
see (the interpreter's start before it, its exit) is `unsampled`: the process's CPU
(getrusage) minus the rest. Prints per category the median CPU seconds and share of the
reproduce's own CPU (the process's minus the sampler's) over the repeats, the median wall
and CPU, the load average and the core count; `--jobs 2` costs more CPU than `--jobs 1` by
each worker's start-up (benchmarks/reproduce_time.py).

Then the wall-clock view (unless --no-wall): the same reproduce with its default --jobs
(every core), run as many times right after, its median wall and CPU, the cores it kept
busy (CPU / wall) and its wall over the kernels' CPU above (what the user waits for, in
units of the work that has to be done: the machine's speed cancels out).
Usage: python benchmarks/reproduce_profile.py [--repeats 3] [--quick] [--seeds N] [--top N]
       [--no-wall]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

CATEGORIES = (
    "imports",
    "kernel loading",
    "kernels",
    "core",
    "database",
    "figures",
    "statistics",
    "other",
)
FIGURES = ("/analysis/plots.py", "/analysis/learning_curves.py", "/analysis/claim_figures.py")
SQL = (".execute(", ".executemany(", ".executescript(", ".fetch", ".commit(")


def category(frame) -> str:
    """The category of the CPU time spent at a stack whose innermost frame is `frame`."""
    import linecache

    files = []
    f = frame
    while f is not None:
        files.append(f.f_code.co_filename)
        f = f.f_back
    if any("importlib._bootstrap" in name for name in files):
        return "imports"
    leaf = frame.f_code
    if "/numba/" in leaf.co_filename:
        return "kernel loading"
    if (
        leaf.co_filename.endswith("/sim/world.py") and leaf.co_name in ("_call", "_run_ranges")
    ) or (leaf.co_filename.endswith("/sim/kernels.py")):
        return "kernels"
    if any(n.endswith(("/analysis/claims.py", "/analysis/selection.py")) for n in files):
        return "statistics"
    if any(
        "/matplotlib/" in n or n.endswith(FIGURES) or n.endswith("/sim/render.py") for n in files
    ):
        return "figures"
    line = linecache.getline(leaf.co_filename, frame.f_lineno or 0)  # None mid-call
    if leaf.co_filename.endswith("/experiment/store.py") or any(s in line for s in SQL):
        return "database"
    if any("/embevo/core/" in n or "/embevo/experiment/" in n for n in files):
        return "core"
    return "other"


def place(frame) -> str:
    """The innermost embevo function of a stack (`module:function`), else its innermost."""
    f = frame
    while f is not None:
        name = f.f_code.co_filename
        if "/embevo/" in name and "/site-packages/" not in name:
            module = name.rsplit("/embevo/", 1)[1].removesuffix(".py").replace("/", ".")
            return f"{module}:{f.f_code.co_name}"
        f = f.f_back
    return f"{frame.f_code.co_filename.rsplit('/', 1)[-1]}:{frame.f_code.co_name}"


def child(interval: float, argv: list[str], out: str) -> None:
    """Run `embevo` with `argv` in this process under the sampler; write the totals to `out`."""
    import resource
    import threading
    import time

    main_id = threading.get_ident()
    totals = dict.fromkeys(CATEGORIES, 0.0)
    places: dict[str, float] = {}  # "category | innermost embevo function": CPU seconds
    sampler_cpu = [0.0]
    stop = threading.Event()

    def sample() -> None:
        # every thread but this one (the report's resampling runs in a thread of its own),
        # each charged its own CPU clock's time since its last sample
        me = threading.get_ident()
        clocks = {main_id: time.pthread_getcpuclockid(main_id)}
        last = {main_id: time.clock_gettime(clocks[main_id])}
        while not stop.wait(interval):
            for ident, frame in sys._current_frames().items():
                if ident == me:
                    continue
                try:
                    if ident not in clocks:
                        clocks[ident] = time.pthread_getcpuclockid(ident)
                        last[ident] = 0.0  # a new thread: all its CPU so far
                    now = time.clock_gettime(clocks[ident])
                except OSError:  # the thread ended meanwhile
                    continue
                try:
                    name, where = category(frame), place(frame)
                except AttributeError:  # a frame torn down mid-walk (a race of 3.11's frames)
                    continue  # its time goes to the next sample of that thread
                totals[name] += now - last[ident]
                key = f"{name} | {where}"
                places[key] = places.get(key, 0.0) + now - last[ident]
                last[ident] = now
        sampler_cpu[0] = time.thread_time()

    sampler = threading.Thread(target=sample, daemon=True)
    wall = time.perf_counter()
    sampler.start()
    from embevo.cli.main import main

    code = main(argv)
    stop.set()
    sampler.join()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    cpu = usage.ru_utime + usage.ru_stime
    totals["sampler"] = sampler_cpu[0]
    result = {"code": code, "wall": time.perf_counter() - wall, "cpu": cpu, "totals": totals}
    result["places"] = places
    with open(out, "w") as f:
        json.dump(result, f)


def once(extra: list[str], interval: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["reproduce", "--quiet", "--jobs", "1", "--out", os.path.join(tmp, "r"), *extra]
        out = os.path.join(tmp, "profile.json")
        env = dict(os.environ, NUMBA_NUM_THREADS="1")
        command = [sys.executable, __file__, "--child", out, "--interval", str(interval), "--"]
        subprocess.run([*command, *argv], check=True, env=env)
        with open(out) as f:
            result = json.load(f)
    if result["code"] != 0:
        raise SystemExit(f"embevo reproduce exited with {result['code']}")
    result["totals"]["unsampled"] = result["cpu"] - sum(result["totals"].values())
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="profile `reproduce --quick`")
    parser.add_argument("--seeds", type=int, help="reproduce's --seeds (default its own)")
    parser.add_argument("--interval", type=float, default=2.0, help="ms between samples")
    parser.add_argument("--top", type=int, default=0, help="also list the N costliest places")
    parser.add_argument("--no-wall", action="store_true", help="skip the wall-clock view")
    parser.add_argument("--child", metavar="OUT", help=argparse.SUPPRESS)
    parser.add_argument("argv", nargs="*", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.interval / 1000, args.argv, args.child)
        return
    extra = (["--quick"] if args.quick else []) + (
        ["--seeds", str(args.seeds)] if args.seeds else []
    )
    print(
        f"cores {len(os.sched_getaffinity(0))}; reproduce {' '.join(extra) or '(10 seeds)'} --jobs 1"
    )
    once(extra, args.interval)  # warm-up: the kernel cache
    load = os.getloadavg()[0]
    runs = [once(extra, args.interval) for _ in range(args.repeats)]
    cpu = statistics.median(r["cpu"] for r in runs)
    wall = statistics.median(r["wall"] for r in runs)
    print(
        f"wall median {wall:.2f} s, CPU median {cpu:.2f} s, load {load:.1f} -> {os.getloadavg()[0]:.1f}"
    )
    # shares of the reproduce's own CPU: the sampler's is the measurement's, not the reproduce's
    for name in (*CATEGORIES, "unsampled"):
        seconds = statistics.median(r["totals"][name] for r in runs)
        share = statistics.median(
            100 * r["totals"][name] / (r["cpu"] - r["totals"]["sampler"]) for r in runs
        )
        print(f"  {name:<14} {seconds:6.2f} s CPU  {share:5.1f}%")
    sampler = statistics.median(r["totals"]["sampler"] for r in runs)
    print(f"  (the sampler's own CPU, {sampler:.2f} s, is left out of the shares)")
    if args.top:
        print(f"the {args.top} places that cost the most (category | innermost embevo function):")
        keys = {k for r in runs for k in r["places"]}
        spent = {k: statistics.median(r["places"].get(k, 0.0) for r in runs) for k in keys}
        for key in sorted(spent, key=spent.get, reverse=True)[: args.top]:
            print(f"  {spent[key]:6.2f} s  {key}")
    if not args.no_wall:
        wall_view(extra, args.repeats, statistics.median(r["totals"]["kernels"] for r in runs))


def wall_view(extra: list[str], repeats: int, kernels: float) -> None:
    """The reproduce with every core: wall, CPU, cores busy, wall over the kernels' CPU."""
    from reproduce_time import once as timed  # this folder's

    load = os.getloadavg()[0]
    walls, cpus = zip(*(timed(extra) for _ in range(repeats)), strict=True)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    print(
        f"with every core: wall median {wall:.2f} s (runs {', '.join(f'{w:.2f}' for w in walls)}), "
        f"CPU median {cpu:.2f} s, {cpu / wall:.2f} cores busy, "
        f"wall / kernels' CPU {wall / kernels if kernels else float('nan'):.1f}, "
        f"load {load:.1f} -> {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
