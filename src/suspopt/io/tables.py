"""Tables with units to files and back (:mod:`suspopt.files.tables`, the file-format layer
below the models; re-exported here), and :func:`open_sweep`, which knows what a sweep is."""

from ..files.tables import (
    CSV_UNITS_PREFIX,
    TABLE_FORMATS,
    check_table_target,
    read_table,
    table_format,
    table_refusal,
    write_table,
)

__all__ = ["TABLE_FORMATS", "table_format", "write_table", "read_table", "table_refusal",
           "check_table_target", "CSV_UNITS_PREFIX", "open_sweep"]


def open_sweep(path):
    """A sweep streamed to disk, opened as the Dataset ``sweep(..., layout="dataset")`` gives.

    Parameters
    ----------
    path : str or Path
        The sweep's ``.parquet`` / ``.csv`` / ``.json`` file (``sweep(..., out=FILE)``)
        or its Parquet dataset folder (``sweep(..., out=DIR, scheduler=...)``).

    Returns
    -------
    xarray.Dataset
        :func:`suspopt.sweeps.labelled.to_dataset` of :func:`read_table` (units from the
        file; its values equal the in-memory sweep's).
    """
    from ..sweeps.labelled import require_xarray, to_dataset

    require_xarray()
    return to_dataset(read_table(path))
