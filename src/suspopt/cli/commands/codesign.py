"""``suspopt codesign``: spring, damper and speed plan that together maximise trips per day."""

from __future__ import annotations

from ...units import QUARTER_CAR_UNITS
from ..app import CliError, add_common_arguments, load_route, load_vehicle, parse_numbers
from .trips import add_limit_arguments, limit_kwargs, plan_text

HELP = ("spring stiffness [N/m], damping [Ns/m] and speeds [km/h] that together maximise "
        "trips per day under the A(8) limit [m/s^2], an optional eVDV limit [m/s^1.75] and "
        "optional road-holding/travel limits")


def add_arguments(p):
    add_limit_arguments(p)
    p.add_argument("--bounds", action="append", metavar="FIELD=LO:HI", default=None,
                   help="design range of a QuarterCar field in SI units, repeatable, e.g. "
                        "--bounds spring_stiffness=15400:61600 [N/m] --bounds "
                        "damping=1000:9000 [Ns/m] (default: 0.5x-2x nominal stiffness and "
                        "1000-9000 Ns/m; with --model half-car the fields are "
                        "front_spring_stiffness, front_damping, rear_spring_stiffness, "
                        "rear_damping [, seat_stiffness, seat_damping], default 0.5x-2x "
                        "the nominal springs and 1000-9000 Ns/m per axle)")
    p.add_argument("--scan-points", type=int, default=None, metavar="N",
                   help="points per design axis of the coarse scan (default 21 for two "
                        "fields; with --model half-car default 3, at most 10,000 designs)")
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


def design_line(res) -> str:
    """What the result proves, in one line: the design is searched, its plan certified."""
    line = f"what is proven: {res.certificate['covers']}"
    return line if res.success else f"{line}; NOT CONVERGED: {res.message}"


def _run_half_car(car, route, args):
    from ...trips import codesign
    from ...trips.half_car_codesign import default_half_car_box

    hc = car.half_car()
    bounds = parse_bounds(args.bounds) or default_half_car_box(hc)
    res = codesign(hc, route, bounds=bounds, scan_points=args.scan_points,
                   **limit_kwargs(args))
    d = res.to_dict()
    text = "\n".join([
        "Codesign (half car): " + ", ".join(f"{k} = {v:.6g}" for k, v in res.design.items()),
        f"trips per day {res.trips_per_day:.4f} (nominal design "
        f"{res.nominal_trips_per_day:.4f}); binding axis {res.plan.binding_axis}",
        design_line(res), plan_text(d["plan"], "its speed plan")])
    return d, text


def run(args):
    from ...trips import codesign
    from ..app import vehicle_model

    car = load_vehicle(args)
    route = load_route(args)
    if vehicle_model(args, car) == "half-car":
        return _run_half_car(car, route, args)
    res = codesign(car, route, bounds=parse_bounds(args.bounds), axle=args.axle,
                   scan_points=args.scan_points, **limit_kwargs(args))
    d = res.to_dict()
    plan = res.plan.to_dict()
    text = "\n".join([f"Codesign ({args.axle} corner): " + ", ".join(
        f"{k} = {v:.6g} {QUARTER_CAR_UNITS[k]}" for k, v in res.design.items()),
        f"trips per day {res.trips_per_day:.4f} (nominal design "
        f"{res.nominal_trips_per_day:.4f})", design_line(res),
        plan_text(plan, "its speed plan")])
    return d, text
