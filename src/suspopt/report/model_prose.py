"""The report's half-car sections: a title, a paragraph of computed numbers, a figure, a table.

Every number comes from the :class:`~suspopt.report.model_section.HalfCarStudy` of the
study; the sources of the rules quoted (wheelbase filtering, Olley's flat ride) are
in :mod:`suspopt.report.model_section`.
"""

from __future__ import annotations

import numpy as np

from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE
from ..units import KMH
from .band import band_text
from .model_section import (
    BODY_PLAN,
    FLAT_RIDE_SPAN,
    GRID_BEST,
    LINE_BEST,
    OLLEY_RATIO,
    OWN_DESIGN,
    SEAT_PLAN,
    STUDY_SEAT_DAMPING_RATIO,
    STUDY_SEAT_HEIGHT,
    STUDY_SEAT_HZ,
    STUDY_SEAT_MASS,
)
from .render import inline, proof_text

__all__ = ["HALF_CAR_SECTIONS", "half_car_sections", "olley"]

#: Titles of the half-car sections, in order.
HALF_CAR_SECTIONS = ("Half car: transfer functions and wheelbase filtering",
                     "Half car: the speed plan at the seat",
                     "Half car: flat ride (front / rear ride frequencies)")



def _verdict(pitch_in: bool, seat_in: bool) -> str:
    """What the two optima say of Olley's rule on this car (built from them, not assumed)."""
    if seat_in and not pitch_in:
        return ": on a random road the rule is a seat-comfort rule more than a pitch rule"
    if pitch_in and not seat_in:
        return ": on this car the rule serves pitch, not the seat"
    if pitch_in and seat_in:
        return ": both optima agree with the rule"
    return ": on this car neither optimum follows the rule"

def _hz_list(values, n: int = 4) -> str:
    vals = [f"{float(v):.2f}" for v in values[:n]]
    return ", ".join(vals) + (", ..." if len(values) > n else "") + " Hz"


def _seat_text(hs) -> str:
    seat = hs.half_car.seat
    where = (f"{seat.position:+.3f} m from the centre of gravity (forward positive), "
             f"{seat.height:.2f} m above the pitch axis")
    if hs.seat_source == "vehicle":
        return f"the vehicle's own seat ({seat.mass:g} kg, {where})"
    return (f"a typical car seat, as the vehicle states none ({STUDY_SEAT_MASS:g} kg of seat "
            f"and driver tuned to {STUDY_SEAT_HZ:g} Hz with damping ratio "
            f"{STUDY_SEAT_DAMPING_RATIO:g}, at the middle of the wheelbase, {where}; the "
            f"{STUDY_SEAT_HEIGHT:g} m height is an assumption, only the fore-aft reading "
            "depends on it)")


def _transfer_section(study, figure_files) -> dict:
    hs = study.half_car
    hc, v = hs.half_car, hs.speed
    L = float(hc.wheelbase)
    nt = hs.notches
    twin = nt[nt["car"] == "symmetric twin"]
    own = nt[nt["car"] == "own"]
    th = twin[(twin["output"] == "heave_accel") & (twin["family"] == "heave")]
    tp = twin[(twin["output"] == "pitch_accel") & (twin["family"] == "pitch")]
    dev = float(np.max(np.abs(np.concatenate([th["notch_hz"] / th["symmetric_hz"] - 1,
                                               tp["notch_hz"] / tp["symmetric_hz"] - 1]))))
    depth = float(np.concatenate([th["depth_db"], tp["depth_db"]]).max())
    txt = (f"The study's car as a pitch-plane half car (dynamic index "
           f"{float(hc.dynamic_index):.3f}, I_yy = {float(hc.pitch_inertia):,.0f} kg m²) with "
           f"{_seat_text(hs)}, at {v / KMH:g} km/h. The rear wheels meet the front wheels' "
           f"road L/v = {L / v:.4f} s later, so every response is H_f + H_r exp(-jωL/v). For a "
           "car symmetric about its centre of gravity (a = b, equal axles, dynamic index 1, "
           "no seat) heave then vanishes at f = (2k+1) v/(2L) and pitch at f = k v/L "
           f"(here {_hz_list(th['symmetric_hz'])} and {_hz_list(tp['symmetric_hz'])}; "
           "Gillespie 1992, ch. 5): the model's |H| of this car's symmetric twin has its "
           f"minima at these frequencies to within {dev:.0e} (relative), each at least "
           f"{-depth:.0f} dB below the largest |H| around it.")
    a, b = float(hc.cog_to_front_axle), float(hc.cog_to_rear_axle)
    parts = []
    for output, family, what in (("heave_accel", "heave", "heave"),
                                 ("pitch_accel", "pitch", "pitch"),
                                 ("seat_accel_z", "heave", "vertical seat acceleration")):
        rows = own[(own["output"] == output) & (own["family"] == family)]
        if len(rows):
            deep = rows.loc[rows["depth_db"].idxmin()]
            parts.append(f"{what} at {_hz_list(rows['notch_hz'].to_numpy(), 3)} (deepest "
                         f"{-float(deep['depth_db']):.0f} dB at {float(deep['notch_hz']):.2f} Hz)")
    txt += (f" This car is not symmetric (a = {a:.3f} m, b = {b:.3f} m; front "
            f"{float(hc.front_spring_stiffness):,.0f} N/m / {float(hc.front_damping):,.0f} Ns/m, "
            f"rear {float(hc.rear_spring_stiffness):,.0f} N/m / "
            f"{float(hc.rear_damping):,.0f} Ns/m per wheel), so its notches are shallower and "
            "shifted; the figure marks them where the computed |H| has its minimum near each "
            "symmetric-car zero (dotted): " + "; ".join(parts) + ". The fore-aft seat "
            "acceleration is the seat height times the pitch acceleration, so it has pitch's "
            "notches.")
    return dict(key="half_transfer", title=HALF_CAR_SECTIONS[0], text=txt,
                figure=figure_files["half_car_transfer"],
                table="half_car_notches")


def _speeds(speeds) -> str:
    return ", ".join(f"{inline(k)} {float(v):.1f}" for k, v in speeds.items())


def _plan_section(study, figure_files) -> dict:
    hs = study.half_car
    plan, at = hs.seat_plan, hs.plan_at_seat
    if plan is None:
        return dict(key="half_plan", title=HALF_CAR_SECTIONS[1],
                    text="Not solved on this route: the half car's speed plans need a scalar "
                         "power-law road on every segment (see the note above).")
    seat, body = at[SEAT_PLAN], at[BODY_PLAN]
    axes = plan.exposure_axes
    other = "x" if plan.binding_axis == "z" else "z"
    name = {"z": "A_z(8) (Wk)", "x": "1.4 A_x(8) (Wd)"}
    binds = float(plan.exposure) >= EXPOSURE_LIMIT_VALUE * (1 - 1e-6)
    txt = (f"The directive limits the daily exposure at the seat: A(8) = max(A_z(8), "
           f"1.4 A_x(8)) <= {EXPOSURE_LIMIT_VALUE:g} m/s², both axes constraints (EU "
           f"2002/44/EC Annex B; ISO 2631-1 Annex B). Optimised for the driver at the seat "
           f"the plan is {_speeds(plan.speeds_kmh)} km/h: {plan.trips_per_day:.3f} trips per "
           f"day at A(8) = {float(plan.exposure):.4f} m/s²; "
           + (f"the binding axis is {plan.binding_axis}" if binds else
              "the limit does not bind (the speed limits stop the plan first); the larger "
              f"axis, which would bind, is {plan.binding_axis}")
           + f" ({name[plan.binding_axis]} = {float(axes[plan.binding_axis]):.4f} m/s², "
           f"against {name[other]} = {float(axes[other]):.4f} m/s²); it is "
           f"{proof_text(plan.certificate)}.")
    bp = study.optimised_plan
    gain = seat["trips_per_day"] - body["trips_per_day"]
    txt += (f" The report's plan optimised at the body (the front corner's Wk body "
            f"acceleration, {_speeds(bp.speeds_kmh)} km/h, {body['trips_per_day']:.3f} trips, "
            f"A(8) = {float(bp.exposure):.4f} m/s² at the body) puts A(8) = "
            f"{body['a8']:.4f} m/s² on the seat "
            f"({'above' if body['a8'] > EXPOSURE_LIMIT_VALUE else 'within'} the limit; larger "
            f"axis {body['binding_axis']}). Planning at the seat "
            + ("gains" if gain >= 0 else "costs")
            + f" {abs(gain):.3f} trips per day ({100 * gain / body['trips_per_day']:+.1f} %). "
            f"Both plans are evaluated at the seat by the model (the table; rms over "
            f"{band_text(study.band)}).")
    return dict(key="half_plan", title=HALF_CAR_SECTIONS[1], text=txt,
                figure=figure_files["half_car_speed_plans"], table="half_car_speed_plans")


def olley(ratio: float) -> str:
    """'within' or 'outside' Olley's band :data:`~suspopt.report.model_section.OLLEY_RATIO`."""
    return "within" if OLLEY_RATIO[0] <= ratio <= OLLEY_RATIO[1] else "outside"


def _row(summary, design, objective=""):
    sel = summary[(summary["design"] == design) & (summary["objective"] == objective)]
    return sel.iloc[0]


def _flat_section(study, figure_files) -> dict:
    hs = study.half_car
    s = hs.flat_ride.summary
    own = _row(s, OWN_DESIGN)
    lo, hi = OLLEY_RATIO
    txt = (f"Olley's flat-ride rule puts the rear ride frequency {100 * (lo - 1):.0f}-"
           f"{100 * (hi - 1):.0f} % above the front (f_r / f_f = {lo:g}-{hi:g}; Gillespie "
           "1992, ch. 5; Milliken & Milliken 2002): the rear wheels, meeting a bump later, "
           "then catch up with the front and the body bounces instead of pitching. The car's "
           f"own ride frequencies (Eq. 23) are {own['front_ride_hz']:.3f} Hz front and "
           f"{own['rear_ride_hz']:.3f} Hz rear, ratio {own['ratio_rear_to_front']:.3f} "
           f"({olley(own['ratio_rear_to_front'])} the rule). Front and rear springs were set "
           f"for ride frequencies within ±{100 * FLAT_RIDE_SPAN:.0f} % of the car's own, "
           f"dampers, masses and seat unchanged, on the Task 2 road at {hs.speed / KMH:g} "
           f"km/h (rms over {band_text(study.band)}).")
    pl, sl = _row(s, LINE_BEST, "pitch_accel_rms"), _row(s, LINE_BEST, "seat_value")
    txt += (f" Keeping the car's own mean ride frequency (f_f f_r fixed), rms pitch "
            f"acceleration is least at f_r / f_f = {pl['ratio_rear_to_front']:.2f} "
            f"({pl['pitch_accel_rms']:.4f} against {own['pitch_accel_rms']:.4f} rad/s² for "
            f"the own design; {olley(pl['ratio_rear_to_front'])} Olley's band), while the "
            f"seat's vibration max(a_wz, 1.4 a_wx) is least at "
            f"{sl['ratio_rear_to_front']:.2f} ({sl['seat_value']:.4f} against "
            f"{own['seat_value']:.4f} m/s²; {olley(sl['ratio_rear_to_front'])} the band)"
            + _verdict(pl["within_olley"], sl["within_olley"]) + ".")
    best = []
    for obj, what, unit in (("pitch_accel_rms", "pitch", "rad/s²"),
                            ("seat_value", "seat vibration", "m/s²")):
        g = _row(s, GRID_BEST, obj)
        best.append(f"the least {what} ({g[obj]:.4f} {unit}) is at {g['front_ride_hz']:.2f} "
                    f"Hz front / {g['rear_ride_hz']:.2f} Hz rear (ratio "
                    f"{g['ratio_rear_to_front']:.2f}"
                    + (", on the grid's edge: softer springs may do better still"
                       if g["at_edge"] else "") + ")")
    txt += " Over the whole grid " + " and ".join(best) + "."
    return dict(key="half_flat", title=HALF_CAR_SECTIONS[2], text=txt,
                figure=figure_files["half_car_flat_ride"], table="half_car_flat_ride")


def half_car_sections(study, figure_files: dict) -> list[dict]:
    """The half-car sections (titles :data:`HALF_CAR_SECTIONS`), dicts like
    :func:`suspopt.report.prose.sections`'."""
    return [_transfer_section(study, figure_files), _plan_section(study, figure_files),
            _flat_section(study, figure_files)]
