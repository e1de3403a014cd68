"""Route tables: rows of segments (a DataFrame, CSV, Parquet, GeoJSON) -> Segments.

A row has ``name``, ``length_km`` [km], ``speed_limit_kmh`` [km/h] and its road as exactly
one of:

* ``iso8608``: class "A" ... "H" (:func:`suspopt.iso8608_road`, w = 2);
* ``severity`` [m^2/(rad/m) at 1 rad/m] and ``waviness`` [-] (:class:`PowerLawRoad`);
* ``iri`` [m/km], with ``waviness`` optional (default 2; :func:`suspopt.roads.iri.road_from_iri`,
  the power law whose spectral IRI is the row's).

An empty cell (blank, NaN) is an absent value, so one table may mix the three forms.  A
GeoJSON row without ``length_km`` takes its geometry's length (suspopt.files.rows).  A
table's columns must be among those above (a typo is refused); a GeoJSON feature's other
properties are ignored (features carry map attributes).  Rows are counted from 1 (the
first segment; the header of a CSV is not a row).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import SuspoptError
from ..files.rows import GEOMETRY_KEY, GEOMETRY_LENGTH
from ..roads.iri import DEFAULT_IRI_WAVINESS, road_from_iri
from ..roads.psd import PowerLawRoad, iso8608_road
from ..units import KMH
from .segment import MAX_SPEED_LIMIT_KMH, Segment

__all__ = ["segments_from_rows", "rows_of", "TABLE_COLUMNS", "ROAD_COLUMNS",
           "GEOMETRY_LENGTH_KEY"]

#: Columns a route table may have.
TABLE_COLUMNS = ("name", "length_km", "speed_limit_kmh", "iso8608", "severity", "waviness",
                 "iri")
#: The columns that state a segment's road.
ROAD_COLUMNS = ("iso8608", "severity", "waviness", "iri")
#: Key of a row's geometry length [km] (set by suspopt.files.rows for GeoJSON features).
GEOMETRY_LENGTH_KEY = GEOMETRY_LENGTH


def _missing(value) -> bool:
    if value is None:
        return True
    if isinstance(value, str):
        return not value.strip()
    try:
        return bool(value != value)  # NaN, pandas NA
    except (TypeError, ValueError):
        return False


def _number(where: str, column: str, value, unit: str) -> float:
    if isinstance(value, bool | np.bool_):
        raise SuspoptError(f"{where}, column {column!r}: {value!r} is not a number{unit}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SuspoptError(f"{where}, column {column!r}: {value!r} is not a number{unit}") \
            from None
    if not (math.isfinite(v) and v > 0):
        raise SuspoptError(f"{where}, column {column!r}: {value!r} is not allowed; it must be "
                           f"a finite number > 0{unit}")
    return v


def _road(where: str, row: Mapping):
    given = {k for k in ROAD_COLUMNS if not _missing(row.get(k))}
    primary = sorted(given & {"iso8608", "severity", "iri"})
    if len(primary) > 1:
        raise SuspoptError(f"{where}, columns {primary}: the road is given twice; give exactly "
                           "one of iso8608, severity with waviness, or iri")
    forms = {"iso8608": {"iso8608"}, "severity": {"severity", "waviness"},
             "iri": {"iri"}, "iri+w": {"iri", "waviness"}}
    if given not in forms.values():
        if "severity" in given and "waviness" not in given:
            raise SuspoptError(f"{where}, column 'waviness': empty; a severity needs a waviness")
        if given == {"waviness"}:
            raise SuspoptError(f"{where}, column 'severity': empty; a waviness needs a "
                               "severity (or an iri)")
        raise SuspoptError(f"{where}: the road is given by {sorted(given) or 'no column'}; "
                           "give exactly one of iso8608, severity with waviness, or iri "
                           "(optionally with waviness)")
    try:
        if given == {"iso8608"}:
            return iso8608_road(str(row["iso8608"]).strip())
        w = _number(where, "waviness", row["waviness"], " [-]") if "waviness" in given \
            else DEFAULT_IRI_WAVINESS
        if "iri" in given:
            return road_from_iri(_number(where, "iri", row["iri"], " [m/km]"), waviness=w)
        return PowerLawRoad(severity=_number(where, "severity", row["severity"],
                                             " [m^2/(rad/m)]"), waviness=w)
    except SuspoptError as exc:
        if str(exc).startswith(where):
            raise
        col = "iso8608" if "iso8608" in given else "iri" if "iri" in given else \
            "severity/waviness"
        raise SuspoptError(f"{where}, column {col!r}: {exc}") from None


def _segment(source: str, i: int, row: Mapping, strict: bool):
    where = f"{source}: row {i + 1}"
    if not isinstance(row, Mapping):
        raise SuspoptError(f"{where}: a row must be a mapping of column -> value")
    if strict:
        unknown = sorted(k for k in row if k not in TABLE_COLUMNS and k not in
                         (GEOMETRY_LENGTH_KEY, GEOMETRY_KEY))
        if unknown:
            raise SuspoptError(f"{where}: unknown column {unknown[0]!r}; allowed: "
                               f"{', '.join(TABLE_COLUMNS)}")
    name = row.get("name")
    if _missing(name) or not isinstance(name, str | int | np.integer):
        raise SuspoptError(f"{where}, column 'name': {name!r} must be a non-empty name")
    name = str(name).strip()
    where = f"{source}: row {i + 1} ({name!r})"
    if not _missing(row.get("length_km")):
        length = _number(where, "length_km", row["length_km"], " [km]")
    elif GEOMETRY_LENGTH_KEY in row:
        length = _number(where, "geometry length", row[GEOMETRY_LENGTH_KEY], " [km]")
    else:
        raise SuspoptError(f"{where}, column 'length_km': empty; the length [km] is required")
    if _missing(row.get("speed_limit_kmh")):
        raise SuspoptError(f"{where}, column 'speed_limit_kmh': empty; the speed limit "
                           "[km/h] is required")
    speed = _number(where, "speed_limit_kmh", row["speed_limit_kmh"], " [km/h]")
    if speed > MAX_SPEED_LIMIT_KMH:
        raise SuspoptError(f"{where}, column 'speed_limit_kmh': {row['speed_limit_kmh']!r} km/h "
                           f"is above {MAX_SPEED_LIMIT_KMH:g} km/h, faster than any road's limit")
    road = _road(where, row)
    try:
        return Segment(name=name, length=length * 1000.0, road=road, speed_limit=speed * KMH,
                       geometry=row.get(GEOMETRY_KEY))
    except SuspoptError as exc:
        raise SuspoptError(f"{where}: {exc}") from None


def rows_of(table) -> list:
    """The rows of ``table``: a pandas DataFrame, or a sequence of mappings."""
    if hasattr(table, "to_dict") and hasattr(table, "columns"):
        return [{str(k).strip(): v for k, v in rec.items()}
                for rec in table.to_dict(orient="records")]
    if isinstance(table, Mapping | str | bytes) or not hasattr(table, "__iter__"):
        raise SuspoptError(f"table = {type(table).__name__}: give a DataFrame, a list of rows "
                           "(mappings) or the path of a .csv, .parquet or .geojson file")
    return list(table)


def segments_from_rows(rows, source: str = "table", strict: bool = True) -> list:
    """Segments from route-table rows (module docstring); errors name the row and column.

    Parameters
    ----------
    rows : sequence of mapping
        One mapping column -> value per segment.
    source : str
        The table's name for messages (a file name).
    strict : bool
        Refuse columns outside :data:`TABLE_COLUMNS` (tables); False for GeoJSON
        properties.
    """
    if not rows:
        raise SuspoptError(f"{source}: the table has no row; give one segment per row")
    if strict and isinstance(rows[0], Mapping):
        missing = [c for c in ("name", "speed_limit_kmh") if c not in rows[0]]
        if "length_km" not in rows[0] and GEOMETRY_LENGTH_KEY not in rows[0]:
            missing.insert(1, "length_km")
        if missing:
            raise SuspoptError(f"{source}: column {missing[0]!r} is missing; a route table "
                               "needs name, length_km, speed_limit_kmh and iso8608, severity "
                               "+ waviness, or iri")
    return [_segment(source, i, row, strict) for i, row in enumerate(rows)]
