"""Road realisations and exact time-domain simulation against the frequency domain."""

import math

import numpy as np
import pytest
from scipy import signal

import suspopt as so
import suspopt.metrics.iso2631
from suspopt.timedomain import simulate as td


def _roads():
    kinked = so.TabulatedRoad([0.01, 0.1, 1.0, 10.0], [1e-3, 1e-5, 1e-8, 1e-10], name="kinked")
    return [so.PowerLawRoad(severity=10e-6, waviness=2.5), so.iso8608_road("D"), kinked]


@pytest.mark.parametrize("road", _roads(), ids=["task2", "iso8608-D", "tabulated"])
def test_profile_exact_amplitudes_and_variance(road):
    dx, length = 0.05, 500.0
    x, z = so.road_profile(road, length, dx, seed=7)
    n = x.size
    assert n == 10000 and x[1] - x[0] == pytest.approx(dx) and abs(z.mean()) < 1e-15
    d_omega = 2 * np.pi / (n * dx)
    k = np.arange(1, n // 2 + 1)
    var_bin = np.asarray(road.spatial_psd(k * d_omega)) * d_omega
    amp = np.abs(np.fft.rfft(z))[1:] * 2 / n
    amp[-1] /= 2  # the Nyquist bin (n even) is one real cosine: amplitude |X| / n
    expected = np.sqrt(2 * var_bin)
    expected[-1] = np.sqrt(var_bin[-1])  # ... set to sqrt(Phi dOmega) with a random sign
    np.testing.assert_allclose(amp, expected, rtol=1e-9)
    assert np.mean(z**2) == pytest.approx(var_bin.sum(), rel=1e-12)


def test_profile_welch_matches_road_psd():
    road = so.iso8608_road("C")
    dx = 0.1
    _, z = so.road_profile(road, 20000.0, dx, seed=1)
    n_spatial, pxx = signal.welch(z, fs=1 / dx, nperseg=4096)  # [cycle/m], [m^2/(cycle/m)]
    sel = (n_spatial > 0.05) & (n_spatial < 2.0)
    wavenumber = 2 * np.pi * n_spatial[sel]
    model = np.asarray(road.spatial_psd(wavenumber)) * 2 * np.pi  # G_d(n) = 2 pi Phi(2 pi n)
    ratio = pxx[sel] / model
    # Welch on ~ 2 x 20000 m / 409.6 m segments: a few % per bin, mean within ~2 %
    assert abs(np.mean(ratio) - 1) < 0.03
    assert np.all(np.abs(ratio - 1) < 0.3)


def test_profile_seed_band_and_rayleigh(task2_road):
    _, z1 = so.road_profile(task2_road, 200.0, 0.1, seed=np.random.default_rng(3))
    _, z2 = so.road_profile(task2_road, 200.0, 0.1, seed=3)
    _, z3 = so.road_profile(task2_road, 200.0, 0.1, seed=4)
    np.testing.assert_array_equal(z1, z2)
    assert not np.allclose(z1, z3)
    band = (1.0, 5.0)
    _, zb = so.road_profile(task2_road, 200.0, 0.1, seed=3, band=band)
    spec = np.abs(np.fft.rfft(zb))
    omega = 2 * np.pi * np.fft.rfftfreq(zb.size, 0.1)
    assert np.all(spec[(omega < 1.0 - 1e-9) | (omega > 5.0 + 1e-9)] < 1e-12)
    # band variance against the closed form of the road (Riemann sum on dOmega = 2 pi / 200)
    expected = task2_road.variance(1.0 / (2 * np.pi), 5.0 / (2 * np.pi))
    assert np.mean(zb**2) == pytest.approx(expected, rel=0.02)
    # Rayleigh amplitudes: mean square fluctuates around the same value
    ms = [np.mean(so.road_profile(task2_road, 200.0, 0.1, seed=s, band=band,
                                  amplitudes="rayleigh")[1] ** 2) for s in range(40)]
    assert np.std(ms) > 0.02 * expected
    assert np.mean(ms) == pytest.approx(expected, rel=0.15)


@pytest.mark.parametrize("kwargs", [dict(length=-1.0), dict(dx=0.0), dict(length=0.3),
                                    dict(seed="x"), dict(band=(5.0, 1.0)),
                                    dict(band=(100.0, 200.0)), dict(amplitudes="gauss")])
def test_profile_bad_input(task2_road, kwargs):
    args = dict(road=task2_road, length=100.0, dx=0.1)
    args.update(kwargs)
    with pytest.raises(so.SuspoptError):
        so.road_profile(**args)
    with pytest.raises(so.SuspoptError, match="spatial_psd"):
        so.road_profile(object(), 100.0, 0.1)


def _fit(t, y, f):
    """Complex amplitude h with y ~ Im(h e^{j 2 pi f t}) = Re(h) sin + Im(h) cos."""
    m = np.stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)], axis=1)
    c, *_ = np.linalg.lstsq(m, y, rcond=None)
    return c[0] + 1j * c[1]


@pytest.mark.parametrize("tyre_damping", [0.0, 800.0])
@pytest.mark.parametrize("f", [1.2, 9.0])
def test_simulation_matches_frequency_response_at_sines(front, tyre_damping, f):
    qc = front.replace(tyre_damping=tyre_damping)
    speed, fs, amp = 20.0, 2000.0, 0.01
    x = np.arange(int(12 * fs)) * speed / fs
    t = x / speed
    df = so.simulate(qc, x, amp * np.sin(2 * np.pi * f * t), speed)
    np.testing.assert_allclose(df["time"].to_numpy(), t)
    sel = t > 6.0  # transients (bounce ~ 0.4 s time constant) long gone
    # first-order hold of a sampled sine: fundamental scaled by sinc^2(f/fs), no phase shift
    foh = np.sinc(f / fs) ** 2
    for out in so.OUTPUTS:
        h = _fit(t[sel], df[out].to_numpy()[sel], f) / amp
        h_model = complex(np.asarray(so.frequency_response(qc, f, out)))
        if out == "tyre_force":
            # c_t z_r + d_t z_r' use the samples themselves (z_r' as a central difference)
            h_road = qc.tyre_stiffness + 1j * qc.tyre_damping * np.sin(2 * np.pi * f / fs) * fs
            h_model = h_road - (h_road - h_model) * foh  # the unsprung part carries the hold
        else:
            h_model = h_model * foh
        # what is left: images of the hold at fs -+ f aliased back, ~ (f/fs)^2 relative
        # (not attenuated with tyre damping: then H(s) tends to a constant at high frequency);
        # a one-sample time shift would be 2 pi f / fs ~ 3e-2 off
        assert abs(h / h_model - 1) < 1e-5 + 2 * (f / fs) ** 2, (out, h, h_model)


def test_tyre_damping_changes_response(front):
    speed, fs = 20.0, 1000.0
    x = np.arange(4000) * speed / fs
    z = 0.01 * np.sin(2 * np.pi * 10.0 * x / speed)
    a = so.simulate(front, x, z, speed, outputs=["tyre_force"])
    b = so.simulate(front.replace(tyre_damping=500.0), x, z, speed, outputs=["tyre_force"])
    assert list(a.columns) == ["time", "tyre_force"]
    assert np.max(np.abs(a.tyre_force - b.tyre_force)) > 10.0


def test_batch_equals_single_designs(front, task2_road):
    x, z = so.road_profile(task2_road, 600.0, 0.05, seed=2)
    speed = 15.0
    damping = np.array([1500.0, 4500.0, 9000.0])
    batch = so.simulate(front.replace(damping=damping), x, z, speed)
    assert batch.attrs["batch_shape"] == (3,) and len(batch) == 3 * x.size
    assert batch.attrs["dt"] == pytest.approx(0.05 / speed)
    for i, d in enumerate(damping):
        one = so.simulate(front.replace(damping=d), x, z, speed)
        part = batch[batch.design == i]
        for out in so.OUTPUTS:
            np.testing.assert_allclose(part[out].to_numpy(), one[out].to_numpy(), rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(one[out])))


def test_exact_map_against_expm(front):
    from scipy.linalg import expm

    A, B, _, _ = so.state_space(front, "travel")
    F, g0, g1 = td.discretise(front, 1e-3)
    np.testing.assert_allclose(F, expm(A * 1e-3), rtol=1e-12, atol=1e-15)
    # for a constant road (slope 0) the state relaxes to the road height
    x = np.zeros(4)
    for _ in range(20000):
        x = F @ x + g0 * 0.01
    np.testing.assert_allclose(x, [0.01, 0.01, 0, 0], atol=1e-9)
    assert B.shape == (4, 1)


def test_time_vs_spectral_rms_on_a_long_record(front, task2_road):
    """Periodic exact-amplitude profile: one period in steady state gives the Riemann
    sum of the spectral integral; the rest is the FOH (sinc^2) and quadrature error."""
    speed, fs, T = 80 / 3.6, 500.0, 200.0
    band = (2 * np.pi * 0.1 / speed, 2 * np.pi * 50.0 / speed)
    _, z = so.road_profile(task2_road, speed * T, speed / fs, seed=11, band=band)
    n = z.size
    zz = np.concatenate([z, z])  # the profile is periodic: the second lap is steady state
    df = so.simulate(front, np.arange(2 * n) * speed / fs, zz, speed)
    lap = df.iloc[n:]
    outs = ("sprung_accel", "travel", "tyre_force")
    spec = so.rms(front, task2_road, speed, outs)
    for out in outs:
        r = np.sqrt(np.mean(lap[out].to_numpy() ** 2))
        assert r == pytest.approx(spec[out], rel=2e-3), out
    aw = suspopt.metrics.iso2631.weighted_rms(df["sprung_accel"].to_numpy(), fs, "Wk")
    assert aw == pytest.approx(so.rms(front, task2_road, speed, weighting="Wk"), rel=5e-3)

    # a Gaussian realisation (Rayleigh amplitudes): within 4 standard deviations of the
    # mean-square estimate, eps = sqrt(int G_f^2 df / T) / int G_f df (half of it for the rms)
    _, z = so.road_profile(task2_road, speed * T, speed / fs, seed=12, band=band,
                           amplitudes="rayleigh")
    df = so.simulate(front, np.arange(2 * n) * speed / fs, np.concatenate([z, z]), speed,
                     outputs=outs)
    f = np.geomspace(0.1, 50.0, 4001)
    for out in outs:
        g = 2 * np.pi * so.response_psd(front, task2_road, speed, out, f)  # per Hz
        sd = 0.5 * np.sqrt(np.trapezoid(g**2, f) / T) / np.trapezoid(g, f)
        assert 0.003 < sd < 0.05
        r = np.sqrt(np.mean(df[out].to_numpy()[n:] ** 2))
        assert abs(r / spec[out] - 1) < 4 * sd, (out, r / spec[out] - 1, sd)


@pytest.mark.parametrize("bad", ["x_nonuniform", "z_nan", "short", "speed", "shape", "output"])
def test_simulate_bad_input(front, bad):
    x = np.arange(100) * 0.1
    z = np.zeros(100)
    speed, kw = 10.0, {}
    if bad == "x_nonuniform":
        x = x.copy()
        x[50] += 0.03
    elif bad == "z_nan":
        z = z.copy()
        z[7] = math.nan
    elif bad == "short":
        x, z = x[:2], z[:2]
    elif bad == "speed":
        speed = -1.0
    elif bad == "shape":
        z = z[:50]
    else:
        kw = dict(outputs=["nope"])
    with pytest.raises(so.SuspoptError):
        so.simulate(front, x, z, speed, **kw)


def test_float64_without_the_global_flag(front):
    """Issue 9, defect 4: road_profile and simulate compute in float64 under @x64."""
    import jax

    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    x, z = so.road_profile(road, 200.0, 0.1, seed=3)
    ref = so.simulate(front, x, z, 20.0)
    with jax.enable_x64(False):
        x32, z32 = so.road_profile(road, 200.0, 0.1, seed=3)
        got = so.simulate(front, x32, z32, 20.0)
    np.testing.assert_array_equal(z32, z)
    assert got["sprung_accel"].dtype == np.float64
    np.testing.assert_allclose(got["sprung_accel"], ref["sprung_accel"], rtol=1e-12,
                               atol=1e-15)
