"""Long HIL runs: the host's and the board's cost per slot stay flat in the run's length.

Run: .venv/bin/python benchmarks/hil_long.py [--slots 2000 20000] [--board micropython|cpython]

`embevo hil --spawn` with the `embevo firmware --mpy` board on the MicroPython unix port
(40 KB heap; or the .py board on this CPython), slots of 1 recovery + 2 evaluation steps,
logged to a results database. For each size it prints the wall time, the median wall time
per slot over the first and the last tenth of the run (and their ratio), the board's
journal bytes per slot (its size at the last slot over the slots) and the bytes the
journal grew by at the first and the last slot, and the database's bytes per slot. A first
run of 100 slots warms up (the simulator compiles).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "hil"))

from hil_helpers import BOARD_HEAP_KB, MICROPYTHON  # noqa: E402

from embevo.cli.main import main as embevo  # noqa: E402
from embevo.experiment.store import Store  # noqa: E402
from embevo.hil.firmware import write_bundle  # noqa: E402


def one_run(slots: int, board: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "board"
        write_bundle(folder, mpy=board == "micropython")
        if board == "micropython":
            command = f"{MICROPYTHON} -X heapsize={BOARD_HEAP_KB}k main.py"
        else:
            command = f"{sys.executable} main.py"
        journal = folder / "hil_journal.txt"
        times: list[float] = []
        sizes: list[int] = []
        save_chunk = Store.save_chunk

        def timed(self, *args, **kwargs):
            save_chunk(self, *args, **kwargs)
            times.append(time.perf_counter())
            sizes.append(journal.stat().st_size if journal.exists() else 0)

        Store.save_chunk = timed  # type: ignore[method-assign]
        out = Path(tmp) / "results"
        old = Path.cwd()
        import os

        os.chdir(folder)
        try:
            t0 = time.perf_counter()
            code = embevo(
                [
                    "hil",
                    "--spawn",
                    command,
                    "--slots",
                    str(slots),
                    "--recovery-steps",
                    "1",
                    "--evaluation-steps",
                    "2",
                    "--out",
                    str(out),
                    "--quiet",
                ]
            )
            wall = time.perf_counter() - t0
        finally:
            os.chdir(old)
            Store.save_chunk = save_chunk  # type: ignore[method-assign]
        assert code == 0
        gaps = [b - a for a, b in zip(times[:-2], times[1:-1], strict=True)]  # per slot
        tenth = max(len(gaps) // 10, 1)
        first, last = statistics.median(gaps[:tenth]), statistics.median(gaps[-tenth:])
        db = sum(p.stat().st_size for p in out.iterdir())
        print(
            f"{slots} slots ({board} board): {wall:.1f} s; per slot {first * 1e3:.3f} ms in the"
            f" first tenth, {last * 1e3:.3f} ms in the last (ratio {last / first:.2f});"
            f" journal {sizes[-2] / slots:.1f} B/slot, grew by {sizes[1] - sizes[0]} B at"
            f" slot 1 and {sizes[-2] - sizes[-3]} B at slot {slots - 1};"
            f" database {db / slots:.0f} B/slot"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--board", choices=("micropython", "cpython"), default="micropython")
    args = parser.parse_args()
    print("warm-up (the simulator compiles):")
    one_run(100, args.board)
    for slots in args.slots:
        one_run(slots, args.board)


if __name__ == "__main__":
    main()
