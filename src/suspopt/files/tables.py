"""Tables to files and back, with their units: Parquet, CSV or JSON, written atomically.

The numerical modules return tables (pandas DataFrames, or a sweep's chunks);
this module is the one place that writes them, and :func:`read_table` reads them
back with their units.  A table is written under a temporary name beside the
target and renamed into place when complete (:func:`suspopt.files.atomic.atomic_path`),
so a failed or interrupted write leaves no partial file.  Parquet and CSV chunks
are converted and written one at a time, so memory stays bounded by one chunk
however long the table (JSON is one document: the rows are gathered first).

The format follows the file name, and the units (``df.attrs["units"]``, or
``units=``: column -> unit) travel in every format:

* ``.parquet``: each field's metadata ``{b"unit": b"N/m"}`` (what duckdb, polars
  and ``pyarrow.parquet.read_schema`` show), and the schema metadata ``b"units"``
  (JSON column -> unit) and ``b"written_by" = b"suspopt"``;
* ``.csv``: a first comment line ``# suspopt units: <one unit per column, CSV>``
  above the header (pandas: ``read_csv(path, skiprows=1)``, or ``comment="#"``);
* ``.json``: ``{"written_by": "suspopt", "version": ..., "columns": [...],
  "units": {column: unit}, "rows": [{column: value}, ...]}`` (non-finite
  numbers as null).

An existing target is replaced only when it is a table this package wrote (its
signature above); any other file, a folder or a link is refused
(:func:`table_refusal`), before anything is written.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import SuspoptError
from .atomic import WRITTEN_BY, atomic_path, to_jsonable

__all__ = ["TABLE_FORMATS", "table_format", "write_table", "read_table", "table_refusal",
           "check_table_target", "CSV_UNITS_PREFIX"]

#: File suffixes :func:`write_table` writes.
TABLE_FORMATS = (".parquet", ".csv", ".json")
#: The first line of a CSV file the package writes starts with this (the unit row follows).
CSV_UNITS_PREFIX = "# suspopt units: "


def table_format(path) -> str:
    """The format of ``path`` from its suffix (one of :data:`TABLE_FORMATS`), else SuspoptError."""
    fmt = Path(path).suffix.lower()
    if fmt not in TABLE_FORMATS:
        raise SuspoptError(f"out = {str(path)!r}: the file name must end in "
                           f"{' or '.join(TABLE_FORMATS)}")
    return fmt


def _column(pa, values):
    """A pyarrow array of one column: a pandas Categorical becomes a dictionary array."""
    codes = getattr(values, "codes", None)
    if codes is not None and hasattr(values, "categories"):
        return pa.DictionaryArray.from_arrays(pa.array(codes, type=pa.int32()),
                                              pa.array(list(values.categories)))
    return pa.array(values)


def _to_arrow(pa, chunk):
    """One chunk (pyarrow Table, pandas DataFrame or mapping name -> column) as a Table."""
    if isinstance(chunk, pa.Table):
        return chunk
    if isinstance(chunk, Mapping):
        return pa.table({name: _column(pa, v) for name, v in chunk.items()})
    if hasattr(chunk, "columns") and hasattr(chunk, "dtypes"):  # a pandas DataFrame
        return pa.Table.from_pandas(chunk, preserve_index=False)
    raise SuspoptError(f"cannot write a table chunk of type {type(chunk).__name__}; give a "
                       "DataFrame, a pyarrow Table or a mapping of columns")


def _for_csv(pa, table):
    """CSV has no dictionary type: dictionary columns are written as their values."""
    cols = [c.cast(c.type.value_type) if pa.types.is_dictionary(c.type) else c
            for c in table.columns]
    return pa.Table.from_arrays(cols, names=table.column_names)


def _shown(path) -> str:
    from ..errors import shorten

    return shorten(str(path))


def _parquet_is_ours(path: Path) -> bool:
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception:  # noqa: BLE001 - not a Parquet file: not ours
        return False
    return meta.get(b"written_by") == WRITTEN_BY.encode() or b"units" in meta


def _csv_is_ours(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(len(CSV_UNITS_PREFIX)) == CSV_UNITS_PREFIX.encode()
    except OSError:
        return False


def _json_is_ours(path: Path) -> bool:
    try:
        if path.stat().st_size > 1 << 28:
            return False
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("written_by") == WRITTEN_BY


#: How a file the package wrote is known, by suffix (a GeoJSON plan is JSON with the
#: signature; suspopt.io.geojson).
_OURS = {".parquet": _parquet_is_ours, ".csv": _csv_is_ours, ".json": _json_is_ours,
         ".geojson": _json_is_ours}


def table_refusal(path) -> str | None:
    """Why the existing ``path`` may not be replaced by a table, or None when it may.

    It may when it does not exist, or is a table this package wrote in the format of
    its name (module notes: the Parquet schema's ``written_by`` or ``units``, the CSV
    unit line, the JSON ``written_by``).  Never a folder or a link.
    """
    p = Path(path)
    if p.is_symlink():
        return f"{_shown(path)!r} is a symbolic link; give the name of a new file"
    if not p.exists():
        return None
    if not p.is_file():
        return f"{_shown(path)!r} is not a plain file; give a file name"
    if not _OURS.get(p.suffix.lower(), lambda _: False)(p):
        return (f"{_shown(path)!r} exists and suspopt did not write it (no suspopt "
                f"signature); suspopt replaces only a table it wrote itself; give a new "
                f"file name")
    return None


def check_table_target(path) -> Path:
    """The table file ``path``, refused (SuspoptError) before anything is computed when its
    suffix is not a table format or it exists and is not a table the package wrote."""
    table_format(path)
    why = table_refusal(path)
    if why is not None:
        raise SuspoptError(f"out = {why}")
    return Path(path)


def write_table(table, path, units: Mapping | None = None,
                dictionary_columns: Iterable[str] | None = None) -> Path:
    """Write a table, or a stream of table chunks, to ``path`` atomically, with its units.

    Parameters
    ----------
    table : DataFrame, pyarrow Table, mapping of columns, or iterable of these
        The rows; an iterator of chunks is consumed one chunk at a time (all
        chunks share one schema, that of the first).
    path : str or Path
        Target file, ``.parquet``, ``.csv`` or ``.json``; parent folders are
        created.  An existing file is replaced only when the package wrote it
        (:func:`table_refusal`).
    units : mapping column -> unit, optional
        Stored as the module notes say; default the first chunk's
        ``attrs["units"]`` when it is a DataFrame.
    dictionary_columns : iterable of str, optional
        Parquet columns to dictionary-encode (few distinct values: axes, road,
        speed); default all.  Dictionary-encoding all-distinct columns makes
        writing slower, not smaller.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    SuspoptError
        A suffix that is not a table format, a target the package may not replace,
        a table with no chunk.
    """
    import pyarrow as pa

    path = check_table_target(path)
    fmt = table_format(path)
    if isinstance(table, pa.Table | Mapping) or hasattr(table, "columns"):
        chunks = iter([table])
    else:
        chunks = iter(table)
    with atomic_path(path) as tmp:
        if fmt == ".json":
            _write_json(pa, chunks, tmp, path, units)
            return path
        writer, stream = None, None
        try:
            for chunk in chunks:
                if units is None and isinstance(getattr(chunk, "attrs", None), dict):
                    units = chunk.attrs.get("units")
                arrow = _to_arrow(pa, chunk)
                if writer is None:
                    stream = open(tmp, "wb")  # noqa: SIM115 - closed in finally
                    writer = _open_writer(pa, stream, fmt, arrow.schema, units,
                                          dictionary_columns)
                    schema = writer.schema if fmt == ".parquet" else None
                if fmt == ".parquet":
                    writer.write_table(pa.Table.from_arrays(arrow.columns, schema=schema))
                else:
                    writer.write_table(_for_csv(pa, arrow))
        finally:
            if writer is not None:
                writer.close()
            if stream is not None:
                stream.close()
        if writer is None:
            raise SuspoptError(f"nothing to write to {str(path)!r}: the table has no chunk")
    return path


def _unit_of(units, name) -> str:
    return str((units or {}).get(name, ""))


def _open_writer(pa, stream, fmt, schema, units, dictionary_columns):
    if fmt == ".parquet":
        import pyarrow.parquet as pq

        fields = [f.with_metadata({b"unit": _unit_of(units, f.name).encode()})
                  if units and f.name in units else f for f in schema]
        meta = {b"written_by": WRITTEN_BY.encode()}
        if units:
            meta[b"units"] = json.dumps({k: str(v) for k, v in units.items()}).encode()
        schema = pa.schema(fields, metadata=meta)
        use = True if dictionary_columns is None else list(dictionary_columns)
        return pq.ParquetWriter(stream, schema, use_dictionary=use)
    import pyarrow.csv as pacsv

    row = io.StringIO()
    csv.writer(row, lineterminator="\n").writerow([_unit_of(units, n) for n in schema.names])
    stream.write((CSV_UNITS_PREFIX + row.getvalue()).encode())
    return pacsv.CSVWriter(stream, _for_csv(pa, schema.empty_table()).schema)


def _write_json(pa, chunks, tmp, path, units) -> None:
    """All chunks as one JSON document (module notes)."""
    from .. import __version__

    tables = []
    for chunk in chunks:
        if units is None and isinstance(getattr(chunk, "attrs", None), dict):
            units = chunk.attrs.get("units")
        tables.append(_for_csv(pa, _to_arrow(pa, chunk)))
    if not tables:
        raise SuspoptError(f"nothing to write to {str(path)!r}: the table has no chunk")
    whole = pa.concat_tables(tables)
    doc = {"written_by": WRITTEN_BY, "version": __version__, "columns": whole.column_names,
           "units": {n: _unit_of(units, n) for n in whole.column_names},
           "rows": to_jsonable(whole.to_pylist())}
    tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")


# --------------------------------------------------------------------------- reading
def read_table(path):
    """A table the package wrote (or any Parquet / CSV / JSON table), with its units.

    Parameters
    ----------
    path : str or Path
        A ``.parquet`` file or a folder of Parquet files (a sweep's dataset from
        ``scheduler=``; hidden files such as the ``.suspopt`` marker are skipped),
        a ``.csv`` file (its first line the package's unit row, when present) or a
        ``.json`` file in the package's table form (module notes).

    Returns
    -------
    pandas.DataFrame
        The rows, with ``df.attrs["units"]`` (column -> unit) restored from the
        file: Parquet field metadata ``unit`` (else the schema's ``units``), the
        CSV unit row, the JSON ``units`` object; ``{}`` for a file without units.
        Dictionary-encoded Parquet columns (``road``) come back categorical.

    Raises
    ------
    SuspoptError
        A missing file, a suffix that is not a table format, or a file that is not
        a readable table of its format.
    """
    p = Path(path)
    if not p.exists():
        raise SuspoptError(f"path = {_shown(path)!r} does not exist; give a .parquet, .csv or "
                           ".json table or a folder of Parquet files")
    fmt = ".parquet" if p.is_dir() else table_format(p)
    reader = {".parquet": _read_parquet, ".csv": _read_csv, ".json": _read_json}[fmt]
    try:
        df, units = reader(p)
    except SuspoptError:
        raise
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SuspoptError(f"path = {_shown(path)!r} is not a readable {fmt[1:]} table: "
                           f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                           ) from None
    df.attrs["units"] = {c: units[c] for c in df.columns if c in units}
    return df


def _read_parquet(p: Path):
    import pyarrow as pa
    import pyarrow.dataset as ds

    try:
        data = ds.dataset(p, format="parquet")
        table = data.to_table()
    except pa.ArrowInvalid as exc:
        raise ValueError(str(exc)) from None
    schema = data.schema
    units = {}
    meta = schema.metadata or {}
    if b"units" in meta:
        units.update(json.loads(meta[b"units"].decode()))
    for f in schema:
        if f.metadata and b"unit" in f.metadata:
            units[f.name] = f.metadata[b"unit"].decode()
    return table.to_pandas(), units


def _read_csv(p: Path):
    import pandas as pd

    with open(p, encoding="utf-8", newline="") as f:
        first = f.readline()
        header = f.readline()
    units = {}
    skip = 0
    if first.startswith(CSV_UNITS_PREFIX):
        row = next(csv.reader([first[len(CSV_UNITS_PREFIX):]]), [])
        names = next(csv.reader([header]), [])
        if len(row) != len(names):
            raise SuspoptError(f"path = {_shown(p)!r}: its unit row has {len(row)} entries "
                               f"and its header {len(names)} columns")
        units = {n: u for n, u in zip(names, row, strict=True) if u}
        skip = 1
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(p, skiprows=skip, **exact), units


def _read_json(p: Path):
    import pandas as pd

    doc = json.loads(p.read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or not isinstance(doc.get("rows"), list):
        raise SuspoptError(f"path = {_shown(p)!r} is not a suspopt JSON table (an object with "
                           "\"rows\" and \"units\")")
    cols = doc.get("columns")
    df = pd.DataFrame.from_records(doc["rows"], columns=cols if isinstance(cols, list) else None)
    units = doc.get("units") if isinstance(doc.get("units"), dict) else {}
    return df, {str(k): str(v) for k, v in units.items() if v}

