"""``suspopt trips``: the trip-maximising speed plan (or the evaluation of a given plan)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ...metrics.iso2631 import VDV_LIMIT_VALUE
from ...spectra.grid import DEFAULT_BAND
from ..app import CliError, add_common_arguments, load_route, load_vehicle, parse_positive

HELP = ("speeds per segment [km/h] that maximise trips per day under the ISO 2631-1 daily "
        "exposure A(8) limit [m/s^2], an optional eVDV limit [m/s^1.75] and optional "
        "per-segment limits, with a certificate")
EXAMPLE = ("suspopt trips --exposure-limit 1.15 --vdv-limit 21\n"
           "  suspopt trips --speeds-kmh 110,101,8.9        (evaluate a given plan)\n"
           "  suspopt trips --route segments.geojson --out plan.geojson   (speeds on the map)")

#: A limit met to this fraction binds [-] (an optimum meets its binding limit to rounding).
BINDS = 1e-6


class _Typed(argparse.Action):
    """Store the value and note the option as typed (``--cases`` takes typed flags as the
    defaults of its rows, never a flag's own default)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        namespace.typed_options = {*getattr(namespace, "typed_options", ()), self.dest}


def add_limit_arguments(p):
    """The limit flags shared by ``trips`` and ``codesign``."""
    p.add_argument("--exposure-limit", type=float, default=1.15, metavar="A8", action=_Typed,
                   help="daily exposure limit A(8) [m/s^2] (default 1.15, the EU 2002/44/EC "
                        "exposure limit value; its action value is 0.5)")
    p.add_argument("--vdv-limit", type=float, metavar="VDV", action=_Typed,
                   help="limit on the day's estimated vibration dose value eVDV = (sum "
                        "(1.4 a_w)^4 T)^(1/4) [m/s^1.75] (ISO 2631-1 / BS 6841; EU 2002/44/EC "
                        "VDV limit value 21, action value 9.1; default: no VDV limit)")
    p.add_argument("--segment-rms-limit", type=float, metavar="AW", action=_Typed,
                   help="Wk-weighted rms sprung acceleration limit on every segment [m/s^2] "
                        "(the report's Table 4 uses 1.15)")
    p.add_argument("--tyre-force-ratio-limit", type=float, metavar="R", action=_Typed,
                   help="rms dynamic tyre force / static wheel load (m_s + m_u) g limit on "
                        "every segment [-] (road holding, e.g. 0.3)")
    p.add_argument("--travel-rms-limit", type=float, metavar="X", action=_Typed,
                   help="rms suspension travel limit on every segment [m] (e.g. 0.02)")
    p.add_argument("--axle", choices=("front", "rear"), default="front", action=_Typed,
                   help="corner of the vehicle to study (default front; the half car "
                        "(--model half-car) has both axles and its exposure at the seat)")


def add_quiet_argument(p):
    """``--quiet``, as ``suspopt report`` has it: no progress bar."""
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar on stderr (also off with --json; otherwise a bar "
                        "appears on a terminal once the work has run for over a second)")


def progress_of(args):
    """The ``progress=`` of a planner: off with --quiet or --json, else "auto" (a bar on a
    terminal after one second; suspopt._progress)."""
    return False if (getattr(args, "quiet", False) or args.json) else "auto"


def limit_kwargs(args) -> dict:
    """The limit flags as keyword arguments, validated once by :class:`suspopt.trips.Limits`."""
    from ...trips import Limits

    return Limits(exposure_limit=args.exposure_limit, segment_rms_limit=args.segment_rms_limit,
                  tyre_force_ratio_limit=args.tyre_force_ratio_limit,
                  travel_rms_limit=args.travel_rms_limit, vdv_limit=args.vdv_limit).to_dict()


def _speed(v: float) -> str:
    """A speed [km/h] for the table: two decimals, significant digits below 0.01."""
    return f"{v:>11.2f}" if v == 0 or abs(v) >= 0.01 else f"{v:>11.3g}"


def add_arguments(p):
    add_limit_arguments(p)
    p.add_argument("--whole-trips", action="store_true",
                   help="maximise a whole number of trips (the rest of the driving day is "
                        "idle, unexposed; A(8) still over 8 h) instead of fractional trips")
    p.add_argument("--speeds-kmh", metavar="V1,V2,...",
                   help="evaluate this plan instead of optimising: one speed [km/h] per "
                        "segment in route order, e.g. 110,101,8.9")
    p.add_argument("--cases", metavar="FILE",
                   help="optimise a batch: a .csv or .parquet table of cases, one per row "
                        "(columns: case (an id, text), vehicle, model (quarter-car or "
                        "half-car; default: as the vehicle file), corner, route, "
                        "exposure_limit, vdv_limit, segment_rms_limit, "
                        "tyre_force_ratio_limit, travel_rms_limit, whole_trips, QuarterCar "
                        "fields [SI]; an empty field takes the default, a CSV row must have "
                        "one field per column); --vehicle, --route, --model, --axle, "
                        "--whole-trips and the limit flags, where given, are the defaults of "
                        "the rows that leave that field empty (a row's own value wins; "
                        "--axle for quarter-car rows only); a failing case is a row with its "
                        "status and message")
    p.add_argument("--out", metavar="FILE",
                   help="write the plan as a table, one row per segment (speed km/h, hours, "
                        "trip time share, weighted rms, dose share, tyre-force ratio, travel; "
                        "units in the file): .csv, .parquet or .json; or, for a --route "
                        ".geojson, .geojson: its LineStrings with those as properties, units "
                        "in a top-level 'units'; atomically; with --cases a table, one row "
                        "per case x segment; an existing file is replaced only when suspopt "
                        "wrote it")
    p.add_argument("--scheduler", metavar="WHERE",
                   help="with --cases: solve on dask.distributed, local:N or tcp://host:8786 "
                        '(needs pip install "suspopt[dask]"; default: this process)')
    add_quiet_argument(p)
    add_common_arguments(p, route=True)


def band_line(band=DEFAULT_BAND) -> str:
    """The line stating the band [Hz] of every rms of a plan table."""
    lo, hi = (float(b) for b in band)
    whose = "the report's; " if (lo, hi) == DEFAULT_BAND else ""
    return (f"band: {lo:g}-{hi:g} Hz ({whose}FrequencyGrid.default(0, inf) for the whole "
            "axis)")


def _binds(value: float, limit) -> bool:
    return limit is not None and float(value) >= float(limit) * (1 - BINDS)


#: Per-segment limit (its key in ``limits``) -> the plan dict's per-segment values.
SEGMENT_LIMITS = {"segment_rms_limit": "segment_weighted_rms",
                  "tyre_force_ratio_limit": "segment_tyre_force_ratio",
                  "travel_rms_limit": "segment_travel_rms"}


def _segments_at(d: dict, limits: dict) -> list[str]:
    """'segment_rms_limit on rough, very_rough' for each per-segment limit met with no
    margin (empty when the dict has no per-segment values)."""
    out = []
    for key, values in SEGMENT_LIMITS.items():
        at = [name for name, v in (d.get(values) or {}).items()
              if v is not None and _binds(v, limits.get(key))]
        if at:
            out.append(f"{key} on {', '.join(at)}")
    return out


def binding_text(d: dict) -> str | None:
    """What binds an optimised plan (its ``limits``): the daily exposure limits that are met
    with no margin (and, for a plan with several exposure axes, the binding one), then the
    per-segment limits met with no margin and on which segments; with neither, "speed
    limits bind" (the A(8) and eVDV limits have slack, so the segments' speed limits hold
    the speeds); None for a plan evaluated at given speeds (nothing was optimised)."""
    limits = d.get("limits")
    if not limits:
        return None
    daily = [name for name, value, key in (("A(8)", d["exposure_a8"], "exposure_limit"),
                                          ("eVDV", d["vdv_estimate"], "vdv_limit"))
             if _binds(value, limits.get(key))]
    per_segment = _segments_at(d, limits)
    if not daily:
        if per_segment:
            return (f"binding: the per-segment limits ({'; '.join(per_segment)}; the other "
                    "segments at their speed limits); the daily exposure limits have a margin")
        return "binding: speed limits bind (the daily exposure limits have a margin)"
    axis = ""
    if len(d.get("exposure_axes") or ()) > 1 and "A(8)" in daily:
        axis = f"; binding axis {d['binding_axis']}"
    text = f"binding: the {' and '.join(daily)} limit{'s' if len(daily) > 1 else ''}{axis}"
    return text + "".join(f"; {p}" for p in per_segment)


def _vdv_text(vdv: float) -> str:
    over = vdv > VDV_LIMIT_VALUE
    return (f"eVDV {vdv:.1f} m/s^1.75 ("
            + ("ABOVE " if over else "") + f"the EU limit value {VDV_LIMIT_VALUE:g})")


def exposure_axes_line(d: dict) -> str | None:
    """The daily exposure per axis of a plan with several exposure axes (its
    ``exposure_axes``: A_z(8) and the x, y axes with the directive's factor 1.4 included,
    EU 2002/44/EC Annex B) and the larger one; None for a plan with one axis."""
    ax = d.get("exposure_axes") or {}
    if len(ax) < 2:
        return None
    who = str(d.get("model", "model")).replace("-", " ")
    at = f", exposure at the {d['exposure_point']}" if d.get("exposure_point") else ""
    parts = [f"{'' if a == 'z' else '1.4 '}A_{a}(8) {v:.4f}" for a, v in ax.items()]
    return (f"{who}{at}: {', '.join(parts)} m/s^2, the larger axis {d['binding_axis']} "
            "(a_w, F/F_static, travel: the larger axis / axle)")


def plan_text(d: dict, title: str, band=DEFAULT_BAND, certificate: str = "certificate") -> str:
    """A small table of a plan's dict; ``band`` (f_min, f_max) [Hz] of the rule it used;
    ``certificate`` the label of its certificate line (a co-design's says it is the inner
    plan's)."""
    lines = [title,
             f"{'segment':<12}{'speed km/h':>11}{'a_w m/s^2':>11}{'F/F_static':>11}"
             f"{'travel m':>10}{'h/day':>8}"]
    for name, v in d["speeds_kmh"].items():
        lines.append(f"{name:<12}{_speed(v)}{d['segment_weighted_rms'][name]:>11.3f}"
                     f"{d['segment_tyre_force_ratio'][name]:>11.3f}"
                     f"{d['segment_travel_rms'][name]:>10.4f}{d['segment_hours'][name]:>8.3f}")
    lines.append(f"trips per day {d['trips_per_day']:.4f}   A(8) {d['exposure_a8']:.4f} m/s^2"
                 f"   {_vdv_text(d['vdv_estimate'])}")
    lines.append(band_line(band))
    axes = exposure_axes_line(d)
    if axes:
        lines.append(axes)
    binding = binding_text(d)
    if binding:
        lines.append(binding)
    cert = d.get("certificate")
    if cert:
        gap = cert.get("relative_gap")
        lines.append(f"{certificate}: global={cert['global']}  method: {cert['method']}"
                     + (f"  relative gap {gap:.2e}" if gap is not None else ""))
        if "status" in cert:  # the half car's: what was proven
            why = cert.get("not_global_because")
            lines.append(f"status: {cert['status']}" + (f" ({why})" if why else ""))
    if d.get("message") and d.get("success") is False:
        lines.append(f"NOT VALID: {d['message']}")
    return "\n".join(lines)


#: trips flags (their argparse dest) -> the cases column whose default they are.
CASE_FLAGS = {"exposure_limit": "exposure_limit", "vdv_limit": "vdv_limit",
              "segment_rms_limit": "segment_rms_limit",
              "tyre_force_ratio_limit": "tyre_force_ratio_limit",
              "travel_rms_limit": "travel_rms_limit", "axle": "corner"}


def case_defaults(args) -> dict:
    """The flags typed beside ``--cases``, as the defaults of its rows ({column: value})."""
    typed = getattr(args, "typed_options", set())
    defaults = {col: getattr(args, dest) for dest, col in CASE_FLAGS.items() if dest in typed}
    if args.whole_trips:
        defaults["whole_trips"] = True
    for name in ("vehicle", "route", "model"):
        if getattr(args, name, None) is not None:
            defaults[name] = getattr(args, name)
    return defaults


def run_cases(args):
    """``--cases``: a batch of speed plans (suspopt.trips.batch), written to ``--out``; the flags
    given are the defaults of the rows that leave their field empty."""
    from ...trips.batch import optimise_speeds_batch

    if args.speeds_kmh is not None:
        raise CliError("--speeds-kmh evaluates one plan; it cannot be combined with --cases "
                       "(a batch optimises each row)")
    limit_kwargs(args)  # a bad flag is refused once, not in every row
    defaults = case_defaults(args)
    if "vehicle" in defaults:
        load_vehicle(args)
    if "route" in defaults:
        load_route(args)
    progress = False if (args.json or args.quiet) else ("bar" if args.scheduler else True)
    plans = optimise_speeds_batch(args.cases, scheduler=args.scheduler, progress=progress,
                                  defaults=defaults, form="cases" if args.out is None
                                  else "segments")
    if args.out is not None:
        from ...io.tables import write_table
        from ...trips.batch import cases_of

        write_table(plans, args.out)  # the long form: one row per case x segment
        plans = cases_of(plans)
    solved = int(plans["success"].sum())
    data = {"path": None if args.out is None else str(args.out), "cases": len(plans),
            "solved": solved, "defaults": defaults, "plans": plans.to_dict(orient="records")}
    lines = [f"{len(plans)} cases: {solved} solved, {len(plans) - solved} not"
             + (f"; plans written to {args.out}" if args.out is not None else "")]
    if defaults:
        lines.append("defaults of empty fields (flags): "
                     + ", ".join(f"{k} = {v}" for k, v in defaults.items()))
    for row in plans.itertuples():
        lines.append(f"  {row.case} ({row.status}): {row.message}")
    return data, "\n".join(lines)


def run(args):
    from ...trips import evaluate_speeds, optimise_speeds
    from ..app import vehicle_full_car, vehicle_model

    _check_out_name(args)
    if args.cases is not None:
        return run_cases(args)
    if args.scheduler is not None:
        raise CliError("--scheduler is for a batch of cases; give --cases FILE with it")
    car = load_vehicle(args)
    kind = vehicle_model(args, car)
    qc = {"half-car": car.half_car, "full-car": lambda: vehicle_full_car(args, car)}.get(
        kind, lambda: car.corner(args.axle))()
    route = load_route(args)
    _check_geometry(args.out, route)
    kw = limit_kwargs(args)
    if args.speeds_kmh is not None:
        speeds = parse_positive(args.speeds_kmh, "--speeds-kmh")
        if len(speeds) != len(route.segments):
            raise CliError(f"--speeds-kmh has {len(speeds)} values; the route has "
                           f"{len(route.segments)} segments ({', '.join(route.names)})")
        if args.whole_trips:
            raise CliError("--whole-trips optimises; it cannot be combined with --speeds-kmh")
        plan = evaluate_speeds(qc, route, speeds)
        d = plan.to_dict()
        d["certificate"] = None
        d["limits_met"] = {"exposure_limit": plan.exposure <= kw["exposure_limit"]}
        for name, key in (("segment_rms_limit", "segment_weighted_rms"),
                          ("tyre_force_ratio_limit", "segment_tyre_force_ratio"),
                          ("travel_rms_limit", "segment_travel_rms")):
            if kw[name] is not None:
                d["limits_met"][name] = max(d[key].values()) <= kw[name]
        if kw["vdv_limit"] is not None:
            d["limits_met"]["vdv_limit"] = plan.vdv_estimate <= kw["vdv_limit"]
        text = plan_text(d, "Given speed plan (evaluated by the model)")
        text += "\nlimits met: " + ", ".join(f"{k} {'yes' if v else 'NO'}"
                                            for k, v in d["limits_met"].items())
        return _written(plan, route, d, text, args.out)
    plan = optimise_speeds(qc, route, whole_trips=args.whole_trips, progress=progress_of(args),
                           **kw)
    d = plan.to_dict()
    return _written(plan, route, d, plan_text(d, "Trip-maximising speed plan"), args.out)


def _check_out_name(args) -> None:
    """``--out``'s suffix, before anything is read: a plan table or map, a batch's table."""
    if args.out is None:
        return
    from ...io.geojson import PLAN_FORMATS
    from ...io.tables import TABLE_FORMATS

    suffix = Path(args.out).suffix.lower()
    if args.cases is not None and suffix not in TABLE_FORMATS:
        raise CliError(f"--out {str(args.out)!r}: with --cases the file name must end in "
                       f"{', '.join(TABLE_FORMATS)} (one row per case x segment)")
    if suffix not in PLAN_FORMATS:
        raise CliError(f"--out {str(args.out)!r}: the file name must end in "
                       f"{', '.join(TABLE_FORMATS)} (a table, one row per segment) or "
                       ".geojson (the plan on a GeoJSON route's map)")


def _check_geometry(out, route) -> None:
    """A ``.geojson`` ``--out`` needs a route with geometry: refused before any work."""
    if out is None or Path(out).suffix.lower() != ".geojson":
        return
    from ...errors import SuspoptError
    from ...io.geojson import route_geometries

    try:
        route_geometries(route)
    except SuspoptError as exc:
        raise CliError(f"--out {str(out)!r}: {exc}") from None


def _written(plan, route, d, text, out):
    """With ``--out``: the plan's table (one row per segment, units in the file) or its
    GeoJSON map written atomically, its path in the JSON (``path``) and a line of the
    text."""
    if out is None:
        return d, text
    from ...io.geojson import write_plan

    write_plan(plan, out, route=route)
    d["path"] = str(out)
    what = ("one Feature per segment, units in 'units'" if Path(out).suffix.lower() ==
            ".geojson" else "one row per segment, units in the file")
    return d, text + f"\nplan written to {out} ({what})"
