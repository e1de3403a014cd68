"""Speed plans of a one-wheel LinearModel by the quarter car's convex program (issue 17).

Oracles: so.QuarterCar's own convex plan (the same car written through the contract);
the Lagrangian decomposition of the same model (the path such models took before, with
its own certified gap); the per-frequency numpy solve of the mean squares
(test_plans_any_model.oracle_axes).
"""

import dataclasses

import numpy as np
import pytest
from models_for_tests import seated_with_x
from test_linear_model import contract_half_car, contract_quarter_car
from test_plans_any_model import FIELDS, SEATED_LIMIT, oracle_axes, seated

import suspopt as so
from suspopt.models.linear import LinearModel, Wheel
from suspopt.roads.psd import PowerLawRoad
from suspopt.trips.decomposition import optimise_spec
from suspopt.trips.limits import Limits
from suspopt.trips.plan import plan_spec
from suspopt.trips.route import Route, Segment

CONVEX = "convex program"


@pytest.fixture(scope="module")
def route():
    return so.reference_route()


@pytest.fixture(scope="module")
def qc():
    return so.reference_car().corner("front")


def lagrangian(model, route, whole_trips=False, **limits):
    """The same model's plan by the decomposition (the convex dispatch switched off)."""
    spec = dataclasses.replace(plan_spec(model), power_law_exact=False)
    return optimise_spec(spec, route, Limits(**limits), whole_trips)


@pytest.mark.parametrize("kw", [{}, {"vdv_limit": 9.1}, {"tyre_force_ratio_limit": 0.3},
                                {"travel_rms_limit": 0.02}, {"segment_rms_limit": 1.15},
                                {"whole_trips": True}, {"whole_trips": True, "vdv_limit": 15.0},
                                {"exposure_limit": 0.5, "tyre_force_ratio_limit": 0.05}],
                         ids=["a8", "vdv", "tyre", "travel", "segment", "whole", "whole-vdv",
                              "a8-tyre"])
def test_contract_quarter_car_plans_as_the_quarter_car(route, qc, kw):
    ref = so.optimise_speeds(qc, route, **kw)
    mine = so.optimise_speeds(contract_quarter_car(qc), route, **kw)
    cert = mine.certificate
    assert cert["method"].startswith(("convex program", "largest feasible whole N"))
    assert mine.success and cert["global"] and cert["status"] == "global"
    assert ref.certificate["global"]
    assert mine.trips_per_day == pytest.approx(ref.trips_per_day, rel=1e-8)
    for n in route.names:
        assert mine.speeds_kmh[n] == pytest.approx(ref.speeds_kmh[n], rel=1e-8)
        assert mine.segment_tyre_force_ratio[n] == pytest.approx(
            ref.segment_tyre_force_ratio[n], rel=1e-8)
    assert mine.exposure == pytest.approx(ref.exposure, rel=1e-8)
    assert mine.vdv_estimate == pytest.approx(ref.vdv_estimate, rel=1e-8)
    assert cert["relative_gap"] <= 1e-6
    assert cert["lower_bound_trip_hours"] <= mine.trip_hours * (1 + 1e-12)


@pytest.mark.parametrize("kw", [{}, {"travel_rms_limit": 0.012}, {"whole_trips": True}],
                         ids=["a8", "travel", "whole"])
def test_seated_convex_plan_agrees_with_its_lagrangian_plan(route, kw):
    model = seated()
    mine = so.optimise_speeds(model, route, exposure_limit=SEATED_LIMIT, **kw)
    lag = lagrangian(model, route, exposure_limit=SEATED_LIMIT, **kw)
    assert CONVEX in mine.certificate["method"] or "whole N" in mine.certificate["method"]
    assert "Lagrangian" in lag.certificate["method"] or len(route.segments) == 1 \
        or kw.get("whole_trips")
    assert mine.success and mine.certificate["global"] and lag.certificate["global"]
    gap = lag.certificate["relative_gap"]
    assert abs(mine.trips_per_day / lag.trips_per_day - 1.0) <= gap + 1e-9
    if not kw:   # the limit binds: the per-frequency solve says A(8) = the limit
        assert oracle_axes(model, route, mine.speeds_kmh)["z"] == pytest.approx(
            SEATED_LIMIT, rel=1e-9)
        assert mine.trips_per_day <= lag.certificate["trips_per_day_upper_bound"] * (1 + 1e-12)
        assert lag.trips_per_day <= mine.certificate["trips_per_day_upper_bound"] * (1 + 1e-12)


def test_convex_plan_may_drive_below_the_decompositions_lowest_speed(route):
    """With eVDV binding the convex program slows the w = 2 segment below 1 m/s (as the
    quarter car's plans may): more trips than the decomposition's plan, never fewer."""
    model = seated()
    mine = so.optimise_speeds(model, route, exposure_limit=SEATED_LIMIT, vdv_limit=7.0)
    lag = lagrangian(model, route, exposure_limit=SEATED_LIMIT, vdv_limit=7.0)
    assert mine.success and mine.certificate["global"]
    assert mine.vdv_estimate == pytest.approx(7.0, rel=1e-9)
    assert min(mine.speeds_kmh.values()) < 3.6 <= min(lag.speeds_kmh.values()) * (1 + 1e-12)
    assert mine.trips_per_day > lag.trips_per_day * (1 + lag.certificate["relative_gap"])


def test_two_axes_active_at_once(route):
    """x = 0.8125 z_s'': at A(8) = 0.5 neither axis alone settles the plan; the pair's exact
    dual does, both axes at the limit (per-frequency oracle).  (The decomposition's plan
    agrees to 1.3e-15, within its gap 2.7e-7: not rerun here, 20 s.)"""
    model = seated(0.8125)
    mine = so.optimise_speeds(model, route, exposure_limit=SEATED_LIMIT)
    cert = mine.certificate
    assert "two at once" in cert["method"] and cert["global"] and mine.success
    assert cert["multiplier_exposure_z"] > 0 and cert["multiplier_exposure_x"] > 0
    want = oracle_axes(model, route, mine.speeds_kmh)
    for axis in ("z", "x"):
        assert want[axis] == pytest.approx(SEATED_LIMIT, rel=1e-9)
    assert cert["relative_gap"] <= 1e-12
    # each axis alone allows more trips (its plan exceeds the other axis): both bind
    x_only = LinearModel(seated_with_x(0.8125), FIELDS,
                         [Wheel(0.0)], exposure={"x": ("seat_accel_x", "Wd", 1.4)})
    for alone in (seated(), x_only):
        one = so.optimise_speeds(alone, route, exposure_limit=SEATED_LIMIT)
        assert one.trips_per_day > mine.trips_per_day * (1 + 1e-6)


def test_one_axis_of_two_settles_it(route):
    plan = so.optimise_speeds(seated(3.0), route, exposure_limit=1.15)
    cert = plan.certificate
    assert CONVEX in cert["method"] and "axis x alone" in cert["method"]
    assert cert["multiplier_exposure_x"] > 0 and cert["multiplier_exposure_z"] == 0.0
    want = oracle_axes(seated(3.0), route, plan.speeds_kmh)
    assert want["x"] == pytest.approx(1.15, rel=1e-9) and want["z"] < 1.15


def test_dispatch_by_wheel_inputs_and_route(route):
    hc = so.reference_car().half_car(pitch_inertia=2500.0, seat=so.Seat(
        mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6))
    assert plan_spec(seated()).power_law_exact
    assert not plan_spec(contract_half_car(hc)).power_law_exact
    # a road with w < 2 is not convex: the decomposition plans it
    flat = Route((Segment("a", 20000.0, PowerLawRoad(1e-5, 1.5), 25.0),
                  Segment("b", 30000.0, PowerLawRoad(1e-6, 3.0), 25.0)), 8.0)
    plan = so.optimise_speeds(seated(), flat, exposure_limit=0.3)
    assert "Lagrangian" in plan.certificate["method"] and plan.success
    assert np.isfinite(plan.trips_per_day)
