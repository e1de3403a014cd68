"""The non-convex speed-plan path by Lagrangian dual decomposition (issue 12 item 20,
issue 10 "speed plans ... still the best possible"): brute force never beats the dual
bound, certificates only where the gap is closed, long routes, whole trips and VDV."""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
import suspopt.spectra.kernel
from suspopt.trips import Route, Segment
from suspopt.trips.lagrangian import KindGrid, lower_bounds
from suspopt.trips.segment_response import QuarterCarResponse

N_TAB = np.geomspace(1e-4, 1e3, 60)


def bumpy(severity=1e-5, waviness=2.5, amp=0.3, freq=1.0):
    """A measured-looking table: a power law with a ripple (concave and convex nodes)."""
    g = 2 * np.pi * severity * (2 * np.pi * N_TAB) ** -waviness
    return so.TabulatedRoad(N_TAB, g * np.exp(amp * np.sin(freq * np.log(N_TAB) * 3.0)))


def peaked(n0=0.08, amp=30.0, width=0.15):
    """A table with a strong band at n0 [cycle/m]: a^2(v) has a local maximum."""
    g = 2 * np.pi * 2e-6 * (2 * np.pi * N_TAB) ** -2.0
    return so.TabulatedRoad(N_TAB, g * (1 + amp * np.exp(-np.log(N_TAB / n0) ** 2
                                                       / (2 * width ** 2))))


def brute(qc, route, limit, n=80, vdv=None, trips=None):
    """Best trips/day over every combination of n speeds per segment (model rms)."""
    lengths = np.array([s.length for s in route.segments])
    grids = [np.geomspace(s.speed_limit * 0.05, s.speed_limit, n) for s in route.segments]
    a2 = [so.mean_square(qc, s.road, g, weighting="Wk") for s, g in
          zip(route.segments, grids, strict=True)]
    taus = [L / g / 3600 for L, g in zip(lengths, grids, strict=True)]
    mesh = np.meshgrid(*range(len(grids)), indexing="ij")
    t = sum(taus[i][mesh[i]] for i in range(len(grids)))
    d = sum((a2[i] * taus[i])[mesh[i]] for i in range(len(grids)))
    d4 = sum((a2[i] ** 2 * taus[i])[mesh[i]] for i in range(len(grids)))
    hours = route.driving_hours
    if trips is None:
        n_day = hours / t
    else:
        n_day = np.where(trips * t <= hours, float(trips), 0.0)
    ok = n_day * d <= 8 * limit ** 2
    if vdv is not None:
        ok &= 1.4 ** 4 * 3600 * n_day * d4 <= vdv ** 4
    return float(np.max(np.where(ok, n_day, 0.0)))


def _route(roads, limits_ms=(25.0, 30.0, 20.0), lengths=(4e3, 2e3, 3e3)):
    return Route(tuple(Segment(f"s{i}", L, r, v) for i, (r, v, L) in
                       enumerate(zip(roads, limits_ms, lengths, strict=False))), 8.0)


def _upper(plan):
    return plan.certificate["trips_per_day_upper_bound"]


@pytest.mark.parametrize("roads", [
    (bumpy(amp=0.0), bumpy(1e-4, 1.7, 0.0), bumpy(3e-5, 2.8, 0.0)),
    (so.PowerLawRoad(1e-5, 1.5), bumpy(amp=0.0), so.PowerLawRoad(4e-6, 1.8)),
])
def test_brute_force_and_certified_optimum(front, roads):
    route = _route(roads)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = so.optimise_speeds(front, route, exposure_limit=0.8)
    cert = plan.certificate
    assert plan.success and "Lagrangian" in cert["method"]
    bf = brute(front, route, 0.8)
    assert bf <= _upper(plan) * (1 + 1e-12)
    assert plan.trips_per_day >= bf * (1 - 1e-9)
    assert cert["relative_gap"] <= 1e-6 and cert["global"] is True
    assert "certified global optimum" in plan.message


@pytest.mark.parametrize("roads, limit", [
    ((peaked(), peaked(0.05), bumpy()), 0.5),
    ((bumpy(), bumpy(1e-4, 2.2, 0.5, 2.0), bumpy(3e-5, 2.8)), 0.8),
])
def test_two_basins_honest_gap(front, roads, limit):
    """Roads whose rms is not monotone in speed: the Lagrangian has two minima per
    segment, the dual a gap; brute force never beats the bound, global follows the gap."""
    route = _route(roads, limits_ms=(30.0, 30.0, 30.0))
    plan = so.optimise_speeds(front, route, exposure_limit=limit)
    cert = plan.certificate
    assert plan.success
    bf = brute(front, route, limit, n=120)
    assert bf <= _upper(plan) * (1 + 1e-12)
    assert plan.trips_per_day >= bf * (1 - 1e-9)
    assert cert["global"] == (cert["relative_gap"] <= 1e-6)
    if not cert["global"]:
        assert "gap" in cert["not_global_because"]


def test_many_segments_of_one_kind_close_the_gap(front):
    """Segments of one kind split between the two minimisers (the exchange step)."""
    segs = tuple(Segment(f"s{i}", 500.0 + 10 * i, peaked(), 30.0) for i in range(80))
    plan = so.optimise_speeds(front, Route(segs, 8.0), exposure_limit=0.5)
    cert = plan.certificate
    assert plan.success and cert["kinds"] == 1
    assert cert["relative_gap"] < 1e-2


def test_lower_bound_is_below_a_dense_scan(front):
    """The proven 1-D minimum never exceeds the Lagrangian at any of 4096 speeds."""
    roads = [bumpy(), peaked(), so.PowerLawRoad(1e-5, 1.5)]
    resp = QuarterCarResponse(front, roads, suspopt.spectra.kernel.default_grid())
    rows = np.arange(3)
    x_lo, x_hi = np.log(np.full(3, 0.5)), np.log(np.full(3, 30.0))
    kg = KindGrid.build(resp, rows, x_lo, x_hi, 64)
    c = np.array([1.0, 0.7, 0.05])
    lower, upper, _ = lower_bounds(resp, kg, c, np.full(3, np.inf))
    xs = np.linspace(x_lo[0], x_hi[0], 4096)
    # the scan as 16 rows of 256 speeds per kind: the shapes the plans' 256-node kind grids
    # compile (test_whole_trips_nonconvex's roads), not a compile of their own
    a2 = resp.evaluate(np.repeat(rows, 16), np.tile(xs.reshape(16, 256), (3, 1)))[0]
    a2 = a2.reshape(3, 4096)
    h = np.exp(-xs) * (c[0] + c[1] * a2 + c[2] * a2 ** 2)
    assert np.all(lower <= h.min(axis=1))
    assert np.all(lower >= h.min(axis=1) * (1 - 1e-6))


def test_three_hundred_tabulated_segments(front):
    rng = np.random.default_rng(1)
    roads = [bumpy(float(rng.choice([1e-6, 1e-5, 4e-5])), float(rng.uniform(1.6, 3.0)),
                   0.3, float(j + 1)) for j in range(30)]
    segs = tuple(Segment(f"s{i}", float(rng.uniform(100, 2000)), roads[i % 30],
                         float(rng.choice([15.0, 25.0, 30.0]))) for i in range(300))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = so.optimise_speeds(front, Route(segs, 8.0))
    cert = plan.certificate
    assert plan.success and cert["verified"]
    assert np.isfinite(cert["relative_gap"]) and cert["relative_gap"] >= 0
    assert cert["kinds"] <= 90
    assert plan.trips_per_day <= _upper(plan) * (1 + 1e-12)


def test_whole_trips_nonconvex(front):
    route = _route((bumpy(), so.PowerLawRoad(1e-5, 1.5), bumpy(3e-5, 2.8)),
                   lengths=(40e3, 20e3, 30e3))
    plan = so.optimise_speeds(front, route, exposure_limit=0.8, whole_trips=True)
    assert plan.success and plan.trips_per_day == int(plan.trips_per_day)
    n = int(plan.trips_per_day)
    assert brute(front, route, 0.8, n=50, trips=n + 1) == 0.0  # n + 1 does not fit
    cert = plan.certificate
    assert cert["relative_gap"] < 1e-3 and cert["candidates_checked"] >= 1
    if cert["global"]:
        assert cert["relative_gap"] <= 1e-6
    else:
        assert "not_global_because" in cert


def test_vdv_limit_nonconvex(front):
    route = _route((bumpy(1e-4, 2.2, 0.0), so.PowerLawRoad(3e-5, 1.5), bumpy(3e-5, 2.8, 0.0)))
    free = so.optimise_speeds(front, route, exposure_limit=1.5)
    vdv = 0.9 * free.vdv_estimate
    plan = so.optimise_speeds(front, route, exposure_limit=1.5, vdv_limit=vdv)
    cert = plan.certificate
    assert plan.success and plan.vdv_estimate <= vdv * (1 + 1e-6)
    assert 1 in cert["active_constraints"] and cert["multiplier_vdv"] > 0
    bf = brute(front, route, 1.5, n=60, vdv=vdv)
    assert bf <= _upper(plan) * (1 + 1e-12) and plan.trips_per_day >= bf * (1 - 1e-9)
    assert cert["global"] and cert["relative_gap"] <= 1e-6


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amp=st.floats(0.0, 0.8), freq=st.floats(0.3, 3.0), w=st.floats(1.2, 3.0),
       limit=st.floats(0.3, 2.0))
def test_fuzz_bound_holds(front, amp, freq, w, limit):
    route = _route((bumpy(1e-5, w, amp, freq), peaked()), limits_ms=(30.0, 20.0),
                   lengths=(3e3, 2e3))
    plan = so.optimise_speeds(front, route, exposure_limit=limit)
    assert plan.success
    assert brute(front, route, limit, n=150) <= _upper(plan) * (1 + 1e-12)
