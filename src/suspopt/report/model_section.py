"""The report's section on a two-axle model, computed (no drawing, no I/O): :func:`run_half_car`.

The study's car as a pitch-plane model (:meth:`suspopt.models.vehicle.Vehicle.half_car`:
the vehicle's own pitch inertia, else dynamic index 1; the vehicle's own seat, else the
typical car seat :func:`study_seat`), at the Task 2 speed and road.  The section only
calls the public API; the physics is in :mod:`suspopt.optimise.analyses`:

* **Wheelbase filtering** (:func:`transfer_step`): |H| of heave, pitch and the seat by
  :func:`suspopt.frequency_response` and each output's notches
  (:func:`~suspopt.optimise.analyses.find_notches`), with a symmetric twin's.
* **The speed plan at the seat** (:func:`seat_plan_step`): the trip-maximising plan
  under A(8) = max(A_z(8) [Wk], 1.4 A_x(8) [Wd]) <= 1.15 m/s^2 at the seat
  (:func:`suspopt.optimise_speeds` of the model) against the report's plan at the body,
  both evaluated at the seat (:func:`suspopt.evaluate_speeds`).
* **Flat ride** (:func:`flat_ride_step`, :func:`~suspopt.optimise.analyses.flat_ride`):
  pitch and seat comfort over front x rear ride frequency against Olley's rule.

Every rms is over the report's band 0.1-50 Hz on the model's default rule.  A section on
another model with a wheelbase and a seat (a full car) reuses these steps.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SuspoptError
from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE
from ..models.seat import Seat
from ..optimise.analyses import (
    FLAT_RIDE_OBJECTIVES,
    FLAT_RIDE_POINTS,
    FLAT_RIDE_RATIOS,
    FLAT_RIDE_SPAN,
    GRID_BEST,
    LINE_BEST,
    NOTCH_POINTS,
    OLLEY_RATIO,
    OWN_DESIGN,
    SEAT_FACTORS,
    FlatRide,
    corner_sprung_masses,
    find_notches,
    flat_ride,
    gain,
    ride_frequency,
    spring_for_ride_frequency,
    symmetric_notches,
)
from ..roads.psd import PowerLawRoad
from ..units import KMH
from .definition import TASK2_ROAD, TASK2_SPEED_KMH

if TYPE_CHECKING:  # annotations only: the section calls the model through the public API
    from ..models.half_car import HalfCar

__all__ = ["HALF_CAR_STEPS", "TF_OUTPUTS_HALF_CAR", "SEAT_PLAN", "BODY_PLAN",
           "STUDY_SEAT_MASS", "STUDY_SEAT_HZ", "STUDY_SEAT_DAMPING_RATIO", "STUDY_SEAT_HEIGHT",
           "OLLEY_RATIO", "FLAT_RIDE_SPAN", "FLAT_RIDE_POINTS", "FLAT_RIDE_RATIOS",
           "FLAT_RIDE_OBJECTIVES", "OWN_DESIGN", "GRID_BEST", "LINE_BEST", "HALF_CAR_TABLES",
           "HalfCarStudy", "FlatRide", "study_seat", "study_half_car", "symmetric_notches",
           "half_car_transfer_step",
           "symmetric_twin", "gain", "find_notches", "transfer_step",
           "power_law_route", "seat_plan_step", "ride_frequency", "spring_for_ride_frequency",
           "corner_sprung_masses", "flat_ride_step", "run_half_car", "half_car_tables",
           "half_car_summary"]

#: The half-car steps of the report (one progress tick each).
HALF_CAR_STEPS = ("half car: transfer functions", "half car: speed plan at the seat",
                  "half car: flat ride")
#: Outputs of the half-car transfer-function figure.
TF_OUTPUTS_HALF_CAR = ("heave_accel", "pitch_accel", "seat_accel_z", "seat_accel_x")
#: Labels of the plan optimised at the seat and of the report's plan at the body.
SEAT_PLAN = "optimised at the seat"
BODY_PLAN = "optimised at the body"

#: The typical car seat used when the vehicle states none (:mod:`suspopt.models.seat`: a
#: conventional car seat resonates at about 3-5 Hz and carries 60-110 kg; Griffin,
#: Handbook of Human Vibration, 1990, ch. 8 and 12): mass [kg], seat-on-rigid-floor
#: frequency [Hz], damping ratio [-] and the height of its surface above the pitch
#: axis [m] (an assumption of this study; only seat_accel_x depends on it).  It sits
#: at the middle of the wheelbase, where the front seats of a passenger car are.
STUDY_SEAT_MASS = 80.0
STUDY_SEAT_HZ = 4.0
STUDY_SEAT_DAMPING_RATIO = 0.25
STUDY_SEAT_HEIGHT = 0.5

# --------------------------------------------------------------------------- the car
def study_seat(vehicle) -> Seat:
    """The typical car seat of the study (module constants), at the middle of the wheelbase.

    k = m (2 pi f)^2, d = 2 zeta sqrt(k m) (:meth:`suspopt.models.seat.Seat.from_frequency`);
    position x = (a - b) / 2 [m] forward of the centre of gravity.
    """
    a, b = vehicle.cog_to_front_axle, vehicle.cog_to_rear_axle
    return Seat.from_frequency(STUDY_SEAT_MASS, STUDY_SEAT_HZ, STUDY_SEAT_DAMPING_RATIO,
                               position=0.5 * (a - b), height=STUDY_SEAT_HEIGHT)


def study_half_car(vehicle) -> tuple[HalfCar, str]:
    """(the vehicle's half car with a seat, where the seat comes from: "vehicle" or "study")."""
    if vehicle.seat is not None:
        return vehicle.half_car(), "vehicle"
    return vehicle.half_car(seat=study_seat(vehicle)), "study"


# --------------------------------------------------------------------------- notches
def symmetric_twin(vehicle) -> HalfCar:
    """The vehicle made symmetric: a = b = L / 2, the front axle at the rear too, dynamic
    index 1, no seat (masses, wheelbase and tyres its own)."""
    return vehicle.replace(cog_to_front_axle=0.5 * vehicle.wheelbase, rear=vehicle.front,
                           pitch_inertia=None, seat=None).half_car()


def _notch_table(model, outputs, speed, f_min, f_max, car: str):
    import pandas as pd

    rows = [{"car": car, "output": o, **r} for o in outputs
            for r in find_notches(model, o, speed, f_min, f_max)]
    cols = ["car", "output", "family", "symmetric_hz", "notch_hz", "gain", "depth_db"]
    return pd.DataFrame(rows, columns=cols)


def transfer_step(hc: HalfCar, speed: float, twin: HalfCar | None = None, f_hz=None) -> dict:
    """|H| of :data:`TF_OUTPUTS_HALF_CAR` at ``speed`` [m/s] and each output's notches
    (:func:`suspopt.optimise.analyses.find_notches`, through :func:`suspopt.frequency_response`).

    ``twin`` (optional): a symmetric car (:func:`symmetric_twin`) whose heave and pitch
    notches are found as well.  Returns ``{"f_hz", "magnitudes" (output -> |H|),
    "notches"}``: a DataFrame with ``car`` ("own" or "symmetric twin"), ``output`` and
    the columns of :func:`~suspopt.optimise.analyses.find_notches`.
    """
    import pandas as pd

    f = (np.geomspace(0.1, 50.0, NOTCH_POINTS) if f_hz is None
         else np.asarray(f_hz, dtype=float))
    band = (float(f.min()), float(f.max()))
    notches = _notch_table(hc, TF_OUTPUTS_HALF_CAR, speed, *band, "own")
    mags = {o: gain(hc, o, speed, f) for o in TF_OUTPUTS_HALF_CAR}
    if twin is not None:
        sym = _notch_table(twin, ("heave_accel", "pitch_accel"), speed, *band,
                           "symmetric twin")
        notches = pd.concat([notches, sym], ignore_index=True)
    return {"f_hz": f, "magnitudes": mags, "notches": notches}


# --------------------------------------------------------------------------- plans
def _plans_at_seat(hc, route, plans, own=()) -> tuple:
    """Each plan evaluated at the seat (:func:`suspopt.trips.evaluate_speeds` of the half
    car; a plan labelled in ``own`` is the half car's own, evaluated there already): a
    table per plan and segment, and per plan A_z(8), 1.4 A_x(8), A(8), the axis."""
    import pandas as pd

    from ..trips import evaluate_speeds

    rows, axes = [], {}
    for label, plan in plans.items():
        e = plan if label in own else evaluate_speeds(hc, route, plan.speeds_kmh,
                                                      trips_per_day=plan.trips_per_day)
        axes[label] = {"z": float(e.exposure_axes["z"]), "x": float(e.exposure_axes["x"]),
                       "a8": float(e.exposure), "binding_axis": e.binding_axis,
                       "trips_per_day": float(e.trips_per_day)}
        rows += [{"plan": label, "segment": s.name, "speed_kmh": float(e.speeds_kmh[s.name]),
                  "hours_per_day": float(e.segment_hours[s.name]),
                  "seat_a_wz": float(e.segment_axis_rms["z"][s.name]) / SEAT_FACTORS["z"],
                  "seat_a_wx": float(e.segment_axis_rms["x"][s.name]) / SEAT_FACTORS["x"]}
                 for s in route.segments]
    table = pd.DataFrame(rows)
    for col, key in (("plan_seat_A_z8", "z"), ("plan_seat_1.4A_x8", "x"),
                     ("plan_seat_A8", "a8"), ("plan_trips_per_day", "trips_per_day")):
        table[col] = [axes[p][key] for p in table["plan"]]
    table["plan_binding_axis"] = [axes[p]["binding_axis"] for p in table["plan"]]
    return table, axes


def power_law_route(route) -> bool:
    """Whether every segment of ``route`` is a scalar power-law road (what the half car's
    speed plans need)."""
    return all(isinstance(s.road, PowerLawRoad) and np.ndim(s.road.severity) == 0
               and np.ndim(s.road.waviness) == 0 for s in route.segments)


def seat_plan_step(hc: HalfCar, route, body_plan, notes: list | None = None) -> dict:
    """The plan optimised under A(8) <= 1.15 m/s^2 at the seat, and both plans at the seat.

    ``body_plan`` is the report's plan optimised at the body (front corner).  Each
    plan is evaluated at the seat by the model (:func:`suspopt.trips.evaluate_speeds`
    of the half car): A_z(8) = sqrt(sum_i a_wz,i^2 T_i / 8 h), A_x(8) likewise with
    a_wx, A(8) = max(A_z(8), 1.4 A_x(8)), T_i the plan's daily hours on segment i
    (EU 2002/44/EC Annex B; ISO 2631-1 Annex B).  The half car's speed plans need
    scalar power-law roads (:func:`power_law_route`): on another route the step returns
    None for each result and appends a note to ``notes`` saying so.

    Raises
    ------
    SuspoptError
        When the optimiser fails or returns ``success=False`` (the report fails).
    """
    from ..trips import optimise_speeds

    if not power_law_route(route):
        if notes is not None:
            notes.append("the half car's speed plans need a scalar power-law road on every "
                         "segment: the half-car section leaves out the plan at the seat")
        return {"seat_plan": None, "plan_table": None, "plan_at_seat": None}
    plan = optimise_speeds(hc, route, exposure_limit=EXPOSURE_LIMIT_VALUE)
    if not plan.success:
        raise SuspoptError(f"the report's speed plan at the seat failed: {plan.message}")
    table, axes = _plans_at_seat(hc, route, {SEAT_PLAN: plan, BODY_PLAN: body_plan},
                                 own=(SEAT_PLAN,))
    return {"seat_plan": plan, "plan_table": table, "plan_at_seat": axes}


# --------------------------------------------------------------------------- flat ride
def half_car_transfer_step(vehicle) -> dict:
    """:func:`transfer_step` of the section's car (:func:`study_half_car`) at the Task 2
    speed, with its symmetric twin (:func:`symmetric_twin`)."""
    return transfer_step(study_half_car(vehicle)[0], TASK2_SPEED_KMH * KMH,
                         symmetric_twin(vehicle))


def flat_ride_step(hc: HalfCar, road=TASK2_ROAD, speed: float = TASK2_SPEED_KMH * KMH
                   ) -> FlatRide:
    """The flat-ride study of ``hc`` on the Task 2 road and speed
    (:func:`suspopt.optimise.analyses.flat_ride`)."""
    return flat_ride(hc, road, speed)


# --------------------------------------------------------------------------- the section
@dataclasses.dataclass
class HalfCarStudy:
    """Every result of the report's half-car section (see the module docstring).

    Attributes
    ----------
    half_car : HalfCar
        The study's car with its seat; ``seat_source`` "vehicle" (its own seat) or
        "study" (:func:`study_seat`).
    speed : float
        The study speed [m/s] (the Task 2 speed).
    f_hz, magnitudes, notches
        Of :func:`transfer_step`.
    seat_plan, plan_table, plan_at_seat
        Of :func:`seat_plan_step` (None where the route is not made of scalar power-law
        roads).
    flat_ride : FlatRide
    """

    half_car: HalfCar
    seat_source: str
    speed: float
    f_hz: np.ndarray
    magnitudes: dict
    notches: Any
    seat_plan: Any
    plan_table: Any
    plan_at_seat: dict
    flat_ride: FlatRide


def run_half_car(vehicle, route, body_plan, step=None, notes: list | None = None,
                 flat_ride=None, transfer=None) -> HalfCarStudy:
    """The half-car section of the report on ``vehicle`` and ``route``.

    ``body_plan`` is the report's plan optimised at the body; ``step`` (optional) is
    called with each name of :data:`HALF_CAR_STEPS` before that step and with None
    after it (the report's progress bar); ``notes`` (optional) receives what the
    section leaves out (:func:`seat_plan_step`).  A failing step raises (the report
    fails).  ``flat_ride`` and ``transfer`` (optional): functions returning
    :func:`flat_ride_step`'s :class:`FlatRide` and :func:`half_car_transfer_step`'s result
    for the section's car, computed elsewhere (e.g. futures' ``result``, the report's
    second thread), each called in its step's place.
    """
    step = step or (lambda _name: None)
    hc, source = study_half_car(vehicle)
    speed = TASK2_SPEED_KMH * KMH
    r = {}
    for name, compute in zip(HALF_CAR_STEPS, (
            transfer or (lambda: half_car_transfer_step(vehicle)),
            lambda: seat_plan_step(hc, route, body_plan, notes),
            lambda: {"flat_ride": flat_ride() if flat_ride is not None
                     else flat_ride_step(hc, TASK2_ROAD, speed)}), strict=True):
        step(name)
        r.update(compute())
        step(None)
    return HalfCarStudy(half_car=hc, seat_source=source, speed=speed, **r)


# --------------------------------------------------------------------------- tables
#: The section's CSV tables, in order.
HALF_CAR_TABLES = ("half_car_notches", "half_car_speed_plans", "half_car_flat_ride",
                   "half_car_flat_ride_grid")


def half_car_tables(hs: HalfCarStudy) -> dict:
    """name -> DataFrame of :data:`HALF_CAR_TABLES`: the notches, both plans at the seat
    (left out where :func:`seat_plan_step` solved none), the flat-ride summary and every
    flat-ride design (the grid, then the line)."""
    import pandas as pd

    fr = hs.flat_ride
    ff, rr = np.meshgrid(fr.front_hz, fr.rear_hz, indexing="ij")
    grid = pd.DataFrame({"set": "grid", "front_ride_hz": ff.ravel(), "rear_ride_hz": rr.ravel(),
                         "ratio_rear_to_front": (rr / ff).ravel(),
                         **{c: v.ravel() for c, v in fr.grid.items()}})
    line = fr.line.assign(set="line")[list(grid.columns)]
    tables = {"half_car_notches": hs.notches, "half_car_speed_plans": hs.plan_table,
              "half_car_flat_ride": fr.summary,
              "half_car_flat_ride_grid": pd.concat([grid, line], ignore_index=True)}
    assert tuple(tables) == HALF_CAR_TABLES
    return {k: v for k, v in tables.items() if v is not None}


def half_car_summary(hs: HalfCarStudy) -> dict:
    """summary.json's ``half_car``: the car and seat, the notches, the plans at the seat
    (with the seat plan's binding axis, exposure per axis and certificate) and the
    flat-ride summary."""
    from ..io.atomic import to_jsonable

    hc, plan = hs.half_car, hs.seat_plan
    seat_plan = None if plan is None else {
        "exposure_limit": EXPOSURE_LIMIT_VALUE, "speeds_kmh": dict(plan.speeds_kmh),
        "trips_per_day": float(plan.trips_per_day), "exposure_a8": float(plan.exposure),
        "binding_axis": plan.binding_axis, "exposure_axes": dict(plan.exposure_axes),
        "certificate": plan.certificate}
    return to_jsonable({
        "speed_kmh": hs.speed / KMH, "pitch_inertia": float(hc.pitch_inertia),
        "dynamic_index": float(hc.dynamic_index), "seat_source": hs.seat_source,
        "seat": dataclasses.asdict(hc.seat), "wheelbase": float(hc.wheelbase),
        "notches": hs.notches,
        "seat_plan": seat_plan,
        "plans_at_seat": hs.plan_at_seat,
        "flat_ride": {"olley_ratio": list(OLLEY_RATIO), "own": hs.flat_ride.own,
                      "summary": hs.flat_ride.summary}})
