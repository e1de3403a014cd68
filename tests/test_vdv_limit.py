"""The eVDV limit (EU 2002/44/EC, VDV <= 21 m/s^1.75) in the speed optimiser and codesign.

The day's estimated VDV is eVDV = (sum_i (1.4 a_wi)^4 T_i)^(1/4), T_i in seconds
(ISO 2631-1 / BS 6841).  The brute force below computes it from model rms values on a
speed grid, independently of the optimiser.
"""

import dataclasses
import json

import numpy as np
import pytest

import suspopt as so
import suspopt.metrics.iso2631
import suspopt.spectra.kernel
from suspopt.cli import main
from suspopt.trips import Route
from suspopt.trips.codesign import trip_time_and_gradient, trip_time_batch
from suspopt.trips.convex import cp_dose, cvxpy_solver
from suspopt.trips.duals import dual_solve_vdv
from suspopt.trips.limits import Limits
from suspopt.trips.optimise import power_coefficients


def brute_force(qc, route, a8_limit, vdv_limit, speeds_kmh, whole=None):
    """Max trips over all grid combinations with A(8) <= a8_limit and eVDV <= vdv_limit.

    ``whole``: a fixed whole number of trips instead of the fractional count; then the
    return value is the lowest eVDV of those trips that fit the day and meet A(8)."""
    lengths = np.array([s.length for s in route.segments])
    t, a2 = [], []
    for seg, vk in zip(route.segments, speeds_kmh, strict=True):
        vk = np.asarray(vk, float)
        vk = vk[(vk > 0) & (vk <= seg.speed_limit * 3.6 + 1e-9)]
        t.append(lengths[len(t)] / (vk / 3.6) / 3600.0)
        a2.append(so.rms(qc, seg.road, vk / 3.6, weighting="Wk") ** 2)
    grids = [np.asarray(v, float) for v in speeds_kmh]
    ix = np.ix_(*[np.arange(len(x)) for x in t])
    tt = sum(t[k][ix[k]] for k in range(3))
    dose2 = sum((a2[k] * t[k])[ix[k]] for k in range(3))
    dose4 = sum((a2[k] ** 2 * t[k])[ix[k]] for k in range(3))
    trips = route.driving_hours / tt if whole is None else np.full(tt.shape, float(whole))
    a8 = np.sqrt(trips * dose2 / 8.0)
    evdv = (1.4 ** 4 * 3600.0 * trips * dose4) ** 0.25
    if whole is not None:
        ok = (a8 <= a8_limit) & (whole * tt <= route.driving_hours)
        return float(np.min(np.where(ok, evdv, np.inf)))
    score = np.where((a8 <= a8_limit) & (evdv <= vdv_limit), trips, -np.inf)
    i = np.unravel_index(np.argmax(score), score.shape)
    return float(score[i]), [float(grids[k][i[k]]) for k in range(3)]


def brute_refined(qc, route, a8_limit, vdv_limit):
    """1 km/h grid, then grids of +-r (relative) around the best, recentred while it
    moves: near-optimal plans lie on a flat ridge (rough vs very rough speed)."""
    _, at = brute_force(qc, route, a8_limit, vdv_limit, [np.arange(1, 111, 1.0)] * 3)
    for r in (0.15, 0.15, 0.15, 0.15, 0.03, 0.006, 0.0012):
        grids = [np.minimum(v * np.exp(np.linspace(-r, r, 31)), s.speed_limit * 3.6)
                 for v, s in zip(at, route.segments, strict=True)]
        best, at = brute_force(qc, route, a8_limit, vdv_limit, grids)
    return best, at


@pytest.fixture(scope="module")
def a8_only(front, route):
    return so.optimise_speeds(front, route)


@pytest.fixture(scope="module")
def both(front, route):
    return so.optimise_speeds(front, route, exposure_limit=1.15, vdv_limit=21.0)


def test_reference_case_a8_and_vdv(front, route, both, a8_only):
    cert = both.certificate
    assert both.success and cert["global"] is True and cert["verified"]
    assert cert["relative_gap"] < 1e-9 and cert["kkt_residual"] < 1e-9
    assert both.exposure <= 1.15 * (1 + 1e-9)
    assert both.vdv_estimate <= 21.0 * (1 + 1e-9)
    assert both.vdv_estimate == pytest.approx(21.0, rel=1e-9)  # the VDV limit binds
    assert suspopt.metrics.iso2631.estimated_vdv(list(both.segment_weighted_rms.values()),
                                    list(both.segment_hours.values())) == both.vdv_estimate
    assert both.limits["vdv_limit"] == 21.0 and "eVDV" in both.message
    assert cert["multiplier_vdv"] > 0
    assert both.trips_per_day < a8_only.trips_per_day  # the A(8) optimum has eVDV ~ 38
    assert a8_only.vdv_estimate > 21.0
    fine, at = brute_refined(front, route, 1.15, 21.0)
    assert fine <= both.trips_per_day * (1 + 1e-9)  # nothing on the grid beats it
    assert fine >= both.trips_per_day * (1 - 2e-3)
    np.testing.assert_allclose(at, list(both.speeds_kmh.values()), atol=1.5)


def test_both_dose_limits_active(front, route):
    plan = so.optimise_speeds(front, route, exposure_limit=1.15, vdv_limit=30.0)
    cert = plan.certificate
    assert cert["global"] and cert["relative_gap"] < 1e-9 and cert["kkt_residual"] < 1e-9
    assert cert["active_dose_limits"] == ["exposure_a8", "vdv"]
    assert cert["multiplier_exposure"] > 0 and cert["multiplier_vdv"] > 0
    assert plan.exposure == pytest.approx(1.15, rel=1e-9)
    assert plan.vdv_estimate == pytest.approx(30.0, rel=1e-9)
    assert cert["cvxpy_trip_hours"] == pytest.approx(plan.trip_hours, rel=1e-6)
    fine, _ = brute_refined(front, route, 1.15, 30.0)
    assert fine <= plan.trips_per_day * (1 + 1e-9)
    assert fine >= plan.trips_per_day * (1 - 2e-3)


def test_vdv_only(front, route, both):
    plan = so.optimise_speeds(front, route, exposure_limit=10.0, vdv_limit=21.0)
    assert plan.certificate["global"] and plan.certificate["relative_gap"] < 1e-9
    assert plan.certificate["multiplier_exposure"] == 0.0
    assert plan.vdv_estimate == pytest.approx(21.0, rel=1e-9)
    # with A(8) <= 1.15 the VDV limit alone binds (A(8) 1.06): the same plan
    assert plan.trips_per_day == pytest.approx(both.trips_per_day, rel=1e-12)
    assert both.exposure < 1.1


def test_inactive_vdv_limit_is_the_a8_plan(front, route, a8_only):
    plan = so.optimise_speeds(front, route, vdv_limit=250.0)
    assert plan.speeds_kmh == a8_only.speeds_kmh
    assert plan.trips_per_day == a8_only.trips_per_day
    for key, value in a8_only.certificate.items():
        assert plan.certificate[key] == value, key
    assert plan.certificate["multiplier_vdv"] == 0.0
    assert a8_only.limits["vdv_limit"] is None and plan.limits["vdv_limit"] == 250.0
    whole = so.optimise_speeds(front, route, whole_trips=True)
    plan = so.optimise_speeds(front, route, whole_trips=True, vdv_limit=250.0)
    assert plan.speeds_kmh == whole.speeds_kmh and plan.trips_per_day == whole.trips_per_day


def test_whole_trips_with_vdv(front, route):
    plan = so.optimise_speeds(front, route, vdv_limit=21.0, whole_trips=True)
    cert = plan.certificate
    assert plan.whole_trips and plan.trips_per_day == 2.0
    assert cert["global"] and cert["relative_gap"] < 1e-6 and cert["verified"]
    assert plan.vdv_estimate <= 21.0 * (1 + 1e-9) and plan.exposure <= 1.15 * (1 + 1e-9)
    assert plan.trip_hours * 2 <= 8.0 * (1 + 1e-9)
    # three trips cannot meet eVDV <= 21: the lowest eVDV of three trips on a speed grid
    lowest3 = brute_force(front, route, 1.15, None, [np.arange(1, 111, 1.0)] * 3, whole=3)
    assert lowest3 > 21.0 * 1.05
    # the two trips are the fastest ones within the limits (grid check)
    v = np.arange(1, 111, 1.0)
    lowest2 = brute_force(front, route, 1.15, None, [v] * 3, whole=2)
    assert lowest2 <= 21.0


def test_whole_trips_infeasible_vdv_reports_best(front, route):
    with pytest.raises(so.InfeasibleError) as info:
        so.optimise_speeds(front, route, vdv_limit=5.0, whole_trips=True)
    best = info.value.best
    assert f"{best:.4g}" in str(info.value) and "eVDV" in str(info.value)
    # one trip: no grid plan that fits the day gets below the reported lowest eVDV
    v = np.concatenate([np.arange(0.5, 5, 0.5), np.arange(5, 111, 1.0)])
    assert brute_force(front, route, 100.0, None, [v] * 3, whole=1) >= best * (1 - 1e-9)
    ok = so.optimise_speeds(front, route, vdv_limit=best * 1.001, whole_trips=True)
    assert ok.trips_per_day == 1.0 and ok.vdv_estimate <= best * 1.001 * (1 + 1e-9)


def test_nonconvex_tabulated_route(front, route, both):
    n = np.geomspace(1e-4, 1e3, 60)
    rt = Route(tuple(dataclasses.replace(s, road=so.TabulatedRoad.sample(s.road, n))
                     for s in route.segments), 8.0)
    plan = so.optimise_speeds(front, rt, vdv_limit=21.0)
    assert "Lagrangian" in plan.certificate["method"]  # the non-convex path, now certified
    assert plan.certificate["global"] is True and plan.success
    assert plan.exposure <= 1.15 * (1 + 1e-6) and plan.vdv_estimate <= 21.0 * (1 + 1e-6)
    assert plan.trips_per_day == pytest.approx(both.trips_per_day, rel=1e-6)


def test_bad_vdv_limit(front, route):
    for bad in (0.0, -21.0, True):
        with pytest.raises(so.SuspoptError, match="vdv_limit"):
            so.optimise_speeds(front, route, vdv_limit=bad)


def test_two_constraint_dual_against_cvxpy():
    """The exact refinement against a plain cvxpy solve on random instances."""
    import cvxpy as cp

    rng = np.random.default_rng(3)
    for _ in range(6):
        p = -rng.choice([0.0, 0.5, 1.0], 4)
        q = 2 * p - 1
        lo = rng.uniform(0.05, 0.5, 4)
        alpha, beta = rng.uniform(0.1, 3.0, 4), rng.uniform(0.1, 3.0, 4)
        kcap, v4 = rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0)
        tau, lam1, lam2, gap, conv, _ = dual_solve_vdv(alpha, p, beta, q, lo, kcap, v4)
        assert conv and gap >= -1e-12 and gap <= 1e-9 * tau.sum()
        assert np.sum(alpha * tau ** p) <= kcap * tau.sum() * (1 + 1e-12)
        assert np.sum(beta * tau ** q) <= v4 * tau.sum() * (1 + 1e-12)
        x = cp.Variable(4)
        cons = [cp_dose(cp, x, alpha / kcap, p) <= cp.sum(x),
                cp_dose(cp, x, beta / v4, q) <= cp.sum(x), x >= lo]
        prob = cp.Problem(cp.Minimize(cp.sum(x)), cons)
        prob.solve(solver=cvxpy_solver())
        assert tau.sum() == pytest.approx(prob.value, rel=1e-6)


# ----- codesign -----------------------------------------------------------------------

LIMITS = {"exposure_limit": 1.15, "segment_rms_limit": None, "tyre_force_ratio_limit": 0.3,
          "travel_rms_limit": None, "vdv_limit": 21.0}


@pytest.mark.parametrize("limits", [{**LIMITS, "tyre_force_ratio_limit": None},
                                    {**LIMITS, "vdv_limit": 30.0}])
def test_envelope_gradient_with_vdv(front, route, limits):
    theta = np.array([25_000.0, 3_600.0])
    fields = ("spring_stiffness", "damping")
    load = float(front.static_wheel_load)
    grid = suspopt.spectra.kernel.default_grid()

    def f(th):
        return trip_time_and_gradient(th, front, fields, route, Limits(**limits), load, grid)

    _, g = f(theta)
    assert np.all(np.isfinite(g)) and np.any(g != 0)
    for j in range(2):
        e = np.zeros(2)
        e[j] = theta[j] * 1e-5
        assert g[j] == pytest.approx((f(theta + e)[0] - f(theta - e)[0]) / (2 * e[j]),
                                     rel=1e-5, abs=1e-14)


def test_codesign_with_vdv_limit_vs_dense_scan(car, front, route):
    res = so.codesign(car, route, tyre_force_ratio_limit=0.3, vdv_limit=21.0)
    c0 = float(front.spring_stiffness)
    cs = np.linspace(0.5 * c0, 2 * c0, 61)
    ds = np.linspace(1000.0, 9000.0, 161)
    batch = front.replace(spring_stiffness=cs[:, None], damping=ds[None, :])
    coef = power_coefficients(batch, route, None)
    tau, *_ = trip_time_batch(route, coef, Limits(**LIMITS), float(front.static_wheel_load))
    scan = float(np.max(route.driving_hours / tau.sum(axis=0)))
    assert res.trips_per_day >= scan * (1 - 1e-9)
    assert res.trips_per_day <= scan * (1 + 2e-3)
    assert res.plan.vdv_estimate <= 21.0 * (1 + 1e-9)
    assert max(res.plan.segment_tyre_force_ratio.values()) <= 0.3 * (1 + 1e-9)
    assert res.plan.limits["vdv_limit"] == 21.0
    assert res.certificate["inner"]["global"] and res.certificate["local_optimum_check"]
    # the VDV limit costs trips against the same codesign without it
    free = so.codesign(car, route, tyre_force_ratio_limit=0.3, scan_points=9)
    assert free.plan.vdv_estimate > 21.0 and free.trips_per_day > res.trips_per_day


# ----- command line -------------------------------------------------------------------

def test_cli_vdv_limit_json(capsys):
    assert main(["trips", "--json", "--vdv-limit", "21"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["vdv_estimate"] <= 21.0 * (1 + 1e-9) and d["exposure_a8"] <= 1.15 * (1 + 1e-9)
    assert d["limits"]["vdv_limit"] == 21.0 and d["certificate"]["global"] is True
    assert d["trips_per_day"] == pytest.approx(2.6038, abs=1e-4)
    with pytest.raises(SystemExit):
        main(["codesign", "--help"])
    out = capsys.readouterr().out
    assert "--vdv-limit" in out and "[m/s^1.75]" in out


def test_cli_vdv_infeasible_exit_3(capsys):
    assert main(["trips", "--whole-trips", "--vdv-limit", "5"]) == 3
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:")
    assert "lowest eVDV" in lines[0] and "Traceback" not in lines[0]
