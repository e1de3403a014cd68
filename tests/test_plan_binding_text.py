"""A plan's message names what binds it (issue 19 section 5): "binding axis" only when the
A(8) limit binds; otherwise the limits that do, else "speed limits bind".

Oracle: the plan's own re-evaluated values against the limits (a limit binds when the
value is within 1e-6 of it), and the segments' speed limits.
"""

import pytest
from test_plans_any_model import seated

import suspopt as so
from suspopt.units import KMH


@pytest.fixture(scope="module")
def route():
    return so.reference_route()


def test_speed_limits_bind_without_a_binding_axis(route):
    plan = so.optimise_speeds(seated(0.2), route, exposure_limit=5.0)
    assert plan.success
    assert all(plan.speeds_kmh[s.name] == pytest.approx(s.speed_limit / KMH, rel=1e-9)
               for s in route.segments)
    assert plan.exposure < 5.0 * (1 - 1e-6)           # the A(8) limit has a margin
    assert "speed limits bind (the A(8) limit has a margin)" in plan.message
    assert "binding axis" not in plan.message and "does not bind" not in plan.message


def test_a_per_segment_limit_binds(route):
    at_limits = so.evaluate_speeds(seated(0.2), route,
                                   {s.name: s.speed_limit / KMH for s in route.segments})
    cap = 0.5 * max(at_limits.segment_weighted_rms.values())
    plan = so.optimise_speeds(seated(0.2), route, exposure_limit=5.0, segment_rms_limit=cap)
    assert plan.success and plan.exposure < 5.0 * (1 - 1e-6)
    assert max(plan.segment_weighted_rms.values()) == pytest.approx(cap, rel=1e-6)
    assert "the per-segment rms limit binds (the A(8) limit has a margin)" in plan.message
    assert "binding axis" not in plan.message


def test_binding_axis_when_the_a8_limit_binds(route):
    plan = so.optimise_speeds(seated(3.0), route, exposure_limit=1.15)
    assert plan.exposure == pytest.approx(1.15, rel=1e-6)
    assert "binding axis x" in plan.message and "speed limits bind" not in plan.message
