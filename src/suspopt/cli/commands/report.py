"""``suspopt report``: the whole reference study as a folder of figures, tables and a page."""

from __future__ import annotations

from pathlib import Path

from ..app import add_common_arguments, load_route, load_vehicle

#: ``--out`` names a folder (checked by suspopt.report.check_report_folder), not a file.
OUT_KIND = "folder"

HELP = ("the whole reference study (report Tasks 1-3) on the car and route: figures (PNG), "
        "tables (CSV), report.md, index.html and summary.json in one folder")
EXAMPLE = ("suspopt report --out my-report\n"
           "  suspopt report --vehicle car.toml --route route.toml --out DIR")


def add_arguments(p):
    add_common_arguments(p, route=True)
    p.add_argument("--out", metavar="DIR", default="suspopt-report",
                   help="report folder, written atomically and replaced whole if it holds an "
                        "earlier report (default: ./suspopt-report)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar on stderr (also off with --json)")


def run(args):
    from ...report import check_report_folder, make_report

    out = Path(args.out)
    check_report_folder(args.out)  # before the car and route are read
    vehicle = load_vehicle(args)
    route = load_route(args)
    study, files = make_report(out, vehicle=vehicle, route=route,
                               progress=not (args.json or args.quiet))
    summary = study.summary()
    summary["out"] = str(out)
    summary["files"] = files
    where = out.resolve()
    lines = [f"Wrote the suspopt report to {where}/",
             f"  page:     {out / 'report.md'}  (and {out / 'index.html'}, self-contained)",
             f"  summary:  {out / 'summary.json'}",
             f"  figures:  {len(files['figures'])} PNG: " + ", ".join(files["figures"]),
             f"  tables:   {len(files['tables'])} CSV: " + ", ".join(files["tables"])]
    ref, opt = summary["reference_plan"], summary.get("optimised_plan")
    lines.append(f"All segments at the speed limit: A(8) = {ref['exposure_a8']:.4f} m/s^2, "
                 f"{ref['trips_per_day']:.2f} trips per day")
    if opt:
        lines.append(f"Optimised plan: A(8) = {opt['exposure_a8']:.4f} m/s^2, "
                     f"{opt['trips_per_day']:.2f} trips per day")
    for note in study.notes:
        lines.append(f"Note: {note}")
    return summary, "\n".join(lines)
