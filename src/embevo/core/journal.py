# ruff: noqa: UP031, SIM105, SIM115
# (MicroPython: no contextlib, and %-formatting is the cheapest on its heap.)
"""A slot journal: a run's parameters, then the fitness of every slot, in a file.

The core is deterministic: an algorithm built with the same parameters and told the same
fitnesses is in the same state, bit for bit. So `replay` rebuilds a run from its journal
with the algorithm's own ask/tell. A board that journals every slot can resume after a
reset, and it never holds a state dict or the checkpoint module in its heap.
"""

# The file is text, one line per record, each line "<payload>*<crc32 of payload as 8 hex
# digits>\n": first the header (the run's parameters, a text the caller chooses, without
# "*" or a newline), then one fitness per slot as the 16 hex digits of its little-endian
# double (the exact bits; decimal text would not round-trip on MicroPython).
#
# Append-only: `append` adds one 26-byte line per slot, whatever the slot's index, so the
# flash wears by a constant per slot. `start` writes a new journal's header to
# `path + ".tmp"` and renames it onto `path` (on a filesystem whose rename will not replace
# a file, the old journal is removed first, and a reader that finds no `path` takes the
# complete ".tmp" and finishes the rename). A reset in the middle of an append leaves a torn last line: its CRC
# fails, and `replay` drops it (a bad line before the last is corruption, and an error).
# `replay` reads each line once; when it must drop lines (a torn one, or slots the host
# never logged) it copies the kept ones to a new journal the same way as `start`.

import binascii
import os
import struct


def _line(payload):
    return "%s*%08x\n" % (payload, binascii.crc32(payload.encode()) & 0xFFFFFFFF)


def _good(line):
    # The payload of a complete journal line with a right CRC, else None.
    star = line.rfind("*")
    if star < 0 or _line(line[:star]) != line:
        return None
    return line[:star]


def _open(path):
    try:
        return open(path)
    except OSError:
        pass
    try:  # a rename that removed the old journal first, then stopped: finish it
        os.rename(path + ".tmp", path)
        return open(path)
    except OSError:
        return None


def start(path, header, keep=None):
    """A new journal of run `header` (the first `keep` fitness lines of `path`'s, if any)."""
    temporary = path + ".tmp"
    old = None if keep is None else _open(path)
    out = open(temporary, "w")
    try:
        out.write(_line(header))
        if old is not None:
            old.readline()
            for _ in range(keep):
                out.write(old.readline())
    finally:
        out.close()
        if old is not None:
            old.close()
    try:
        os.rename(temporary, path)
    except OSError:  # a filesystem whose rename does not replace
        try:
            os.remove(path)
        except OSError:
            pass
        os.rename(temporary, path)


def append(path, fitness):
    """Add one slot's fitness to the journal (a constant 26 bytes, whatever the slot)."""
    f = open(path, "a")
    try:
        f.write(_line(binascii.hexlify(struct.pack("<d", fitness)).decode()))
    finally:
        f.close()


def replay(path, header, algorithm, slots=None):
    """Tell `algorithm` (new, built with the run's parameters) the first `slots` fitnesses
    (None: all) of the journal of run `header`, then drop any later ones from the journal
    (and a torn last line); returns how many it told.

    Raises ValueError if the journal is of another run, holds fewer slots, or is corrupted.
    """
    f = _open(path)
    if f is None:
        raise ValueError("no journal %s" % path)
    k = 0
    text = ""
    try:
        if _good(f.readline()) != header:
            raise ValueError("journal %s is of another run (or its header is corrupted)" % path)
        line = f.readline()
        while line and (slots is None or k < slots):
            text = _good(line)
            line = f.readline()
            if text is None or len(text) != 16:
                if line:
                    raise ValueError("journal %s line %d is corrupted" % (path, k + 2))
                break  # a torn last line: the slot it was writing never ended
            algorithm.ask()
            algorithm.tell(struct.unpack("<d", binascii.unhexlify(text))[0])
            k += 1
    finally:
        f.close()
    if slots is not None and k < slots:
        raise ValueError("journal %s holds %d slots, not %d" % (path, k, slots))
    if line or text is None:
        start(path, header, k)  # drop what follows the slots kept
    return k


def remove(path):
    """Delete the journal (a finished run has nothing to resume)."""
    for name in (path, path + ".tmp"):
        try:
            os.remove(name)
        except OSError:
            pass
