"""``suspopt report``: the whole reference study as a folder of figures, tables and a page."""

from __future__ import annotations

import contextlib
import signal
import sys
from pathlib import Path

from ..cli import add_common_arguments, load_route, load_vehicle

HELP = ("the whole reference study (report Tasks 1-3) on the car and route: figures (PNG), "
        "tables (CSV), report.md, index.html and summary.json in one folder")


def add_arguments(p):
    add_common_arguments(p, route=True)
    p.add_argument("--out", metavar="DIR", default="suspopt-report",
                   help="report folder, written atomically and replaced whole if it holds an "
                        "earlier report (default: ./suspopt-report)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar on stderr (also off with --json)")


@contextlib.contextmanager
def _interrupts_stop_the_report():
    """SIGINT and SIGTERM stop the report cleanly (its temporary folder is removed).

    The handler raises KeyboardInterrupt and also flags the stop, so that the
    report stops at its next step even where Python swallowed the exception (it
    ignores exceptions raised inside garbage-collector callbacks, which JAX
    installs); such a swallowed interrupt is not printed as a traceback.
    """
    from .. import report

    def handler(signum, frame):
        report.STOP_REQUESTED["signal"] = signum
        raise KeyboardInterrupt

    def unraisable(info):  # a swallowed interrupt: flagged above, so stay quiet
        if not isinstance(info.exc_value, KeyboardInterrupt):
            old_hook(info)

    old_hook = sys.unraisablehook
    sys.unraisablehook = unraisable
    old = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            old[sig] = signal.signal(sig, handler)
    except ValueError:  # not the main thread: leave signals alone
        pass
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        sys.unraisablehook = old_hook
        report.STOP_REQUESTED["signal"] = None


def run(args):
    from ..report import make_report

    vehicle = load_vehicle(args)
    route = load_route(args)
    out = Path(args.out)
    with _interrupts_stop_the_report():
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
