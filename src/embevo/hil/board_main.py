# ruff: noqa: UP031, SIM105
# (MicroPython: no contextlib, and %-formatting is the cheapest on its heap.)
# embevo hardware-in-the-loop: the board side (shipped as main.py by `embevo firmware`).
#
# Runs the on-board core (embevo.core) under MicroPython (or CPython) and speaks the line
# protocol of docs/hil-protocol.md (version 4) on stdin/stdout (the USB serial line of a
# board): lines "<payload>*<crc32 hex>\n", floats as 16 hex digits of a little-endian double.
# INIT names the run: the algorithm and its parameters, the sensor count, the controller
# (perceptron, mlp, elman and its hidden layers), so that any robot's run fits.
# After every slot the board appends the slot's fitness to its journal (embevo.core.journal:
# one line of 26 bytes per slot). After a reset the board says HELLO again. An INIT that
# names a slot count S > 0 then rebuilds the algorithm by replaying the journal's first S
# fitnesses through ask/tell, exact because the core is deterministic. That way no state
# dict and no checkpoint module ever sit in the board's heap. FINISH keeps the journal and
# may be asked again (the same HOF lines, numbered, and FINAL with their count); CLOSE,
# which the host sends once it has accepted everything FINISH sent, deletes it. A STEP or
# FINISH without a run (the board has reset) gets NORUN: the host then INITs again.
# Input is read as bytes, at most 400 a line (protocol.HOST_MAX_LINE): any bytes get a NAK
# or an ERR, never kill the board (a longer line is read to its end in pieces and refused).
# Plain MicroPython: no typing, no dataclasses, no f-strings.
import binascii
import gc
import struct
import sys

from embevo.core import journal
from embevo.core.adapter import OnlineAdapter

JOURNAL = "hil_journal.txt"  # the protocol version, 4, is written out where it is used


def put(text, check=0):
    # Write part of a line; returns the running CRC-32 of the line so far. Long lines go
    # out in parts, so that no big string is ever made (a board's heap fragments).
    sys.stdout.write(text)
    return binascii.crc32(text.encode(), check)


def send(payload, check=0):
    # End the line begun with `put` (whose CRC is `check`) with `payload` and the checksum.
    check = put(payload, check) & 0xFFFFFFFF
    sys.stdout.write("*%08x\n" % check)
    try:
        sys.stdout.flush()
    except AttributeError:
        pass


def hexd(x):
    return "-" if x is None else binascii.hexlify(struct.pack("<d", x)).decode()


def unhexd(text):
    if len(text) != 16:
        raise ValueError("bad float %r" % text)
    return struct.unpack("<d", binascii.unhexlify(text))[0]


class Board:
    def __init__(self):
        self.adapter = None
        self.header = None  # the run's INIT fields but the slot and step: the journal's header
        self.offset = 0  # the step number of the adapter's first step
        self.n_inputs = 0
        self.kind = None  # the candidate kind of the running slot
        self.cache = []  # the answer lines to the last step (resent if it is asked again)
        self.readings = []
        self.finished = False  # FINISH has closed the hall of fame (it may be asked again)

    def init(self, fields):
        # INIT <version> <n_in> <n_out> <algorithm> <slots> <step> <key>=<value>...
        if len(fields) < 7 or fields[1] != "4":
            send("ERR protocol version mismatch: this board speaks version 4")
            return
        self.adapter = None
        self.cache = []
        self.finished = False
        gc.collect()
        name = fields[4]
        if name == "online":
            from embevo.core.online import OnePlusOneOnline as cls
        elif name == "restart":
            from embevo.core.online import RestartOnline as cls
        elif name == "mu-plus-one":
            from embevo.core.population import MuPlusOneOnline as cls
        else:
            raise ValueError("unknown algorithm %r" % name)
        slots = int(fields[5])
        step = int(fields[6])
        algo_params = {}
        adapter_params = {}
        kind = "perceptron"
        hidden = None
        for k in range(7, len(fields)):
            key, _, text = fields[k].partition("=")
            # A value: "-" (None), "f" + a hex double, an int, or a word.
            if text == "-":
                value = None
            elif len(text) == 17 and text[0] == "f":
                value = unhexd(text[1:])
            elif (text[1:] if text[0] == "-" else text).isdigit():
                value = int(text)
            else:
                value = text
            if key in ("recovery_steps", "evaluation_steps", "recovery"):
                adapter_params[key] = value
            elif key == "controller":
                kind = value
            elif key == "hidden":  # layer sizes joined by "_" (one layer: an int)
                hidden = [int(h) for h in str(value).split("_")]
            else:
                algo_params[key] = value
        header = " ".join(fields[1:5] + fields[7:])
        algorithm = cls(**algo_params)
        if slots == 0:
            journal.start(JOURNAL, header)  # a new run
        else:
            try:
                journal.replay(JOURNAL, header, algorithm, slots)
            except ValueError as error:
                send("ERR cannot resume at slot %d: %s" % (slots, error))
                return
        gc.collect()  # the replay's garbage, before the run's lasting objects are made
        self.n_inputs = int(fields[2])
        self.readings = [0.0] * self.n_inputs
        if kind == "perceptron":
            from embevo.core.controller import Perceptron

            controller = Perceptron(self.n_inputs, int(fields[3]))
        else:
            from embevo.core.networks import make_controller

            controller = make_controller(kind, self.n_inputs, int(fields[3]), hidden)
        self.adapter = OnlineAdapter(algorithm, controller, **adapter_params)
        self.header = header
        self.offset = step
        self.kind = None
        send("READY %d %d" % (slots, step))

    def step(self, fields):
        # STEP <k> <r_1> ... <r_n> <v> <w>
        adapter = self.adapter
        if adapter is None or self.finished:
            send("NORUN")  # no run (a reset board): the host INITs again
            return
        k = int(fields[1])
        expected = self.offset + adapter.steps
        if k == expected - 1 and self.cache:
            for line in self.cache:
                send(line)
            return
        n = self.n_inputs
        if k != expected or len(fields) != n + 4:
            send("NAK expected step %d" % expected)
            return
        readings = self.readings
        for i in range(n):
            readings[i] = unhexd(fields[2 + i])
        outputs = adapter.step(readings, unhexd(fields[n + 2]), unhexd(fields[n + 3]))
        algorithm = adapter.algorithm
        out = "OUT %d %d %s" % (k, algorithm.slots, " ".join([hexd(o) for o in outputs]))
        if adapter.slot_ended:
            end = "END %d %d %s %s %s %s %d %s" % (
                k,
                algorithm.slots - 1,
                self.kind,
                adapter.last_event,
                hexd(adapter.last_fitness),
                hexd(algorithm.sigma),
                algorithm.reevaluations,
                hexd(algorithm.champion_fitness),
            )
            self.kind = algorithm.candidate_kind
            self.cache = [end, out]
            gc.collect()
            journal.append(JOURNAL, adapter.last_fitness)
            send(end)
        else:
            if self.kind is None:
                self.kind = algorithm.candidate_kind
            self.cache = [out]
        send(out)

    def finish(self):
        # The hall of fame as HOF <i> <n> ... lines, best first, then FINAL with their count,
        # so that the host sees a line lost, repeated or out of order. Asked again (the host
        # missed a line), the board sends the same lines again.
        adapter = self.adapter
        if adapter is None:
            send("NORUN")
            return
        algorithm = adapter.algorithm
        if not self.finished:
            algorithm.finish()
            self.finished = True
        hall = algorithm.hall_of_fame  # best first, at most hall_of_fame_size
        n = len(hall)
        for i in range(n):
            entry = hall[i]
            check = put(
                "HOF %d %d %s %d %d %s"
                % (i, n, hexd(entry.score), entry.evaluations, entry.adopted_at, entry.ended_by)
            )
            for gene in entry.genome:
                check = put(" " + hexd(gene), check)
            send("", check)
        hall = entry = None
        champion = getattr(algorithm, "_champion", None)  # the array itself: no copy
        if champion is None:
            champion = algorithm.champion
        check = put("FINAL %d %d %s" % (algorithm.slots, n, hexd(algorithm.champion_fitness)))
        for gene in champion:
            check = put(" " + hexd(gene), check)
        send("", check)
        # The journal stays until CLOSE: the host may refuse the answer, or ask again.


def answer(board, line):
    # Act on one line read from the host (bytes, with its line ending).
    star = line.rfind(b"*")
    if star < 0:
        if line.strip():
            send("NAK corrupted line")
        return
    payload = line[:star]
    check = ("%08x" % (binascii.crc32(payload) & 0xFFFFFFFF)).encode()
    if check != line[star + 1 :].rstrip(b"\r\n"):
        send("NAK corrupted line")
        return
    fields = payload.decode().split(" ")
    kind = fields[0]
    if kind == "STEP":
        board.step(fields)
    elif kind == "INIT":
        board.init(fields)
    elif kind == "FINISH":
        board.finish()
    elif kind == "CLOSE":  # the host has kept the run: nothing to resume any more
        journal.remove(JOURNAL)
        send("CLOSED")
    elif kind == "HELLO":  # the host asks who is there (it opened the line late)
        send("HELLO 4 embevo")
    else:
        send("NAK unknown message")


def main():
    board = Board()
    send("HELLO 4 embevo")
    read = sys.stdin.buffer.readline
    line = None
    while True:
        try:
            # A line of at most 400 bytes ("\r\n" included), read in two pieces at most: a
            # bigger buffer would need a bigger free block of the heap.
            line = read(200)
            if not line:
                break
            if line[-1] != 10:
                line += read(200)
            if line[-1] != 10 and len(line) == 400:  # too long: skip to its end
                piece = line
                line = None
                while piece and piece[-1] != 10:
                    piece = read(200)
                send("NAK line too long")
            else:
                answer(board, line)
                line = None  # not alive while the next line is read
        except Exception as error:  # a bad line must not kill the board
            line = None
            gc.collect()
            try:  # printable ASCII (repr escapes the rest), one line, no "*", no empty field
                text = " ".join(repr(str(error)[:200])[1:-1].replace("*", "?").split()) or "-"
                send("ERR %s: %s" % (type(error).__name__, text))
            except MemoryError:
                send("ERR MemoryError")


main()
