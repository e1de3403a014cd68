"""The International Roughness Index: published coefficients, sinusoids, spectra.

Oracles: the state-transition coefficients published for dx = 0.25 m and 0.1 m (Sayers
1995 / ASTM E1926, as every IRI program copies them); a plain loop of the ASTM
recursion; the Golden Car's frequency response by a per-frequency numpy solve of its
state equations written out here (sinusoid: IRI = 1000 (2/pi) |H| a 2 |sin(pi b/lambda)| / b);
and for a Gaussian profile E|y| = sqrt(2/pi) rms(y).
"""

import numpy as np
import pytest

import suspopt as so
from suspopt.roads.iri import (
    IRI_SPEED,
    golden_car_response,
    golden_car_transition,
    road_from_iri,
    spectral_iri,
)
from suspopt.timedomain.simulate import road_profile

# Sayers (1995), Table 1; ASTM E1926: ST and PR for 80 km/h
ST_250 = [[.9966071, 1.091514e-02, -2.083274e-03, 3.190145e-04],
          [-.5563044, .9438768, -.8324718, 5.064701e-02],
          [2.153176e-02, 2.126763e-03, .7508714, 8.221888e-03],
          [3.335013, .3376467, -39.12762, .4347564]]
PR_250 = [5.476107e-03, 1.388776, .2275968, 35.79262]
ST_100 = [[.9994014, 4.442351e-03, 2.188854e-04, 5.72179e-05],
          [-.2570548, .975036, 7.966216e-03, 2.458427e-02],
          [3.960378e-03, 3.814527e-04, .9548048, 4.055587e-03],
          [1.687312, .1638951, -19.34264, .7948701]]
PR_100 = [3.793992e-04, .2490886, 4.123478e-02, 17.65532]

K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15


def _oracle_h(wavelength):
    """z_s - z_u per unit slope input, by a solve of the state equations at one frequency."""
    a = np.array([[0, 1, 0, 0], [-K2, -C, K2, C], [0, 0, 0, 1],
                  [K2 / MU, C / MU, -(K1 + K2) / MU, -C / MU]], dtype=float)
    b = np.array([0, 0, 0, K1 / MU])
    w = 2 * np.pi * IRI_SPEED / wavelength
    x = np.linalg.solve(1j * w * np.eye(4) - a, b)
    return abs(x[0] - x[2])


@pytest.mark.parametrize("dx, st, pr", [(0.25, ST_250, PR_250), (0.1, ST_100, PR_100)])
def test_published_transition_coefficients(dx, st, pr):
    st_, pr_ = golden_car_transition(dx)
    assert st_ == pytest.approx(np.array(st), rel=2e-6)  # published to 7 digits
    # PR's first element is a small difference (1e-4 of the others): published to 4
    # digits (7e-4 relative at dx = 0.1 m); the others to 7
    assert pr_[1:] == pytest.approx(np.array(pr[1:]), rel=2e-6)
    assert pr_[0] == pytest.approx(pr[0], rel=1e-3)
    a = np.array([[0, 1, 0, 0], [-K2, -C, K2, C], [0, 0, 0, 1],
                  [K2 / MU, C / MU, -(K1 + K2) / MU, -C / MU]], dtype=float)
    b = np.array([0, 0, 0, K1 / MU])
    assert pr_ == pytest.approx(np.linalg.solve(a, (st_ - np.eye(4)) @ b), rel=1e-9)


def test_iri_matches_the_astm_loop():
    rng = np.random.default_rng(1)
    dx = 0.25
    x = np.arange(2000) * dx
    z = np.cumsum(rng.normal(size=x.size)) * 1e-3
    st, pr = (np.array(ST_250), np.array(PR_250))
    u = np.diff(z) / dx
    s0 = (z[44] - z[0]) / 11.0
    state, acc = np.array([s0, 0, s0, 0]), 0.0
    for ui in u:
        state = st @ state + pr * ui
        acc += abs(state[0] - state[2])
    # the published (rounded) coefficients against the exact ones: 1e-5 of the IRI
    assert so.iri(x, z) == pytest.approx(acc / u.size * 1000, rel=1e-4)


@pytest.mark.parametrize("wavelength", [1.5, 3.0, 10.0, 30.0])
def test_sinusoid_vs_frequency_response(wavelength):
    a, dx, b = 0.005, 0.025, 0.25
    x = np.arange(0, 4000, dx)
    z = a * np.sin(2 * np.pi * x / wavelength)
    h = _oracle_h(wavelength)
    assert golden_car_response(1 / wavelength) == pytest.approx(h, rel=1e-12)
    expected = 1000 * (2 / np.pi) * h * a * 2 * abs(np.sin(np.pi * b / wavelength)) / b
    assert so.iri(x, z) == pytest.approx(expected, rel=3e-3)  # transient of the first metres


def test_segments_average_to_the_whole():
    x, z = road_profile(so.iso8608_road("C"), 1000.0, 0.25, seed=2)  # 4000 samples
    seg = so.iri(x, z, segment_length=100.0)
    assert seg.shape == (9,)  # 3999 steps of 0.25 m: the last 399 (99.75 m) are left out
    # the 9 segments are the 3600 steps of the first 3601 samples (base length 1 sample)
    assert seg.mean() == pytest.approx(so.iri(x[:3601], z[:3601]), rel=1e-12)
    assert np.std(seg) > 0
    with pytest.raises(so.SuspoptError, match="no whole segment"):
        so.iri(x, z, segment_length=5000.0)


def test_iri_of_a_plane_and_two_tracks():
    x = np.arange(0, 200, 0.1)
    assert so.iri(x, 0.03 * x + 2.0) == pytest.approx(0.0, abs=1e-9)  # a grade is not rough
    z = 1e-3 * np.sin(2 * np.pi * x / 5)
    both = so.iri(x, np.stack([z, 2 * z]))
    assert both.shape == (2,) and both[1] == pytest.approx(2 * both[0], rel=1e-9)


@pytest.mark.parametrize("road", [so.iso8608_road("C"), so.PowerLawRoad(severity=1e-6,
                                                                          waviness=3.0)])
def test_spectral_iri_vs_long_profiles(road):
    x, z = road_profile(road, 5000.0, 0.05, seed=7, amplitudes="exact")
    # a 5 km profile's IRI: within 1 % of the spectral value (measured 0.1-0.4 % over 4 seeds)
    assert so.iri(x, z) == pytest.approx(spectral_iri(road), rel=0.01)


def test_spectral_iri_of_tables_and_measured_spectra():
    road = so.PowerLawRoad(severity=2e-5, waviness=2.5)
    table = so.TabulatedRoad.sample(road, np.geomspace(1e-3, 100.0, 60))
    assert spectral_iri(table) == pytest.approx(spectral_iri(road), rel=1e-9)
    x, z = road_profile(road, 2000.0, 0.05, seed=4, amplitudes="exact")
    measured = so.road_from_profile(x, z)  # Welch, third-octave table: within 5 %
    assert spectral_iri(measured.tabulated) == pytest.approx(so.iri(x, z), rel=0.05)
    assert spectral_iri(measured.power_law) == pytest.approx(so.iri(x, z), rel=0.05)


def test_road_from_iri_inverse():
    for value, w in ((1.0, 2.0), (4.5, 2.0), (8.0, 2.5)):
        road = road_from_iri(value, waviness=w)
        assert float(road.waviness) == w
        assert spectral_iri(road) == pytest.approx(value, rel=1e-12)
    assert spectral_iri(so.iso8608_road("A")) < spectral_iri(so.iso8608_road("B"))
    # IRI is proportional to sqrt(G_d(n0)): one class up (x4) doubles it
    assert spectral_iri(so.iso8608_road("B")) == pytest.approx(
        2 * spectral_iri(so.iso8608_road("A")), rel=1e-12)


@pytest.mark.parametrize("value, match", [(0.0, "> 0"), (-1.0, "> 0"), (120.0, "in/mi"),
                                          (float("nan"), "finite"), ([1.0, 2.0], "one number")])
def test_bad_iri_values(value, match):
    with pytest.raises(so.SuspoptError, match=match):
        road_from_iri(value)


def test_bad_profiles_for_iri():
    with pytest.raises(so.SuspoptError, match="coarser"):
        so.iri(np.arange(100) * 0.5, np.zeros(100))
    with pytest.raises(so.SuspoptError, match="too short"):
        so.iri(np.arange(100) * 0.1, np.zeros(100))
