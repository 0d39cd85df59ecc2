"""Ctrl-C and SIGTERM stop every command the same way, and say where the results are and
how to go on: `embevo COMMAND: interrupted; go on with embevo COMMAND --resume DIR`."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM: everything up to the last checkpoint is saved; the message says
    how to go on (`embevo.cli.main` prints it, exit code 130)."""


def line(command: str, folder: str | Path | None) -> str:
    """What an interrupted command says: the folder and the command that resumes it (just
    "interrupted" when nothing was written yet)."""
    if folder is None:
        return "interrupted; nothing was written"
    return f"interrupted; go on with embevo {command} --resume {folder}"


_where: dict[str, Any] = {}  # the folder a resume would go on from, once known


def resumable(command: str, folder: str | Path, when: Callable[[], bool] | None = None) -> None:
    """Note that `folder` holds (or, once `when()` holds, will hold) what `embevo COMMAND
    --resume FOLDER` goes on from: an interrupt from then on says so (`embevo.cli.main`)."""
    _where.update(line=line(command, folder), when=when)


def forget() -> None:
    """A new command: no folder noted yet."""
    _where.clear()


def said() -> str:
    """What an interrupted command says: the noted folder's line, else just "interrupted"."""
    when = _where.get("when")
    if "line" not in _where or (when is not None and not when()):
        return "interrupted"
    return _where["line"]


def on_terminate(signum: int, frame: Any) -> None:
    """SIGTERM, for every command: a KeyboardInterrupt, as Ctrl-C is."""
    raise KeyboardInterrupt


@contextlib.contextmanager
def stoppable(command: str, folder: Callable[[], Any] | str | Path | None) -> Iterator[None]:
    """SIGTERM stops the command as Ctrl-C does (a KeyboardInterrupt: workers stopped, the
    database closed), and either one raises `Interrupted` with `line(command, folder)`.
    `folder` may be a function, asked when the stop comes (None: nothing written yet). Each
    signal also asks the runner to stop (`request_stop`), which it checks between slots and
    pieces of a slot: a stop that some library caught while it worked still stops it."""
    from embevo.experiment.stepping import clear_stop, request_stop

    def on_signal(signum: int, frame: Any) -> None:
        request_stop()
        raise KeyboardInterrupt

    clear_stop()
    # SIGINT too: a process started in the background by a shell without job control
    # inherits SIGINT ignored, and Python keeps it so.
    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    except Interrupted:
        raise
    except KeyboardInterrupt:
        where = folder() if callable(folder) else folder
        raise Interrupted(line(command, where)) from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        clear_stop()
