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

from ..errors import SuspoptError, check_positive
from ..models.half_car import HalfCar
from .half_car_response import HALF_CAR_MIN_SPEED, Channel, HalfCarResponse, static_axle_loads
from .plan import (
    OptimalSpeedPlan,
    PlanSpec,
    SpeedPlan,
    check_route,
    evaluate_spec,
    kinds_of,
    register_plan_spec,
)

__all__ = ["HalfCarSpeedPlan", "OptimalHalfCarSpeedPlan", "evaluate_half_car_speeds",
           "dose_channels", "limit_channels", "plan_channels", "check_half_car_plan_input",
           "kinds_of", "half_car_spec", "default_half_car_box", "SUSPENSION_FIELDS",
           "SEAT_DESIGN_FIELDS"]

_X_FACTOR = 1.4  # k_x of ISO 2631-1 Annex B (health, seated)

#: The 4-D design: front and rear spring [N/m] and damper [Ns/m] per wheel.
SUSPENSION_FIELDS = ("front_spring_stiffness", "front_damping", "rear_spring_stiffness",
                     "rear_damping")
#: The seat's two design fields [N/m], [Ns/m] (6-D with the suspension).
SEAT_DESIGN_FIELDS = ("seat_stiffness", "seat_damping")

#: The one plan type under its old names (scripts written for issue 10 still run).
HalfCarSpeedPlan = SpeedPlan
OptimalHalfCarSpeedPlan = OptimalSpeedPlan


def default_half_car_box(hc: HalfCar, seat: bool = False) -> dict:
    """0.5x-2x the nominal springs, 1000-9000 Ns/m dampers (the report's box per corner);
    with ``seat`` also 0.25x-2x the seat spring and 100-3000 Ns/m seat damping."""
    box = {"front_spring_stiffness": (0.5 * float(hc.front_spring_stiffness),
                                      2.0 * float(hc.front_spring_stiffness)),
           "front_damping": (1000.0, 9000.0),
           "rear_spring_stiffness": (0.5 * float(hc.rear_spring_stiffness),
                                     2.0 * float(hc.rear_spring_stiffness)),
           "rear_damping": (1000.0, 9000.0)}
    if seat:
        box["seat_stiffness"] = (0.25 * float(hc.seat_stiffness), 2.0 * float(hc.seat_stiffness))
        box["seat_damping"] = (100.0, 3000.0)
    return box


def dose_channels(hc: HalfCar) -> dict:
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


def _reference(hc):
    from ..spectra.polynomial import mean_square

    def reference(road, v, channel):
        return channel.factor * mean_square(hc, road, v, channel.output,
                                            weighting=channel.weighting)
    return reference


def half_car_spec(hc: HalfCar) -> PlanSpec:
    """The half car's :class:`~.plan.PlanSpec` (module notes)."""
    if getattr(hc, "shape", None) != () or not hasattr(hc, "seat_kind"):
        raise SuspoptError("a half-car speed plan needs one HalfCar with scalar fields")
    dose = dose_channels(hc)
    return PlanSpec(
        dose=dose, limit_channels=limit_channels(hc),
        groups={"segment_rms_limit": tuple(f"axis_{a}" for a in dose),
                "tyre_force_ratio_limit": ("front_tyre_force_ratio", "rear_tyre_force_ratio"),
                "travel_rms_limit": ("front_travel", "rear_travel")},
        breakdown={"tyre": {"front": "front_tyre_force_ratio",
                            "rear": "rear_tyre_force_ratio"},
                   "travel": {"front": "front_travel", "rear": "rear_travel"}},
        response=lambda roads, v_lo, channels: HalfCarResponse(hc, roads, v_lo, channels),
        min_speed=HALF_CAR_MIN_SPEED, who="the half car", model="half-car",
        reported_axes=("z", "x"),
        exposure_point="front body (no seat)" if hc.seat_kind == "none" else "seat",
        method_axes="the seat's axes", reference=_reference(hc),
        design_fields=SUSPENSION_FIELDS + (SEAT_DESIGN_FIELDS if hc.seat_kind == "compliant"
                                           else ()),
        default_box=lambda: default_half_car_box(hc),
        check_design=lambda _field, label, value: check_positive(label, value))


register_plan_spec(HalfCar, half_car_spec)


def plan_channels(hc: HalfCar) -> tuple[list, dict]:
    """(channels, {name: index}) of every response a plan reports, doses first."""
    return half_car_spec(hc).channels()


def check_half_car_plan_input(hc, route):
    """One HalfCar design and a Route of scalar power-law roads, else SuspoptError."""
    check_route(half_car_spec(hc), route)


def evaluate_half_car_speeds(hc: HalfCar, route, speeds_kmh,
                             trips_per_day: float | None = None) -> SpeedPlan:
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
    SpeedPlan
    """
    return evaluate_spec(half_car_spec(hc), route, speeds_kmh, trips_per_day)
