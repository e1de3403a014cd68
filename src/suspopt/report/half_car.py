"""The report's half-car section, computed (no drawing, no I/O): :func:`run_half_car`.

The study's car as a pitch-plane half car (:meth:`suspopt.models.vehicle.Vehicle.half_car`:
the vehicle's own pitch inertia, else dynamic index 1; the vehicle's own seat,
else the typical car seat :func:`study_seat`), at the Task 2 speed and road:

* **Wheelbase filtering.**  Every response is H = H_f + H_r exp(-j omega L / v)
  (:mod:`suspopt.models.half_car`).  For a car symmetric about its centre of gravity
  (a = b, equal axles) and dynamic index 1, H_r = H_f for heave and H_r = -H_f
  for pitch, so heave vanishes where omega L / v = (2k + 1) pi and pitch where
  omega L / v = 2 k pi::

      f_heave,k = (2k + 1) v / (2L),    f_pitch,k = k v / L    (k = 0, 1, ...; k >= 1 for pitch)

  (Gillespie, Fundamentals of Vehicle Dynamics, 1992, ch. 5, "wheelbase
  filtering"; Wong, Theory of Ground Vehicles, ch. 7).  :func:`symmetric_notches`
  gives these frequencies; :func:`find_notches` finds where the computed |H| of
  any car has its minimum in each notch's window (the frequencies +- v / (4L)
  about it), so an asymmetric car's notches are marked where they are.
* **The speed plan at the seat** (:func:`seat_plan_step`): the trip-maximising
  plan under A(8) = max(A_z(8) [Wk], 1.4 A_x(8) [Wd]) <= 1.15 m/s^2 at the seat
  (:func:`suspopt.trips.optimise_speeds` of the half car) against the report's plan
  at the body (the front corner's Wk body acceleration), both evaluated at the seat.
* **Flat ride** (:func:`flat_ride_step`): pitch and seat comfort over a grid of
  front and rear ride frequencies, and along the line of the car's own mean ride
  frequency, against Olley's flat-ride rule (the rear ride frequency some 10-30 %
  above the front; Gillespie 1992 ch. 5 "Olley's criteria"; Milliken & Milliken,
  Chassis Design: Principles and Analysis, 2002, ch. 5 on Olley's work).

Transfer functions are evaluated from the half car's exact polynomial coefficients
(:func:`suspopt.models.half_car.polynomial_coefficients`: no matrix inverse per frequency);
the flat-ride grid's mean squares in one batched call of the engine's kernel
(:func:`suspopt.spectra.half_car.half_car_mean_squares`, one compile for all its
outputs); every rms over the report's band 0.1-50 Hz on the half car's default rule.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE
from ..models.half_car import HalfCar, polynomial_coefficients
from ..models.seat import Seat
from ..roads.psd import PowerLawRoad
from ..spectra.half_car import (
    HEALTH_FACTORS,
    half_car_mean_squares,
    half_car_rule,
)
from ..units import KMH
from .study import TASK2_ROAD, TASK2_SPEED_KMH

__all__ = ["HALF_CAR_STEPS", "TF_OUTPUTS_HALF_CAR", "SEAT_PLAN", "BODY_PLAN",
           "STUDY_SEAT_MASS", "STUDY_SEAT_HZ", "STUDY_SEAT_DAMPING_RATIO", "STUDY_SEAT_HEIGHT",
           "OLLEY_RATIO", "FLAT_RIDE_SPAN", "FLAT_RIDE_POINTS", "FLAT_RIDE_RATIOS",
           "FLAT_RIDE_OBJECTIVES", "OWN_DESIGN", "GRID_BEST", "LINE_BEST", "HALF_CAR_TABLES",
           "HalfCarStudy", "FlatRide", "study_seat", "study_half_car", "symmetric_notches",
           "symmetric_twin", "transfer_coefficients", "gain", "find_notches", "transfer_step",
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

#: Olley's flat-ride rule: rear / front ride frequency [-] (Gillespie 1992 ch. 5).
OLLEY_RATIO = (1.1, 1.3)
#: Flat-ride grid: each ride frequency over (1 -+ span) x the car's own, points per axis.
FLAT_RIDE_SPAN = 0.35
FLAT_RIDE_POINTS = 21
#: Rear / front ride-frequency ratios [-] along the line of the car's own mean frequency.
FLAT_RIDE_RATIOS = np.geomspace(0.6, 2.0, 71)
#: Labels of the flat-ride summary's designs.
OWN_DESIGN, GRID_BEST, LINE_BEST = "own", "grid best", "best at the own mean ride frequency"
#: Flat-ride objectives: column -> what it is (rms over the band).
FLAT_RIDE_OBJECTIVES = {
    "pitch_accel_rms": "rms pitch acceleration [rad/s²]",
    "seat_value": "seat vibration max(a_wz, 1.4 a_wx) [m/s²]",
}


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
def symmetric_notches(wheelbase: float, speed: float, f_min: float, f_max: float) -> dict:
    """The wheelbase-filter zeros of a symmetric car in [f_min, f_max] [Hz] (module docstring).

    Returns ``{"heave": (2k + 1) v / (2L), "pitch": k v / L (k >= 1)}``, arrays [Hz];
    ``wheelbase`` L [m], ``speed`` v [m/s].
    """
    period = speed / wheelbase  # [Hz]: |H|^2 oscillates with period v / L in f
    k = np.arange(0, int(f_max / period) + 2)
    heave, pitch = (k + 0.5) * period, k[1:] * period
    return {"heave": heave[(heave >= f_min) & (heave <= f_max)],
            "pitch": pitch[(pitch >= f_min) & (pitch <= f_max)]}


@x64
def transfer_coefficients(hc: HalfCar, outputs) -> dict:
    """output -> (Delta, N_front, N_rear) of one design as numpy arrays (ascending powers).

    :func:`suspopt.models.half_car.polynomial_coefficients` run eagerly (for one design the
    polynomial arithmetic is cheap; no compile): H(s) = (N_f + N_r e^{-s L/v}) / Delta.
    """
    if hc.shape != ():
        raise SuspoptError(f"hc must be one design, got a batch of shape {hc.shape}")
    return {o: tuple(np.asarray(c) for c in polynomial_coefficients(hc, o)) for o in outputs}


def gain(coefficients, tau: float, f_hz) -> np.ndarray:
    """|H(j 2 pi f)| = |N_f + N_r exp(-j omega tau)| / |Delta| at ``f_hz`` [Hz], tau [s].

    ``coefficients`` is one output's (Delta, N_f, N_r) of :func:`transfer_coefficients`;
    each polynomial is evaluated at s = j omega by Horner's rule (numpy).
    """
    from numpy.polynomial import polynomial as P

    delta, nf, nr = coefficients
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    h = (P.polyval(s, nf) + P.polyval(s, nr) * np.exp(-s * tau)) / P.polyval(s, delta)
    return np.abs(h)


def _window_minimum(coefficients, tau, lo, hi):
    """(f, |H|) of the least |H| in [lo, hi], or None when it lies on the window's edge."""
    from scipy.optimize import minimize_scalar

    f = np.geomspace(lo, hi, 257)
    g = gain(coefficients, tau, f)
    i = int(np.argmin(g))
    if i in (0, f.size - 1):
        return None
    res = minimize_scalar(lambda x: gain(coefficients, tau, x) ** 2, method="bounded",
                          bounds=(f[i - 1], f[i + 1]), options={"xatol": 1e-12 * f[i]})
    fx = float(res.x) if float(res.fun) <= g[i] ** 2 else float(f[i])
    return fx, float(gain(coefficients, tau, fx)), float(g.max())


def find_notches(coefficients, wheelbase: float, speed: float, f_min: float = 0.1,
                 f_max: float = 50.0) -> list[dict]:
    """Where the computed |H| of one output has its wheelbase-filter notches.

    For each zero f_k of :func:`symmetric_notches` (both families) the window
    f_k +- v / (4L) (within [f_min, f_max]) is searched for the least |H|: a dense
    log grid, then a bounded Brent search (scipy) between its neighbours.  A window
    whose least |H| lies on its edge has no notch.

    Returns
    -------
    list of dict
        ``family`` ("heave" or "pitch"), ``symmetric_hz`` f_k [Hz], ``notch_hz`` [Hz],
        ``gain`` |H| there [output unit per m], ``depth_db`` = 20 log10(|H| / max |H|
        in the window) [dB].
    """
    tau = wheelbase / speed
    half = 0.25 * speed / wheelbase
    rows = []
    for family, freqs in symmetric_notches(wheelbase, speed, f_min, f_max).items():
        for fk in freqs:
            found = _window_minimum(coefficients, tau, max(fk - half, f_min),
                                    min(fk + half, f_max))
            if found is not None:
                fx, gx, gmax = found
                rows.append({"family": family, "symmetric_hz": float(fk), "notch_hz": fx,
                             "gain": gx, "depth_db": 20.0 * math.log10(max(gx, 1e-300) / gmax)})
    return sorted(rows, key=lambda r: r["notch_hz"])


def symmetric_twin(vehicle) -> HalfCar:
    """The vehicle made symmetric: a = b = L / 2, the front axle at the rear too, dynamic
    index 1, no seat (masses, wheelbase and tyres its own)."""
    return vehicle.replace(cog_to_front_axle=0.5 * vehicle.wheelbase, rear=vehicle.front,
                           pitch_inertia=None, seat=None).half_car()


def _notch_table(hc, outputs, speed, f_min, f_max, car: str):
    import pandas as pd

    coeffs = transfer_coefficients(hc, outputs)
    rows = [{"car": car, "output": o, **r} for o, c in coeffs.items()
            for r in find_notches(c, float(hc.wheelbase), speed, f_min, f_max)]
    cols = ["car", "output", "family", "symmetric_hz", "notch_hz", "gain", "depth_db"]
    return coeffs, pd.DataFrame(rows, columns=cols)


def transfer_step(hc: HalfCar, speed: float, twin: HalfCar | None = None, f_hz=None) -> dict:
    """|H| of :data:`TF_OUTPUTS_HALF_CAR` at ``speed`` [m/s] and each output's notches.

    ``twin`` (optional): a symmetric car (:func:`symmetric_twin`) whose heave and pitch
    notches are found as well.  Returns ``{"f_hz", "magnitudes" (output -> |H|),
    "notches"}``: a DataFrame with ``car`` ("own" or "symmetric twin"), ``output`` and
    the columns of :func:`find_notches`.
    """
    import pandas as pd

    f = np.geomspace(0.1, 50.0, 3000) if f_hz is None else np.asarray(f_hz, dtype=float)
    band = (float(f.min()), float(f.max()))
    coeffs, notches = _notch_table(hc, TF_OUTPUTS_HALF_CAR, speed, *band, "own")
    mags = {o: gain(c, float(hc.wheelbase) / speed, f) for o, c in coeffs.items()}
    if twin is not None:
        _, sym = _notch_table(twin, ("heave_accel", "pitch_accel"), speed, *band,
                              "symmetric twin")
        notches = pd.concat([notches, sym], ignore_index=True)
    return {"f_hz": f, "magnitudes": mags, "notches": notches}


# --------------------------------------------------------------------------- plans
def _plans_at_seat(hc, route, plans) -> tuple:
    """Each plan evaluated at the seat (:func:`suspopt.trips.evaluate_speeds` of the half
    car): a table per plan and segment, and per plan A_z(8), 1.4 A_x(8), A(8), the axis."""
    import pandas as pd

    from ..trips import evaluate_speeds

    rows, axes = [], {}
    for label, plan in plans.items():
        e = evaluate_speeds(hc, route, plan.speeds_kmh, trips_per_day=plan.trips_per_day)
        axes[label] = {"z": float(e.exposure_axes["z"]), "x": float(e.exposure_axes["x"]),
                       "a8": float(e.exposure), "binding_axis": e.binding_axis,
                       "trips_per_day": float(e.trips_per_day)}
        rows += [{"plan": label, "segment": s.name, "speed_kmh": float(e.speeds_kmh[s.name]),
                  "hours_per_day": float(e.segment_hours[s.name]),
                  "seat_a_wz": float(e.segment_axis_rms["z"][s.name]) / HEALTH_FACTORS["z"],
                  "seat_a_wx": float(e.segment_axis_rms["x"][s.name]) / HEALTH_FACTORS["x"]}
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
    table, axes = _plans_at_seat(hc, route, {SEAT_PLAN: plan, BODY_PLAN: body_plan})
    return {"seat_plan": plan, "plan_table": table, "plan_at_seat": axes}


# --------------------------------------------------------------------------- flat ride
def corner_sprung_masses(hc: HalfCar) -> tuple[float, float]:
    """Sprung mass per wheel over the front and rear axle, M b / (2L) and M a / (2L) [kg].

    The report's split (:meth:`suspopt.models.vehicle.Vehicle.corner`); the seat is not counted.
    """
    M, a, b = (float(getattr(hc, n)) for n in ("sprung_mass", "cog_to_front_axle",
                                               "cog_to_rear_axle"))
    return M * b / (2 * (a + b)), M * a / (2 * (a + b))


def ride_frequency(spring, sprung_mass, tyre):
    """Ride frequency sqrt(RR / m_s) / (2 pi) [Hz], ride rate RR = k k_t / (k + k_t) [N/m].

    The report's Eq. 23 (springs in series); Gillespie 1992, ch. 5 (ride rate).
    ``spring`` and ``tyre`` per wheel [N/m], ``sprung_mass`` per wheel [kg].
    """
    k, kt = np.asarray(spring, dtype=float), np.asarray(tyre, dtype=float)
    return np.sqrt(k * kt / (k + kt) / np.asarray(sprung_mass, dtype=float)) / (2 * np.pi)


def spring_for_ride_frequency(f_hz, sprung_mass, tyre):
    """The spring [N/m] that gives ride frequency ``f_hz`` [Hz] (the inverse of
    :func:`ride_frequency`): RR = m_s (2 pi f)^2, k = RR k_t / (k_t - RR).

    Raises
    ------
    SuspoptError
        Where RR >= k_t (no spring in series with the tyre is that stiff).
    """
    rr = np.asarray(sprung_mass, dtype=float) * (2 * np.pi * np.asarray(f_hz, dtype=float)) ** 2
    kt = float(tyre)
    if np.any(rr >= kt):
        raise SuspoptError(f"a ride frequency of {float(np.max(f_hz)):.3g} Hz needs a ride rate "
                           f"above the tyre stiffness {kt:g} N/m; no spring gives it")
    return rr * kt / (kt - rr)


@dataclasses.dataclass
class FlatRide:
    """The flat-ride study: a grid over front x rear ride frequency and the mean line.

    Attributes
    ----------
    front_hz, rear_hz : ndarray (n,)
        Grid axes: ride frequencies [Hz]; the car's own at the middle.
    grid : dict column -> ndarray (n, n)
        ``front_spring_stiffness``, ``rear_spring_stiffness`` [N/m],
        ``pitch_accel_rms`` [rad/s^2], ``seat_a_wz`` (Wk), ``seat_a_wx`` (Wd) and
        ``seat_value`` = max(a_wz, 1.4 a_wx) [m/s^2]; rows front, columns rear.
    line : DataFrame
        Along f_f f_r = f_0^2 (f_0 the car's own geometric-mean ride frequency):
        ``ratio`` f_r / f_f, the springs, the frequencies and the columns of ``grid``.
    summary : DataFrame
        The car's own design and, per objective, the best on the grid and on the line
        (``at_edge``: on the grid's boundary or the line's end, so not a minimum of the
        box), with ``within_olley`` (the ratio inside :data:`OLLEY_RATIO`).
    own : dict
        The car's own springs [N/m] and ride frequencies [Hz].
    """

    front_hz: np.ndarray
    rear_hz: np.ndarray
    grid: dict
    line: Any
    summary: Any
    own: dict


def _ride_designs(own_hz):
    """Front and rear ride frequencies [Hz]: the grid (n x n, flattened), then the line."""
    n = FLAT_RIDE_POINTS
    scale = np.linspace(1 - FLAT_RIDE_SPAN, 1 + FLAT_RIDE_SPAN, n)
    ff, fr = own_hz[0] * scale, own_hz[1] * scale
    f0 = math.sqrt(own_hz[0] * own_hz[1])
    r = FLAT_RIDE_RATIOS
    FF, FR = np.meshgrid(ff, fr, indexing="ij")
    return ff, fr, np.concatenate([FF.ravel(), f0 / np.sqrt(r)]), np.concatenate(
        [FR.ravel(), f0 * np.sqrt(r)])


@x64
def _flat_ride_rms(batch, road, speed) -> dict:
    """rms pitch, a_wz (Wk), a_wx (Wd) of every design of ``batch`` (one jitted call)."""
    g = half_car_rule(batch, speed, None)
    ms = half_car_mean_squares(batch, road, speed, g.omega, g.weights,
                               ("pitch_accel", "seat_accel_z", "seat_accel_x"),
                               (None, "Wk", "Wd"))
    p, z, x = (np.sqrt(np.asarray(m)) for m in ms)
    return {"pitch_accel_rms": p, "seat_a_wz": z, "seat_a_wx": x,
            "seat_value": np.maximum(HEALTH_FACTORS["z"] * z, HEALTH_FACTORS["x"] * x)}


def _summary_row(label, objective, ff, fr, kf, kr, values, i, edge=False) -> dict:
    ratio = fr[i] / ff[i]
    return {"design": label, "objective": objective, "at_edge": bool(edge),
            "front_spring_stiffness": kf[i],
            "rear_spring_stiffness": kr[i], "front_ride_hz": ff[i], "rear_ride_hz": fr[i],
            "ratio_rear_to_front": ratio,
            "within_olley": bool(OLLEY_RATIO[0] <= ratio <= OLLEY_RATIO[1]),
            **{c: float(v[i]) for c, v in values.items()}}


def flat_ride_step(hc: HalfCar, road=TASK2_ROAD, speed: float = TASK2_SPEED_KMH * KMH
                   ) -> FlatRide:
    """Pitch and seat comfort over front x rear ride frequency (module docstring).

    The grid: each ride frequency over (1 -+ :data:`FLAT_RIDE_SPAN`) x the car's own,
    :data:`FLAT_RIDE_POINTS` per axis; the line: the ratios :data:`FLAT_RIDE_RATIOS` at
    the car's own geometric-mean ride frequency.  Springs from
    :func:`spring_for_ride_frequency`, everything else the car's own.  The summary
    holds, per objective of :data:`FLAT_RIDE_OBJECTIVES`, the grid's and the line's
    least value and the car's own design.
    """
    import pandas as pd

    masses = corner_sprung_masses(hc)
    kt = (float(hc.front_tyre_stiffness), float(hc.rear_tyre_stiffness))
    own_k = (float(hc.front_spring_stiffness), float(hc.rear_spring_stiffness))
    own_hz = tuple(float(ride_frequency(own_k[i], masses[i], kt[i])) for i in (0, 1))
    ff_axis, fr_axis, ff, fr = _ride_designs(own_hz)
    kf = spring_for_ride_frequency(ff, masses[0], kt[0])
    kr = spring_for_ride_frequency(fr, masses[1], kt[1])
    centre = (FLAT_RIDE_POINTS // 2) * (FLAT_RIDE_POINTS + 1)
    kf[centre], kr[centre] = own_k  # the own design exactly (not through the inverse)
    values = _flat_ride_rms(hc.replace(front_spring_stiffness=kf, rear_spring_stiffness=kr),
                            road, speed)
    n2 = FLAT_RIDE_POINTS ** 2
    springs = {"front_spring_stiffness": kf, "rear_spring_stiffness": kr}
    grid = {c: v[:n2].reshape(FLAT_RIDE_POINTS, FLAT_RIDE_POINTS)
            for c, v in {**springs, **values}.items()}
    line = pd.DataFrame({"ratio_rear_to_front": fr[n2:] / ff[n2:],
                         "front_spring_stiffness": kf[n2:], "rear_spring_stiffness": kr[n2:],
                         "front_ride_hz": ff[n2:], "rear_ride_hz": fr[n2:],
                         **{c: v[n2:] for c, v in values.items()}})
    rows = [_summary_row(OWN_DESIGN, "", ff, fr, kf, kr, values, centre)]
    last = FLAT_RIDE_POINTS - 1
    for obj in FLAT_RIDE_OBJECTIVES:
        i = int(np.argmin(values[obj][:n2]))
        rows.append(_summary_row(GRID_BEST, obj, ff, fr, kf, kr, values, i,
                                 edge=bool({i // FLAT_RIDE_POINTS, i % FLAT_RIDE_POINTS}
                                           & {0, last})))
        j = int(np.argmin(values[obj][n2:]))
        rows.append(_summary_row(LINE_BEST, obj, ff, fr, kf, kr, values, n2 + j,
                                 edge=j in (0, len(FLAT_RIDE_RATIOS) - 1)))
    return FlatRide(front_hz=ff_axis, rear_hz=fr_axis, grid=grid, line=line,
                    summary=pd.DataFrame(rows),
                    own={"front_spring_stiffness": own_k[0], "rear_spring_stiffness": own_k[1],
                         "front_ride_hz": own_hz[0], "rear_ride_hz": own_hz[1]})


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


def run_half_car(vehicle, route, body_plan, step=None, notes: list | None = None
                 ) -> HalfCarStudy:
    """The half-car section of the report on ``vehicle`` and ``route``.

    ``body_plan`` is the report's plan optimised at the body; ``step`` (optional) is
    called with each name of :data:`HALF_CAR_STEPS` before that step and with None
    after it (the report's progress bar); ``notes`` (optional) receives what the
    section leaves out (:func:`seat_plan_step`).  A failing step raises (the report
    fails).
    """
    step = step or (lambda _name: None)
    hc, source = study_half_car(vehicle)
    speed = TASK2_SPEED_KMH * KMH
    r = {}
    for name, compute in zip(HALF_CAR_STEPS, (
            lambda: transfer_step(hc, speed, symmetric_twin(vehicle)),
            lambda: seat_plan_step(hc, route, body_plan, notes),
            lambda: {"flat_ride": flat_ride_step(hc, TASK2_ROAD, speed)}), strict=True):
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
