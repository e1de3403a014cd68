"""Routes: segments (length, road, speed limit) driven back and forth for a working day.

A :class:`Route` is a tuple of :class:`Segment` and the daily driving time; it is read
from and written to TOML (the packaged ``reference_route.toml`` is the report's Task 3
route).  Road tables are parsed by :func:`suspopt.roads.psd.road_from_dict`.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping

from ..errors import SuspoptError, check_positive
from ..files.toml import read_packaged_toml, read_toml
from ..roads.psd import road_from_dict, road_to_dict
from ..units import KMH
from .route_table import rows_of, segments_from_rows
from .segment import MAX_SPEED_LIMIT_KMH, Segment, positive_scalar

__all__ = ["Segment", "Route", "reference_route", "MAX_SEGMENTS", "MAX_SPEED_LIMIT_KMH"]

#: Most segments a route may have (the optimisers' arrays are sized by it).
MAX_SEGMENTS = 100_000

_SEGMENT_KEYS = {"name", "length_km", "speed_limit_kmh", "road"}


@dataclasses.dataclass(frozen=True)
class Route:
    """A route: segments driven per trip and the daily driving time.

    Parameters
    ----------
    segments : sequence of Segment
        Distinct names; at most :data:`MAX_SEGMENTS`.
    driving_hours : float
        Driving time per day [h]; > 0 and <= 24.
    """

    segments: tuple[Segment, ...]
    driving_hours: float = 8.0

    def __post_init__(self):
        if isinstance(self.segments, Segment | str | bytes | Mapping) or not hasattr(
                self.segments, "__iter__"):
            raise SuspoptError(f"route segments = {self.segments!r} must be a sequence of "
                               "Segment")
        segs = tuple(self.segments)
        if not segs:
            raise SuspoptError("route has no segment; give at least one [[route.segment]]")
        for i, s in enumerate(segs):
            if not isinstance(s, Segment):
                raise SuspoptError(f"route segment {i} = {s!r} is not a Segment")
        if len(segs) > MAX_SEGMENTS:
            raise SuspoptError(f"route has {len(segs)} segments; at most {MAX_SEGMENTS} are "
                               "allowed (merge segments of the same road and speed limit)")
        names = [s.name for s in segs]
        seen, dup = set(), None
        for n in names:
            if n in seen:
                dup = n
                break
            seen.add(n)
        if dup is not None:
            raise SuspoptError(f"route segment name {dup!r} appears twice; names must differ")
        hours = positive_scalar("driving_hours", self.driving_hours, " [h]")
        if hours > 24:
            raise SuspoptError(f"driving_hours = {hours!r} h is more than a day; "
                               "it must be in (0, 24]")
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "driving_hours", hours)

    @property
    def names(self) -> tuple[str, ...]:
        """Segment names in order."""
        return tuple(s.name for s in self.segments)

    @property
    def length(self) -> float:
        """Length of one trip [m]."""
        return float(sum(s.length for s in self.segments))

    def segment(self, name: str) -> Segment:
        """The segment called ``name``."""
        for s in self.segments:
            if s.name == name:
                return s
        raise SuspoptError(f"segment {name!r} is not on the route; segments: "
                           f"{', '.join(self.names)}")

    @classmethod
    def from_dict(cls, data: Mapping, source: str = "route") -> Route:
        """Build from a parsed route file (``{"route": {...}}``)."""
        if not isinstance(data, Mapping):
            raise SuspoptError(f"{source}: expected a table")
        extra = sorted(set(data) - {"route"})
        if extra:
            raise SuspoptError(f"{source}: unknown key {extra[0]!r}; the file must hold one "
                               "[route] table")
        if "route" not in data or not isinstance(data["route"], Mapping):
            raise SuspoptError(f"{source}: missing [route] table")
        body = data["route"]
        unknown = sorted(set(body) - {"driving_hours", "segment"})
        if unknown:
            raise SuspoptError(f"{source}: unknown key route.{unknown[0]!r}; allowed keys: "
                               "driving_hours, segment")
        hours = body.get("driving_hours", 8.0)
        if isinstance(hours, bool) or not isinstance(hours, int | float):
            raise SuspoptError(f"{source}: route.driving_hours = {hours!r} is not a number")
        raw = body.get("segment", [])
        if not isinstance(raw, list):
            raise SuspoptError(f"{source}: route.segment must be an array of tables "
                               "([[route.segment]])")
        segments = [_segment_from_dict(seg, f"{source}: route.segment[{i}]")
                    for i, seg in enumerate(raw)]
        try:
            return cls(tuple(segments), driving_hours=hours)
        except SuspoptError as exc:
            raise SuspoptError(f"{source}: {exc}") from None

    @classmethod
    def from_toml(cls, path) -> Route:
        """Read a route file (keys as in the packaged ``reference_route.toml``)."""
        return cls.from_dict(read_toml(path), source=str(path))

    @classmethod
    def from_table(cls, table, driving_hours: float = 8.0, source: str | None = None) -> Route:
        """A route from a table of segments: a DataFrame, rows, or a .csv/.parquet/.geojson file.

        Columns (trips/route_table.py): ``name``, ``length_km`` [km], ``speed_limit_kmh``
        [km/h] and the road as ``iso8608`` ("A"-"H"), ``severity`` + ``waviness``, or
        ``iri`` [m/km] (+ optional ``waviness``, default 2).  A GeoJSON FeatureCollection
        of LineStrings carries them as properties; without ``length_km`` the length is the
        geometry's (haversine, Earth radius 6371.0088 km; suspopt.files.rows).

        Parameters
        ----------
        table : pandas.DataFrame, sequence of mapping, str or os.PathLike
            The segments, one per row, or the file holding them.
        driving_hours : float
            Driving time per day [h]; > 0 and <= 24.
        source : str, optional
            Name of the table in messages (default: the file name, or "table").

        Raises
        ------
        SuspoptError
            One line naming the file, the row and the column of the first bad value.
        """
        strict = True
        if isinstance(table, str) or hasattr(table, "__fspath__"):
            from ..files.rows import read_route_table

            source = source or str(table)
            strict = not str(table).lower().endswith(".geojson")
            rows = read_route_table(table)
        else:
            rows = rows_of(table)
        source = source or "table"
        segments = segments_from_rows(rows, source=source, strict=strict)
        try:
            return cls(tuple(segments), driving_hours=driving_hours)
        except SuspoptError as exc:
            raise SuspoptError(f"{source}: {exc}") from None

    def to_toml(self) -> str:
        """The route as TOML text in the format :meth:`from_toml` reads."""
        lines = ["[route]", f"driving_hours = {self.driving_hours!r}"]
        for s in self.segments:
            road = road_to_dict(s.road)
            road_txt = ", ".join(f"{k} = {v!r}" if not isinstance(v, str) else
                                 f"{k} = {json.dumps(v)}" for k, v in road.items())
            # km/h to 15 digits: 110 km/h stays 110.0, not 109.99999999999999
            lines += ["", "[[route.segment]]", f"name = {json.dumps(s.name)}",
                      f"length_km = {s.length / 1000.0!r}",
                      f"speed_limit_kmh = {float(f'{s.speed_limit / KMH:.15g}')!r}",
                      f"road = {{ {road_txt} }}"]
        return "\n".join(lines) + "\n"


def _segment_from_dict(seg, where: str) -> Segment:
    if not isinstance(seg, Mapping):
        raise SuspoptError(f"{where} must be a table")
    unknown = sorted(set(seg) - _SEGMENT_KEYS)
    if unknown:
        raise SuspoptError(f"{where}: unknown key {unknown[0]!r}; allowed keys: "
                           f"{', '.join(sorted(_SEGMENT_KEYS))}")
    missing = sorted(_SEGMENT_KEYS - set(seg))
    if missing:
        raise SuspoptError(f"{where}: missing key {missing[0]!r}")
    for k in ("length_km", "speed_limit_kmh"):
        v = seg[k]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise SuspoptError(f"{where}.{k} = {v!r} is not a number; it must be > 0")
        check_positive(f"{where}.{k}", v)
    if not isinstance(seg["name"], str) or not seg["name"]:
        raise SuspoptError(f"{where}.name = {seg['name']!r} must be a non-empty string")
    try:
        return Segment(name=seg["name"], length=seg["length_km"] * 1000.0,
                       road=road_from_dict(seg["road"], f"{where}.road", name=seg["name"]),
                       speed_limit=seg["speed_limit_kmh"] * KMH)
    except SuspoptError as exc:
        if str(exc).startswith(where):
            raise
        raise SuspoptError(f"{where}: {exc}") from None


def reference_route() -> Route:
    """The reference report's Task 3 route (data/reference_route.toml).

    160 km per trip: smooth 112 km (Phi = 1e-6, w = 3), rough 28 km
    (Phi = 10e-6, w = 2.5), very rough 20 km (Phi = 100e-6, w = 2); 110 km/h
    limit everywhere; 8 h of driving a day.
    """
    return Route.from_dict(read_packaged_toml("reference_route.toml"),
                           source="reference_route.toml")
