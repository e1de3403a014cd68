"""Rows of a table file: CSV, Parquet, GeoJSON -> a list of {column: value}.

A file-format reader that knows nothing of what the rows mean (the route tables of
:meth:`suspopt.Route.from_table` are its user; :mod:`suspopt.trips.route_table` checks
the rows).  A GeoJSON FeatureCollection (RFC 7946) gives one row per Feature: its
properties, its geometry under :data:`GEOMETRY_KEY` (a LineString or MultiLineString of
[longitude, latitude] positions) and, when the properties have no ``length_km``, the
geometry's length on a sphere under :data:`GEOMETRY_LENGTH` [km] (haversine, radius
:data:`EARTH_RADIUS_KM`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SuspoptError

__all__ = ["read_route_table", "haversine_length_km", "ROUTE_TABLE_FORMATS", "EARTH_RADIUS_KM",
           "GEOMETRY_LENGTH", "GEOMETRY_KEY"]

#: File suffixes :func:`read_route_table` reads.
ROUTE_TABLE_FORMATS = (".csv", ".parquet", ".geojson")
#: Earth's mean radius R1 = (2a + b) / 3 of the GRS 80 ellipsoid [km] (IUGG; Moritz 2000):
#: the sphere's distances differ from the ellipsoid's by at most about 0.5 %.
EARTH_RADIUS_KM = 6371.0088
#: Key under which a GeoJSON row carries its geometry's length [km].
GEOMETRY_LENGTH = "_geometry_length_km"
#: Key under which a GeoJSON row carries its geometry (the Feature's geometry object).
GEOMETRY_KEY = "_geometry"


def haversine_length_km(coordinates) -> float:
    """Length [km] of a line of [longitude, latitude] positions [degrees] on the sphere.

    Sum over consecutive positions of 2 R asin(sqrt(hav)), hav = sin^2(dphi/2) +
    cos phi1 cos phi2 sin^2(dlambda/2) (the haversine formula; Sinnott 1984), R =
    :data:`EARTH_RADIUS_KM`.
    """
    c = np.asarray(coordinates, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] < 2 or c.shape[1] < 2:
        raise SuspoptError(f"a LineString needs at least two [longitude, latitude] positions, "
                           f"got an array of shape {c.shape}")
    lon, lat = np.radians(c[:, 0]), np.radians(c[:, 1])
    if not (np.all(np.isfinite(c[:, :2])) and np.all(np.abs(c[:, 1]) <= 90.0)):
        raise SuspoptError("a LineString position has a latitude outside [-90, 90] degrees or "
                           "a value that is not finite (positions are [longitude, latitude])")
    hav = np.sin(np.diff(lat) / 2) ** 2 + \
        np.cos(lat[:-1]) * np.cos(lat[1:]) * np.sin(np.diff(lon) / 2) ** 2
    return float(np.sum(2 * EARTH_RADIUS_KM * np.arcsin(np.sqrt(np.clip(hav, 0.0, 1.0)))))


def _frame_rows(df) -> list[dict]:
    rows = []
    for rec in df.to_dict(orient="records"):
        rows.append({str(k).strip(): v for k, v in rec.items()})
    return rows


def _geometry_length(source, i: int, geom) -> float:
    where = f"{source}: feature {i + 1}"
    if not isinstance(geom, dict) or geom.get("type") not in ("LineString", "MultiLineString"):
        kind = geom.get("type") if isinstance(geom, dict) else geom
        raise SuspoptError(f"{where}: geometry {kind!r} is not a LineString or MultiLineString")
    try:
        if geom["type"] == "LineString":
            return haversine_length_km(geom["coordinates"])
        return sum(haversine_length_km(line) for line in geom["coordinates"])
    except (KeyError, TypeError, ValueError) as exc:
        raise SuspoptError(f"{where}: geometry coordinates are not a list of [longitude, "
                           f"latitude] positions ({exc})") from None
    except SuspoptError as exc:
        raise SuspoptError(f"{where}: {exc}") from None


def _geojson_rows(source, text: str) -> list[dict]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SuspoptError(f"{source}: malformed JSON: {exc.msg} (line {exc.lineno}, column "
                           f"{exc.colno})") from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection" or \
            not isinstance(doc.get("features"), list):
        raise SuspoptError(f"{source}: a route GeoJSON must be a FeatureCollection with a "
                           "list of features")
    rows = []
    for i, feat in enumerate(doc["features"]):
        if not isinstance(feat, dict) or not isinstance(feat.get("properties"), dict):
            raise SuspoptError(f"{source}: feature {i + 1} has no properties object")
        row = dict(feat["properties"])
        geom = feat.get("geometry")
        if row.get("length_km") is None or geom is not None:  # a given geometry is checked
            length = _geometry_length(source, i, geom)
            if row.get("length_km") is None:
                row[GEOMETRY_LENGTH] = length
        row[GEOMETRY_KEY] = geom
        rows.append(row)
    return rows


def read_route_table(path) -> list[dict]:
    """Rows (column -> value) of a route table file: ``.csv``, ``.parquet`` or ``.geojson``.

    Raises
    ------
    SuspoptError
        If the file is missing, unreadable, malformed or of another format (one line
        naming the file).
    """
    import pandas as pd

    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in ROUTE_TABLE_FORMATS:
        raise SuspoptError(f"route file {str(path)!r}: the name must end in .toml, "
                           f"{', '.join(ROUTE_TABLE_FORMATS)}")
    if not p.exists():
        raise SuspoptError(f"route file {str(path)!r} does not exist")
    if not p.is_file():
        raise SuspoptError(f"route file {str(path)!r} is not a file")
    try:
        if suffix == ".geojson":
            return _geojson_rows(str(path), p.read_text("utf-8-sig"))
        if suffix == ".csv":
            df = pd.read_csv(p, comment="#", skipinitialspace=True, dtype={"name": str,
                                                                          "iso8608": str})
        else:
            df = pd.read_parquet(p)
    except SuspoptError:
        raise
    except UnicodeDecodeError:
        raise SuspoptError(f"route file {str(path)!r} cannot be read: it is not UTF-8 "
                           "text") from None
    except Exception as exc:  # noqa: BLE001 - pandas/pyarrow raise many types for bad files
        what = " ".join(str(exc).split())[:200]
        raise SuspoptError(f"route file {str(path)!r} cannot be read: "
                           f"{type(exc).__name__}: {what}") from None
    return _frame_rows(df)

