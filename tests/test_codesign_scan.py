"""A codesign never loses to a scan of its own box (issue 16 §1, DESIGN.md).

Each case runs the codesign and, independently, a dense scan of the same box: every
design's optimal trip count by the exact inner dual (checked against cvxpy in
test_trips_opt), the tyre-force ratio limit on each design's own static load.  The
codesign must reach the scan's best within a relative 1e-9: its local search stops
where gradients sampled within 1e-9 of the box's width show no descent steeper than 1e-5
of the trip time per box width, so it ends within about 1e-9 of the box of a local
optimum, where the trip count differs by at most |grad| x 1e-9 (|grad| a few trips per
box width at a kink), plus the dual's rounding (1e-12).  A scan point can lie closer to
the optimum than that, never farther above it.

Before issue 16 the outer search was L-BFGS-B from the scan's local minima: it stopped on
the oblique ridge where two limits trade places (4.41005 against the scan's 4.41656 on
the VDV + tyre case; 4.04777 against 4.04797 on the travel + tyre case), which every
step along an axis climbs.
"""

import json

import numpy as np
import pytest

import suspopt as so
import suspopt.spectra.kernel
from suspopt.budget import set_memory_budget
from suspopt.cli import main
from suspopt.trips import Route
from suspopt.trips.codesign import load_scaled, trip_time_and_gradient, trip_time_batch
from suspopt.trips.decomposition import PlanSetup
from suspopt.trips.design_search import MAX_SCAN_DESIGNS, codesign_spec
from suspopt.trips.limits import Limits
from suspopt.trips.optimise import power_coefficients
from suspopt.trips.plan import plan_spec

REL = 1e-9  # module docstring
DEFAULT = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}
SOFT = {"spring_stiffness": (10000.0, 30000.0), "damping": (500.0, 3000.0)}
STIFF = {"spring_stiffness": (25000.0, 45000.0), "damping": (1500.0, 6000.0)}


def limits_of(kw):
    return Limits(**{"exposure_limit": 1.15, **kw})


def dense_scan(qc, route, box, kw, points):
    """Best trip count over a full grid of ``points`` per field of the box, and its design."""
    axes = [np.linspace(a, b, n) for (a, b), n in zip(box.values(), points, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    batch = qc.replace(**dict(zip(box, mesh, strict=True)))
    load = float(qc.static_wheel_load)
    coef = load_scaled(power_coefficients(batch, route, None), batch, load)
    tau, *_ = trip_time_batch(route, coef, limits_of(kw), load)
    trips = route.driving_hours / tau.sum(axis=0)
    i = np.unravel_index(np.argmax(trips), trips.shape)
    return float(trips[i]), {f: float(a[k]) for f, a, k in zip(box, axes, i, strict=True)}


CASES = [  # (limits, box): the first two lost to the scan before issue 16
    ({"tyre_force_ratio_limit": 0.3, "vdv_limit": 21.0}, DEFAULT),
    ({"tyre_force_ratio_limit": 0.25, "travel_rms_limit": 0.015}, DEFAULT),
    ({"tyre_force_ratio_limit": 0.3, "vdv_limit": 21.0}, STIFF),
    ({"exposure_limit": 0.6, "tyre_force_ratio_limit": 0.35, "travel_rms_limit": 0.012}, SOFT),
    ({"exposure_limit": 0.8}, DEFAULT),
    ({"vdv_limit": 15.0}, SOFT),
    ({"tyre_force_ratio_limit": 0.25, "travel_rms_limit": 0.015}, SOFT),
]


@pytest.mark.parametrize(("kw", "box"), CASES)
def test_quarter_car_codesign_never_loses_to_a_dense_scan(front, route, kw, box):
    res = so.codesign(front, route, bounds=box, **kw)
    scan, at = dense_scan(front, route, box, kw, (61, 161))
    assert res.trips_per_day >= scan * (1 - REL), (res.design, at)
    assert res.success and res.certificate["local_optimum_check"]
    # never below the scan it evaluated itself, and the plan is the design searched
    cert = res.certificate
    assert res.trips_per_day >= cert["scan_best_trips_per_day"] * (1 - 1e-12)
    assert res.trips_per_day == pytest.approx(cert["refined_trips_per_day"], rel=1e-9)
    for f, (lo, hi) in box.items():
        assert lo <= res.design[f] <= hi


def test_one_field_box(front, route):
    kw = {"tyre_force_ratio_limit": 0.3, "vdv_limit": 21.0}
    box = {"damping": (1000.0, 9000.0)}
    res = so.codesign(front, route, bounds=box, **kw)
    assert res.trips_per_day >= dense_scan(front, route, box, kw, (2001,))[0] * (1 - REL)


def test_three_field_box_with_a_mass(front, route):
    """The tyre-force limit on the design's own static load: before, the search used the
    nominal load and returned a plan 1.8 % below the trip count it had searched."""
    box = {**DEFAULT, "unsprung_mass": (30.0, 60.0)}
    kw = {"exposure_limit": 0.7, "tyre_force_ratio_limit": 0.3}
    res = so.codesign(front, route, bounds=box, **kw)
    assert res.trips_per_day == pytest.approx(res.certificate["refined_trips_per_day"],
                                              rel=1e-9)
    assert res.trips_per_day >= dense_scan(front, route, box, kw, (25, 81, 13))[0] * (1 - REL)
    assert max(res.plan.segment_tyre_force_ratio.values()) <= 0.3 * (1 + 1e-9)


def test_the_design_is_a_local_optimum_in_every_direction(front, route):
    """No step in any of 72 directions (not only along the axes) from the returned design
    shortens the trip: the old axis-wise check passed at 17,710 N/m, 1,824 Ns/m, a point
    on an oblique ridge whose trip count still rises towards 15,400 N/m."""
    kw = {"tyre_force_ratio_limit": 0.3, "vdv_limit": 21.0}
    res = so.codesign(front, route, **kw)
    fields = ("spring_stiffness", "damping")
    span = np.array([DEFAULT[f][1] - DEFAULT[f][0] for f in fields])
    lo = np.array([DEFAULT[f][0] for f in fields])
    x = np.array([res.design[f] for f in fields])

    def trip(th):
        return trip_time_and_gradient(th, front, fields, route, limits_of(kw),
                                      float(front.static_wheel_load),
                                      suspopt.spectra.kernel.default_grid())[0]

    t0 = trip(x)
    for a in np.linspace(0.0, 2 * np.pi, 72, endpoint=False):
        for h in (1e-4, 1e-6):
            th = np.clip(x + h * span * np.array([np.cos(a), np.sin(a)]), lo, lo + span)
            assert trip(th) >= t0 * (1 - 1e-12), (a, h)


def test_the_certificate_says_what_it_covers(car, route):
    res = so.codesign(car, route, tyre_force_ratio_limit=0.3, scan_points=9)
    cert = res.certificate
    assert cert["global"] is False and cert["inner"]["global"] is True
    assert "not proven global" in cert["covers"] and "speed plan" in cert["covers"]
    assert "not proven global" in res.message and "speed plan certified" in res.message
    assert "9x9 scan" in cert["method"] and "gradient sampling" in cert["method"]
    json.dumps(res.to_dict(), allow_nan=False)  # no inf/nan in the certificate


# ----- half car -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def short_route(route):
    return Route(route.segments[1:2], 8.0)


def test_half_car_codesign_never_loses_to_a_scan_of_its_box(car, short_route):
    hc = car.half_car()
    limits = Limits(exposure_limit=0.8, tyre_force_ratio_limit=0.3)
    box = {"front_damping": (1000.0, 9000.0)}
    res = codesign_spec(hc, short_route, limits, box, scan_points=3, min_step=1 / 8)
    # the same unproven inner plans on 5 designs, four off the search's lattice (eighths)
    dense = []
    for c in 1000.0 + 8000.0 * np.array([0.1, 0.3, 0.5, 0.7, 0.9]):
        one = hc.replace(front_damping=float(c))
        plan = PlanSetup(plan_spec(one), short_route, limits, prove=False).solve()
        dense.append(0.0 if plan is None else short_route.driving_hours / plan.trip)
    refined = res.certificate["refined_trips_per_day"]
    assert refined >= max(dense) * (1 - REL)
    assert refined >= res.certificate["scan_best_trips_per_day"]
    assert 1000.0 <= res.design["front_damping"] <= 9000.0
    assert res.certificate["global"] is False and "not proven global" in res.message
    # the certified plan of the design is no worse than the search's unproven one
    assert res.trips_per_day >= refined * (1 - 1e-6)


@pytest.mark.parametrize("points", [300, 100000])
def test_half_car_scan_sized_before_it_starts(car, short_route, points):
    hc = car.half_car()
    with pytest.raises(so.ResourceLimitError, match=f"scan_points = {points}: .*over the "
                                                    f"limit of {MAX_SCAN_DESIGNS} designs"):
        so.codesign(hc, short_route, scan_points=points)
    assert MAX_SCAN_DESIGNS ** 0.25 < 11  # 10 per axis is the most 4 fields accept
    with pytest.raises(so.SuspoptError, match="whole number"):
        so.codesign(hc, short_route, scan_points=7.5)
    set_memory_budget("1K")
    try:
        with pytest.raises(so.ResourceLimitError, match="over the memory budget"):
            so.codesign(hc, short_route)
    finally:
        set_memory_budget(None)


@pytest.mark.parametrize("points", ["300", "100000"])
def test_cli_half_car_scan_points_refused_in_one_line(capsys, points):
    assert main(["codesign", "--model", "half-car", "--scan-points", points]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error: scan_points = ")
    assert "Traceback" not in captured.err and captured.out == ""


def test_cli_quarter_car_scan_points_refused_in_one_line(capsys):
    assert main(["codesign", "--scan-points", "100000"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "memory budget" in lines[0]
