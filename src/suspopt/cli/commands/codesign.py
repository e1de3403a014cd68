"""``suspopt codesign``: spring, damper and speed plan that together maximise trips per day."""

from __future__ import annotations

from ...units import QUARTER_CAR_UNITS
from ..app import CliError, add_common_arguments, load_route, load_vehicle, parse_numbers
from .trips import add_limit_arguments, add_quiet_argument, limit_kwargs, plan_text, progress_of

HELP = ("spring stiffness [N/m], damping [Ns/m] and speeds [km/h] that together maximise "
        "trips per day under the A(8) limit [m/s^2], an optional eVDV limit [m/s^1.75] and "
        "optional road-holding/travel limits")
#: The label of the inner plan's certificate line (it does not cover the design).
INNER = "certificate of this speed plan for this design (not of the design)"
EXAMPLE = ("suspopt codesign --bounds spring_stiffness=15400:61600 --bounds damping=1000:9000\n"
           "  suspopt codesign --model half-car --travel-rms-limit 0.02\n"
           "  suspopt codesign --model full-car --roll-inertia 550 --front-track 1.5 "
           "--rear-track 1.5 --bounds front_spring_stiffness=15000:60000 "
           "--bounds front_anti_roll_stiffness=0:20000")


def add_arguments(p):
    add_limit_arguments(p)
    p.add_argument("--bounds", action="append", metavar="FIELD=LO:HI", default=None,
                   help="design range of a QuarterCar field in SI units, repeatable, e.g. "
                        "--bounds spring_stiffness=15400:61600 [N/m] --bounds "
                        "damping=1000:9000 [Ns/m] (default: 0.5x-2x nominal stiffness and "
                        "1000-9000 Ns/m; with --model half-car the fields are "
                        "front_spring_stiffness, front_damping, rear_spring_stiffness, "
                        "rear_damping [, seat_stiffness, seat_damping], default 0.5x-2x "
                        "the nominal springs and 1000-9000 Ns/m per axle; --model full-car "
                        "also front_anti_roll_stiffness, rear_anti_roll_stiffness [N m/rad], "
                        "the same default)")
    p.add_argument("--scan-points", type=int, default=None, metavar="N",
                   help="points per design axis of the coarse scan (default 21 for two "
                        "fields; with --model half-car default 3, at most 10,000 designs)")
    add_quiet_argument(p)
    add_common_arguments(p, route=True)


def parse_bounds(items) -> dict | None:
    """``FIELD=LO:HI`` strings -> {field: (lo, hi)}."""
    if not items:
        return None
    out = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"--bounds {item!r}: give FIELD=LO:HI, e.g. damping=1000:9000")
        field, rng = item.split("=", 1)
        field = field.strip()
        parts = rng.split(":")
        if len(parts) != 2:
            raise CliError(f"--bounds {item!r}: the range is LO:HI (two numbers)")
        lo, hi = (parse_numbers(x, f"--bounds {field}")[0] for x in parts)
        if field in out:
            raise CliError(f"--bounds names {field!r} twice")
        out[field] = (lo, hi)
    return out


def design_line(res, bounds=None) -> str:
    """What the result proves, in two lines (its speed plan for the returned design; the
    design itself, searched, never proven global), then the fields at the box's edge."""
    covers = res.certificate["covers"]
    plan_part, _, design_part = covers.partition("; the design is ")
    lines = ["what the certificate covers:",
             "  the inner speed plan (of the returned design): "
             + plan_part.removeprefix("the speed plan of the returned design ").removeprefix("is "),
             f"  the design: {design_part or covers}"]
    if not res.success:
        lines.append(f"NOT CONVERGED: {res.message}")
    edge = edge_text(res, bounds)
    if edge:
        lines.append(edge)
    return "\n".join(lines)


def edge_text(res, bounds=None) -> str | None:
    """'AT THE EDGE of its box: field = value (lower bound), ...' or None."""
    at = res.certificate.get("at_bounds") or []
    if not at:
        return None
    parts = []
    for f in at:
        v = float(res.design[f])
        side = ""
        if bounds and f in bounds:
            lo, hi = bounds[f]
            side = " (lower bound)" if abs(v - lo) <= abs(v - hi) else " (upper bound)"
        parts.append(f"{f} = {v:.6g}{side}")
    return ("AT THE EDGE of its box: " + ", ".join(parts)
            + "; the optimum may lie outside: widen --bounds to search further")


def _run_model(model, kind, route, args):
    """Codesign of a model with exposure axes (the half or the full car): its fields in
    ``--bounds`` (default both axles' springs and dampers), its certified seat plan."""
    from ...models.half_car import default_half_car_box
    from ...trips import codesign

    bounds = parse_bounds(args.bounds) or default_half_car_box(model)
    res = codesign(model, route, bounds=bounds, scan_points=args.scan_points,
                   progress=progress_of(args), **limit_kwargs(args))
    d = res.to_dict()
    text = "\n".join([
        f"Codesign ({kind.replace('-', ' ')}): "
        + ", ".join(f"{k} = {v:.6g}" for k, v in res.design.items()),
        f"trips per day {res.trips_per_day:.4f} (nominal design "
        f"{res.nominal_trips_per_day:.4f})",
        design_line(res, bounds), plan_text(d["plan"], "its speed plan", certificate=INNER)])
    return d, text


def run(args):
    from ...trips import codesign
    from ..app import vehicle_full_car, vehicle_model

    car = load_vehicle(args)
    route = load_route(args)
    kind = vehicle_model(args, car)
    if kind == "half-car":
        return _run_model(car.half_car(), kind, route, args)
    if kind == "full-car":
        return _run_model(vehicle_full_car(args, car), kind, route, args)
    from ...optimise.reference_study import default_design_box

    bounds = parse_bounds(args.bounds)
    box = bounds or default_design_box(float(car.corner(args.axle).spring_stiffness))
    res = codesign(car, route, bounds=bounds, axle=args.axle,
                   scan_points=args.scan_points, progress=progress_of(args),
                   **limit_kwargs(args))
    d = res.to_dict()
    plan = res.plan.to_dict()
    text = "\n".join([f"Codesign ({args.axle} corner): " + ", ".join(
        f"{k} = {v:.6g} {QUARTER_CAR_UNITS[k]}" for k, v in res.design.items()),
        f"trips per day {res.trips_per_day:.4f} (nominal design "
        f"{res.nominal_trips_per_day:.4f})", design_line(res, box),
        plan_text(plan, "its speed plan", certificate=INNER)])
    return d, text
