# ruff: noqa: UP031, SIM105, SIM115
# (MicroPython: no contextlib, and %-formatting is the cheapest on its heap.)
"""A slot journal: a run's parameters, then the fitness of every slot, in a file.

The core is deterministic: an algorithm built with the same parameters and told the same
fitnesses is in the same state, bit for bit. So `replay` rebuilds a run from its journal
with the algorithm's own ask/tell. A board that journals every slot can resume after a
reset, and it never holds a state dict or the checkpoint module in its heap.
"""

# The file is text, one line per record, each line "<payload>*<crc32 of payload as 8 hex
# digits>": first the header (the run's parameters, a text the caller chooses, without
# "*" or a newline), then one fitness per slot as the 16 hex digits of its little-endian
# double (the exact bits; decimal text would not round-trip on MicroPython). Every write
# goes to `path + ".tmp"` first and is then renamed onto `path`. On a filesystem whose
# rename will not replace a file, the old journal is removed first, and a reader that
# finds no `path` takes the complete ".tmp". A reset in the middle of a write therefore
# leaves the last good journal.

import binascii
import os
import struct


def _line(payload):
    return "%s*%08x\n" % (payload, binascii.crc32(payload.encode()) & 0xFFFFFFFF)


def _payload(line, path, number):
    # The payload of a journal line, or a ValueError naming the file and the line.
    line = line.rstrip("\r\n")
    star = line.rfind("*")
    if star < 0 or _line(line[:star]) != line + "\n":
        raise ValueError("journal %s line %d is corrupted (bad checksum)" % (path, number))
    return line[:star]


def _open(path):
    try:
        return open(path)
    except OSError:
        pass
    try:
        return open(path + ".tmp")  # a rename that removed the old file first, then stopped
    except OSError:
        return None


def write(path, header, fitness=None, keep=None):
    """Rewrite the journal: its first `keep` slots (None: all, 0: a new run), then `fitness`."""
    temporary = path + ".tmp"
    old = None if keep == 0 else _open(path)
    out = open(temporary, "w")
    try:
        out.write(_line(header))
        if old is not None:
            old.readline()
            number = 1
            while keep is None or number <= keep:
                line = old.readline()
                if not line:
                    break
                number += 1
                out.write(line)
            old.close()
            old = None
        if fitness is not None:
            out.write(_line(binascii.hexlify(struct.pack("<d", fitness)).decode()))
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


def replay(path, header, algorithm, slots=None):
    """Tell `algorithm` (new, built with the run's parameters) the first `slots` fitnesses
    (None: all) of the journal of run `header`, then drop any later ones from the journal;
    returns how many it told.

    Raises ValueError if the journal is of another run, holds fewer slots, or is corrupted.
    """
    f = _open(path)
    if f is None:
        raise ValueError("no journal %s" % path)
    try:
        if _payload(f.readline(), path, 1) != header:
            raise ValueError("journal %s is of another run" % path)
        k = 0
        while slots is None or k < slots:
            line = f.readline()
            if not line:
                if slots is None:
                    return k
                raise ValueError("journal %s holds %d slots, not %d" % (path, k, slots))
            text = _payload(line, path, k + 2)
            if len(text) != 16:
                raise ValueError("journal %s line %d is not a fitness" % (path, k + 2))
            algorithm.ask()
            algorithm.tell(struct.unpack("<d", binascii.unhexlify(text))[0])
            k += 1
        extra = f.readline()
    finally:
        f.close()
    if extra:
        write(path, header, None, slots)
    return k


def remove(path):
    """Delete the journal (a finished run has nothing to resume)."""
    for name in (path, path + ".tmp"):
        try:
            os.remove(name)
        except OSError:
            pass
