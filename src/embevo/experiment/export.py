"""Export an experiment's tables to CSV (stdlib) or Parquet (pyarrow), for pandas and polars."""

from __future__ import annotations

import csv
from pathlib import Path

from embevo.errors import EmbevoError
from embevo.experiment.store import Store

TABLES = ("runs", "slots", "hall_of_fame", "validation", "lineage")


def export(store: Store, folder: Path, fmt: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in TABLES:
        columns, rows = store.table(name)
        path = folder / f"{name}.{fmt}"
        if fmt == "csv":
            with path.open("w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(columns)
                writer.writerows(rows)
        elif fmt == "parquet":
            try:
                import pyarrow as pa
                import pyarrow.parquet as pq
            except ImportError:
                raise EmbevoError(
                    "--format parquet needs pyarrow: pip install 'embevo[parquet]'"
                ) from None
            table = (
                pa.Table.from_pylist([dict(zip(columns, r, strict=True)) for r in rows])
                if rows
                else pa.table({c: pa.array([], pa.string()) for c in columns})
            )
            pq.write_table(table, path)
        else:
            raise EmbevoError(f"--format must be csv or parquet, got {fmt!r}")
        written.append(path)
    return written
