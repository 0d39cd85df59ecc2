"""Export an experiment's tables to CSV (stdlib) or Parquet (pyarrow), for pandas and polars.

Rows go out in their natural key's order (so the same experiment exports byte-identical
files whatever the processes or backend that ran it), streamed from the database in
batches (memory stays small on a million-slot experiment). The files are written into a
temporary folder and moved into place only when all of them are complete: an export that
fails leaves nothing half-written.
"""

from __future__ import annotations

import csv
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.store import Store

TABLES = ("runs", "slots", "hall_of_fame", "validation", "lineage")
BATCH = 50_000  # rows read at once


def export(store: Store, folder: Path, fmt: str) -> list[Path]:
    if fmt not in ("csv", "parquet"):
        raise EmbevoError(f"--format must be csv or parquet, got {fmt!r}")
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise EmbevoError(
                "--format parquet needs pyarrow: pip install 'embevo[parquet]'"
            ) from None
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EmbevoError(f"--out {folder}: is a file, not a folder")
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".export-", dir=folder.parent))
    try:
        for name in TABLES:
            columns, batches = store.table_batches(name, BATCH)
            path = staging / f"{name}.{fmt}"
            if fmt == "csv":
                _write_csv(path, columns, batches)
            else:
                _write_parquet(path, columns, batches)
        folder.mkdir(exist_ok=True)
        written = []
        for name in TABLES:
            target = folder / f"{name}.{fmt}"
            (staging / target.name).replace(target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_csv(path: Path, columns: list[str], batches: Iterator[list[tuple]]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for rows in batches:
            writer.writerows(rows)


def _write_parquet(path: Path, columns: list[str], batches: Iterator[list[tuple]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    writer: Any = None
    schema = None
    try:
        for rows in batches:
            table = pa.Table.from_pylist([dict(zip(columns, r, strict=True)) for r in rows])
            if writer is None:
                schema = table.schema
                writer = pq.ParquetWriter(path, schema)
            writer.write_table(table.cast(schema))
        if writer is None:
            pq.write_table(pa.table({c: pa.array([], pa.string()) for c in columns}), path)
    finally:
        if writer is not None:
            writer.close()
