"""A speed plan on a route and what it causes (the report's Task 3.1, Listing 3).

For a speed v_i on each segment::

    trip time          t = sum_i D_i / v_i                        [h]
    trips per day      N = driving_hours / t                      (fractional, as in the report)
    time on segment    T_i = N D_i / v_i                          [h per day]
    daily exposure     A(8) = sqrt( sum_i a_wi^2 T_i / 8 h )      (ISO 2631-1 Annex B)

with a_wi the Wk-weighted rms sprung-mass acceleration on segment i
(:func:`suspopt.spectra.kernel.rms` with ``weighting="Wk"``).  With an 8 h driving day A(8)
equals the report's time average sqrt(sum a_wi^2 T_i / sum T_i) (Eq. 27).

That is the corner engine's evaluation (the quarter car's, registered here with
:func:`~.plan.register_corner_plans`: its one axis, z); every other model (a HalfCar, any
LinearModel with exposure axes) is evaluated from its exposure axes by its
:class:`~.plan.PlanSpec` (:func:`~.plan.evaluate_spec`), found by type in the registry of
:mod:`.plan`; the plan type is the same (:class:`~.plan.SpeedPlan`).
"""

from __future__ import annotations

import numpy as np

from .._jax import jax, x64
from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS
from ..models.vehicle import GRAVITY, QuarterCar
from ..spectra.kernel import mean_square
from ..units import KMH
from . import linear_plan  # noqa: F401 - registers every LinearModel's plan spec
from .plan import (
    PLAN_STATUSES,
    SpeedPlan,
    evaluate_spec,
    has_corner_plans,
    has_plan_spec,
    plan_spec,
    plan_status,
    register_corner_plans,
    speeds_to_array,
)
from .route import Route

__all__ = ["SpeedPlan", "evaluate_speeds", "segment_responses", "segment_mean_squares",
           "speeds_to_array", "OUTPUTS3", "BATCH_MIN_SEGMENTS", "PLAN_STATUSES", "plan_status"]

#: The three responses of a plan: weighted accel [m/s^2], tyre force [N], travel [m].
OUTPUTS3 = ("sprung_accel", "tyre_force", "travel")

#: Routes with more segments evaluate their power-law segments in batched model calls
#: (shorter routes segment by segment; the two agree to rounding).
BATCH_MIN_SEGMENTS = 16
_CHUNK = 512

register_corner_plans(QuarterCar)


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
        For a model other than the quarter car (a HalfCar, any LinearModel with exposure
        axes) the exposure from its axes, A(8) = max_c k_c A_c(8), with ``exposure_axes``
        and ``binding_axis`` (:mod:`.plan`), each segment's mean squares on the fixed rule
        of :mod:`.rule_response` (the rule the optimiser proves its bounds on).
    """
    if has_plan_spec(qc):
        spec = plan_spec(qc)
        if grid is not None:
            raise SuspoptError(f"grid is not used for {spec.who}'s plans (a fixed rule per "
                               "segment kind, :mod:`suspopt.trips.rule_response`); give "
                               "grid=None")
        return evaluate_spec(spec, route, speeds_kmh, trips_per_day)
    if not has_corner_plans(qc):
        raise SuspoptError(f"qc must be a QuarterCar, a HalfCar or a LinearModel with exposure "
                           f"axes, got {type(qc).__name__}")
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
