"""Labelled sweeps: a tidy sweep table as an ``xarray.Dataset`` (issue 19, section 1).

A sweep's tidy table (:func:`suspopt.sweep`, or one read back from its Parquet file or
dataset folder with :func:`suspopt.io.tables.read_table`) holds one row per
combination of the swept fields, the roads and the speeds.  :func:`to_dataset` lays the
same numbers out on a grid:

* one dimension per swept field (in column order), then ``road`` (when the table has
  one) and ``speed`` [m/s]; a ``speed_kmh`` column becomes a coordinate along ``speed``;
* one data variable per metric column (``<output>_rms``, ``<output>_<weighting>_rms``),
  float64, with the table's values at their (field, road, speed) labels;
* CF-style attributes (CF Conventions 1.10, sections 3.1-3.2) on every variable and
  coordinate: ``units`` (UDUNITS-2 spelling: ``N s/m`` for the package's ``Ns/m``,
  ``1`` for a dimensionless ``-``) and ``long_name``; the package's own unit string
  stays in ``suspopt_unit``.

The table need not be in sweep order, nor complete: a combination missing from it
(e.g. a table cut down by :func:`~suspopt.optimise.dominance.pareto_filter`) is NaN;
a combination given twice is refused.  Only the layout changes: every number of the
Dataset is the table's number, bit for bit (tests/test_labelled.py).

xarray is an optional dependency (``pip install "suspopt[xarray]"``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import SuspoptError

__all__ = ["to_dataset", "sweep_dimensions", "cf_unit", "long_name", "require_xarray",
           "LAYOUTS"]

#: The layouts :func:`suspopt.sweep` returns: the tidy table (default) or the labelled grid.
LAYOUTS = ("frame", "dataset")

#: The package's unit strings whose UDUNITS-2 spelling differs (CF Conventions 3.1).
_CF_UNITS = {"-": "1", "": "1", "Ns/m": "N s/m", "kg m^2": "kg m^2"}

#: Words of the outputs and fields whose plain reading is not their name with spaces.
_WORDS = {"accel": "acceleration", "disp": "displacement", "cog": "centre of gravity",
          "kmh": "(km/h)"}


def require_xarray():
    """The ``xarray`` module, or a SuspoptError naming the extra that installs it."""
    try:
        import xarray
    except ImportError:
        raise SuspoptError('layout = "dataset" needs xarray, an optional dependency: '
                           'pip install "suspopt[xarray]"') from None
    return xarray


def cf_unit(unit) -> str:
    """A package unit string in the UDUNITS-2 spelling CF asks for (``-`` -> ``1``,
    ``Ns/m`` -> ``N s/m``; ``m/s^2``, ``N/m``, ``kg``, ``km/h`` are already valid)."""
    text = str(unit).strip()
    return _CF_UNITS.get(text, text)


def long_name(column: str) -> str:
    """A readable name of a sweep column: ``sprung_accel_wk_rms`` -> "rms sprung mass
    acceleration, Wk-weighted"; a field's name with its words spelled out."""
    if column == "speed":
        return "vehicle speed"
    if column == "speed_kmh":
        return "vehicle speed (km/h)"
    if column == "road":
        return "road (name)"
    base, rms = (column[:-4], True) if column.endswith("_rms") else (column, False)
    parts = base.split("_")
    weighting = None
    if rms and len(parts) > 1 and len(parts[-1]) == 2 and parts[-1][0] == "w":
        weighting = "W" + parts.pop()[1:]
    if parts[:1] == ["sprung"]:
        parts[0] = "sprung mass"
    if parts[:1] == ["unsprung"]:
        parts[0] = "unsprung mass"
    words = " ".join(_WORDS.get(p, p) for p in parts)
    text = f"rms {words}" if rms else words
    return text + (f", {weighting}-weighted" if weighting else "")


def sweep_dimensions(df, dims: Sequence[str] | None = None) -> tuple[list, list]:
    """(dimension columns, metric columns) of a sweep table.

    Metrics are the columns ending in ``_rms``; dimensions every other column except
    ``speed_kmh`` (a coordinate of ``speed``), in column order, unless ``dims`` names
    them.
    """
    cols = [str(c) for c in df.columns]
    metrics = [c for c in cols if c.endswith("_rms")]
    if dims is None:
        dims = [c for c in cols if c not in metrics and c != "speed_kmh"]
    else:
        dims = [dims] if isinstance(dims, str) else list(dims)
        for d in dims:
            if d not in cols:
                raise SuspoptError(f"dims names {d!r}, which is not a column; columns: "
                                   f"{', '.join(cols)}")
        metrics = [c for c in cols if c not in dims and c != "speed_kmh"]
    if not metrics:
        raise SuspoptError("the table has no metric column (a column ending in _rms); "
                           f"columns: {', '.join(cols)}")
    if not dims:
        raise SuspoptError("the table has no dimension column (a swept field, road or speed)")
    return dims, metrics


def _labels(values, name):
    """(codes, labels) of one dimension column, labels in order of first appearance."""
    import pandas as pd

    codes, labels = pd.factorize(values, sort=False, use_na_sentinel=True)
    if (codes < 0).any():
        raise SuspoptError(f"dimension column {name!r} holds a missing value; every row "
                           "needs a label in each dimension")
    labels = np.asarray(labels.astype(str) if labels.dtype.kind not in "biuf" else labels)
    return codes, labels


def _speed_kmh(df, speed_codes, n_speeds):
    """The speed_kmh coordinate along speed (one value per speed, checked consistent)."""
    kmh = df["speed_kmh"].to_numpy(dtype=np.float64)
    first = np.full(n_speeds, -1)
    first[speed_codes[::-1]] = np.arange(len(speed_codes))[::-1]
    coord = kmh[first]
    if not np.array_equal(coord[speed_codes], kmh, equal_nan=True):
        raise SuspoptError("column 'speed_kmh' has two values for one speed; it must be "
                           "the speed column in km/h")
    return coord


def to_dataset(df, units: Mapping | None = None, dims: Sequence[str] | None = None):
    """A sweep table (one row per combination) as an ``xarray.Dataset`` on its grid.

    Parameters
    ----------
    df : pandas.DataFrame
        A tidy sweep table (:func:`suspopt.sweep`, :func:`suspopt.io.tables.read_table`),
        units in ``df.attrs["units"]``.
    units : mapping column -> unit, optional
        Units to use instead of (or where missing from) ``df.attrs["units"]``.
    dims : sequence of str, optional
        The dimension columns; default :func:`sweep_dimensions`' rule.

    Returns
    -------
    xarray.Dataset
        Dimensions ``dims`` (labels in order of first appearance: a sweep's given
        order); one float64 variable per metric, NaN where the table lacks a
        combination; a ``speed_kmh`` coordinate along ``speed`` when the table has
        that column; ``units`` (CF spelling, :func:`cf_unit`), ``suspopt_unit`` and
        ``long_name`` on every variable and coordinate (module notes).

    Raises
    ------
    SuspoptError
        Not a DataFrame, no metric or dimension column, a column without a unit, a
        missing label, or a combination given twice; xarray not installed.
    """
    import pandas as pd

    if not isinstance(df, pd.DataFrame):
        raise SuspoptError(f"to_dataset needs a pandas DataFrame, got {type(df).__name__}")
    xr = require_xarray()
    unit_of = {**dict(df.attrs.get("units") or {}), **dict(units or {})}
    dims, metrics = sweep_dimensions(df, dims)
    extra = ["speed_kmh"] if "speed_kmh" in df.columns and "speed" in dims else []
    missing = [c for c in dims + metrics + extra if c not in unit_of]
    if missing:
        raise SuspoptError(f"column {missing[0]!r} has no unit in df.attrs['units'] (nor "
                           "units=); a labelled sweep carries the unit of every column")
    coded = [_labels(df[d], d) for d in dims]
    shape = tuple(len(labels) for _, labels in coded)
    flat = np.ravel_multi_index([codes for codes, _ in coded], shape) if len(df) else \
        np.zeros(0, dtype=np.int64)
    size = int(np.prod(shape))
    in_order = len(flat) == size and np.array_equal(flat, np.arange(size))
    if not in_order and np.bincount(flat, minlength=size).max(initial=0) > 1:
        dup = df.iloc[int(np.nonzero(np.bincount(flat)[flat] > 1)[0][0])]
        where = ", ".join(f"{d} = {dup[d]!r}" for d in dims)
        raise SuspoptError(f"the table has two rows at {where}; a labelled sweep needs one "
                           "row per combination (give dims= to add a dimension)")
    data = {}
    for m in metrics:
        values = df[m].to_numpy(dtype=np.float64)
        if in_order:
            grid = values.reshape(shape).copy()
        else:
            grid = np.full(size, np.nan)
            grid[flat] = values
            grid = grid.reshape(shape)
        data[m] = (dims, grid, _attrs(m, unit_of[m]))
    coords = {d: (d, labels, _attrs(d, unit_of[d])) for d, (_, labels) in zip(dims, coded,
                                                                                strict=True)}
    if extra:
        s = dims.index("speed")
        coords["speed_kmh"] = ("speed", _speed_kmh(df, coded[s][0], shape[s]),
                               _attrs("speed_kmh", unit_of["speed_kmh"]))
    return xr.Dataset(data, coords=coords, attrs={
        "title": "suspopt sweep", "Conventions": "CF-1.10",
        "source": "suspopt (suspopt.sweep); units of the package in suspopt_unit"})


def _attrs(name: str, unit) -> dict:
    return {"units": cf_unit(unit), "long_name": long_name(name), "suspopt_unit": str(unit)}
