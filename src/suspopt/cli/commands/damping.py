"""``suspopt damping``: optimal damping per spring stiffness (the report's Table 2)."""

from __future__ import annotations

import numpy as np

from ...optimise.reference_study import (
    TASK2_DAMPING_BOUNDS,
    TASK2_SEVERITY,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    TASK2_WAVINESS,
)
from ..app import (
    CliError,
    add_common_arguments,
    load_vehicle,
    parse_positive,
    vehicle_full_car,
)

HELP = ("optimal damping per spring stiffness, the report's Table 2: comfort (rms sprung "
        "acceleration [m/s^2]), grip (rms dynamic tyre force [N]) and mean optimum [Ns/m]; "
        "exact continuous optima by default, --method report for the report's 100 Ns/m grid")
EXAMPLE = "suspopt damping --speed-kmh 80 --method report"


def format_number(value: float, decimals: int, width: int = 0) -> str:
    """A table cell: ``decimals`` fixed decimals where that keeps three significant digits
    (and the value is below 1e9), else four significant digits (``1e-06``, not ``0``)."""
    v = float(value)
    fixed = v == 0 or (10.0 ** (2 - decimals) <= abs(v) < 1e9)
    return f"{v:>{width}.{decimals}f}" if fixed else f"{v:>{width}.4g}"


def add_road_arguments(p) -> None:
    """--speed-kmh, --axle, --severity, --waviness, --weighting (shared with ``pareto``)."""
    p.add_argument("--speed-kmh", type=float, default=TASK2_SPEED_KMH, metavar="V",
                   help=f"vehicle speed [km/h] (default {TASK2_SPEED_KMH:g}, the report's "
                        "Task 2)")
    p.add_argument("--axle", choices=("front", "rear"), default="front",
                   help="which corner of the car (default front)")
    p.add_argument("--severity", type=float, default=TASK2_SEVERITY, metavar="PHI",
                   help="road severity Phi [m^2/(rad/m) at 1 rad/m] of G(omega) = "
                        f"v^(w-1) Phi omega^-w (default {TASK2_SEVERITY:g}, Task 2 road)")
    p.add_argument("--waviness", type=float, default=TASK2_WAVINESS, metavar="W",
                   help=f"road waviness w [-] (default {TASK2_WAVINESS:g})")
    p.add_argument("--weighting", default=None, metavar="NAME",
                   help="ISO 2631-1 weighting of the sprung acceleration, e.g. Wk "
                        "(default none, as the report's Table 2)")


def road_and_speed(args):
    """(PowerLawRoad, speed [m/s]) from the road options; bad values -> SuspoptError."""
    from ...errors import check_positive
    from ...roads.psd import PowerLawRoad
    from ...units import kmh_to_ms

    check_positive("--speed-kmh", args.speed_kmh, " [km/h]")
    road = PowerLawRoad(severity=args.severity, waviness=args.waviness)
    return road, kmh_to_ms(args.speed_kmh)


def parse_range(text: str, name: str) -> tuple[float, float]:
    """Parse ``LO:HI`` (two numbers, 0 < LO < HI)."""
    parts = str(text).split(":")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise CliError(f"{name} = {text!r}: give LO:HI (two numbers)") from None
    if not (lo > 0 and hi > lo and hi < float("inf")):
        raise CliError(f"{name} = {text!r}: need 0 < LO < HI (finite)")
    return lo, hi


def add_arguments(p):
    add_common_arguments(p)
    p.add_argument("--spring-stiffness", metavar="LIST|A:B:N",
                   help="spring stiffnesses c_s [N/m] (default the report's 0.5, 0.75, 1, "
                        "1.25, 1.5, 2 x the axle's nominal stiffness)")
    p.add_argument("--method", choices=("continuous", "report"), default="continuous",
                   help="continuous: exact optimum by a gradient (Newton) solver (default); "
                        "report: argmin on the report's damping grid LO:STEP:HI")
    p.add_argument("--step", type=float, default=100.0, metavar="NS_PER_M",
                   help="damping grid step for --method report [Ns/m] (default 100)")
    default_range = ":".join(f"{b:g}" for b in TASK2_DAMPING_BOUNDS)
    p.add_argument("--damping-range", default=default_range, metavar="LO:HI",
                   help=f"damping bounds [Ns/m] (default {default_range}, the report's)")
    p.add_argument("--quadrature", choices=("default", "report"), default=None,
                   help="frequency rule: the package's accurate Gauss-Legendre rule or the "
                        "report's 0.1:0.01:50 Hz Riemann sum (default: report with --method "
                        "report, else default)")
    add_road_arguments(p)


def run(args):
    from ...spectra.kernel import FrequencyGrid, check_weighting
    from ..app import vehicle_model

    car = load_vehicle(args)
    if vehicle_model(args, car) == "full-car":
        return run_model(args, vehicle_full_car(args, car))
    qc = car.corner(args.axle)
    road, speed = road_and_speed(args)
    check_weighting(args.weighting)
    lo, hi = parse_range(args.damping_range, "--damping-range")
    nominal = float(qc.spring_stiffness)
    if args.spring_stiffness:
        stiff = parse_positive(args.spring_stiffness, "--spring-stiffness")
    else:
        stiff = [f * nominal for f in TASK2_STIFFNESS_FACTORS]
    quad = args.quadrature or ("report" if args.method == "report" else "default")
    grid = FrequencyGrid.uniform(0.1, 50.0, 0.01) if quad == "report" else FrequencyGrid.default()
    step = args.step if args.method == "report" else None
    from ...optimise.damping import damping_table  # after the options' checks (pandas)

    table = damping_table(qc, road, speed, stiff, bounds=(lo, hi), step=step, grid=grid,
                          weighting=args.weighting)
    rows = table.to_dict(orient="records")
    method = (f"argmin on damping grid {lo:g}:{args.step:g}:{hi:g} Ns/m" if step else
              "exact continuous optimum (safeguarded Newton on d rms^2/d d_s = 0, JAX "
              "derivatives)")
    data = {"method": method, "grid": args.method, "quadrature": grid.name,
            "axle": args.axle, "speed_kmh": args.speed_kmh,
            "road": {"severity": args.severity, "waviness": args.waviness},
            "weighting": args.weighting, "damping_bounds": [lo, hi],
            "units": {"spring_stiffness": "N/m", "damping": "Ns/m",
                      "sprung_accel_rms": "m/s^2", "tyre_force_rms": "N", "travel_rms": "m"},
            "rows": rows}
    dec = 0 if step else 1
    cell = format_number
    lines = [f"Optimal damping ({method})",
             f"{args.axle} corner, road Phi={args.severity:g} w={args.waviness:g}, "
             f"{args.speed_kmh:g} km/h, {grid.name}",
             f"{'c_s N/m':>9}{'comfort':>10}{'grip':>10}{'mean':>10}  {'acc@comf':>9}"
             f"{'F@grip':>9}{'acc@mean':>9}{'F@mean':>9}{'trav@mean':>10}",
             f"{'':>9}{'Ns/m':>10}{'Ns/m':>10}{'Ns/m':>10}  {'m/s^2':>9}{'N':>9}{'m/s^2':>9}"
             f"{'N':>9}{'m':>10}"]
    for r in rows:
        flag = ""
        if r["comfort_at_bound"] or r["grip_at_bound"]:
            flag = "  (optimum on a damping bound)"
        lines.append(cell(r["spring_stiffness"], 0, 9) + cell(r["comfort_damping"], dec, 10)
                     + cell(r["grip_damping"], dec, 10) + cell(r["mean_damping"], dec, 10)
                     + "  " + cell(r["sprung_accel_rms_at_comfort"], 4, 9)
                     + cell(r["tyre_force_rms_at_grip"], 1, 9)
                     + cell(r["sprung_accel_rms_at_mean"], 4, 9)
                     + cell(r["tyre_force_rms_at_mean"], 1, 9)
                     + cell(r["travel_rms_at_mean"], 5, 10) + flag)
    return data, "\n".join(lines)


def run_model(args, model):
    """The full car's table: per spring stiffness of the ``--axle``, the damping of that
    axle that minimises the seat's vertical rms (the body's heave without a seat; comfort)
    and that minimises the axle's left tyre force rms (grip), each by
    :func:`~suspopt.optimise.damping.optimal_damping` on the model's default rule, and
    their mean; the report's grid method is the quarter car's (refused here)."""
    from ...optimise.damping import optimal_damping

    if args.method == "report" or args.quadrature == "report":
        raise CliError("--method report / --quadrature report: the report's Table 2 method "
                       "is the quarter car's; the full car has the continuous optimum only")
    road, speed = road_and_speed(args)
    lo, hi = parse_range(args.damping_range, "--damping-range")
    spring, field = f"{args.axle}_spring_stiffness", f"{args.axle}_damping"
    nominal = float(getattr(model, spring))
    stiff = (parse_positive(args.spring_stiffness, "--spring-stiffness")
             if args.spring_stiffness else [f * nominal for f in TASK2_STIFFNESS_FACTORS])
    comfort = "seat_accel_z" if "seat_accel_z" in model.output_names else "heave_accel"
    grip = f"{args.axle}_left_tyre_force"
    batch = model.replace(**{spring: np.asarray(stiff, dtype=np.float64)})
    found = {o: optimal_damping(batch, road, speed, objective=o, bounds=(lo, hi),
                                weighting=args.weighting if o == comfort else None,
                                field=field) for o in (comfort, grip)}
    rows = [{"spring_stiffness": float(k), "comfort_damping": float(found[comfort].x[i]),
             "grip_damping": float(found[grip].x[i]),
             "mean_damping": 0.5 * float(found[comfort].x[i] + found[grip].x[i]),
             f"{comfort}_rms_at_comfort": float(found[comfort].fun[i]),
             f"{grip}_rms_at_grip": float(found[grip].fun[i]),
             "comfort_at_bound": int(found[comfort].at_bound[i]),
             "grip_at_bound": int(found[grip].at_bound[i])} for i, k in enumerate(stiff)]
    ok = all(r.success for r in found.values())
    message = "; ".join(f"{o}: {r.message}" for o, r in found.items())
    data = {"model": "full-car", "field": field, "spring_field": spring,
            "objectives": {"comfort": comfort, "grip": grip}, "weighting": args.weighting,
            "speed_kmh": args.speed_kmh,
            "road": {"severity": args.severity, "waviness": args.waviness},
            "damping_bounds": [lo, hi], "success": ok, "message": message,
            "units": {"spring_stiffness": "N/m", "damping": "Ns/m",
                      f"{comfort}_rms_at_comfort": "m/s^2", f"{grip}_rms_at_grip": "N"},
            "rows": rows}
    lines = [f"Optimal {field} (full car; exact continuous optimum per {spring}; "
             f"{'converged' if ok else 'NOT CONVERGED: ' + message})",
             f"road Phi={args.severity:g} w={args.waviness:g}, {args.speed_kmh:g} km/h; "
             f"comfort: {comfort}" + (f" ({args.weighting})" if args.weighting else "")
             + f", grip: {grip}",
             f"{'c_s N/m':>9}{'comfort':>10}{'grip':>10}{'mean':>10}  {'acc@comf':>9}"
             f"{'F@grip':>9}",
             f"{'':>9}{'Ns/m':>10}{'Ns/m':>10}{'Ns/m':>10}  {'m/s^2':>9}{'N':>9}"]
    for r in rows:
        flag = ("  (optimum on a damping bound)"
                if r["comfort_at_bound"] or r["grip_at_bound"] else "")
        lines.append(format_number(r["spring_stiffness"], 0, 9)
                     + "".join(format_number(r[k], 1, 10) for k in
                               ("comfort_damping", "grip_damping", "mean_damping"))
                     + "  " + format_number(r[f"{comfort}_rms_at_comfort"], 4, 9)
                     + format_number(r[f"{grip}_rms_at_grip"], 1, 9) + flag)
    return data, "\n".join(lines)

