"""Export an experiment's tables to CSV (stdlib) or Parquet (pyarrow), for pandas and polars.

Rows go out in their natural key's order (so the same experiment exports byte-identical
files whatever the processes or backend that ran it), streamed from the database in
batches (memory stays small on a million-slot experiment). The files are written into a
temporary folder and moved into place only when all of them are complete: an export that
fails leaves nothing half-written.

A reproduce or sweep folder exports as one table of each kind over all its experiments
(those with a database so far), each row led by the experiment's root `seed` (and, in a
sweep, its `cell` and the cell's parameters), in cell then seed order. Parquet keeps the
types: integers as integers (a run's 64-bit `seed` unsigned), reals as doubles, the
genome as a list of doubles, and an empty table has the same typed columns. `load` gives
the same tables as pandas (or polars) data frames, straight from the databases.
"""

from __future__ import annotations

import csv
import shutil
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError
from embevo.experiment.schema import decode_genome
from embevo.experiment.store import Store

TABLES = ("runs", "slots", "hall_of_fame", "validation", "lineage")
BATCH = 50_000  # rows read at once
# Columns whose SQLite text holds something typed: a run's seed (an unsigned 64-bit
# integer, stored as text as SQLite's integers are signed) and the genome (float64 bytes,
# or JSON text: `schema.decode_genome`; a CSV gets its JSON text).
_UNSIGNED = {("runs", "seed")}
_GENOMES = {("hall_of_fame", "genome")}


@dataclass(frozen=True)
class Member:
    """One experiment of an export: its folder and the values its rows are led by."""

    folder: Path
    lead: dict[str, Any]  # column -> value ({} for a lone experiment)


def members(folder: Path) -> tuple[list[Member], dict[str, str]]:
    """The experiments under `folder` with their leading values, and those columns' kinds
    ('int', 'float', 'str', 'bool'): one member for an experiment folder, one per (cell,
    seed) with a database so far for a reproduce or sweep folder."""
    from embevo.experiment import sweep as sets

    folder = Path(folder)
    if not (folder / sets.PLAN).exists():
        return [Member(folder, {})], {}
    plan = sets.load_plan(folder)
    grid = list(plan.get("grid") or {})
    kinds = {"seed": "int"}
    if plan.get("kind") == "sweep":
        kinds["cell"] = "int"
        for key in grid:
            kinds[key] = _kind([cell["params"][key] for cell in plan["cells"]], key)
    found = []
    for task in sets.tasks_of(folder, plan):
        if not (Path(task.folder) / sets.DB_NAME).is_file():
            continue
        lead: dict[str, Any] = {"seed": task.seed}
        if "cell" in kinds:
            lead["cell"] = task.cell
            lead.update({key: plan["cells"][task.cell]["params"][key] for key in grid})
        found.append(Member(Path(task.folder), lead))
    if not found:
        raise EmbevoError(f"{folder}: none of its experiments has started yet (no {sets.DB_NAME})")
    return found, kinds


def _kind(values: list[Any], key: str) -> str:
    """The one column type of a parameter's values across cells (ints with floats: float)."""
    types = {type(v) for v in values}
    if types <= {bool}:
        return "bool"
    if types <= {int}:
        return "int"
    if types <= {int, float}:
        return "float"
    return "str"


def _columns(store: Store, name: str) -> list[tuple[str, str]]:
    """(column, declared SQLite type) of a table, in its order."""
    return [(r[1], r[2].upper()) for r in store.db.execute(f"PRAGMA table_info({name})")]


def _arrow_type(table: str, column: str, declared: str) -> Any:
    import pyarrow as pa

    if (table, column) in _UNSIGNED:
        return pa.uint64()
    if (table, column) in _GENOMES:
        return pa.list_(pa.float64())
    if "INT" in declared:
        return pa.int64()
    if "REAL" in declared:
        return pa.float64()
    return pa.string()


_LEAD_TYPES = {"int": "int64", "float": "float64", "str": "string", "bool": "bool_"}


def arrow_schema(store: Store, name: str, kinds: dict[str, str]) -> Any:
    """The typed schema of table `name`, led by the export's leading columns."""
    import pyarrow as pa

    fields = [pa.field(column, getattr(pa, _LEAD_TYPES[kind])()) for column, kind in kinds.items()]
    columns = _columns(store, name)
    names = _names([c for c, _ in columns], kinds)
    fields += [
        pa.field(n, _arrow_type(name, c, t)) for n, (c, t) in zip(names, columns, strict=True)
    ]
    return pa.schema(fields)


def _names(columns: list[str], kinds: dict[str, str]) -> list[str]:
    """A table's column names beside the leading ones: the runs' own `seed` (of the run's
    generator) is `run_seed` where the experiment's root `seed` leads the row."""
    return [f"run_{c}" if c in kinds else c for c in columns]


def _typed(table: str, column: str, values: tuple, where: Path) -> list[Any]:
    """A column's values as the schema types them (the seed and the genome parsed)."""
    try:
        if (table, column) in _UNSIGNED:
            return [None if v is None else int(v) for v in values]
        if (table, column) in _GENOMES:
            return [None if v is None else [float(g) for g in decode_genome(v)] for v in values]
    except (ValueError, TypeError) as error:
        raise EmbevoError(
            f"{where}: column {table}.{column} holds a value that is not "
            f"{'an integer' if (table, column) in _UNSIGNED else 'a JSON list of numbers'} ({error})"
        ) from None
    return list(values)


def arrow_batches(store: Store, name: str, member: Member, schema: Any) -> Iterator[Any]:
    """Table `name` of one experiment as record batches of `schema`, `BATCH` rows at a time."""
    import pyarrow as pa

    columns, batches = store.table_batches(name, BATCH, raw=True)
    lead = list(member.lead.values())
    types = [f.type for f in schema]
    for rows in batches:
        values = [[v] * len(rows) for v in lead]
        values += [
            _typed(name, c, v, store.path)
            for c, v in zip(columns, zip(*rows, strict=True), strict=True)
        ]
        arrays = [pa.array(v, type=t) for v, t in zip(values, types, strict=True)]
        yield pa.RecordBatch.from_arrays(arrays, schema=schema)


def _check_parquet() -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise EmbevoError("--format parquet needs pyarrow: pip install 'embevo[parquet]'") from None


def export(store: Store, folder: Path, fmt: str) -> list[Path]:
    """The tables of one experiment (an open store) into `folder`."""
    return _export([Member(store.folder, {})], {}, folder, fmt, stores={store.folder: store})


def export_folder(source: Path, folder: Path, fmt: str) -> list[Path]:
    """The tables of an experiment, reproduce or sweep folder `source` into `folder`."""
    found, kinds = members(source)
    return _export(found, kinds, folder, fmt)


def _open(member: Member, stores: dict[Path, Store]) -> tuple[Store, bool]:
    """The member's store (one already open, or opened here: then True, to be closed)."""
    if member.folder in stores:
        return stores[member.folder], False
    store = Store(member.folder)
    try:
        store.config()  # a database that holds no experiment is refused, naming it
    except EmbevoError:
        store.close()
        raise
    return store, True


def _export(
    found: list[Member],
    kinds: dict[str, str],
    folder: Path,
    fmt: str,
    *,
    stores: dict[Path, Store] | None = None,
) -> list[Path]:
    if fmt not in ("csv", "parquet"):
        raise EmbevoError(f"--format must be csv or parquet, got {fmt!r}")
    if fmt == "parquet":
        _check_parquet()
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EmbevoError(f"--out {folder}: is a file, not a folder")
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".export-", dir=folder.parent))
    try:
        for name in TABLES:
            path = staging / f"{name}.{fmt}"
            if fmt == "csv":
                _write_csv(path, name, found, kinds, stores or {})
            else:
                _write_parquet(path, name, found, kinds, stores or {})
        folder.mkdir(exist_ok=True)
        written = []
        for name in TABLES:
            target = folder / f"{name}.{fmt}"
            (staging / target.name).replace(target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_csv(
    path: Path, name: str, found: list[Member], kinds: dict[str, str], stores: dict
) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        for k, member in enumerate(found):
            store, close = _open(member, stores)
            try:
                columns, batches = store.table_batches(name, BATCH)
                if k == 0:
                    writer.writerow([*kinds, *_names(columns, kinds)])
                lead = tuple(member.lead.values())
                for rows in batches:
                    writer.writerows(lead + row for row in rows) if lead else writer.writerows(rows)
            finally:
                if close:
                    store.close()


def _write_parquet(
    path: Path, name: str, found: list[Member], kinds: dict[str, str], stores: dict
) -> None:
    import pyarrow.parquet as pq

    writer: Any = None
    try:
        for member in found:
            store, close = _open(member, stores)
            try:
                schema = arrow_schema(store, name, kinds)
                if writer is None:
                    writer = pq.ParquetWriter(path, schema)
                for batch in arrow_batches(store, name, member, schema):
                    writer.write_batch(batch)
            finally:
                if close:
                    store.close()
    finally:
        if writer is not None:
            writer.close()


def load(
    folder: str | Path, *, tables: tuple[str, ...] = TABLES, frames: str = "pandas"
) -> dict[str, Any]:
    """The tables of an experiment, reproduce or sweep folder as data frames, by name.

    `frames` is "pandas" (the default) or "polars" (if installed); the columns and types
    are those of a Parquet export (`embevo export DIR --format parquet`), read straight
    from the databases."""
    import pyarrow as pa

    if frames not in ("pandas", "polars"):
        raise EmbevoError(f"frames must be 'pandas' or 'polars', got {frames!r}")
    unknown = [t for t in tables if t not in TABLES]
    if unknown:
        raise EmbevoError(f"unknown tables {unknown} (the tables: {', '.join(TABLES)})")
    if frames == "polars":
        try:
            import polars
        except ImportError:
            raise EmbevoError("frames='polars' needs polars: pip install polars") from None
    else:
        try:
            import pandas  # noqa: F401
        except ImportError:
            raise EmbevoError("embevo.load needs pandas: pip install pandas") from None
    found, kinds = members(Path(folder))
    parts: dict[str, list[Any]] = {name: [] for name in tables}
    schemas: dict[str, Any] = {}
    for member in found:
        store, _ = _open(member, {})
        with store:
            for name in tables:
                schemas[name] = arrow_schema(store, name, kinds)
                parts[name] += arrow_batches(store, name, member, schemas[name])
    out = {}
    for name in tables:
        table = pa.Table.from_batches(parts[name], schema=schemas[name])
        out[name] = polars.from_arrow(table) if frames == "polars" else _pandas(table)
    return out


def _pandas(table: Any) -> Any:
    """An Arrow table as a pandas frame whose integer columns stay integers where some
    values are missing (pandas' nullable Int64 and UInt64), not floats."""
    import pandas as pd
    import pyarrow as pa

    nullable = {pa.int64(): pd.Int64Dtype(), pa.uint64(): pd.UInt64Dtype()}
    return table.to_pandas(types_mapper=nullable.get)
