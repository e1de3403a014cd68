"""Road spectra, ISO 8608 conversion and ISO 2631-1 weightings."""

import numpy as np
import pytest
from scipy.integrate import quad

import suspopt as so
import suspopt.roads.psd
from suspopt.metrics import iso2631


def test_power_law_psd_formula():
    road = so.PowerLawRoad(10e-6, 2.5)
    omega = np.array([0.7, 3.0, 40.0])
    np.testing.assert_allclose(road.psd(omega, 22.0), 22.0**1.5 * 10e-6 * omega**-2.5,
                               rtol=1e-14)
    # temporal PSD = spatial PSD at Omega = omega / v, divided by v
    np.testing.assert_allclose(road.psd(omega, 22.0), road.spatial_psd(omega / 22.0) / 22.0,
                               rtol=1e-13)


@pytest.mark.parametrize("cls", list("ABCDEFGH"))
def test_iso8608_variance_over_a_band(cls):
    """Profile variance over 0.05-2 cycle/m equals the ISO G_d(n) integral."""
    road = so.iso8608_road(cls)
    gd0 = iso2631_gd0 = suspopt.roads.psd.ISO8608_CLASSES[cls]
    assert iso2631_gd0 == pytest.approx(16e-6 * 4 ** "ABCDEFGH".index(cls))
    n1, n2 = 0.05, 2.0
    iso_var, _ = quad(lambda n: gd0 * (n / 0.1) ** -2, n1, n2, epsrel=1e-13)
    ours, _ = quad(lambda om: float(road.spatial_psd(om)), 2 * np.pi * n1, 2 * np.pi * n2,
                   epsrel=1e-13)
    assert ours == pytest.approx(iso_var, rel=1e-10)
    assert road.variance(n1, n2) == pytest.approx(iso_var, rel=1e-10)


def test_iso8608_class_b_numbers():
    road = so.iso8608_road("b")
    assert float(road.waviness) == 2.0
    assert float(road.severity) == pytest.approx(64e-6 * (2 * np.pi * 0.1) ** 2 / (2 * np.pi))


# ISO 2631-1:1997 Table 3, Wk weighting factors (x1000) at one-third-octave bands.
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036,
            10.0: 988, 16.0: 768, 31.5: 405, 63.0: 186}
# ISO 2631-1:1997 Table 3, Wd factors (x1000).
WD_TABLE = {0.5: 853, 1.0: 1011, 2.0: 890, 4.0: 512, 8.0: 255, 16.0: 125}


@pytest.mark.parametrize("table,name", [(WK_TABLE, "Wk"), (WD_TABLE, "Wd")])
def test_weighting_against_iso_table(table, name):
    f = np.array(sorted(table))
    # the standard's tables are the nominal band centres, rounded: agree within 2 %
    mag = np.abs(np.asarray(iso2631.weighting(name, f)))
    expected = np.array([table[k] for k in sorted(table)]) / 1000.0
    np.testing.assert_allclose(mag, expected, rtol=0.02)


@pytest.mark.parametrize("name", list(iso2631.WEIGHTINGS))
def test_weighting_polynomials_match_product_form(name):
    f = np.geomspace(0.01, 200, 50)
    num, den = iso2631.weighting_polynomials(name)
    p = 2j * np.pi * f
    np.testing.assert_allclose(np.polyval(num, p) / np.polyval(den, p),
                               np.asarray(iso2631.weighting(name, f)), rtol=1e-10)


def test_daily_exposure_and_eu_values():
    assert iso2631.daily_exposure([1.0], [8.0]) == pytest.approx(1.0)
    assert iso2631.daily_exposure([2.0, 0.0], [2.0, 6.0]) == pytest.approx(1.0)
    assert iso2631.EXPOSURE_LIMIT_VALUE == 1.15 and iso2631.EXPOSURE_ACTION_VALUE == 0.5
    assert so.daily_exposure(1.0, 8.0) == pytest.approx(1.0)
    with pytest.raises(so.SuspoptError, match="hours"):
        so.daily_exposure([1.0], [-1.0])


def test_weighted_rms_uses_wk(front, task2_road):
    plain = so.rms(front, task2_road, 20.0, "sprung_accel")
    wk = so.rms(front, task2_road, 20.0, "sprung_accel", weighting="Wk")
    assert 0.3 * plain < wk < plain
    both = so.rms(front, task2_road, 20.0, ("sprung_accel", "tyre_force"), weighting="Wk")
    assert both["sprung_accel"] == pytest.approx(wk, rel=1e-14)
    assert both["tyre_force"] == pytest.approx(so.rms(front, task2_road, 20.0, "tyre_force"),
                                               rel=1e-14)


def test_float64_numpy_results_without_the_global_flag():
    """Issue 9, defect 4: the PSDs and weightings compute in float64 under @x64 and return
    numpy arrays, even where the user's JAX runs in float32 (the flag off)."""
    import jax

    omega = np.array([0.7, 3.0, 40.0])
    road = so.PowerLawRoad(10e-6, 2.5)
    table = so.TabulatedRoad.sample(road, np.geomspace(0.01, 10.0, 9))
    with jax.enable_x64(False):
        got = {"psd": road.psd(omega, 22.0), "spatial": road.spatial_psd(omega),
               "table": table.psd(omega, 22.0), "disp": table.displacement_psd(omega),
               "w": iso2631.weighting("Wk", omega), "w2":
               iso2631.weighting_magnitude_squared("Wk", omega),
               "ones": iso2631.weighting_magnitude_squared(None, omega)}
    for name, v in got.items():
        assert isinstance(v, np.ndarray), name
        assert v.dtype in (np.float64, np.complex128), (name, v.dtype)
    # float64 to the last digits (float32 would be ~1e-7 off)
    np.testing.assert_allclose(got["psd"], 22.0**1.5 * 10e-6 * omega**-2.5, rtol=1e-14)
    np.testing.assert_allclose(got["table"], got["psd"], rtol=1e-12)
    np.testing.assert_allclose(got["w2"], np.abs(got["w"]) ** 2, rtol=1e-14)


def test_psd_stays_traceable():
    """Inside jit/grad the PSD methods still return tracers (no numpy conversion)."""
    import jax

    road = so.PowerLawRoad(10e-6, 2.5)
    with jax.enable_x64(True):  # the user's own trace, in float64 (the package sets no flag)
        g = jax.grad(lambda s: so.PowerLawRoad(s, 2.5).psd(3.0, 20.0))(10e-6)
    assert float(g) == pytest.approx(float(road.psd(3.0, 20.0)) / 10e-6, rel=1e-12)
