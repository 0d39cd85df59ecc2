"""Fixtures of the experiment tests: one `reproduce --quick` over two seeds for the session."""

from __future__ import annotations

import contextlib
import fcntl
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import pytest

from embevo.cli.main import main


class Made(NamedTuple):
    """A command's arguments (after `embevo`, before `--out`) and the folder it wrote."""

    args: list[str]
    out: Path


@contextlib.contextmanager
def session_folder(
    factory: pytest.TempPathFactory, worker_id: str, name: str
) -> Iterator[tuple[Path, bool]]:
    """`name`'s folder, shared by the session's xdist workers, held under a lock: (folder,
    whether it still has to be made). Without xdist, a folder of this session alone."""
    if worker_id == "master":
        yield factory.mktemp(name), True
        return
    root = factory.getbasetemp().parent  # the session's, above each worker's own
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        folder = root / name
        done = folder / ".made"
        yield folder, not done.exists()
        done.touch()


@pytest.fixture(scope="session")
def quick_reproduce(tmp_path_factory: pytest.TempPathFactory, worker_id: str) -> Made:
    """`embevo reproduce --quick --seeds 2 --jobs 2`, run once per session (read its folder
    only: copy it to change it)."""
    args = ["reproduce", "--quick", "--seeds", "2", "--jobs", "2"]
    with session_folder(tmp_path_factory, worker_id, "quick-reproduce") as (folder, make):
        if make:
            assert main([*args, "--out", str(folder / "out"), "--quiet"]) == 0
    return Made(args, folder / "out")
