"""Benchmark of the on-board core: speed on CPython, size and heap on MicroPython.

Prints
  * the time per ask + tell of RestartOnline on CPython (median of 5 runs of N slots),
  * the total size of the core compiled with mpy-cross (embevo/__init__ and embevo/core/*),
  * the smallest heap, in 1 KB steps, at which tests/micropython/restart_run.py (600 slots,
    18 genes, hall of fame of 16, driven by OnlineAdapter) passes under
    `micropython -X heapsize=<N>k` with the `.mpy` core and with the `.py` sources, and the
    same with a checkpoint every 997 control steps, through json.dumps/loads or through a
    file ("passes": exit 0 and the output equal, byte for byte, to CPython's).

The boards are built as tests/test_micropython.py builds them: a fresh folder holding the
script, embevo/__init__ and embevo/core/ (mpy-cross run from src/ on the relative paths).
Usage: python benchmarks/core_bench.py [--slots N] [--quick]
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "embevo"
SCRIPT = ROOT / "tests" / "micropython" / "restart_run.py"
MICROPYTHON = Path(sys.executable).parent / "micropython"
MPY_CROSS = Path(sys.executable).parent / "mpy-cross"
sys.path.insert(0, str(ROOT / "src"))

from heap_search import smallest_heap  # noqa: E402

from embevo.core.online import RestartOnline  # noqa: E402
from embevo.core.rng import Rng  # noqa: E402


def time_ask_tell(slots):
    """Seconds per ask + tell, median of 5 runs of `slots` slots."""
    times = []
    for run in range(5):
        algorithm = RestartOnline(n_genes=18, seed=run, hall_of_fame_size=16)
        noise = Rng(100 + run)
        fitnesses = [noise.random() for _ in range(slots)]
        start = time.perf_counter()
        for fitness in fitnesses:
            algorithm.ask()
            algorithm.tell(fitness)
        times.append((time.perf_counter() - start) / slots)
    return statistics.median(times)


def core_sources():
    return [PACKAGE / "__init__.py"] + sorted((PACKAGE / "core").glob("*.py"))


def make_board(kind):
    folder = Path(tempfile.mkdtemp(prefix=f"board-{kind}-"))
    (folder / "embevo" / "core").mkdir(parents=True)
    for source in core_sources():
        relative = source.relative_to(PACKAGE.parent)
        if kind == "py":
            shutil.copy(source, folder / relative)
        else:
            subprocess.run(
                [str(MPY_CROSS), "-o", str(folder / relative.with_suffix(".mpy")), str(relative)],
                check=True,
                cwd=PACKAGE.parent,
            )
    shutil.copy(SCRIPT, folder / SCRIPT.name)
    return folder


def passes(folder, heap_kb, args, expected):
    result = subprocess.run(
        [str(MICROPYTHON), "-X", f"heapsize={heap_kb}k", str(folder / SCRIPT.name)] + args,
        capture_output=True,
        text=True,
        cwd=folder,
        timeout=300,
    )
    return result.returncode == 0 and result.stdout == expected


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, default=20000, help="slots per timed run")
    parser.add_argument("--quick", action="store_true", help="skip the checkpoint bisections")
    options = parser.parse_args()

    seconds = time_ask_tell(options.slots)
    print(
        f"CPython {sys.version.split()[0]}: {seconds * 1e6:.2f} us per ask+tell"
        f" (median of 5 runs of {options.slots} slots)"
    )
    if not (MICROPYTHON.exists() and MPY_CROSS.exists()):
        print(f"no micropython / mpy-cross beside {sys.executable}: MicroPython figures skipped")
        return
    mpy_board = make_board("mpy")
    sizes = {
        p.relative_to(mpy_board).as_posix(): p.stat().st_size for p in mpy_board.rglob("*.mpy")
    }
    print(f"core .mpy: {sum(sizes.values())} bytes in {len(sizes)} files")
    for name in sorted(sizes):
        print(f"  {sizes[name]:6d}  {name}")

    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    expected = subprocess.run(
        [sys.executable, str(SCRIPT)], capture_output=True, text=True, env=env, check=True
    ).stdout
    runs = [("600-slot run", [])]
    if not options.quick:
        runs.append(("600-slot run, checkpoint every 997 steps (dumps)", ["600", "16", "997"]))
        runs.append(("600-slot run, checkpoint every 997 steps (file)", ["600", "16", "-997"]))
    boards = {"mpy": mpy_board, "py": make_board("py")}
    for title, args in runs:
        for kind in ("mpy", "py"):
            heap = smallest_heap(
                partial(passes, boards[kind], args=args, expected=expected), 8, 512
            )
            command = f"micropython -X heapsize={heap}k {SCRIPT.name} {' '.join(args)}"
            print(f"{title}, .{kind} core: smallest passing heap {heap} KB  ({command})")
    for folder in boards.values():
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
