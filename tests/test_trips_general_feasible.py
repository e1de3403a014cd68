"""Speed plans on routes the convex program does not cover (waviness w < 2): a plan
that exists is found, and infeasibility is declared only with a proof.

Oracles: the model's own evaluation of a plan (:func:`suspopt.evaluate_speeds`) at the
slowest admissible speeds (every segment at 1e-3 of its speed limit, the lower end of
the non-convex path's speed box) and, on one segment, the A(8) of the plan's speed
raised by 0.1 % (fractional A(8) on one segment is a^2(v) H / 8 h, increasing in v for
w > 1: the optimum is the speed where A(8) equals the limit).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import InfeasibleError
from suspopt.units import KMH

#: The lower end of the non-convex path's speed box, as a fraction of the speed limit.
SLOW = 1e-3


def _route(*segs):
    return so.Route(tuple(so.Segment(f"s{i}", length, so.PowerLawRoad(severity=sev,
                                                                         waviness=w), vmax)
                          for i, (length, sev, w, vmax) in enumerate(segs)))


def _slow_plan(qc, route):
    return so.evaluate_speeds(qc, route, np.array([s.speed_limit * SLOW / KMH
                                                   for s in route.segments]))


def _holds(plan, slow, limit, vdv=None):
    assert plan.success, plan.message
    assert plan.certificate["verified"]
    assert plan.exposure <= limit * (1 + 1e-9)
    if vdv is not None:
        assert plan.vdv_estimate <= vdv * (1 + 1e-9)
    assert plan.trips_per_day >= slow.trips_per_day * (1 - 1e-12)


def test_one_w15_segment_finds_the_speed_where_a8_meets_the_limit(front):
    route = _route((20000.0, 10e-6, 1.5, 30.0))
    slow = _slow_plan(front, route)
    assert slow.exposure < 1.15  # the colleague's repro: 0.2458 <= 1.15 yet "cannot be met"
    plan = so.optimise_speeds(front, route)
    _holds(plan, slow, 1.15)
    v = plan.speeds_kmh["s0"]
    assert v < 108.0
    assert plan.exposure == pytest.approx(1.15, rel=1e-6)
    faster = so.evaluate_speeds(front, route, np.array([v * 1.001]))
    assert faster.exposure > 1.15
    assert plan.trips_per_day == pytest.approx(8.0 * v / 20.0, rel=1e-9)


def test_two_w18_segments(front):
    route = _route((20000.0, 10e-6, 1.8, 30.0), (10000.0, 20e-6, 1.8, 25.0))
    slow = _slow_plan(front, route)
    plan = so.optimise_speeds(front, route)
    _holds(plan, slow, 1.15)
    assert plan.exposure == pytest.approx(1.15, rel=1e-6)  # at the top speeds A(8) > 1.15
    cert = plan.certificate
    assert cert["lower_bound_trip_hours"] <= 8.0 / plan.trips_per_day * (1 + 1e-12)


def test_vdv_limit_on_a_w15_segment(front):
    route = _route((20000.0, 10e-6, 1.5, 30.0))
    slow = _slow_plan(front, route)
    assert slow.vdv_estimate < 9.1
    plan = so.optimise_speeds(front, route, exposure_limit=5.0, vdv_limit=9.1)
    _holds(plan, slow, 5.0, 9.1)
    assert plan.vdv_estimate == pytest.approx(9.1, rel=1e-6)


def test_proven_infeasible_reports_the_lowest_value(front):
    route = _route((20000.0, 250e-6, 1.5, 30.0), (5000.0, 250e-6 / 3, 1.3, 20.0))
    slow = _slow_plan(front, route)
    with pytest.raises(InfeasibleError, match="proven") as err:
        so.optimise_speeds(front, route)
    assert 1.15 < err.value.best <= slow.exposure * (1 + 1e-9)
    assert f"{err.value.best:.4g}" in str(err.value)


def test_vdv_proven_infeasible(front):
    route = _route((20000.0, 10e-6, 1.5, 30.0))
    slow = _slow_plan(front, route)
    with pytest.raises(InfeasibleError, match="vdv_limit = 2 .*proven") as err:
        so.optimise_speeds(front, route, exposure_limit=5.0, vdv_limit=2.0)
    assert 2.0 < err.value.best <= slow.vdv_estimate * (1 + 1e-9)


def test_a_faster_segment_lowers_a8_below_the_slow_plan(front):
    """The lowest fractional A(8) need not be at the slowest speeds: here the slow plan
    meets the limit and the plan drives the smooth segment at its limit."""
    route = _route((20000.0, 200e-6, 1.5, 30.0), (5000.0, 200e-6 / 3, 1.3, 20.0))
    slow = _slow_plan(front, route)
    plan = so.optimise_speeds(front, route)
    _holds(plan, slow, 1.15)


@pytest.mark.parametrize("kw", [dict(segment_rms_limit=0.5), dict(travel_rms_limit=0.002),
                                dict(tyre_force_ratio_limit=0.05)])
def test_per_segment_limits_on_a_w15_segment(front, kw):
    route = _route((20000.0, 10e-6, 1.5, 30.0))
    plan = so.optimise_speeds(front, route, exposure_limit=5.0, **kw)
    _holds(plan, _slow_plan(front, route), 5.0)
    (name, lim), = kw.items()
    attr = {"segment_rms_limit": "segment_weighted_rms",
            "travel_rms_limit": "segment_travel_rms",
            "tyre_force_ratio_limit": "segment_tyre_force_ratio"}[name]
    assert getattr(plan, attr)["s0"] == pytest.approx(lim, rel=1e-6)


_SEG = st.tuples(st.floats(1000.0, 50000.0), st.floats(1e-6, 300e-6), st.floats(1.2, 1.99),
                 st.floats(10.0, 35.0))


@settings(max_examples=10, deadline=None)
@given(segs=st.lists(_SEG, min_size=1, max_size=2), limit=st.floats(0.3, 2.0))
def test_plan_exists_iff_found(front, segs, limit):
    route = _route(*segs)
    slow = _slow_plan(front, route)
    try:
        plan = so.optimise_speeds(front, route, exposure_limit=limit)
    except InfeasibleError as err:
        # only with a proof: the lowest A(8) exceeds the limit, and no plan (the slowest
        # one included) reaches below it
        assert slow.exposure > limit, str(err)
        assert limit < err.best <= slow.exposure * (1 + 1e-9)
        assert "proven" in str(err)
        return
    _holds(plan, slow, limit)
