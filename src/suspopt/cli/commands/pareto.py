"""``suspopt pareto``: the comfort/grip Pareto front over spring stiffness x damping."""

from __future__ import annotations

from pathlib import Path

from ...optimise.reference_study import TASK2_STIFFNESS_FACTORS, default_design_box
from ..app import (
    CliError,
    add_common_arguments,
    load_vehicle,
    vehicle_full_car,
    vehicle_model,
)
from .damping import add_road_arguments, format_number, parse_range, road_and_speed
from .sweep import parse_weighting
from .trips import add_quiet_argument, progress_of

HELP = ("Pareto front of rms sprung acceleration [m/s^2] against rms dynamic tyre force [N] "
        "over spring stiffness [N/m] x damping [Ns/m] (gradient-traced), its knee, and the "
        "report's mean-optimal designs against it; --out FILE.csv|FILE.parquet; with --model "
        "half-car (or a vehicle file with pitch_inertia / [vehicle.seat]) the half car's "
        "fields and outputs (default the --axle's body acceleration against its tyre force "
        "over its spring and damper); with --model full-car the full car's (anti-roll bars, "
        "seat x/y/z, four wheels; default seat_accel_z, or heave_accel without a seat, "
        "against the --axle's left tyre force)")
EXAMPLE = ("suspopt pareto --bounds spring_stiffness=15400:61600 --bounds damping=1000:9000 "
           "--out front.csv")


def add_arguments(p):
    add_common_arguments(p)
    p.add_argument("--out", metavar="FILE.csv|FILE.parquet",
                   help="write the front's points (one row per point, SI units) atomically")
    p.add_argument("--bounds", action="append", default=None, metavar="FIELD=LO:HI",
                   help="design box, repeatable: spring_stiffness [N/m], damping [Ns/m] (or "
                        "another QuarterCar field, SI); default spring_stiffness=0.5x:2x the "
                        "axle's nominal and damping=1000:9000; half car: its fields, e.g. "
                        "front_spring_stiffness=20000:40000, rear_damping=1000:5000 (default "
                        "the --axle's spring and damper, the same ranges)")
    p.add_argument("--n-points", type=int, default=41, metavar="N",
                   help="points on the front (default 41)")
    p.add_argument("--objectives", default=None, metavar="A,B",
                   help="two outputs to minimise (rms): sprung_accel [m/s^2], tyre_force [N], "
                        "travel [m], ... (default sprung_accel,tyre_force); half car: e.g. "
                        "seat_accel_z,front_tyre_force (default AXLE_body_accel,AXLE_tyre_force)")
    p.add_argument("--constraint", action="append", default=None, metavar="OUTPUT_rms=LIMIT",
                   help="upper limit on another output's rms, repeatable, e.g. "
                        "travel_rms=0.02 [m]")
    add_quiet_argument(p)
    add_road_arguments(p)


def _parse_bounds(items, default):
    bounds = default
    if items:
        bounds = {}
        for item in items:
            field, sep, rng = item.partition("=")
            if not sep:
                raise CliError(f"--bounds {item!r}: give FIELD=LO:HI")
            if field.strip() in bounds:
                raise CliError(f"--bounds: {field.strip()!r} given twice")
            bounds[field.strip()] = parse_range(rng, f"--bounds {field.strip()}")
    return bounds


def _parse_constraints(items):
    cons, given = {}, {}
    for item in items or ():
        name, sep, val = item.partition("=")
        try:
            limit = float(val)
        except ValueError:
            raise CliError(f"--constraint {item!r}: give OUTPUT_rms=LIMIT (a number)") from None
        if not sep:
            raise CliError(f"--constraint {item!r}: give OUTPUT_rms=LIMIT")
        key = name.strip()
        output = key.removesuffix("_rms")
        if output in given:
            raise CliError(f"--constraint: {output}_rms given twice ({given[output]!r} and "
                           f"{item!r}); give one limit per output")
        given[output] = item
        cons[key] = limit
    return cons


def _model(args):
    """(model, bounds default, objectives default, kind) from the vehicle and ``--model``;
    kind None for the quarter-car corner, else "half-car" or "full-car"."""
    car = load_vehicle(args)
    kind = vehicle_model(args, car)
    if kind in ("half-car", "full-car"):
        from ...optimise.reference_study import study_box

        axle = (f"{args.axle}_spring_stiffness", f"{args.axle}_damping")
        if kind == "half-car":
            return (car.half_car(), study_box(car.half_car(), axle),
                    f"{args.axle}_body_accel,{args.axle}_tyre_force", kind)
        fc = vehicle_full_car(args, car)
        body = "seat_accel_z" if "seat_accel_z" in fc.output_names else "heave_accel"
        return (fc, study_box(fc, axle),
                f"{body},{args.axle}_left_tyre_force", kind)
    qc = car.corner(args.axle)
    return (qc, default_design_box(float(qc.spring_stiffness)), "sprung_accel,tyre_force",
            None)


def _report_designs(qc, road, speed):
    """The report's mean-optimal designs (its Table 2 method: 100 Ns/m grid, Riemann rule)."""
    from ...optimise.damping import damping_table
    from ...spectra.kernel import FrequencyGrid

    nominal = float(qc.spring_stiffness)
    stiff = [f * nominal for f in TASK2_STIFFNESS_FACTORS]
    table = damping_table(qc, road, speed, stiff, step=100.0,
                          grid=FrequencyGrid.uniform(0.1, 50.0, 0.01))
    return table[["spring_stiffness", "mean_damping"]].rename(
        columns={"mean_damping": "damping"})


def run(args):
    from ...io.tables import TABLE_FORMATS, write_table
    from ...optimise.pareto import check_front_points, pareto_front

    check_front_points(args.n_points, "--n-points")  # a work limit, before any work
    out = Path(args.out) if args.out else None
    if out is not None and out.suffix.lower() not in TABLE_FORMATS:
        raise CliError(f"--out {args.out!r}: the file name must end in "
                       f"{' or '.join(TABLE_FORMATS)}")
    model, default_box, default_objectives, kind = _model(args)
    half = kind is not None
    road, speed = road_and_speed(args)
    bounds = _parse_bounds(args.bounds, default_box)
    objectives = tuple(s.strip() for s in (args.objectives or default_objectives).split(","))
    constraints = _parse_constraints(args.constraint)
    weighting = parse_weighting(args.weighting)
    if isinstance(weighting, dict) and not half:
        raise CliError(f"--weighting = {args.weighting!r}: OUTPUT=NAME is for the half car; "
                       "give one name (it weights sprung_accel)")
    front = pareto_front(model, road, speed, bounds=bounds, objectives=objectives,
                         constraints=constraints, n_points=args.n_points,
                         weighting=weighting, progress=progress_of(args))
    cmp = None
    if not half and set(front.bounds) == {"spring_stiffness", "damping"}:
        cmp = front.compare(_report_designs(model, road, speed))
    if out is not None:
        write_table(front.to_frame(), out)
    knee = front.knee()
    units = front.points.attrs["units"]
    data = {"model": kind or "quarter-car",
            "objectives": list(front.objectives),
            "weighting": None if front.weighting is None else (
                front.weighting if isinstance(front.weighting, str) else dict(front.weighting)),
            "bounds": front.bounds,
            "constraints": {f"{k}_rms": v for k, v in front.constraints.items()},
            "axle": args.axle, "speed_kmh": args.speed_kmh,
            "road": {"severity": args.severity, "waviness": args.waviness},
            "success": front.success, "message": front.message,
            "model_evaluations": front.nfev, "gradient_evaluations": front.njev,
            "spacing_max_over_min": front.spacing,
            "knee": knee.to_dict(), "knee_index": int(knee.name),
            "knee_definition": "front point farthest from the line through the two ends, "
                               "objectives normalised to the ends",
            "points": front.points.to_dict(orient="records"),
            "report_mean_optimal": None if cmp is None else cmp.to_dict(orient="records"),
            "out": str(out) if out is not None else None,
            "units": {c: units[c] for c in front.points.columns if c in units} if half else
                     {"spring_stiffness": "N/m", "damping": "Ns/m",
                      "sprung_accel_rms": "m/s^2", "tyre_force_rms": "N",
                      "travel_rms": "m"}}
    return data, _text(args, front, knee, cmp, out, kind)


def _width(name: str, least: int) -> int:
    """A column's width: ``least``, or the name's length and one space."""
    return max(least, len(name) + 1)


def _text(args, front, knee, cmp, out, kind=None) -> str:
    """The human-readable front: the points, the knee, the report's designs against it
    (``kind`` "half-car" or "full-car", None for the corner); the travel columns shown are
    the model's (every ``*travel_rms`` that is not an objective)."""
    o1, o2 = front.objective_columns
    shown = [c for c in front.points.columns
             if c.endswith("travel_rms") and c not in (o1, o2)]
    where = kind.replace("-", " ") if kind else f"{args.axle} corner"
    lines = [f"Pareto front: {o1} vs {o2}; {front.message}",
             f"{where}, road Phi={args.severity:g} w={args.waviness:g}, "
             f"{args.speed_kmh:g} km/h; bounds "
             + ", ".join(f"{f} {lo:g}..{hi:g}" for f, (lo, hi) in front.bounds.items())
             + ("; constraints " + ", ".join(f"{k}_rms <= {v:g}"
                                            for k, v in front.constraints.items())
                if front.constraints else ""),
             f"{'#':>3}" + "".join(f"{f:>{_width(f, 18)}}" for f in front.bounds)
             + f"{o1:>{_width(o1, 18)}}{o2:>{_width(o2, 16)}}"
             + "".join(f"{c:>{_width(c, 12)}}" for c in shown)]
    for i, row in front.points.iterrows():
        mark = "  <- knee" if i == knee.name else ""
        lines.append(f"{i:>3}" + "".join(format_number(row[f], 1, _width(f, 18))
                                         for f in front.bounds)
                     + f"{row[o1]:>{_width(o1, 18)}.5g}{row[o2]:>{_width(o2, 16)}.5g}"
                     + "".join(f"{row[c]:>{_width(c, 12)}.5g}" for c in shown) + mark)
    if cmp is not None:
        lines.append("The report's mean-optimal designs (its Table 2 method: mean of the two "
                     "optima on a 100 Ns/m grid) on this road, against the front:")
        for _, r in cmp.iterrows():
            a, b = front.objectives
            state = (f"dominated: the front has {r[f'{a}_gain_at_equal_{b}_pct']:.1f}% lower "
                     f"{o1} at no worse {o2}, {r[f'{b}_gain_at_equal_{a}_pct']:.1f}% lower {o2} "
                     f"at no worse {o1}" if r["dominated"] else "on the front")
            lines.append(f"  c_s {format_number(r['spring_stiffness'], 0, 7)} N/m, d_s "
                         f"{format_number(r['damping'], 0, 6)} Ns/m: {o1} {r[o1]:.4g}, {o2} "
                         f"{r[o2]:.4g} -> {state}")
    if out is not None:
        lines.append(f"wrote {out}")
    return "\n".join(lines)
