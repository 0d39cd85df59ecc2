"""A faulty line between the HIL host and a board, for the fault tests.

Usage: python fault_proxy.py FAULT STEP -- BOARD_COMMAND...
Runs the board as a child process and passes lines both ways, except once, at STEP:
  corrupt       flips a byte of the board's OUT line for STEP
  corrupt-host  flips a byte of the host's STEP line (the board answers NAK)
  drop          drops the board's OUT line for STEP
  drop-end      drops the board's first END line at or after STEP
  stall         stops passing anything from STEP on (a hung board)
  kill          kills the board (SIGKILL) on STEP and starts it again (a reset board)
  kill-after-end  drops the board's first END line at or after STEP, then kills the board
                and starts it again (a board that reset after journaling a slot the host
                never heard of)
  lie-end       the board's first END line at or after STEP says NaN fitness (well framed)
  lie-out       the board's OUT line for STEP says an output of 1e308 (well framed)
  lie-hof       the board's first HOF line says a NaN score (well framed; STEP unused)
  lie-final     the board's FINAL line lacks its last gene (well framed; STEP unused)

In-process (the fault matrix, tests/hil/test_fault_matrix.py), `LineFault(start, fault, k)`
is a transport to a board that faults the board's k-th line (from 1) as the host reads it:
`LINE_FAULTS` (drop, duplicate, corrupt, reorder, reset).
"""

import binascii
import subprocess
import sys
import threading
import time

LINE_FAULTS = ("drop", "duplicate", "corrupt", "reorder", "reset")


class LineFault:
    """A transport (`embevo.hil.host.Transport`'s methods) to the board that `start()`
    starts (a transport too), whose k-th line (from 1), as the host reads it, is:

    drop       lost
    duplicate  read twice
    corrupt    read with one byte changed (its checksum then fails)
    reorder    read after the line that follows it (if another line comes within the
               host's wait)
    reset      read, and then the board is killed and started again in its folder: the
               lines it had sent after it never arrive (a board that reset after its k-th
               line). The board's journal (a file in its folder) stays. `reset(board)`,
               if given, resets it instead (an emulated board: QEMU's system_reset) and
               returns the transport to go on with.

    `lines` counts the board's lines the host has read (the fault's line included once);
    `seen` keeps them. `k` may also be a function of the lines so far, `seen`, which says
    True at the line to fault (its position can vary with timing: a board's extra HELLO).
    """

    def __init__(self, start, fault, k, reset=None):
        if fault not in LINE_FAULTS + ("none",):
            raise ValueError(f"unknown line fault {fault!r}")
        self.start, self.fault, self.k, self.reset = start, fault, k, reset
        self.done = False
        self.board = start()
        self.description = self.board.description
        self.lines = 0
        self.seen = []
        self.queue = []  # lines to hand on before reading the board again

    def write(self, data):
        self.board.write(data)

    def readline(self, timeout):
        if self.queue:
            return self.queue.pop(0)
        line = self.board.readline(timeout)
        self.lines += 1
        self.seen.append(line)
        here = self.k(self.seen) if callable(self.k) else self.lines == self.k
        if not here or self.done or self.fault == "none":
            return line
        self.done = True
        if self.fault == "drop":
            return self.board.readline(timeout)  # (the next line, or the host's timeout)
        if self.fault == "duplicate":
            self.queue.append(line)
        elif self.fault == "corrupt":
            return flip(line)
        elif self.fault == "reorder":
            try:
                after = self.board.readline(timeout)
            except Exception:  # noqa: BLE001 (no line follows: the line comes late)
                return line
            self.queue.append(line)
            return after
        elif self.fault == "reset" and self.reset is not None:
            self.board = self.reset(self.board)
        elif self.fault == "reset":
            self.board.proc.kill()
            self.board.close()
            self.board = self.start()
        return line

    def close(self):
        self.board.close()


def step_of(line, kind):
    parts = line.split(b"*")[0].split(b" ")
    if parts[0] == kind and len(parts) > 1 and parts[1].isdigit():
        return int(parts[1])
    return None


NAN = b"000000000000f87f"  # struct.pack("<d", nan).hex()
HUGE = b"a0c8eb85f3cce17f"  # struct.pack("<d", 1e308).hex()


def reframe(parts):
    payload = b" ".join(parts)
    return payload + b"*" + b"%08x" % (binascii.crc32(payload) & 0xFFFFFFFF) + b"\n"


def lie(line):
    parts = line.split(b"*")[0].split(b" ")
    if fault == "lie-end":
        parts[5] = NAN
    elif fault == "lie-out":
        parts[3] = HUGE
    elif fault == "lie-hof":
        parts[3] = NAN
    elif fault == "lie-final":
        parts = parts[:-1]
    return reframe(parts)


def flip(line):
    return line[:4] + bytes([line[4] ^ 0x01]) + line[5:]


def pump(child):
    global done
    for line in iter(child.stdout.readline, b""):
        with lock:
            if stalled:
                continue
            if not done and fault == "kill-after-end" and (step_of(line, b"END") or -1) >= at:
                done = True
                restart()
                return
            if not done and fault in ("corrupt", "drop") and step_of(line, b"OUT") == at:
                done = True
                if fault == "drop":
                    continue
                line = flip(line)
            if not done and (
                (fault == "lie-end" and (step_of(line, b"END") or -1) >= at)
                or (fault == "lie-out" and step_of(line, b"OUT") == at)
                or (fault == "lie-hof" and line.startswith(b"HOF "))
                or (fault == "lie-final" and line.startswith(b"FINAL "))
            ):
                done = True
                line = lie(line)
            if not done and fault == "drop-end" and (step_of(line, b"END") or -1) >= at:
                done = True
                continue
            out.write(line)
            out.flush()


def start():
    child = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
    threading.Thread(target=pump, args=(child,), daemon=True).start()
    return child


def restart():
    global child
    child.kill()
    child.wait()
    child = start()


def main():
    global child, done, stalled
    child = start()
    for line in iter(sys.stdin.buffer.readline, b""):
        step = step_of(line, b"STEP")
        if not done and step == at:
            if fault == "stall":
                with lock:
                    stalled = done = True
            elif fault == "corrupt-host":
                done = True
                line = flip(line)
            elif fault == "kill":
                done = True
                with lock:
                    restart()
                continue  # the line went to the dead board
        if stalled:
            continue
        with lock:
            target = child
        try:
            target.stdin.write(line)
            target.stdin.flush()
        except OSError:
            if target is child:
                break
            # else the line went to a board killed meanwhile
    child.stdin.close()
    try:
        child.wait(timeout=5)
    except subprocess.TimeoutExpired:
        child.kill()
    time.sleep(0.05)


if __name__ == "__main__":
    fault, at = sys.argv[1], int(sys.argv[2])
    argv = sys.argv[sys.argv.index("--") + 1 :]
    out = sys.stdout.buffer
    lock = threading.Lock()
    done = False  # the fault happened
    stalled = False
    main()
