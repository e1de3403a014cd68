"""Each section's finding (one sentence, first on the page) and its key numbers (a table).

:func:`add_findings` gives every section of :func:`suspopt.report.prose.sections` an
``id`` (its anchor in the contents), a ``finding`` and ``numbers``: a list of
(quantity [unit], value) pairs that the pages show as a two-column table, so that the
numbers stand in a table rather than in paragraphs.  :func:`inputs_section` is the
page's first section: the car, the seat, the road set and the route the study ran on.
Everything here is read from the :class:`~suspopt.report.study.Study` (no computation).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from ..roads.psd import PowerLawRoad
from ..units import KMH
from .definition import AT_LIMIT, CODESIGN_FREE, CODESIGN_OWN, CODESIGN_TRAVEL
from .render import INPUTS_SECTION, inline
from .tables import plan_summary

__all__ = ["inputs_section", "add_findings"]


def _f(x, digits: int = 4) -> str:
    return f"{float(x):.{digits}g}"


def _route_frame(route):
    import pandas as pd

    rows = []
    for s in route.segments:
        road = s.road
        power = isinstance(road, PowerLawRoad) and np.ndim(road.severity) == 0
        rows.append({"segment": inline(s.name), "length [km]": s.length / 1000.0,
                     "speed limit [km/h]": s.speed_limit / KMH,
                     "road": "power law" if power else type(road).__name__,
                     "severity Φ [m²/(rad/m)]": float(road.severity) if power else None,
                     "waviness w [-]": float(road.waviness) if power else None})
    return pd.DataFrame(rows)


def inputs_section(study) -> dict:
    """The inputs: the car per wheel and its geometry, the half car's seat, the route."""
    v, rt, hs = study.vehicle, study.route, study.half_car
    seat = dataclasses.asdict(hs.half_car.seat)
    where = "the car's own" if hs.seat_source == "vehicle" else "the study's typical car seat"
    numbers = [
        ("sprung mass, whole car [kg]", f"{v.total_sprung_mass:,.0f}"),
        ("unsprung mass, whole car [kg]", f"{v.total_unsprung_mass:,.0f}"),
        ("front spring per wheel [N/m]", f"{v.front.spring_stiffness:,.0f}"),
        ("front damper per wheel [Ns/m]", f"{v.front.damping:,.0f}"),
        ("rear spring per wheel [N/m]", f"{v.rear.spring_stiffness:,.0f}"),
        ("rear damper per wheel [Ns/m]", f"{v.rear.damping:,.0f}"),
        ("tyre stiffness [N/m]", f"{v.tyre_stiffness:,.0f}"),
        ("tyre damping [Ns/m]", f"{v.tyre_damping:,.0f}"),
        ("wheelbase [m]", _f(v.wheelbase)),
        ("centre of gravity to front axle [m]", _f(v.cog_to_front_axle)),
        ("pitch inertia (half car) [kg m²]", f"{float(hs.half_car.pitch_inertia):,.0f}"),
        (f"seat mass ({where}) [kg]", _f(seat["mass"])),
        ("seat stiffness [N/m]", f"{seat['stiffness']:,.0f}"),
        ("seat damping [Ns/m]", f"{seat['damping']:,.0f}"),
        ("seat position ahead of the centre of gravity [m]", _f(seat["position"])),
        ("seat height above the pitch axis [m]", _f(seat["height"])),
        ("route length [km]", _f(rt.length / 1000.0)),
        ("driving hours per day [h]", _f(rt.driving_hours)),
    ]
    return dict(key="inputs", id="inputs", title=INPUTS_SECTION,
                finding=(f"The study runs on a {v.total_sprung_mass:,.0f} kg car "
                         f"(front {v.front.spring_stiffness:,.0f} N/m / "
                         f"{v.front.damping:,.0f} Ns/m per wheel) over a "
                         f"{rt.length / 1000:.0f} km route of {len(rt.segments)} road types "
                         f"driven {rt.driving_hours:g} h a day."),
                numbers=numbers, frame=_route_frame(rt),
                text=("The road set is one road per segment of the route (the table below); "
                      "a power-law road's spatial PSD is Φ Ω^-w (Ω [rad/m]; Φ at Ω = 1 "
                      "rad/m). The quarter-car sections use the front corner, the half-car "
                      "sections the whole car with " + where + "."))


# -- the sections' findings ---------------------------------------------------------------------
def _modes(study, sec):
    md, nf = study.modes["front"], study.natural_frequencies["front"]
    low = 100 * (1 - nf["bounce_hz"] / md["bounce"]["natural_hz"])
    sec["finding"] = (f"The front corner bounces at {md['bounce']['natural_hz']:.2f} Hz and "
                      f"hops at {md['hop']['natural_hz']:.1f} Hz (exact modes); the uncoupled "
                      f"estimate of Eq. 23 puts the bounce {abs(low):.0f} % "
                      + ("lower." if low > 0 else "higher."))


def _peak(study, output):
    h = np.abs(study.transfer_functions[output]["front"])
    i = int(np.argmax(h))
    return float(study.tf_f_hz[i]), float(20 * np.log10(h[i]))


def _transfer(study, sec, output, what):
    f, db = _peak(study, output)
    md = study.modes["front"]
    near = min(("bounce", "hop"), key=lambda m: abs(np.log(f / md[m]["natural_hz"])))
    sec["finding"] = (f"The front corner's {what} peaks at {f:.2f} Hz, nearest its "
                      f"{'bounce' if near == 'bounce' else 'wheel-hop'} mode.")
    sec["numbers"] = [("front peak frequency [Hz]", f"{f:.2f}"),
                      ("front peak magnitude [dB]", f"{db:.1f}")] + [
        (f"{c} {m} mode, exact [Hz]", f"{study.modes[c][k]['natural_hz']:.3f}")
        for c in ("front", "rear") for k, m in (("bounce", "bounce"), ("hop", "wheel-hop"))]


def _psd(study, sec):
    ra, rt = study.task2_rms, study.task2_rms_report_grid
    f = study.psd_f_hz
    peak = {o: float(f[int(np.argmax(study.psds[o]))]) for o in ("sprung_accel", "tyre_force")}
    sec["finding"] = (f"On the Task 2 road the body acceleration's PSD peaks at "
                      f"{peak['sprung_accel']:.2f} Hz and the tyre force's at "
                      f"{peak['tyre_force']:.2f} Hz.")
    sec["numbers"] = [("rms body acceleration [m/s²]", _f(ra["sprung_accel"], 5)),
                      ("rms dynamic tyre force [N]", _f(ra["tyre_force"], 5)),
                      ("rms suspension travel [mm]", _f(1000 * ra["travel"], 4)),
                      ("rms body acceleration, report's Riemann rule [m/s²]",
                       _f(rt["sprung_accel"], 5)),
                      ("rms dynamic tyre force, report's Riemann rule [N]",
                       _f(rt["tyre_force"], 5))]


def _damping(study, sec, output, key):
    vals = study.grid_rms[output]
    i1 = int(np.argmin(np.abs(study.stiffness - study.vehicle.front.spring_stiffness)))
    best = float(study.optimal_damping[key].iloc[i1])
    own = float(study.vehicle.front.damping)
    what, unit = (("body acceleration", "m/s²") if output == "sprung_accel"
                  else ("tyre force", "N"))
    sec["finding"] = (f"At the car's own spring the rms {what} is least at {best:.0f} Ns/m, "
                      + ("below" if best < own else "above") + f" its own {own:.0f} Ns/m.")
    sec["numbers"] = [(f"least rms {what} on the grid [{unit}]", _f(vals.min())),
                      (f"largest rms {what} on the grid [{unit}]", _f(vals.max())),
                      ("optimal damper at the own spring [Ns/m]", f"{best:.0f}"),
                      ("the car's own damper [Ns/m]", f"{own:.0f}")]


def _optimal(study, sec):
    opt = study.optimal_damping
    c, g = opt["comfort_damping_grid"], opt["grip_damping_grid"]
    sec["finding"] = (f"Over springs {study.stiffness.min():,.0f}-{study.stiffness.max():,.0f} "
                      f"N/m the comfort-optimal damper goes from {c.iloc[0]:.0f} to "
                      f"{c.iloc[-1]:.0f} Ns/m and the grip-optimal one from {g.iloc[0]:.0f} to "
                      f"{g.iloc[-1]:.0f} Ns/m.")


def _pareto(study, sec):
    pf, knee = study.pareto.to_frame(), study.pareto_knee
    soft = float(pf["spring_stiffness"].max()) <= study.stiffness.min() * (1 + 1e-6)
    sec["finding"] = (f"Comfort and grip trade along {len(pf)} non-dominated designs"
                      + (", all on the softest spring allowed" if soft else "")
                      + f"; the knee is c_s = {float(knee['spring_stiffness']):,.0f} N/m, "
                      f"d_s = {float(knee['damping']):.0f} Ns/m.")
    sec["numbers"] = [
        ("knee spring c_s [N/m]", f"{float(knee['spring_stiffness']):,.0f}"),
        ("knee damper d_s [Ns/m]", f"{float(knee['damping']):.0f}"),
        ("knee rms body acceleration [m/s²]", _f(knee["sprung_accel_rms"])),
        ("knee rms tyre force [N]", _f(knee["tyre_force_rms"])),
        ("front's rms body acceleration [m/s²]",
         f"{pf['sprung_accel_rms'].min():.4f}-{pf['sprung_accel_rms'].max():.4f}"),
        ("front's rms tyre force [N]",
         f"{pf['tyre_force_rms'].min():.1f}-{pf['tyre_force_rms'].max():.1f}"),
        ("front's rms travel [mm]",
         f"{1000 * pf['travel_rms'].min():.1f}-{1000 * pf['travel_rms'].max():.1f}"),
        ("own setting's rms travel [mm]", f"{1000 * study.reference_point['travel_rms']:.1f}")]


def _speed(study, sec):
    ref = plan_summary(study.reference_plan)
    over = [inline(n) for n, a in ref["segment_weighted_rms"].items()
            if a > EXPOSURE_LIMIT_VALUE]
    one = len(over) == 1
    sec["finding"] = ((f"At {'its' if one else 'their'} speed limit{'' if one else 's'} "
                       f"{' and '.join(over)} exceed{'s' if one else ''} the exposure limit "
                       f"value {EXPOSURE_LIMIT_VALUE:g} m/s² on {'its' if one else 'their'} "
                       "own (driven all day)"
                       + ("." if len(over) == len(ref["segment_weighted_rms"]) else
                          "; the other segments stay below it.")) if over else
                      f"At their speed limits no segment exceeds {EXPOSURE_LIMIT_VALUE:g} m/s².")
    sec["numbers"] = [(f"a_w at the speed limit, {inline(n)} [m/s²]", _f(a))
                      for n, a in ref["segment_weighted_rms"].items()]


def _plans(study, sec):
    plans = {k: plan_summary(p) for k, p in study.all_plans().items()}
    op, ref = plans["optimised"], plans[AT_LIMIT]
    sec["finding"] = (f"The optimised plan drives {op['trips_per_day']:.2f} trips per day at "
                      f"the A(8) limit of {EXPOSURE_LIMIT_VALUE:g} m/s², against "
                      f"{ref['trips_per_day']:.2f} with every segment at its speed limit "
                      f"(A(8) {ref['exposure_a8']:.2f} m/s², "
                      + ("over" if ref["exposure_a8"] > EXPOSURE_LIMIT_VALUE else "within")
                      + " the limit).")
    nums = []
    for label, p in plans.items():
        flag = " (above 21)" if p.get("vdv_estimate", 0.0) > VDV_LIMIT_VALUE else ""
        nums += [(f"{label}: trips per day [-]", f"{p['trips_per_day']:.3f}"),
                 (f"{label}: A(8) [m/s²]", f"{p['exposure_a8']:.4f}"),
                 (f"{label}: eVDV [m/s^1.75]", f"{p['vdv_estimate']:.1f}{flag}")]
    sec["numbers"] = nums


def _codesign(study, sec):
    if not study.codesign:
        sec["finding"] = "Not solved on this route (its inner plan needs power-law roads)."
        return
    d = study.codesign_designs()
    own, free, lim = d[CODESIGN_OWN], d[CODESIGN_FREE], d[CODESIGN_TRAVEL]
    sec["finding"] = (f"Choosing the suspension with the speeds adds "
                      f"{free['trips_per_day'] - own['trips_per_day']:.3f} trips per day "
                      f"(c_s = {float(free['spring_stiffness']):,.0f} N/m, d_s = "
                      f"{float(free['damping']):.0f} Ns/m); limited to the own suspension's "
                      f"travel it adds {lim['trips_per_day'] - own['trips_per_day']:.3f}.")
    sec["numbers"] = [(f"{label}: {q}", v) for label, x in d.items() for q, v in (
        ("spring c_s [N/m]", f"{float(x['spring_stiffness']):,.0f}"),
        ("damper d_s [Ns/m]", f"{float(x['damping']):.0f}"),
        ("trips per day [-]", f"{float(x['trips_per_day']):.3f}"))]


def _band(study, sec):
    df = study.band_tail
    over = df[~df["meets_limit_whole_axis"].astype(bool)]
    sec["finding"] = (f"Over the whole frequency axis {len(over)} of the {len(df)} limits met "
                      "in the band are exceeded, each by well under 1 %."
                      if len(over) and float(over["whole_axis_excess_pct"].max()) < 1.0 else
                      f"Over the whole frequency axis {len(over)} of the {len(df)} limits met "
                      "in the band are exceeded.")


def _half_tf(study, sec):
    own = study.half_car.notches
    own = own[own["car"] == "own"]
    first = own.sort_values("notch_hz").iloc[0] if len(own) else None
    sec["finding"] = (f"The wheelbase filters the road: {len(own)} notches of |H| below 50 Hz"
                      + ("" if first is None else
                         f", the first at {first['notch_hz']:.2f} Hz ({first['output']})")
                      + ", where the rear wheel meets the front wheel's road in or out of phase.")


def _half_plan(study, sec):
    hs = study.half_car
    if hs.seat_plan is None:
        sec["finding"] = "Not solved on this route (the half car's plans need power-law roads)."
        return
    p = hs.seat_plan
    binding = ("speed limits bind" if not _exposure_binds(p) else
               f"the {p.binding_axis} axis binds")
    sec["finding"] = (f"Planned at the seat the car drives {float(p.trips_per_day):.3f} trips "
                      f"per day; {binding}.")
    at = hs.plan_at_seat
    sec["numbers"] = [(f"{label}: {q}", v) for label, a in at.items() for q, v in (
        ("trips per day [-]", f"{a['trips_per_day']:.3f}"),
        ("A(8) at the seat [m/s²]", f"{a['a8']:.4f}"),
        ("binding axis", a["binding_axis"]))]


def _exposure_binds(plan) -> bool:
    return float(plan.exposure) >= EXPOSURE_LIMIT_VALUE * (1 - 1e-6)


def _flat(study, sec):
    fr = study.half_car.flat_ride
    own = fr.own["rear_ride_hz"] / fr.own["front_ride_hz"]
    line = fr.summary[fr.summary["design"] == "best at the own mean ride frequency"]
    best = {r.objective: r.ratio_rear_to_front for r in line.itertuples()}
    sec["finding"] = (f"The car's rear / front ride-frequency ratio is {own:.2f} (Olley: "
                      "1.1-1.3); at its own mean ride frequency pitch is least at "
                      f"{best.get('pitch_accel_rms', float('nan')):.2f} and the seat's "
                      f"vibration at {best.get('seat_value', float('nan')):.2f}.")


_BY_KEY = {"modes": _modes, "psd": _psd, "optimal_damping": _optimal, "pareto": _pareto,
           "speed": _speed, "plans": _plans, "codesign": _codesign, "band": _band,
           "half_transfer": _half_tf, "half_plan": _half_plan, "half_flat": _flat}


def add_findings(study, secs: list[dict]) -> list[dict]:
    """``secs`` with an ``id``, a ``finding`` and (where a section has them) ``numbers``."""
    for sec in secs:
        key = sec["key"]
        sec.setdefault("id", key.replace("_", "-"))
        if key.startswith("transfer_"):
            output = key[len("transfer_"):]
            _transfer(study, sec, output, {"sprung_accel": "body acceleration",
                                           "travel": "suspension travel",
                                           "tyre_force": "dynamic tyre force"}[output])
        elif key.startswith("damping_"):
            output = key[len("damping_"):]
            _damping(study, sec, output, "comfort_damping_grid" if output == "sprung_accel"
                     else "grip_damping_grid")
        elif key in _BY_KEY:
            _BY_KEY[key](study, sec)
    return secs
