"""No process outlives its command, however the command ends (kill -9 included).

- embevo's own workers (`run --jobs N`, the sweep's and reproduce's process pool) ask the
  kernel to kill them when their parent dies (Linux `PR_SET_PDEATHSIG`), ignore Ctrl-C
  (the parent stops them), and check before each write that their parent is still the one
  that started them: none writes a result after the main process died.
- Processes embevo does not start itself (a local Ray's servers, agents and workers; the
  board process of `embevo hil --spawn`) are watched by a *reaper*: a small process that
  holds the read end of a pipe whose write end only the command holds. When the command
  ends, however it ends, the kernel closes that end; the reaper then kills every process
  the command started, and the ones those started: those it has noted while the command
  ran, and those whose environment carries the command's tag (`EMBEVO_REAPED_WITH`, which
  every process the command starts inherits, even one adopted by another parent since).
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

PR_SET_PDEATHSIG = 1
_parent: int | None = None  # in a worker: the pid of the process that started it
_reaper: subprocess.Popen | None = None  # in a command: its reaper
TAG = "EMBEVO_REAPED_WITH"  # in the environment of every process a reaped command starts


def _prctl() -> Any:
    """libc's prctl, or None where there is none (not Linux: the parent checks still hold)."""
    try:
        import ctypes

        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


def die_with_parent(parent: int) -> None:
    """Make this process die with `parent` (its parent), kill -9 of the parent included;
    exit at once if the parent has already gone."""
    global _parent
    prctl = _prctl()
    if prctl is not None:
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    _parent = parent
    check_parent()  # the parent died before the line above


def child_dies_with_us() -> Any:
    """A `preexec_fn` for a child that is not Python of ours (QEMU, say): it dies with this
    process, or exits at once if this process has gone. prctl is looked up here, before
    the fork, since the child may import nothing between fork and exec."""
    parent = os.getpid()
    prctl = _prctl()

    def preexec() -> None:
        if prctl is not None:
            prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:
            os._exit(1)

    return preexec


# The cyclic collector's first threshold in embevo's commands and workers (Python's: 700).
# A run allocates hundreds of thousands of small objects (rows, genomes, states) that live
# until a chunk or a validation is written; at 700 the collector scans the whole heap (the
# numba, NumPy and matplotlib modules' objects) every few thousand rows: `embevo reproduce`
# spent about 1 s of its 19 s of CPU collecting, 0.1 s at this threshold.
GC_FIRST_THRESHOLD = 50_000


def fewer_collections() -> tuple[int, ...]:
    """Collect cyclic garbage every GC_FIRST_THRESHOLD allocations (the other thresholds
    kept); returns the thresholds it replaced. Only when to collect changes: results do not."""
    before = gc.get_threshold()
    gc.set_threshold(GC_FIRST_THRESHOLD, *before[1:])
    return before


def worker_init(parent: int) -> None:
    """The initializer of a worker process: it dies with its parent and leaves Ctrl-C and
    SIGTERM to it (the parent stops its workers and says how to go on); it collects
    garbage as the commands do (`fewer_collections`)."""
    die_with_parent(parent)
    fewer_collections()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


TRACKER_QUIET = "ignore:resource_tracker:UserWarning"


def quiet_tracker() -> None:
    """Before multiprocessing's resource tracker starts: after a kill -9 of this process,
    it frees the queues' semaphores (as it should) without a warning about them on the
    terminal. It takes the interpreter's -W options from sys.warnoptions."""
    if TRACKER_QUIET not in sys.warnoptions:
        sys.warnoptions.append(TRACKER_QUIET)


_STDLIB_START = "from multiprocessing.spawn import spawn_main; spawn_main("


@contextlib.contextmanager
def spawning() -> Iterator[None]:
    """While this process spawns workers (multiprocessing's "spawn"): each child asks to
    die with this process first thing, before it reads what this process sends it, so that
    a kill -9 of this process while it spawns kills the child too, silently (instead of a
    child left reading a closed pipe, which prints a traceback)."""
    from multiprocessing import spawn

    original = spawn.get_command_line
    start = f"from embevo.experiment.lifecycle import spawn_main; spawn_main({os.getpid()}, "

    def command_line(**kwds: Any) -> list[str]:
        argv = original(**kwds)  # the interpreter's path may be bytes
        return [a.replace(_STDLIB_START, start) if isinstance(a, str) else a for a in argv]

    spawn.get_command_line = command_line
    try:
        yield
    finally:
        spawn.get_command_line = original


def spawn_main(parent: int, **kwds: Any) -> None:
    """A spawned child's first step (see `spawning`), then multiprocessing's own. A parent
    stopped while it sent the child its task (Ctrl-C or SIGTERM while spawning) leaves the
    child a closed pipe: it exits quietly (the target's own errors are reported apart)."""
    die_with_parent(parent)
    from multiprocessing import spawn

    try:
        spawn.spawn_main(**kwds)
    except EOFError:
        os._exit(1)


def run_as_worker(parent: int, payload: bytes, *extra: Any) -> None:
    """A worker process's entry: it dies with its parent before it imports anything heavy
    (so that a kill -9 while it starts leaves nothing), then runs the pickled
    `(function, args)` with `extra` (objects such as queues, passed by inheritance)."""
    worker_init(parent)
    import pickle

    function, args = pickle.loads(payload)
    function(*args, *extra)


def check_parent() -> None:
    """In a worker: exit at once, writing nothing more, if its parent has died."""
    if _parent is not None and os.getppid() != _parent:
        os._exit(1)


# -- the reaper -------------------------------------------------------------------------------


def reap_with_us() -> None:
    """Start this command's reaper (once): whatever this process starts from now on, and
    whatever those start, is killed when this process ends."""
    global _reaper
    if _reaper is not None or not Path("/proc/self/stat").exists():
        return
    tag = f"{os.getpid()}-{_table().get(os.getpid(), (0, '0'))[1]}"
    os.environ[TAG] = tag  # inherited by whatever this process starts, and by theirs
    _reaper = subprocess.Popen(
        [sys.executable, "-m", "embevo.experiment.lifecycle", str(os.getpid()), tag],
        stdin=subprocess.PIPE,  # its write end is ours alone (close-on-exec)
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _table() -> dict[int, tuple[int, str]]:
    """Every process: pid -> (parent pid, start time)."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(entry)] = (int(fields[1]), fields[19])  # ppid, starttime
    return out


def _below(roots: set[int], table: dict[int, tuple[int, str]]) -> dict[int, str]:
    """The descendants of `roots` (not the roots): pid -> start time."""
    children: dict[int, list[int]] = {}
    for pid, (ppid, _) in table.items():
        children.setdefault(ppid, []).append(pid)
    found: dict[int, str] = {}
    stack = list(roots)
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in found:
                found[child] = table[child][1]
                stack.append(child)
    return found


def _tagged(tag: str, pids: list[int]) -> set[int]:
    """The processes among `pids` whose environment carries this command's tag (those it
    started, and theirs, even when another parent has adopted them since)."""
    marker = f"{TAG}={tag}".encode()
    found = set()
    for pid in pids:
        try:
            if marker in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0"):
                found.add(pid)
        except OSError:  # ended, or another user's
            continue
    return found


def _reap(parent: int, tag: str = "", every: float = 0.25) -> None:
    """The reaper's loop: note the descendants of `parent` until stdin closes, then kill
    those still alive (the same processes: same start time), their descendants and every
    process that carries the command's tag."""
    import select

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C is the command's to handle
    me = os.getpid()
    known: dict[int, str] = {}
    while True:
        ready, _, _ = select.select([0], [], [], every)
        known.update(_below({parent}, _table()))
        known.pop(me, None)
        if ready and not os.read(0, 4096):
            break
    for _ in range(3):  # again for any process one of them started meanwhile
        table = _table()
        alive = {pid for pid, start in known.items() if table.get(pid, (0, ""))[1] == start}
        victims = alive | set(_below(alive, table))
        victims = (victims | (_tagged(tag, list(table)) if tag else set())) - {me}
        if not victims:
            return
        known.update(_below(alive, table))
        for pid in victims:
            with contextlib.suppress(OSError):  # ended meanwhile
                os.kill(pid, signal.SIGKILL)
        time.sleep(0.05)


if __name__ == "__main__":
    _reap(int(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "")
