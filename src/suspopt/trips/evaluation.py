"""A speed plan on a route and what it causes (the report's Task 3.1, Listing 3).

For a speed v_i on each segment::

    trip time          t = sum_i D_i / v_i                        [h]
    trips per day      N = driving_hours / t                      (fractional, as in the report)
    time on segment    T_i = N D_i / v_i                          [h per day]
    daily exposure     A(8) = sqrt( sum_i a_wi^2 T_i / 8 h )      (ISO 2631-1 Annex B)

with a_wi the Wk-weighted rms sprung-mass acceleration on segment i
(:func:`suspopt.spectra.kernel.rms` with ``weighting="Wk"``).  With an 8 h driving day A(8)
equals the report's time average sqrt(sum a_wi^2 T_i / sum T_i) (Eq. 27).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from .._jax import jax, x64
from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS, estimated_vdv
from ..models.vehicle import GRAVITY, QuarterCar
from ..spectra.kernel import mean_square
from ..units import KMH
from .plan_table import plan_frame
from .route import Route

__all__ = ["SpeedPlan", "evaluate_speeds", "segment_responses", "segment_mean_squares",
           "speeds_to_array", "OUTPUTS3", "BATCH_MIN_SEGMENTS", "PLAN_STATUSES", "plan_status"]

#: What a plan's own evidence proves, in one vocabulary for every model (a half-car
#: certificate's ``status``, the plans table's ``status`` column; see :func:`plan_status`).
PLAN_STATUSES = ("global", "feasible", "limits not met")


def plan_status(success: bool, certified_global: bool) -> str:
    """``"global"`` when the plan meets every limit (``success``, re-evaluated by the model)
    and its certificate proves it optimal (relative duality gap <= 1e-6); ``"feasible"``
    when it meets every limit without that proof; ``"limits not met"`` otherwise."""
    if not success:
        return "limits not met"
    return "global" if certified_global else "feasible"

#: The three responses of a plan: weighted accel [m/s^2], tyre force [N], travel [m].
OUTPUTS3 = ("sprung_accel", "tyre_force", "travel")

#: Routes with more segments evaluate their power-law segments in batched model calls
#: (shorter routes segment by segment; the two agree to rounding).
BATCH_MIN_SEGMENTS = 16
_CHUNK = 512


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
        names = list(self.segment_hours)
        return estimated_vdv([self.segment_weighted_rms[n] for n in names],
                             [self.segment_hours[n] for n in names])

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (``exposure`` also as ``exposure_a8``, and ``vdv_estimate``)."""
        d = dataclasses.asdict(self)
        d["exposure_a8"] = d["exposure"]
        d["vdv_estimate"] = self.vdv_estimate
        return d

    def to_frame(self):
        """One row per segment, with units (:func:`suspopt.trips.plan_table.plan_frame`)."""
        return plan_frame(self)


def speeds_to_array(route: Route, speeds_kmh) -> np.ndarray:
    """Speeds [km/h] by segment name or in route order -> array in route order, checked
    against each segment's speed limit."""
    if isinstance(speeds_kmh, Mapping):
        unknown = sorted(set(speeds_kmh) - set(route.names))
        if unknown:
            raise SuspoptError(f"speeds_kmh names segment {unknown[0]!r}, which is not on the "
                               f"route; segments: {', '.join(route.names)}")
        missing = [n for n in route.names if n not in speeds_kmh]
        if missing:
            raise SuspoptError(f"speeds_kmh has no speed for segment {missing[0]!r}")
        vals = [speeds_kmh[n] for n in route.names]
    elif isinstance(speeds_kmh, Sequence | np.ndarray) and not isinstance(speeds_kmh,
                                                                           str | bytes):
        try:
            vals = list(np.asarray(speeds_kmh, dtype=float).ravel())
        except (TypeError, ValueError):
            raise SuspoptError(f"speeds_kmh = {speeds_kmh!r} must hold numbers [km/h]") from None
        if len(vals) != len(route.segments):
            raise SuspoptError(f"speeds_kmh has {len(vals)} values; the route has "
                               f"{len(route.segments)} segments ({', '.join(route.names)})")
    else:
        raise SuspoptError(f"speeds_kmh = {speeds_kmh!r} must be a mapping segment -> km/h or "
                           "a sequence of numbers in route order")
    for name, v in zip(route.names, vals, strict=True):
        if isinstance(v, bool | np.bool_ | str) or np.ndim(v) != 0:
            raise SuspoptError(f"speed on segment {name!r} = {v!r} must be one number [km/h]")
        check_positive(f"speed on segment {name!r}", v, " [km/h]")
    out = np.asarray(vals, dtype=float)
    for name, v, seg in zip(route.names, out, route.segments, strict=True):
        if v > seg.speed_limit / KMH * (1 + 1e-12):
            raise SuspoptError(f"speed on segment {name!r} = {float(v)!r} km/h exceeds its "
                               f"speed limit {seg.speed_limit / KMH:g} km/h")
    return out


def _batchable(road) -> bool:
    return bool(getattr(road, "is_power_law", False)) and np.ndim(road.waviness) == 0 \
        and np.ndim(road.severity) == 0


@x64
def segment_mean_squares(qc: QuarterCar, route: Route, speeds, outputs=OUTPUTS3,
                         grid=None) -> dict:
    """Mean squares of ``outputs`` per segment at ``speeds`` [m/s] (one per segment).

    Returns ``{output: array (n_segments,) + qc batch shape}`` [unit^2] (Wk-weighted
    ``sprung_accel``).  Long routes (more than :data:`BATCH_MIN_SEGMENTS` segments)
    evaluate their power-law segments in batches of one model call each.
    """
    segs = route.segments
    speeds = np.broadcast_to(np.asarray(speeds, float), (len(segs),))
    rows = [None] * len(segs)
    batch = [i for i, s in enumerate(segs) if _batchable(s.road)] \
        if len(segs) > BATCH_MIN_SEGMENTS and qc.shape == () else []
    for start in range(0, len(batch), _CHUNK):
        idx = batch[start:start + _CHUNK]
        road = jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(x) for x in xs]),
                                      *[segs[i].road for i in idx])
        r = mean_square(qc, road, speeds[idx], outputs, grid=grid, weighting="Wk")
        for j, i in enumerate(idx):
            rows[i] = {k: r[k][j] for k in outputs}
    for i, seg in enumerate(segs):
        if rows[i] is None:
            rows[i] = mean_square(qc, seg.road, float(speeds[i]), outputs, grid=grid,
                                  weighting="Wk")
    return {k: np.stack([np.asarray(r[k], dtype=float) for r in rows]) for k in outputs}


@x64
def segment_responses(qc: QuarterCar, route: Route, speeds, grid=None):
    """Per-segment (weighted accel rms [m/s^2], tyre-force rms [N], travel rms [m]) at
    ``speeds`` [m/s] (array in route order)."""
    if len(route.segments) <= BATCH_MIN_SEGMENTS:
        from ..spectra.kernel import rms

        aw, ft, tr = [], [], []
        for seg, v in zip(route.segments, speeds, strict=True):
            r = rms(qc, seg.road, float(v), OUTPUTS3, grid=grid, weighting="Wk")
            aw.append(r["sprung_accel"])
            ft.append(r["tyre_force"])
            tr.append(r["travel"])
        return np.array(aw), np.array(ft), np.array(tr)
    ms = segment_mean_squares(qc, route, speeds, OUTPUTS3, grid)
    return tuple(np.sqrt(ms[k]) for k in OUTPUTS3)


@x64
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
        (a :class:`~suspopt.trips.half_car_plan.HalfCarSpeedPlan`, exposure at the seat,
        for a :class:`~suspopt.models.half_car.HalfCar`)
    """
    from ..models.half_car import HalfCar

    if isinstance(qc, HalfCar):
        from .half_car_plan import evaluate_half_car_speeds

        if grid is not None:
            raise SuspoptError("grid is not used for a HalfCar (its plans use the fixed rule "
                               "half_car_grid(min(1 m/s, v), L) per segment); give grid=None")
        return evaluate_half_car_speeds(qc, route, speeds_kmh, trips_per_day)
    if not isinstance(qc, QuarterCar):
        raise SuspoptError(f"qc must be a QuarterCar or a HalfCar, got {type(qc).__name__}")
    if qc.shape != ():
        raise SuspoptError(f"evaluate_speeds needs one design, got a batch of shape {qc.shape}")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    v_kmh = speeds_to_array(route, speeds_kmh)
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
