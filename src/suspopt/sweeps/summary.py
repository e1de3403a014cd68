"""What a sweep streamed to a file or a dataset folder returns: :class:`SweepSummary`.

Its own module so that both writers, :func:`suspopt.sweeps.grid.sweep` (one process) and
:func:`suspopt.sweeps.distributed.run_sweep` (a dask cluster), build it without importing
each other.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

__all__ = ["SweepSummary"]


@dataclasses.dataclass(frozen=True)
class SweepSummary:
    """What :func:`~suspopt.sweeps.grid.sweep` returns when it streams to a file or folder.

    It is path-like (``os.fspath(summary) == str(summary.path)``), so it can be
    handed to ``pandas.read_parquet``, ``pyarrow.dataset.dataset`` or ``open``.

    Attributes
    ----------
    path : Path
        The file written (Parquet or CSV), or with ``scheduler=`` the folder of
        the partitioned Parquet dataset (one ``part-<block>.parquet`` per block).
    rows : int
        Number of rows (combinations).
    columns : tuple of str
        Column names, in file order.
    chunks : int
        Number of blocks evaluated.
    minimum : dict
        Per metric column, the row with the smallest finite value:
        ``{column: {"value": ..., <axis>: ..., "road": ..., "speed": ...}}`` [SI]
        (``{"value": None}`` only when the column has no finite value).
    grid : str
        Name of the quadrature rule used.
    """

    path: Path
    rows: int
    columns: tuple
    chunks: int
    minimum: dict
    grid: str

    def __fspath__(self) -> str:
        return str(self.path)

    def to_dict(self) -> dict:
        """Plain-Python form (for JSON)."""
        return {"path": str(self.path), "rows": self.rows, "columns": list(self.columns),
                "chunks": self.chunks, "minimum": self.minimum, "grid": self.grid}
