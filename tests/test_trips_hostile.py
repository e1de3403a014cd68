"""Hostile input to routes, limits, speed plans and codesign (issue 12) and the honest
result objects of issue 9 (defect 3): each test failed before its fix."""

import json
import math
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
import suspopt.spectra.kernel
from suspopt.cli import main
from suspopt.cli.commands.trips import plan_text
from suspopt.trips import Limits, OptimalSpeedPlan, Route, Segment
from suspopt.trips.optimise import plan_message

SOLVER_NAMES = ("cvxpy", "CLARABEL", "ECOS", "SCS")


def _flat_route(tmp_path=None):
    """A route of ISO 8608 class B and C roads only (waviness 2 everywhere)."""
    route = Route((Segment("b", 10_000.0, so.iso8608_road("B"), 30.0),
                   Segment("c", 5_000.0, so.iso8608_road("C"), 30.0)))
    if tmp_path is None:
        return route
    path = tmp_path / "flat.toml"
    path.write_text(route.to_toml())
    return route, path


def _honest(plan):
    """A certificate is global only with a finite relative gap <= 1e-6 and a verified plan."""
    cert = plan.certificate
    if cert["global"]:
        gap = cert.get("relative_gap")
        assert gap is not None and math.isfinite(gap) and gap <= 1e-6, cert
        assert cert["verified"]
    assert plan.success == cert["verified"]
    assert ("certified" in plan.message) == (cert["global"] and cert["verified"]) or \
        "not certified" in plan.message


# ----- item 1: all-w = 2 routes and whole trips --------------------------------------

@pytest.mark.parametrize("vdv", [None, 21.0])
def test_item1_all_w2_route_whole_trips(front, vdv):
    route = _flat_route()
    plan = so.optimise_speeds(front, route, whole_trips=True, vdv_limit=vdv)
    assert plan.success and plan.trips_per_day == int(plan.trips_per_day) >= 1
    assert plan.exposure <= 1.15 * (1 + 1e-9)
    if vdv is not None:
        assert plan.vdv_estimate <= vdv * (1 + 1e-9)
    _honest(plan)
    # one more trip would exceed the limits: on w = 2 the dose per trip is fixed
    k = [so.mean_square(front, s.road, 1.0, weighting="Wk") * s.length / 3600.0
         for s in route.segments]
    n = plan.trips_per_day
    if vdv is None:
        assert math.sqrt((n + 1) * sum(k) / 8.0) > 1.15 or \
            (n + 1) * sum(s.length / s.speed_limit for s in route.segments) / 3600 > 8.0


def test_item1_cli_all_w2_whole_trips(tmp_path, capsys):
    _, path = _flat_route(tmp_path)
    for extra in ([], ["--vdv-limit", "21"]):
        assert main(["trips", "--whole-trips", "--route", str(path), "--json", *extra]) == 0
        d = json.loads(capsys.readouterr().out)
        assert d["whole_trips"] and d["success"]


# ----- item 4: limits nothing reaches, limits no plan meets, extreme routes -------------

@pytest.mark.parametrize("limit", [10.0])  # the plausible range's top (issue 16, 5.5)
def test_item4_unreachable_exposure_limit_is_the_speed_limit_plan(front, route, limit):
    plan = so.optimise_speeds(front, route, exposure_limit=limit)
    assert plan.success and plan.certificate["global"]
    assert all(v == pytest.approx(110.0, rel=1e-12) for v in plan.speeds_kmh.values())
    assert not any(name in plan.message for name in SOLVER_NAMES)


@pytest.mark.parametrize("kw", [{"exposure_limit": 0.01}, {"tyre_force_ratio_limit": 1e-3},
                                {"travel_rms_limit": 1e-4}, {"vdv_limit": 0.1}])  # ranges' foot
def test_item4_tiny_limits_give_a_slow_verified_plan(front, route, kw):
    plan = so.optimise_speeds(front, route, **kw)
    assert plan.success and plan.certificate["verified"]
    assert all(0 < v <= 110 * (1 + 1e-12) for v in plan.speeds_kmh.values())
    assert min(plan.speeds_kmh.values()) < 1.0
    _honest(plan)
    assert not any(name in plan.message for name in SOLVER_NAMES)


def test_item4_extreme_routes(front):
    long = Route((Segment("long", 1e15, so.PowerLawRoad(1e-6, 2.5), 30.0),))
    plan = so.optimise_speeds(front, long)
    assert plan.success and plan.trips_per_day < 1e-8
    slow = Route((Segment("slow", 1e4, so.PowerLawRoad(1e-6, 2.5), 1e-9 / 3.6),))
    assert so.optimise_speeds(front, slow).success


def test_item4_cli_exit_codes(capsys):
    assert main(["trips", "--exposure-limit", "10", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and set(d["speeds_kmh"].values()) == {110.0}
    assert main(["trips", "--exposure-limit", "0.01", "--json"]) == 0
    capsys.readouterr()
    assert main(["trips", "--whole-trips", "--exposure-limit", "0.01"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lowest A(8)" in err[0]
    assert not any(name in err[0] for name in SOLVER_NAMES)


# ----- item 6: the Python API raises SuspoptError naming the field ----------------------

def test_item6_api_errors_name_the_field(front, route):
    with pytest.raises(so.SuspoptError, match="speeds_kmh"):
        so.evaluate_speeds(front, route, "110,110,110")
    with pytest.raises(so.SuspoptError, match="speeds_kmh"):
        so.evaluate_speeds(front, route, ["a", "b", "c"])
    with pytest.raises(so.SuspoptError, match="exposure_limit"):
        so.optimise_speeds(front, route, exposure_limit=np.array([1, 2]))
    with pytest.raises(so.SuspoptError, match="segment 0"):
        Route(("a", "b"))
    with pytest.raises(so.SuspoptError, match="segments"):
        Route("ab")
    with pytest.raises(so.SuspoptError, match="road"):
        Segment("a", 1.0, None, 1.0)
    with pytest.raises(so.SuspoptError, match="length"):
        Segment("a", np.array([1.0, 2.0]), so.PowerLawRoad(1e-6, 2.5), 1.0)
    with pytest.raises(so.SuspoptError, match="vdv_limit"):
        Limits(vdv_limit="21")
    with pytest.raises(so.SuspoptError, match="scan_points"):
        so.codesign(front, route, scan_points=7.5)


# ----- item 13 and defect 3: certificates and messages that cannot lie -----------------

def test_item13_global_needs_a_finite_small_gap(front):
    route = _flat_route()
    for kw in ({"exposure_limit": 0.3}, {"exposure_limit": 0.3, "whole_trips": True},
               {"vdv_limit": 5.0}):
        try:
            plan = so.optimise_speeds(front, route, **kw)
        except so.InfeasibleError:
            continue
        _honest(plan)


def test_defect3_success_has_no_default_and_message_follows_verification(front, route):
    plan = so.optimise_speeds(front, route)
    fields = {k: getattr(plan, k) for k in ("speeds_kmh", "segment_weighted_rms",
                                            "segment_hours", "segment_tyre_force_ratio",
                                            "segment_travel_rms", "trip_hours",
                                            "trips_per_day", "exposure")}
    with pytest.raises(TypeError):
        OptimalSpeedPlan(**fields)
    limits = Limits()
    bad = plan_message(plan, limits, {"verified": False, "global": True},
                       {"exposure_a8": (1.2, 1.15)})
    assert "verification failed" in bad and "certified" not in bad and "exposure_a8" in bad
    good = plan_message(plan, limits, {"verified": True, "global": True},
                        {"exposure_a8": (1.15, 1.15)})
    assert "certified global optimum" in good


# ----- item 16: tiny speeds are printed, not rounded to 0.00 ----------------------------

def test_item16_tiny_speeds_are_printed(front, route):
    plan = so.optimise_speeds(front, route, tyre_force_ratio_limit=1e-3)
    v = min(plan.speeds_kmh.values())
    assert v < 0.005
    text = plan_text(plan.to_dict(), "plan")
    assert f"{v:.3g}" in text and " 0.00 " not in text


# ----- item 18: whole trips are searched, not enumerated --------------------------------

def test_item18_short_route_whole_trips_searches_the_count(front):
    route = Route((Segment("x", 10.0, so.PowerLawRoad(1e-5, 2.5), 30.0),))
    t0 = time.perf_counter()
    plan = so.optimise_speeds(front, route, whole_trips=True)
    assert time.perf_counter() - t0 < 30.0
    assert plan.success and plan.trips_per_day > 1000
    assert plan.certificate["candidates_checked"] <= 64
    _honest(plan)


# ----- item 19: the codesign scan is sized before it is allocated -----------------------

def test_item19_codesign_scan_memory_refused(front, route, capsys):
    t0 = time.perf_counter()
    with pytest.raises(so.ResourceLimitError, match="scan points"):
        so.codesign(front, route, scan_points=5000)
    assert time.perf_counter() - t0 < 5.0
    assert main(["codesign", "--scan-points", "5000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "memory budget" in err[0]


# ----- item 20: long routes on the convex path, no warnings ----------------------------

def test_item20_ten_thousand_segments_convex(front):
    rng = np.random.default_rng(0)
    n = 10_000
    segs = tuple(Segment(f"s{i}", float(rng.uniform(1.0, 20.0)),
                         so.PowerLawRoad(float(rng.choice([1e-6, 1e-5, 1e-4])),
                                         float(rng.choice([2.0, 2.5, 3.0]))), 30.0)
                 for i in range(n))
    route = Route(segs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t0 = time.perf_counter()
        plan = so.optimise_speeds(front, route)
        assert time.perf_counter() - t0 < 60.0
        whole = so.optimise_speeds(front, route, whole_trips=True)
    for p in (plan, whole):
        assert p.success and p.certificate["global"]
        _honest(p)
    assert plan.exposure == pytest.approx(1.15, rel=1e-9)


def test_item20_nonconvex_gradients_are_diagonal_and_exact(front):
    from suspopt.trips.general import _Groups, segment_slopes

    n = np.geomspace(1e-3, 10.0, 30)
    route = Route((Segment("a", 1e3, so.PowerLawRoad(1e-5, 1.5), 30.0),
                   Segment("b", 2e3, so.PowerLawRoad(1e-6, 2.5), 30.0),
                   Segment("t", 1e3, so.TabulatedRoad.sample(so.PowerLawRoad(1e-5, 2.0), n),
                           30.0)))
    grid = suspopt.spectra.kernel.default_grid()
    x = np.log([10.0, 20.0, 15.0])
    a2, da2 = segment_slopes(_Groups(route), x, front, grid)
    for i, s in enumerate(route.segments):
        v = np.exp(x[i])
        assert a2[i] == pytest.approx(so.mean_square(front, s.road, v, weighting="Wk"),
                                      rel=1e-12)
        h = 1e-5
        fd = (so.mean_square(front, s.road, v * np.exp(h), weighting="Wk")
              - so.mean_square(front, s.road, v * np.exp(-h), weighting="Wk")) / (2 * h)
        assert da2[i] == pytest.approx(fd, rel=1e-6)


# ----- item 21: the codesign header names each field's unit -----------------------------

def test_item21_codesign_header_units(capsys):
    assert main(["codesign", "--bounds", "damping=2000:6000", "--scan-points", "5",
                 "--tyre-force-ratio-limit", "0.3"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert "damping = " in head and "Ns/m" in head and "N/m," not in head
    assert "[N/m, Ns/m]" not in head


# ----- fuzz: routes and limits -----------------------------------------------------------

_segment = st.tuples(st.floats(1e-1, 1e6), st.sampled_from([1e-8, 1e-6, 1e-4, 1e-2]),
                     st.sampled_from([2.0, 2.25, 2.5, 3.0, 4.0]), st.floats(0.1, 60.0))
_limit = st.one_of(st.none(), st.floats(1e-9, 1e9))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(segs=st.lists(_segment, min_size=1, max_size=4), exposure=st.floats(1e-9, 1e300),
       tyre=_limit, travel=_limit, vdv=_limit, whole=st.booleans(),
       hours=st.floats(0.1, 24.0))
def test_fuzz_routes_and_limits(front, segs, exposure, tyre, travel, vdv, whole, hours):
    route = Route(tuple(Segment(f"s{i}", L, so.PowerLawRoad(phi, w), v)
                        for i, (L, phi, w, v) in enumerate(segs)), driving_hours=hours)
    try:
        plan = so.optimise_speeds(front, route, exposure_limit=exposure,
                                  tyre_force_ratio_limit=tyre, travel_rms_limit=travel,
                                  vdv_limit=vdv, whole_trips=whole)
    except so.SuspoptError as exc:  # InfeasibleError included: a one-line reason
        msg = str(exc)
        assert "\n" not in msg and not any(name in msg for name in SOLVER_NAMES)
        assert "np.float64" not in msg
        return
    _honest(plan)
    assert plan.success, plan.message
    assert all(0 < plan.speeds_kmh[s.name] <= s.speed_limit * 3.6 * (1 + 1e-12)
               for s in route.segments)
    assert plan.exposure <= exposure * (1 + 1e-6)
