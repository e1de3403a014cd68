"""Speed plans of two-track models (issue 18): the full car's certified plans at the seat.

Oracles: a numerical derivative and dense sampling for the rigorous speed-cell bounds of
trips.rule_response (the isotropic coherence's slope against a central difference of
roads.coherence.isotropic_coherence), so.mean_square at the plan's speeds (the
certificate's default_rule_relative_difference), and so.HalfCar's plan for the symmetric
car on identical tracks (coherence 1, seat on the centreline).
"""

import dataclasses

import numpy as np
import pytest
from scipy import special

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.roads.coherence import isotropic_coherence
from suspopt.trips.rule_response import Channel, isotropic_gamma_slope, model_response

OFF_CENTRE = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
                     lateral_position=0.35)
CENTRED = dataclasses.replace(OFF_CENTRE, lateral_position=0.0)
CHANNELS = (Channel("seat_accel_z", "Wk", 1.0), Channel("seat_accel_y", "Wd", 1.96),
            Channel("front_left_tyre_force", None, 1e-6))


def _route(coherence):
    route = so.reference_route()
    segs = [dataclasses.replace(s, road=dataclasses.replace(s.road, coherence=coherence))
            for s in route.segments]
    return dataclasses.replace(route, segments=tuple(segs))


@pytest.fixture(scope="module")
def full(car):
    return car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45, seat=OFF_CENTRE)


@pytest.mark.parametrize("w", [2.0, 2.5, 3.0])
def test_isotropic_coherence_decreases_and_its_slope_is_the_derivative(w):
    """gamma(x) strictly decreasing (A&S 9.6.28), D = -x gamma'(x) against a central
    difference, and the interval form [D(x_lo; K at x_hi), D(x_hi; K at x_lo)] contains D."""
    x = np.geomspace(1e-3, 40.0, 400)
    g = isotropic_coherence(x / (2 * np.pi), 1.0, w)
    assert np.all(np.diff(g) < 0) and g[0] > 0.99 and g[-1] < 1e-10
    nu, h = 0.5 * w, 1e-6
    fd = -(isotropic_coherence(x * (1 + h) / (2 * np.pi), 1.0, w)
           - isotropic_coherence(x * (1 - h) / (2 * np.pi), 1.0, w)) / (2 * h)
    d = isotropic_gamma_slope(x, nu)
    np.testing.assert_allclose(d, fd, rtol=1e-5, atol=1e-8)  # difference noise
    # -x d/dx of c x^nu K_nu(x) by the product rule with scipy's K_nu' (kvp)
    c = 2.0 ** (1 - nu) / special.gamma(nu)
    oracle = -x * c * (nu * x ** (nu - 1) * special.kv(nu, x) + x ** nu * special.kvp(nu, x))
    big = d > 1e-10
    np.testing.assert_allclose(d[big], oracle[big], rtol=1e-8)
    lo = isotropic_gamma_slope(x[:-1], 0.5 * w, k_at=x[1:])
    hi = isotropic_gamma_slope(x[1:], 0.5 * w, k_at=x[:-1])
    mid = isotropic_gamma_slope(np.sqrt(x[:-1] * x[1:]), 0.5 * w)
    assert np.all(lo <= mid) and np.all(mid <= hi)


@pytest.mark.parametrize("coherence", ["isotropic", 0.3])
def test_cell_bounds_contain_the_sum_and_its_derivative(full, coherence):
    """On speed cells the bounds of E and dE/dln v contain dense samples; dE/dln v is the
    central difference of E; E is so.mean_square on the same rule (the residue form)."""
    from suspopt.spectra.engine import default_rule

    road = so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=coherence)
    r = model_response(full, [road], [4.0], CHANNELS)
    for va, vb in ((4.0, 4.4), (11.0, 11.2), (27.0, 28.0)):
        v = np.linspace(va, vb, 41)
        val, der = r.evaluate(0, v)
        lo, hi, dlo, dhi = r.bounds(0, [va], [vb], derivative=True)
        scale = np.abs(val).max(axis=1, keepdims=True)
        assert np.all(val >= lo - 1e-12 * scale) and np.all(val <= hi + 1e-12 * scale)
        dscale = np.abs(der).max(axis=1, keepdims=True) + scale
        assert np.all(der >= dlo - 1e-12 * dscale) and np.all(der <= dhi + 1e-12 * dscale)
        h = 1e-6
        up, _ = r.evaluate(0, v * np.exp(h))
        dn, _ = r.evaluate(0, v * np.exp(-h))
        err = np.abs(der - (up - dn) / (2 * h)) / dscale
        assert err.max() < 1e-6, err.max()
    rule = default_rule(full, 4.0)
    for c, ch in enumerate(CHANNELS):
        want = ch.factor * so.mean_square(full, road, 9.0, ch.output, weighting=ch.weighting,
                                          grid=rule)
        assert r.evaluate(0, [9.0])[0][c, 0] == pytest.approx(want, rel=1e-10)
    # bounds shrink linearly with the cell
    w1 = np.subtract(*r.bounds(0, [11.0], [11.2])[::-1])
    w2 = np.subtract(*r.bounds(0, [11.0], [11.1])[::-1])
    assert np.all(w2 < 0.6 * w1)


def test_full_car_plan_is_certified_at_the_seat_off_the_centreline(full):
    """The reference route (isotropic roads): certified global with a gap below 1e-6, all
    three seat axes as daily limits, the plan's rms equal to so.mean_square's."""
    plan = so.optimise_speeds(full, so.reference_route(), exposure_limit=0.8)
    cert = plan.certificate
    assert plan.success and cert["status"] == "global" and cert["relative_gap"] < 1e-6
    assert set(plan.exposure_axes) == {"x", "y", "z"}
    assert cert["default_rule_relative_difference"] < 1e-6
    assert plan.exposure == pytest.approx(0.8, rel=1e-6)
    assert plan.binding_axis in plan.message
    for s in so.reference_route().segments:
        v = plan.speeds_kmh[s.name] / 3.6
        a_y = so.rms(full, s.road, v, "seat_accel_y", weighting="Wd")
        # the plan's per-axis rms is k a_w (k_y = 1.4)
        assert plan.segment_axis_rms["y"][s.name] == pytest.approx(1.4 * a_y, rel=1e-6)
        assert a_y > 0


def test_the_y_axis_binds_on_independent_tracks(car):
    """A high seat off the centreline of a car that rolls on independent tracks: y binds."""
    seat = dataclasses.replace(OFF_CENTRE, height=1.0, lateral_position=0.4)
    fc = car.full_car(roll_inertia=300.0, front_track=1.5, rear_track=1.5, seat=seat)
    plan = so.optimise_speeds(fc, _route(0.0), exposure_limit=0.8)
    assert plan.success and plan.certificate["status"] == "global"
    assert plan.certificate["relative_gap"] < 1e-6
    assert plan.binding_axis == "y" and "binding axis y" in plan.message


def test_symmetric_full_car_on_identical_tracks_plans_as_the_half_car(car):
    """Coherence 1, a symmetric car, the seat on the centreline: the half car's plan."""
    route = _route(1.0)
    fc = car.full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5, seat=CENTRED,
                      pitch_inertia=2500.0)
    hc = car.half_car(seat=CENTRED, pitch_inertia=2500.0)
    got = so.optimise_speeds(fc, route, exposure_limit=0.8)
    want = so.optimise_speeds(hc, route, exposure_limit=0.8)
    assert got.certificate["status"] == "global" and got.binding_axis == want.binding_axis
    assert got.trips_per_day == pytest.approx(want.trips_per_day, rel=1e-6)
    for name, kmh in want.speeds_kmh.items():
        assert got.speeds_kmh[name] == pytest.approx(kmh, rel=1e-4)


def test_callable_coherence_is_refused_in_plans(full):
    route = _route(lambda n, b: np.exp(-n * b))
    with pytest.raises(SuspoptError, match="callable.*bound"):
        so.optimise_speeds(full, route, exposure_limit=0.8)


def test_modes_are_named_by_their_shapes(car):
    """so.modes names heave, pitch, roll, the axles' hop and tramp and the seat; the
    symmetric car's shared modes are the half car's; the frequencies are the state
    matrix's (so.modes of the unnamed engine path = modes_of_poles of the poles)."""
    from suspopt.spectra import modal
    from suspopt.spectra.poles import modes_of_poles

    fc = car.full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5, seat=CENTRED)
    named = so.modes(fc)
    assert list(named) == ["heave", "pitch", "roll", "front_hop", "front_tramp", "rear_hop",
                           "rear_tramp", "seat"]
    half = so.modes(car.half_car(seat=CENTRED))
    for k in ("heave", "pitch", "front_hop", "rear_hop", "seat"):
        assert named[k]["natural_hz"] == pytest.approx(half[k]["natural_hz"], rel=1e-9)
        assert named[k]["damping_ratio"] == pytest.approx(half[k]["damping_ratio"], rel=1e-9)
    assert named["roll"]["share"] > 0.9 and named["front_tramp"]["share"] > 0.5
    omega, _zeta = modes_of_poles(modal.poles(fc))
    got = sorted(m["natural_hz"] for m in named.values())
    np.testing.assert_allclose(got, np.sort(omega) / (2 * np.pi), rtol=1e-9)
    # an anti-roll bar stiffens roll and tramp only
    bar = so.modes(fc.replace(front_anti_roll_stiffness=3e4))
    assert bar["roll"]["natural_hz"] > named["roll"]["natural_hz"]
    assert bar["front_tramp"]["natural_hz"] > named["front_tramp"]["natural_hz"]
    assert bar["heave"]["natural_hz"] == pytest.approx(named["heave"]["natural_hz"], rel=1e-9)


def test_half_car_refuses_a_seat_off_the_centreline(car):
    with pytest.raises(SuspoptError, match="seat.lateral_position = 0.35"):
        car.half_car(seat=OFF_CENTRE)


def test_simulated_rms_on_two_correlated_tracks_is_the_spectral_rms():
    """so.simulate of the asymmetric full car (bars, seat off the centreline) on two-track
    realisations with coherence 0.3: the seeds' mean square agrees with the spectral one (a
    per-frequency numpy solve with the 4 x 4 input cross-spectral matrix, tests/
    test_full_car.py, on a fine Gauss-Legendre rule over the profile's band) within 4
    standard errors of the mean (the seeds' spread / sqrt(seeds): over a whole period with
    "exact" amplitudes only the cross terms of the two tracks' random phases fluctuate)
    plus 2e-3 (the profile's bins against the rule), and 5 %."""
    from test_full_car import ASYM, _asymmetric_car, _oracle_mean_squares

    from suspopt.timedomain.two_track import two_track_profile

    fc = _asymmetric_car()
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=0.3)
    v, f_lo, f_hi = 20.0, 0.5, 30.0
    outs = ("roll_accel", "seat_accel_y", "seat_accel_z", "front_left_travel")
    t, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(np.log(f_lo), np.log(f_hi), 61)
    half = 0.5 * np.diff(edges)[:, None]
    lnf = (0.5 * (edges[1:] + edges[:-1])[:, None] + half * t).ravel()
    omega = 2 * np.pi * np.exp(lnf)
    weights = (half * w).ravel() * omega                   # d omega = omega d ln f
    want = _oracle_mean_squares(ASYM, omega, weights, np.asarray(road.psd(omega, v)),
                                np.full(omega.shape, 0.3), v)
    band = (2 * np.pi * f_lo / v, 2 * np.pi * f_hi / v)
    got = []
    for seed in range(6):
        x, z = two_track_profile(road, 600.0, 0.1, float(fc.track_separation()), seed=seed,
                                 band=band)
        # the profile is periodic: two periods, the response's mean square over the last
        # (the start's transient long decayed; a whole period: no window fluctuation)
        df = so.simulate(fc, np.arange(2 * x.size) * 0.1, np.tile(z, 2), v, outs)
        got.append([float(np.mean(df[o].to_numpy()[-x.size:] ** 2)) for o in outs])
    got = np.array(got)
    mean, err = got.mean(axis=0), got.std(axis=0, ddof=1) / np.sqrt(len(got))
    for i, o in enumerate(outs):
        assert abs(mean[i] - want[o]) < 4 * err[i] + 2e-3 * want[o], (o, mean[i], want[o], err[i])
        assert mean[i] == pytest.approx(want[o], rel=0.05)
    # one row (identical tracks) rolls the car only by its asymmetry: far less roll
    df = so.simulate(fc, x, z[0], v, ("roll_accel",))
    assert float(np.mean(df["roll_accel"][df["time"] > 5.0] ** 2)) < 0.2 * want["roll_accel"]
    assert np.all(err < 0.02 * np.array([want[o] for o in outs]))     # the estimate is tight


def test_memoised_coherence_arrays_are_the_computed_ones():
    """CrossTerms.gamma / gamma_bounds are memoised across designs (same nodes, B, w and
    speeds): a second call, and a new CrossTerms of the same rule, return exactly the
    values computed afresh from isotropic_coherence and isotropic_gamma_slope, read-only;
    other speeds or another separation are not confused with them."""
    from suspopt.trips import rule_response as rr

    omega = np.geomspace(0.6, 300.0, 400)
    v = np.linspace(5.0, 30.0, 100)[:, None]

    def terms(sep):
        return rr.CrossTerms(np.zeros((1, omega.size)), np.zeros((1, 1, omega.size)),
                             np.zeros((1, 1, omega.size)), omega, sep, 2.5)

    n = omega[None, :] / (2 * np.pi * v)
    want = (isotropic_coherence(n, 1.5, 2.5), isotropic_gamma_slope(2 * np.pi * n * 1.5, 1.25))
    first = terms(1.5).gamma(v)
    again = terms(1.5).gamma(v.copy())
    for got in (first, again):
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
            assert not g.flags.writeable
    assert again[0] is first[0]                                  # the memo's
    other = terms(1.2).gamma(v)[0]
    np.testing.assert_array_equal(other, isotropic_coherence(n, 1.2, 2.5))
    np.testing.assert_array_equal(terms(1.5).gamma(v + 1.0)[0],
                                  isotropic_coherence(omega[None, :] / (2 * np.pi * (v + 1.0)),
                                                      1.5, 2.5))
    rr.GAMMA_MEMO.clear()
    fresh = terms(1.5).gamma_bounds(v, v + 0.5)                 # computed
    fresh = tuple(np.array(a) for a in fresh)
    memo = terms(1.5).gamma_bounds(v, v + 0.5)                  # recalled
    assert memo[0] is rr.GAMMA_MEMO[next(reversed(rr.GAMMA_MEMO))][0]
    for a, b in zip(memo, fresh, strict=True):
        np.testing.assert_array_equal(a, b)
    for k in range(10):                                          # fill the memo
        terms(1.0 + 0.01 * k).gamma(v)
    assert len(rr.GAMMA_MEMO) <= 6
