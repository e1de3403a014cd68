"""Routes, speed plans and the daily whole-body vibration exposure they cause.

A :class:`Route` is a list of :class:`Segment` (length, road, speed limit)
driven back and forth for ``driving_hours`` a day.  For a speed v_i on each
segment (the report's Task 3, Listing 3)::

    trip time          t = sum_i D_i / v_i                        [h]
    trips per day      N = driving_hours / t                      (fractional, as in the report)
    time on segment    T_i = N D_i / v_i                          [h per day]
    daily exposure     A(8) = sqrt( sum_i a_wi^2 T_i / 8 h )      (ISO 2631-1 Annex B)

with a_wi the Wk-weighted rms sprung-mass acceleration on segment i
(:func:`suspopt.spectral.rms` with ``weighting="Wk"``).  With an 8 h driving
day A(8) equals the report's time average sqrt(sum a_wi^2 T_i / sum T_i) (Eq. 27).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import SuspoptError, check_positive
from .iso2631 import REFERENCE_DURATION_HOURS
from .road import PowerLawRoad, iso8608_road
from .spectral import rms
from .vehicle import GRAVITY, QuarterCar, _read_packaged_toml, _read_toml

__all__ = ["Segment", "Route", "reference_route", "evaluate_speeds", "SpeedPlan",
           "road_from_dict"]

KMH = 1.0 / 3.6  # m/s per km/h


@dataclasses.dataclass(frozen=True)
class Segment:
    """One road type of a route.

    Parameters
    ----------
    name : str
        Segment name (a key of speed plans).
    length : float
        Length driven per trip [m]; > 0.
    road : road object
        Road spectrum (:class:`~suspopt.road.PowerLawRoad` or another road).
    speed_limit : float
        Highest speed allowed [m/s]; > 0.
    """

    name: str
    length: float
    road: Any
    speed_limit: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise SuspoptError(f"segment name = {self.name!r} must be a non-empty string")
        check_positive(f"segment {self.name!r} length", self.length, " [m]")
        check_positive(f"segment {self.name!r} speed_limit", self.speed_limit, " [m/s]")
        object.__setattr__(self, "length", float(self.length))
        object.__setattr__(self, "speed_limit", float(self.speed_limit))


def road_from_dict(spec, where: str = "road"):
    """Road from a route file's ``road = {...}`` table.

    Accepted forms: ``{severity = PHI, waviness = W}`` (a :class:`PowerLawRoad`)
    or ``{iso8608 = "A".."H"}``.
    """
    if not isinstance(spec, Mapping):
        raise SuspoptError(f"{where} must be a table like {{ severity = 1e-6, waviness = 3.0 }} "
                           f"or {{ iso8608 = \"B\" }}, got {spec!r}")
    keys = set(spec)
    if keys == {"iso8608"}:
        try:
            return iso8608_road(spec["iso8608"])
        except SuspoptError as exc:
            raise SuspoptError(f"{where}.iso8608: {exc}") from None
    if keys == {"severity", "waviness"}:
        for k in ("severity", "waviness"):
            v = spec[k]
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise SuspoptError(f"{where}.{k} = {v!r} is not a number; it must be > 0")
            check_positive(f"{where}.{k}", v)
        return PowerLawRoad(severity=float(spec["severity"]), waviness=float(spec["waviness"]))
    unknown = sorted(keys - {"severity", "waviness", "iso8608"})
    if unknown:
        raise SuspoptError(f"{where}: unknown key {unknown[0]!r}; allowed: severity and "
                           "waviness, or iso8608")
    raise SuspoptError(f"{where} must give both severity and waviness, or only iso8608; "
                       f"got keys {sorted(keys)}")


def _road_to_dict(road) -> dict:
    if isinstance(road, PowerLawRoad):
        return {"severity": float(road.severity), "waviness": float(road.waviness)}
    if hasattr(road, "to_dict"):
        return road.to_dict()
    raise SuspoptError(f"road {road!r} cannot be written to a route file")


_SEGMENT_KEYS = {"name", "length_km", "speed_limit_kmh", "road"}


@dataclasses.dataclass(frozen=True)
class Route:
    """A route: segments driven per trip and the daily driving time.

    Parameters
    ----------
    segments : sequence of Segment
        Distinct names.
    driving_hours : float
        Driving time per day [h]; > 0 and <= 24.
    """

    segments: tuple[Segment, ...]
    driving_hours: float = 8.0

    def __post_init__(self):
        segs = tuple(self.segments)
        if not segs:
            raise SuspoptError("route has no segment; give at least one [[route.segment]]")
        names = [s.name for s in segs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SuspoptError(f"route segment name {dup[0]!r} appears twice; names must differ")
        check_positive("driving_hours", self.driving_hours, " [h]")
        if self.driving_hours > 24:
            raise SuspoptError(f"driving_hours = {self.driving_hours!r} h is more than a day; "
                               "it must be in (0, 24]")
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "driving_hours", float(self.driving_hours))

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
        segments = []
        for i, seg in enumerate(raw):
            where = f"{source}: route.segment[{i}]"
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
            segments.append(Segment(name=seg["name"], length=seg["length_km"] * 1000.0,
                                    road=road_from_dict(seg["road"], f"{where}.road"),
                                    speed_limit=seg["speed_limit_kmh"] * KMH))
        try:
            return cls(tuple(segments), driving_hours=hours)
        except SuspoptError as exc:
            raise SuspoptError(f"{source}: {exc}") from None

    @classmethod
    def from_toml(cls, path) -> Route:
        """Read a route file (keys as in the packaged ``reference_route.toml``)."""
        return cls.from_dict(_read_toml(path), source=str(path))

    def to_toml(self) -> str:
        """The route as TOML text in the format :meth:`from_toml` reads."""
        lines = ["[route]", f"driving_hours = {self.driving_hours!r}"]
        for s in self.segments:
            road = _road_to_dict(s.road)
            road_txt = ", ".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                                 for k, v in road.items())
            lines += ["", "[[route.segment]]", f'name = "{s.name}"',
                      f"length_km = {s.length / 1000.0!r}",
                      f"speed_limit_kmh = {s.speed_limit / KMH!r}",
                      f"road = {{ {road_txt} }}"]
        return "\n".join(lines) + "\n"


def reference_route() -> Route:
    """The reference report's Task 3 route (data/reference_route.toml).

    160 km per trip: smooth 112 km (Phi = 1e-6, w = 3), rough 28 km
    (Phi = 10e-6, w = 2.5), very rough 20 km (Phi = 100e-6, w = 2); 110 km/h
    limit everywhere; 8 h of driving a day.
    """
    return Route.from_dict(_read_packaged_toml("reference_route.toml"),
                           source="reference_route.toml")


@dataclasses.dataclass(frozen=True)
class SpeedPlan:
    """A speed plan on a route and what it causes.

    Attributes
    ----------
    speeds_kmh : dict
        Speed per segment [km/h].
    segment_weighted_rms : dict
        Wk-weighted rms sprung-mass acceleration per segment [m/s^2].
    segment_hours : dict
        Time spent per day on each segment [h].
    segment_tyre_force_ratio : dict
        rms dynamic tyre force / static wheel load (m_s + m_u) g per segment [-].
    segment_travel_rms : dict
        rms suspension travel per segment [m].
    trip_hours : float
        Time of one trip [h].
    trips_per_day : float
        driving_hours / trip_hours (fractional) or the whole number driven.
    exposure : float
        Daily exposure A(8) [m/s^2].
    """

    speeds_kmh: dict
    segment_weighted_rms: dict
    segment_hours: dict
    segment_tyre_force_ratio: dict
    segment_travel_rms: dict
    trip_hours: float
    trips_per_day: float
    exposure: float

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (``exposure`` also as ``exposure_a8``)."""
        d = dataclasses.asdict(self)
        d["exposure_a8"] = d["exposure"]
        return d


def _speeds_to_array(route: Route, speeds_kmh) -> np.ndarray:
    if isinstance(speeds_kmh, Mapping):
        unknown = sorted(set(speeds_kmh) - set(route.names))
        if unknown:
            raise SuspoptError(f"speeds_kmh names segment {unknown[0]!r}, which is not on the "
                               f"route; segments: {', '.join(route.names)}")
        missing = [n for n in route.names if n not in speeds_kmh]
        if missing:
            raise SuspoptError(f"speeds_kmh has no speed for segment {missing[0]!r}")
        vals = [speeds_kmh[n] for n in route.names]
    elif isinstance(speeds_kmh, Sequence | np.ndarray):
        vals = list(np.asarray(speeds_kmh, dtype=float).ravel())
        if len(vals) != len(route.segments):
            raise SuspoptError(f"speeds_kmh has {len(vals)} values; the route has "
                               f"{len(route.segments)} segments ({', '.join(route.names)})")
    else:
        raise SuspoptError(f"speeds_kmh = {speeds_kmh!r} must be a mapping segment -> km/h or "
                           "a sequence in route order")
    out = np.asarray(vals, dtype=float)
    for name, v, seg in zip(route.names, out, route.segments, strict=True):
        check_positive(f"speed on segment {name!r}", v, " [km/h]")
        if v > seg.speed_limit / KMH * (1 + 1e-12):
            raise SuspoptError(f"speed on segment {name!r} = {v!r} km/h exceeds its speed limit "
                               f"{seg.speed_limit / KMH:g} km/h")
    return out


def segment_responses(qc: QuarterCar, route: Route, speeds, grid=None):
    """Per-segment (weighted accel rms [m/s^2], tyre-force rms [N], travel rms [m]) at
    ``speeds`` [m/s] (array in route order)."""
    aw, ft, tr = [], [], []
    for seg, v in zip(route.segments, speeds, strict=True):
        r = rms(qc, seg.road, float(v), ("sprung_accel", "tyre_force", "travel"), grid=grid,
                weighting="Wk")
        aw.append(r["sprung_accel"])
        ft.append(r["tyre_force"])
        tr.append(r["travel"])
    return np.array(aw), np.array(ft), np.array(tr)


def evaluate_speeds(qc: QuarterCar, route: Route, speeds_kmh, grid=None,
                    trips_per_day: float | None = None) -> SpeedPlan:
    """Exposure, trips and per-segment responses of a given speed plan (Task 3.1).

    Parameters
    ----------
    qc : QuarterCar
        One corner (scalar fields), e.g. ``reference_car().corner("front")``.
    route : Route
        The route.
    speeds_kmh : mapping or sequence
        Speed per segment [km/h] (by name, or in route order); each within the
        segment's speed limit.
    grid : FrequencyGrid, optional
        Quadrature rule (default: the accurate default).
    trips_per_day : float, optional
        Trips driven per day; default the fractional driving_hours / trip time
        (the report's count).  A smaller whole number leaves the rest of the
        day unexposed.

    Returns
    -------
    SpeedPlan
    """
    if qc.shape != ():
        raise SuspoptError(f"evaluate_speeds needs one design, got a batch of shape {qc.shape}")
    v_kmh = _speeds_to_array(route, speeds_kmh)
    v = v_kmh * KMH
    lengths = np.array([s.length for s in route.segments])
    seg_trip_hours = lengths / v / 3600.0
    trip_hours = float(seg_trip_hours.sum())
    max_trips = route.driving_hours / trip_hours
    if trips_per_day is None:
        trips = max_trips
    else:
        check_positive("trips_per_day", trips_per_day)
        if trips_per_day > max_trips * (1 + 1e-12):
            raise SuspoptError(f"trips_per_day = {trips_per_day!r} needs more than the "
                               f"{route.driving_hours:g} h driving day (at most {max_trips:.4g})")
        trips = float(trips_per_day)
    aw, ft, tr = segment_responses(qc, route, v, grid)
    hours = trips * seg_trip_hours
    exposure = float(np.sqrt(np.sum(aw**2 * hours) / REFERENCE_DURATION_HOURS))
    load = float((qc.sprung_mass + qc.unsprung_mass) * GRAVITY)
    names = route.names
    return SpeedPlan(
        speeds_kmh=dict(zip(names, map(float, v_kmh), strict=True)),
        segment_weighted_rms=dict(zip(names, map(float, aw), strict=True)),
        segment_hours=dict(zip(names, map(float, hours), strict=True)),
        segment_tyre_force_ratio=dict(zip(names, map(float, ft / load), strict=True)),
        segment_travel_rms=dict(zip(names, map(float, tr), strict=True)),
        trip_hours=trip_hours,
        trips_per_day=float(trips),
        exposure=exposure,
    )
