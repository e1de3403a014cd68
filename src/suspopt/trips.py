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
from .iso2631 import REFERENCE_DURATION_HOURS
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
        re-evaluated by the model with the limit.
    limits : dict
        The limits the plan was solved under (None where not set).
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


# ----- the non-convex path: JAX gradients, SLSQP from several starts -------------------

def _dose_trip(x, qc, roads, lengths_h, omega, weights):
    """[dose of one trip sum a_i^2 tau_i [m^2/s^4 h], trip time sum tau_i [h]] at
    speeds v = exp(x) [m/s], the full model on every segment (pure JAX)."""
    from ._jax import jnp
    from .spectral import _mean_squares

    v = jnp.exp(x)
    a2 = jnp.stack([_mean_squares(qc, r, v[i], omega, weights, ("sprung_accel",), "Wk")[0]
                    for i, r in enumerate(roads)])
    tau = lengths_h / v
    return jnp.stack([jnp.sum(a2 * tau), jnp.sum(tau)])


_DOSE_TRIP_JAC = None


def _dose_trip_jac(x, qc, roads, lengths_h, omega, weights):
    """(values, Jacobian d/dx) of :func:`_dose_trip`, jitted once per route structure."""
    global _DOSE_TRIP_JAC
    if _DOSE_TRIP_JAC is None:
        from ._jax import jax

        _DOSE_TRIP_JAC = jax.jit(lambda *a: (_dose_trip(*a), jax.jacfwd(_dose_trip)(*a)))
    val, jac = _DOSE_TRIP_JAC(x, qc, roads, lengths_h, omega, weights)
    return np.asarray(val), np.asarray(jac)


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
                   seed=0):
    """Non-convex plan by SLSQP with JAX gradients from several starts.

    Variables x = ln v.  mode "fractional": min trip time s.t. H sum a^2 tau <= 8 L^2
    sum tau; "fastest": min trip time s.t. N sum a^2 tau <= 8 L^2, N sum tau <= H;
    "min_exposure": min of A(8)^2 (fractional when trips is None, else N trips).
    Returns (x, value, info) with x = None when no start was feasible.
    """
    import scipy.optimize as so_opt

    from ._jax import jnp
    from .spectral import default_grid

    grid = default_grid() if grid is None else grid
    args = (qc, tuple(s.road for s in route.segments),
            jnp.asarray([s.length / 3600.0 for s in route.segments]),
            jnp.asarray(grid.omega), jnp.asarray(grid.weights))
    hours = route.driving_hours
    ref = REFERENCE_DURATION_HOURS
    kcap = ref * (limit ** 2 if limit is not None else 0.0)
    memo = {}

    def ev(x):
        key = np.asarray(x, float).tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = _dose_trip_jac(jnp.asarray(x, dtype=float), *args)
        return memo[key]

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


# ----- public entry point ---------------------------------------------------------------

def optimise_speeds(qc: QuarterCar, route: Route, exposure_limit: float = 1.15,
                    segment_rms_limit: float | None = None,
                    tyre_force_ratio_limit: float | None = None,
                    travel_rms_limit: float | None = None, whole_trips: bool = False,
                    grid=None) -> OptimalSpeedPlan:
    """The speed plan that maximises trips per day under whole-body-vibration limits.

    Maximises N = driving_hours / trip time subject to

    * A(8) = sqrt(sum_i a_wi^2 T_i / 8 h) <= ``exposure_limit`` (ISO 2631-1 Annex B;
      EU 2002/44/EC limit value 1.15 m/s^2), T_i the daily time on segment i;
    * optionally, on every segment: Wk-weighted rms sprung acceleration <=
      ``segment_rms_limit``; rms dynamic tyre force / static wheel load
      (m_s + m_u) g <= ``tyre_force_ratio_limit``; rms suspension travel <=
      ``travel_rms_limit``;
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
        (a convex program of its own) is reported.

    Notes
    -----
    On power-law roads with every waviness w_i >= 2 the problem is the convex program
    of the module notes (decisions: per-trip segment times tau_i = D_i / v_i), solved by
    cvxpy and refined by its exact one-dimensional dual; the certificate is global and
    carries the duality gap and KKT residual.  Otherwise (w < 2, or roads that are not
    power laws, evaluated by the full model at every speed) SLSQP with JAX gradients is
    run from several starts and the certificate says ``global: False``.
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
        if not whole_trips:
            tau, cert = _solve_fractional_convex(c, p, lo, hours, limit)
            trips = None
        else:
            tau, trips, cert = _whole_convex(c, p, lo, hours, limit)
    else:
        v_lo, v_hi = _general_speed_bounds(qc, route, limits, load, grid)
        tau, trips, cert = _general_plan(qc, route, grid, v_lo, v_hi, limit, whole_trips)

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
    worst = max(v / lim - 1.0 for v, lim in checks.values())
    cert["verified"] = bool(worst <= 1e-6)
    cert["max_relative_limit_excess"] = float(worst)
    cert["plan"] = "fastest whole trips" if whole_trips else "fractional trips"
    msg = (f"{plan.trips_per_day:.4g} trips/day at A(8) = {plan.exposure:.4g} m/s^2 "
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


def _general_plan(qc, route, grid, v_lo, v_hi, limit, whole_trips):
    lengths = np.array([s.length for s in route.segments])
    hours = route.driving_hours
    method = "SLSQP with JAX gradients from several starts (not convex: no global proof)"
    if not whole_trips:
        x, val, info = _solve_general(qc, route, grid, v_lo, v_hi, limit, "fractional")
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
        x, val, info = _solve_general(qc, route, grid, v_lo, v_hi, limit, "fastest", trips=n)
        if x is not None:
            return (lengths / np.exp(x) / 3600.0, float(n),
                    {"global": False, "method": method + ", largest feasible whole N",
                     **info})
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
    """Optimal fractional trip time [h] for a batch of coefficient sets (the exact dual)."""
    lengths = np.array([s.length for s in route.segments])
    shape = (-1,) + (1,) * (coef["sprung_accel"].ndim - 1)
    vmax = _power_speed_bounds(route, coef, limits, load)
    p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    c = coef["sprung_accel"] * ((lengths / 3600.0) ** (1.0 - p)).reshape(shape)
    lo = lengths.reshape(shape) / vmax / 3600.0
    kcap = REFERENCE_DURATION_HOURS * limit ** 2
    tau, lam, gap = _dual_solve(route.driving_hours * c, p, lo, kcap)
    return tau, lam, vmax, c, lo, p


def _trip_time_and_gradient(theta, qc, fields, route, limits, load, limit, grid):
    """Optimal trip time [h] of design theta and its gradient (envelope theorem).

    d tau*/d theta = lambda H sum_i (dc_i/dtheta) tau_i^p_i + sum_i mu_i dl_i/dtheta,
    with lambda the exposure multiplier and mu_i >= 0 those of the bounds tau_i >= l_i.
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
    lam = float(lam)
    at_bound = tau <= lo * (1 + 1e-12)
    mu = np.where(at_bound, np.maximum(1.0 + lam * (hours * c * p * tau ** (p - 1) - kcap),
                                       0.0), 0.0)
    grad = lam * hours * np.sum(dc * (tau ** p)[:, None], axis=0) + np.sum(mu[:, None] * dlo,
                                                                           axis=0)
    return float(tau.sum()), grad


def codesign(vehicle_or_corner, route: Route, bounds: Mapping | None = None,
             exposure_limit: float = 1.15, tyre_force_ratio_limit: float | None = None,
             travel_rms_limit: float | None = None, segment_rms_limit: float | None = None,
             axle: str = "front", grid=None, scan_points: int | None = None
             ) -> CodesignResult:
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
