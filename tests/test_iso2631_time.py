"""ISO 2631-1 time-signal metrics: digital weighting, a_w, VDV, MTVV, crest factor."""

import math

import numpy as np
import pytest

import suspopt as so
from suspopt.metrics import iso2631 as iso

FS = 1000.0


def _steady_response(name, f, fs, seconds):
    """Complex gain of weighted_signal at each frequency in f, from a sine fit after settling."""
    t = np.arange(int(seconds * fs)) / fs
    y = iso.weighted_signal(np.sin(2 * np.pi * f[:, None] * t), fs, name)
    sel = t > seconds / 2
    out = []
    for i, fi in enumerate(f):
        m = np.stack([np.sin(2 * np.pi * fi * t[sel]), np.cos(2 * np.pi * fi * t[sel])], axis=1)
        c, *_ = np.linalg.lstsq(m, y[i, sel], rcond=None)
        out.append(c[0] + 1j * c[1])
    return np.array(out)


@pytest.mark.parametrize("name", list(iso.WEIGHTINGS))
def test_digital_weighting_matches_analogue_at_1khz(name):
    if name == "Wf":  # motion-sickness band 0.1-10 Hz; a slow filter needs a longer record
        f, seconds = np.geomspace(0.1, 10.0, 12), 80.0
    else:
        f, seconds = np.geomspace(0.5, 80.0, 16), 12.0
    h = _steady_response(name, f, FS, seconds)
    ha = np.asarray(iso.weighting(name, f))
    # the issue asks for 1 %; the docstring states 0.1 % and 0.002 rad
    assert np.max(np.abs(np.abs(h) / np.abs(ha) - 1)) < 0.001
    assert np.max(np.abs(np.angle(h / ha))) < 0.002


def test_wk_within_one_percent_at_and_above_1khz():
    f = np.concatenate([np.geomspace(0.5, 80.0, 30), [0.5, 80.0]])
    for fs in (1000.0, 1200.0, 5000.0):
        h = _steady_response("Wk", f, fs, 10.0)
        err = np.abs(np.abs(h) / np.abs(np.asarray(iso.weighting("Wk", f))) - 1)
        assert err.max() < 0.01, fs


def test_plain_bilinear_at_1khz_would_fail():
    """The check above can fail: bilinear at the record rate is ~3 % off at 80 Hz."""
    from scipy import signal

    from suspopt.metrics.iso2631_time import _weighting_sos

    sos = _weighting_sos("Wk", 1000.0)
    _, h = signal.sosfreqz(sos, worN=[80.0], fs=1000.0)
    assert abs(abs(h[0]) / abs(complex(np.asarray(iso.weighting("Wk", 80.0)))) - 1) > 0.02


def test_offset_gives_no_startup_transient():
    t = np.arange(5000) / FS
    y = iso.weighted_signal(9.81 + 0.0 * t, FS, "Wk")
    assert np.max(np.abs(y)) < 1e-9


def test_sine_vdv_crest_rms_mtvv():
    amp, f, seconds = 2.0, 5.0, 10.0  # whole periods
    t = np.arange(int(seconds * FS)) / FS
    a = amp * np.sin(2 * np.pi * f * t)
    assert iso.vdv(a, FS, None) == pytest.approx(amp * (3 * seconds / 8) ** 0.25, rel=1e-9)
    assert iso.crest_factor(a, FS, None) == pytest.approx(math.sqrt(2), rel=1e-6)
    assert iso.weighted_rms(a, FS, None) == pytest.approx(amp / math.sqrt(2), rel=1e-9)
    assert iso.mtvv(a, FS, None) == pytest.approx(amp / math.sqrt(2), rel=1e-6)
    assert iso.mtvv(a, FS, None, method="exponential") == pytest.approx(amp / math.sqrt(2),
                                                                        rel=0.02)
    # weighted: a sine stays a sine of amplitude |W(f)| A
    gain = abs(complex(np.asarray(iso.weighting("Wk", f))))
    t = np.arange(int(40 * FS)) / FS
    a = amp * np.sin(2 * np.pi * f * t)
    assert iso.weighted_rms(a, FS, "Wk") == pytest.approx(gain * amp / math.sqrt(2), rel=3e-3)
    y = iso.weighted_signal(a, FS, "Wk")[int(5 * FS):]  # after the filter's start-up
    assert iso.crest_factor(y, FS, None) == pytest.approx(math.sqrt(2), rel=3e-3)


def test_sine_with_a_shock():
    amp, seconds = 0.3, 60.0
    t = np.arange(int(seconds * FS)) / FS
    a = amp * np.sin(2 * np.pi * 4.0 * t)
    shock_amp, i0 = 20.0, int(30 * FS)
    a[i0:i0 + 50] += shock_amp * np.sin(np.pi * np.arange(50) / 50) ** 2  # 50 ms half-cosine
    y = iso.weighted_signal(a, FS, "Wk")
    # the answers from the weighted signal itself, computed independently
    peak = np.max(np.abs(y))
    rms = np.sqrt(np.mean(y**2))
    assert iso.crest_factor(y, FS, None) == pytest.approx(peak / rms)
    assert iso.vdv(y, FS, None) == pytest.approx(np.sum(y**4 / FS) ** 0.25)
    win = int(FS)
    running = np.sqrt(np.convolve(y**2, np.ones(win) / win, mode="valid"))
    assert iso.mtvv(y, FS, None) == pytest.approx(running.max(), rel=1e-9)
    res = iso.assess_record(a, FS, "Wk", hours=8.0)
    assert res.crest_factor > 9 and res.vdv_required and res.additional_methods
    assert res.mtvv_ratio > 1.5
    # the pure sine is not flagged
    calm = iso.assess_record(amp * np.sin(2 * np.pi * 4.0 * t), FS, "Wk")
    assert not calm.vdv_required and not calm.additional_methods
    assert calm.crest_factor == pytest.approx(math.sqrt(2), rel=0.05)  # start-up included


def test_daily_values_and_verdicts():
    amp, seconds = 1.0, 20.0
    t = np.arange(int(seconds * FS)) / FS
    a = amp * np.sin(2 * np.pi * 6.0 * t)
    r = iso.assess_record(a, FS, "Wk", hours=2.0)
    assert r.a8 == pytest.approx(r.a_w * math.sqrt(2.0 / 8.0))
    assert r.a8 == pytest.approx(so.daily_exposure(r.a_w, 2.0))
    assert r.vdv_day == pytest.approx(r.vdv * (2.0 * 3600 / seconds) ** 0.25)
    assert iso.daily_vdv(3.0, 100.0, 8.0) == pytest.approx(3.0 * (8 * 3600 / 100) ** 0.25)
    assert r.duration_s == pytest.approx(seconds) and r.samples == a.size
    d = r.to_dict()
    assert d["vdv_action_value"] == 9.1 and d["vdv_limit_value"] == 21.0
    assert d["exposure_action_value"] == 0.5 and d["exposure_limit_value"] == 1.15
    assert iso.exposure_verdict(0.4, 0.5, 1.15) == "below action value"
    assert iso.exposure_verdict(0.5, 0.5, 1.15).startswith("action value")
    assert iso.exposure_verdict(1.2, 0.5, 1.15) == "limit value exceeded"
    assert iso.exposure_verdict(25.0, 9.1, 21.0) == "limit value exceeded"


def test_all_zero_record_raises_no_flag():
    r = iso.assess_record(np.zeros(3000), FS)
    assert r.a_w == 0 and r.vdv == 0 and r.a8 == 0 and math.isnan(r.crest_factor)
    assert not r.vdv_required and not r.additional_methods
    assert r.a8_verdict == "below action value"


def test_batch_axis():
    t = np.arange(3000) / FS
    a = np.stack([np.sin(2 * np.pi * 3 * t), 2 * np.sin(2 * np.pi * 3 * t)])
    r = iso.weighted_rms(a, FS, "Wk")
    assert r.shape == (2,) and r[1] == pytest.approx(2 * r[0])
    assert iso.vdv(a, FS, "Wk").shape == (2,)


@pytest.mark.parametrize("call, arg", [
    (lambda: iso.weighted_signal([0.0, math.nan, 1.0], FS, "Wk"), "a"),
    (lambda: iso.weighted_signal([0.0], FS, "Wk"), "a"),
    (lambda: iso.weighted_signal(np.zeros(10), 0.0, "Wk"), "fs"),
    (lambda: iso.weighted_signal(np.zeros(10), -5.0, "Wk"), "fs"),
    (lambda: iso.weighted_signal(np.zeros(10), FS, "Wx"), "name"),
    (lambda: iso.vdv(np.zeros(10), FS, "Wq"), "weighting"),
    (lambda: iso.weighted_rms(np.zeros(10), math.nan), "fs"),
    (lambda: iso.mtvv(np.zeros(100), FS), "integration time"),
    (lambda: iso.mtvv(np.zeros(2000), FS, integration_time=0.0), "integration_time"),
    (lambda: iso.mtvv(np.zeros(2000), FS, method="peak"), "method"),
    (lambda: iso.assess_record(np.zeros(500), FS), "at least 1 s"),
    (lambda: iso.assess_record(np.zeros(5000), FS, hours=-1.0), "hours"),
    (lambda: iso.daily_vdv(1.0, 0.0, 8.0), "measured_seconds"),
])
def test_bad_input_names_the_argument(call, arg):
    with pytest.raises(so.SuspoptError, match=arg):
        call()


def test_estimated_vdv_against_a_gaussian_record_and_the_plan(front, route):
    # one period: eVDV = 1.4 a_w T^(1/4); periods add in the fourth power
    assert iso.estimated_vdv(1.0, 1.0) == pytest.approx(1.4 * 3600.0 ** 0.25, rel=1e-14)
    two = iso.estimated_vdv([1.0, 2.0], [1.0, 0.5])
    assert two == pytest.approx((1.4 ** 4 * 3600.0 * (1.0 + 16.0 * 0.5)) ** 0.25, rel=1e-14)
    # Gaussian vibration: the measured VDV is 3^(1/4) a_w T^(1/4), ~6 % below the estimate
    rng = np.random.default_rng(7)
    a = rng.standard_normal(400_000)
    fs = 1000.0
    measured = iso.vdv(a, fs, weighting=None)
    a_w = iso.weighted_rms(a, fs, weighting=None)
    est = iso.estimated_vdv(a_w, len(a) / fs / 3600.0)
    assert measured / est == pytest.approx(3 ** 0.25 / 1.4, rel=0.01)
    # a plan's eVDV is that of its segments' a_w and daily hours
    plan = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 110, "very_rough": 14.5})
    names = list(plan.segment_hours)
    assert plan.vdv_estimate == pytest.approx(iso.estimated_vdv(
        [plan.segment_weighted_rms[n] for n in names], [plan.segment_hours[n] for n in names]),
        rel=1e-14)
    assert plan.to_dict()["vdv_estimate"] == plan.vdv_estimate
    with pytest.raises(so.SuspoptError, match="hours"):
        iso.estimated_vdv(1.0, -1.0)
