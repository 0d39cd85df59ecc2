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
"""

import binascii
import subprocess
import sys
import threading
import time

fault, at = sys.argv[1], int(sys.argv[2])
argv = sys.argv[sys.argv.index("--") + 1 :]
out = sys.stdout.buffer
lock = threading.Lock()
done = False  # the fault happened
stalled = False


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
