"""Half-car speed plans against a brute force over a family of cases (issue 16 §2).

The family: one to three segments, seats of 3-8 Hz at several positions and heights,
dynamic index 0.8-1.2, waviness 1.8-3, daily limits 0.3-1.15 m/s^2.  The brute force
evaluates the same model (:func:`~suspopt.trips.rule_response.model_response`,
the rule ``evaluate_speeds`` uses) on a coarse log-speed grid per segment and then on a
fine grid around its best point.  Every plan must meet its limit, must not be beaten by
the brute force, must certify (relative gap <= 1e-6) with a bound that every brute-force
plan obeys, and a plan is refused as infeasible only when no speed of the scan (the
slowest included) meets the limit.
"""

import json
import tomllib

import numpy as np
import pytest
from conftest import ISSUE_16_HALF_CAR_TOML

import suspopt as so
from suspopt.cli import main
from suspopt.errors import InfeasibleError
from suspopt.models.half_car import half_car
from suspopt.models.seat import Seat
from suspopt.models.vehicle import Vehicle
from suspopt.roads.psd import PowerLawRoad
from suspopt.trips import Route, Segment, evaluate_speeds, optimise_speeds
from suspopt.trips.linear_plan import LINEAR_MIN_SPEED
from suspopt.trips.plan import plan_spec
from suspopt.trips.rule_response import model_response
from suspopt.units import KMH

#: The plan may trail the brute force by no more than this (relative; the brute force's
#: points are plans of the same model, so the optimum is at least as good).
BEATEN_RTOL = 1e-9


def _seat(rng):
    m, f = 80.0, rng.uniform(3.0, 8.0)
    k = m * (2 * np.pi * f) ** 2
    return Seat(mass=m, stiffness=k, damping=rng.uniform(0.2, 0.4) * 2 * np.sqrt(k * m),
                position=rng.uniform(-0.8, 0.8), height=rng.uniform(0.4, 0.9))


def family_case(seed, n_seg):
    """A seeded case of the family: (half car, route, exposure limit)."""
    rng = np.random.default_rng(seed)
    hc0 = half_car(so.reference_car(), seat=_seat(rng))
    di = rng.uniform(0.8, 1.2)
    hc = hc0.replace(pitch_inertia=di * float(hc0.pitch_inertia) / float(hc0.dynamic_index))
    segs = [Segment(f"s{i}", float(rng.uniform(5e3, 40e3)),
                    PowerLawRoad(float(10 ** rng.uniform(-6, -4)), float(rng.uniform(1.8, 3.0))),
                    float(rng.choice([60.0, 80.0, 110.0])) * KMH) for i in range(n_seg)]
    return hc, Route(segs, driving_hours=8.0), float(rng.uniform(0.3, 1.15))


def brute_force(hc, route, limit, n=24, n_fine=11):
    """(best fractional trips a day, its speeds [m/s], every plan's trips on the grids,
    whether each meets the limit); 0 trips when no grid plan meets it."""
    channels, index = plan_spec(hc).channels()
    axes = [index[a] for a in ("axis_z", "axis_x") if a in index]
    segs = route.segments
    resp = model_response(hc, [s.road for s in segs], [LINEAR_MIN_SPEED] * len(segs),
                           channels)
    hours = route.driving_hours

    def scan(vs):
        ms = [resp.evaluate(k, v)[0][axes] for k, v in enumerate(vs)]
        t = [s.length / v / 3600.0 for s, v in zip(segs, vs, strict=True)]
        trip = sum(np.meshgrid(*t, indexing="ij"))
        dose = [sum(np.meshgrid(*[m[c] * tt for m, tt in zip(ms, t, strict=True)],
                                indexing="ij")) for c in range(len(axes))]
        a8 = np.max([np.sqrt(hours / trip * d / 8.0) for d in dose], axis=0)
        trips, ok = hours / trip, a8 <= limit
        if not ok.any():
            return 0.0, None, trips, ok
        i = np.unravel_index(np.argmax(np.where(ok, trips, 0.0)), trips.shape)
        return float(trips[i]), [vs[k][i[k]] for k in range(len(segs))], trips, ok

    coarse = [np.geomspace(LINEAR_MIN_SPEED, s.speed_limit, n) for s in segs]
    best, v, trips, ok = scan(coarse)
    if v is None:
        return best, v, trips, ok
    step = np.log(max(s.speed_limit for s in segs) / LINEAR_MIN_SPEED) / (n - 1)
    fine = [np.unique(np.clip(vi * np.exp(np.linspace(-2 * step, 2 * step, n_fine)),
                              LINEAR_MIN_SPEED, s.speed_limit))
            for vi, s in zip(v, segs, strict=True)]
    best2, v2, trips2, ok2 = scan(fine)
    if best2 >= best:
        return best2, v2, np.concatenate([trips.ravel(), trips2.ravel()]), \
            np.concatenate([ok.ravel(), ok2.ravel()])
    return best, v, trips, ok


def _check(hc, route, limit, plan=None):
    """``plan``: the plan ``optimise_speeds(hc, route, exposure_limit=limit)`` returned, when
    the caller already has it (solved again otherwise)."""
    best, _v, trips, ok = brute_force(hc, route, limit)
    try:
        if plan is None:
            plan = optimise_speeds(hc, route, exposure_limit=limit)
    except InfeasibleError:
        assert best == 0.0, "refused as infeasible although the brute force meets the limit"
        slow = evaluate_speeds(hc, route, [LINEAR_MIN_SPEED / KMH] * len(route.segments))
        assert slow.exposure > limit
        return None
    cert = plan.certificate
    assert plan.success and cert["verified"] and cert["status"] == "global"
    assert plan.exposure <= limit * (1 + 1e-9)
    assert plan.trips_per_day >= best * (1 - BEATEN_RTOL)
    assert cert["global"] and np.isfinite(cert["relative_gap"])
    assert cert["relative_gap"] <= 1e-6
    # the certificate's bound holds for every plan of the brute force that meets the limit
    assert np.all(np.asarray(trips)[ok] <= cert["trips_per_day_upper_bound"] * (1 + 1e-12))
    again = evaluate_speeds(hc, route, plan.speeds_kmh)
    assert again.exposure == pytest.approx(plan.exposure, rel=1e-12)
    return plan


@pytest.mark.parametrize("seed", range(10))
def test_one_segment_family(seed):
    _check(*family_case(seed, 1))


@pytest.mark.parametrize("seed", range(100, 106))
def test_two_segment_family(seed):
    _check(*family_case(seed, 2))


@pytest.mark.parametrize("seed", range(200, 203))
def test_three_segment_family(seed):
    _check(*family_case(seed, 3))


# -- the issue's cases -------------------------------------------------------------------

@pytest.fixture(scope="module")
def stiff_seat():
    """Issue 16 §2's stiff seat on the reference route: (half car, route, its certified plan
    at 1.15 m/s^2), solved once for the three tests that need that plan."""
    hc = half_car(so.reference_car(), pitch_inertia=2500.0,
                  seat=Seat(mass=80.0, stiffness=150000.0, damping=1500.0, position=-0.25,
                            height=0.5))
    route = so.reference_route()
    return hc, route, optimise_speeds(hc, route, exposure_limit=1.15)


def test_reference_route_stiff_seat_reaches_the_brute_force(stiff_seat):
    # issue 16 §2: 3.836 trips at 67.9/110/110 km/h, A(8) 1.1415 (slack), multipliers 0,
    # gap inf, success=True; a brute force reaches 3.893 at 69.2/110/110 km/h
    hc, route, plan = stiff_seat
    plan = _check(hc, route, 1.15, plan)
    assert plan.trips_per_day > 3.8929
    assert plan.exposure == pytest.approx(1.15, rel=1e-9)          # the limit binds
    assert plan.speeds_kmh["smooth"] == pytest.approx(69.19, abs=0.01)
    assert max(abs(v) for k, v in plan.certificate.items() if k.startswith("multiplier_")) > 0


def _one_segment(severity, waviness):
    return Route([Segment("one", 20_000.0, PowerLawRoad(severity, waviness), 110 * KMH)],
                 driving_hours=8.0)


ISSUE_CAR = ISSUE_16_HALF_CAR_TOML


@pytest.fixture(scope="module")
def issue_car():
    return half_car(Vehicle.from_dict(tomllib.loads(ISSUE_CAR)))


# the issue's failing one-segment cases (severity, waviness, limit) and a spread around them
ONE_SEGMENT_CASES = [(10e-6, 2.5, 0.6), (10e-6, 2.5, 0.45), (30e-6, 2.2, 0.9),
                     (100e-6, 2.0, 0.9), (100e-6, 1.8, 0.45), (100e-6, 1.8, 0.6),
                     (10e-6, 1.8, 0.9), (30e-6, 2.5, 0.45), (30e-6, 1.8, 0.6),
                     (100e-6, 2.2, 0.6), (10e-6, 2.0, 0.45), (30e-6, 2.0, 0.9)]


@pytest.mark.parametrize("severity, waviness, limit", ONE_SEGMENT_CASES)
def test_one_segment_is_the_fastest_feasible_speed(issue_car, severity, waviness, limit):
    # issue 16 §2: one-segment plans far below the fastest feasible speed with success
    # true and gap inf, or exit 2 although speeds up to 7.5 km/h meet the limit
    route = _one_segment(severity, waviness)
    v = np.geomspace(LINEAR_MIN_SPEED, 110 * KMH, 400)
    channels, index = plan_spec(issue_car).channels()
    ms = model_response(issue_car, [route.segments[0].road], [LINEAR_MIN_SPEED],
                         channels).evaluate(0, v)[0]
    # one segment, fractional trips: A(8)^2 = (8 h / 8 h) a^2 per axis
    a8 = np.sqrt(np.maximum(ms[index["axis_z"]], ms[index["axis_x"]]))
    try:
        plan = optimise_speeds(issue_car, route, exposure_limit=limit)
    except InfeasibleError:
        assert np.all(a8 > limit)
        return
    assert plan.certificate["global"] and plan.certificate["relative_gap"] <= 1e-6
    assert plan.exposure <= limit * (1 + 1e-12)
    fastest = v[a8 <= limit].max() / KMH
    assert plan.speeds_kmh["one"] >= fastest * (1 - 1e-12)


def test_one_segment_cli_case(tmp_path, capsys):
    # the issue's TOML: 28.06 km/h (A(8) 0.399, the limit not even active) while 41 km/h
    # meets 0.6 for 16.4 trips
    (tmp_path / "car.toml").write_text(ISSUE_CAR, encoding="utf-8")
    (tmp_path / "one.toml").write_text(
        '[route]\ndriving_hours = 8.0\n[[route.segment]]\nname = "one"\nlength_km = 20.0\n'
        'speed_limit_kmh = 110.0\nroad = { severity = 10e-6, waviness = 2.5 }\n',
        encoding="utf-8")
    args = ["trips", "--vehicle", str(tmp_path / "car.toml"), "--route",
            str(tmp_path / "one.toml")]
    assert main([*args, "--json", "--speeds-kmh", "41"]) == 0
    given = json.loads(capsys.readouterr().out)
    assert given["exposure_a8"] <= 0.6
    assert main([*args, "--json", "--exposure-limit", "0.6"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and d["certificate"]["global"]
    assert d["certificate"]["relative_gap"] <= 1e-6 and d["certificate"]["status"] == "global"
    assert d["speeds_kmh"]["one"] > 41.0 and d["trips_per_day"] > given["trips_per_day"]
    assert d["exposure_a8"] == pytest.approx(0.6, rel=1e-9)
    assert main([*args, "--exposure-limit", "0.6"]) == 0
    assert "certificate: global=True" in capsys.readouterr().out


def test_one_segment_cli_infeasible_is_exit_3_with_the_slowest_value(tmp_path, capsys):
    (tmp_path / "car.toml").write_text(ISSUE_CAR, encoding="utf-8")
    (tmp_path / "r.toml").write_text(
        '[route]\ndriving_hours = 8.0\n[[route.segment]]\nname = "one"\nlength_km = 20.0\n'
        'speed_limit_kmh = 110.0\nroad = { severity = 100e-6, waviness = 1.8 }\n',
        encoding="utf-8")
    assert main(["trips", "--vehicle", str(tmp_path / "car.toml"), "--route",
                 str(tmp_path / "r.toml"), "--exposure-limit", "0.6"]) == 3
    err = capsys.readouterr().err
    assert "proven" in err and "A(8) = 0.8597" in err


def test_several_segments_infeasible_only_with_a_proof(issue_car):
    # two w = 1.8 roads where even 1 m/s exceeds the limit: exit 3, proven
    route = Route([Segment("harsh", 20_000.0, PowerLawRoad(100e-6, 1.8), 110 * KMH),
                   Segment("harsher", 10_000.0, PowerLawRoad(120e-6, 1.8), 80 * KMH)],
                  driving_hours=8.0)
    best, *_ = brute_force(issue_car, route, 0.6)
    assert best == 0.0
    with pytest.raises(InfeasibleError, match="proven"):
        optimise_speeds(issue_car, route, exposure_limit=0.6)
    # a limit the slowest plan meets is planned, not refused
    slow = evaluate_speeds(issue_car, route, [LINEAR_MIN_SPEED / KMH] * 2)
    assert 0.6 < slow.exposure < 1.0
    _check(issue_car, route, 1.0)


def test_unproven_setup_for_design_searches_matches_the_certified_plan(stiff_seat):
    # PlanSetup(prove=False) is what the half-car codesign calls per design
    from suspopt.trips.decomposition import PlanSetup
    from suspopt.trips.limits import Limits
    from suspopt.trips.plan import plan_spec

    hc, route, plan = stiff_seat
    res = PlanSetup(plan_spec(hc), route, Limits(exposure_limit=1.15), prove=False).solve()
    assert route.driving_hours / res.trip == pytest.approx(plan.trips_per_day, rel=1e-3)
    assert route.driving_hours / res.trip <= plan.certificate["trips_per_day_upper_bound"]


def test_a_spent_search_budget_is_an_honest_uncertified_plan(stiff_seat):
    from suspopt.trips.branch_bound import RoutePlan
    from suspopt.trips.decomposition import PlanSetup, certificate
    from suspopt.trips.limits import Limits
    from suspopt.trips.plan import plan_spec

    hc, route, best = stiff_seat
    setup = PlanSetup(plan_spec(hc), route, Limits(exposure_limit=1.15))
    plan = RoutePlan(setup.problem(), setup.response, setup.dose, setup.kd, setup.seg_kind,
                     setup.seg_w)
    res, proven = plan.solve(max_nodes=3)
    assert not proven and np.isfinite(res.lower) and res.relative_gap > 1e-6
    assert res.lower <= best.trip_hours <= res.trip * (1 + 1e-12)   # bounds the optimum
    assert setup.meets(res.x)                                        # and is a real plan
    cert = certificate(res, route.driving_hours, None,
                       {"vdv": False, "axes": ["z", "x"], "who": "the half car",
                        "method_axes": "the seat's axes"})
    assert not cert["global"] and "nodes was spent" in cert["not_global_because"]
