"""Which resonance peaks a rule integrates to the package's 1e-12 (spectra/peaks.py):
the Gauss-Legendre error bound of a Lorentzian, checked against the Lorentzian's exact
integral (arctan) and, for quarter cars, against scipy.integrate.quad of the numpy
|H|^2 of the report's Eqs. 19-22.

Before: a peak had to span 3 local node gaps; Gauss-Legendre nodes cluster at panel
ends, so a peak there spanning 7 local gaps erred 4.4e-7 and the colleague's design
(412, 25, 23150, 150, 150271, tyre damping 86: ratios 3.1 and 3.0) 6.6e-7."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

import suspopt as so
from suspopt.spectra.peaks import PEAK_TOLERANCE, peak_gap_counts, resolvable_half_widths

FRONT = so.reference_car().corner("front")


def _gain2(qc, omega, output):
    """|H_y(j omega)|^2 in numpy from the transfer polynomials (the report's Eqs. 19-22)."""
    ms, mu, cs, ds, ct, dt = (float(getattr(qc, n)) for n in qc.field_names())
    s = 1j * omega
    p, t, s2 = cs + ds * s, ct + dt * s, s * s
    delta = ms * mu * s2 * s2 + ((ms + mu) * p + ms * t) * s2 + t * p
    num = {"sprung_accel": s2 * t * p, "travel": ms * s2 * t}[output]
    return abs(num / delta) ** 2


def _quad(qc, waviness, output, v=20.0):
    """Mean square over 0.1-50 Hz by quad, breakpoints graded at the exact modes."""
    def g(omega):
        return _gain2(qc, omega, output) * v ** (waviness - 1) * 10e-6 * omega ** -waviness

    lo, hi = 2 * math.pi * 0.1, 2 * math.pi * 50.0
    pts = {lo, hi}
    for m in so.modes(qc).values():
        wn, z = 2 * math.pi * m["natural_hz"], m["damping_ratio"]
        pts |= {wn * math.exp(sg * z * 2.0 ** j) for j in range(-3, 12) for sg in (-1, 1)
                if z * 2.0 ** j < 5}
    pts = sorted(p for p in pts if lo <= p <= hi)
    return sum(quad(g, a, b, epsabs=0.0, epsrel=1e-13, limit=200)[0]
               for a, b in zip(pts[:-1], pts[1:], strict=True))


@pytest.mark.parametrize("qc", [
    so.QuarterCar(412.0, 25.0, 23150.0, 150.0, 150271.0, tyre_damping=86.0),
    # bounce at a panel end of the default rule (0.5 sqrt(5) Hz), 7 local gaps wide
    FRONT.replace(spring_stiffness=27825.8087, damping=83.73, tyre_damping=1500.0)],
    ids=["colleague", "panel-end"])
@pytest.mark.parametrize("waviness", [2.0, 3.0])
def test_lightly_damped_designs_match_quad(qc, waviness):
    for output in ("sprung_accel", "travel"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = so.mean_square(qc, so.PowerLawRoad(10e-6, waviness), 20.0, output)
        ref = _quad(qc, waviness, output)
        assert got == pytest.approx(ref, rel=2e-12), (output, got / ref - 1)
    if waviness == 3.0 and qc.damping == 150.0:
        assert so.mean_square(qc, so.PowerLawRoad(10e-6, 3.0), 20.0) == pytest.approx(
            7.7734677, rel=1e-7)  # quad's value in the report of the defect


def test_the_gap_counts_are_the_bound():
    """G_over: a Lorentzian centred on one 16-node Gauss-Legendre panel, half-width G_over
    centre gaps, errs the tolerance (to 20 %: the bound is sharp); 1.2 G_over errs < tol / 50.
    n -> inf
    gives the trapezoid rule's ln(2 / tol) / 2 pi gaps."""
    g_over, g_beyond = peak_gap_counts()
    assert g_over == pytest.approx(5.082, abs=1e-3) and g_beyond == pytest.approx(3.534, abs=1e-3)
    assert peak_gap_counts(1e-12, 10 ** 7)[0] == pytest.approx(math.log(2e12) / (2 * math.pi),
                                                                rel=1e-6)
    x, w = np.polynomial.legendre.leggauss(16)
    centre_gap = x[8] - x[7]
    for factor, most in ((1.0, 1.2 * PEAK_TOLERANCE), (1.2, PEAK_TOLERANCE / 50)):
        d = factor * g_over * centre_gap
        err = abs(np.sum(w * d / (x ** 2 + d ** 2)) - 2 * math.atan(1 / d)) / math.pi
        assert err < most
        if factor == 1.0:
            assert err > 0.5 * PEAK_TOLERANCE


@pytest.mark.parametrize("grid", [so.FrequencyGrid.default(),
                                  so.FrequencyGrid.gauss_log(0.1, 50.0, 160, 16)],
                         ids=["default", "gauss_log"])
def test_every_peak_the_criterion_passes_is_within_the_tolerance(grid):
    """Lorentzians of half-width 1e-3 ... 0.9 anywhere in 0.3-45 Hz: each one the rule's
    half-widths pass (asin zeta >= D_j) it integrates within PEAK_TOLERANCE of its exact
    integral (worst 7.9e-13 on the default rule; 3 local gaps, the former criterion,
    passed peaks erring 8e-4)."""
    u = np.log(grid.omega)
    wu = grid.weights / grid.omega
    order = np.argsort(u)
    u, wu = u[order], wu[order]
    a, b = np.log(2 * np.pi * np.array(grid.band))
    np.testing.assert_array_equal(grid.peak_half_widths, resolvable_half_widths(u))
    u0 = np.linspace(math.log(2 * math.pi * 0.3), math.log(2 * math.pi * 45.0), 1501)
    need = grid.peak_half_widths[np.clip(np.searchsorted(u, u0), 1, u.size - 1) - 1]
    old_need = 3.0 * np.diff(u)[np.clip(np.searchsorted(u, u0), 1, u.size - 1) - 1]
    worst = worst_old = 0.0
    for d in np.arcsin(np.exp(np.linspace(math.log(1e-3), math.log(0.9), 60))):
        lor = d / ((u[None, :] - u0[:, None]) ** 2 + d ** 2) / math.pi
        err = np.abs(lor @ wu - (np.arctan((b - u0) / d) - np.arctan((a - u0) / d)) / math.pi)
        worst = max(worst, float(np.max(err, where=d >= need, initial=0.0)))
        worst_old = max(worst_old, float(np.max(err, where=d >= old_need, initial=0.0)))
    assert worst <= PEAK_TOLERANCE
    if grid.name.startswith("default"):
        assert worst_old > 1e-4  # what the criterion fixes


def test_the_reference_corners_keep_the_plain_rule():
    """The reference car's corners are far from every bound (their peaks need no
    refinement): the report's numbers come from the plain default rule."""
    grid = so.FrequencyGrid.default()
    car = so.reference_car()
    qc = so.QuarterCar(**{n: np.array([float(getattr(car.corner(c), n)) for c in
                                       ("front", "rear")]) for n in FRONT.field_names()})
    flagged = so.spectra.kernel.unresolved_designs(qc, grid.log_omega,
                                                   (2 * np.pi * 0.1, 2 * np.pi * 50.0))
    assert not np.any(flagged)
