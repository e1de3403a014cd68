"""Hostile input to the spectral entry points (issue 12, items 6, 10, 16; issue 9, defect 2).

References are independent: scipy.integrate.quad on the closed form (breakpoints graded
towards the resonance), never the package's own rules.
"""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

import suspopt as so
import suspopt.spectra.kernel
from suspopt.errors import SuspoptError

ROAD = so.PowerLawRoad(10e-6, 2.5)


def _quad_ms(qc, v, output="sprung_accel", f_min=0.1, f_max=50.0):
    """Mean square by quad over [f_min, f_max] with breakpoints graded at the resonances."""
    ms, mu, cs, ds, ct, dt = (float(getattr(qc, n)) for n in qc.field_names())

    def g(omega):
        s = 1j * omega
        P, T, s2 = cs + ds * s, ct + dt * s, s * s
        delta = ms * mu * s2 * s2 + ((ms + mu) * P + ms * T) * s2 + T * P
        num = {"sprung_accel": s2 * T * P, "travel": ms * s2 * T}[output]
        return abs(num / delta) ** 2 * 10e-6 * v ** 1.5 * omega ** -2.5

    lo, hi = 2 * math.pi * f_min, 2 * math.pi * f_max
    pts = []
    m = so.modes(qc)
    for k in ("bounce", "hop"):
        wn, z = 2 * math.pi * m[k]["natural_hz"], max(m[k]["damping_ratio"], 1e-12)
        pts += [wn * math.exp(s * z * 2.0 ** j) for j in range(60) for s in (-1, 1)
                if z * 2.0 ** j < 10]
    pts = sorted({p for p in pts if lo < p < hi} | {lo, hi})
    return sum(quad(g, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0]
               for a, b in zip(pts[:-1], pts[1:], strict=True))


# ------------------------------------------------------------------ item 6: bare errors
@pytest.mark.parametrize("road", [None, "rough", {"severity": 1e-5}, 3.0])
def test_rms_bad_road_is_a_suspopt_error_naming_road(front, road):
    with pytest.raises(SuspoptError, match="road"):
        so.rms(front, road, 10.0)


@pytest.mark.parametrize("kwargs, field", [
    (dict(weighting=["Wk"]), "weighting"), (dict(weighting=3), "weighting"),
    (dict(output=[["travel"]]), "output"), (dict(output=None), "output"),
    (dict(speed="fast"), "speed"), (dict(speed=1e300), "speed"), (dict(speed=np.inf), "speed"),
    (dict(grid="default"), "grid"), (dict(qc="front"), "qc"),
])
def test_rms_bad_arguments_name_the_field(front, kwargs, field):
    kw = dict(qc=front, road=ROAD, speed=10.0)
    kw.update(kwargs)
    with pytest.raises(SuspoptError, match=field):
        so.rms(**kw)


def test_uniform_grid_to_infinity_names_f_max():
    with pytest.raises(SuspoptError, match="f_max"):
        so.FrequencyGrid.uniform(0.1, math.inf)
    with pytest.raises(SuspoptError, match="df"):
        so.FrequencyGrid.uniform(0.1, 50.0, 1e-9)  # 5e10 nodes: refused, not allocated


def test_batch_shapes_that_do_not_broadcast(front):
    with pytest.raises(SuspoptError, match="broadcast"):
        so.rms(front.replace(damping=np.ones(3) * 1e3), ROAD, np.array([10.0, 20.0]))


# ------------------------------------------------------------------ defect 2: response_psd
def test_response_psd_returns_every_output(front):
    f = np.array([0.5, 1.0, 12.0])
    both = so.response_psd(front, ROAD, 20.0, ("travel", "tyre_force"), f)
    assert set(both) == {"travel", "tyre_force"}
    for k, v in both.items():
        np.testing.assert_array_equal(v, so.response_psd(front, ROAD, 20.0, k, f))
    assert isinstance(so.response_psd(front, ROAD, 20.0, "travel", f), np.ndarray)


# ------------------------------------------------------------------ item 10: undamped, light
def test_undamped_corner_is_infinite_with_a_reason(front):
    qc = front.replace(damping=0.0, tyre_damping=0.0)
    for grid in (None, so.FrequencyGrid.uniform()):
        with pytest.warns(RuntimeWarning, match="undamped"):
            assert so.rms(qc, ROAD, 20.0, grid=grid) == math.inf
    with pytest.warns(RuntimeWarning):
        got = so.rms(front.replace(damping=np.array([0.0, 1500.0])), ROAD, 20.0, "travel")
    assert got[0] == math.inf and got[1] == pytest.approx(
        so.rms(front.replace(damping=1500.0), ROAD, 20.0, "travel"), rel=1e-14)


@pytest.mark.parametrize("damping", [1.0, 5.0, 10.0, 60.0])
def test_light_damping_is_converged(front, damping):
    """The default rule erred -48 %, +9 %, +30 %, +18 % here (issue 12, item 10)."""
    qc = front.replace(damping=damping)
    for output in ("sprung_accel", "travel"):
        ref = _quad_ms(qc, 20.0, output)
        for grid in (None, so.FrequencyGrid.uniform()):
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                got = so.mean_square(qc, ROAD, 20.0, output, grid=grid)
            assert got / ref - 1 == pytest.approx(0.0, abs=1e-7), (output, grid)


def test_family_designs_keep_the_plain_rule_where_the_bound_allows(front):
    """The refinement touches the design family only where the Gauss-Legendre bound cannot
    certify the plain rule to 1e-12 (spectra/peaks.py): 11 of 432 designs, all at the
    family's least damping d_s = 1 kNs/m (bounce damping ratio down to 0.05).  Before, the
    test asserted no family design is ever refined, with a typed-in 3-gap criterion that
    let peaks at panel ends err 4e-7 (tests/test_peak_criterion.py); the accurate answer
    wins: refined, those 11 agree with a 2560-node rule to 1e-11 (they move by < 1e-10; the
    plain rule erred up to 7e-12 there against quad); the reference car's corners are not
    refined (tests/test_peak_criterion.py)."""
    grid = so.FrequencyGrid.default()
    cs = np.linspace(15e3, 62e3, 12)[:, None]
    ds = np.linspace(1e3, 9e3, 12)[None, :]
    qc = so.QuarterCar(np.array([335.0, 502.5, 700.0])[:, None, None], 46.25, cs, ds, 230e3)
    flagged = suspopt.spectra.kernel.unresolved_designs(qc, grid.log_omega,
                                             (2 * np.pi * 0.1, 2 * np.pi * 50.0))
    assert not np.any(flagged[:, :, 1:])
    assert 0 < np.count_nonzero(flagged) <= 12
    k = np.argwhere(flagged)
    some = so.QuarterCar(np.array([335.0, 502.5, 700.0])[k[:, 0]], 46.25, cs[k[:, 1], 0],
                         1e3, 230e3)
    refined = so.mean_square(some, ROAD, 20.0, "sprung_accel")
    plain = so.mean_square(some, ROAD, 20.0, "sprung_accel",
                           grid=so.FrequencyGrid.gauss_log(0.1, 50.0, 160, 16))
    np.testing.assert_allclose(refined, plain, rtol=1e-11)


# ------------------------------------------------------------------ item 16: soft springs
def test_bounce_below_the_band_is_refused_and_the_whole_axis_gives_it(front):
    soft = front.replace(spring_stiffness=100.0)  # bounce ~0.07 Hz
    with pytest.raises(SuspoptError, match="outside the band.*widen"):
        so.rms(soft, ROAD, 20.0, "travel")
    whole = so.rms(soft, ROAD, 20.0, "travel", grid=so.FrequencyGrid.default(0, math.inf))
    band = math.sqrt(_quad_ms(soft, 20.0, "travel"))
    assert whole > 1.1 * band  # what the band missed


# ------------------------------------------------------------------ fuzz (family: Python API)
ODD = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(0.0),
                st.floats(1e-300, 1e-200), st.floats(1e100, 1e300), st.none(), st.text(max_size=3),
                st.lists(st.floats(1.0, 1e4), min_size=0, max_size=3))


@given(field=st.sampled_from(["sprung_mass", "unsprung_mass", "spring_stiffness", "damping",
                              "tyre_stiffness", "tyre_damping", "speed", "weighting",
                              "output"]),
       value=ODD)
def test_fuzz_rms_finite_or_suspopt_error(front, field, value):
    """rms with one odd argument: a finite (or, undamped, infinite) result, or SuspoptError."""
    kw = dict(road=ROAD, speed=20.0, output="travel")
    try:
        if field in kw or field in ("weighting", "output"):
            kw[field] = value
            qc = front
        else:
            qc = front.replace(**{field: value})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            got = so.rms(qc, **kw)
    except SuspoptError:
        return
    vals = np.ravel(list(got.values()) if isinstance(got, dict) else got)
    assert np.all(~np.isnan(vals)) and np.all(vals >= 0)
