"""Codesign of spring, damper and speed plan: gradients, dense-scan global check."""

import numpy as np
import pytest

import suspopt as so
import suspopt.spectra.kernel
from suspopt.trips.codesign import trip_time_and_gradient, trip_time_batch
from suspopt.trips.limits import Limits
from suspopt.trips.optimise import power_coefficients

LIMITS = {"exposure_limit": 1.15, "segment_rms_limit": None, "tyre_force_ratio_limit": 0.3,
          "travel_rms_limit": None}


def dense_scan(qc, route, limits, cs, ds):
    """Optimal trip count on a dense (spring, damper) grid: one broadcast model call per
    segment, the inner plan by the exact dual (checked against cvxpy in test_trips_opt)."""
    batch = qc.replace(spring_stiffness=cs[:, None], damping=ds[None, :])
    coef = power_coefficients(batch, route, None)
    tau, *_ = trip_time_batch(route, coef, Limits(**limits), float(qc.static_wheel_load))
    trips = route.driving_hours / tau.sum(axis=0)
    i = np.unravel_index(np.argmax(trips), trips.shape)
    return float(trips[i]), float(cs[i[0]]), float(ds[i[1]])


@pytest.mark.parametrize("limits", [
    {**LIMITS, "tyre_force_ratio_limit": None},               # exposure binds
    LIMITS,                                                   # tyre force binds too
    {**LIMITS, "travel_rms_limit": 0.015},
])
def test_envelope_gradient_matches_finite_differences(front, route, limits):
    theta = np.array([25_000.0, 3_600.0])
    fields = ("spring_stiffness", "damping")
    load = float(front.static_wheel_load)
    grid = suspopt.spectra.kernel.default_grid()
    t0, g = trip_time_and_gradient(theta, front, fields, route, Limits(**limits), load, grid)
    assert np.all(np.isfinite(g)) and np.any(g != 0)
    for j in range(2):
        h = theta[j] * 1e-5
        e = np.zeros(2)
        e[j] = h
        tp, _ = trip_time_and_gradient(theta + e, front, fields, route, Limits(**limits), load,
                                       grid)
        tm, _ = trip_time_and_gradient(theta - e, front, fields, route, Limits(**limits), load,
                                       grid)
        assert g[j] == pytest.approx((tp - tm) / (2 * h), rel=1e-5, abs=1e-14)


@pytest.fixture(scope="module")
def road_holding(car, route):
    return so.codesign(car, route, tyre_force_ratio_limit=0.3)


def test_codesign_finds_the_dense_scan_optimum(car, front, route, road_holding):
    res = road_holding
    c0 = float(front.spring_stiffness)
    cs = np.linspace(0.5 * c0, 2 * c0, 81)
    ds = np.linspace(1000.0, 9000.0, 161)
    scan, c_best, d_best = dense_scan(front, route, LIMITS, cs, ds)
    assert res.trips_per_day >= scan * (1 - 1e-9)
    assert res.trips_per_day <= scan * (1 + 2e-3)  # the scan is dense enough to get close
    assert abs(res.spring_stiffness - c_best) <= 2 * (cs[1] - cs[0])
    assert abs(res.damping - d_best) <= 2 * (ds[1] - ds[0])
    assert res.trips_per_day > res.nominal_trips_per_day
    assert res.certificate["global"] is False
    assert res.certificate["inner"]["global"] is True
    assert res.certificate["local_optimum_check"]
    assert max(res.plan.segment_tyre_force_ratio.values()) <= 0.3 * (1 + 1e-9)
    d = res.to_dict()
    for key in ("spring_stiffness", "damping", "speeds_kmh", "trips_per_day", "exposure_a8",
                "certificate"):
        assert key in d


def test_codesign_with_travel_limit_at_a_kink(car, front, route):
    limits = {**LIMITS, "travel_rms_limit": 0.015}
    res = so.codesign(car, route, tyre_force_ratio_limit=0.3, travel_rms_limit=0.015)
    c0 = float(front.spring_stiffness)
    scan, _, _ = dense_scan(front, route, limits, np.linspace(0.5 * c0, 2 * c0, 41),
                            np.linspace(1000.0, 9000.0, 161))
    assert res.trips_per_day >= scan * (1 - 1e-9)
    assert res.certificate["local_optimum_check"]
    assert max(res.plan.segment_travel_rms.values()) <= 0.015 * (1 + 1e-9)


def test_exposure_only_reaches_speed_limits(car, route):
    res = so.codesign(car, route, scan_points=11)
    # a soft, lightly damped car meets A(8) <= 1.15 at 110 km/h everywhere
    assert res.trips_per_day == pytest.approx(route.driving_hours / (160 / 110), rel=1e-12)
    assert res.exposure <= 1.15
    assert res.certificate["tie"] is not None


def test_codesign_accepts_a_corner_and_checks_bounds(front, route):
    res = so.codesign(front, route, bounds={"damping": (2000.0, 6000.0)},
                      tyre_force_ratio_limit=0.3, scan_points=9)
    assert set(res.design) == {"damping"} and 2000 <= res.damping <= 6000
    with pytest.raises(so.SuspoptError, match="hi must exceed lo"):
        so.codesign(front, route, bounds={"damping": (6000.0, 2000.0)})
    with pytest.raises(so.SuspoptError, match="not a QuarterCar field"):
        so.codesign(front, route, bounds={"stiffness": (1.0, 2.0)})
