"""Accuracy of FrequencyGrid.default() (256 nodes) against adaptive quadrature.

Target of the engine issue: mean squares within 1e-8 relative of adaptive quadrature
over 0.1-50 Hz, for every output and the Wk-weighted acceleration, over the design
family c_s 15-62 kN/m, d_s 1-9 kNs/m (m_s 502.5 / 335 kg, m_u 46.25 kg,
c_t 230 kN/m), the three reference roads and speeds 5-30 m/s.  Measured worst:
3e-13 (random designs), 2.8e-12 on a 25 x 25 lattice (FrequencyGrid.default docstring);
the tests allow 1e-10, leaving room for the reference's own error.

The integrands here are written independently of the package's kernels: plain
Python complex arithmetic on the closed form of quarter_car's docstring, and the
ISO 2631-1 weighting from its polynomials.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import suspopt as so
from suspopt.metrics.iso2631 import weighting_polynomials

ROADS = [(1e-6, 3.0), (10e-6, 2.5), (100e-6, 2.0)]
METRICS = [("sprung_accel", None), ("sprung_accel", "Wk"), ("tyre_force", None),
           ("travel", None), ("sprung_disp", None), ("unsprung_disp", None)]
WK_NUM, WK_DEN = (list(map(float, p)) for p in weighting_polynomials("Wk"))
TOL = 1e-10


def _horner(coeffs, p):
    acc = 0j
    for c in coeffs:
        acc = acc * p + c
    return acc


def _h2(ms, mu, cs, ds, ct, omega, output):
    s = 1j * omega
    P, T, s2 = cs + ds * s, complex(ct), s * s
    delta = ms * mu * s2 * s2 + ((ms + mu) * P + ms * T) * s2 + T * P
    num = {"sprung_accel": s2 * T * P, "travel": ms * s2 * T,
           "tyre_force": s2 * T * (ms * mu * s2 + (ms + mu) * P), "sprung_disp": T * P,
           "unsprung_disp": T * (ms * s2 + P)}[output]
    h = num / delta
    return h.real * h.real + h.imag * h.imag


def _reference(qc, road, v, output, weighting):
    ms, mu, cs, ds, ct = (float(getattr(qc, n)) for n in
                          ("sprung_mass", "unsprung_mass", "spring_stiffness", "damping",
                           "tyre_stiffness"))
    phi, w = road

    def g(omega):
        val = _h2(ms, mu, cs, ds, ct, omega, output) * v ** (w - 1) * phi * omega ** (-w)
        if weighting:
            p = 1j * omega
            wk = _horner(WK_NUM, p) / _horner(WK_DEN, p)
            val *= wk.real ** 2 + wk.imag ** 2
        return val

    modes = so.modes(qc)
    pts = sorted({2 * math.pi * modes[m][k] for m in ("bounce", "hop")
                  for k in ("natural_hz", "damped_hz") if 0.1 < modes[m][k] < 50})
    ref, err = quad(g, 2 * math.pi * 0.1, 2 * math.pi * 50.0, points=pts, limit=1000,
                    epsabs=0.0, epsrel=1e-13)
    return ref


DESIGNS = [  # (m_s, c_s, d_s): the family's corners and the reference front corner
    (502.5, 62e3, 1e3),   # the sharpest bounce peak of the family (zeta 0.06)
    (335.0, 15e3, 1e3),
    (335.0, 15e3, 9e3),   # wheel and body locked: 3-4 Hz mode on the tyre
    (502.5, 30.8e3, 4.5e3),
]


@pytest.mark.parametrize("design", DESIGNS)
def test_default_grid_against_adaptive_quadrature(front, design):
    ms, cs, ds = design
    qc = front.replace(sprung_mass=ms, spring_stiffness=cs, damping=ds)
    grid = so.FrequencyGrid.default()
    assert grid.size <= 256
    v = 17.0
    for road in ROADS:
        r = so.PowerLawRoad(*road)
        for output, weighting in METRICS:
            ref = _reference(qc, road, v, output, weighting)
            got = so.mean_square(qc, r, v, output, grid=grid, weighting=weighting)
            assert abs(got / ref - 1) < TOL, (design, road, output, weighting, got / ref - 1)


def test_default_grid_over_the_family_lattice():
    """A 9 x 9 lattice (corners included) x both masses x 3 roads x 6 metrics against a
    16 000-node Gauss-Legendre reference (which agrees with quad to ~1e-15)."""
    cs = np.linspace(15e3, 62e3, 9)[:, None, None]
    ds = np.linspace(1e3, 9e3, 9)[None, :, None]
    ms = np.array([502.5, 335.0])[None, None, :]
    qc = so.QuarterCar(ms, 46.25, cs, ds, 230e3)
    fine = so.FrequencyGrid.gauss_log(0.1, 50.0, 1000, 16)
    worst = 0.0
    for road in ROADS:
        r = so.PowerLawRoad(*road)
        for weighting in (None, "Wk"):
            outs = tuple(o for o, w in METRICS if w == weighting)
            ref = so.mean_square(qc, r, 1.0, outs, grid=fine, weighting=weighting)
            got = so.mean_square(qc, r, 1.0, outs, weighting=weighting)
            for k in outs:
                worst = max(worst, float(np.max(np.abs(got[k] / ref[k] - 1))))
    assert worst < TOL


def test_relative_error_does_not_depend_on_speed(front):
    """On a power-law road every rule's mean square scales exactly with v^(w-1), so the
    accuracy measured at one speed holds at all speeds (5-30 m/s in the issue)."""
    r = so.PowerLawRoad(10e-6, 2.5)
    a = so.mean_square(front, r, 5.0, "tyre_force")
    b = so.mean_square(front, r, 30.0, "tyre_force")
    assert b / a == pytest.approx(6.0 ** 1.5, rel=1e-13)


def test_report_rule_stays_exact():
    g = so.FrequencyGrid.uniform()
    assert g.size == 4991
    np.testing.assert_array_equal(g.weights, np.full(4991, 2 * np.pi * 0.01))
    assert g.freq_hz[0] == 0.1 and g.freq_hz[-1] == pytest.approx(50.0, abs=1e-12)
