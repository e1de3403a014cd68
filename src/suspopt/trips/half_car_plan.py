"""Speed plans of a half car, exposure at the seat (issue 10): evaluation and certified optimum.

Where the directive measures (EU 2002/44/EC Annex B; ISO 2631-1 Annex B): at the seat
surface, z weighted Wk and x weighted Wd with k_x = 1.4, and the daily exposure is

    A(8) = max(A_z(8), 1.4 A_x(8)),  A_c(8) = sqrt(sum_i a_wc,i^2 T_i / 8 h),

``seat_accel_z`` and ``seat_accel_x`` of :mod:`suspopt.models.half_car`.  **Both** axes are
daily limits (one multiplier each), and with a VDV limit both axes' eVDV
(1.4 k_c a_wc,i)^4 doses (ISO 2631-1 6.3.2 / BS 6841).  A half car **without a seat**
has no fore-aft seat motion: its exposure is the Wk-weighted vertical acceleration of
the body above the front axle (``front_body_accel``, where the quarter car's front corner
reads it), the x axis is 0, and with dynamic index 1 the plan is the quarter-car front
corner's (tests/test_half_car_trips.py).

Per-segment limits: ``segment_rms_limit`` on a_wz and 1.4 a_wx (the seat, or the front
body without one), ``tyre_force_ratio_limit`` on each axle's rms wheel force / its
static wheel load (:func:`~.half_car_response.static_axle_loads`), ``travel_rms_limit``
on each axle's rms travel.

The model as evaluated: each segment's mean squares on the fixed rule
``half_car_grid(min(1 m/s, v), L)`` (:mod:`.half_car_response`), the same sums the
optimiser's bounds are of; they agree with ``so.rms`` on its own default rule to ~1e-9
relative (the certificate's ``default_rule_relative_difference``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS, estimated_vdv
from ..models.half_car import HalfCar
from ..units import KMH
from .evaluation import speeds_to_array
from .half_car_response import HALF_CAR_MIN_SPEED, Channel, HalfCarResponse, static_axle_loads
from .plan_table import plan_frame
from .route import Route
from .segment_response import road_key

__all__ = ["HalfCarSpeedPlan", "OptimalHalfCarSpeedPlan", "evaluate_half_car_speeds",
           "dose_channels", "limit_channels", "plan_channels", "check_half_car_plan_input",
           "kinds_of"]

_X_FACTOR = 1.4  # k_x of ISO 2631-1 Annex B (health, seated)


def dose_channels(hc: HalfCar) -> tuple:
    """The exposure's channels: {axis: Channel} (module notes)."""
    if hc.seat_kind == "none":
        return {"z": Channel("front_body_accel", "Wk", 1.0)}
    return {"z": Channel("seat_accel_z", "Wk", 1.0),
            "x": Channel("seat_accel_x", "Wd", _X_FACTOR ** 2)}


def limit_channels(hc: HalfCar) -> dict:
    """The per-segment responses: {name: Channel}, tyre forces as ratio^2 to the static
    wheel load of their axle."""
    f_front, f_rear = static_axle_loads(hc)
    return {"front_tyre_force_ratio": Channel("front_tyre_force", None, 1.0 / f_front ** 2),
            "rear_tyre_force_ratio": Channel("rear_tyre_force", None, 1.0 / f_rear ** 2),
            "front_travel": Channel("front_travel", None, 1.0),
            "rear_travel": Channel("rear_travel", None, 1.0)}


def plan_channels(hc: HalfCar) -> tuple[list, dict]:
    """(channels, {name: index}) of every response a plan reports, doses first."""
    named = {f"axis_{k}": c for k, c in dose_channels(hc).items()} | limit_channels(hc)
    return list(named.values()), {n: i for i, n in enumerate(named)}


def check_half_car_plan_input(hc, route):
    """One HalfCar design and a Route of scalar power-law roads, else SuspoptError."""
    if not isinstance(hc, HalfCar) or hc.shape != ():
        raise SuspoptError("a half-car speed plan needs one HalfCar with scalar fields")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    for s in route.segments:
        if road_key(s.road)[0] != "power":
            raise SuspoptError(f"segment {s.name!r}: the half car's speed plans need a scalar "
                               "power-law road (PowerLawRoad); tabulated roads are for the "
                               "quarter car")


def kinds_of(route, v_lo):
    """(kind of each segment, first segment of each kind): equal road and speed bounds."""
    index = {}
    keys = [(road_key(s.road), float(lo), float(s.speed_limit))
            for s, lo in zip(route.segments, v_lo, strict=True)]
    kind = np.array([index.setdefault(k, len(index)) for k in keys])
    return kind, np.unique(kind, return_index=True)[1]


@dataclasses.dataclass(frozen=True)
class HalfCarSpeedPlan:
    """A half car's speed plan on a route and what it causes at the seat (module notes).

    Attributes
    ----------
    speeds_kmh, segment_hours : dict
        Speed [km/h] and daily hours [h] per segment.
    segment_weighted_rms : dict
        max(a_wz, 1.4 a_wx) per segment [m/s^2] (the seat's vibration total of the
        directive; the front body's a_wz without a seat).
    segment_axis_rms : dict
        {"z": {segment: a_wz}, "x": {segment: 1.4 a_wx}} [m/s^2].
    segment_tyre_force_ratio, segment_travel_rms : dict
        The larger axle's rms wheel force / static wheel load [-] and rms travel [m].
    segment_axle_tyre_force_ratio, segment_axle_travel_rms : dict
        {"front": {...}, "rear": {...}} per axle.
    trip_hours, trips_per_day : float
        One trip [h]; trips driven a day.
    exposure : float
        A(8) = max(A_z(8), 1.4 A_x(8)) [m/s^2].
    exposure_axes : dict
        {"z": A_z(8), "x": 1.4 A_x(8)} [m/s^2] (x is 0 without a seat).
    binding_axis : str
        "z" or "x": the axis that gives A(8).
    vdv_axes : dict
        eVDV per axis {"z": ..., "x": ...} [m/s^1.75] (1.4 k_c a_wc per period).
    exposure_point : str
        "seat" or "front body (no seat)".
    """

    speeds_kmh: dict
    segment_weighted_rms: dict
    segment_hours: dict
    segment_tyre_force_ratio: dict
    segment_travel_rms: dict
    trip_hours: float
    trips_per_day: float
    exposure: float
    exposure_axes: dict
    binding_axis: str
    segment_axis_rms: dict
    segment_axle_tyre_force_ratio: dict
    segment_axle_travel_rms: dict
    vdv_axes: dict
    exposure_point: str

    @property
    def vdv_estimate(self) -> float:
        """The day's eVDV [m/s^1.75]: the larger axis's (EU 2002/44/EC limit value 21)."""
        return float(max(self.vdv_axes.values()))

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (with ``exposure_a8``, ``vdv_estimate``, ``model``)."""
        d = dataclasses.asdict(self)
        d["exposure_a8"] = d["exposure"]
        d["vdv_estimate"] = self.vdv_estimate
        d["model"] = "half-car"
        return d

    def to_frame(self):
        """One row per segment, with units (:func:`suspopt.trips.plan_table.plan_frame`)."""
        return plan_frame(self)


@dataclasses.dataclass(frozen=True)
class OptimalHalfCarSpeedPlan(HalfCarSpeedPlan):
    """A half-car plan of :func:`suspopt.optimise_speeds` with its solver facts.

    ``success`` (no default: True when the plan, re-evaluated by the model, meets every
    limit; no better plan is then known to the method), ``message``, ``certificate``
    (``global``: True only with a proven lower bound and relative gap <= 1e-6 on a
    verified plan; ``status``: "global" exactly when ``global``, "feasible" when the plan
    meets the limits without that proof, "limits not met" (:func:`~.evaluation.plan_status`);
    ``relative_gap``,
    ``lower_bound_trip_hours``, ``binding_axis``, multipliers per axis,
    ``default_rule_relative_difference``), ``limits``, ``whole_trips``: as
    :class:`~.optimise.OptimalSpeedPlan`.
    """

    success: bool = dataclasses.field(kw_only=True)
    message: str = dataclasses.field(default="", kw_only=True)
    certificate: dict = dataclasses.field(default_factory=dict, kw_only=True)
    limits: dict = dataclasses.field(default_factory=dict, kw_only=True)
    whole_trips: bool = dataclasses.field(default=False, kw_only=True)


def _responses(hc, route, v):
    """Every plan channel's mean square per segment at speeds v [m/s] (C, n_seg)."""
    channels, _ = plan_channels(hc)
    v_lo = np.minimum(HALF_CAR_MIN_SPEED, v)
    kind, first = kinds_of(route, v_lo)
    resp = HalfCarResponse(hc, [route.segments[i].road for i in first], v_lo[first], channels)
    out = np.empty((len(channels), v.size))
    for k in range(first.size):
        sel = kind == k
        out[:, sel] = resp.evaluate(k, v[sel])[0]
    return out


def _per_segment(names, values):
    return dict(zip(names, map(float, values), strict=True))


def plan_from_mean_squares(hc, route, v_kmh, ms, trips) -> HalfCarSpeedPlan:
    """The :class:`HalfCarSpeedPlan` of speeds [km/h] with the channels' mean squares
    ``ms`` (C, n_seg) (:func:`plan_channels` order) and ``trips`` a day."""
    _, index = plan_channels(hc)
    names = route.names
    lengths = np.array([s.length for s in route.segments])
    seg_trip = lengths / (v_kmh * KMH) / 3600.0
    hours = trips * seg_trip
    rms = np.sqrt(np.maximum(ms, 0.0))
    az = rms[index["axis_z"]]
    ax = rms[index["axis_x"]] if "axis_x" in index else np.zeros_like(az)
    axes = {"z": float(np.sqrt(np.sum(az ** 2 * hours) / REFERENCE_DURATION_HOURS)),
            "x": float(np.sqrt(np.sum(ax ** 2 * hours) / REFERENCE_DURATION_HOURS))}
    binding = "x" if axes["x"] > axes["z"] else "z"
    tf = {a: rms[index[f"{a}_tyre_force_ratio"]] for a in ("front", "rear")}
    tr = {a: rms[index[f"{a}_travel"]] for a in ("front", "rear")}
    return HalfCarSpeedPlan(
        speeds_kmh=_per_segment(names, v_kmh),
        segment_weighted_rms=_per_segment(names, np.maximum(az, ax)),
        segment_hours=_per_segment(names, hours),
        segment_tyre_force_ratio=_per_segment(names, np.maximum(tf["front"], tf["rear"])),
        segment_travel_rms=_per_segment(names, np.maximum(tr["front"], tr["rear"])),
        trip_hours=float(seg_trip.sum()), trips_per_day=float(trips),
        exposure=max(axes.values()), exposure_axes=axes, binding_axis=binding,
        segment_axis_rms={"z": _per_segment(names, az), "x": _per_segment(names, ax)},
        segment_axle_tyre_force_ratio={a: _per_segment(names, v) for a, v in tf.items()},
        segment_axle_travel_rms={a: _per_segment(names, v) for a, v in tr.items()},
        vdv_axes={"z": estimated_vdv(az, hours), "x": estimated_vdv(ax, hours)},
        exposure_point="front body (no seat)" if hc.seat_kind == "none" else "seat")


def evaluate_half_car_speeds(hc: HalfCar, route: Route, speeds_kmh,
                             trips_per_day: float | None = None) -> HalfCarSpeedPlan:
    """Exposure at the seat, trips and per-segment responses of a given half-car plan.

    Parameters
    ----------
    hc : HalfCar
        One design (scalar fields); exposure at the seat, or at the front body without
        one (module notes).
    route : Route
        Scalar power-law roads.
    speeds_kmh : mapping or sequence
        Speed per segment [km/h], each within its speed limit.
    trips_per_day : float, optional
        Default the fractional driving_hours / trip time.

    Returns
    -------
    HalfCarSpeedPlan
    """
    check_half_car_plan_input(hc, route)
    v_kmh = speeds_to_array(route, speeds_kmh)
    lengths = np.array([s.length for s in route.segments])
    trip = float(np.sum(lengths / (v_kmh * KMH))) / 3600.0
    trips = route.driving_hours / trip
    if trips_per_day is not None:
        check_positive("trips_per_day", trips_per_day)
        if trips_per_day > trips * (1 + 1e-12):
            raise SuspoptError(f"trips_per_day = {trips_per_day!r} needs more than the "
                               f"{route.driving_hours:g} h driving day (at most {trips:.4g})")
        trips = float(trips_per_day)
    ms = _responses(hc, route, v_kmh * KMH)
    if not np.all(np.isfinite(ms)):
        raise SuspoptError("the half car's responses are not finite at these speeds")
    return plan_from_mean_squares(hc, route, v_kmh, ms, trips)


def default_rule_difference(hc, route, plan) -> float:
    """Largest relative difference of the plan's exposure-axis mean squares from
    ``so.mean_square`` on its own default rule at the plan's speeds [-]."""
    from ..spectra.half_car import mean_square

    worst = 0.0
    for axis, ch in dose_channels(hc).items():
        for s in route.segments:
            v = plan.speeds_kmh[s.name] * KMH
            ref = ch.factor * mean_square(hc, s.road, v, ch.output, weighting=ch.weighting)
            mine = plan.segment_axis_rms[axis][s.name] ** 2
            if ref > 0:
                worst = max(worst, abs(mine - ref) / ref)
    return float(worst) if math.isfinite(worst) else math.inf
