# ruff: noqa: UP031, SIM105, SIM115
# (MicroPython: no contextlib, and %-formatting is the cheapest on its heap.)
# embevo hardware-in-the-loop: the board side (shipped as main.py by `embevo firmware`).
#
# Runs the on-board core (embevo.core) under MicroPython (or CPython) and speaks the line
# protocol of docs/hil-protocol.md on stdin/stdout (the USB serial line of a board):
# lines "<payload>*<crc32 hex>\n", floats as 16 hex digits of a little-endian double.
# After every slot the adapter's state is written to CHECKPOINT (a temporary file, then a
# rename); after a reset the board says HELLO again and an "INIT ... resume" goes on from
# that checkpoint. Plain MicroPython: no typing, no dataclasses, no f-strings.
import binascii
import gc
import json
import os
import struct
import sys

VERSION = 1
CHECKPOINT = "hil_state.json"
TEMPORARY = "hil_state.tmp"
ADAPTER_KEYS = ("recovery_steps", "evaluation_steps", "recovery")


def crc(data):
    return "%08x" % (binascii.crc32(data) & 0xFFFFFFFF)


def send(payload):
    sys.stdout.write(payload + "*" + crc(payload.encode()) + "\n")
    try:
        sys.stdout.flush()
    except AttributeError:
        pass


def hexd(x):
    return binascii.hexlify(struct.pack("<d", x)).decode()


def unhexd(text):
    if len(text) != 16:
        raise ValueError("bad float " + text)
    return struct.unpack("<d", binascii.unhexlify(text))[0]


def param(text):
    if text == "-":
        return None
    if len(text) == 17 and text[0] == "f":
        return unhexd(text[1:])
    body = text[1:] if text[0] == "-" else text
    if body.isdigit():
        return int(text)
    return text


def algorithm_classes():
    from embevo.core.online import OnePlusOneOnline, RestartOnline

    return {"online": OnePlusOneOnline, "restart": RestartOnline}


def remove(path):
    try:
        os.remove(path)
    except OSError:
        pass


def load_checkpoint():
    try:
        f = open(CHECKPOINT)
    except OSError:
        return None
    try:
        return json.load(f)
    except ValueError:
        return None
    finally:
        f.close()


def save_checkpoint(record):
    f = open(TEMPORARY, "w")
    try:
        json.dump(record, f)
    finally:
        f.close()
    try:
        os.rename(TEMPORARY, CHECKPOINT)
    except OSError:  # some filesystems do not rename onto an existing file
        remove(CHECKPOINT)
        os.rename(TEMPORARY, CHECKPOINT)


class Board:
    def __init__(self):
        self.adapter = None
        self.config = None
        self.n_inputs = 0
        self.kind = None  # the candidate kind of the running slot
        self.cache = []  # the answer lines to the last step (resent if it is asked again)
        self.readings = []

    def init(self, fields):
        if len(fields) < 5 or fields[0] != str(VERSION):
            send("ERR protocol version mismatch: this board speaks version %d" % VERSION)
            return
        from embevo.core.adapter import OnlineAdapter
        from embevo.core.controller import Perceptron

        n_in = int(fields[1])
        n_out = int(fields[2])
        name = fields[3]
        mode = fields[4]
        config = " ".join([fields[k] for k in range(len(fields)) if k != 4])
        self.adapter = None
        self.cache = []
        gc.collect()
        classes = algorithm_classes()
        if name not in classes:
            send("ERR unknown algorithm " + name)
            return
        self.n_inputs = n_in
        self.readings = [0.0] * n_in
        if mode == "resume":
            record = load_checkpoint()
            if record is None or record.get("config") != config:
                send("ERR no checkpoint of this run on the board")
                return
            self.adapter = OnlineAdapter.from_state_dict(
                record["state"], Perceptron(n_in, n_out), classes
            )
            record["state"] = None
            self.config = config
            self.kind = record["kind"]
            steps = self.adapter.steps
            out = "OUT %d %d %s" % (steps - 1, self.adapter.algorithm.slots, record["out"])
            self.cache = [record["end"], out]
            send(record["end"])
            send("READY %d %d %s" % (self.adapter.algorithm.slots, steps, record["out"]))
            return
        if mode != "new":
            send("ERR unknown INIT mode " + mode)
            return
        remove(CHECKPOINT)
        algo_params = {}
        adapter_params = {}
        for k in range(5, len(fields)):
            key, _, value = fields[k].partition("=")
            if key in ADAPTER_KEYS:
                adapter_params[key] = param(value)
            else:
                algo_params[key] = param(value)
        algorithm = classes[name](**algo_params)
        self.adapter = OnlineAdapter(algorithm, Perceptron(n_in, n_out), **adapter_params)
        self.config = config
        self.kind = None
        send("READY 0 0")

    def step(self, fields):
        adapter = self.adapter
        if adapter is None:
            send("ERR STEP before INIT")
            return
        k = int(fields[0])
        if k == adapter.steps - 1 and self.cache:
            for line in self.cache:
                send(line)
            return
        if k != adapter.steps or len(fields) != self.n_inputs + 3:
            send("NAK expected step %d" % adapter.steps)
            return
        readings = self.readings
        for i in range(self.n_inputs):
            readings[i] = unhexd(fields[1 + i])
        v = unhexd(fields[self.n_inputs + 1])
        w = unhexd(fields[self.n_inputs + 2])
        outputs = adapter.step(readings, v, w)
        algorithm = adapter.algorithm
        out = "OUT %d %d" % (k, algorithm.slots)
        text = " ".join([hexd(o) for o in outputs])
        out = out + " " + text
        if adapter.slot_ended:
            fit = algorithm.champion_fitness
            end = "END %d %d %s %s %s %s %d %s" % (
                k,
                algorithm.slots - 1,
                self.kind,
                adapter.last_event,
                hexd(adapter.last_fitness),
                hexd(algorithm.sigma),
                algorithm.reevaluations,
                "-" if fit is None else hexd(fit),
            )
            self.kind = algorithm.candidate_kind
            self.cache = [end, out]
            gc.collect()
            record = {
                "config": self.config,
                "state": adapter.state_dict(),
                "kind": self.kind,
                "out": text,
                "end": end,
            }
            save_checkpoint(record)
            record = None
            gc.collect()
            send(end)
        else:
            if self.kind is None:
                self.kind = algorithm.candidate_kind
            self.cache = [out]
        send(out)

    def finish(self):
        adapter = self.adapter
        if adapter is None:
            send("ERR FINISH before INIT")
            return
        algorithm = adapter.algorithm
        algorithm.finish()
        for entry in algorithm.hall_of_fame:  # best first, at most hall_of_fame_size
            genes = " ".join([hexd(g) for g in entry.genome])
            send(
                "HOF %s %d %d %s %s"
                % (hexd(entry.score), entry.evaluations, entry.adopted_at, entry.ended_by, genes)
            )
        fit = algorithm.champion_fitness
        genes = " ".join([hexd(g) for g in algorithm.champion])
        send("FINAL %d %s %s" % (algorithm.slots, "-" if fit is None else hexd(fit), genes))
        remove(CHECKPOINT)
        self.adapter = None

    def handle(self, line):
        line = line.rstrip("\r\n")
        star = line.rfind("*")
        if star < 0 or crc(line[:star].encode()) != line[star + 1 :]:
            send("NAK corrupted line")
            return
        fields = line[:star].split(" ")
        kind = fields[0]
        if kind == "STEP":
            self.step(fields[1:])
        elif kind == "INIT":
            self.init(fields[1:])
        elif kind == "FINISH":
            self.finish()
        elif kind == "HELLO":  # the host asks who is there (it opened the line late)
            send("HELLO %d embevo" % VERSION)
        else:
            send("NAK unknown message")


def main():
    board = Board()
    send("HELLO %d embevo" % VERSION)
    while True:
        line = sys.stdin.readline()
        if not line:
            break
        if not line.strip():
            continue
        try:
            board.handle(line)
        except Exception as error:  # a bad line must not kill the board
            text = str(error).replace("*", " ").replace("\n", " ")
            send("ERR " + type(error).__name__ + ": " + text[:200])


main()
