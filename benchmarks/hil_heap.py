"""Benchmark of the HIL board: its smallest heap, its speed, and the bundle's size.

Run: .venv/bin/python benchmarks/hil_heap.py [--runs 3]

  * the smallest heap, in 1 KB steps, at which the `embevo firmware --mpy` board on the
    MicroPython unix port gives the in-process run of the HIL tests (100 slots of 5 + 5
    steps, hall of fame 4), uninterrupted and with the board killed and restarted at
    step 555 (so that it resumes from its journal);
  * with --scan LOW HIGH, every heap from LOW to HIGH KB for four runs (uninterrupted, and
    killed at steps 101, 437 and 555), since fragmentation can make a run fail at one heap
    and pass at a smaller one, which the bisection cannot see;
  * control steps per second through the --spawn link on the paper's 60 + 60 steps
    (median of --runs runs of 30 slots);
  * the bundle's size with --mpy;
  * with --shapes, the smallest heap of each controller (perceptron, MLP 8 -> [8] -> 2,
    Elman 8 -> [6] -> 2) with (1+1)-restart-online and (mu+1)-online (mu 5), uninterrupted,
    on the same 100 slots of 5 + 5 steps, and of the perceptron on each robot preset.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "hil"))

from heap_search import smallest_heap  # noqa: E402
from hil_helpers import MICROPYTHON, SETTINGS  # noqa: E402

from embevo.hil.firmware import bundle_size, write_bundle  # noqa: E402
from embevo.hil.host import HilHost, SpawnTransport, run_in_process  # noqa: E402

PROXY = ROOT / "tests" / "hil" / "fault_proxy.py"


def board_passes(
    folder: Path, heap_kb: int, reference, kill_at: int | None, settings=SETTINGS
) -> bool:
    argv = [str(MICROPYTHON), "-X", f"heapsize={heap_kb}k", "main.py"]
    if kill_at is not None:
        argv = [sys.executable, str(PROXY), "kill", str(kill_at), "--"] + argv
    transport = SpawnTransport(argv, cwd=str(folder))
    try:
        result = HilHost(transport, settings, warn=lambda m: None, timeout=1.0).run()
    except Exception:
        return False
    finally:
        transport.close()
    return result.trace() == reference.trace() and result.champion == reference.champion


def steps_per_second(folder: Path, runs: int) -> float:
    settings = dataclasses.replace(SETTINGS, slots=30, recovery_steps=60, evaluation_steps=60)
    rates = []
    for _ in range(runs):
        transport = SpawnTransport([str(MICROPYTHON), "-X", "heapsize=64k", "main.py"], str(folder))
        try:
            rates.append(HilHost(transport, settings, warn=lambda m: None).run().steps_per_second)
        finally:
            transport.close()
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--scan", type=int, nargs=2, metavar=("LOW", "HIGH"), default=None)
    parser.add_argument("--shapes", action="store_true", help="each controller, algorithm, robot")
    args = parser.parse_args()
    reference = run_in_process(SETTINGS)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "b"
        files = write_bundle(folder, mpy=True)
        print(f"bundle --mpy: {len(files)} files, {bundle_size(files)} bytes")
        for title, kill_at in (("uninterrupted", None), ("killed at step 555", 555)):
            heap = smallest_heap(
                partial(board_passes, folder, reference=reference, kill_at=kill_at), 16, 128
            )
            print(f"smallest board heap, {title}: {heap} KB")
        if args.scan:
            for kill_at in (None, 101, 437, 555):
                heaps = range(args.scan[0], args.scan[1] + 1)
                row = [
                    f"{kb}:{'ok' if board_passes(folder, kb, reference, kill_at) else 'x'}"
                    for kb in heaps
                ]
                print(
                    f"scan, {'uninterrupted' if kill_at is None else f'killed at step {kill_at}'}: {' '.join(row)}"
                )
        print(f"{steps_per_second(folder, args.runs):.0f} control steps/s (median of {args.runs})")
        if args.shapes:
            shapes(folder)


def shapes(folder: Path) -> None:
    """The smallest heap of each controller and algorithm, and of each robot preset."""
    from embevo.sim.robot import PRESETS

    variants = [
        (f"{controller}, {algorithm}", {"controller": controller, "algorithm": algorithm})
        for controller in ("perceptron", "mlp", "elman")
        for algorithm in ("restart", "mu-plus-one")
    ]
    variants += [(f"perceptron, restart, {robot}", {"robot": robot}) for robot in PRESETS]
    for title, change in variants:
        settings = dataclasses.replace(SETTINGS, **change)
        if settings.algorithm == "mu-plus-one":
            settings = dataclasses.replace(settings, params={"mu": 5})
        reference = run_in_process(settings)
        passes = partial(board_passes, folder, reference=reference, kill_at=None, settings=settings)
        genes = settings.shape()[2]
        print(f"smallest board heap, {title} ({genes} genes): {smallest_heap(passes, 16, 256)} KB")


if __name__ == "__main__":
    main()
