"""Writing tables to files: Parquet or CSV, streamed chunk by chunk, written atomically.

The numerical modules return tables (pandas DataFrames, or a sweep's chunks);
this module is the one place that writes them.  A table is written under a
temporary name beside the target and renamed into place when complete
(:func:`suspopt.io.atomic.atomic_path`), so a failed or interrupted write leaves no
partial file.  Chunks are converted and written one at a time, so memory stays
bounded by one chunk however long the table.

The format follows the file name: ``.parquet`` (pyarrow) or ``.csv``.  Units
(``df.attrs["units"]``, or ``units=``) are kept in the Parquet schema's
metadata under ``b"units"`` (JSON: column -> unit).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import SuspoptError
from .atomic import atomic_path

__all__ = ["TABLE_FORMATS", "table_format", "write_table"]

#: File suffixes :func:`write_table` writes.
TABLE_FORMATS = (".parquet", ".csv")


def table_format(path) -> str:
    """The format of ``path`` from its suffix (``".parquet"`` or ``".csv"``), else SuspoptError."""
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


def write_table(table, path, units: Mapping | None = None,
                dictionary_columns: Iterable[str] | None = None) -> Path:
    """Write a table, or a stream of table chunks, to ``path`` atomically.

    Parameters
    ----------
    table : DataFrame, pyarrow Table, mapping of columns, or iterable of these
        The rows; an iterator of chunks is consumed one chunk at a time (all
        chunks share one schema, that of the first).
    path : str or Path
        Target file, ``.parquet`` or ``.csv``; parent folders are created.
    units : mapping column -> unit, optional
        Stored in the Parquet schema metadata (``b"units"``, JSON); default the
        first chunk's ``attrs["units"]`` when it is a DataFrame.
    dictionary_columns : iterable of str, optional
        Parquet columns to dictionary-encode (few distinct values: axes, road,
        speed); default all.  Dictionary-encoding all-distinct columns makes
        writing slower, not smaller.

    Returns
    -------
    Path
        ``path``.
    """
    import pyarrow as pa

    path = Path(path)
    fmt = table_format(path)
    if isinstance(table, pa.Table | Mapping) or hasattr(table, "columns"):
        chunks = iter([table])
    else:
        chunks = iter(table)
    with atomic_path(path) as tmp:
        writer = None
        try:
            for chunk in chunks:
                if units is None and isinstance(getattr(chunk, "attrs", None), dict):
                    units = chunk.attrs.get("units")
                arrow = _to_arrow(pa, chunk)
                if writer is None:
                    writer = _open_writer(pa, tmp, fmt, arrow.schema, units, dictionary_columns)
                    schema = writer.schema if fmt == ".parquet" else None
                if fmt == ".parquet":
                    writer.write_table(arrow.replace_schema_metadata(schema.metadata))
                else:
                    writer.write_table(_for_csv(pa, arrow))
        finally:
            if writer is not None:
                writer.close()
        if writer is None:
            raise SuspoptError(f"nothing to write to {str(path)!r}: the table has no chunk")
    return path


def _open_writer(pa, tmp, fmt, schema, units, dictionary_columns):
    if fmt == ".parquet":
        import pyarrow.parquet as pq

        if units:
            schema = schema.with_metadata({b"units": json.dumps(dict(units)).encode()})
        use = True if dictionary_columns is None else list(dictionary_columns)
        return pq.ParquetWriter(tmp, schema, use_dictionary=use)
    import pyarrow.csv as pacsv

    return pacsv.CSVWriter(tmp, _for_csv(pa, schema.empty_table()).schema)
