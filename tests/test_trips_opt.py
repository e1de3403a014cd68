"""Trip-maximising speed plans: certificates, brute force, the report's hand plans."""

import dataclasses

import numpy as np
import pytest

import suspopt as so
from suspopt.trips import Route, Segment

HOURS = 8.0


def brute_force(qc, route, limit, speeds_kmh, segment_rms_limit=None):
    """Independent search: model rms at every grid speed, all combinations."""
    lengths = np.array([s.length for s in route.segments])
    grids, a2 = [], []
    for seg, vk in zip(route.segments, speeds_kmh, strict=True):
        vk = np.asarray(vk, float)
        vk = vk[(vk > 0) & (vk <= seg.speed_limit * 3.6 + 1e-9)]
        aw = so.rms(qc, seg.road, vk / 3.6, weighting="Wk")
        if segment_rms_limit is not None:
            keep = aw <= segment_rms_limit
            vk, aw = vk[keep], aw[keep]
        grids.append(vk)
        a2.append(aw**2)
    t = [lengths[i] / (grids[i] / 3.6) / 3600.0 for i in range(3)]
    tt = t[0][:, None, None] + t[1][None, :, None] + t[2][None, None, :]
    dose = ((a2[0] * t[0])[:, None, None] + (a2[1] * t[1])[None, :, None]
            + (a2[2] * t[2])[None, None, :])
    trips = route.driving_hours / tt
    a8 = np.sqrt(trips * dose / 8.0)
    trips = np.where(a8 <= limit, trips, -np.inf)
    i = np.unravel_index(np.argmax(trips), trips.shape)
    return float(trips[i]), [float(grids[k][i[k]]) for k in range(3)]


def refine_brute(qc, route, limit, best, half=1.0, step=0.02, **kw):
    grids = [np.arange(max(v - half, step), v + half + 1e-9, step) for v in best]
    return brute_force(qc, route, limit, grids, **kw)


@pytest.fixture(scope="module")
def best(front, route):
    return so.optimise_speeds(front, route, exposure_limit=1.15)


def test_optimum_is_certified_and_verified(best):
    cert = best.certificate
    assert best.success and cert["global"] is True
    assert cert["relative_gap"] < 1e-10
    assert cert["kkt_residual"] < 1e-9
    assert cert["verified"]
    assert best.exposure <= 1.15 * (1 + 1e-9)
    assert best.exposure == pytest.approx(1.15, rel=1e-9)  # the limit binds
    # cvxpy's own solution agrees with the exact dual refinement
    assert cert["cvxpy_trip_hours"] == pytest.approx(best.trip_hours, rel=1e-6)
    d = best.to_dict()
    assert d["exposure_a8"] == d["exposure"]
    assert set(d["speeds_kmh"]) == {"smooth", "rough", "very_rough"}


def test_beats_table5_hand_plan(front, route, best):
    hand = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 110, "very_rough": 14.5})
    assert hand.exposure <= 1.15  # the hand plan is admissible under the same limit
    assert best.trips_per_day > hand.trips_per_day + 0.2
    assert best.trips_per_day == pytest.approx(3.2372, abs=1e-4)


def test_beats_table4_hand_plan(front, route):
    plan = so.optimise_speeds(front, route, exposure_limit=1.15, segment_rms_limit=1.15)
    hand = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 101, "very_rough": 8.9})
    assert max(hand.segment_weighted_rms.values()) <= 1.15 and hand.exposure <= 1.15
    assert plan.certificate["global"]
    assert max(plan.segment_weighted_rms.values()) <= 1.15 * (1 + 1e-9)
    assert plan.trips_per_day >= hand.trips_per_day
    # the per-segment limit binds on rough and very rough
    assert plan.segment_weighted_rms["rough"] == pytest.approx(1.15, rel=1e-9)
    assert plan.segment_weighted_rms["very_rough"] == pytest.approx(1.15, rel=1e-9)
    coarse, at = brute_force(front, route, 1.15, [np.arange(1, 111, 1.0)] * 3,
                             segment_rms_limit=1.15)
    fine, _ = refine_brute(front, route, 1.15, at, segment_rms_limit=1.15)
    assert fine <= plan.trips_per_day * (1 + 1e-9)
    assert fine >= plan.trips_per_day * (1 - 2e-3)


def test_against_brute_force(front, route, best):
    coarse, at = brute_force(front, route, 1.15, [np.arange(1, 111, 1.0)] * 3)
    fine, at_fine = refine_brute(front, route, 1.15, at)
    assert coarse <= fine
    assert fine <= best.trips_per_day * (1 + 1e-9)  # nothing on the grid beats the optimum
    assert fine >= best.trips_per_day * (1 - 2e-3)  # and the grid gets close to it
    np.testing.assert_allclose(at_fine, list(best.speeds_kmh.values()), atol=1.5)


def test_road_holding_and_travel_limits_bind(front, route, best):
    plan = so.optimise_speeds(front, route, tyre_force_ratio_limit=0.3, travel_rms_limit=0.015)
    assert plan.certificate["global"] and plan.success
    ratios = np.array(list(plan.segment_tyre_force_ratio.values()))
    travel = np.array(list(plan.segment_travel_rms.values()))
    assert ratios.max() <= 0.3 * (1 + 1e-9) and travel.max() <= 0.015 * (1 + 1e-9)
    assert np.isclose(ratios.max(), 0.3, rtol=1e-9) or np.isclose(travel.max(), 0.015,
                                                                  rtol=1e-9)
    assert plan.trips_per_day < best.trips_per_day


def test_whole_trips(front, route):
    plan = so.optimise_speeds(front, route, whole_trips=True)
    assert plan.whole_trips and plan.trips_per_day == 3.0
    assert plan.exposure <= 1.15 * (1 + 1e-9)
    assert plan.trip_hours * 3 <= HOURS * (1 + 1e-12)
    assert plan.certificate["global"] and plan.certificate["relative_gap"] < 1e-6
    # 4 trips cannot fit: on the w = 2 road a_w^2 * time = k D does not depend on speed,
    # so 4 trips carry at least 4 k D of dose whatever the speeds
    seg = route.segment("very_rough")
    k = so.mean_square(front, seg.road, 1.0, weighting="Wk")
    assert np.sqrt(4 * k * seg.length / 3600.0 / 8.0) > 1.15


def test_whole_trips_infeasible_reports_best(front, route):
    with pytest.raises(so.InfeasibleError) as info:
        so.optimise_speeds(front, route, exposure_limit=0.5, whole_trips=True)
    best = info.value.best
    seg = route.segment("very_rough")
    k = so.mean_square(front, seg.road, 1.0, weighting="Wk")
    assert best >= np.sqrt(k * seg.length / 3600.0 / 8.0)  # the very rough dose alone
    assert f"{best:.4g}" in str(info.value)
    ok = so.optimise_speeds(front, route, exposure_limit=best * 1.001, whole_trips=True)
    assert ok.trips_per_day == 1.0 and ok.exposure <= best * 1.001 * (1 + 1e-9)


def test_flat_road_limit_infeasible(front):
    road = so.PowerLawRoad(severity=1e-3, waviness=1.0)  # rms independent of speed
    route = Route((Segment("flat", 10_000.0, road, 30.0),), 8.0)
    aw = so.rms(front, road, 1.0, weighting="Wk")
    with pytest.raises(so.InfeasibleError) as info:
        so.optimise_speeds(front, route, exposure_limit=1.15, segment_rms_limit=aw / 2)
    assert info.value.best == pytest.approx(aw, rel=1e-9)
    with pytest.raises(so.InfeasibleError) as info:
        so.optimise_speeds(front, route, exposure_limit=aw / 2)
    assert info.value.best == pytest.approx(aw, rel=1e-6)  # 8 h of driving: A(8) = a_w


def test_nonconvex_w15_road(front, route):
    segs = list(route.segments)
    segs[1] = dataclasses.replace(segs[1], road=so.PowerLawRoad(10e-6, 1.5))
    r15 = Route(tuple(segs), 8.0)
    plan = so.optimise_speeds(front, r15)
    # the Lagrangian decomposition proves it (w < 2 power law: convex in ln v per segment)
    assert plan.certificate["global"] is True and plan.success
    assert plan.certificate["relative_gap"] <= 1e-6
    assert plan.exposure <= 1.15 * (1 + 1e-9)
    coarse, at = brute_force(front, r15, 1.15, [np.arange(1, 111, 1.0)] * 3)
    fine, _ = refine_brute(front, r15, 1.15, at)
    assert fine <= plan.trips_per_day * (1 + 1e-9)
    assert fine >= plan.trips_per_day * (1 - 2e-3)


def test_tabulated_roads_take_the_general_path(front, route, best):
    n = np.geomspace(1e-4, 1e3, 60)
    rt = Route(tuple(dataclasses.replace(s, road=so.TabulatedRoad.sample(s.road, n))
                     for s in route.segments), 8.0)
    plan = so.optimise_speeds(front, rt)
    assert "Lagrangian" in plan.certificate["method"]  # the non-convex path, now certified
    assert plan.certificate["global"] is True and plan.certificate["relative_gap"] <= 1e-6
    assert plan.trips_per_day == pytest.approx(best.trips_per_day, rel=1e-6)


def test_bad_input(front, route, car):
    with pytest.raises(so.SuspoptError, match="exposure_limit"):
        so.optimise_speeds(front, route, exposure_limit=-1)
    with pytest.raises(so.SuspoptError, match="tyre_force_ratio_limit"):
        so.optimise_speeds(front, route, tyre_force_ratio_limit=0)
    with pytest.raises(so.SuspoptError, match="scalar"):
        so.optimise_speeds(front.replace(damping=np.array([1000.0, 2000.0])), route)


def test_whole_trips_need_one_trip_to_fit_the_day(front, route):
    short = Route(route.segments, driving_hours=1.0)
    with pytest.raises(so.InfeasibleError, match="more than the 1 h driving day"):
        so.optimise_speeds(front, short, whole_trips=True)
    assert so.optimise_speeds(front, short).trips_per_day == pytest.approx(1 / (160 / 110))
