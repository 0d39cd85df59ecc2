"""An OS file lock on an experiment's folder, held by the one process that writes it.

`flock` on the folder itself (no lock file to leave behind): the kernel drops the lock when
the process ends, however it ends, so a killed run never leaves a stale lock.
"""

from __future__ import annotations

import os
from pathlib import Path

from embevo.errors import EmbevoError


class FolderLock:
    """An exclusive lock on `folder`; refused at once with a clear message if held elsewhere,
    naming `resume`, the command that goes on once the other process ends (default
    `embevo run --resume FOLDER`)."""

    def __init__(self, folder: str | Path, resume: str | None = None) -> None:
        import fcntl

        self.folder = Path(folder)
        self._fd: int | None = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            self._fd = None
            raise EmbevoError(
                f"{self.folder}: another embevo process is writing this experiment "
                "(its folder is locked); wait for it to end or stop it, then "
                f"`{resume or f'embevo run --resume {self.folder}'}`"
            ) from None

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the only descriptor drops the lock
            self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None
