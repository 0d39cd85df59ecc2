"""Cold start: what a fresh install or an empty numba cache costs, old code against new.

Each scenario runs in fresh processes on an empty ``NUMBA_CACHE_DIR`` (a new one each run),
alternating the working tree's ``src`` and ``--base-src`` (another checkout's, e.g. a
``git worktree add --detach`` of the base commit), so that the two compare as ratios on a
shared machine. Wall-clock and CPU seconds (the processes' and their children's), medians
of ``--repeats`` runs, with the load average.

    .venv/bin/python benchmarks/cold_start.py --base-src /tmp/old/src [--only warm,wait]
    .venv/bin/python benchmarks/cold_start.py --count          # who compiles what

Scenarios:

- ``warm``: ``python -m embevo.sim.warm`` into an empty cache (the install's warm-up);
  ``warm1``: the same in one process (``--processes 1``).
- ``wait``: a first call of the default kernels, already cached, while another process
  compiles a task's (uncached) kernels: how long the first calls take, against the same
  process alone.
- ``quick``: ``embevo reproduce --quick`` on an empty cache.
- ``jobs2``: ``embevo reproduce --seeds 2 --jobs 2`` on an empty cache.

``--count``: instead of timing, count numba's compilations in every process of each
scenario (its compile events, through a ``sitecustomize`` on the path), and list the
functions that more than one process compiled.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = ("warm", "warm1", "wait", "quick", "jobs2")

COUNTER = """
import json, os
from numba.core import event
class _Count(event.Listener):
    depth = 0
    def on_start(self, e):
        _Count.depth += 1
    def on_end(self, e):
        _Count.depth -= 1
        with open(os.environ["EMBEVO_COMPILES"], "a") as f:
            name = e.data["dispatcher"].py_func.__qualname__
            types = str(e.data["args"])
            f.write(json.dumps([os.getpid(), name, _Count.depth, types]) + "\\n")
event.register("numba:compile", _Count())
"""

COMPILER = (  # compiles the forage task's kernels (not warmed by `warm --no-tasks`)
    "import numpy as np\n"
    "from embevo.sim import BatchWorld, get_robot, load_arena\n"
    "from embevo.sim.tasks import get_task\n"
    "task = get_task('forage')\n"
    "arena, robot = load_arena(task.arena), get_robot(task.robot)\n"
    "world = BatchWorld(arena, robot, 1, task=task)\n"
    "print('compiling', flush=True)\n"
    "world.reset(arena.poses[:1])\n"
    "world.run_slot(np.zeros((1, robot.n_genes)), 1, 1)\n"
)
CALLER = (  # the default kernels' first calls (cached): their seconds
    "import time\n"
    "import numpy as np\n"
    "from embevo.sim import BatchWorld, load_arena\n"
    "arena = load_arena('maze')\n"
    "world = BatchWorld(arena, 'paper-sim', 1)\n"
    "start = time.perf_counter()\n"
    "world.reset(arena.poses[:1])\n"
    "world.run_slot(np.zeros((1, world.n_genes)), 1, 1)\n"
    "world.step(np.zeros((1, 2)))\n"
    "print(time.perf_counter() - start, flush=True)\n"
)


def _env(src: Path, cache: str, extra: str | None = None) -> dict[str, str]:
    path = [str(src)] + ([extra] if extra else [])
    return dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=os.pathsep.join(path))


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _timed(command: list[str], env: dict[str, str], cwd: str) -> tuple[float, float]:
    """Wall and CPU seconds of ``command`` and its children."""
    cpu, start = _children_cpu(), time.perf_counter()
    subprocess.run(command, env=env, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - start, _children_cpu() - cpu


def _command(scenario: str, out: str) -> list[str]:
    py = sys.executable
    if scenario.startswith("warm"):
        return [py, "-m", "embevo.sim.warm", *(["--processes", "1"] if scenario == "warm1" else [])]
    cli = [py, "-c", "import sys; from embevo.cli.main import main; sys.exit(main())"]
    if scenario == "quick":
        return [*cli, "reproduce", "--quick", "--quiet", "--out", out]
    return [*cli, "reproduce", "--seeds", "2", "--jobs", "2", "--quiet", "--out", out]


def _wait(src: Path, cache: str, extra: str | None = None) -> dict[str, float]:
    """The cached first calls' seconds alone, then while another process compiles."""
    env = _env(src, cache, extra)
    subprocess.run(
        [sys.executable, "-m", "embevo.sim.warm", "--no-tasks"], env=env, check=True,
        capture_output=True,
    )  # fmt: skip
    caller = [sys.executable, "-c", CALLER]
    alone = float(
        subprocess.run(caller, env=env, check=True, capture_output=True, text=True).stdout
    )
    compiler = subprocess.Popen(
        [sys.executable, "-c", COMPILER], env=env, stdout=subprocess.PIPE, text=True
    )
    assert compiler.stdout.readline().strip() == "compiling"
    time.sleep(0.5)  # its first compile has begun
    beside = subprocess.run(caller, env=env, check=True, capture_output=True, text=True).stdout
    compiler.wait()
    return {"alone_s": alone, "beside_compile_s": float(beside)}


def run(scenario: str, src: Path, extra: str | None = None) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        if scenario == "wait":
            return _wait(src, cache, extra)
        wall, cpu = _timed(_command(scenario, out + "/run"), _env(src, cache, extra), out)
        return {"wall_s": wall, "cpu_s": cpu}


def count(scenario: str, src: Path) -> dict[str, object]:
    """Compile events of every process of ``scenario``: how many, and which functions more
    than one process compiled for the same argument types."""
    with tempfile.TemporaryDirectory() as site:
        Path(site, "sitecustomize.py").write_text(COUNTER)
        log = Path(site, "compiles.jsonl")
        os.environ["EMBEVO_COMPILES"] = str(log)
        try:
            run(scenario, src, extra=site)
        finally:
            del os.environ["EMBEVO_COMPILES"]
        events = [json.loads(line) for line in log.read_text().splitlines()]
    by_key: dict[tuple[str, str], set[int]] = {}  # (function, argument types): processes
    for pid, name, _depth, types in events:
        by_key.setdefault((name, types), set()).add(pid)
    twice = sorted({n for (n, _), pids in by_key.items() if len(pids) > 1})
    return {
        "processes": len({e[0] for e in events}),
        "compiles": len(events),
        "entry_compiles": sum(1 for e in events if e[2] == 0),
        "per_process": dict(Counter(e[0] for e in events).most_common()),
        "compiled_by_several": twice,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base-src", type=Path, help="another checkout's src to compare")
    parser.add_argument("--only", default=",".join(SCENARIOS), help="scenarios, comma-separated")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--count", action="store_true", help="count compiles instead of timing")
    args = parser.parse_args()
    scenarios = args.only.split(",")
    if unknown := [s for s in scenarios if s not in SCENARIOS]:
        parser.error(f"--only: unknown scenarios {unknown}; expected some of {SCENARIOS}")
    sides = {"head": REPO / "src"}
    if args.base_src:
        sides = {"base": args.base_src.resolve(), **sides}
    print(f"cores {os.cpu_count()}, load average {os.getloadavg()[0]:.1f} at start", flush=True)
    for scenario in scenarios:
        if args.count:
            for side, src in sides.items():
                print(json.dumps({"scenario": scenario, "side": side, **count(scenario, src)}))
            continue
        results: dict[str, list[dict[str, float]]] = {side: [] for side in sides}
        for _ in range(args.repeats):
            for side, src in sides.items():
                results[side].append(run(scenario, src))
                print(f"  {scenario} {side}: {results[side][-1]}", flush=True)
        for side, runs in results.items():
            medians = {k: round(statistics.median(r[k] for r in runs), 2) for k in runs[0]}
            print(json.dumps({"scenario": scenario, "side": side, "median": medians}))
        print(f"load average {os.getloadavg()[0]:.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
