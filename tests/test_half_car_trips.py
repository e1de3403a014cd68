"""Half-car speed plans at the seat (issue 10): certified optimum, brute force, special cases."""

import numpy as np
import pytest

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.closed_forms import find_polynomials
from suspopt.models.half_car import half_car
from suspopt.models.half_car_dynamics import HALF_CAR_DYNAMICS
from suspopt.models.seat import Seat
from suspopt.roads.psd import PowerLawRoad, TabulatedRoad
from suspopt.trips import Route, Segment, evaluate_speeds, optimise_speeds
from suspopt.trips.plan import plan_spec
from suspopt.trips.rule_response import Channel, cos_range, model_response, wheel_gains
from suspopt.units import KMH

SEAT = Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
#: A soft, high seat behind the centre of gravity: the fore-aft axis binds.
HIGH_SEAT = Seat(mass=80.0, stiffness=8000.0, damping=600.0, position=-0.8, height=1.2)


@pytest.fixture(scope="module")
def route():
    return Route([Segment("rough", 10_000.0, PowerLawRoad(1e-5, 2.5), 110 * KMH),
                  Segment("very_rough", 5_000.0, PowerLawRoad(1e-4, 2.0), 110 * KMH)],
                 driving_hours=8.0)


@pytest.fixture(scope="module")
def seat_plan(route):
    hc = half_car(so.reference_car(), seat=SEAT)
    return hc, optimise_speeds(hc, route, exposure_limit=0.5)


def _brute(hc, route, limit, n=241):
    """Best fractional trips of a dense grid of speed pairs, by the same model."""
    channels, index = plan_spec(hc).channels()
    v = np.geomspace(1.0, route.segments[0].speed_limit, n)
    resp = model_response(hc, [s.road for s in route.segments], [1.0, 1.0], channels)
    ms = [resp.evaluate(k, v)[0] for k in range(2)]
    t = [s.length / v / 3600.0 for s in route.segments]
    trip = t[0][:, None] + t[1][None, :]
    axes = [index[a] for a in ("axis_z", "axis_x") if a in index]
    a8 = np.max([np.sqrt(route.driving_hours / trip * (ms[0][c][:, None] * t[0][:, None]
                                                       + ms[1][c][None, :] * t[1][None, :])
                         / 8.0) for c in axes], axis=0)
    ok = a8 <= limit
    return float(np.max(np.where(ok, route.driving_hours / trip, 0.0))), ok, trip


def test_seat_plan_certified_and_beats_brute_force(seat_plan, route):
    hc, plan = seat_plan
    cert = plan.certificate
    assert plan.success and cert["verified"]
    assert cert["global"] and cert["relative_gap"] < 1e-6
    assert plan.binding_axis == "z" and set(plan.exposure_axes) == {"z", "x"}
    assert plan.exposure == pytest.approx(0.5, rel=1e-6)
    best, ok, trip = _brute(hc, route, 0.5)
    assert plan.trips_per_day >= best * (1 - 1e-9)          # at least the brute force's best
    assert plan.trips_per_day >= best * (1 - 1e-9) and plan.trips_per_day <= best * 1.01
    # the certificate's bound holds for every feasible plan of the brute force
    assert np.all(route.driving_hours / trip[ok] <= cert["trips_per_day_upper_bound"]
                  * (1 + 1e-12))


def test_plan_is_the_model_as_evaluated_and_close_to_default_rule(seat_plan, route):
    hc, plan = seat_plan
    again = evaluate_speeds(hc, route, plan.speeds_kmh)
    assert again.exposure == pytest.approx(plan.exposure, rel=1e-12)
    assert plan.certificate["default_rule_relative_difference"] < 1e-8
    # the directive's value from so.seat_exposure per segment, time-weighted
    a8_sq = 0.0
    for s in route.segments:
        e = so.seat_exposure(hc, s.road, plan.speeds_kmh[s.name] * KMH)
        a8_sq += e.a_wz ** 2 * plan.segment_hours[s.name] / 8.0
    assert np.sqrt(a8_sq) == pytest.approx(plan.exposure_axes["z"], rel=1e-8)


def test_dynamic_index_one_without_seat_is_the_quarter_car():
    # waviness > 2 (on w = 2 the dose per trip does not depend on the speed: flat Lagrangian)
    route = Route([Segment("smooth", 20_000.0, PowerLawRoad(1e-6, 3.0), 110 * KMH),
                   Segment("rough", 10_000.0, PowerLawRoad(1e-5, 2.5), 110 * KMH)])
    car = so.reference_car()
    hc = half_car(car)  # dynamic index 1, no seat: exposure at the front body
    plan = optimise_speeds(hc, route, exposure_limit=0.3)
    quarter = optimise_speeds(car.corner("front"), route, exposure_limit=0.3)
    assert plan.exposure_point.startswith("front body")
    assert plan.trips_per_day == pytest.approx(quarter.trips_per_day, rel=1e-7)
    for name in route.names:
        assert plan.speeds_kmh[name] == pytest.approx(quarter.speeds_kmh[name], rel=1e-5)
    assert plan.certificate["global"]


def test_fore_aft_axis_binds_for_a_high_soft_seat(route):
    hc = half_car(so.reference_car(), seat=HIGH_SEAT)
    plan = optimise_speeds(hc, route, exposure_limit=0.5)
    assert plan.binding_axis == "x" and plan.certificate["binding_axis"] == "x"
    assert plan.exposure_axes["x"] == pytest.approx(0.5, rel=1e-6)
    assert plan.exposure_axes["z"] < 0.5
    assert plan.certificate["global"] and plan.success
    best, _, _ = _brute(hc, route, 0.5, n=161)
    assert plan.trips_per_day >= best * (1 - 1e-9)


def test_cell_bounds_contain_the_model():
    rng = np.random.default_rng(1)
    lo = rng.uniform(-30, 30, 20000)
    hi = lo + rng.uniform(0, 8, 20000)
    mn, mx = cos_range(lo, hi)
    c = np.cos(lo[:, None] + (hi - lo)[:, None] * np.linspace(0, 1, 101)[None, :])
    assert np.all(c.min(1) >= mn - 1e-12) and np.all(c.max(1) <= mx + 1e-12)
    hc = half_car(so.reference_car(), seat=SEAT)
    resp = model_response(hc, [PowerLawRoad(1e-5, 2.5)], [1.0],
                           [Channel("seat_accel_z", "Wk"), Channel("rear_tyre_force", None)])
    va = np.geomspace(1.0, 30.0, 60)
    vb = va * 1.02
    b_lo, b_hi, d_lo, d_hi = resp.bounds(0, va, vb, True)
    v = np.exp(np.log(va)[:, None] + np.log(1.02) * np.linspace(0, 1, 25)[None, :])
    val, der = (x.reshape(2, 60, 25) for x in resp.evaluate(0, v.ravel()))
    assert np.all(val.min(2) >= b_lo * (1 - 1e-12)) and np.all(val.max(2) <= b_hi * (1 + 1e-12))
    assert np.all(der.min(2) >= d_lo - 1e-12 * np.abs(d_lo))
    assert np.all(der.max(2) <= d_hi + 1e-12 * np.abs(d_hi))


@pytest.mark.parametrize("seat", [None, SEAT])
def test_plan_gains_from_the_transfer_polynomials_are_the_equations_of_motion(seat):
    """The half car's plan response comes from its transfer polynomials (its registered
    hook); the products H_i conj(H_j) of its wheels equal a per-frequency numpy solve of
    its second-order equations (independent oracle), and the model's whole rule response
    the generic residue form's (the same car without the hook)."""
    hc = half_car(so.reference_car(), seat=seat)
    outputs = (("seat_accel_z", "seat_accel_x") if seat else ("front_body_accel",)) + (
        "pitch_accel", "front_tyre_force", "rear_travel")
    channels = [Channel(o, None) for o in outputs]
    omega = 2 * np.pi * np.geomspace(0.1, 50.0, 40)
    g, scale = wheel_gains(hc, omega, channels)
    m = hc.matrices()
    M, C, K, Kr, Cr = (np.asarray(x) for x in (m.mass, m.damping, m.stiffness,
                                                m.road_stiffness, m.road_damping))
    rows = [hc.output_names.index(o) for o in outputs]
    for k, om in enumerate(omega):
        s = 1j * om
        q = np.linalg.solve(M * s * s + C * s + K, Kr + s * Cr)               # (n, wheels)
        h = ((np.asarray(m.c_d) + s * np.asarray(m.c_v) + s * s * np.asarray(m.c_a)) @ q
             + np.asarray(m.d_d) + s * np.asarray(m.d_v))[rows]               # (C, wheels)
        for i, j in ((0, 0), (1, 1), (0, 1)):
            want = h[:, i] * np.conj(h[:, j])
            got = scale[:, k] * g[:, i, k] * np.conj(g[:, j, k])
            np.testing.assert_allclose(got, want, rtol=1e-9,
                                       atol=1e-12 * np.max(np.abs(h) ** 2))
    generic = so.LinearModel(HALF_CAR_DYNAMICS[hc.seat_kind], hc.fields, hc.wheels, name="generic",
                             values=hc.values)
    assert find_polynomials(generic) is None and find_polynomials(hc) is not None
    roads, v = [PowerLawRoad(1e-5, 2.5)], np.geomspace(1.0, 30.0, 9)
    fast = model_response(hc, roads, [1.0], channels).evaluate(0, v)[0]
    slow = model_response(generic, roads, [1.0], channels).evaluate(0, v)[0]
    np.testing.assert_allclose(fast, slow, rtol=1e-9)


def test_half_car_plan_refuses_tables_and_grids(route):
    hc = half_car(so.reference_car(), seat=SEAT)
    table = Route([Segment("t", 1000.0, TabulatedRoad([0.01, 1.0], [1e-4, 1e-8]), 20.0)])
    with pytest.raises(SuspoptError, match="power-law"):
        optimise_speeds(hc, table)
    with pytest.raises(SuspoptError, match="grid"):
        optimise_speeds(hc, route, grid=so.FrequencyGrid.default())
