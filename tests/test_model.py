"""Closed-form transfer functions against state space, python-control and limits."""

import warnings

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptWarning

OUT = ("sprung_accel", "travel", "tyre_force", "sprung_disp", "unsprung_disp")


def designs(tyre_damping=True):
    return st.builds(
        so.QuarterCar,
        sprung_mass=st.floats(150, 900),
        unsprung_mass=st.floats(20, 90),
        spring_stiffness=st.floats(8e3, 1.2e5),
        damping=st.floats(0.0, 1.2e4),
        tyre_stiffness=st.floats(1e5, 4e5),
        tyre_damping=st.floats(0.0, 800.0) if tyre_damping else st.just(0.0),
    )


F_HZ = np.array([0.05, 0.3, 1.0, 1.7, 4.0, 9.5, 12.0, 25.0, 80.0])


def ss_response(A, B, C, D, s):
    x = np.linalg.solve(s * np.eye(4) - A, B)
    h = C @ x + D  # (1, n_inputs)
    u = np.array([1.0, s])[: B.shape[1]]
    return (h @ u).item()


@given(designs())
def test_closed_form_equals_state_space_and_control(qc):
    for output in OUT:
        A, B, C, D = so.state_space(qc, output)
        h = np.asarray(so.frequency_response(qc, F_HZ, output))
        ref = np.array([ss_response(A, B, C, D, 2j * np.pi * f) for f in F_HZ])
        np.testing.assert_allclose(h, ref, rtol=1e-9, atol=0)
        sys = control.ss(A, B, C, D)
        ctl = []
        for f in F_HZ:
            s = 2j * np.pi * f
            g = np.atleast_2d(sys(s))
            ctl.append((g @ np.array([1.0, s])[: B.shape[1]]).item())
        np.testing.assert_allclose(h, np.array(ctl), rtol=1e-8, atol=0)


@given(designs())
def test_low_and_high_frequency_limits(qc):
    lo, hi = np.array([1e-4]), np.array([1e5])
    # Static road lift moves both masses with the road: no travel, force, accel.
    assert abs(so.frequency_response(qc, lo, "sprung_disp")[0] - 1) < 1e-5
    assert abs(so.frequency_response(qc, lo, "unsprung_disp")[0] - 1) < 1e-5
    assert abs(so.frequency_response(qc, lo, "travel")[0]) < 1e-5
    # accel ~ (j w)^2 at low frequency
    w = 2 * np.pi * lo[0]
    acc = so.frequency_response(qc, lo, "sprung_accel")[0]
    assert acc == pytest.approx(-(w**2), rel=1e-4)
    # High frequency: tyre force tends to c_t + j w d_t, body isolated.
    tf = complex(so.frequency_response(qc, hi, "tyre_force")[0])
    wh = 2 * np.pi * hi[0]
    expect = qc.tyre_stiffness + 1j * wh * qc.tyre_damping
    assert abs(tf - expect) / abs(expect) < 1e-3
    assert abs(so.frequency_response(qc, hi, "sprung_disp")[0]) < 1e-6
    assert abs(so.frequency_response(qc, hi, "travel")[0]) < 1e-4


def test_batch_broadcasting_shape(front):
    s = np.linspace(2e4, 6e4, 5)
    d = np.linspace(1e3, 9e3, 7)
    b = front.replace(spring_stiffness=s[:, None], damping=d[None, :])
    assert b.shape == (5, 7)
    h = so.frequency_response(b, np.array([1.0, 2.0, 3.0]), "tyre_force")
    assert h.shape == (5, 7, 3)
    one = so.frequency_response(front.replace(spring_stiffness=s[3], damping=d[4]),
                                np.array([1.0, 2.0, 3.0]), "tyre_force")
    np.testing.assert_allclose(h[3, 4], one, rtol=1e-14)


@given(designs(), st.floats(3.0, 40.0), st.floats(1.5, 3.5))
def test_rms_speed_scaling_on_power_law_roads(qc, v, w):
    """rms(v) = rms(1 m/s) v^((w - 1) / 2); a drawn design with an undamped resonance in the
    band gives inf with a SuspoptWarning, and only such a design warns."""
    road = so.PowerLawRoad(severity=1e-5, waviness=w)
    grid = so.FrequencyGrid.default()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SuspoptWarning)
        r1 = so.rms(qc, road, 1.0, ("sprung_accel", "tyre_force", "travel"), grid=grid)
        rv = so.rms(qc, road, v, ("sprung_accel", "tyre_force", "travel"), grid=grid)
    warned = [c for c in caught if issubclass(c.category, SuspoptWarning)]
    assert bool(warned) == any(np.isinf(x) for x in (*r1.values(), *rv.values()))
    assert all("infinite mean square" in str(c.message) for c in warned)
    for k in r1:
        assert rv[k] == pytest.approx(r1[k] * v ** ((w - 1) / 2), rel=1e-12)


FAMILY = st.builds(  # the design family of the engine issue, around the reference car
    so.QuarterCar,
    sprung_mass=st.floats(300, 700), unsprung_mass=st.floats(30, 70),
    spring_stiffness=st.floats(15e3, 62e3), damping=st.floats(1e3, 9e3),
    tyre_stiffness=st.floats(150e3, 300e3), tyre_damping=st.just(0.0))
ROADS = st.sampled_from([(1e-6, 3.0), (10e-6, 2.5), (100e-6, 2.0)])


@given(FAMILY, st.sampled_from([(10e-6, 2.5), (100e-6, 2.0)]), st.floats(5.0, 30.0))
def test_uniform_and_default_grids_agree(qc, road_params, v):
    road = so.PowerLawRoad(*road_params)
    outs = ("sprung_accel", "tyre_force", "travel")
    a = so.rms(qc, road, v, outs, grid=so.FrequencyGrid.uniform())
    b = so.rms(qc, road, v, outs)
    # (On the smooth road, w = 3, the PSDs keep much of their area, ~omega^(4-w), near the
    # band's lower end, where the report's rule over-weights its first node by half a step:
    # up to 3e-4 in rms for soft springs at 5 m/s.  The next test shows that this is the
    # rule's own error.  Travel, ~omega^(4-w) too, differs by up to 2e-4 here even on these
    # roads, for the same reason; the next test covers it.)
    for k in ("sprung_accel", "tyre_force"):
        assert a[k] == pytest.approx(b[k], rel=1e-4)


@given(FAMILY, ROADS, st.floats(5.0, 30.0))
def test_report_rule_error_is_its_end_weights(qc, road_params, v):
    """The report's Riemann sum over-weights both end nodes by half a step: with the
    trapezoid's half weights there, it agrees with the default rule much more closely."""
    road = so.PowerLawRoad(*road_params)
    uni = so.FrequencyGrid.uniform()
    w = uni.weights.copy()
    w[[0, -1]] *= 0.5
    trap = so.FrequencyGrid(uni.freq_hz, w)
    outs = ("sprung_accel", "tyre_force", "travel")
    t = so.mean_square(qc, road, v, outs, grid=trap)
    d = so.mean_square(qc, road, v, outs)
    for k in outs:
        assert t[k] == pytest.approx(d[k], rel=5e-5)  # the rule's own error: up to 8e-4


def test_default_grid_against_quad(front, task2_road):
    from scipy.integrate import quad

    for output in ("sprung_accel", "tyre_force", "travel"):
        def g(omega, output=output):
            return float(so.response_psd(front, task2_road, 22.0, output,
                                         np.array([omega / (2 * np.pi)]))[0])
        ref, _ = quad(g, 2 * np.pi * 0.1, 2 * np.pi * 50, limit=400, epsabs=0, epsrel=1e-12,
                      points=2 * np.pi * np.array([1.0, 1.3, 8, 11, 12]))
        ms = so.mean_square(front, task2_road, 22.0, output)
        assert ms == pytest.approx(ref, rel=1e-6)


def test_natural_frequencies_eq23_24(front):
    nf = so.natural_frequencies(front)
    k = 1 / (1 / front.spring_stiffness + 1 / front.tyre_stiffness)
    assert nf["bounce_hz"] == pytest.approx(np.sqrt(k / front.sprung_mass) / (2 * np.pi))
    assert nf["hop_hz"] == pytest.approx(
        np.sqrt((front.spring_stiffness + front.tyre_stiffness) / front.unsprung_mass)
        / (2 * np.pi))


def test_modes_match_eigenvalues_and_undamped_limit(front):
    A, *_ = so.state_space(front, "travel")
    lam = np.linalg.eigvals(A)
    m = so.modes(front)
    wn = sorted(np.abs(lam[lam.imag > 0]))
    assert m["bounce"]["natural_hz"] == pytest.approx(wn[0] / (2 * np.pi), rel=1e-12)
    assert m["hop"]["natural_hz"] == pytest.approx(wn[1] / (2 * np.pi), rel=1e-12)
    # undamped: damped = natural, zeta = 0, and the coupled frequencies bracket Eqs. 23-24
    u = so.modes(front.replace(damping=0.0))
    nf = so.natural_frequencies(front)
    assert u["bounce"]["damping_ratio"] == pytest.approx(0.0, abs=1e-12)
    assert u["bounce"]["damped_hz"] == pytest.approx(u["bounce"]["natural_hz"], rel=1e-12)
    assert u["bounce"]["natural_hz"] <= nf["bounce_hz"] * (1 + 1e-12)
    assert u["hop"]["natural_hz"] >= nf["hop_hz"] * (1 - 1e-12)
    # overdamped bounce: zeta > 1, damped frequency 0
    o = so.modes(front.replace(damping=60000.0))
    assert max(o["bounce"]["damping_ratio"], o["hop"]["damping_ratio"]) > 1.0


def test_modes_batch(front):
    b = front.replace(damping=np.array([1000.0, 4500.0, 9000.0]))
    m = so.modes(b)
    assert m["bounce"]["damping_ratio"].shape == (3,)
    assert np.all(np.diff(m["bounce"]["damping_ratio"]) > 0)


def test_state_space_report_form(front):
    A, B, C, D = so.state_space(front, "tyre_force")
    assert B.shape == (4, 1)
    np.testing.assert_allclose(C, [[-230000.0, 0, 0, 0]])
    np.testing.assert_allclose(D, [[230000.0]])
    np.testing.assert_allclose(B[:, 0], [0, 0, 230000.0 / 46.25, 0])
