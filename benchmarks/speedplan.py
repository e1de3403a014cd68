"""Solve times of the trip-maximising speed plan and of codesign (issue 4).

Times, on the reference car (front corner) and route with the default quadrature:

* ``optimise_speeds`` on the convex path (exposure only; with road-holding and travel
  limits; with the eVDV limit 21 m/s^1.75 of EU 2002/44/EC; whole trips), split into
  the model evaluation, the cvxpy solve and the exact 1-D dual refinement;
* ``optimise_speeds`` on the non-convex path (the same roads as ``TabulatedRoad``
  tables, so every speed is a full model evaluation; Lagrangian dual decomposition);
* ``codesign`` (road-holding limit), and its vectorised scan alone (designs per second);
* for scale, the independent brute-force search over a 1 km/h speed grid used in tests.

Each figure is the median of repeated runs after one warm-up (compilation excluded;
the first call's compile time is listed separately).  Run
``python benchmarks/speedplan.py`` (``--quick`` fewer repeats, ``--no-write`` to print only).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _results import write_section  # noqa: E402

NAME = "speedplan"


def _median_time(f, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--no-write", action="store_true", help="print only; leave RESULTS.md")
    args = ap.parse_args(argv)
    rep = 3 if args.quick else 15

    import cvxpy as cp

    import suspopt as so
    from suspopt import trips as T
    from suspopt.trips.codesign import trip_time_batch
    from suspopt.trips.convex import cvxpy_solver, solve_fractional_convex
    from suspopt.trips.duals import dual_solve
    from suspopt.trips.optimise import power_coefficients, power_speed_bounds

    car = so.reference_car()
    qc = car.corner("front")
    route = so.reference_route()
    rows = []

    t = time.perf_counter()
    so.optimise_speeds(qc, route)
    first = time.perf_counter() - t

    cases = [("exposure only (A(8) <= 1.15)", {}),
             ("+ tyre-force ratio <= 0.3, travel <= 15 mm",
              dict(tyre_force_ratio_limit=0.3, travel_rms_limit=0.015)),
             ("+ eVDV <= 21 m/s^1.75 (the VDV limit binds; two-constraint dual)",
              dict(vdv_limit=21.0)),
             ("whole trips", dict(whole_trips=True))]
    for label, kw in cases:
        so.optimise_speeds(qc, route, **kw)
        dt = _median_time(lambda kw=kw: so.optimise_speeds(qc, route, **kw), rep)
        plan = so.optimise_speeds(qc, route, **kw)
        rows.append((f"optimise_speeds, convex: {label}", dt,
                     f"{plan.trips_per_day:.4f} trips, gap "
                     f"{plan.certificate.get('relative_gap', float('nan')):.1e}"))

    # parts of the convex path
    lengths = np.array([s.length for s in route.segments])
    limits = T.Limits(exposure_limit=1.15)
    coef = power_coefficients(qc, route, None)
    t_model = _median_time(lambda: power_coefficients(qc, route, None), rep)
    vmax = power_speed_bounds(route, coef, limits, float(qc.static_wheel_load))
    p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    c = coef["sprung_accel"] * (lengths / 3600.0) ** (1.0 - p)
    lo = lengths / vmax / 3600.0
    t_cvx = _median_time(lambda: solve_fractional_convex(c, p, lo, 8.0, limits), rep)
    t_dual = _median_time(lambda: dual_solve(8.0 * c, p, lo, 8.0 * 1.15**2), rep)
    rows.append(("  of which: model coefficients k_i (3 segments x 3 outputs)", t_model, ""))
    rows.append((f"  of which: cvxpy ({cvxpy_solver()}) + dual refinement + certificate",
                 t_cvx, f"cvxpy {cp.__version__}"))
    rows.append(("  of which: exact 1-D dual alone", t_dual, ""))

    n = np.geomspace(1e-4, 1e3, 60)
    rt = T.Route(tuple(dataclasses.replace(s, road=so.TabulatedRoad.sample(s.road, n))
                       for s in route.segments), 8.0)
    so.optimise_speeds(qc, rt)
    dt = _median_time(lambda: so.optimise_speeds(qc, rt), max(1, rep // 3))
    plan = so.optimise_speeds(qc, rt)
    rows.append(("optimise_speeds, non-convex (tabulated roads, Lagrangian decomposition)", dt,
                 f"{plan.trips_per_day:.4f} trips, global={plan.certificate['global']}"))

    so.codesign(car, route, tyre_force_ratio_limit=0.3)
    dt = _median_time(lambda: so.codesign(car, route, tyre_force_ratio_limit=0.3),
                      max(1, rep // 3))
    res = so.codesign(car, route, tyre_force_ratio_limit=0.3)
    rows.append(("codesign (tyre-force ratio <= 0.3), 21x21 scan + L-BFGS-B + certified plan",
                 dt, f"{res.spring_stiffness:.0f} N/m, {res.damping:.0f} Ns/m, "
                     f"{res.trips_per_day:.4f} trips"))
    cs = np.linspace(15400, 61600, 101)
    ds = np.linspace(1000, 9000, 101)

    def scan():
        b = qc.replace(spring_stiffness=cs[:, None], damping=ds[None, :])
        k = power_coefficients(b, route, None)
        trip_time_batch(route, k, T.Limits(exposure_limit=1.15, tyre_force_ratio_limit=0.3),
                        float(qc.static_wheel_load))

    scan()
    dt = _median_time(scan, max(1, rep // 3))
    rows.append(("codesign scan alone, 101x101 designs (model + exact inner plan)", dt,
                 f"{cs.size * ds.size / dt:,.0f} designs/s"))

    # brute force over speeds (as in the tests), 1 km/h grid: 110^3 plans
    vk = np.arange(1, 111, 1.0)

    def brute():
        a2 = [so.rms(qc, s.road, vk / 3.6, weighting="Wk") ** 2 for s in route.segments]
        tt = [lengths[i] / (vk / 3.6) / 3600.0 for i in range(3)]
        tot = tt[0][:, None, None] + tt[1][None, :, None] + tt[2][None, None, :]
        dose = ((a2[0] * tt[0])[:, None, None] + (a2[1] * tt[1])[None, :, None]
                + (a2[2] * tt[2])[None, None, :])
        trips = 8.0 / tot
        ok = np.sqrt(trips * dose / 8.0) <= 1.15
        return np.max(np.where(ok, trips, 0))

    brute()
    dt = _median_time(brute, max(1, rep // 3))
    rows.append(("brute force over a 1 km/h speed grid (110^3 plans; not certified)", dt,
                 f"{brute():.4f} trips"))

    body = "\n".join(
        [f"First `optimise_speeds` call including JIT compilation: {first:.2f} s.", "",
         "| task | median time | result |", "| --- | ---: | --- |"]
        + [f"| {a} | {b * 1000:.1f} ms | {c} |" for a, b, c in rows])
    print(body)
    if not args.no_write:
        write_section(NAME, "Speed plan and codesign solve times", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
