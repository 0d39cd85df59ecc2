"""The real micro:bit v1 firmware, emulated by QEMU (`-M microbit`): the hex of `embevo
firmware --board microbit` boots with the board program in its filesystem and says HELLO
mb1 with its free heap. Skipped without qemu-system-arm (Debian package; .ci/run installs it)."""

import shutil

import pytest

from embevo.cli.main import main
from embevo.hil.host import HilHost, SpawnTransport
from embevo.hil.microbit.link import CompactLink

QEMU = shutil.which("qemu-system-arm")
needs_qemu = pytest.mark.skipif(
    QEMU is None, reason="needs qemu-system-arm (apt-get install qemu-system-arm)"
)


def qemu_command(hex_path):
    return [
        "qemu-system-arm",
        "-M",
        "microbit",
        "-device",
        f"loader,file={hex_path}",
        "-nographic",
        "-serial",
        "stdio",
        "-display",
        "none",
        "-monitor",
        "none",
    ]


@pytest.fixture(scope="module")
def hex_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("fw")
    assert main(["firmware", "--board", "microbit", "--out", str(out)]) == 0
    return out / "embevo-microbit.hex"


def _flash(hex_text):
    """The bytes of an Intel hex file by address."""
    flash, upper = {}, 0
    for line in hex_text.split():
        body = bytes.fromhex(line[1:])
        count, address, kind = body[0], body[1] << 8 | body[2], body[3]
        if kind == 4:
            upper = (body[4] << 8 | body[5]) << 16
        elif kind == 0:
            for k in range(count):
                flash[upper + address + k] = body[4 + k]
    return flash


def test_the_hex_holds_the_board_program(hex_file):
    from embevo.hil.microbit.firmware import (
        FS_END,
        FS_START,
        board_files,
        board_script,
        filesystem_image,
    )

    flash = _flash(hex_file.read_text())
    script = board_script().encode()
    assert bytes(flash[0x3E004 + k] for k in range(len(script))) == script
    files = {name: text.encode() for name, text in board_files().items()}
    assert bytes(flash[a] for a in range(FS_START, FS_END)) == filesystem_image(files)


@needs_qemu
def test_the_emulated_micro_bit_boots_and_says_hello(hex_file):
    from mb_helpers import SETTINGS

    link = CompactLink(SpawnTransport(qemu_command(hex_file)))
    try:
        hello = HilHost(link, SETTINGS, hello_timeout=30.0).wait_hello()
    finally:
        link.inner.proc.kill()
    assert hello.type == "HELLO" and link.compact
    assert link.min_free_heap is not None and link.min_free_heap > 1000


@needs_qemu
@pytest.mark.xfail(
    strict=True,
    reason="the board program does not fit the micro:bit's heap yet: INIT and the first"
    " slot work, then an overlay fails with MemoryError (about 3.6 KB free between them)",
)
def test_a_short_hil_run_on_the_emulated_micro_bit(hex_file):
    from mb_helpers import SETTINGS

    link = CompactLink(SpawnTransport(qemu_command(hex_file)))
    try:
        result = HilHost(link, SETTINGS, timeout=10.0, hello_timeout=30.0).run()
    finally:
        link.inner.proc.kill()
    assert len(result.slots) == SETTINGS.slots


def test_the_filesystem_image_chains_chunks_as_the_firmware_does():
    from embevo.hil.microbit.firmware import CHUNK, filesystem_image

    data = bytes(range(200))
    image = filesystem_image({"ab": data, "c": b"xy"})
    first, second, third = (image[k * CHUNK : (k + 1) * CHUNK] for k in range(3))
    # "ab": 2 + 2 header bytes and 122 data bytes in chunk 1, the other 78 in chunk 2
    assert first[0] == 0xFE and first[2] == 2 and first[3:5] == b"ab" and first[127] == 2
    assert first[5:127] + second[1 : 1 + 78] == data and first[1] == 78
    assert second[0] == 1 and second[127] == 0xFF
    assert third[0] == 0xFE and third[1] == 2 + 1 + 2 and third[3:6] == b"cxy"
    assert set(image[3 * CHUNK :]) == {0xFF}
