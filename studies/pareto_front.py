"""Comfort/grip study: exact optimal damping, the Pareto front, and the report's Table 2.

On the report's Task 2 case (reference front corner, road Phi = 10e-6, w = 2.5,
80 km/h, damping 1000-9000 Ns/m, spring stiffness 0.5-2 x 30 800 N/m):

1. Table 2 by the report's method (argmin on the 100 Ns/m grid, 4991-point
   Riemann rule) against the exact continuous optima (``so.optimal_damping``,
   same rule, and the package's default rule);
2. the Pareto front of rms sprung acceleration against rms dynamic tyre force
   over the stiffness x damping box (``so.pareto_front``), its knee, and the same
   front with an rms suspension-travel limit of 15 mm;
3. the report's mean-optimal (c_s, d_s) pairs evaluated on the same road and
   placed against the front (``ParetoFront.compare``).

Run ``python studies/pareto_front.py`` (``--json`` for machine-readable output).
Everything is computed from the model; nothing is typed in from the report.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import suspopt as so
from suspopt.optimise.pareto import damping_table

SPEED = 80 / 3.6
FACTORS = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
TRAVEL = 0.015  # rms suspension travel limit [m] (illustrative)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    qc = so.reference_car().corner("front")
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    stiff = FACTORS * float(qc.spring_stiffness)
    report_rule = so.FrequencyGrid.uniform(0.1, 50.0, 0.01)
    t_grid = damping_table(qc, road, SPEED, stiff, step=100.0, grid=report_rule)
    t_cont_r = damping_table(qc, road, SPEED, stiff, grid=report_rule)
    t_cont = damping_table(qc, road, SPEED, stiff)
    bounds = {"spring_stiffness": (stiff[0], stiff[-1]), "damping": (1000.0, 9000.0)}
    front = so.pareto_front(qc, road, SPEED, bounds)
    limited = so.pareto_front(qc, road, SPEED, bounds, constraints={"travel_rms": TRAVEL})
    designs = t_grid[["spring_stiffness", "mean_damping"]].rename(
        columns={"mean_damping": "damping"})
    cmp = front.compare(designs)
    knee, knee_l = front.knee(), limited.knee()

    if args.json:
        print(json.dumps({
            "table2_report_method": t_grid.to_dict(orient="list"),
            "table2_continuous_report_rule": t_cont_r.to_dict(orient="list"),
            "table2_continuous_default_rule": t_cont.to_dict(orient="list"),
            "front": front.points.to_dict(orient="list"), "knee": knee.to_dict(),
            "front_travel_limited": limited.points.to_dict(orient="list"),
            "knee_travel_limited": knee_l.to_dict(),
            "report_mean_optimal_vs_front": cmp.to_dict(orient="list")}, default=float))
        return 0

    print("## Table 2: optimal damping [Ns/m] per spring stiffness\n")
    print("| c_s [N/m] | comfort, report grid | comfort, exact | grip, report grid | "
          "grip, exact | mean, report | mean, exact | exact (default rule) comfort / grip |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for i in range(len(stiff)):
        g, c, d = t_grid.iloc[i], t_cont_r.iloc[i], t_cont.iloc[i]
        print(f"| {stiff[i]:.0f} | {g.comfort_damping:.0f} | {c.comfort_damping:.1f} | "
              f"{g.grip_damping:.0f} | {c.grip_damping:.1f} | {g.mean_damping:.0f} | "
              f"{c.mean_damping:.1f} | {d.comfort_damping:.1f} / {d.grip_damping:.1f} |")
    print(f"\n## Pareto front ({len(front)} points; {front.message})\n")
    print("| # | c_s [N/m] | d_s [Ns/m] | rms sprung accel [m/s^2] | rms tyre force [N] | "
          "rms travel [mm] |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for i in list(range(0, len(front), 5)) + ([knee.name] if knee.name % 5 else []):
        r = front.points.iloc[i]
        mark = " (knee)" if i == knee.name else ""
        print(f"| {i}{mark} | {r.spring_stiffness:.0f} | {r.damping:.1f} | "
              f"{r.sprung_accel_rms:.4f} | {r.tyre_force_rms:.1f} | {1e3 * r.travel_rms:.2f} |")
    print(f"\nKnee: c_s {knee.spring_stiffness:.0f} N/m, d_s {knee.damping:.1f} Ns/m, "
          f"{knee.sprung_accel_rms:.4f} m/s^2, {knee.tyre_force_rms:.1f} N, travel "
          f"{1e3 * knee.travel_rms:.2f} mm.")
    print(f"With rms travel <= {1e3 * TRAVEL:g} mm: ends d_s {limited['damping'].iloc[0]:.1f} - "
          f"{limited['damping'].iloc[-1]:.1f} Ns/m at c_s {limited['spring_stiffness'].iloc[0]:.0f}"
          f" - {limited['spring_stiffness'].iloc[-1]:.0f} N/m; knee d_s {knee_l.damping:.1f} Ns/m, "
          f"{knee_l.sprung_accel_rms:.4f} m/s^2, {knee_l.tyre_force_rms:.1f} N.")
    print("\n## The report's mean-optimal designs against the front\n")
    print("Gains are what the front offers: lower rms acceleration at no worse tyre force, "
          "lower rms tyre force at no worse acceleration, and the largest equal cut of both "
          "(normalised to the front's ranges) with the design that achieves it.\n")
    print("| c_s [N/m] | d_s [Ns/m] | rms accel [m/s^2] | rms tyre force [N] | dominated | "
          "accel gain at equal tyre force [%] | tyre-force gain at equal accel [%] | "
          "equal cut: front design (c_s, d_s), accel / tyre force gain [%] |")
    print("| ---: | ---: | ---: | ---: | --- | ---: | ---: | --- |")
    for _, r in cmp.iterrows():
        print(f"| {r.spring_stiffness:.0f} | {r.damping:.0f} | {r.sprung_accel_rms:.4f} | "
              f"{r.tyre_force_rms:.1f} | {'yes' if r.dominated else 'no (on the front)'} | "
              f"{max(r.sprung_accel_gain_at_equal_tyre_force_pct, 0):.1f} | "
              f"{max(r.tyre_force_gain_at_equal_sprung_accel_pct, 0):.1f} | "
              f"({r.best_spring_stiffness:.0f}, {r.best_damping:.1f}), "
              f"{max(r.sprung_accel_reduction_pct, 0):.1f} / "
              f"{max(r.tyre_force_reduction_pct, 0):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
