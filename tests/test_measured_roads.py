"""Measured profiles -> PSD, power law, ISO 8608 class, coherence; profile file readers.

Oracle: profiles synthesised with the package's own road realisation
(timedomain/simulate.py ``road_profile``, whose mean square is the spectrum's exactly),
with known severity and waviness.  Statistical tolerances: over 5 seeds of a 2 km profile
at dx = 0.05 m the fitted waviness scatters by sd 0.02-0.03 and the severity by 2-4 %
(measured), so single-profile bounds of 0.1 in w and 15 % in severity are 4 sd wide.
"""

from pathlib import Path

import numpy as np
import pytest

import suspopt as so
from suspopt.io.profiles import read_crg, read_erd, read_profile
from suspopt.roads.measured import LOW_BINS, iso8608_class, uniform_profile
from suspopt.roads.psd import ISO8608_CLASSES
from suspopt.timedomain.simulate import road_profile

DATA = Path(__file__).parent / "data"


def _profile(road, seed, amplitudes="rayleigh", length=2000.0, dx=0.05):
    return road_profile(road, length, dx, seed=seed, amplitudes=amplitudes)


@pytest.mark.parametrize("road, cls", [(so.iso8608_road("C"), "C"),
                                       (so.PowerLawRoad(severity=1e-6, waviness=3.0), None),
                                       (so.PowerLawRoad(severity=2e-5, waviness=2.5), None)])
def test_power_law_recovered(road, cls):
    for seed in (0, 1):
        x, z = _profile(road, seed)
        est = so.road_from_profile(x, z)
        assert est.success, est.message
        assert est.power_law.waviness == pytest.approx(float(road.waviness), abs=0.1)
        assert est.power_law.severity == pytest.approx(float(road.severity), rel=0.15)
        gd = float(road.severity) * 2 * np.pi / (2 * np.pi * 0.1) ** float(road.waviness)
        assert est.iso8608_class == iso8608_class(gd)
        if cls:
            assert est.iso8608_class == cls
        assert est.residual < 0.15  # decades
        assert est.fit_band[0] >= 0.011 and est.fit_band[1] <= 2.83


def test_tabulated_psd_integrates_to_variance():
    road = so.iso8608_road("B")
    x, z = _profile(road, 3, amplitudes="exact")
    est = so.road_from_profile(x, z)
    n, g = est.frequency, est.psd
    # a one-sided density: sum * dn is the variance from bin LOW_BINS to Nyquist (each
    # segment's trend removed, the first bins biased: roads/measured.py LOW_BINS)
    dn, k = n[1] - n[0], LOW_BINS
    assert np.sum(g[k:]) * dn == pytest.approx(road.variance(n[k] - dn / 2, n[-1]), rel=0.1)
    t = est.tabulated
    assert isinstance(t, so.TabulatedRoad)
    mid = (t.spatial_frequency > 0.05) & (t.spatial_frequency < 2.0)
    truth = 2 * np.pi * road.spatial_psd(2 * np.pi * t.spatial_frequency[mid])
    assert np.all(np.abs(np.log10(t.psd_values[mid] / truth)) < 0.15)


def test_iso_classes_table():
    for k, v in ISO8608_CLASSES.items():
        assert iso8608_class(v) == k
        assert iso8608_class(v * 1.99) == k and iso8608_class(v / 1.99) == k
    assert iso8608_class(1e-9) == "A" and iso8608_class(10.0) == "H"


def test_two_tracks_coherence():
    road = so.iso8608_road("C")
    _, a = _profile(road, 10)
    x, b = _profile(road, 11)
    same = so.road_from_profile(x, np.stack([a, a]))
    assert np.allclose(same.coherence, 1.0, atol=1e-9)
    rho = 0.6  # z_R = rho a + sqrt(1 - rho^2) b: coherence rho at every wavelength
    mix = so.road_from_profile(x, np.stack([a, rho * a + np.sqrt(1 - rho ** 2) * b]))
    band = (mix.coherence_frequency > 0.02) & (mix.coherence_frequency < 2.0)
    assert np.mean(mix.coherence[band]) == pytest.approx(rho, abs=0.06)
    assert np.all((mix.coherence >= 0) & (mix.coherence <= 1))
    anti = so.road_from_profile(x, np.stack([a, -a]))
    assert np.all(anti.coherence == 0.0)  # negative real part clipped to 0
    with pytest.raises(so.SuspoptError, match="one wheel track"):
        so.road_from_profile(x, a).coherence_at(0.1)


def test_anti_alias_roll_off_trimmed_from_the_table():
    from scipy import signal

    x, z = _profile(so.iso8608_road("C"), 6)  # dx = 0.05 m: Nyquist 10 cycle/m
    b, a = signal.butter(8, 4.0, fs=20.0)  # a profiler's anti-alias filter at 4 cycle/m
    est = so.road_from_profile(x, signal.filtfilt(b, a, z))
    n = est.tabulated.spatial_frequency
    assert n[-1] < 8.0 and est.success  # the steep end bands left out, the fit unchanged
    assert est.power_law.waviness == pytest.approx(2.0, abs=0.1)


def test_uneven_stations_resampled():
    x, z = _profile(so.iso8608_road("C"), 4, length=1000.0, dx=0.1)
    rng = np.random.default_rng(0)
    xj = x + rng.uniform(-0.02, 0.02, x.size) * (np.arange(x.size) % 2)
    dx, zu, resampled = uniform_profile(xj, z)
    assert resampled and dx == pytest.approx(0.1, rel=1e-3)
    dx0, _, r0 = uniform_profile(x + 1e-5 * (np.arange(x.size) % 2), z)  # printed to 0.01 mm
    assert not r0 and dx0 == pytest.approx(0.1, rel=1e-3)
    assert so.road_from_profile(xj, z).resampled


@pytest.mark.parametrize("x, z, match", [
    (np.arange(10.0), np.zeros(10), "at least 64"),
    (np.arange(100.0), np.zeros((3, 100)), "shape"),
    (np.r_[np.arange(50.0), np.arange(50.0)], np.ones(100), r"x\[50\]"),
    (np.arange(100.0), np.r_[np.zeros(99), np.nan], r"z\[99\]"),
    (np.arange(100.0) * 0.1, 0.01 * np.arange(100.0), "no roughness"),
])
def test_bad_profiles(x, z, match):
    with pytest.raises(so.SuspoptError, match=match):
        so.road_from_profile(x, z)


def test_too_short_for_the_band():
    x = np.arange(100.0) * 0.1  # 10 m: resolves nothing below 0.4 cycle/m
    z = np.random.default_rng(1).normal(size=100)
    with pytest.raises(so.SuspoptError, match="third-octave bands"):
        so.road_from_profile(x, z, fit_band=(0.011, 0.3))
    with pytest.raises(so.SuspoptError, match="fit_band"):
        so.road_from_profile(x, z, fit_band=(0.3, 0.1))
    with pytest.raises(so.SuspoptError, match="nperseg"):
        so.road_from_profile(x, z, nperseg=5)


def test_unlikely_fit_is_not_a_road():
    x = np.arange(40000) * 0.05
    z = 1e-3 * np.diff(np.random.default_rng(2).normal(size=x.size + 1))  # w = -2
    est = so.road_from_profile(x, z)
    assert not est.success and est.power_law is None and est.iso8608_class is None
    assert "outside a road's range" in est.message
    assert isinstance(est.tabulated, so.TabulatedRoad)


# --- files -------------------------------------------------------------------------


def test_csv_profile_round_trip(tmp_path):
    x, z = _profile(so.iso8608_road("C"), 5, length=500.0, dx=0.1)
    p = tmp_path / "p.csv"
    rows = "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x, z, strict=True))
    p.write_text("# a profile\nx,z\n" + rows)
    x2, z2 = read_profile(p)
    assert np.array_equal(x, x2) and np.array_equal(z, z2)
    p2 = tmp_path / "lr.csv"
    rows = "".join(f"{a},{b},{-b},1\n" for a, b in zip(x, z, strict=True))
    p2.write_text("X,Left,Right,speed\n" + rows)
    x3, z3 = read_profile(p2)
    assert z3.shape == (2, x.size) and np.allclose(z3[1], -z)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,z\n0,0\n1,oops\n")
    with pytest.raises(so.SuspoptError, match=r"row 2, column 'z'"):
        read_profile(bad)
    (tmp_path / "none.csv").write_text("a,b\n1,2\n")
    with pytest.raises(so.SuspoptError, match="columns x and z"):
        read_profile(tmp_path / "none.csv")


def _erd_text(z_mm, dx=0.025, units="mm      mm", xunit="m"):
    rows = "".join(" ".join(f"{v:.4f}" for v in row) + "\n" for row in np.atleast_2d(z_mm).T)
    nchan = np.atleast_2d(z_mm).shape[0]
    return ("ERDFILEV2.00\n"
            f"      {nchan},   {np.atleast_2d(z_mm).shape[1]},     -1,      1,      5,"
            f"       {dx},     -1,\n"
            "TITLE   test section: run 1\nSHORTNAMLeft    Right\n"
            f"UNITSNAM{units}\nXUNITS  {xunit}\nDATE    11/Apr/1997\n\nEND\n" + rows)


def test_erd_text_file(tmp_path):
    z = np.random.default_rng(3).normal(size=(2, 600))
    p = tmp_path / "run.erd"
    p.write_text(_erd_text(z))
    x, zz = read_profile(p)
    assert x[1] == pytest.approx(0.025) and x.size == 600
    assert np.allclose(zz, np.round(z, 4) * 1e-3)
    p.write_text(_erd_text(z[0] * 1000, dx=1.0, units="in", xunit="in"))
    x, z1 = read_erd(p)
    assert x[1] == pytest.approx(0.0254) and np.allclose(z1, np.round(z[0] * 1000, 4) * 0.0254)
    p.write_text(_erd_text(z)[:-200])
    with pytest.raises(so.SuspoptError, match="header promises"):
        read_erd(p)
    p.write_text("ERDFILEV2.00\n 1, 10, -1, 1, 5, 0.25, -1,\nTITLE x\n")
    with pytest.raises(so.SuspoptError, match="no END"):
        read_erd(p)
    p.write_text(_erd_text(z, units="furlong furlong"))
    with pytest.raises(so.SuspoptError, match="furlong"):
        read_erd(p)


def test_erd_ltpp_header(tmp_path):
    """The header of an LTPP profile file as published (3 channels: left, centre, right)."""
    z = np.arange(3 * 40, dtype=float).reshape(40, 3) / 10
    text = ("ERDFILEV2.00\n      3,   40,     -1,      1,      5,       0.0250,     -1,\n"
            "TITLE   LTPP SPS Section 06B410SF: Run 1\nUNITSNAMmm      mm      mm\n"
            "XUNITS  m\nDATE    11/Apr/1997\n\nEND\n"
            + "".join(" ".join(f"{v:.1f}" for v in row) + "\n" for row in z))
    p = tmp_path / "ltpp.erd"
    p.write_text(text)
    with pytest.raises(so.SuspoptError, match="3 channels; choose"):
        read_erd(p)
    x, lr = read_erd(p, channels=(0, 2))
    assert x[-1] == pytest.approx(39 * 0.025)
    assert np.allclose(lr, z[:, [0, 2]].T * 1e-3)


def test_crg_sample_file():
    """ASAM's published sample (tests/data, Apache-2.0) read through pyopencrg."""
    pytest.importorskip("pyopencrg")
    x, z = read_crg(DATA / "handmade_straight.crg", lateral=(0.0,))
    assert x.size == 23 and x[-1] == pytest.approx(22.0)
    # the file's long section 4 (on the reference line), rows 1-3 of its data block
    assert z[:3] == pytest.approx([0.0, 0.0111111, 0.0111111], abs=1e-7)
    x2, z2 = read_profile(DATA / "handmade_straight.crg", lateral=(1.0, -1.0))
    assert z2.shape == (2, 23) and np.all(np.isfinite(z2))
    # the sample's grid has holes (NaN) at v = -1.5 m (u = 7, 8 m) and v = 1.5 m (u = 7 m)
    with pytest.raises(so.SuspoptError, match=r"v = 1.5 m has 1 missing \(NaN\) heights, "
                                              "the first at u = 7 m"):
        read_crg(DATA / "handmade_straight.crg", lateral=(1.5,))
    with pytest.raises(so.SuspoptError, match="outside the file's grid"):
        read_crg(DATA / "handmade_straight.crg", lateral=(2.0,))


def test_unreadable_profile_files(tmp_path):
    with pytest.raises(so.SuspoptError, match="does not exist"):
        read_profile(tmp_path / "missing.csv")
    with pytest.raises(so.SuspoptError, match="must end in"):
        read_profile(tmp_path / "p.xlsx")
    (tmp_path / "p.erd").write_text("hello\n")
    with pytest.raises(so.SuspoptError, match="not an ERD file"):
        read_profile(tmp_path / "p.erd")
