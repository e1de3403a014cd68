"""The band is explicit (issue 9, defect 5): FrequencyGrid.default(0, inf) integrates the whole
axis, and outputs whose integral diverges there are refused.

The reference is scipy.integrate.quad over the whole axis, in u = ln omega (breakpoints at the
resonances), on the closed form of quarter_car's docstring written out independently here.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import suspopt as so
from suspopt.errors import SuspoptError

WHOLE = so.FrequencyGrid.default(0.0, math.inf)


def _h2(qc, omega, output):
    ms, mu, cs, ds, ct, dt = (float(getattr(qc, n)) for n in qc.field_names())
    s = 1j * omega
    P, T, s2 = cs + ds * s, ct + dt * s, s * s
    delta = ms * mu * s2 * s2 + ((ms + mu) * P + ms * T) * s2 + T * P
    num = {"sprung_accel": s2 * T * P, "travel": ms * s2 * T,
           "tyre_force": s2 * T * (ms * mu * s2 + (ms + mu) * P)}[output]
    return abs(num / delta) ** 2


def _whole_axis(qc, severity, w, v, output):
    def g(u):
        omega = math.exp(u)
        return _h2(qc, omega, output) * severity * v ** (w - 1) * omega ** (-w) * omega

    m = so.modes(qc)
    res = sorted(math.log(2 * math.pi * m[k]["natural_hz"]) for k in ("bounce", "hop"))
    edges = [-80.0, math.log(2 * math.pi * 0.01), *res, math.log(2 * math.pi * 500.0), 80.0]
    return sum(quad(g, a, b, limit=500, epsabs=0.0, epsrel=1e-13)[0]
               for a, b in zip(edges[:-1], edges[1:], strict=True))


@pytest.mark.parametrize("w", [1.5, 2.0, 2.5, 3.0, 4.0, 4.5])
def test_whole_axis_against_quad(front, w):
    road = so.PowerLawRoad(10e-6, w)
    outs = ("sprung_accel", "travel", "tyre_force")
    for qc in (front, front.replace(spring_stiffness=61600.0, damping=1000.0)):
        got = so.mean_square(qc, road, 20.0, outs, grid=WHOLE)
        for o in outs:
            ref = _whole_axis(qc, 10e-6, w, 20.0, o)
            assert abs(got[o] / ref - 1) <= 1e-6, (w, o, got[o] / ref - 1)


def test_band_is_public_and_the_default_stays_the_report_band(front):
    assert so.FrequencyGrid.default().band == (0.1, 50.0)
    assert so.FrequencyGrid.uniform().band == (0.1, 50.0)
    assert WHOLE.band == (0.0, math.inf) and WHOLE.whole_axis == (True, True)
    assert so.FrequencyGrid.default(0.0, 50.0).band == (0.0, 50.0)
    # the whole axis adds tails only: the core rule over 0.1-50 Hz is the default's
    core = WHOLE.freq_hz[(WHOLE.freq_hz >= 0.1) & (WHOLE.freq_hz <= 50.0)]
    np.testing.assert_array_equal(core, so.FrequencyGrid.default().freq_hz)
    # the very rough road (w = 2): the whole axis gives ~3 % more rms tyre force (the issue)
    road = so.PowerLawRoad(100e-6, 2.0)
    ratio = so.rms(front, road, 22.2, "tyre_force", grid=WHOLE) / so.rms(front, road, 22.2,
                                                                          "tyre_force")
    assert 1.01 < ratio < 1.05


@pytest.mark.parametrize("output, tyre_damping, w, end", [
    ("sprung_disp", 0.0, 2.5, "f -> 0"),
    ("unsprung_disp", 0.0, 3.0, "f -> 0"),
    ("tyre_force", 200.0, 2.0, "f -> inf"),   # |H|^2 ~ d_t^2 omega^2: PSD ~ f^(2 - w)
])
def test_divergent_outputs_are_refused(front, output, tyre_damping, w, end):
    qc = front.replace(tyre_damping=tyre_damping)
    with pytest.raises(SuspoptError, match=f"{output}.*diverges.*{end.replace('>', '>')}"):
        so.rms(qc, so.PowerLawRoad(10e-6, w), 20.0, output, grid=WHOLE)
    # open at one end only: displacements converge when f_min > 0
    ok = so.rms(front, so.PowerLawRoad(10e-6, 2.5), 20.0, "sprung_disp",
                grid=so.FrequencyGrid.default(0.1, math.inf))
    assert math.isfinite(ok) and ok > 0


@pytest.mark.parametrize("bad", [dict(f_min=-1.0), dict(f_min=math.nan), dict(f_max=0.05),
                                 dict(f_min=math.inf)])
def test_bad_bands_name_the_field(bad):
    kw = dict(f_min=0.1, f_max=50.0)
    kw.update(bad)
    with pytest.raises(SuspoptError, match="f_m"):
        so.FrequencyGrid.default(**kw)
