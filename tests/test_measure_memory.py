"""Bounded memory of a measured record's assessment (issue 12, item 17) and of a road
profile (item 19)."""

import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

import suspopt as so
from suspopt.metrics import iso2631 as iso

MB = 1024**2


def _peak(fn, *args, **kwargs):
    """Peak traced memory [bytes] of one call (numpy reports its buffers to tracemalloc)."""
    tracemalloc.start()
    try:
        fn(*args, **kwargs)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_one_million_samples_at_the_lowest_rate_stay_small():
    """At 200 Hz (m = 40 internal samples per sample) the record was interpolated whole:
    ~2.9 GB for 1 M samples before; now ~48 B per sample, whatever the rate."""
    a = np.random.default_rng(0).standard_normal(1_000_000)
    iso.assess_record(a[:2000], 200.0)  # warm the filter cache
    peak = _peak(iso.assess_record, a, 200.0)
    assert peak < 256 * MB, peak / MB


def test_motion_sickness_at_its_lowest_rate_stays_small():
    """Wf at 1.25 Hz interpolates 6400-fold: 3000 samples were 1.4 GB, now a few MB."""
    a = np.random.default_rng(1).standard_normal(3000)
    peak = _peak(iso.assess_record, a, 1.25, "Wf")
    assert peak < 64 * MB, peak / MB


def test_blocks_join_to_the_one_pass_result():
    """The blocked filter gives, bit for bit, the one-pass interpolation and filter."""
    from scipy import signal

    from suspopt.metrics.iso2631_time import _weighting_sos

    fs, m = 1000.0, 8
    x = np.random.default_rng(2).standard_normal((2, 150_000)) + 1.0  # 5 blocks, a batch
    x0 = x - x.mean(axis=-1, keepdims=True)
    sos = np.array(_weighting_sos("Wk", fs * m))
    u = signal.resample_poly(x0, m, 1, axis=-1, window=("kaiser", 8.0), padtype="edge")
    zi = signal.sosfilt_zi(sos)[:, None, :] * u[None, :, :1]
    ref = signal.sosfilt(sos, u, axis=-1, zi=zi)[0][..., ::m]
    np.testing.assert_array_equal(iso.weighted_signal(x, fs, "Wk"), ref)


def test_measure_command_on_one_million_samples_under_1_gb(tmp_path):
    """The whole command (CSV read included), in its own process: peak RSS < 1 GB."""
    n, fs = 1_000_000, 200.0
    a = 0.3 * np.sin(2 * np.pi * 4.0 * np.arange(n) / fs)
    p = tmp_path / "long.csv"
    with open(p, "w") as fh:
        fh.write("accel\n")
        fh.write("\n".join(np.char.mod("%.5f", a)))
    # VmHWM: this process's own peak RSS (ru_maxrss would inherit pytest's across fork+exec)
    code = ("import sys\nfrom suspopt.cli import main\n"
            f"rc = main(['measure', {str(p)!r}, '--fs', '200', '--json'])\n"
            "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')]\n"
            "print(hwm[0].split()[1], file=sys.stderr)\n"
            "sys.exit(rc)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    rss_kb = int(r.stderr.strip().splitlines()[-1])
    assert rss_kb * 1024 < 1024**3, rss_kb / 1024


def test_measure_refuses_a_record_beyond_the_budget(tmp_path):
    from suspopt.budget import set_memory_budget

    a = np.zeros(20000)
    set_memory_budget("1M")
    try:
        with pytest.raises(so.ResourceLimitError if hasattr(so, "ResourceLimitError")
                           else so.SuspoptError, match="memory budget"):
            iso.assess_record(a, 1000.0)
    finally:
        set_memory_budget(None)


def test_road_profile_of_1e12_m_is_refused_before_allocating():
    road = so.PowerLawRoad(1e-5, 2.5)
    with pytest.raises(so.SuspoptError, match="road profile of 1e\\+13 samples.*memory budget"):
        so.road_profile(road, length=1e12, dx=0.1)
    with pytest.raises(so.SuspoptError, match="memory budget"):
        so.road_profile(road, length=1e300, dx=1e-300)
