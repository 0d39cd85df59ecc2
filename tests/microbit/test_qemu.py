"""The real micro:bit v1 firmware, emulated by QEMU (`-M microbit`): the hex of `embevo
firmware --board microbit` boots, installs the board program and says HELLO mb1 with its
free heap. Skipped without qemu-system-arm (Debian package; .ci/run installs it)."""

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


def test_the_hex_holds_the_board_program(hex_file):
    import uflash

    from embevo.hil.microbit.firmware import board_script

    assert uflash.extract_script(hex_file.read_text()) == board_script()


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
    reason="the board program does not fit the micro:bit's heap yet: INIT fails with"
    " MemoryError while it compiles its overlays (about 4.1 KB free after boot)",
)
def test_a_short_hil_run_on_the_emulated_micro_bit(hex_file):
    from mb_helpers import SETTINGS

    link = CompactLink(SpawnTransport(qemu_command(hex_file)))
    try:
        result = HilHost(link, SETTINGS, timeout=10.0, hello_timeout=30.0).run()
    finally:
        link.inner.proc.kill()
    assert len(result.slots) == SETTINGS.slots
