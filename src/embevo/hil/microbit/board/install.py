# ruff: noqa: F821
# The micro:bit board's installer. A board just flashed has no files yet: main.py stops at
# its first one (OSError ENOENT) and the firmware's REPL takes over, where the host
# (CompactLink) types one line (link.INSTALL) that runs this from the last 512 bytes of the
# hex's script region (firmware.py). The program's files follow main.py in that region: for
# each, its name's length, its name, its size (2 bytes, little-endian) and its bytes; a 0
# byte ends them. This copies them into the filesystem (names.py, the first that main.py
# reads, last) and resets the board, which then boots from them.
import machine

m = machine.mem8
if m[0x38C00] != 0xFD and m[0x3D800] != 0xFD:
    # The filesystem (0x38C00 to 0x3DC00: 19 pages of chunks and a spare page, the last
    # until the filesystem compacts, which moves the chunks up a page and makes the first
    # spare) has its spare page marked at neither end: flash that was never erased
    # (QEMU's micro:bit starts with zeros; a micro:bit is erased when it is flashed), where
    # the firmware cannot mark it, and then compacting the filesystem would scramble it.
    # Erased here with the flash controller (NVMC), the filesystem is a flashed micro:bit's
    # from the next boot on.
    w = machine.mem32
    w[0x4001E504] = 2  # NVMC CONFIG: erase enabled
    for k in range(0x38C00, 0x3DC00, 1024):
        w[0x4001E508] = k  # NVMC ERASEPAGE
    w[0x4001E504] = 0  # read only
a = 0x3E004 + m[0x3E002] + 256 * m[0x3E003]  # past main.py
while m[a]:
    g = bytes(m[k] for k in range(a, a + 3 + m[a]))  # the name's length, the name, the size
    f = open(str(g[1:-2], "ascii"), "wb")
    a += len(g)
    n = a + g[-2] + 256 * g[-1]  # the end of its bytes
    while a < n:
        f.write(bytes(m[k] for k in range(a, min(a + 64, n))))
        a += 64
    a = n
    f.close()
machine.reset()
