"""The micro:bit board on QEMU's `-M microbit`: what fits, and a HIL run's figures.

    python benchmarks/microbit_hil.py [--slots 600] [--steps 60]

Builds the hex (`embevo firmware --board microbit`), reports its size and the board
program's, boots it in QEMU and reports the free heap the board says in HELLO, then tries
a HIL run of RestartOnline (`--slots` slots of `--steps` + `--steps` control steps) and
reports its steps per second, the smallest free heap and the final hall of fame, or the
error that stopped it. QEMU runs the firmware as fast as the host translates it: its
steps per second say nothing of a real micro:bit's speed. Needs qemu-system-arm and uflash
1.3.0.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from embevo.hil.host import HilHost, HilSettings, SpawnTransport
from embevo.hil.microbit.emulator import qemu_command
from embevo.hil.microbit.firmware import (
    BOARD,
    ENTRY,
    INSTALLER,
    MODULES,
    board_files,
    installer,
    write_hex,
)
from embevo.hil.microbit.link import CompactLink


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slots", type=int, default=600)
    parser.add_argument("--steps", type=int, default=60, help="recovery and evaluation steps")
    args = parser.parse_args()
    if shutil.which("qemu-system-arm") is None:
        print("needs qemu-system-arm (apt-get install qemu-system-arm)", file=sys.stderr)
        return 2
    out = Path(tempfile.mkdtemp(prefix="embevo-microbit-"))
    hex_path = write_hex(out)
    source = sum((BOARD / name).stat().st_size for name in (ENTRY, *MODULES))
    files = board_files()
    print(f"hex: {hex_path.stat().st_size} bytes")
    print(f"board program: {source} bytes of source in {len(MODULES) + 1} modules,")
    print(
        f"  {sum(len(t) for t in files.values())} bytes minified in {len(files)} files"
        f" (after main.py in the hex's script region), and {INSTALLER}:"
        f" {(BOARD / INSTALLER).stat().st_size} bytes, {len(installer())} minified"
    )
    settings = HilSettings(
        slots=args.slots,
        recovery_steps=args.steps,
        evaluation_steps=args.steps,
        hall_of_fame_size=4,
    )
    link = CompactLink(SpawnTransport(qemu_command(hex_path)))
    try:
        host = HilHost(link, settings, timeout=10.0, hello_timeout=60.0)
        t0 = time.perf_counter()
        try:
            result = host.run()
        except Exception as error:  # the benchmark reports what stopped the run
            print(f"free heap the board reported: {link.min_free_heap} bytes")
            print(f"the run failed after {time.perf_counter() - t0:.1f} s: {error}")
            return 1
        print(
            f"{len(result.slots)} slots, {result.steps} control steps,"
            f" {result.steps_per_second:.0f} steps/s (emulated, not a real board's speed)"
        )
        print(f"smallest free heap: {link.min_free_heap} bytes")
        print(f"board resets: {result.resets}; final champion fitness {result.champion_fitness}")
        for entry in result.hall_of_fame:
            print(
                f"hall of fame: score {entry['score']:.6g}, {entry['evaluations']} evaluations,"
                f" adopted at slot {entry['adopted_at']}, ended by {entry['ended_by']}"
            )
    finally:
        link.inner.proc.kill()
        link.inner.proc.wait()
        shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
