"""``suspopt sweep``: the full Cartesian product of design axes x roads x speeds to a file."""

from __future__ import annotations

import argparse

from ..app import (
    CliError,
    add_common_arguments,
    check_output_folder,
    load_route,
    load_vehicle,
    parse_numbers,
    parse_positive,
    vehicle_full_car,
    vehicle_model,
)

HELP = ("rms sprung-mass acceleration [m/s^2], tyre force [N] and suspension travel [m] over "
        "every combination of design values, roads and speeds, written to a Parquet or CSV "
        "file; with --model half-car (or a vehicle file with pitch_inertia / [vehicle.seat]) "
        "the half car's fields as axes and its outputs (body, tyre, travel per axle, seat); "
        "with --model full-car also the anti-roll bars, the seat's lateral position, the "
        "axle positions and the track widths (--front-track 1.4,1.6) as axes and the full "
        "car's outputs (roll, four wheels, seat x/y/z)")
EXAMPLE = "suspopt sweep --damping 1000:9000:81 --speed-kmh 60,80,100 --out grid.parquet"

#: QuarterCar field -> (option, unit)
_AXES = {
    "sprung_mass": ("--sprung-mass", "kg"),
    "unsprung_mass": ("--unsprung-mass", "kg"),
    "spring_stiffness": ("--spring-stiffness", "N/m"),
    "damping": ("--damping", "Ns/m"),
    "tyre_stiffness": ("--tyre-stiffness", "N/m"),
    "tyre_damping": ("--tyre-damping", "Ns/m"),
}
#: HalfCar field -> (option, unit) of the half car's own axes (``--sprung-mass`` is the
#: whole body's sprung mass for the half car).
_HALF_AXES = {
    "pitch_inertia": ("--pitch-inertia", "kg m^2"),
    "cog_to_front_axle": ("--cog-to-front-axle", "m"),
    "cog_to_rear_axle": ("--cog-to-rear-axle", "m"),
    **{f"{axle}_{name}": (f"--{axle}-{name.replace('_', '-')}", unit)
       for axle in ("front", "rear")
       for name, unit in (("unsprung_mass", "kg"), ("spring_stiffness", "N/m"),
                          ("damping", "Ns/m"), ("tyre_stiffness", "N/m"),
                          ("tyre_damping", "Ns/m"))},
    "seat_mass": ("--seat-mass", "kg"),
    "seat_stiffness": ("--seat-stiffness", "N/m"),
    "seat_damping": ("--seat-damping", "Ns/m"),
    "seat_position": ("--seat-position", "m"),
    "seat_height": ("--seat-height", "m"),
}
#: FullCar field -> (option, unit) of the full car's own axes (with the half car's above,
#: the axle positions included; the track widths are the common ``--front-track`` /
#: ``--rear-track``, which take several values here: :func:`_track_axes`).
_FULL_AXES = {
    "front_anti_roll_stiffness": ("--front-anti-roll-stiffness", "N m/rad"),
    "rear_anti_roll_stiffness": ("--rear-anti-roll-stiffness", "N m/rad"),
    "seat_lateral_position": ("--seat-lateral-position", "m"),
}
_TASK2 = (10e-6, 2.5)
_QUARTER_OUTPUTS = "sprung_accel,tyre_force,travel"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_common_arguments(p, route=True, track_values=True)
    p.add_argument("--axle", choices=("front", "rear"), default="front",
                   help="corner of the vehicle whose other parameters are used (default front)")
    for field, (opt, unit) in _AXES.items():
        p.add_argument(opt, metavar="VALUES", dest=f"axis_{field}",
                       help=f"{field.replace('_', ' ')} values [{unit}]: a,b,c or the inclusive "
                            f"range A:B:N (N values); default: the vehicle's own value"
                            + (" (half car: the whole body's)" if field == "sprung_mass"
                               else " (quarter car only)"))
    for field, (opt, unit) in _HALF_AXES.items():
        p.add_argument(opt, metavar="VALUES", dest=f"axis_{field}",
                       help=f"half and full car: {field.replace('_', ' ')} values [{unit}], "
                            "a,b,c or A:B:N")
    for field, (opt, unit) in _FULL_AXES.items():
        p.add_argument(opt, metavar="VALUES", dest=f"axis_{field}",
                       help=f"full car only: {field.replace('_', ' ')} values [{unit}], a,b,c "
                            "or A:B:N")
    p.add_argument("--speed-kmh", metavar="VALUES", default="80",
                   help="vehicle speeds [km/h]: a,b,c or A:B:N (default 80)")
    p.add_argument("--road", metavar="NAMES", default="rough",
                   help="comma-separated roads: a segment name of the route (reference: smooth "
                        "1e-6/w3, rough 10e-6/w2.5, very_rough 100e-6/w2), task2 (severity "
                        "10e-6 m^2/(rad/m) at 1 rad/m, waviness 2.5) or an ISO 8608 class "
                        "A..H (default rough)")
    p.add_argument("--output", metavar="NAMES", default=None,
                   help="comma-separated outputs: sprung_accel [m/s^2], tyre_force [N], travel "
                        "[m], sprung_disp [m], unsprung_disp [m] (default the first three); "
                        "half car: heave_accel, pitch_accel [rad/s^2], front_/rear_body_accel, "
                        "front_/rear_tyre_force, front_/rear_travel, seat_accel_z, seat_accel_x "
                        "(default the body, tyre and travel of both axles, and the seat's)")
    p.add_argument("--weighting", metavar="NAME", default=None,
                   help="ISO 2631-1 weighting (e.g. Wk) for an extra weighted sprung-mass "
                        "acceleration column [m/s^2] (default none); half car: one name for "
                        "every m/s^2 output or OUTPUT=NAME,... (e.g. "
                        "seat_accel_z=Wk,seat_accel_x=Wd)")
    p.add_argument("--grid", choices=("default", "report"), default="default",
                   help="quadrature over 0.1-50 Hz: default (256-node Gauss-Legendre) or report "
                        "(the report's 0.01 Hz Riemann sum, 4991 nodes)")
    p.add_argument("--chunk-size", metavar="N", type=int, default=None,
                   help="designs evaluated per chunk [-] (default automatic; a chunk over "
                        "2 GiB of working memory is refused)")
    p.add_argument("--out", metavar="FILE", required=True,
                   help="output file, .parquet or .csv (written atomically; one row per "
                        "combination, speeds in m/s and, as typed, km/h); with --scheduler "
                        "a folder: a partitioned Parquet dataset, one file per block (a new "
                        "or empty folder, or one suspopt wrote: an existing one is replaced "
                        "only if its .suspopt marker lists all it holds)")
    p.add_argument("--scheduler", metavar="WHERE", default=None,
                   help="run the blocks on dask.distributed: local:N (N local worker "
                        "processes) or a scheduler address tcp://host:8786 (needs "
                        'pip install "suspopt[dask]"; default: this process)')


def out_kind(args) -> str:
    """``--out`` is a file, or with ``--scheduler`` the folder of a Parquet dataset."""
    return "folder" if args.scheduler is not None else "file"


def _roads(text: str, route) -> dict:
    from ...roads.psd import ISO8608_CLASSES, PowerLawRoad, iso8608_road

    segments = {s.name: s.road for s in route.segments}
    names = [n.strip() for n in str(text).split(",")]
    if not all(names):
        raise CliError(f"--road = {text!r}: give comma-separated road names")
    roads = {}
    for n in names:
        iso = n not in segments and len(n) == 1 and n.upper() in ISO8608_CLASSES
        if n in roads or (iso and n.upper() in {r.upper() for r in roads if r not in segments}):
            raise CliError(f"--road = {text!r} names {n!r} twice; give each road once")
        if n in segments:
            roads[n] = segments[n]
        elif n == "task2":
            roads[n] = PowerLawRoad(*_TASK2)
        elif n.upper() in ISO8608_CLASSES and len(n) == 1:
            roads[n] = iso8608_road(n)
        else:
            raise CliError(f"--road = {n!r} is not known; allowed: {', '.join(segments)}, "
                           f"task2, or an ISO 8608 class {'/'.join(ISO8608_CLASSES)}")
    return roads


def _progress(args):
    """A tqdm bar on a terminal (the same bar over a cluster's blocks), none with --json."""
    if args.json:
        return False
    return "bar" if args.scheduler is not None else True


def parse_weighting(text):
    """``--weighting``: None, one name, or ``OUTPUT=NAME,...`` as a mapping (half car)."""
    if text is None or "=" not in text:
        return text
    mapping = {}
    for item in str(text).split(","):
        out, sep, name = (part.strip() for part in item.partition("="))
        if not sep or not out or not name:
            raise CliError(f"--weighting = {text!r}: give one name (e.g. Wk) or "
                           "OUTPUT=NAME,... (e.g. seat_accel_z=Wk,seat_accel_x=Wd)")
        if out in mapping:
            raise CliError(f"--weighting: {out!r} given twice")
        mapping[out] = name
    return mapping


def _axes(args, half: bool, full: bool = False) -> dict:
    """The axes given: each option's values, refusing another model's options."""
    import numpy as np

    axes = {}
    for field, (opt, _unit) in {**_AXES, **_HALF_AXES, **_FULL_AXES}.items():
        text = getattr(args, f"axis_{field}")
        if text is None:
            continue
        if half and field in _AXES and field != "sprung_mass":
            per_axle = " / ".join(f"--{a}-{field.replace('_', '-')}" for a in ("front", "rear"))
            raise CliError(f"{opt} is a quarter-car axis; the half car has one per axle: "
                           f"give {per_axle}")
        if not half and field in _HALF_AXES:
            raise CliError(f"{opt} is a half-car axis: give --model half-car (or a vehicle "
                           "file with pitch_inertia or a [vehicle.seat] table)")
        if not full and field in _FULL_AXES:
            raise CliError(f"{opt} is a full-car axis: give --model full-car (or a vehicle "
                           "file with roll_inertia and track widths)")
        axes[field] = np.array(parse_numbers(text, opt))
    return axes


def _track_axes(args) -> dict:
    """``--front-track`` / ``--rear-track`` as given: the car's value is the first, several
    values are a sweep axis (one value stays the car's data, no column)."""
    import numpy as np

    from ..app import FULL_CAR_KEYS

    axes = {}
    for key in ("front_track", "rear_track"):
        text = getattr(args, key, None)
        if text is None:
            continue
        values = parse_numbers(text, FULL_CAR_KEYS[key][0])
        setattr(args, key, values[0])
        if len(values) > 1:
            axes[key] = np.array(values)
    return axes


def run(args):
    import numpy as np

    from ...spectra.grid import FrequencyGrid
    from ...spectra.kernel import MAX_SPEED
    from ...sweeps.blocks import DEFAULT_OUTPUTS
    from ...sweeps.grid import sweep
    from ...units import KMH

    if args.scheduler is not None:  # a dataset folder: refused before anything is read
        check_output_folder(args.out)
    tracks = _track_axes(args)
    car = load_vehicle(args)
    route = load_route(args)
    kind = vehicle_model(args, car)
    half = kind in ("half-car", "full-car")   # the full car has the half car's field axes
    model = (vehicle_full_car(args, car) if kind == "full-car"
             else car.half_car() if half else car.corner(args.axle))
    axes = {**_axes(args, half, kind == "full-car"), **tracks}
    speeds_kmh = parse_positive(args.speed_kmh, "--speed-kmh")
    if max(speeds_kmh) > MAX_SPEED / KMH:
        raise CliError(f"--speed-kmh = {max(speeds_kmh):g} is not allowed; it must be <= "
                       f"{MAX_SPEED / KMH:g} km/h")
    roads = _roads(args.road, route)
    text = args.output if args.output is not None or half else _QUARTER_OUTPUTS
    outputs = DEFAULT_OUTPUTS if text is None else tuple(o.strip() for o in text.split(","))
    if args.grid == "report":
        grid = FrequencyGrid.uniform()
    else:  # the half car's default rule follows the delay (grid=None)
        grid = None if half else FrequencyGrid.default()
    if args.chunk_size is not None and args.chunk_size < 1:
        raise CliError(f"--chunk-size = {args.chunk_size} must be >= 1")
    weighting = parse_weighting(args.weighting)
    if isinstance(weighting, dict) and not half:
        raise CliError(f"--weighting = {args.weighting!r}: OUTPUT=NAME is for the half car; "
                       "give one name (it weights sprung_accel)")
    summary = sweep(model, road=roads, speed=np.array(speeds_kmh) / 3.6, output=outputs,
                    weighting=weighting, grid=grid, out=args.out,
                    progress=_progress(args), chunk_size=args.chunk_size,
                    speed_kmh=np.array(speeds_kmh), scheduler=args.scheduler, **axes)
    data = summary.to_dict()
    data.update(model=kind if half else "quarter-car",
                axle=None if half else args.axle, speeds_kmh=speeds_kmh, roads=list(roads),
                axes={k: {"count": int(v.size), "min": float(v.min()), "max": float(v.max())}
                      for k, v in axes.items()})
    where = f"the dataset {summary.path}/" if args.scheduler is not None else summary.path
    lines = [f"wrote {summary.rows} rows to {where} ({summary.chunks} chunk"
             f"{'s' if summary.chunks != 1 else ''}; grid: {summary.grid})",
             f"columns: {', '.join(summary.columns)}  (speed in m/s, speed_kmh in km/h)",
             "lowest per metric:"]
    for col, best in summary.minimum.items():
        if best["value"] is None:
            lines.append(f"  {col:<22} no finite value")
            continue
        where = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                          for k, v in best.items() if k != "value")
        lines.append(f"  {col:<22} {best['value']:.6g}  at {where}")
    return data, "\n".join(lines)
