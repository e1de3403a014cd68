"""The report's roll section, computed (no drawing, no I/O): :func:`run_roll`.

The study's car as a full car (roll, four wheels on two correlated tracks, the seat's x, y
and z axes; :class:`suspopt.FullCar`) through the public API only, on the Task 2 road with
Robson's isotropic coherence between the tracks (:mod:`suspopt.roads.coherence`):

* **Roll and the lateral seat axis** against speed: the seat's k a_w on the three axes of
  EU 2002/44/EC Annex B (z Wk 1.0, x and y Wd 1.4) and the rms roll acceleration, and the
  half car's (no roll, no y axis) at the same seat on the centreline.
* **The plan at the seat**: the trip-maximising plan under A(8) = max(A_z(8), 1.4 A_x(8),
  1.4 A_y(8)) <= 1.15 m/s^2 of the full car (every axis a daily limit; the binding axis
  reported) against the half car's under max(A_z(8), 1.4 A_x(8)) <= 1.15 m/s^2: what the
  y axis (and the roll an off-centre seat adds to z) costs in trips per day.
* **The anti-roll bar** (at :data:`BAR_SPEED_KMH`): a front bar from none to
  :data:`BAR_MAX` (the rear bar :data:`REAR_SHARE` of it) against the seat's 1.4 a_wy
  and the largest wheel's rms dynamic tyre force over its static load (a bar resists roll
  and couples the left and right wheels of its axle).

The full car's data the vehicle lacks are typical values, stated with their sources in the
section's inputs (:data:`TYPICAL`): the page is a study, no result hides a default.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE
from ..models.seat import Seat
from ..roads.psd import PowerLawRoad
from ..units import KMH

__all__ = ["AXES", "ROAD", "TYPICAL", "SEAT_LATERAL", "SEAT", "SPEEDS_KMH", "BAR_MAX", "BAR_POINTS",
           "REAR_SHARE", "RollStudy", "roll_inputs", "roll_cars", "response_step",
           "full_plan_step", "plan_step", "run_roll", "ROLL_STEPS", "BAR_SPEED_KMH"]

#: The full car's data the reference car does not state: key -> (value, unit, source).
TYPICAL = {
    "roll_inertia": (550.0, "kg m²", "typical 300-800 kg m² for 1000-2000 kg cars (Heydinger "
                     "et al., SAE 1999-01-1336, NHTSA's measured inertias)"),
    "front_track": (1.5, "m", "typical passenger-car track 1.4-1.7 m (manufacturers' data)"),
    "rear_track": (1.5, "m", "typical passenger-car track 1.4-1.7 m (manufacturers' data)"),
}
#: The driver's seat left of the centreline [m]: an assumption of this study (a left-hand
#: drive car's driver sits about a quarter of the track off the centreline).
SEAT_LATERAL = 0.35
#: The seat when the vehicle states none: mass [kg], seat-on-rigid-floor frequency [Hz],
#: damping ratio [-], height above the roll and pitch axes [m] (the half-car section's
#: typical car seat: Griffin, Handbook of Human Vibration, 1990, ch. 8 and 12).
SEAT = (80.0, 4.0, 0.25, 0.5)
#: Speeds of the response curves [km/h].
SPEEDS_KMH = np.linspace(20.0, 120.0, 11)
#: The front anti-roll bar's range [N m/rad] (passenger cars 10-60 kN m/rad: Gillespie,
#: Fundamentals of Vehicle Dynamics, 1992, ch. 8), its points, and the rear bar's share.
BAR_MAX = 6.0e4
BAR_POINTS = 7
REAR_SHARE = 0.5
#: The section's steps (one progress tick each).
ROLL_STEPS = ("roll: response against speed and the anti-roll bar",
              "roll: speed plans at the seat")
#: The Task 2 road with the isotropic coherence (report Task 2: Phi = 10e-6, w = 2.5).
ROAD = PowerLawRoad(severity=10e-6, waviness=2.5, coherence="isotropic")
#: The speed of the anti-roll bar's trade-off [km/h] (one of :data:`SPEEDS_KMH`).
BAR_SPEED_KMH = 80.0
#: The seat's axes (EU 2002/44/EC Annex B; ISO 2631-1 7.2): axis -> (output, weighting, k).
AXES = {"z": ("seat_accel_z", "Wk", 1.0), "x": ("seat_accel_x", "Wd", 1.4),
        "y": ("seat_accel_y", "Wd", 1.4)}


@dataclasses.dataclass
class RollStudy:
    """The roll section's results (attributes plain numbers, arrays and plans)."""

    inputs: dict                  # key -> (value, unit, source: "vehicle" or TYPICAL's text)
    speeds_kmh: np.ndarray
    full: dict                    # "z", "x", "y" (k a_w [m/s^2]), "roll" (rms [rad/s^2])
    half: dict                    # "z", "x" (k a_w [m/s^2]) of the half car
    full_plan: Any                # SpeedPlan of the full car (None: no power-law route)
    half_plan: Any                # SpeedPlan of the half car
    bars: np.ndarray              # front bar [N m/rad] (rear: REAR_SHARE of it)
    bar_y: np.ndarray             # seat 1.4 a_wy [m/s^2] at each bar
    bar_tyre: np.ndarray          # largest wheel's rms dynamic tyre force / static load [-]
    bar_roll_hz: np.ndarray       # the roll mode's natural frequency [Hz]
    seconds: float = 0.0          # the section's compute time [s]


def roll_inputs(vehicle) -> dict:
    """key -> (value, unit, source): the vehicle's full-car data where it gives them, else
    :data:`TYPICAL` (with its source); the seat's lateral position and the bars."""
    out = {}
    for key, (value, unit, source) in TYPICAL.items():
        own = getattr(vehicle, key, None)
        out[key] = (float(own), unit, "vehicle") if own is not None else (value, unit, source)
    seat = vehicle.seat
    if seat is not None and seat.lateral_position != 0.0:
        out["seat_lateral_position"] = (seat.lateral_position, "m", "vehicle")
    else:
        out["seat_lateral_position"] = (SEAT_LATERAL, "m", "assumption of this study (a "
                                        "left-hand-drive car's driver seat)")
    out["anti_roll_bars"] = (f"front 0-{BAR_MAX / 1e3:g} kN m/rad, rear {REAR_SHARE:g} x front",
                             "", "Gillespie 1992 ch. 8: passenger cars 10-60 kN m/rad per axle")
    return out


def roll_cars(vehicle, inputs: dict):
    """(full car with the seat off the centreline, half car with it on the centreline)."""
    seat = vehicle.seat
    if seat is None:
        m, f, zeta, h = SEAT
        a, b = vehicle.cog_to_front_axle, vehicle.cog_to_rear_axle
        seat = Seat.from_frequency(m, f, zeta, position=0.5 * (a - b), height=h)
    seat = dataclasses.replace(seat, lateral_position=inputs["seat_lateral_position"][0])
    data = {k: inputs[k][0] for k in TYPICAL}
    full = vehicle.full_car(seat=seat, **data)
    half = vehicle.half_car(seat=dataclasses.replace(seat, lateral_position=0.0))
    return full, half


def _rule(full):
    """One rule for every speed and bar of the section: the full car's default rule at the
    lowest speed (suspopt.spectra.engine.default_rule: its panels resolve the wheel delays
    at every faster speed and the car's resonances; as a plan's rule)."""
    from ..spectra.engine import default_rule

    return default_rule(full, float(SPEEDS_KMH.min()) * KMH)


def response_step(full, half) -> dict:
    """One evaluation (so.rms) of the full car's seat axes, roll and tyre forces over the
    speeds (S,) and a batch of anti-roll bars (1 + B,): the car's own bars first, then
    the front bar over [0, BAR_MAX] (the rear REAR_SHARE of it); one of the half car's
    seat axes over the speeds.  Returns the curves of the own car and the bars' columns at
    the section's bar speed."""
    from ..spectra.response import modes, rms
    from ..trips.linear_plan import static_loads, tyre_outputs

    v = SPEEDS_KMH * KMH
    grid = _rule(full)
    bars = np.linspace(0.0, BAR_MAX, BAR_POINTS)
    front = np.concatenate([[float(full.front_anti_roll_stiffness)], bars])
    rear = np.concatenate([[float(full.rear_anti_roll_stiffness)], REAR_SHARE * bars])
    batch = full.replace(front_anti_roll_stiffness=front, rear_anti_roll_stiffness=rear)
    tyres = tyre_outputs(full.output_names)
    outs = tuple(AXES[a][0] for a in "zxy") + ("roll_accel", *tyres)
    values = rms(batch, ROAD, v[:, None], outs, grid=grid,
                 weighting={AXES[a][0]: AXES[a][1] for a in "zxy"})   # (S, 1 + B) each
    out = {"full": {a: AXES[a][2] * np.asarray(values[AXES[a][0]], dtype=float)[:, 0]
                    for a in "zxy"}}
    out["full"]["roll"] = np.asarray(values["roll_accel"], dtype=float)[:, 0]
    half_values = rms(half, ROAD, v, tuple(AXES[a][0] for a in "zx"), grid=grid,
                      weighting={AXES[a][0]: AXES[a][1] for a in "zx"})
    out["half"] = {a: AXES[a][2] * np.asarray(half_values[AXES[a][0]], dtype=float)
                   for a in "zx"}
    row = int(np.argmin(np.abs(SPEEDS_KMH - BAR_SPEED_KMH)))
    loads = static_loads(full, tyres)
    ratios = np.stack([np.asarray(values[t], dtype=float)[row, 1:] / f
                       for t, f in zip(tyres, loads, strict=True)])
    out.update(bars=bars, bar_y=1.4 * np.asarray(values["seat_accel_y"], dtype=float)[row, 1:],
               bar_tyre=ratios.max(axis=0),
               bar_roll_hz=np.asarray(modes(batch)["roll"]["natural_hz"], dtype=float)[1:])
    return out


def full_plan_step(full, route):
    """The full car's plan optimised at the seat (so.optimise_speeds; A(8) <= 1.15), or None
    on a route whose roads are not all power laws (as :func:`plan_step`)."""
    from ..trips import optimise_speeds

    if not all(getattr(s.road, "is_power_law", False) for s in route.segments):
        return None
    return optimise_speeds(full, route, exposure_limit=EXPOSURE_LIMIT_VALUE)


def plan_step(full, half, route, half_plan=None, full_plan=None) -> dict:
    """The plans optimised at the seat of both cars (so.optimise_speeds; A(8) <= 1.15);
    ``half_plan``: the half car's if already computed (the half-car section's plan at the
    same seat), else computed here; ``full_plan`` (optional): a function returning
    :func:`full_plan_step`'s plan computed elsewhere (e.g. a future's ``result``, the
    report's second thread)."""
    from ..trips import optimise_speeds

    if not all(getattr(s.road, "is_power_law", False) for s in route.segments):
        return {"full_plan": None, "half_plan": None}
    if half_plan is None:
        half_plan = optimise_speeds(half, route, exposure_limit=EXPOSURE_LIMIT_VALUE)
    return {"full_plan": full_plan() if full_plan is not None else full_plan_step(full, route),
            "half_plan": half_plan}


def run_roll(vehicle, route, step=None, half_plan=None, response=None,
             full_plan=None) -> RollStudy:
    """The roll section on ``vehicle`` and ``route``; ``step`` (optional) is called with
    each name of :data:`ROLL_STEPS` before that step and with None after it;
    ``half_plan`` the half car's plan at the seat if the report has it (:func:`plan_step`);
    ``response`` and ``full_plan`` (optional) functions returning :func:`response_step`'s
    result and :func:`full_plan_step`'s plan computed elsewhere (e.g. futures' ``result``,
    the report's second thread): with ``response`` the plans are computed first and
    ``response()`` is called last (the same numbers: the steps share nothing)."""
    import time

    start = time.perf_counter()
    step = step or (lambda _name: None)
    inputs = roll_inputs(vehicle)
    full, half = roll_cars(vehicle, inputs)
    r: dict = {}
    steps = list(zip(ROLL_STEPS, (response or (lambda: response_step(full, half)),
                                  lambda: plan_step(full, half, route, half_plan, full_plan)),
                     strict=True))
    for name, compute in (steps[::-1] if response is not None else steps):
        step(name)
        r.update(compute())
        step(None)
    return RollStudy(inputs=inputs, speeds_kmh=SPEEDS_KMH.copy(),
                     seconds=time.perf_counter() - start, **r)
