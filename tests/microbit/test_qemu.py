"""The real micro:bit v1 firmware, emulated by QEMU (`-M microbit`): the hex of `embevo
firmware --board microbit` boots, the link installs the board program from the hex into
its filesystem (at the REPL of a board just flashed, every QEMU here), runs HIL runs
(and resumes after a reset inside the same QEMU process, whose flash keeps the journal),
and takes the same decisions as embevo.core on a scripted fitness. Skipped without
qemu-system-arm (Debian package; .ci/run installs it). Every QEMU started here is killed
when its test ends."""

import contextlib
import math
import shutil
import socket
import time

import pytest
from mb_helpers import SETTINGS

from embevo.cli.main import main
from embevo.core import RestartOnline
from embevo.hil.host import HilHost, HilSettings, SpawnTransport, Transport
from embevo.hil.microbit.emulator import qemu_command
from embevo.hil.microbit.link import (
    EVENTS,
    KINDS,
    MAX_HALL,
    CompactLink,
    fixed,
    frame,
    parse,
    single,
    type_at_repl,
)

# The heap a run keeps free on the board, in bytes: 2 KB less 8 of MicroPython's 16-byte
# blocks. The smallest free heap after a collection varies by a few blocks between runs of
# the same decisions (2,080 bytes alone, 2,000 once in a full suite on a loaded machine).
HEAP_TO_SPARE = 2048 - 8 * 16
QEMU = shutil.which("qemu-system-arm")
needs_qemu = pytest.mark.skipif(
    QEMU is None, reason="needs qemu-system-arm (apt-get install qemu-system-arm)"
)


@pytest.fixture(scope="module")
def hex_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("fw")
    assert main(["firmware", "--board", "microbit", "--out", str(out)]) == 0
    return out / "embevo-microbit.hex"


@contextlib.contextmanager
def emulated(hex_file, monitor=None):
    """A CompactLink to a QEMU micro:bit running `hex_file` (QEMU killed at the end)."""
    link = CompactLink(SpawnTransport(qemu_command(hex_file, monitor=monitor)))
    try:
        yield link
    finally:
        link.inner.proc.kill()
        link.inner.proc.wait()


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


def test_the_hex_holds_the_board_program_in_its_script_region_only(hex_file):
    from embevo.hil.microbit.firmware import (
        FLASH_END,
        INSTALLER_AT,
        SCRIPT_REGION,
        board_files,
        board_script,
        installer,
    )

    flash = _flash(hex_file.read_text())
    script = board_script().encode()
    assert bytes(flash[SCRIPT_REGION + k] for k in range(4)) == b"MP" + len(script).to_bytes(
        2, "little"
    )
    assert bytes(flash[0x3E004 + k] for k in range(len(script))) == script
    # the files after main.py, read as install.py reads them
    files, at = {}, 0x3E004 + len(script)
    while flash[at]:
        name = bytes(flash[at + 1 + k] for k in range(flash[at])).decode()
        at += 1 + flash[at]
        size = flash[at] + 256 * flash[at + 1]
        files[name] = bytes(flash[at + 2 + k] for k in range(size)).decode()
        at += 2 + size
    assert files == board_files() and list(files)[-1] == "n"  # names.py, main's first, last
    assert at < INSTALLER_AT
    tail = bytes(flash[a] for a in range(INSTALLER_AT, FLASH_END))
    assert tail.lstrip(b"\n") == installer().encode()
    # nothing in the filesystem's flash: QEMU's loader writes the hex again at every reset,
    # where the filesystem may have moved its chunks (it compacts by moving them a page)
    assert not any(0x38C00 <= a < SCRIPT_REGION for a in flash)


@pytest.fixture(scope="module")
def short_run(hex_file):
    """The run of SETTINGS on a QEMU micro:bit, uninterrupted: (its result, the smallest
    free heap the board said)."""
    with emulated(hex_file) as link:
        result = HilHost(link, SETTINGS, timeout=20.0, hello_timeout=30.0).run()
    return result, link.min_free_heap


@needs_qemu
def test_a_short_hil_run_on_the_emulated_micro_bit(short_run):
    result, min_free_heap = short_run
    assert [r.slot for r in result.slots] == list(range(SETTINGS.slots))
    assert 1 <= len(result.hall_of_fame) <= SETTINGS.hall_of_fame_size
    assert len(result.champion) == 18
    assert min_free_heap is not None and min_free_heap > 1000


@needs_qemu
def test_a_longer_restart_online_run_logs_its_hall_of_fame(hex_file):
    # The CI's long run: 150 slots of 2 + 2 steps (restarts, a full hall of fame)
    # (600 slots of 60 + 60 steps take minutes: benchmarks/microbit_hil.py)
    settings = HilSettings(
        slots=150,
        recovery_steps=2,
        evaluation_steps=2,
        hall_of_fame_size=4,
        params={"restart_after": 3},
    )
    with emulated(hex_file) as link:
        result = HilHost(link, settings, timeout=20.0, hello_timeout=30.0).run()
    assert [r.slot for r in result.slots] == list(range(150))
    print(f"smallest free heap {link.min_free_heap} bytes; the final hall of fame:")
    for entry in result.hall_of_fame:
        print(f"  {entry['score']:.6g} {entry['evaluations']} {entry['adopted_at']}")
        print(f"    {entry['ended_by']} {entry['genome']}")
    assert 1 <= len(result.hall_of_fame) <= 4
    assert all(len(entry["genome"]) == 18 for entry in result.hall_of_fame)
    scores = [entry["score"] for entry in result.hall_of_fame]
    assert scores == sorted(scores, reverse=True)
    # the board's heap stays as it was after INIT: nothing is compiled during a run
    assert link.min_free_heap >= HEAP_TO_SPARE


class ResetAt(Transport):
    """A transport that resets the emulated board (QEMU monitor `system_reset`) instead of
    writing the STEP line of step `step` (the reset loses it)."""

    def __init__(self, inner, monitor, step):
        self.inner, self.monitor, self.step = inner, monitor, step
        self.description = inner.description

    def write(self, data):
        if self.step is not None and data.startswith(f"STEP {self.step} ".encode()):
            self.step = None
            _monitor(self.monitor, "system_reset")
            return
        self.inner.write(data)

    def readline(self, timeout):
        return self.inner.readline(timeout)

    def close(self):
        self.inner.close()


@pytest.fixture(scope="module")
def uninterrupted(short_run):
    """The run of SETTINGS on a QEMU micro:bit, uninterrupted (the short run's)."""
    return short_run[0]


def _resumed_run(spawn, monitor, step, through=None):
    """The run of SETTINGS on `spawn`'s QEMU (`through` a transport of its own), with a
    QEMU reset instead of STEP `step`: (result, warnings); QEMU killed at the end."""
    link = CompactLink(ResetAt(through or spawn, monitor, step=step))
    warnings = []
    try:
        result = HilHost(
            link, SETTINGS, timeout=20.0, hello_timeout=30.0, warn=warnings.append
        ).run()
    finally:
        spawn.proc.kill()
        spawn.proc.wait()
    return result, warnings


@needs_qemu
def test_a_reset_board_resumes_from_its_flash_journal(hex_file, uninterrupted, tmp_path):
    # QEMU's system_reset reboots the board inside the same QEMU process: its flash keeps
    # the journal (QEMU's loader writes the hex again at the reset, which holds nothing of
    # the filesystem), and the host resumes it there
    monitor = tmp_path / "monitor.sock"
    spawn = SpawnTransport(qemu_command(hex_file, monitor=monitor))
    result, warnings = _resumed_run(spawn, monitor, step=45)  # in the middle of slot 11
    assert result.resets == 1, warnings
    assert any("the board has reset" in w for w in warnings), warnings
    assert result.trace() == uninterrupted.trace()
    assert result.champion == uninterrupted.champion
    assert result.hall_of_fame == uninterrupted.hall_of_fame


def _monitor(monitor, command):
    """What QEMU's monitor answers to `command`."""
    with socket.socket(socket.AF_UNIX) as s:
        s.connect(str(monitor))
        s.settimeout(0.5)
        s.sendall(command.encode() + b"\n")
        said = b""
        with contextlib.suppress(TimeoutError):
            while True:
                said += s.recv(65536)
    return said.decode(errors="replace")


def _flash_byte(monitor, address):
    return int(_monitor(monitor, f"xp /1xb {address:#x}").split(":")[-1].split()[0], 16)


# At the board's REPL: every erased chunk of the filesystem filled with a file of one
# chunk, then all but every eighth removed. The chunks are taken in order, so that every
# page keeps a file: the next file written finds no erased chunk and no page to erase, and
# the filesystem compacts, moving every chunk a page (its spare page goes from 0x3D800,
# the last, to 0x38C00, the first).
FRAGMENT = (
    "import os,machine\nfor i in range(160):\n try:\n  f=open('z%d'%i,'w');f.write('x'*100)"
    ";f.close()\n except OSError:\n  break\nfor i in range(160):\n try:\n  if i%8:"
    "os.remove('z%d'%i)\n except OSError:\n  pass\nmachine.reset()"
)


@needs_qemu
def test_a_reset_after_the_filesystem_has_compacted_resumes(hex_file, uninterrupted, tmp_path):
    # Files in the hex's filesystem did not survive this: at the reset QEMU's loader wrote
    # them where the compaction had moved other chunks (the journal)
    monitor = tmp_path / "monitor.sock"
    spawn = SpawnTransport(qemu_command(hex_file, monitor=monitor))
    _until_hello(CompactLink(spawn))  # installed: the board runs its program
    spawn.write(b"\x03")  # Ctrl-C stops it: its REPL
    while b"for more information" not in spawn.readline(30.0):
        pass
    time.sleep(0.3)
    assert _flash_byte(monitor, 0x3D800) == 0xFD  # the spare page, last
    type_at_repl(spawn, f"exec({FRAGMENT!r})")
    compacted = []

    class Watched(Transport):
        # notes where the spare page is just before the reset (QEMU's monitor)
        description = spawn.description

        def write(self, data):
            if data.startswith(b"STEP 44 "):
                compacted.append(_flash_byte(monitor, 0x38C00) == 0xFD)
            spawn.write(data)

        def readline(self, timeout):
            return spawn.readline(timeout)

    result, warnings = _resumed_run(spawn, monitor, step=45, through=Watched())
    assert result.resets == 1, warnings
    assert compacted[0], "the filesystem did not compact before the reset"
    assert result.trace() == uninterrupted.trace()
    assert result.champion == uninterrupted.champion
    assert result.hall_of_fame == uninterrupted.hall_of_fame


@needs_qemu
@pytest.mark.parametrize("algorithm,hall", [("o", 1), ("r", MAX_HALL)])
def test_the_board_boots_into_the_runs_the_link_allows(hex_file, algorithm, hall):
    # INIT resets the board, which makes the run at boot: its smallest and largest
    # halls of fame, for either algorithm, boot and answer
    with emulated(hex_file) as link:
        _until_hello(link)
        restart = "-" if algorithm == "o" else "7"
        link.inner.write(frame(f"INIT mb3 8 2 {algorithm} 0 0 75bcd15 {hall} 2 2 {restart}"))
        lines = [parse(link.inner.readline(20.0)) for _ in range(2)]
        assert [f[:3] for f in lines if f] == [["READY", "0", "0"]], lines
        link.inner.write(frame("FINISH"))
        assert parse(link.inner.readline(20.0))[:2] == ["FINAL", "0"]


def _until_hello(link):
    """Read the board's lines until its HELLO (the link installs its files first)."""
    while not link.compact:
        link.readline(30.0)


def _scripted_value(slot):
    """The speed that makes the scripted fitness of `slot` (on the board's 2**-14 grid)."""
    return ((slot * 7919) % 97 + 1) / 128.0


@needs_qemu
def test_the_board_takes_the_cores_decisions_on_a_scripted_fitness(hex_file):
    # Readings 1 and no turn: each scored step adds the slot's speed, so that a slot's
    # fitness depends only on the slot. The board counts in its 30-bit floats, the core in
    # doubles: same events slot by slot, genomes equal within single precision.
    slots, rec, ev, seed = 40, 2, 3, 11
    core = RestartOnline(seed=seed, restart_after=3, hall_of_fame_size=3)
    lines = []

    def ask(payload):
        link.inner.write(frame(payload))
        while True:
            fields = parse(link.inner.readline(20.0))
            if fields and fields[0] != "HELLO":
                return fields

    with emulated(hex_file) as link:
        _until_hello(link)
        assert ask(f"INIT mb3 8 2 r 0 0 {seed:x} 3 {rec} {ev} 3")[0] == "READY"
        length = rec + ev
        genome = core.ask()
        for step in range(slots * length + 1):
            moved = step - 1  # the move this step scores
            v = _scripted_value(moved // length) if moved % length >= rec else 0.0
            answer = ask(f"STEP {step} " + fixed(1.0) * 8 + fixed(v) + fixed(0.0))
            if answer[0] == "END":
                slot = moved // length
                fitness = ev * _scripted_value(slot)
                kind = core.candidate_kind
                event = core.tell(fitness)
                lines.append((slot, KINDS[answer[3]], EVENTS[answer[4]]))
                assert (KINDS[answer[3]], EVENTS[answer[4]]) == (kind, event), f"slot {slot}"
                assert math.isclose(single(answer[5]), fitness, rel_tol=1e-5)
                assert math.isclose(single(answer[6]), core.sigma, rel_tol=1e-5)
                assert int(answer[7]) == core.reevaluations
                genome = core.ask()
                answer = parse(link.inner.readline(20.0))
            assert answer[0] == "OUT", answer
            for j in range(2):
                want = math.tanh(sum(genome[9 * j : 9 * j + 9]))
                assert abs(single(answer[3 + j]) - want) < 1e-4, f"step {step}"
        final = ask("FINISH")
        while final[0] == "HOF":
            final = parse(link.inner.readline(20.0))
        assert final[0] == "FINAL"
    core.finish()
    assert len(lines) == slots and {e for _, _, e in lines} >= {"adopted", "restart"}
    assert all(abs(single(t) - g) < 1e-4 for t, g in zip(final[5:], core.champion, strict=True))
