"""The emulated micro:bit past the length its flash used to allow (about 1,190 slots: its
journal kept every slot): 1,300 slots of 0 + 1 steps, with a board reset after a snapshot
(QEMU's system_reset, in the same QEMU: its flash keeps the journal), taking the decisions
of embevo.core on a scripted fitness (scripted.py), with about 2 KB of heap to spare
(test_qemu.HEAP_TO_SPARE). Skipped without qemu-system-arm."""

import pytest
from scripted import ResetAt, run_against_core
from test_qemu import HEAP_TO_SPARE, needs_qemu

from embevo.hil.host import HilSettings
from embevo.hil.microbit.emulator import EmulatedMicrobit
from embevo.hil.microbit.firmware import microbit_hex
from embevo.hil.microbit.link import SNAPSHOT_EVERY, CompactLink

SLOTS = 1300
RESET_AT = 20 * SNAPSHOT_EVERY + 9  # the step (and slot, at 1 step a slot) of the reset


@pytest.mark.slow  # (46 s measured on a shared machine of 2 cores at a load of 5)
@needs_qemu
def test_a_run_past_the_old_flash_limit_with_a_reset_after_a_snapshot():
    settings = HilSettings(
        slots=SLOTS,
        recovery_steps=0,
        evaluation_steps=1,
        hall_of_fame_size=4,
        params={"restart_after": 3},
    )
    board = EmulatedMicrobit(microbit_hex())
    link = CompactLink(ResetAt(board, lambda: board.monitor("system_reset"), RESET_AT))
    try:
        result, _ = run_against_core(link, settings)
    finally:
        link.close()
    assert [r.slot for r in result.slots] == list(range(SLOTS))
    assert result.resets == 1
    assert link.snapshots >= SLOTS // SNAPSHOT_EVERY - 2  # (none while the board resumed)
    assert {r.event for r in result.slots} >= {"adopted", "restart", "rejected"}
    assert link.min_free_heap >= HEAP_TO_SPARE
