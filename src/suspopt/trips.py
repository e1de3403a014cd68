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

:func:`optimise_speeds` finds the plan with the most trips under A(8) and per-segment
limits (a convex program on power-law roads with w >= 2, certified by its duality gap;
multi-start SLSQP with JAX gradients otherwise), and :func:`codesign` the spring and
damper that, with their own optimal plan, give the most trips.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import InfeasibleError, SuspoptError, check_positive
from .iso2631 import EVDV_FACTOR, REFERENCE_DURATION_HOURS
from .road import PowerLawRoad, TabulatedRoad, iso8608_road
from .spectral import rms
from .vehicle import GRAVITY, QuarterCar, _read_packaged_toml, _read_toml

__all__ = ["Segment", "Route", "reference_route", "evaluate_speeds", "SpeedPlan",
           "road_from_dict", "optimise_speeds", "OptimalSpeedPlan", "codesign",
           "CodesignResult"]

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


def road_from_dict(spec, where: str = "road", name: str = "tabulated"):
    """Road from a route file's ``road = {...}`` table.

    Accepted forms: ``{severity = PHI, waviness = W}`` (a :class:`PowerLawRoad`),
    ``{iso8608 = "A".."H"}``, or a measured spectrum
    ``{spatial_frequency = [n_k ...], psd_values = [G_d(n_k) ...]}`` in [cycle/m] and
    [m^3] (a :class:`~suspopt.road.TabulatedRoad`, as :meth:`Route.to_toml` writes it).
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
    if keys == {"spatial_frequency", "psd_values"}:
        for k in ("spatial_frequency", "psd_values"):
            v = spec[k]
            if not isinstance(v, list) or not all(
                    isinstance(x, int | float) and not isinstance(x, bool) for x in v):
                raise SuspoptError(f"{where}.{k} = {v!r} must be a list of numbers")
        try:
            return TabulatedRoad(spec["spatial_frequency"], spec["psd_values"], name=name)
        except SuspoptError as exc:
            raise SuspoptError(f"{where}: {exc}") from None
    unknown = sorted(keys - {"severity", "waviness", "iso8608", "spatial_frequency",
                             "psd_values"})
    if unknown:
        raise SuspoptError(f"{where}: unknown key {unknown[0]!r}; allowed: severity and "
                           "waviness, or iso8608, or spatial_frequency and psd_values")
    raise SuspoptError(f"{where} must give both severity and waviness, or only iso8608, or "
                       f"both spatial_frequency and psd_values; got keys {sorted(keys)}")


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
                                    road=road_from_dict(seg["road"], f"{where}.road",
                                                        name=str(seg["name"])),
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
            road_txt = ", ".join(f"{k} = {v!r}" if not isinstance(v, str) else
                                 f"{k} = {json.dumps(v)}" for k, v in road.items())
            # km/h to 15 digits: 110 km/h stays 110.0, not 109.99999999999999
            lines += ["", "[[route.segment]]", f"name = {json.dumps(s.name)}",
                      f"length_km = {s.length / 1000.0!r}",
                      f"speed_limit_kmh = {float(f'{s.speed_limit / KMH:.15g}')!r}",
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

    @property
    def vdv_estimate(self) -> float:
        """The day's estimated vibration dose value eVDV [m/s^1.75] (iso2631.estimated_vdv).

        From each segment's weighted rms and daily hours; the EU 2002/44/EC VDV
        action and limit values are 9.1 and 21 m/s^1.75.
        """
        from .iso2631 import estimated_vdv

        names = list(self.segment_hours)
        return estimated_vdv([self.segment_weighted_rms[n] for n in names],
                             [self.segment_hours[n] for n in names])

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (``exposure`` also as ``exposure_a8``, and ``vdv_estimate``)."""
        d = dataclasses.asdict(self)
        d["exposure_a8"] = d["exposure"]
        d["vdv_estimate"] = self.vdv_estimate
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


# ---------------------------------------------------------------------------
# Trip-maximising speed plans (issue 4, item 3)
# ---------------------------------------------------------------------------
#
# Decision variables: the time of one trip spent on each segment, tau_i = D_i / v_i [h].
# On a power-law road the weighted mean square is a_i^2(v) = k_i v^(w_i - 1) exactly
# (road.py), k_i its value at 1 m/s (one model evaluation per segment), so the
# vibration dose of one trip on segment i is
#
#     a_i^2 tau_i = c_i tau_i^(p_i),   c_i = k_i (D_i / 3600)^(w_i - 1),   p_i = 2 - w_i.
#
# Fractional trips (the report's count): N = H / sum(tau), T_i = N tau_i and
# A(8)^2 = N sum_i c_i tau_i^p_i / 8 h.  Maximising N is minimising the trip time, and
# A(8) <= L is, multiplied by sum(tau) > 0, exactly
#
#     minimise sum_i tau_i   s.t.   H sum_i c_i tau_i^p_i  <=  8 L^2 sum_i tau_i,
#                                   tau_i >= l_i = D_i / v_max,i,
#
# convex for every w_i >= 2 (tau^p with p <= 0 is convex on tau > 0; w_i = 2 is a
# constant dose per trip, independent of speed).  Every per-segment limit
# (segment rms, tyre-force ratio, travel rms; each ~ v^((w-1)/2)) and the speed limit
# is an upper bound on v_i, i.e. the lower bound l_i.  The problem is separable with
# one coupling constraint, so its Lagrange dual is one-dimensional:
# tau_i(lambda) = max(l_i, (r c_i H |p_i| / K)^(1 / (1 - p_i))), K = 8 h L^2,
# r = lambda K / (1 - lambda K), which gives the exact refinement and a rigorous duality gap.

_LIMIT_FIELDS = (  # (argument, response key, unit)
    ("segment_rms_limit", "sprung_accel", "m/s^2"),
    ("tyre_force_ratio_limit", "tyre_force", "-"),
    ("travel_rms_limit", "travel", "m"),
)
_OUTPUTS3 = ("sprung_accel", "tyre_force", "travel")


@dataclasses.dataclass(frozen=True)
class OptimalSpeedPlan(SpeedPlan):
    """A speed plan found by :func:`optimise_speeds` (a :class:`SpeedPlan` plus solver facts).

    Attributes
    ----------
    success : bool
        True when a plan meeting every limit was found (scipy.optimize style).
    message : str
        What the solver did.
    certificate : dict
        ``global`` (bool: True only for the convex program's proven optimum),
        ``method``, and the optimality evidence: ``duality_gap_hours`` /
        ``relative_gap`` and ``kkt_residual`` (convex path) or the multi-start spread
        and ``kkt_residual`` (non-convex path); ``verified`` compares the plan's A(8)
        (and eVDV [m/s^1.75] when a VDV limit is set) re-evaluated by the model with
        the limits; with a VDV limit also ``multiplier_vdv``.
    limits : dict
        The limits the plan was solved under (None where not set), ``vdv_limit``
        [m/s^1.75] included.
    whole_trips : bool
        Whether ``trips_per_day`` is a whole number of trips.
    """

    success: bool = True
    message: str = ""
    certificate: dict = dataclasses.field(default_factory=dict)
    limits: dict = dataclasses.field(default_factory=dict)
    whole_trips: bool = False


def _check_limit(name, value, unit):
    if value is None:
        return None
    if isinstance(value, bool):
        raise SuspoptError(f"{name} = {value!r} is not a number; it must be > 0 [{unit}]")
    check_positive(name, value, f" [{unit}]")
    return float(value)


def _power_law(road) -> bool:
    return bool(getattr(road, "is_power_law", False)) and np.ndim(road.waviness) == 0


def _coefficients(qc, route, grid):
    """Mean squares at 1 m/s per segment, dict output -> array (n_seg,) + batch shape."""
    from .spectral import mean_square

    rows = [mean_square(qc, seg.road, 1.0, _OUTPUTS3, grid=grid, weighting="Wk")
            for seg in route.segments]
    return {k: np.stack([np.asarray(r[k], dtype=float) for r in rows]) for k in _OUTPUTS3}


def _limit_ms(limits, load):
    """Per-output mean-square caps (None where the limit is not set)."""
    caps = {}
    for name, key, _unit in _LIMIT_FIELDS:
        lim = limits.get(name)
        if lim is None:
            continue
        caps[key] = (name, (lim * load) ** 2 if key == "tyre_force" else lim ** 2)
    return caps


def _power_speed_bounds(route, coef, limits, load):
    """Highest admissible speed per segment [m/s] on power-law roads (array, batch ok).

    Raises InfeasibleError where a limit is not met at any speed (w <= 1 roads).
    """
    caps = _limit_ms(limits, load)
    vmax = []
    for i, seg in enumerate(route.segments):
        e = float(seg.road.waviness) - 1.0
        v = np.full(np.shape(coef["sprung_accel"][i]), seg.speed_limit)
        for key, (name, cap) in caps.items():
            k = coef[key][i]
            if e > 0:
                v = np.minimum(v, (cap / k) ** (1.0 / e))
            else:
                # rms does not grow with speed: the limit holds at all speeds or at the
                # top speed only if at all (w < 1 would need a lower bound: not supported)
                best = np.sqrt(k * seg.speed_limit ** e) / (load if key == "tyre_force" else 1)
                if np.any(k * seg.speed_limit ** e > cap * (1 + 1e-12)):
                    raise InfeasibleError(
                        f"{name} = {limits[name]:g} cannot be met on segment {seg.name!r}: its "
                        f"rms does not fall with speed (waviness {e + 1:g} <= 1); the lowest "
                        f"value any speed reaches is {float(np.min(best)):.4g}",
                        best=float(np.min(best)))
                if e < 0:
                    raise SuspoptError(f"segment {seg.name!r}: waviness {e + 1:g} < 1 (rms "
                                       "falls with speed) is not supported with per-segment "
                                       "limits")
        vmax.append(v)
    return np.stack(vmax)


def _seg_min(a, b, p, lo):
    """min over tau >= lo of a tau + b tau^p (a > 0, b >= 0, p <= 0) -> (tau, value)."""
    a, b, p, lo = np.broadcast_arrays(*map(np.asarray, (a, b, p, lo)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        free = np.where((p < 0) & (b > 0), (b * -p / a) ** (1.0 / (1.0 - p)), 0.0)
    tau = np.maximum(lo, np.nan_to_num(free, nan=0.0))
    return tau, a * tau + b * tau ** p


def _dual_solve(alpha, p, lo, kcap, iters=200):
    """Exact solution of min sum tau s.t. sum alpha tau^p <= kcap sum tau, tau >= lo.

    Vectorised over trailing batch axes (segments on axis 0).  Bisection on
    log r of the dual (module notes).  Returns tau (feasible side), lambda, gap.
    """
    alpha = np.asarray(alpha, float)
    lo = np.asarray(lo, float)
    p = np.asarray(p, float).reshape((-1,) + (1,) * (alpha.ndim - 1))

    def taus(r):
        free = np.where(p < 0, (r * alpha * -p / kcap) ** (1.0 / (1.0 - p)), 0.0)
        return np.maximum(lo, free)

    def g(tau):
        return np.sum(alpha * tau ** p, axis=0) - kcap * np.sum(tau, axis=0)

    inactive = g(lo) <= 0
    all_flat = bool(np.all(p == 0))
    if all_flat:  # every road w = 2: a linear program, sum tau = max(sum lo, sum alpha / kcap)
        total = np.maximum(lo.sum(0), alpha.sum(0) / kcap)
        tau = lo * (total / lo.sum(0))
        lam = np.where(inactive, 0.0, 1.0 / kcap)
        return tau, lam, np.zeros(np.shape(total))
    a_lo = np.full(np.shape(inactive), -80.0)
    a_hi = np.full(np.shape(inactive), 80.0)
    for _ in range(iters):
        mid = 0.5 * (a_lo + a_hi)
        feas = g(taus(np.exp(mid))) <= 0
        a_hi = np.where(feas, mid, a_hi)
        a_lo = np.where(feas, a_lo, mid)
        if np.all(a_hi - a_lo < 1e-15 * np.maximum(1.0, np.abs(a_hi))):
            break
    r = np.where(inactive, 0.0, np.exp(a_hi))
    tau = np.where(inactive, lo, taus(r))
    lam = r / (kcap * (1.0 + r))
    gap = np.sum(tau, 0) - _fractional_dual(lam, alpha, p, lo, kcap)
    return tau, lam, gap


def _fractional_dual(lam, alpha, p, lo, kcap):
    """Lagrange dual function of the fractional problem at multiplier lam (a lower bound)."""
    lam = np.asarray(lam, float)
    a = 1.0 - lam * kcap
    _, val = _seg_min(np.maximum(a, 1e-300), lam * alpha, p, lo)
    return np.where(a > 0, np.sum(val, axis=0), -np.inf)


def _cvxpy_solver():
    import cvxpy as cp

    for name in ("CLARABEL", "ECOS", "SCS"):
        if name in cp.installed_solvers():
            return name
    raise SuspoptError("no cvxpy conic solver (CLARABEL, ECOS or SCS) is installed")


def _cp_dose(cp, tau, coef, p):
    """sum_i coef_i tau_i^p_i as a cvxpy expression (p_i <= 0: convex)."""
    terms, const = [], 0.0
    for i, (c, pi) in enumerate(zip(coef, p, strict=True)):
        if pi == 0:
            const += float(c)
        elif pi == -1:
            terms.append(float(c) * cp.inv_pos(tau[i]))
        else:
            terms.append(float(c) * cp.power(tau[i], float(pi)))
    return (cp.sum(cp.hstack(terms)) if terms else 0.0) + const


def _solve_fractional_convex(c, p, lo, hours, limit):
    """Fractional-trip plan on w >= 2 roads: cvxpy, then the exact dual refinement."""
    import cvxpy as cp

    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    alpha = hours * c
    n = len(c)
    tau = cp.Variable(n)
    expo = _cp_dose(cp, tau, alpha, p) <= kcap * cp.sum(tau)
    cons = [expo, tau >= lo]
    prob = cp.Problem(cp.Minimize(cp.sum(tau)), cons)
    solver = _cvxpy_solver()
    prob.solve(solver=solver)
    if prob.status not in ("optimal", "optimal_inaccurate"):  # pragma: no cover
        raise SuspoptError(f"cvxpy ({solver}) returned status {prob.status!r}")
    tau_cvx = np.asarray(tau.value, float)
    lam_cvx = float(max(expo.dual_value, 0.0))
    tau_x, lam_x, _ = _dual_solve(alpha, p, lo, kcap)
    primal = float(tau_x.sum())
    lower = float(max(_fractional_dual(lam_x, alpha, p, lo, kcap),
                      _fractional_dual(lam_cvx, alpha, p, lo, kcap)))
    # KKT residual at the refined point: stationarity with mu_i = 1 + lam g_i' on bounds
    gprime = alpha * p * tau_x ** (p - 1) - kcap
    stat = 1.0 + lam_x * gprime
    at_bound = tau_x <= lo * (1 + 1e-12)
    mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
    viol = float(np.sum(alpha * tau_x ** p) - kcap * tau_x.sum())
    kkt = float(max(np.max(np.abs(stat - mu)), max(viol, 0.0) / kcap,
                    abs(lam_x * min(viol, 0.0)) / kcap, float(np.max(mu * (tau_x - lo)))))
    cert = {
        "global": True,
        "method": f"convex program in per-trip segment times (cvxpy/{solver}), refined by "
                  "the exact 1-D Lagrange dual",
        "duality_gap_hours": max(primal - lower, 0.0),
        "relative_gap": max(primal - lower, 0.0) / primal,
        "kkt_residual": kkt,
        "multiplier_exposure": float(lam_x),
        "solver_status": prob.status,
        "cvxpy_trip_hours": float(tau_cvx.sum()),
    }
    return tau_x, cert


def _solve_whole_convex(c, p, lo, hours, limit, trips, mode):
    """Fixed whole number of trips on w >= 2 roads (cvxpy).

    mode "fastest": min trip time s.t. N sum c tau^p <= 8 L^2 and N sum tau <= H;
    mode "min_exposure": min N sum c tau^p s.t. N sum tau <= H.
    Returns (tau, value, certificate) or (None, None, cert) when infeasible.
    """
    import cvxpy as cp

    kcap = REFERENCE_DURATION_HOURS * (limit ** 2 if limit is not None else 0.0)
    n = len(c)
    tau = cp.Variable(n)
    dose = trips * _cp_dose(cp, tau, c, p)
    time = trips * cp.sum(tau) <= hours
    solver = _cvxpy_solver()
    if mode == "fastest":
        expo = dose <= kcap
        prob = cp.Problem(cp.Minimize(cp.sum(tau)), [expo, time, tau >= lo])
    else:
        prob = cp.Problem(cp.Minimize(dose), [time, tau >= lo])
    prob.solve(solver=solver)
    if prob.status in ("infeasible", "infeasible_inaccurate"):
        return None, None, {"solver_status": prob.status}
    if prob.status not in ("optimal", "optimal_inaccurate"):  # pragma: no cover
        raise SuspoptError(f"cvxpy ({solver}) returned status {prob.status!r}")
    t = np.maximum(np.asarray(tau.value, float), lo)
    snapped = np.where(t <= lo * (1 + 1e-6), lo, t)  # solver tolerance off the bounds
    if (trips * snapped.sum() <= hours * (1 + 1e-12)
            and (mode != "fastest" or trips * np.sum(c * snapped ** p) <= kcap * (1 + 1e-9))):
        t = snapped
    if mode == "fastest" and trips * np.sum(c * t ** p) > kcap and np.any(p < 0):
        # restore exact feasibility (solver tolerance): slow the p < 0 segments by the
        # least factor that meets the exposure limit (their dose falls as tau grows)
        lo_s, hi_s = 1.0, 1.0 + 1e-3
        for _ in range(60):
            mid = 0.5 * (lo_s + hi_s)
            trial = np.where(p < 0, t * mid, t)
            lo_s, hi_s = (lo_s, mid) if trips * np.sum(c * trial ** p) <= kcap else (mid, hi_s)
        trial = np.where(p < 0, t * hi_s, t)
        if trips * np.sum(c * trial ** p) <= kcap and trips * trial.sum() <= hours * (1 + 1e-9):
            t = trial
    nu = float(max(time.dual_value, 0.0))
    if mode == "fastest":
        lam = float(max(expo.dual_value, 0.0))
        _, vals = _seg_min(1.0 + nu * trips, lam * trips * c, p, lo)
        lower = -lam * kcap - nu * hours + float(np.sum(vals))
        value = float(t.sum())
    else:
        if nu > 0:
            _, vals = _seg_min(nu * trips, trips * c, p, lo)
            lower = -nu * hours + float(np.sum(vals))
        else:
            lower = float(trips * np.sum(np.where(p == 0, c, 0.0)))
        value = float(trips * np.sum(c * t ** p))
    gap = max(value - lower, 0.0)
    cert = {"duality_gap": gap, "relative_gap": gap / max(abs(value), 1e-300),
            "solver_status": prob.status}
    return t, value, cert


# ----- the VDV limit (EU 2002/44/EC, eVDV of ISO 2631-1 / BS 6841) ----------------------
#
# The day's estimated VDV is eVDV^4 = 1.4^4 sum_i a_i^4 T_i, T_i in seconds (BS 6841:1987;
# ISO 2631-1:1997 6.3.2; iso2631.estimated_vdv).  On a power-law road a_i^4 = k_i^2
# v^(2 w_i - 2), so one trip's fourth-power dose on segment i is
#
#     a_i^4 tau_i = d_i tau_i^(q_i),   d_i = c_i^2 = k_i^2 (D_i / 3600)^(2 w_i - 2),
#                                      q_i = 3 - 2 w_i = 2 p_i - 1 <= -1  (w_i >= 2),
#
# convex in tau_i.  With fractional trips (N = H / sum tau) eVDV <= V is
#
#     sum_i beta_i tau_i^q_i <= V^4 sum_i tau_i,   beta_i = 1.4^4 3600 H d_i,
#
# the same form as the exposure constraint (alpha_i = H c_i, K = 8 h L^2).  With both
# constraints, divided by K and V^4 (A_i = alpha_i / K, B_i = beta_i / V^4), the
# Lagrangian is sum_i [(1 - l1 - l2) tau_i + l1 A_i tau_i^p_i + l2 B_i tau_i^q_i]: it
# separates per segment, each a 1-D convex minimisation (_seg_min3), and its minimiser
# depends on r_j = l_j / (1 - l1 - l2) only.  The exact solution is one of: the A(8)-only
# optimum (when it meets the VDV limit), the VDV-only optimum (when it meets the A(8)
# limit; both 1-D duals, _dual_solve), or both constraints active, found by Newton's
# method on the two constraint residuals in (ln r1, ln r2).  The dual function at the
# multipliers found is a rigorous lower bound on the trip time (the duality gap).

_VDV_K = EVDV_FACTOR ** 4 * 3600.0  # eVDV^4 = _VDV_K sum_i a_i^4 T_i with T_i in [h]


def _seg_min3(a, b, p, d, q, lo, iters=100):
    """min over tau >= lo of a tau + b tau^p + d tau^q -> (tau, value).

    a > 0, b >= 0, d >= 0, p <= 0, q <= 0, lo > 0 (arrays, broadcast).  The function is
    convex; its derivative f = a - tb tau^(p-1) - td tau^(q-1) (tb = -b p, td = -d q) is,
    in u = ln tau, increasing and concave, so Newton's method started where f <= 0 rises
    monotonically to the root without overshooting.  The start max(lo, tau_l), tau_l the
    larger of the points where one term alone equals a, has f <= 0 unless it is lo with
    f(lo) > 0, in which case the minimum is at the bound lo.
    """
    a, b, p, d, q, lo = np.broadcast_arrays(*(np.asarray(x, float) for x in (a, b, p, d, q,
                                                                              lo)))
    tb = np.where(p < 0, b * -p, 0.0)
    td = np.where(q < 0, d * -q, 0.0)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        xb = np.where(tb > 0, (tb / a) ** (1.0 / (1.0 - p)), 0.0)
        xd = np.where(td > 0, (td / a) ** (1.0 / (1.0 - q)), 0.0)
    tau = np.maximum(lo, np.nan_to_num(np.maximum(xb, xd), nan=0.0, posinf=0.0))
    for _ in range(iters):
        eb, ed = tb * tau ** (p - 1), td * tau ** (q - 1)
        f = a - eb - ed
        fu = (1 - p) * eb + (1 - q) * ed
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where((f < 0) & (fu > 0), -f / fu, 0.0)
        step = np.nan_to_num(step, nan=0.0, posinf=0.0)
        tau = tau * np.exp(step)
        if np.all(step <= 1e-15):
            break
    return tau, a * tau + b * tau ** p + d * tau ** q


def _vdv_residuals(tau, A, p, B, q):
    """(sum A tau^p / sum tau - 1, sum B tau^q / sum tau - 1): <= 0 is feasible."""
    total = tau.sum(0)
    return np.sum(A * tau ** p, 0) / total - 1.0, np.sum(B * tau ** q, 0) / total - 1.0


def _two_dual(l1, l2, A, p, B, q, lo):
    """Lagrange dual function of the normalised two-constraint fractional problem."""
    l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
    a = 1.0 - l1 - l2
    _, val = _seg_min3(np.maximum(a, 1e-300), l1 * A, p, l2 * B, q, lo)
    return np.where((a > 0) & (l1 >= 0) & (l2 >= 0), np.sum(val, 0), -np.inf)


def _two_newton(A, p, B, q, lo, s1, s2, tol=1e-14, iters=80):
    """Newton on both residuals = 0 in (s1, s2) = ln(r1, r2) (batch; module notes).

    Returns (tau, s1, s2, converged); a backtracking line search keeps
    max |residual| falling.
    """
    def at(s1, s2):
        tau, _ = _seg_min3(1.0, np.exp(s1) * A, p, np.exp(s2) * B, q, lo)
        return (tau, *_vdv_residuals(tau, A, p, B, q))

    tau, g1, g2 = at(s1, s2)
    for _ in range(iters):
        merit = np.maximum(np.abs(g1), np.abs(g2))
        if np.all(merit < tol):
            break
        r1, r2 = np.exp(s1), np.exp(s2)
        free = tau > lo * (1 + 1e-12)
        ap, bq = A * p * tau ** (p - 1), B * q * tau ** (q - 1)
        s_tau = r1 * A * p * (p - 1) * tau ** (p - 2) + r2 * B * q * (q - 1) * tau ** (q - 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            dt1 = np.where(free, -r1 * ap / s_tau, 0.0)
            dt2 = np.where(free, -r2 * bq / s_tau, 0.0)
            total = tau.sum(0)
            dg1, dg2 = (ap - (g1 + 1)) / total, (bq - (g2 + 1)) / total
            j11, j12 = np.sum(dg1 * dt1, 0), np.sum(dg1 * dt2, 0)
            j21, j22 = np.sum(dg2 * dt1, 0), np.sum(dg2 * dt2, 0)
            det = j11 * j22 - j12 * j21
            d1 = (-g1 * j22 + g2 * j12) / det
            d2 = (-j11 * g2 + j21 * g1) / det
        ok_dir = np.isfinite(d1) & np.isfinite(d2)
        d1 = np.clip(np.where(ok_dir, d1, 0.0), -20.0, 20.0)
        d2 = np.clip(np.where(ok_dir, d2, 0.0), -20.0, 20.0)
        step = np.ones_like(merit)
        done = (merit < tol) | ~ok_dir
        new = (tau, s1, s2, g1, g2)
        for _k in range(60):
            t_t, g1_t, g2_t = at(s1 + step * d1, s2 + step * d2)
            good = ~done & (np.maximum(np.abs(g1_t), np.abs(g2_t)) < merit)
            new = (np.where(good, t_t, new[0]), np.where(good, s1 + step * d1, new[1]),
                   np.where(good, s2 + step * d2, new[2]), np.where(good, g1_t, new[3]),
                   np.where(good, g2_t, new[4]))
            done = done | good
            if np.all(done):
                break
            step = np.where(done, step, 0.5 * step)
        moved = np.any(new[1] != s1) or np.any(new[2] != s2)
        tau, s1, s2, g1, g2 = new
        if not moved:
            break
    merit = np.maximum(np.abs(g1), np.abs(g2))
    return tau, s1, s2, merit < 1e-10


def _dual_solve_vdv(alpha, p, beta, q, lo, kcap, v4, start=None):
    """Exact solution of min sum tau s.t. sum alpha tau^p <= kcap sum tau,
    sum beta tau^q <= v4 sum tau, tau >= lo (batch over trailing axes; module notes).

    ``start``: optional normalised multipliers (l1, l2) to start Newton from.  Returns
    (tau feasible, lam1, lam2 (multipliers of the constraints as written), gap [h],
    converged, active) with active 0 = exposure only, 1 = VDV only, 2 = both.
    """
    alpha, beta, lo = (np.asarray(x, float) for x in (alpha, beta, lo))
    shape = (-1,) + (1,) * (alpha.ndim - 1)
    p, q = np.asarray(p, float).reshape(shape), np.asarray(q, float).reshape(shape)
    A, B = alpha / kcap, beta / v4
    tau1, lam1, gap1 = _dual_solve(alpha, p, lo, kcap)
    tau2, lam2, gap2 = _dual_solve(beta, q, lo, v4)
    case1 = _vdv_residuals(tau1, A, p, B, q)[1] <= 0
    case2 = ~case1 & (_vdv_residuals(tau2, A, p, B, q)[0] <= 0)
    case3 = ~case1 & ~case2
    tau = np.where(case1, tau1, tau2)
    l1 = np.where(case1, lam1 * kcap, 0.0)
    l2 = np.where(case2, lam2 * v4, 0.0)
    gap = np.where(case1, gap1, gap2)
    conv = np.ones(np.shape(case1), bool)
    if np.any(case3):
        def logr(lam, k):
            lk = np.clip(lam * k, 1e-300, 1 - 1e-16)
            return np.log(lk / (1.0 - lk))

        tries = [(logr(lam1, kcap), logr(lam2, v4))]
        if start is not None:
            a0 = max(1.0 - start[0] - start[1], 1e-300)
            if start[0] > 0 and start[1] > 0:
                tries.insert(0, (np.full(np.shape(case1), np.log(start[0] / a0)),
                                 np.full(np.shape(case1), np.log(start[1] / a0))))
        best = None
        for s1, s2 in tries:
            t3, s1, s2, ok3 = _two_newton(A, p, B, q, lo, s1, s2)
            if best is None:
                best = (t3, s1, s2, ok3)
            else:
                keep = best[3]
                best = tuple(np.where(keep, b, n) for b, n in zip(best[:3], (t3, s1, s2),
                                                                  strict=True)) + (keep | ok3,)
            if np.all(best[3] | ~case3):
                break
        t3, s1, s2, ok3 = best
        r1, r2 = np.exp(s1), np.exp(s2)
        # exact feasibility: raise both r (every free tau grows, both residuals fall)
        for k in range(80):
            g1, g2 = _vdv_residuals(t3, A, p, B, q)
            bad = (g1 > 0) | (g2 > 0)
            if not np.any(bad & case3):
                break
            f = np.where(bad, 1.0 + 1e-15 * 2.0 ** k, 1.0)
            r1, r2 = r1 * f, r2 * f
            t3, _ = _seg_min3(1.0, r1 * A, p, r2 * B, q, lo)
        a = 1.0 / (1.0 + np.exp(s1) + np.exp(s2))
        l1_3, l2_3 = np.exp(s1) * a, np.exp(s2) * a
        gap3 = t3.sum(0) - _two_dual(l1_3, l2_3, A, p, B, q, lo)
        tau = np.where(case3, t3, tau)
        l1, l2 = np.where(case3, l1_3, l1), np.where(case3, l2_3, l2)
        gap = np.where(case3, gap3, gap)
        conv = np.where(case3, ok3, conv)
    active = np.where(case1, 0, np.where(case2, 1, 2))
    return tau, l1 / kcap, l2 / v4, gap, conv, active


def _restore_feasible(tau, ok, grow, iters=80):
    """The least growth factor of tau (1 + 1e-15 2^k) that makes ok(tau) True."""
    if ok(tau):
        return tau
    for k in range(iters):
        trial = grow(tau, 1.0 + 1e-15 * 2.0 ** k)
        if ok(trial):
            return trial
    return tau  # pragma: no cover - the verification below reports any excess


def _solve_fractional_convex_vdv(c, p, lo, hours, limit, vdv):
    """Fractional-trip plan on w >= 2 roads under A(8) <= limit and eVDV <= vdv.

    The A(8)-only plan (:func:`_solve_fractional_convex`) is returned unchanged when it
    meets the VDV limit; otherwise cvxpy solves the two-constraint program and the exact
    dual (:func:`_dual_solve_vdv`) refines it, its dual function giving the lower bound.
    """
    import cvxpy as cp

    q = 2.0 * p - 1.0
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    v4 = vdv ** 4
    alpha, beta = hours * c, _VDV_K * hours * c ** 2
    A, B = alpha / kcap, beta / v4
    tau1, cert1 = _solve_fractional_convex(c, p, lo, hours, limit)
    if _vdv_residuals(tau1, A, p, B, q)[1] <= 0:
        return tau1, {**cert1, "multiplier_vdv": 0.0, "active_dose_limits":
                      ["exposure_a8"] if cert1["multiplier_exposure"] > 0 else []}
    n = len(c)
    tau = cp.Variable(n)
    expo = _cp_dose(cp, tau, A, p) <= cp.sum(tau)
    vcon = _cp_dose(cp, tau, B, q) <= cp.sum(tau)
    prob = cp.Problem(cp.Minimize(cp.sum(tau)), [expo, vcon, tau >= lo])
    solver = _cvxpy_solver()
    prob.solve(solver=solver)
    if prob.status not in ("optimal", "optimal_inaccurate"):  # pragma: no cover
        raise SuspoptError(f"cvxpy ({solver}) returned status {prob.status!r}")
    tau_cvx = np.asarray(tau.value, float)
    l_cvx = (float(max(expo.dual_value, 0.0)), float(max(vcon.dual_value, 0.0)))
    tau_x, lam1, lam2, _, conv, active = _dual_solve_vdv(alpha, p, beta, q, lo, kcap, v4,
                                                         start=l_cvx)
    l1, l2 = float(lam1) * kcap, float(lam2) * v4
    if not bool(conv):  # pragma: no cover - Newton failed: cvxpy's point, made feasible
        tau_x = _restore_feasible(
            np.maximum(tau_cvx, lo),
            lambda t: max(_vdv_residuals(t, A, p, B, q)) <= 0, lambda t, f: t * f)
        l1, l2 = l_cvx
    primal = float(tau_x.sum())
    lower = float(max(_two_dual(l1, l2, A, p, B, q, lo), _two_dual(*l_cvx, A, p, B, q, lo)))
    # KKT residual: stationarity with mu_i = dL/dtau_i >= 0 on the bounds
    stat = (1.0 + l1 * (A * p * tau_x ** (p - 1) - 1.0) + l2 * (B * q * tau_x ** (q - 1) - 1.0))
    at_bound = tau_x <= lo * (1 + 1e-12)
    mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
    g1, g2 = _vdv_residuals(tau_x, A, p, B, q)
    kkt = float(max(np.max(np.abs(stat - mu)), max(g1, 0.0), max(g2, 0.0),
                    abs(l1 * min(g1, 0.0)), abs(l2 * min(g2, 0.0)),
                    float(np.max(mu * (tau_x - lo)))))
    names = {0: ["exposure_a8"], 1: ["vdv"], 2: ["exposure_a8", "vdv"]}[int(active)]
    cert = {
        "global": True,
        "method": f"convex program in per-trip segment times with the A(8) and eVDV "
                  f"constraints (cvxpy/{solver}), refined by the exact dual (1-D duals, or "
                  "Newton on both multipliers) whose per-segment minima give the bound",
        "duality_gap_hours": max(primal - lower, 0.0),
        "relative_gap": max(primal - lower, 0.0) / primal,
        "kkt_residual": kkt,
        "multiplier_exposure": l1 / kcap,
        "multiplier_vdv": l2 / v4,
        "active_dose_limits": names,
        "solver_status": prob.status,
        "cvxpy_trip_hours": float(tau_cvx.sum()),
    }
    return tau_x, cert


def _solve_whole_vdv(C, E, p, q, lo, hours, trips, mode):
    """Fixed whole number of trips on w >= 2 roads with the A(8) and eVDV limits (cvxpy).

    Doses per trip normalised by their limits: C_i = c_i / (8 h L^2), E_i =
    1.4^4 3600 d_i / V^4.  mode "fastest": min trip time s.t. N sum C tau^p <= 1,
    N sum E tau^q <= 1, N sum tau <= H; "minmax": min t s.t. both normalised doses <= t
    and N sum tau <= H (N is feasible iff t <= 1); "min_vdv": min N sum E tau^q s.t.
    N sum C tau^p <= 1 and N sum tau <= H.  Returns (tau, value, certificate) or
    (None, None, cert) when infeasible.
    """
    import cvxpy as cp

    n = len(C)
    tau = cp.Variable(n)
    d1 = trips * _cp_dose(cp, tau, C, p)
    d2 = trips * _cp_dose(cp, tau, E, q)
    time = trips * cp.sum(tau) <= hours
    solver = _cvxpy_solver()
    if mode == "fastest":
        c1, c2 = d1 <= 1.0, d2 <= 1.0
        prob = cp.Problem(cp.Minimize(cp.sum(tau)), [c1, c2, time, tau >= lo])
    elif mode == "minmax":
        t = cp.Variable()
        prob = cp.Problem(cp.Minimize(t), [d1 <= t, d2 <= t, time, tau >= lo])
    else:
        c1 = d1 <= 1.0
        prob = cp.Problem(cp.Minimize(d2), [c1, time, tau >= lo])
    prob.solve(solver=solver)
    if prob.status in ("infeasible", "infeasible_inaccurate"):
        return None, None, {"solver_status": prob.status}
    if prob.status not in ("optimal", "optimal_inaccurate"):  # pragma: no cover
        raise SuspoptError(f"cvxpy ({solver}) returned status {prob.status!r}")
    if mode == "minmax":
        return np.asarray(tau.value, float), float(prob.value), {"solver_status": prob.status}
    tv = np.maximum(np.asarray(tau.value, float), lo)
    snapped = np.where(tv <= lo * (1 + 1e-6), lo, tv)

    def doses(x):
        return trips * np.sum(C * x ** p), trips * np.sum(E * x ** q)

    def ok(x):
        a, b = doses(x)
        return (a <= 1.0 and (mode != "fastest" or b <= 1.0)
                and trips * x.sum() <= hours * (1 + 1e-12))

    tv = snapped if ok(snapped) else tv
    # exact feasibility (solver tolerance): slow every segment by the least factor
    # (both doses fall as tau grows) within the 1e-9 time tolerance of the existing plans
    tv = _restore_feasible(tv, lambda x: (doses(x)[0] <= 1.0 and (mode != "fastest"
                                                                  or doses(x)[1] <= 1.0)
                                          and trips * x.sum() <= hours * (1 + 1e-9)),
                           lambda x, f: np.maximum(x * f, lo), iters=40)
    nu = float(max(time.dual_value, 0.0))
    l1 = float(max(c1.dual_value, 0.0))
    if mode == "fastest":
        l2 = float(max(c2.dual_value, 0.0))
        _, vals = _seg_min3(1.0 + nu * trips, l1 * trips * C, p, l2 * trips * E, q, lo)
        lower = -l1 - l2 - nu * hours + float(np.sum(vals))
        value = float(tv.sum())
    else:
        l2 = 0.0
        a = np.full(n, nu * trips)
        if nu > 0:
            _, vals = _seg_min3(a, l1 * trips * C, p, trips * E, q, lo)
            lower = -l1 - nu * hours + float(np.sum(vals))
        else:
            lower = -np.inf
        value = float(doses(tv)[1])
    gap = max(value - lower, 0.0)
    cert = {"duality_gap": gap, "relative_gap": gap / max(abs(value), 1e-300),
            "multiplier_exposure": l1, "multiplier_vdv": l2, "multiplier_time": nu,
            "solver_status": prob.status}
    return tv, value, cert


def _whole_convex_vdv(c, p, lo, hours, limit, vdv):
    """Largest whole number of trips on w >= 2 roads under A(8) and eVDV, fastest plan.

    The A(8)-only answer (:func:`_whole_convex`) is returned unchanged when it meets the
    VDV limit; otherwise N is lowered from there until the min-max program of both
    normalised doses reaches <= 1, and that N's fastest plan is solved.
    """
    q = 2.0 * p - 1.0
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    v4 = vdv ** 4
    C, E = c / kcap, _VDV_K * c ** 2 / v4
    tau, n_a8, cert = _whole_convex(c, p, lo, hours, limit)
    if n_a8 * np.sum(E * tau ** q) <= 1.0:
        return tau, n_a8, {**cert, "multiplier_vdv": 0.0}
    n_a8 = int(n_a8)
    for n in range(n_a8, 0, -1):
        _, t_min, _ = _solve_whole_vdv(C, E, p, q, lo, hours, n, "minmax")
        if t_min is None or t_min > 1.0 + 1e-9:
            continue
        tau, _, cert = _solve_whole_vdv(C, E, p, q, lo, hours, n, "fastest")
        if tau is None:  # pragma: no cover - min-max said feasible
            continue
        cert = {"global": True,
                "method": f"largest feasible whole N under A(8) and eVDV (min-max dose convex "
                          f"programs for N = {n_a8}..{n}), then the fastest plan for N "
                          f"(cvxpy/{_cvxpy_solver()})",
                "candidates_checked": n_a8 - n + 1, **cert}
        return tau, float(n), cert
    # no whole trip: the lowest eVDV one trip reaches (alone, and under the A(8) limit)
    _, e_min, _ = _solve_whole_convex(E, q, lo, hours, None, 1, "min_exposure")
    best = float((e_min * v4) ** 0.25)
    if best > vdv:
        raise InfeasibleError(
            f"vdv_limit = {vdv:g} m/s^1.75 cannot be met with even one whole trip in "
            f"{hours:g} h: the lowest eVDV of one trip is {best:.4g} m/s^1.75", best=best)
    _, e_a8, _ = _solve_whole_vdv(C, E, p, q, lo, hours, 1, "min_vdv")  # pragma: no cover
    best = float((e_a8 * v4) ** 0.25) if e_a8 is not None else best  # pragma: no cover
    raise InfeasibleError(  # pragma: no cover - needs segments trading A(8) against VDV
        f"vdv_limit = {vdv:g} m/s^1.75 and exposure_limit = {limit:g} m/s^2 cannot be met "
        f"together with even one whole trip in {hours:g} h: the lowest eVDV of one trip "
        f"with A(8) <= {limit:g} is {best:.4g} m/s^1.75", best=best)


# ----- the non-convex path: JAX gradients, SLSQP from several starts -------------------

def _dose_trip4(x, qc, roads, lengths_h, omega, weights):
    """[sum a_i^2 tau_i [m^2/s^4 h], sum tau_i [h], sum a_i^4 tau_i [m^4/s^8 h]] of one trip.

    At speeds v = exp(x) [m/s], the full model on every segment (pure JAX): the
    A(8) dose, the trip time and the fourth-power dose of the eVDV (ISO 2631-1 /
    BS 6841).
    """
    from ._jax import jnp
    from .spectral import _mean_squares

    v = jnp.exp(x)
    a2 = jnp.stack([_mean_squares(qc, r, v[i], omega, weights, ("sprung_accel",), "Wk")[0]
                    for i, r in enumerate(roads)])
    tau = lengths_h / v
    return jnp.stack([jnp.sum(a2 * tau), jnp.sum(tau), jnp.sum(a2 ** 2 * tau)])


def _dose_trip(x, qc, roads, lengths_h, omega, weights):
    """[dose of one trip sum a_i^2 tau_i [m^2/s^4 h], trip time sum tau_i [h]]
    (the first two entries of :func:`_dose_trip4`)."""
    return _dose_trip4(x, qc, roads, lengths_h, omega, weights)[:2]


_JACOBIANS = {}


def _values_and_jacobian(fun, x, *args):
    """(values, Jacobian d/dx) of ``fun(x, *args)`` as numpy, jitted once per function
    (and, by jit, once per route structure)."""
    if fun not in _JACOBIANS:
        from ._jax import jax

        _JACOBIANS[fun] = jax.jit(lambda *a: (fun(*a), jax.jacfwd(fun)(*a)))
    val, jac = _JACOBIANS[fun](x, *args)
    return np.asarray(val), np.asarray(jac)


def _last_point_cache(values_and_jacobian, args):
    """x -> values_and_jacobian(x, *args), remembering the last point (SLSQP asks for the
    objective, the constraints and their gradients at the same x in turn)."""
    from ._jax import jnp

    memo = {}

    def ev(x):
        key = np.asarray(x, float).tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = values_and_jacobian(jnp.asarray(x, dtype=float), *args)
        return memo[key]
    return ev


def _dose_trip_jac(x, qc, roads, lengths_h, omega, weights):
    """(values, Jacobian d/dx) of :func:`_dose_trip`."""
    return _values_and_jacobian(_dose_trip, x, qc, roads, lengths_h, omega, weights)


def _dose_trip4_jac(x, qc, roads, lengths_h, omega, weights):
    """(values, Jacobian d/dx) of :func:`_dose_trip4`."""
    return _values_and_jacobian(_dose_trip4, x, qc, roads, lengths_h, omega, weights)


def _general_speed_bounds(qc, route, limits, load, grid, n_grid=48):
    """Admissible speed interval [v_lo, v_hi] per segment for any road, from a log grid
    of speeds (one batched model evaluation) refined by bisection at the top end."""
    from .spectral import mean_square

    caps = _limit_ms(limits, load)
    lo, hi = [], []
    for seg in route.segments:
        vs = np.geomspace(seg.speed_limit * 1e-3, seg.speed_limit, n_grid)
        if not caps:
            lo.append(vs[0])
            hi.append(vs[-1])
            continue
        keys = tuple(caps)

        def ms_at(v, seg=seg, keys=keys):
            r = mean_square(qc, seg.road, v, keys, grid=grid, weighting="Wk")
            return [np.asarray(r[k]) for k in keys]

        ms = ms_at(vs)
        good = np.all([m <= cap * (1 + 1e-12) for m, (_n, cap) in
                       zip(ms, caps.values(), strict=True)], axis=0)
        if not good.any():
            worst = {n: float(np.min(np.sqrt(m) / (load if key == "tyre_force" else 1.0)))
                     for (key, (n, _c)), m in zip(caps.items(), ms, strict=True)}
            nm = min(worst, key=lambda n: worst[n] / limits[n])
            raise InfeasibleError(f"{nm} = {limits[nm]:g} cannot be met on segment "
                                  f"{seg.name!r} at any speed up to its limit; the lowest "
                                  f"value reached is {worst[nm]:.4g}", best=worst[nm])
        top = int(np.nonzero(good)[0].max())
        bot = top
        while bot > 0 and good[bot - 1]:
            bot -= 1
        v_hi = vs[top]
        if top < n_grid - 1:  # bisect between the admissible and the next speed
            a, b = vs[top], vs[top + 1]
            for _ in range(40):
                m = np.sqrt(a * b)
                ok = all(float(x) <= cap for x, (_n, cap) in
                         zip(ms_at(m), caps.values(), strict=True))
                a, b = (m, b) if ok else (a, m)
            v_hi = a
        lo.append(vs[bot])
        hi.append(v_hi)
    return np.array(lo), np.array(hi)


def _solve_general(qc, route, grid, v_lo, v_hi, limit, mode, trips=None, n_random=4,
                   seed=0, vdv=None):
    """Non-convex plan by SLSQP with JAX gradients from several starts.

    Variables x = ln v.  mode "fractional": min trip time s.t. H sum a^2 tau <= 8 L^2
    sum tau; "fastest": min trip time s.t. N sum a^2 tau <= 8 L^2, N sum tau <= H;
    "min_exposure": min of A(8)^2 (fractional when trips is None, else N trips).
    With ``vdv`` [m/s^1.75] "fractional" and "fastest" also impose eVDV <= vdv
    (1.4^4 3600 N sum a^4 tau <= vdv^4, ISO 2631-1 / BS 6841), and mode "min_vdv"
    minimises eVDV^4 / vdv^4 (under the time budget only).
    Returns (x, value, info) with x = None when no start was feasible.
    """
    from ._jax import jnp
    from .spectral import default_grid

    grid = default_grid() if grid is None else grid
    args = (qc, tuple(s.road for s in route.segments),
            jnp.asarray([s.length / 3600.0 for s in route.segments]),
            jnp.asarray(grid.omega), jnp.asarray(grid.weights))
    hours = route.driving_hours
    ref = REFERENCE_DURATION_HOURS
    kcap = ref * (limit ** 2 if limit is not None else 0.0)
    if vdv is not None:
        return _solve_general_vdv(args, v_lo, v_hi, hours, kcap, vdv, mode, trips, n_random,
                                  seed)
    ev = _last_point_cache(_dose_trip_jac, args)

    # objective f(x) and constraints g(x) >= 0 with gradients, from (dose, trip)
    def parts(x):
        (dose, trip), (gd, gt) = ev(x)
        if mode == "fractional":
            return trip, gt, [((kcap * trip - hours * dose) / kcap,
                               (kcap * gt - hours * gd) / kcap)]
        if mode == "fastest":
            return trip, gt, [((kcap - trips * dose) / kcap, -trips * gd / kcap),
                              ((hours - trips * trip) / hours, -trips * gt / hours)]
        if trips is None:
            return (hours * dose / trip / ref, hours * (gd * trip - dose * gt) / trip**2 / ref,
                    [])
        return (trips * dose / ref, trips * gd / ref,
                [((hours - trips * trip) / hours, -trips * gt / hours)])

    return _multistart_slsqp(parts, v_lo, v_hi, n_random, seed)


def _multistart_slsqp(parts, v_lo, v_hi, n_random, seed):
    """SLSQP from several starts on parts(x) -> (f, grad f, [(g_j, grad g_j)]) (g >= 0);
    the best feasible local optimum, its KKT residual and the spread of the optima."""
    import scipy.optimize as so_opt

    n_cons = len(parts(np.log(v_hi))[2])
    constraints = [{"type": "ineq", "fun": (lambda x, j=j: float(parts(x)[2][j][0])),
                    "jac": (lambda x, j=j: np.asarray(parts(x)[2][j][1]))}
                   for j in range(n_cons)]
    xl, xh = np.log(v_lo), np.log(v_hi)
    rng = np.random.default_rng(seed)
    starts = [xh, np.maximum(xh - 0.7, xl), np.maximum(xh - 2.3, xl), 0.5 * (xl + xh)]
    starts += [xl + (xh - xl) * rng.uniform(0.3, 1.0, xh.size) for _ in range(n_random)]
    found = []
    for x0 in starts:
        res = so_opt.minimize(lambda x: float(parts(x)[0]), x0,
                              jac=lambda x: np.asarray(parts(x)[1]),
                              bounds=list(zip(xl, xh, strict=True)), constraints=constraints,
                              method="SLSQP", options={"maxiter": 300, "ftol": 1e-13})
        x = np.clip(res.x, xl, xh)
        if all(c >= -1e-9 for c, _ in parts(x)[2]):
            found.append((float(parts(x)[0]), x))
    if not found:
        return None, np.inf, {"starts": len(starts), "feasible_starts": 0}
    found.sort(key=lambda t: t[0])
    best_val, best_x = found[0]
    # KKT residual: the gradient must be a non-negative combination of the active
    # constraint gradients and bound normals (non-negative least squares)
    f, g, cs = parts(best_x)
    g = np.asarray(g)
    cols = [np.asarray(cj) for cv, cj in cs if cv < 1e-7]
    eye = np.eye(best_x.size)
    # stationarity: grad f = sum_j lambda_j grad g_j + sum mu_i grad(bound_i), all >= 0;
    # x_i >= xl_i has gradient +e_i, xh_i >= x_i has -e_i
    cols += [eye[i] for i in range(best_x.size) if best_x[i] <= xl[i] + 1e-9]
    cols += [-eye[i] for i in range(best_x.size) if best_x[i] >= xh[i] - 1e-9]
    if cols:
        _, resid = so_opt.nnls(np.array(cols).T, g)
    else:
        resid = float(np.linalg.norm(g))
    info = {"starts": len(starts), "feasible_starts": len(found),
            "spread_of_local_optima": float(found[-1][0] - best_val),
            "kkt_residual": float(resid / max(np.linalg.norm(g), 1e-300))}
    return best_x, best_val, info


def _solve_general_vdv(args, v_lo, v_hi, hours, kcap, vdv, mode, trips, n_random, seed):
    """:func:`_solve_general` with the eVDV limit (modes fractional, fastest, min_vdv)."""

    v4 = vdv ** 4
    ev = _last_point_cache(_dose_trip4_jac, args)

    # eVDV^4 = _VDV_K N sum a^4 tau (tau in h), N = H / trip for fractional trips
    def parts(x):
        (dose, trip, d4), (gd, gt, g4) = ev(x)
        if mode == "fractional":
            return trip, gt, [((kcap * trip - hours * dose) / kcap,
                               (kcap * gt - hours * gd) / kcap),
                              ((v4 * trip - _VDV_K * hours * d4) / v4,
                               (v4 * gt - _VDV_K * hours * g4) / v4)]
        if mode == "fastest":
            return trip, gt, [((kcap - trips * dose) / kcap, -trips * gd / kcap),
                              ((hours - trips * trip) / hours, -trips * gt / hours),
                              ((v4 - trips * _VDV_K * d4) / v4, -trips * _VDV_K * g4 / v4)]
        if trips is None:  # min_vdv, fractional
            return (_VDV_K * hours * d4 / trip / v4,
                    _VDV_K * hours * (g4 * trip - d4 * gt) / trip ** 2 / v4, [])
        return (trips * _VDV_K * d4 / v4, trips * _VDV_K * g4 / v4,
                [((hours - trips * trip) / hours, -trips * gt / hours)])

    return _multistart_slsqp(parts, v_lo, v_hi, n_random, seed)


# ----- public entry point ---------------------------------------------------------------

def optimise_speeds(qc: QuarterCar, route: Route, exposure_limit: float = 1.15,
                    segment_rms_limit: float | None = None,
                    tyre_force_ratio_limit: float | None = None,
                    travel_rms_limit: float | None = None, whole_trips: bool = False,
                    grid=None, vdv_limit: float | None = None) -> OptimalSpeedPlan:
    """The speed plan that maximises trips per day under whole-body-vibration limits.

    Maximises N = driving_hours / trip time subject to

    * A(8) = sqrt(sum_i a_wi^2 T_i / 8 h) <= ``exposure_limit`` (ISO 2631-1 Annex B;
      EU 2002/44/EC limit value 1.15 m/s^2), T_i the daily time on segment i;
    * optionally, on every segment: Wk-weighted rms sprung acceleration <=
      ``segment_rms_limit``; rms dynamic tyre force / static wheel load
      (m_s + m_u) g <= ``tyre_force_ratio_limit``; rms suspension travel <=
      ``travel_rms_limit``;
    * optionally, the day's estimated vibration dose value
      eVDV = (sum_i (1.4 a_wi)^4 T_i)^(1/4) <= ``vdv_limit``, T_i in seconds
      (BS 6841:1987; ISO 2631-1:1997 6.3.2; :func:`suspopt.iso2631.estimated_vdv`;
      EU 2002/44/EC limit value 21 m/s^1.75, action value 9.1);
    * each segment's speed limit.

    Parameters
    ----------
    qc : QuarterCar
        One corner (scalar fields).
    route : Route
        The route (segments, driving hours).
    exposure_limit : float
        Daily exposure limit A(8) [m/s^2], > 0.
    segment_rms_limit : float, optional
        Weighted rms acceleration limit on each segment [m/s^2] (the report's Table 4).
    tyre_force_ratio_limit : float, optional
        rms dynamic tyre force / static wheel load limit [-] (road holding).
    travel_rms_limit : float, optional
        rms suspension travel limit [m].
    whole_trips : bool
        False (default): fractional trips driven over the whole driving day (the
        report's count).  True: the largest whole number N of trips that can be driven
        within ``driving_hours`` under the limits; the plan returned is the one that
        drives those N trips in the least time (the rest of the day is idle, with zero
        exposure; A(8) is still over 8 h).
    grid : FrequencyGrid, optional
        Quadrature rule (default accurate rule).
    vdv_limit : float, optional
        Limit on the day's eVDV [m/s^1.75], > 0 (EU 2002/44/EC VDV limit value 21,
        action value 9.1).  None (default): no VDV limit; the plan and its certificate
        are exactly those without the argument.  When set, the verification includes
        the plan's eVDV.

    Returns
    -------
    OptimalSpeedPlan
        Speeds [km/h], trips, A(8) and per-segment responses re-evaluated by the model
        (:func:`evaluate_speeds`), with ``success``, ``message`` and ``certificate``.

    Raises
    ------
    InfeasibleError
        When no plan meets the limits; ``.best`` is the lowest value reachable.  With
        fractional trips on roads whose rms falls as speed falls (waviness w > 1), A(8)
        can be made as small as wanted by driving slowly (fewer trips), so only a
        per-segment limit on a w <= 1 road can be infeasible; with ``whole_trips`` at
        least one trip must fit in the driving day, and the lowest A(8) of one trip
        (a convex program of its own) is reported.  The same holds for ``vdv_limit``:
        only whole trips can be infeasible, and ``.best`` is the lowest eVDV one trip
        reaches [m/s^1.75].

    Notes
    -----
    On power-law roads with every waviness w_i >= 2 the problem is the convex program
    of the module notes (decisions: per-trip segment times tau_i = D_i / v_i), solved by
    cvxpy and refined by its exact one-dimensional dual; the certificate is global and
    carries the duality gap and KKT residual.  Otherwise (w < 2, or roads that are not
    power laws, evaluated by the full model at every speed) SLSQP with JAX gradients is
    run from several starts and the certificate says ``global: False``.

    With ``vdv_limit`` the convex program gains the constraint
    sum_i beta_i tau_i^q_i <= V^4 sum_i tau_i (q_i = 3 - 2 w_i, module notes), also
    convex for w_i >= 2; the certificate's lower bound is the Lagrange dual function at
    both multipliers (``multiplier_exposure``, ``multiplier_vdv``).  When the VDV limit
    does not bind, the A(8)-only plan is returned unchanged.
    """
    if not isinstance(qc, QuarterCar) or qc.shape != ():
        raise SuspoptError("optimise_speeds needs one QuarterCar with scalar fields")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    limits = {"exposure_limit": _check_limit("exposure_limit", exposure_limit, "m/s^2")}
    if limits["exposure_limit"] is None:
        raise SuspoptError("exposure_limit = None is not allowed; it must be > 0 [m/s^2]")
    for name, _key, unit in _LIMIT_FIELDS:
        limits[name] = _check_limit(name, locals()[name], unit)
    vdv = limits["vdv_limit"] = _check_limit("vdv_limit", vdv_limit, "m/s^1.75")
    if not isinstance(whole_trips, bool | np.bool_):
        raise SuspoptError(f"whole_trips = {whole_trips!r} must be True or False")
    limit = limits["exposure_limit"]
    load = float(qc.static_wheel_load)
    hours = route.driving_hours
    lengths = np.array([s.length for s in route.segments])
    convex = all(_power_law(s.road) and float(s.road.waviness) >= 2.0 for s in route.segments)

    if convex:
        coef = _coefficients(qc, route, grid)
        vmax = _power_speed_bounds(route, coef, limits, load)
        p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
        c = coef["sprung_accel"] * (lengths / 3600.0) ** (1.0 - p)
        lo = lengths / vmax / 3600.0
        if vdv is not None:
            if not whole_trips:
                tau, cert = _solve_fractional_convex_vdv(c, p, lo, hours, limit, vdv)
                trips = None
            else:
                tau, trips, cert = _whole_convex_vdv(c, p, lo, hours, limit, vdv)
        elif not whole_trips:
            tau, cert = _solve_fractional_convex(c, p, lo, hours, limit)
            trips = None
        else:
            tau, trips, cert = _whole_convex(c, p, lo, hours, limit)
    else:
        v_lo, v_hi = _general_speed_bounds(qc, route, limits, load, grid)
        tau, trips, cert = _general_plan(qc, route, grid, v_lo, v_hi, limit, whole_trips,
                                         vdv=vdv)

    speeds = lengths / (tau * 3600.0)
    vlim = np.array([s.speed_limit for s in route.segments])
    speeds_kmh = np.minimum(speeds, vlim) / KMH
    plan = evaluate_speeds(qc, route, speeds_kmh, grid=grid, trips_per_day=trips)
    checks = {"exposure_a8": (plan.exposure, limit)}
    for name, _key, _u in _LIMIT_FIELDS:
        if limits[name] is not None:
            vals = {"segment_rms_limit": plan.segment_weighted_rms,
                    "tyre_force_ratio_limit": plan.segment_tyre_force_ratio,
                    "travel_rms_limit": plan.segment_travel_rms}[name]
            checks[name] = (max(vals.values()), limits[name])
    if vdv is not None:
        checks["vdv_estimate"] = (plan.vdv_estimate, vdv)
    worst = max(v / lim - 1.0 for v, lim in checks.values())
    cert["verified"] = bool(worst <= 1e-6)
    cert["max_relative_limit_excess"] = float(worst)
    cert["plan"] = "fastest whole trips" if whole_trips else "fractional trips"
    evdv = f", eVDV = {plan.vdv_estimate:.4g} m/s^1.75" if vdv is not None else ""
    msg = (f"{plan.trips_per_day:.4g} trips/day at A(8) = {plan.exposure:.4g} m/s^2{evdv} "
           f"({'certified global optimum' if cert['global'] else 'best of several local optima'})")
    return OptimalSpeedPlan(**{f.name: getattr(plan, f.name)
                               for f in dataclasses.fields(SpeedPlan)},
                            success=cert["verified"], message=msg, certificate=cert,
                            limits=limits, whole_trips=bool(whole_trips))


def _check_one_trip_fits(n_top, trip_hours, hours):
    if n_top < 1:
        raise InfeasibleError(f"whole_trips: one trip at the highest admissible speeds takes "
                              f"{trip_hours:.4g} h, more than the {hours:g} h driving day",
                              best=float(trip_hours))


def _whole_convex(c, p, lo, hours, limit):
    """Largest whole number of trips on w >= 2 roads and its fastest plan."""
    n_top = int(np.floor(hours / lo.sum() * (1 + 1e-12)))
    _check_one_trip_fits(n_top, lo.sum(), hours)
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    best_one = None
    for n in range(n_top, 0, -1):
        _, e_min, e_cert = _solve_whole_convex(c, p, lo, hours, None, n, "min_exposure")
        if n == 1:
            best_one = e_min
        if e_min is None or e_min > kcap * (1 + 1e-9):
            continue
        tau, _, cert = _solve_whole_convex(c, p, lo, hours, limit, n, "fastest")
        if tau is None:  # pragma: no cover - min_exposure said feasible
            continue
        cert = {"global": True,
                "method": f"largest feasible whole N (min-exposure convex programs for N = "
                          f"{n_top}..{n}), then the fastest plan for N (cvxpy/{_cvxpy_solver()})",
                "candidates_checked": n_top - n + 1, **cert}
        return tau, float(n), cert
    best = float(np.sqrt(best_one / REFERENCE_DURATION_HOURS)) if best_one is not None else None
    raise InfeasibleError(
        f"exposure_limit = {limit:g} m/s^2 cannot be met with even one whole trip in "
        f"{hours:g} h: the lowest A(8) of one trip is {best:.4g} m/s^2", best=best)


def _general_vdv_infeasible(qc, route, grid, v_lo, v_hi, limit, vdv, trips):
    """Raise InfeasibleError for the non-convex path with a VDV limit: the A(8) message
    when A(8) alone cannot be met, else the lowest eVDV found (local search)."""
    hours = route.driving_hours
    _, best, _ = _solve_general(qc, route, grid, v_lo, v_hi, limit, "min_exposure",
                                trips=trips)
    best = float(np.sqrt(best))
    within = f" with even one whole trip in {hours:g} h" if trips is not None else ""
    if best > limit:
        raise InfeasibleError(f"exposure_limit = {limit:g} m/s^2 cannot be met{within}: the "
                              f"lowest A(8) found is {best:.4g} m/s^2 (local search, not "
                              "proven)", best=best)
    _, b4, _ = _solve_general(qc, route, grid, v_lo, v_hi, limit, "min_vdv", trips=trips,
                              vdv=vdv)
    best = float((b4 * vdv ** 4) ** 0.25)
    together = "" if best > vdv else f" together with exposure_limit = {limit:g} m/s^2"
    raise InfeasibleError(f"vdv_limit = {vdv:g} m/s^1.75 cannot be met{together}{within}: "
                          f"the lowest eVDV found is {best:.4g} m/s^1.75 (local search, not "
                          "proven)", best=best)


def _general_plan(qc, route, grid, v_lo, v_hi, limit, whole_trips, vdv=None):
    lengths = np.array([s.length for s in route.segments])
    hours = route.driving_hours
    method = "SLSQP with JAX gradients from several starts (not convex: no global proof)"
    if vdv is not None:
        method = method.replace("starts", "starts, A(8) and eVDV constraints")
    if not whole_trips:
        x, val, info = _solve_general(qc, route, grid, v_lo, v_hi, limit, "fractional",
                                      vdv=vdv)
        if x is None and vdv is not None:
            _general_vdv_infeasible(qc, route, grid, v_lo, v_hi, limit, vdv, None)
        if x is None:
            _, best, _ = _solve_general(qc, route, grid, v_lo, v_hi, limit, "min_exposure")
            best = float(np.sqrt(best))
            raise InfeasibleError(f"exposure_limit = {limit:g} m/s^2 cannot be met: the lowest "
                                  f"A(8) found over all plans is {best:.4g} m/s^2 (local "
                                  "search, not proven)", best=best)
        return lengths / np.exp(x) / 3600.0, None, {"global": False, "method": method, **info}
    n_top = int(np.floor(hours * 3600.0 / np.sum(lengths / v_hi) * (1 + 1e-12)))
    _check_one_trip_fits(n_top, np.sum(lengths / v_hi) / 3600.0, hours)
    for n in range(n_top, 0, -1):
        x, val, info = _solve_general(qc, route, grid, v_lo, v_hi, limit, "fastest", trips=n,
                                      vdv=vdv)
        if x is not None:
            return (lengths / np.exp(x) / 3600.0, float(n),
                    {"global": False, "method": method + ", largest feasible whole N",
                     **info})
    if vdv is not None:
        _general_vdv_infeasible(qc, route, grid, v_lo, v_hi, limit, vdv, 1)
    _, best, _ = _solve_general(qc, route, grid, v_lo, v_hi, limit, "min_exposure", trips=1)
    best = float(np.sqrt(best))
    raise InfeasibleError(f"exposure_limit = {limit:g} m/s^2 cannot be met with even one "
                          f"whole trip in {hours:g} h: the lowest A(8) found is {best:.4g} "
                          "m/s^2", best=best)


# ---------------------------------------------------------------------------
# Codesign: suspension and speed plan together (issue 4, item 4)
# ---------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CodesignResult:
    """Suspension design and speed plan that together maximise trips per day.

    Attributes
    ----------
    design : dict
        The optimised QuarterCar fields (e.g. ``spring_stiffness`` [N/m], ``damping`` [Ns/m]).
    plan : OptimalSpeedPlan
        The certified optimal speed plan of that design.
    nominal_trips_per_day : float
        Trips per day of the starting design under the same limits.
    success, message, certificate
        As in scipy.optimize; ``certificate["global"]`` is False (the outer search is
        not convex; the scan over the bounds is the evidence) and
        ``certificate["inner"]`` is the speed plan's own certificate.
    """

    design: dict
    plan: OptimalSpeedPlan
    nominal_trips_per_day: float
    success: bool
    message: str
    certificate: dict
    axle: str | None = None

    @property
    def spring_stiffness(self):
        """Spring stiffness of the design [N/m]."""
        return self.design.get("spring_stiffness")

    @property
    def damping(self):
        """Damping of the design [Ns/m]."""
        return self.design.get("damping")

    @property
    def speeds_kmh(self) -> dict:
        """Speed per segment [km/h]."""
        return self.plan.speeds_kmh

    @property
    def trips_per_day(self) -> float:
        """Trips per day of the design with its optimal plan."""
        return self.plan.trips_per_day

    @property
    def exposure(self) -> float:
        """Daily exposure A(8) [m/s^2]."""
        return self.plan.exposure

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (design fields at the top level)."""
        plan = self.plan.to_dict()
        return {**self.design, "axle": self.axle, "speeds_kmh": plan["speeds_kmh"],
                "trips_per_day": plan["trips_per_day"], "exposure_a8": plan["exposure"],
                "segment_weighted_rms": plan["segment_weighted_rms"],
                "segment_tyre_force_ratio": plan["segment_tyre_force_ratio"],
                "segment_travel_rms": plan["segment_travel_rms"],
                "nominal_trips_per_day": self.nominal_trips_per_day,
                "success": self.success, "message": self.message,
                "certificate": self.certificate, "limits": plan["limits"]}


_COEF_FUNCS: dict = {}


def _coef_function(fields, roads, grid):
    """Jitted theta -> (mean squares at 1 m/s (n_seg, 3), Jacobian (n_seg, 3, d))."""
    key = (fields, roads, id(grid))
    if key not in _COEF_FUNCS:
        from ._jax import jax, jnp
        from .spectral import _mean_squares

        omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)

        def coef(theta, qc):
            q = qc.replace(**{f: theta[j] for j, f in enumerate(fields)})
            return jnp.stack([jnp.stack(_mean_squares(q, r, 1.0, omega, weights, _OUTPUTS3,
                                                      "Wk")) for r in roads])

        _COEF_FUNCS[key] = (grid, jax.jit(lambda th, qc: (coef(th, qc),
                                                          jax.jacfwd(coef)(th, qc))))
    return _COEF_FUNCS[key][1]


def _trip_time_batch(route, coef, limits, load, limit):
    """Optimal fractional trip time [h] for a batch of coefficient sets (the exact dual).

    With ``limits["vdv_limit"]`` [m/s^1.75] set, the eVDV constraint too
    (:func:`_dual_solve_vdv`); ``lam`` is then the pair (exposure, VDV multiplier).
    """
    lengths = np.array([s.length for s in route.segments])
    shape = (-1,) + (1,) * (coef["sprung_accel"].ndim - 1)
    vmax = _power_speed_bounds(route, coef, limits, load)
    p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    c = coef["sprung_accel"] * ((lengths / 3600.0) ** (1.0 - p)).reshape(shape)
    lo = lengths.reshape(shape) / vmax / 3600.0
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    vdv = limits.get("vdv_limit")
    if vdv is not None:
        hours = route.driving_hours
        tau, lam1, lam2, _, _, _ = _dual_solve_vdv(hours * c, p, _VDV_K * hours * c ** 2,
                                                   2.0 * p - 1.0, lo, kcap, vdv ** 4)
        return tau, (lam1, lam2), vmax, c, lo, p
    tau, lam, gap = _dual_solve(route.driving_hours * c, p, lo, kcap)
    return tau, lam, vmax, c, lo, p


def _trip_time_and_gradient(theta, qc, fields, route, limits, load, limit, grid):
    """Optimal trip time [h] of design theta and its gradient (envelope theorem).

    d tau*/d theta = lambda H sum_i (dc_i/dtheta) tau_i^p_i + sum_i mu_i dl_i/dtheta,
    with lambda the exposure multiplier and mu_i >= 0 those of the bounds tau_i >= l_i.
    With a VDV limit (``limits["vdv_limit"]``) add lambda_V sum_i (dbeta_i/dtheta)
    tau_i^q_i, beta_i = 1.4^4 3600 H c_i^2 (eVDV, ISO 2631-1 / BS 6841), lambda_V the
    VDV multiplier.
    """
    fn = _coef_function(fields, tuple(s.road for s in route.segments), grid)
    val, jac = fn(np.asarray(theta, float), qc)
    val, jac = np.asarray(val), np.asarray(jac)
    coef = {k: val[:, j] for j, k in enumerate(_OUTPUTS3)}
    tau, lam, vmax, c, lo, p = _trip_time_batch(route, coef, limits, load, limit)
    lengths = np.array([s.length for s in route.segments])
    e = 1.0 - p
    hours = route.driving_hours
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    dc = jac[:, 0, :] * ((lengths / 3600.0) ** e)[:, None]
    caps = _limit_ms(limits, load)
    dlo = np.zeros_like(dc)
    for i, seg in enumerate(route.segments):
        best_v, best_key = seg.speed_limit, None
        for key, (_n, cap) in caps.items():
            v = (cap / coef[key][i]) ** (1.0 / e[i])
            if v < best_v:
                best_v, best_key = v, key
        if best_key is not None:
            j = _OUTPUTS3.index(best_key)
            dlo[i] = lo[i] / (e[i] * coef[best_key][i]) * jac[i, j, :]
    at_bound = tau <= lo * (1 + 1e-12)
    vdv = limits.get("vdv_limit")
    if vdv is not None:
        lam1, lam2 = (float(x) for x in lam)
        q = 2.0 * p - 1.0
        beta = _VDV_K * hours * c ** 2
        stat = (1.0 + lam1 * (hours * c * p * tau ** (p - 1) - kcap)
                + lam2 * (beta * q * tau ** (q - 1) - vdv ** 4))
        mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
        dbeta = 2.0 * _VDV_K * hours * c[:, None] * dc
        grad = (lam1 * hours * np.sum(dc * (tau ** p)[:, None], axis=0)
                + lam2 * np.sum(dbeta * (tau ** q)[:, None], axis=0)
                + np.sum(mu[:, None] * dlo, axis=0))
        return float(tau.sum()), grad
    lam = float(lam)
    mu = np.where(at_bound, np.maximum(1.0 + lam * (hours * c * p * tau ** (p - 1) - kcap),
                                       0.0), 0.0)
    grad = lam * hours * np.sum(dc * (tau ** p)[:, None], axis=0) + np.sum(mu[:, None] * dlo,
                                                                           axis=0)
    return float(tau.sum()), grad


def codesign(vehicle_or_corner, route: Route, bounds: Mapping | None = None,
             exposure_limit: float = 1.15, tyre_force_ratio_limit: float | None = None,
             travel_rms_limit: float | None = None, segment_rms_limit: float | None = None,
             axle: str = "front", grid=None, scan_points: int | None = None,
             vdv_limit: float | None = None) -> CodesignResult:
    """Suspension parameters and speed plan that together maximise trips per day.

    Maximises over the design theta (QuarterCar fields within ``bounds``) the optimal
    trip count N*(theta) of :func:`optimise_speeds` under the same limits.

    Parameters
    ----------
    vehicle_or_corner : Vehicle or QuarterCar
        The starting design (a Vehicle is split with ``.corner(axle)``).
    route : Route
        The route; power-law roads with waviness >= 2 (the inner plan is convex).
    bounds : mapping field -> (lo, hi), optional
        Design box in SI units [N/m, Ns/m, ...]; default the report's study range
        ``spring_stiffness`` 0.5x-2x nominal [N/m] and ``damping`` 1000-9000 [Ns/m].
    exposure_limit, tyre_force_ratio_limit, travel_rms_limit, segment_rms_limit
        As in :func:`optimise_speeds` [m/s^2, -, m, m/s^2].
    axle : {"front", "rear"}
        Corner of a Vehicle to design.
    grid : FrequencyGrid, optional
        Quadrature rule (default accurate rule).
    scan_points : int, optional
        Points per design axis of the coarse scan (default 21 for two fields).
    vdv_limit : float, optional
        Limit on the day's eVDV [m/s^1.75] (ISO 2631-1 / BS 6841 estimate; EU
        2002/44/EC VDV limit value 21, action value 9.1), as in :func:`optimise_speeds`;
        the scan, the envelope gradient (with the VDV multiplier's term) and the
        final plan all include it.  None (default): no VDV limit.

    Returns
    -------
    CodesignResult

    Notes
    -----
    Method: a vectorised scan of the box (one broadcast model evaluation per segment,
    the inner problem solved exactly for every design by its 1-D dual), then L-BFGS-B
    from the best scan points with the exact gradient of the optimal trip time by the
    envelope theorem (multipliers of the inner program times the JAX derivatives of
    its coefficients k_i(theta)); the final design's plan is re-solved and certified
    by :func:`optimise_speeds`.
    """
    import scipy.optimize as so_opt

    from .spectral import default_grid
    from .vehicle import Vehicle

    if isinstance(vehicle_or_corner, Vehicle):
        if axle not in ("front", "rear"):
            raise SuspoptError(f"axle = {axle!r} is not allowed; use 'front' or 'rear'")
        qc = vehicle_or_corner.corner(axle)
    elif isinstance(vehicle_or_corner, QuarterCar):
        qc, axle = vehicle_or_corner, None
    else:
        raise SuspoptError("vehicle_or_corner must be a Vehicle or a QuarterCar, got "
                           f"{type(vehicle_or_corner).__name__}")
    if qc.shape != ():
        raise SuspoptError(f"codesign needs one design, got a batch of shape {qc.shape}")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    if not all(_power_law(s.road) and float(s.road.waviness) >= 2.0 for s in route.segments):
        raise SuspoptError("codesign needs power-law roads with waviness >= 2 on every segment "
                           "(its inner speed plan is the convex program)")
    if bounds is None:
        c0 = float(qc.spring_stiffness)
        bounds = {"spring_stiffness": (0.5 * c0, 2.0 * c0), "damping": (1000.0, 9000.0)}
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {bounds!r} must be a non-empty mapping field -> (lo, hi)")
    fields = tuple(bounds)
    lo_b, hi_b = [], []
    for f in fields:
        if f not in QuarterCar.field_names():
            raise SuspoptError(f"bounds names {f!r}, not a QuarterCar field; allowed: "
                               f"{', '.join(QuarterCar.field_names())}")
        try:
            a, b = (float(x) for x in bounds[f])
        except (TypeError, ValueError):
            raise SuspoptError(f"bounds[{f!r}] = {bounds[f]!r} must be a pair (lo, hi)") from None
        check_positive(f"bounds[{f!r}] lower end", a)
        if not b > a:
            raise SuspoptError(f"bounds[{f!r}] = ({a!r}, {b!r}): hi must exceed lo")
        lo_b.append(a)
        hi_b.append(b)
    lo_b, hi_b = np.array(lo_b), np.array(hi_b)
    limits = {"exposure_limit": _check_limit("exposure_limit", exposure_limit, "m/s^2"),
              "segment_rms_limit": _check_limit("segment_rms_limit", segment_rms_limit, "m/s^2"),
              "tyre_force_ratio_limit": _check_limit("tyre_force_ratio_limit",
                                                     tyre_force_ratio_limit, "-"),
              "travel_rms_limit": _check_limit("travel_rms_limit", travel_rms_limit, "m")}
    if limits["exposure_limit"] is None:
        raise SuspoptError("exposure_limit = None is not allowed; it must be > 0 [m/s^2]")
    limits["vdv_limit"] = _check_limit("vdv_limit", vdv_limit, "m/s^1.75")
    limit = limits["exposure_limit"]
    grid = default_grid() if grid is None else grid
    load = float(qc.static_wheel_load)
    d = len(fields)
    n = int(scan_points) if scan_points is not None else {1: 65, 2: 21}.get(d, 7)
    if n < 3:
        raise SuspoptError(f"scan_points = {scan_points!r} must be >= 3")

    # 1. vectorised scan of the box
    axes = [np.linspace(a, b, n) for a, b in zip(lo_b, hi_b, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    batch = qc.replace(**{f: m for f, m in zip(fields, mesh, strict=True)})
    coef = _coefficients(batch, route, grid)
    tau_b, *_ = _trip_time_batch(route, coef, limits, load, limit)
    trip_b = tau_b.sum(axis=0)
    # local minima of the scan (no neighbour lower), best first
    padded = np.pad(trip_b, 1, mode="constant", constant_values=np.inf)
    is_min = np.ones(trip_b.shape, bool)
    for shift in np.ndindex(*(3,) * d):
        if all(s == 1 for s in shift):
            continue
        sl = tuple(slice(s, s + n) for s in shift)
        is_min &= trip_b <= padded[sl]
    cand = np.argwhere(is_min)
    cand = sorted(cand, key=lambda ix: trip_b[tuple(ix)])[:3]

    # 2. gradient refinement with the envelope-theorem gradient
    span = hi_b - lo_b

    def fun(u):
        th = lo_b + span * u
        t, g = _trip_time_and_gradient(th, qc, fields, route, limits, load, limit, grid)
        return t, g * span

    best_t, best_u, runs = np.inf, None, []
    for ix in cand:
        u0 = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
        res = so_opt.minimize(fun, u0, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                              options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 200})
        runs.append({"start": (lo_b + span * u0).tolist(), "trip_hours": float(res.fun),
                     "iterations": int(res.nit)})
        if res.fun < best_t:
            best_t, best_u = float(res.fun), np.clip(res.x, 0.0, 1.0)
    scan_best = float(trip_b.min())
    if best_t > scan_best:  # pragma: no cover - refinement never worse than its start
        ix = np.unravel_index(np.argmin(trip_b), trip_b.shape)
        best_u = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
    # ties: where the speed limits alone bind, many designs reach the same trip count;
    # return the one of the scan with the lowest A(8) among them (a secondary objective)
    tie_note = None
    n_tied = int(np.sum(trip_b <= scan_best * (1 + 1e-12)))
    if n_tied > 1 and best_t >= scan_best * (1 - 1e-12):
        lengths = np.array([s.length for s in route.segments])
        p_ = np.array([2.0 - float(s.road.waviness) for s in route.segments])
        shape = (-1,) + (1,) * d
        c_b = coef["sprung_accel"] * ((lengths / 3600.0) ** (1.0 - p_)).reshape(shape)
        a8 = np.sqrt(route.driving_hours / trip_b * np.sum(c_b * tau_b ** p_.reshape(shape), 0)
                     / REFERENCE_DURATION_HOURS)
        a8 = np.where(trip_b <= scan_best * (1 + 1e-12), a8, np.inf)
        ix = np.unravel_index(np.argmin(a8), a8.shape)
        best_u = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
        best_t = float(trip_b[ix])
        tie_note = (f"{n_tied} of the {trip_b.size} scanned designs reach the maximum trip "
                    "count (the speed limits bind); the scanned one with the lowest A(8) is "
                    "returned")
    theta = lo_b + span * best_u
    _, g = fun(best_u)
    proj = np.where((best_u <= 0) & (g > 0) | (best_u >= 1) & (g < 0), 0.0, g)
    # at a kink (the binding limit changes) the gradient need not vanish: check that no
    # feasible one-sided step lowers the trip time instead
    slopes = []
    for j in range(d):
        for step in (-1e-6, 1e-6):
            u = best_u.copy()
            u[j] = u[j] + step
            if 0.0 <= u[j] <= 1.0:
                slopes.append((fun(u)[0] - fun(best_u)[0]) / abs(step))
    min_slope = float(min(slopes)) if slopes else 0.0

    # 3. the design's certified plan, and the starting design for comparison
    design = {f: float(v) for f, v in zip(fields, theta, strict=True)}
    kw = {k: v for k, v in limits.items()}
    plan = optimise_speeds(qc.replace(**design), route, grid=grid, **kw)
    nominal = optimise_speeds(qc, route, grid=grid, **kw)
    cert = {"global": False,
            "method": f"vectorised scan ({'x'.join([str(n)] * d)}) of the bounds with the exact "
                      "inner dual, then L-BFGS-B with envelope-theorem gradients through JAX "
                      "derivatives of the model; inner plan by optimise_speeds",
            "scan_best_trips_per_day": route.driving_hours / scan_best,
            "refined_trips_per_day": route.driving_hours / best_t,
            "projected_gradient_norm": float(np.linalg.norm(proj)),
            "min_one_sided_slope": min_slope,
            "local_optimum_check": bool(min_slope >= -1e-6 * best_t),
            "at_bounds": [f for f, u in zip(fields, best_u, strict=True) if u <= 0 or u >= 1],
            "refinements": runs,
            "tie": tie_note,
            "inner": plan.certificate}
    ok = bool(plan.success)
    msg = (f"{', '.join(f'{k} = {v:.6g}' for k, v in design.items())}: "
           f"{plan.trips_per_day:.4g} trips/day (nominal design {nominal.trips_per_day:.4g})")
    return CodesignResult(design=design, plan=plan,
                          nominal_trips_per_day=float(nominal.trips_per_day), success=ok,
                          message=msg, certificate=cert, axle=axle)
