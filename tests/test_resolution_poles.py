"""Resonances flagged from the exact poles, one band rule for both models, and the half
car's rule sized against a budget (issue 16, sections 3.1, 3.5 and 5.6).

The references are plain numpy: |H|^2 from the transfer polynomials of the report's
Eqs. 19-22 and scipy.integrate.quad with breakpoints graded at the exact modes."""

import math
import re
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import IntegrationWarning, quad

import suspopt as so
from suspopt._jax import jnp, x64
from suspopt.cli import main
from suspopt.errors import ResourceLimitError, SuspoptError, SuspoptWarning
from suspopt.models.vehicle import QUARTER_CAR_RANGES
from suspopt.spectra.grid import MAX_NODES
from suspopt.spectra.grid import delay_rule_size as half_car_rule_size
from suspopt.spectra.poles import modes_of_poles, quarter_car_delta, quartic_modes
from suspopt.spectra.polynomial import half_car_grid

FRONT = so.reference_car().corner("front")
HALF = so.reference_car().half_car()
ROAD = so.PowerLawRoad(10e-6, 2.5)
V = 80 / 3.6


def _gain2(qc, omega, output):
    """|H_y(j omega)|^2 in numpy from the polynomials (the report's Eqs. 19-22)."""
    ms, mu, cs, ds, ct, dt = (float(getattr(qc, n)) for n in qc.field_names())
    s = 1j * omega
    P, T, s2 = cs + ds * s, ct + dt * s, s * s
    delta = ms * mu * s2 * s2 + ((ms + mu) * P + ms * T) * s2 + T * P
    num = {"sprung_accel": s2 * T * P, "travel": ms * s2 * T,
           "tyre_force": s2 * T * ((ms + mu) * P + ms * mu * s2)}[output]
    return abs(num / delta) ** 2


def _quad_ms(qc, road, v, output, f_min=0.1, f_max=50.0, own=1e-10):
    """Mean square by quad over [f_min, f_max] [Hz], breakpoints graded at the exact modes;
    its own error estimate asserted below ``own`` of it."""
    w, phi = float(road.waviness), float(road.severity)

    def g(omega):
        return _gain2(qc, omega, output) * v ** (w - 1) * phi * omega ** -w

    lo, hi = 2 * math.pi * f_min, 2 * math.pi * f_max
    m = so.modes(qc)
    pts = []
    for k in ("bounce", "hop"):
        wn, z = 2 * math.pi * m[k]["natural_hz"], max(min(m[k]["damping_ratio"], 1.0), 1e-12)
        pts += [wn * math.exp(sg * z * 2.0 ** j) for j in range(60) for sg in (-1, 1)
                if z * 2.0 ** j < 10]
    pts = sorted({p for p in pts if lo < p < hi} | {lo, hi})
    total = err = 0.0
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        with warnings.catch_warnings():   # roundoff short of 1e-12 is judged below instead
            warnings.simplefilter("ignore", IntegrationWarning)
            y, e = quad(g, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[:2]
        total, err = total + y, err + e
    # the reference's own error estimate, well inside the tolerance it is compared at
    assert err <= own * total, (err, total)
    return total


def test_the_numpy_reference_is_the_packages_psd():
    """The test's own |H|^2 is the package's (so the reference is independent, not wrong)."""
    qc = FRONT.replace(damping=2000.0, tyre_damping=150.0)
    f = np.array([0.3, 1.2, 4.0, 11.0, 30.0])
    for output in ("sprung_accel", "travel", "tyre_force"):
        got = so.response_psd(qc, ROAD, V, output, f)
        want = [_gain2(qc, 2 * np.pi * x, output) * V ** 1.5 * 10e-6 * (2 * np.pi * x) ** -2.5
                for x in f]
        np.testing.assert_allclose(np.ravel(got), want, rtol=1e-12)


# ------------------------------------------------------------------ 3.1: the case
@pytest.mark.parametrize("damping, low", [(1e6, 0.57), (1e5, 0.0017)])
def test_stiff_damper_tyre_bounce_is_resolved(damping, low):
    """A damper of 1e6 Ns/m locks the suspension: the corner bounces on the undamped tyre
    at 3.26 Hz with zeta = 0.0047 (uncoupled estimate: 105).  The rule missed the peak
    and returned 141.05 against quad's 330.46 (57 % low; 1e5 Ns/m: 0.17 % low), with no
    warning.  Now the mean square matches quad to 1e-9, in so.mean_square and in a sweep."""
    qc = FRONT.replace(damping=damping)
    ref = _quad_ms(qc, ROAD, V, "sprung_accel")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = so.mean_square(qc, ROAD, V, "sprung_accel")
    assert got == pytest.approx(ref, rel=1e-9), (got, ref, 1 - got / ref, low)
    if damping == 1e6:
        assert ref == pytest.approx(330.46, abs=0.01)  # the figure
    df = so.sweep(FRONT, road=ROAD, speed=V, damping=[4500.0, damping], progress=False)
    assert df["sprung_accel_rms"].iloc[1] == pytest.approx(math.sqrt(ref), rel=1e-9)


def test_stiff_damper_on_the_whole_axis_is_refused_not_wrong():
    """The whole-axis rule has no refinement: the locked corner's sharp tyre bounce is
    refused there with its frequency (before: integrated without a word, unconverged)."""
    qc = FRONT.replace(damping=1e6)
    with pytest.raises(SuspoptError, match=r"resonance at 3.26 Hz \(damping ratio 0.0047.*"
                                           r"finite band"):
        so.rms(qc, ROAD, V, grid=so.FrequencyGrid.default(0, math.inf))


def test_exact_modes_of_the_quartic_match_the_eigenvalues():
    """The closed-form factorisation (used in the kernels) against numpy's eigenvalues over
    the whole QuarterCar range box (log-uniform, dampings including 0); numpy and jax agree."""
    rng = np.random.default_rng(16)
    n = 20000
    fields = {}
    for name, (lo, hi) in QUARTER_CAR_RANGES.items():
        x = np.exp(rng.uniform(math.log(max(lo, 1e-3)), math.log(hi), n))
        if lo == 0:
            x[rng.uniform(size=n) < 0.15] = 0.0
        fields[name] = x
    qc = so.QuarterCar(**fields)
    coeffs = quarter_car_delta(qc)
    low, high, ok = quartic_modes(coeffs)
    a = np.stack(coeffs, axis=-1)
    comp = np.zeros((n, 4, 4))
    comp[:, 1:, :-1] = np.eye(3)
    comp[:, :, -1] = -a[:, :-1] / a[:, -1:]
    omega, zeta = modes_of_poles(np.linalg.eigvals(comp))
    assert ok.mean() > 0.999  # the rest is flagged and classified from the eigenvalues
    for k, (w, z) in enumerate((low, high)):
        np.testing.assert_allclose(w[ok], omega[ok, k], rtol=1e-8)
        # zeta to 1e-9 absolute where it decides a flag (zeta < 1), relative above
        np.testing.assert_allclose(z[ok], zeta[ok, k], rtol=1e-8, atol=1e-9)

    @x64
    def on_jax():
        lo_j, hi_j, ok_j = quartic_modes(tuple(jnp.asarray(c) for c in coeffs), jnp)
        return np.asarray(lo_j[1]), np.asarray(ok_j)

    z_j, ok_j = on_jax()
    both = ok & ok_j
    assert both.mean() > 0.999
    np.testing.assert_allclose(z_j[both], low[1][both], rtol=1e-8, atol=1e-12)


def test_modes_of_poles_is_so_modes():
    """The pairing of poles into modes is so.modes' (complex pairs; real poles by size)."""
    qc = FRONT.replace(damping=np.array([0.0, 10.0, 4500.0, 3e4, 1e5, 1e6]),
                       tyre_damping=np.array([0.0, 0.0, 100.0, 1e4, 0.0, 1e5]))
    a = np.stack(quarter_car_delta(qc.broadcast()), axis=-1)
    comp = np.zeros(a.shape[:-1] + (4, 4))
    comp[..., 1:, :-1] = np.eye(3)
    comp[..., :, -1] = -a[..., :-1] / a[..., -1:]
    omega, zeta = modes_of_poles(np.linalg.eigvals(comp))
    m = so.modes(qc)
    for k, name in enumerate(("bounce", "hop")):
        np.testing.assert_allclose(omega[:, k] / (2 * np.pi), m[name]["natural_hz"], rtol=1e-9)
        np.testing.assert_allclose(zeta[:, k], m[name]["damping_ratio"], rtol=1e-9, atol=1e-12)


LEGAL = st.fixed_dictionaries({
    "sprung_mass": st.floats(250.0, 700.0),
    "unsprung_mass": st.floats(25.0, 60.0),
    "spring_stiffness": st.floats(15e3, 62e3),
    "damping": st.one_of(st.just(0.0), st.floats(0.0, 1e6),
                         st.floats(0.0, 6.0).map(lambda e: 10.0 ** e)),
    "tyre_stiffness": st.floats(150e3, 300e3),
    "tyre_damping": st.one_of(st.just(0.0), st.floats(0.0, 2e3),
                              st.floats(-1.0, 5.0).map(lambda e: 10.0 ** e)),
})


@settings(max_examples=25, deadline=None)
@given(p=LEGAL, output=st.sampled_from(["sprung_accel", "travel", "tyre_force"]),
       waviness=st.floats(2.0, 3.0))
def test_default_rule_matches_quad_over_legal_designs(p, output, waviness):
    """Family: legal designs of any damping 0 .. 1e6 Ns/m and tyre damping 0 .. 1e5 Ns/m.
    The default rule (with its flags and refinement) is within 1e-7 of quad, or inf with
    a SuspoptWarning exactly when a mode in the band is undamped by the package's
    documented rule (an exact mode's damping ratio below spectral.UNDAMPED_RATIO: d_s = d_t
    = 0, or dampings so small, e.g. 1e-38 Ns/m, that no rule can integrate the peak)."""
    from suspopt.spectra.kernel import UNDAMPED_RATIO

    qc = so.QuarterCar(**p)
    road = so.PowerLawRoad(10e-6, waviness)
    if min(m["damping_ratio"] for m in so.modes(qc).values()) < UNDAMPED_RATIO:
        with pytest.warns(SuspoptWarning, match="undamped"):
            assert so.mean_square(qc, road, 20.0, output) == math.inf
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = so.mean_square(qc, road, 20.0, output)
    # quad's own error below 1e-8 (a bounce of damping ratio 1.0000032e-9, just above the
    # undamped threshold, drew 4.6e-9 on 2026-12-22, the package within 5e-8 of it)
    ref = _quad_ms(qc, road, 20.0, output, own=1e-8)
    assert got == pytest.approx(ref, rel=1e-7), (p, got, ref)


# ------------------------------------------------------------------ 3.5: one band rule
SOFT = HALF.replace(front_spring_stiffness=150.0, rear_spring_stiffness=150.0,
                    front_damping=300.0, rear_damping=300.0)  # heave 0.087 Hz


def test_half_car_resonance_outside_the_band_is_refused_as_the_quarter_cars():
    """The half car integrated a heave at 0.087 Hz over 0.1-50 Hz silently (front travel
    0.0370 m where 0.01-50 Hz gives 0.0509); the quarter car refuses a bounce below the
    band.  Both now refuse, with the same reason; a band that holds the mode integrates it."""
    with pytest.raises(SuspoptError, match="outside the band 0.1-50 Hz.*0.0869 Hz|0.0869 Hz.*"
                                           "outside the band 0.1-50 Hz"):
        so.rms(SOFT, ROAD, 20.0, "front_travel")
    with pytest.raises(SuspoptError, match="outside the band 0.1-50 Hz"):
        so.rms(FRONT.replace(spring_stiffness=100.0), ROAD, 20.0, "travel")
    wide = so.rms(SOFT, ROAD, 20.0, "front_travel",
                  grid=half_car_grid(20.0, SOFT.wheelbase, 0.01, 50.0))
    assert wide == pytest.approx(0.05087, rel=1e-3)
    # in a batch, and in a sweep (API and CLI), the same refusal
    batch = HALF.replace(front_spring_stiffness=np.array([30800.0, 150.0]),
                         rear_spring_stiffness=150.0)
    with pytest.raises(SuspoptError, match=r"entry \(1,\) of the batch \(2,\).*outside the band"):
        so.rms(batch, ROAD, 20.0, "front_travel")
    with pytest.raises(SuspoptError, match="outside the band"):
        so.sweep(SOFT, road=ROAD, speed=20.0, front_damping=[300.0, 500.0], progress=False)


def test_half_car_modes_outside_the_band_only_from_springs_not_locked_dampers():
    """Locked dampers put real poles far outside the band, yet every undamped frequency
    and every resonance is inside: integrated (refined at the sharp tyre bounce), never
    refused; the reference design is not flagged at all."""
    locked = HALF.replace(front_damping=1e6, rear_damping=1e6)
    got = so.rms(locked, ROAD, 20.0, "front_body_accel")
    fine = so.rms(locked, ROAD, 20.0, "front_body_accel",
                  grid=so.FrequencyGrid.gauss_log(0.1, 50.0, 4000, 16))
    assert got == pytest.approx(fine, rel=1e-6)
    from suspopt.spectra.polynomial import coefficients
    from suspopt.spectra.polynomial_resolution import flagged_designs

    delta = coefficients(HALF, ("front_travel",))[0][0]
    assert not any(np.any(f) for f in flagged_designs(delta, half_car_grid(20.0, 2.675), HALF))


# ------------------------------------------------------------------ 5.6: the rule's budget
def test_tiny_half_car_speed_is_refused_before_any_work():
    """so.rms(hc, road, 1e-5) raised a bare MemoryError / JaxRuntimeError (the rule grows
    like 1 / v: 1.7e8 nodes); now a ResourceLimitError naming the speed and the slowest
    one allowed, before anything is built.  That speed's rule fits."""
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError, match=r"speed = 1e-05 m/s .* more than the "
                                                 r"1,000,000 allowed.*give a speed >="):
        so.rms(HALF, ROAD, 1e-5, "front_travel")
    assert time.perf_counter() - t0 < 2.0
    try:
        so.rms(HALF, ROAD, 1e-5, "front_travel")
    except ResourceLimitError as e:
        v_min = float(re.search(r"give a speed >= ([0-9.e+-]+) m/s", str(e)).group(1))
    tau = 2.675 / v_min * (1 + 1e-3)
    assert half_car_rule_size(float(f"{tau:.3g}")) <= MAX_NODES
    assert half_car_grid(v_min, 2.675).size <= MAX_NODES + 64
    assert half_car_rule_size(2.675 / (0.5 * v_min)) > MAX_NODES


def test_tiny_half_car_speed_sweep_is_one_line_exit_2(capsys, tmp_path):
    """`suspopt sweep --model half-car --speed-kmh 0.0001` ran past 100 s or died with a
    MemoryError; now one line, exit 2, nothing written."""
    target = tmp_path / "x.csv"
    rc = main(["sweep", "--model", "half-car", "--speed-kmh", "0.0001", "--out", str(target)])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("suspopt: error: speed = 2.78e-05 m/s (0.0001 km/h) is too slow")
    assert not target.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("seat", [None, "compliant", "rigid"])
def test_half_car_undamped_frequencies_are_the_matrices_eigenvalues(seat):
    """The batched undamped frequencies that decide the band check are the generalised
    eigenvalues of half_car_matrices' K and M (every seat kind), per design of a batch."""
    import scipy.linalg

    from suspopt.models.half_car import Seat
    from suspopt.models.half_car_modes import half_car_matrices
    from suspopt.spectra.polynomial_resolution import undamped_frequencies

    car = so.reference_car()
    if seat == "compliant":
        hc = car.replace(pitch_inertia=2300.0, seat=Seat.from_frequency(
            80.0, 4.0, 0.25, position=0.3, height=0.6)).half_car()
    else:
        hc = HALF if seat is None else HALF.replace(seat_mass=80.0, seat_position=-0.4)
    batch = hc.replace(front_spring_stiffness=np.array([150.0, 30800.0, 62e3]),
                       rear_tyre_stiffness=np.array([[150e3], [300e3]]))
    got = undamped_frequencies(batch)
    assert got.shape == (2, 3, 5 if seat == "compliant" else 4)
    for i in range(2):
        for j in range(3):
            one = batch.replace(front_spring_stiffness=float(batch.front_spring_stiffness[j]),
                                rear_tyre_stiffness=float(batch.rear_tyre_stiffness[i, 0]))
            m = half_car_matrices(one)
            want = np.sqrt(np.sort(scipy.linalg.eigvals(m["K"], m["M"]).real))
            np.testing.assert_allclose(got[i, j], want, rtol=1e-10)  # QZ rounds to ~1e-12
