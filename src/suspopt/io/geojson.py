"""A speed plan on its route's map: GeoJSON out (issue 19, section 4).

A route read from a GeoJSON FeatureCollection of LineStrings keeps each segment's
geometry (:attr:`suspopt.trips.Segment.geometry`).  :func:`plan_geojson` gives the plan
back on that geometry: a FeatureCollection (RFC 7946) with one Feature per segment, in
route order, whose properties are the segment's row of ``plan.to_frame()``
(:mod:`suspopt.trips.plan_table`: ``name``, ``speed_kmh`` [km/h], ``hours`` [h],
``weighted_rms_<axis>`` [m/s^2], ``dose_share`` [-], ``tyre_force_ratio`` [-],
``travel_rms`` [m], ...) plus ``speed_limit_kmh`` [km/h].  The top-level foreign members
(RFC 7946 section 6.1) carry what a map legend needs: ``units`` (property -> unit),
``plan`` (trips per day, A(8), eVDV, binding axis) and the signature ``written_by`` /
``version`` by which the package knows a file it wrote (it replaces no other file).

Every number is finite or null (RFC 8259 has no NaN); positions are copied from the
input unchanged.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import SuspoptError
from ..files.atomic import WRITTEN_BY, atomic_path, to_jsonable
from ..files.tables import TABLE_FORMATS, table_refusal, write_table
from ..units import KMH

__all__ = ["plan_geojson", "write_plan", "route_geometries", "PLAN_FORMATS", "NO_GEOMETRY"]

#: File suffixes :func:`write_plan` writes.
PLAN_FORMATS = (*TABLE_FORMATS, ".geojson")
#: Why a route without geometry has no GeoJSON plan (the end of the one-line error).
NO_GEOMETRY = ("GeoJSON out needs a route read from a .geojson file of LineStrings (its "
               "segments' geometry); this route has none: write .csv, .parquet or .json")


def route_geometries(route) -> list:
    """Each segment's GeoJSON geometry, in route order; SuspoptError (one line) when a
    segment has none (a route not read from GeoJSON)."""
    segs = list(getattr(route, "segments", ()))
    missing = [s.name for s in segs if getattr(s, "geometry", None) is None]
    if missing or not segs:
        where = f"segment {missing[0]!r} has no geometry: " if missing else ""
        raise SuspoptError(f"{where}{NO_GEOMETRY}")
    return [s.geometry for s in segs]


def plan_geojson(plan, route) -> dict:
    """The plan on its route's geometry as a GeoJSON FeatureCollection (module notes).

    Parameters
    ----------
    plan : SpeedPlan or OptimalSpeedPlan
        Any plan of :func:`suspopt.evaluate_speeds` / :func:`suspopt.optimise_speeds`.
    route : Route
        The route it was made for, read from GeoJSON (every segment has a geometry).

    Returns
    -------
    dict
        ``{"type": "FeatureCollection", "features": [...], "units": {...}, "plan": {...},
        "written_by": "suspopt", "version": ...}``, JSON-ready.

    Raises
    ------
    SuspoptError
        The route has no geometry (one line: write a table instead), or is not the plan's.
    """
    from .. import __version__

    df = plan.to_frame()
    geometries = route_geometries(route)
    if list(route.names) != list(df["segment"]):
        raise SuspoptError(f"route segments {list(route.names)} are not the plan's "
                           f"{list(df['segment'])}; give the route the plan was made for")
    limits = {s.name: s.speed_limit / KMH for s in route.segments}
    units = {"name": "-", **{c: u for c, u in df.attrs["units"].items() if c != "segment"},
             "speed_limit_kmh": "km/h"}
    features = []
    for geom, rec in zip(geometries, df.to_dict(orient="records"), strict=True):
        name = rec.pop("segment")
        props = {"name": name, **rec, "speed_limit_kmh": limits[name]}
        features.append({"type": "Feature", "geometry": geom,
                         "properties": to_jsonable(props)})
    return {"type": "FeatureCollection", "features": features, "units": units,
            "plan": to_jsonable(df.attrs["plan"]), "written_by": WRITTEN_BY,
            "version": __version__}


def write_plan(plan, path, route=None) -> Path:
    """Write a plan to ``path``: a table (``.csv``, ``.parquet``, ``.json``; one row per
    segment, units in the file) or its map (``.geojson``, :func:`plan_geojson`; needs the
    GeoJSON ``route``), atomically.

    Parameters
    ----------
    plan : SpeedPlan or OptimalSpeedPlan
        The plan.
    path : str or os.PathLike
        The file; an existing one is replaced only when suspopt wrote it.
    route : Route, optional
        The plan's route (required for ``.geojson``).

    Raises
    ------
    SuspoptError
        Another suffix, a file the package did not write, a ``.geojson`` without a
        route with geometry (nothing is written).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in PLAN_FORMATS:
        raise SuspoptError(f"out = {str(path)!r}: the file name must end in "
                           f"{', '.join(PLAN_FORMATS)}")
    why = table_refusal(p)
    if why is not None:
        raise SuspoptError(f"out = {why}")
    if suffix != ".geojson":
        return write_table(plan.to_frame(), p)
    if route is None:
        raise SuspoptError(f"out = {str(path)!r}: {NO_GEOMETRY} (give route=)")
    doc = plan_geojson(plan, route)
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    with atomic_path(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p
