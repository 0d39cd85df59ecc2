"""A new experiment, made whole or not at all: its folder and database with every run
registered, built under a temporary name and renamed only once complete."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.config import ExperimentConfig
from embevo.experiment.lock import FolderLock
from embevo.experiment.planning import plan_runs
from embevo.experiment.preflight import check_resources
from embevo.experiment.store import Store

_BUILDING = ".results.sqlite.building"  # the database while it is made, renamed when complete


def new_experiment(folder: Path, config: ExperimentConfig) -> Store:
    """Create the experiment's folder and database with every run registered, atomically:
    the database is built under a temporary name and renamed only once complete, so a
    start killed at any moment leaves either no experiment or a whole, resumable one. The
    returned store holds the folder's lock (a second writer is refused)."""
    from embevo import __version__

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EmbevoError(f"--out {folder}: is a file, not a folder")
    if _holds_database(folder):
        raise EmbevoError(
            f"{folder}: already holds an experiment (use `embevo run --resume {folder}`)"
        )
    refuse_foreign(folder)
    check_resources(config, folder)  # memory and disk: refused before anything is written
    plans = plan_runs(config)
    made_folder = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise EmbevoError(f"--out {folder}: cannot make the folder ({error.strerror})") from None
    lock = FolderLock(folder)
    building = folder / _BUILDING
    try:
        if _holds_database(folder):  # made meanwhile, before we held the lock
            raise EmbevoError(
                f"{folder}: already holds an experiment (use `embevo run --resume {folder}`)"
            )
        for leftover in folder.glob(_BUILDING + "*"):  # of a start killed earlier
            leftover.unlink()
        _build_database(building, config, plans, __version__)
        os.replace(building, folder / "results.sqlite")
        _sync_folder(folder)
        return Store(folder, lock=lock, config=config)  # checked: not again
    except BaseException:
        for leftover in folder.glob(_BUILDING + "*"):
            leftover.unlink()
        lock.release()
        if made_folder and not any(folder.iterdir()):
            folder.rmdir()
        raise


def refuse_foreign(folder: Path, option: str = "--out") -> None:
    """Refuse a folder that holds other files and no experiment: a new experiment goes into
    a new or empty folder (what a start killed in its creation window leaves counts as empty)."""
    if not folder.is_dir():
        return
    other = [p.name for p in folder.iterdir() if not _leftover(p)]
    if other:
        shown = ", ".join(sorted(other)[:3]) + (", ..." if len(other) > 3 else "")
        raise EmbevoError(
            f"{option} {folder}: holds other files ({shown}) and no experiment; give a new or"
            " empty folder"
        )


def _leftover(path: Path) -> bool:
    """What a start killed while it created the experiment may leave."""
    if path.name.startswith(_BUILDING) or path.name == "plan.json.tmp":
        return True
    return path.name == "results.sqlite" and path.is_file() and path.stat().st_size == 0


def _holds_database(folder: Path) -> bool:
    """Whether `folder` has a results database (an empty file, as a reader's `sqlite3.connect`
    leaves when it looks too early, is none: the rename replaces it)."""
    path = folder / "results.sqlite"
    return path.is_file() and path.stat().st_size > 0


def _build_database(
    path: Path, config: ExperimentConfig, plans: list[dict[str, Any]], version: str
) -> None:
    import sqlite3

    from embevo.experiment.schema import create_schema, register_runs

    db = sqlite3.connect(path)
    try:
        create_schema(db, wal=False)  # WAL only once renamed: its side files follow the name
        from embevo.experiment.provenance import META_KEY, record

        meta = {"config": config.to_dict(), "embevo_version": version, META_KEY: record(config)}
        register_runs(db, meta, plans)
    finally:
        db.close()
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
