"""Headline results: the best speed plans against the report's hand plans (Tables 3-5),
and suspension codesign with and without road-holding and travel limits.

Run ``python studies/headline.py`` (``--json`` for machine-readable output); it prints a
markdown table.  Everything is computed from the model: the reference car (front
corner) and the reference route of the report's Task 3, the package's default
quadrature.

Limits used beyond the report's A(8) <= 1.15 m/s^2 (illustrative, stated here):
road holding rms dynamic tyre force <= 0.3 x static wheel load (m_s + m_u) g, and rms
suspension travel <= 15 mm.  The directive's second daily criterion, the VDV limit value
21 m/s^1.75 (EU 2002/44/EC), is applied to the estimated VDV eVDV = (sum (1.4 a_w)^4
T)^(1/4) (ISO 2631-1 / BS 6841) in the rows that say so; every row lists its eVDV.
"""

from __future__ import annotations

import argparse
import json
import time

import suspopt as so
import suspopt.metrics.iso2631

TYRE = 0.3     # rms dynamic tyre force / static wheel load [-]
TRAVEL = 0.015  # rms suspension travel [m]
VDV = suspopt.metrics.iso2631.VDV_LIMIT_VALUE  # eVDV limit [m/s^1.75], EU 2002/44/EC limit value 21


def _row(case, plan, spring, damping, certificate=None, seconds=None):
    cert = certificate if certificate is not None else getattr(plan, "certificate", None)
    return {
        "case": case,
        "spring_stiffness": spring, "damping": damping,
        "speeds_kmh": plan.speeds_kmh,
        "trips_per_day": plan.trips_per_day,
        "exposure_a8": plan.exposure,
        "vdv_estimate": plan.vdv_estimate,
        "max_weighted_rms": max(plan.segment_weighted_rms.values()),
        "max_tyre_force_ratio": max(plan.segment_tyre_force_ratio.values()),
        "max_travel_rms": max(plan.segment_travel_rms.values()),
        "certificate": ("-" if cert is None else
                        ("global" if cert.get("global") else "local (scan-verified)")),
        "seconds": seconds,
    }


def compute() -> list[dict]:
    car = so.reference_car()
    qc = car.corner("front")
    route = so.reference_route()
    c0, d0 = float(qc.spring_stiffness), float(qc.damping)
    rows = []

    def timed(f, *a, **k):
        t = time.perf_counter()
        out = f(*a, **k)
        return out, time.perf_counter() - t

    hand = {"Table 3 (report): 110/110/110": (110, 110, 110),
            "Table 4 (report, hand): each a_w <= 1.15": (110, 101, 8.9),
            "Table 5 (report, hand): A(8) <= 1.15": (110, 110, 14.5)}
    for case, v in hand.items():
        rows.append(_row(case, so.evaluate_speeds(qc, route, v), c0, d0))
    cases = [
        ("optimum: each a_w <= 1.15 (Table 4's limits)", dict(segment_rms_limit=1.15)),
        ("optimum: A(8) <= 1.15 (Table 5's limit)", {}),
        ("optimum: A(8) <= 1.15, whole trips", dict(whole_trips=True)),
        (f"optimum: A(8) <= 1.15, F/F_static <= {TYRE}", dict(tyre_force_ratio_limit=TYRE)),
        (f"optimum: A(8) <= 1.15, F/F_static <= {TYRE}, travel <= {TRAVEL * 1000:g} mm",
         dict(tyre_force_ratio_limit=TYRE, travel_rms_limit=TRAVEL)),
        (f"optimum: A(8) <= 1.15, eVDV <= {VDV:g}", dict(vdv_limit=VDV)),
        (f"optimum: A(8) <= 1.15, eVDV <= {VDV:g}, whole trips",
         dict(vdv_limit=VDV, whole_trips=True)),
    ]
    for case, kw in cases:
        plan, dt = timed(so.optimise_speeds, qc, route, exposure_limit=1.15, **kw)
        rows.append(_row(case, plan, c0, d0, seconds=dt))
    co_cases = [
        ("codesign: A(8) <= 1.15", {}),
        (f"codesign: A(8) <= 1.15, F/F_static <= {TYRE}", dict(tyre_force_ratio_limit=TYRE)),
        (f"codesign: A(8) <= 1.15, F/F_static <= {TYRE}, travel <= {TRAVEL * 1000:g} mm",
         dict(tyre_force_ratio_limit=TYRE, travel_rms_limit=TRAVEL)),
        (f"codesign: A(8) <= 1.15, F/F_static <= {TYRE}, eVDV <= {VDV:g}",
         dict(tyre_force_ratio_limit=TYRE, vdv_limit=VDV)),
    ]
    for case, kw in co_cases:
        res, dt = timed(so.codesign, car, route, exposure_limit=1.15, **kw)
        rows.append(_row(case, res.plan, res.spring_stiffness, res.damping,
                         certificate=res.certificate, seconds=dt))
    return rows


def markdown(rows) -> str:
    head = ("| case | spring [N/m] | damper [Ns/m] | speeds smooth / rough / very rough "
            "[km/h] | trips/day | A(8) [m/s^2] | eVDV [m/s^1.75] | max a_w [m/s^2] | "
            "max F/F_static [-] | max travel [mm] | optimality |")
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        v = " / ".join(f"{x:.1f}" for x in r["speeds_kmh"].values())
        lines.append(f"| {r['case']} | {r['spring_stiffness']:.0f} | {r['damping']:.0f} | {v} "
                     f"| {r['trips_per_day']:.3f} | {r['exposure_a8']:.3f} | "
                     f"{r['vdv_estimate']:.1f} | "
                     f"{r['max_weighted_rms']:.3f} | {r['max_tyre_force_ratio']:.3f} | "
                     f"{r['max_travel_rms'] * 1000:.1f} | {r['certificate']} |")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = p.parse_args(argv)
    rows = compute()
    print(json.dumps(rows, indent=2) if args.json else markdown(rows))


if __name__ == "__main__":
    main()
