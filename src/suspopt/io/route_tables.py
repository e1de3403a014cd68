"""Route tables from files (CSV, Parquet, GeoJSON): the reader lives in
:mod:`suspopt.files.rows` (a file-format layer below the models); this path is kept for
code that imports it from here."""

from ..files.rows import (
    EARTH_RADIUS_KM,
    GEOMETRY_KEY,
    GEOMETRY_LENGTH,
    ROUTE_TABLE_FORMATS,
    haversine_length_km,
    read_route_table,
)

__all__ = ["read_route_table", "haversine_length_km", "ROUTE_TABLE_FORMATS", "EARTH_RADIUS_KM",
           "GEOMETRY_LENGTH", "GEOMETRY_KEY"]
