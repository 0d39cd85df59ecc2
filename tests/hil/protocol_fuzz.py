"""Seeded fuzzing of the HIL protocol on both sides (used by test_protocol_fuzz.py and by
benchmarks/hil_fuzz.py, which runs more cases and prints the counts).

- `host_lines(rng, n)`: what a broken or lying board might send the host: random bytes,
  truncated and flipped real lines, and well-checksummed lines whose fields are nonsense
  (NaN, infinities, huge or negative numbers, wrong counts, unknown words).
- `board_lines(rng, n)`: what a broken line might bring the board: random bytes, non-UTF-8
  bytes (checksummed or not), lines of 500 to 6,000 bytes, well-checksummed garbage, and
  real INIT/STEP/FINISH/CLOSE lines (mutated or not) so that every state is reached.
- `fuzz_parser`, `fuzz_host_loop`, `fuzz_board`: run them and count what happened; anything
  but a clean outcome is counted under "tracebacks" with the input that caused it.
"""

from __future__ import annotations

import binascii
import random
import struct
import time
from collections import Counter
from typing import Any

from embevo.hil import protocol as P
from embevo.hil.host import HilHost, HilSettings, SpawnTransport

SETTINGS = HilSettings(slots=3, recovery_steps=1, evaluation_steps=2, hall_of_fame_size=2)
SPECIAL = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e308,
    -1e308,
    5e-324,
    float("nan"),
    float("inf"),
    -float("inf"),
]


def framed(payload: bytes) -> bytes:
    return payload + b"*" + b"%08x" % (binascii.crc32(payload) & 0xFFFFFFFF) + b"\n"


def hexd(x: float) -> bytes:
    return struct.pack("<d", x).hex().encode()


def field(rng: random.Random) -> bytes:
    """One field of a well-checksummed line: plausible, nonsense or malicious."""
    pick = rng.randrange(10)
    if pick < 3:
        return hexd(rng.choice(SPECIAL) if rng.random() < 0.6 else rng.uniform(-10, 10))
    if pick == 3:
        return str(rng.choice([0, 1, 2, 3, -1, 17, 10**6, 10**18, 10**30])).encode()
    if pick == 4:
        return rng.choice([b"-", b"initial", b"challenger", b"adopted", b"restart", b"end", b"x"])
    if pick == 5:
        return b"%x" % rng.getrandbits(rng.choice([8, 60, 64, 68]))
    if pick == 6:
        return bytes(rng.randrange(0x21, 0x7F) for _ in range(rng.randrange(1, 20))).replace(
            b"*", b"+"
        )
    if pick == 7:
        return b"key=" + rng.choice([b"-", b"12", b"f" + hexd(0.5), b"99999999", b"word"])
    if pick == 8:
        return b""  # an empty field (two spaces)
    return bytes(rng.randrange(0, 256) for _ in range(rng.randrange(1, 6))).replace(b"\n", b"")


def garbage(rng: random.Random, types: tuple[str, ...]) -> bytes:
    """A well-checksummed line of a known (or unknown) type with random fields."""
    type_ = rng.choice(types + ("WHAT", "", "hello"))
    fields = [field(rng) for _ in range(rng.choice([0, 1, 2, 3, 5, 8, 12, 22]))]
    return framed(b" ".join([type_.encode()] + fields))


def mutate(rng: random.Random, line: bytes) -> bytes:
    """`line` cut, with a byte changed, inserted or deleted; re-checksummed half the time."""
    body = bytearray(line.rstrip(b"\n"))
    for _ in range(rng.randrange(1, 4)):
        pos = rng.randrange(len(body) + 1)
        what = rng.randrange(4)
        if what == 0 and body:
            body[min(pos, len(body) - 1)] = rng.randrange(256)
        elif what == 1:
            body.insert(pos, rng.randrange(256))
        elif what == 2 and body:
            del body[min(pos, len(body) - 1)]
        else:
            del body[pos:]
    body = bytes(body).replace(b"\n", b" ")
    if rng.random() < 0.5 and b"*" in body:
        return framed(body[: body.rfind(b"*")])
    return body + b"\n"


def random_bytes(rng: random.Random, low: int, high: int) -> bytes:
    return bytes(rng.randrange(256) for _ in range(rng.randrange(low, high))).replace(b"\n", b"")


# --------------------------------------------------------------------------- host side


def real_board_lines(rng: random.Random) -> list[bytes]:
    genome = [rng.uniform(-4, 4) for _ in range(18)]
    return [
        P.encode("HELLO", P.PROTOCOL_VERSION, "embevo"),
        P.encode("READY", 0, 0),
        P.encode("OUT", rng.randrange(5), 0, rng.uniform(-1, 1), rng.uniform(-1, 1)),
        P.encode("END", 2, 0, "initial", "initial", 1.5, 1.0, 0, 1.5),
        P.encode("HOF", 0, 1, 1.5, 1, 0, "end", *genome),
        P.encode("FINAL", 3, 1, 1.5, *genome),
        P.encode("NORUN"),
        P.encode("CLOSED"),
        P.encode("NAK", "corrupted", "line"),
        P.encode("ERR", "ValueError:", "x"),
    ]


def host_lines(rng: random.Random, n: int) -> list[bytes]:
    out = []
    for _ in range(n):
        pick = rng.randrange(6)
        if pick == 0:
            out.append(random_bytes(rng, 0, 300) + rng.choice([b"\n", b"\r\n", b""]))
        elif pick == 1:
            out.append(mutate(rng, rng.choice(real_board_lines(rng))))
        elif pick == 2:
            out.append(random_bytes(rng, 900, 1400) + b"\n")
        else:
            out.append(garbage(rng, P.BOARD_TYPES))
    return out


def fuzz_parser(rng: random.Random, n: int) -> Counter:
    counts: Counter = Counter()
    for line in host_lines(rng, n):
        counts["inputs"] += 1
        try:
            msg = P.parse_line(line)
            assert msg.type in P.BOARD_TYPES
            counts["parsed"] += 1
        except P.ProtocolError as error:
            counts["clean errors"] += 1
            counts[f"clean error: {error.kind}"] += 1
        except Exception as error:  # noqa: BLE001 (the count to report)
            counts["tracebacks"] += 1
            counts[f"traceback: {type(error).__name__} on {line[:60]!r}"] += 1
    return counts


class ScriptedBoard:
    """A transport that says HELLO, then the given lines in order, then nothing."""

    description = "fuzzed board"

    def __init__(self, lines: list[bytes]) -> None:
        self.lines = [P.encode("HELLO", P.PROTOCOL_VERSION, "embevo")] + lines

    def write(self, data: bytes) -> None:
        pass

    def readline(self, timeout: float) -> bytes:
        if not self.lines:
            raise P.BoardTimeout("no line from the fuzzed board")
        return self.lines.pop(0)

    def close(self) -> None:
        pass


def host_script(rng: random.Random) -> list[bytes]:
    """A board session: mostly honest answers to the host's steps, with fuzz mixed in."""
    lines = [P.encode("READY", 0, 0)]
    step = 0
    for slot in range(SETTINGS.slots):
        for _ in range(SETTINGS.recovery_steps + SETTINGS.evaluation_steps):
            lines.append(P.encode("OUT", step, slot, 0.5, -0.25))
            step += 1
        lines.append(P.encode("END", step, slot, "initial", "initial", 1.0, 1.0, 0, 1.0))
    lines.append(P.encode("OUT", step, SETTINGS.slots, 0.5, 0.5))
    lines += [
        P.encode("HOF", 0, 1, 1.0, 1, 0, "end", *[0.5] * 18),
        P.encode("FINAL", 3, 1, 1.0, *[0.5] * 18),
    ]
    for _ in range(rng.randrange(1, 4)):  # the fuzz: replace, insert, garble or lie
        pos = rng.randrange(len(lines))
        pick = rng.randrange(4)
        new = host_lines(rng, 1)[0]
        if pick == 0:
            lines[pos] = new
        elif pick == 1:
            lines.insert(pos, new)
        elif pick == 2:
            lines[pos] = garbage(rng, (lines[pos].split(b" ")[0].decode("ascii", "replace"),))
        else:
            lines[pos] = lie(rng, lines[pos])
    return lines


def lie(rng: random.Random, line: bytes) -> bytes:
    """`line`, well framed, with one number made impossible or a field dropped or added."""
    parts = line.split(b"*")[0].split(b" ")
    numbers = [k for k, part in enumerate(parts) if len(part) == 16]
    pick = rng.randrange(3)
    if pick == 0 and numbers:
        value = rng.choice([float("nan"), float("inf"), -float("inf"), -1.0, 7.0, 1e308])
        parts[rng.choice(numbers)] = hexd(value)
    elif pick == 1 and len(parts) > 2:
        del parts[-1]
    else:
        parts.append(hexd(0.5))
    return framed(b" ".join(parts))


def fuzz_host_loop(rng: random.Random, n: int, time_limit: float = 5.0) -> Counter:
    counts: Counter = Counter()
    for _ in range(n):
        script = host_script(rng)
        counts["inputs"] += 1
        host = HilHost(
            ScriptedBoard(script),
            SETTINGS,
            timeout=0.001,
            retries=1,
            hello_timeout=0.01,
            warn=lambda message: None,
        )
        t0 = time.monotonic()
        try:
            host.run()
            counts["success"] += 1
        except P.ProtocolError as error:
            counts["clean errors"] += 1
            counts[f"clean error: {error.kind}"] += 1
        except Exception as error:  # noqa: BLE001 (the count to report)
            counts["tracebacks"] += 1
            counts[f"traceback: {type(error).__name__}: {error}"] += 1
        if time.monotonic() - t0 > time_limit:
            counts["hangs"] += 1
    return counts


# --------------------------------------------------------------------------- board side


def real_host_lines(rng: random.Random, step: int) -> list[bytes]:
    readings = [rng.uniform(0, 1) for _ in range(8)] + [rng.uniform(0, 1), rng.uniform(0, 1)]
    return [
        P.frame("INIT " + " ".join(SETTINGS.init_fields(0, 0))),
        P.encode("STEP", step, *readings),
        P.encode("FINISH"),
        P.encode("CLOSE"),
    ]


def board_lines(rng: random.Random, n: int) -> list[bytes]:
    """Fuzzed host lines; none is a well-formed HELLO (that is the liveness probe)."""
    out: list[bytes] = []
    step = 0
    while len(out) < n:
        pick = rng.randrange(9)
        real = real_host_lines(rng, step)
        if pick == 0:
            line = random_bytes(rng, 0, 200) + b"\n"
        elif pick == 1:
            line = framed(random_bytes(rng, 1, 100).replace(b"*", b""))  # non-UTF-8, checksummed
        elif pick == 2:
            line = random_bytes(rng, 500, 6000) + b"\n"
        elif pick == 3:
            line = garbage(rng, P.HOST_TYPES)
        elif pick == 4:
            line = mutate(rng, rng.choice(real))
        elif pick == 5:
            line = real[0]  # INIT: a fresh run
            step = 0
        else:
            line = real[1]  # the next STEP (or, after FINISH, a STEP with no run)
            step += 1
        if line.split(b"*")[0].split(b" ")[0] == b"HELLO":
            continue
        out.append(line)
    return out


def fuzz_board(
    argv: list[str], cwd: str, rng: random.Random, n: int, batch: int = 50, time_limit: float = 20.0
) -> Counter:
    """Feed a board process `n` fuzzed lines in batches, each followed by a HELLO probe that
    must be answered within `time_limit` s; every line the board sends must parse."""
    counts: Counter = Counter()
    transport = SpawnTransport(argv, cwd=cwd)
    probe = P.encode("HELLO", P.PROTOCOL_VERSION, "host")
    try:
        first = P.parse_line(transport.readline(time_limit))
        assert first.type == "HELLO"
        lines = board_lines(rng, n)
        for start in range(0, len(lines), batch):
            chunk = lines[start : start + batch]
            transport.write(b"".join(chunk) + probe)
            counts["inputs"] += len(chunk)
            deadline = time.monotonic() + time_limit
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    counts["hangs"] += 1
                    return counts
                try:
                    raw = transport.readline(left)
                except P.BoardTimeout:
                    continue
                except P.BoardClosed:
                    counts["board deaths"] += 1
                    return counts
                try:
                    msg = P.parse_line(raw)
                except P.ProtocolError:
                    counts["tracebacks"] += 1  # a line that is not the protocol's: a traceback
                    counts[f"traceback: {raw[:80]!r}"] += 1
                    continue
                if msg.type == "HELLO":
                    break
                counts[f"answer {msg.type}"] += 1
                if msg.type in ("NAK", "ERR"):
                    counts["clean errors"] += 1
    finally:
        transport.close()
    return counts


def summary(counts: dict[str, Any]) -> str:
    return ", ".join(f"{key} {value}" for key, value in sorted(counts.items()))
