"""A long run on the emulated micro:bit: its bounded journal, its flash wear, its speed.

    python benchmarks/microbit_long.py [--slots 20000] [--wear-slots 2000]

Runs `--slots` slots of 0 + 1 steps (one scored step a slot) of RestartOnline (hall of fame
4, restart after 3 reevaluations) on QEMU's micro:bit, on the scripted world of
tests/microbit/scripted.py, with a board reset (QEMU's system_reset) at `--reset-at`, a step
a few slots after a snapshot; checks that every slot's decision, the hall of fame and the
final champion are embevo.core's on the same fitnesses; reports the steps per second
(emulated: not a real board's speed), the smallest free heap, the snapshots taken, and the
flash wear over the first `--wear-slots` slots, from the board's flash saved after every
END: the bytes programmed per slot, and the page erases (a page whose bits went from 0 to
1 between two slots was erased; one erase per page and slot at most is seen), and from the
most erased page and the nRF51's rated 20,000 erase cycles per page, how many slots a board
lasts. Needs qemu-system-arm and uflash 1.3.0. The machine may be shared: compare figures
measured in one run.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "microbit"))

from scripted import ResetAt, run_against_core  # noqa: E402

from embevo.hil.host import HilSettings, Transport  # noqa: E402
from embevo.hil.microbit.emulator import FILESYSTEM, EmulatedMicrobit  # noqa: E402
from embevo.hil.microbit.firmware import microbit_hex  # noqa: E402
from embevo.hil.microbit.link import SNAPSHOT_EVERY, CompactLink  # noqa: E402

PAGE = 1024
ENDURANCE = 20_000  # erase cycles per page (nRF51822 product specification)


class Wear(Transport):
    """Between the link and the emulated board: after each END of the first `slots` slots,
    the board's flash (saved by the board's transport) against the last one."""

    def __init__(self, board: EmulatedMicrobit, slots: int) -> None:
        self.board, self.slots = board, slots
        self.description = board.description
        self.seen = 0
        self.last: np.ndarray | None = None
        self.programmed = 0
        self.erases = np.zeros(0, dtype=np.int64)

    def write(self, data: bytes) -> None:
        self.board.write(data)

    def readline(self, timeout: float) -> bytes:
        line = self.board.readline(timeout)
        if self.board.image is not None and line.lstrip(b"\x00").startswith(b"END "):
            flash = np.frombuffer(self.board.image.read_bytes(), dtype=np.uint8)
            if self.last is not None:
                erased = ((flash & ~self.last) != 0).reshape(-1, PAGE).any(axis=1)
                pages = flash.reshape(-1, PAGE)
                programmed = (flash != self.last) & ~np.repeat(erased, PAGE)
                self.programmed += int(programmed.sum()) + int((pages[erased] != 0xFF).sum())
                self.erases = self.erases + erased
            else:
                self.erases = np.zeros(len(flash) // PAGE, dtype=np.int64)
            self.last = flash
            self.seen += 1
            if self.seen > self.slots:
                self.board.image = None  # enough: the rest of the run goes faster
        return line

    def close(self) -> None:
        self.board.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, default=20_000)
    parser.add_argument("--wear-slots", type=int, default=2_000)
    parser.add_argument("--reset-at", type=int, default=None, help="(slots // 2 + 5)")
    args = parser.parse_args()
    if shutil.which("qemu-system-arm") is None:
        print("needs qemu-system-arm (apt-get install qemu-system-arm)", file=sys.stderr)
        return 2
    reset_at = args.reset_at if args.reset_at is not None else args.slots // 2 + 5
    settings = HilSettings(
        slots=args.slots,
        recovery_steps=0,
        evaluation_steps=1,
        hall_of_fame_size=4,
        params={"restart_after": 3},
    )
    with tempfile.TemporaryDirectory() as folder:
        board = EmulatedMicrobit(microbit_hex(), image=Path(folder) / "flash.bin")
        wear = Wear(board, args.wear_slots)
        link = CompactLink(ResetAt(wear, lambda: board.monitor("system_reset"), reset_at))
        t0 = time.perf_counter()
        try:
            result, _ = run_against_core(link, settings)
        finally:
            link.close()
        seconds = time.perf_counter() - t0
    events = {e: sum(r.event == e for r in result.slots) for e in ("adopted", "restart")}
    print(
        f"{len(result.slots)} slots of 0 + 1 steps, {result.steps} control steps in"
        f" {seconds:.0f} s: {result.steps_per_second:.0f} steps/s (emulated, snapshots included;"
        " not a real board's speed)"
    )
    print(
        f"identical to embevo.core on the scripted fitness: every slot's decision, the hall of"
        f" fame ({len(result.hall_of_fame)}) and the final champion; {events['adopted']}"
        f" adoptions, {events['restart']} restarts"
    )
    print(
        f"board resets: {result.resets} (QEMU system_reset at step {reset_at}, the last"
        f" snapshot {reset_at % SNAPSHOT_EVERY} slots before); snapshots: {link.snapshots}"
        f" (every {SNAPSHOT_EVERY} slots)"
    )
    print(f"smallest free heap: {link.min_free_heap} bytes")
    slots = max(wear.seen - 1, 1)
    worst = int(wear.erases.max())
    print(
        f"flash wear over slots 1 to {slots}: {wear.programmed / slots:.0f} bytes programmed"
        f" a slot, {wear.erases.sum() / slots:.3f} page erases a slot over"
        f" {int((wear.erases > 0).sum())} pages of {len(wear.erases)} (from {FILESYSTEM:#x});"
        f" the most erased page {worst} times"
    )
    if worst:
        print(
            f"a board lasts about {ENDURANCE * slots / worst:,.0f} slots ({ENDURANCE:,} erase"
            " cycles per page, the most erased page's rate)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
