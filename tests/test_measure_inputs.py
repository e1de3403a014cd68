"""``suspopt measure`` and the ISO 2631-1 record functions on hostile records (issue 12, items
11, 16 and 21)."""

import contextlib
import io
import json
import math

import numpy as np
import pytest

import suspopt as so
from suspopt.metrics import iso2631 as iso


def measure(*args):
    """``suspopt measure`` in-process: (exit code, stdout, stderr)."""
    from suspopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["measure", *map(str, args)])
    return code, out.getvalue(), err.getvalue()


def one_line_error(result, *words):
    code, out, err = result
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
    assert "Traceback" not in err and out == ""
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def write(tmp_path, name, header, t, a, sep=",", fmt="{:.6f}"):
    p = tmp_path / name
    rows = (f"{fmt.format(ti)}{sep}{ai:.6f}" for ti, ai in zip(t, a, strict=True))
    p.write_text(header + "\n" + "\n".join(rows) + "\n")
    return p


def sine(n, fs, f=4.0):
    return 0.5 * np.sin(2 * np.pi * f * np.arange(n) / fs)


# ---- item 11: a rate too low for the weighting's band is refused, with both rates

def test_millisecond_times_are_not_read_as_seconds(tmp_path):
    t = np.arange(3000.0)  # 1 ms steps written in milliseconds
    p = write(tmp_path, "ms.csv", "time,accel", t, sine(3000, 1000.0), fmt="{:.0f}")
    line = one_line_error(measure(p), "1 Hz", "200 Hz", "Wk", "--time-unit ms")
    assert "80 Hz" in line
    code, out, err = measure(p, "--time-unit", "ms", "--json")
    assert code == 0, err
    assert json.loads(out)["fs"] == pytest.approx(1000.0)


def test_nanosecond_epoch_times(tmp_path):
    t = [1_700_000_000_000_000_000 + k * 100_000 for k in range(20000)]  # 10 kHz in ns
    p = tmp_path / "ns.csv"
    p.write_text("t,a\n" + "\n".join(f"{ti},{ai:.6f}" for ti, ai in
                                     zip(t, sine(20000, 1e4), strict=True)) + "\n")
    # issue 16 5.8: integers >= 1e17 are epoch ns without --time-unit; read as s they
    # are refused with the hint
    one_line_error(measure(p, "--time-unit", "s"), "200 Hz", "--time-unit ns")
    for given in ((), ("--time-unit", "ns")):
        code, out, err = measure(p, *given, "--json")
        assert code == 0, err
        assert json.loads(out)["fs"] == pytest.approx(1e4, rel=1e-6)
        assert json.loads(out)["time_unit"] == "ns"


# 197 Hz: issue 16 5.8 accepts rates down to 1 % below the minimum (198 Hz for Wd)
@pytest.mark.parametrize("fs, weighting", [(100.0, "Wk"), (197.0, "Wd"), (1.0, "Wf")])
def test_low_fs_refused(tmp_path, fs, weighting):
    p = tmp_path / "a.csv"
    p.write_text("accel\n" + "\n".join(f"{v:.6f}" for v in sine(int(4 * fs), fs, 0.2)) + "\n")
    need = iso.minimum_rate(weighting)
    one_line_error(measure(p, "--fs", fs, "--weighting", weighting), f"{fs:g}",
                   f"{need:g} Hz", weighting)


def test_library_refuses_a_low_rate():
    assert iso.minimum_rate("Wk") == 200.0 and iso.minimum_rate("Wf") == 1.25
    with pytest.raises(so.SuspoptError, match=r"fs = 100 Hz is too low.*Wk.*200 Hz"):
        iso.weighted_signal(np.zeros(1000), 100.0, "Wk")
    with pytest.raises(so.SuspoptError, match="200 Hz"):
        iso.assess_record(np.zeros(1000), 100.0, "Wk")
    iso.weighted_signal(np.zeros(1000), 200.0, "Wk")  # the lowest rate is accepted
    iso.weighted_rms(np.zeros(1000), 1.0, None)  # an already weighted signal: any rate


# ---- item 16: one exposure-hours validator, routes and records alike

def test_hours_over_a_day_refused(tmp_path):
    p = write(tmp_path, "r.csv", "time,accel", np.arange(1000) / 500, sine(1000, 500.0))
    one_line_error(measure(p, "--hours", "25"), "--hours", "25", "24")
    assert measure(p, "--hours", "24")[0] == 0
    with pytest.raises(so.SuspoptError, match="hours = 25.0 h is more than a day"):
        iso.assess_record(sine(1000, 500.0), 500.0, hours=25.0)
    with pytest.raises(so.SuspoptError, match="more than a day"):
        iso.daily_vdv(1.0, 10.0, 30.0)
    assert iso.check_exposure_hours(0.0) == 0.0
    with pytest.raises(so.SuspoptError, match="driving_hours"):
        iso.check_exposure_hours(0.0, "driving_hours", allow_zero=False)
    with pytest.raises(so.SuspoptError, match="hours"):
        iso.check_exposure_hours(math.nan)


def test_weighting_validator():
    assert iso.check_weighting("Wk") == "Wk"
    assert iso.check_weighting(None, allow_none=True) is None
    for bad in ("Wz", ["Wk"], None, 3, {"Wk": 1}):
        with pytest.raises(so.SuspoptError, match="is not a known ISO 2631-1 weighting"):
            iso.check_weighting(bad)
    with pytest.raises(so.SuspoptError, match="--weighting = 'x'"):
        iso.check_weighting("x", "--weighting")


# ---- item 21: the messages

def test_overflow_is_one_line_naming_the_row(tmp_path):
    p = write(tmp_path, "big.csv", "time,accel", np.arange(1000) / 500, sine(1000, 500.0))
    text = p.read_text().splitlines()
    text[5] = "0.008000,1e200"
    p.write_text("\n".join(text) + "\n")
    line = one_line_error(measure(p), "data row 5", "1e+200", "--scale")
    tail = line.split("big.csv")[1]
    assert "iso2631" not in tail and "overflow" not in tail
    one_line_error(measure(write(tmp_path, "ok.csv", "time,accel", np.arange(1000) / 500,
                                 sine(1000, 500.0)), "--scale", "1e300"), "--scale")
    with pytest.raises(so.SuspoptError, match="beyond 1e\\+06 m/s\\^2"):
        iso.vdv(np.full(100, 1e200), 500.0, None)


def test_constant_record_says_na_not_nan(tmp_path):
    p = write(tmp_path, "still.csv", "time,accel", np.arange(2000) / 500, np.full(2000, 9.81))
    code, out, err = measure(p)
    assert code == 0, err
    assert "nan" not in out.lower() and "n/a" in out and "weighted record is zero" in out


def test_fs_with_a_time_column_is_explained(tmp_path):
    p = write(tmp_path, "r.csv", "time,accel", np.arange(1000) / 500, sine(1000, 500.0))
    one_line_error(measure(p, "--fs", "500"), "time column 'time'", "leave out --fs")


def test_semicolon_csv_with_decimal_commas(tmp_path):
    t = np.arange(2000) / 500
    a = sine(2000, 500.0)
    comma = write(tmp_path, "c.csv", "time,accel", t, a)
    semi = tmp_path / "s.csv"
    semi.write_text("time;accel\n" + "\n".join(f"{ti:.6f};{ai:.6f}".replace(".", ",")
                                              for ti, ai in zip(t, a, strict=True)) + "\n")
    c1, o1, e1 = measure(comma, "--json")
    c2, o2, e2 = measure(semi, "--json")
    assert c1 == 0 and c2 == 0, e1 + e2
    assert json.loads(o1)["a_w"] == json.loads(o2)["a_w"]


def test_bom_in_a_record(tmp_path):
    p = write(tmp_path, "bom.csv", "time,accel", np.arange(1000) / 500, sine(1000, 500.0))
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    assert measure(p)[0] == 0


def test_10khz_epoch_seconds_are_uniform(tmp_path):
    t = 1.7e9 + np.arange(30000) / 1e4
    p = write(tmp_path, "epoch.csv", "time,accel", t, sine(30000, 1e4), fmt="{:.4f}")
    code, out, err = measure(p, "--json")
    assert code == 0, err
    assert json.loads(out)["fs"] == pytest.approx(1e4, rel=1e-6)
    # a real jitter (1 sample late) is still found
    text = p.read_text().splitlines()
    text[500] = f"{t[499] + 2e-4:.4f},0.1"
    p.write_text("\n".join(text) + "\n")
    one_line_error(measure(p), "data row", "uniformly sampled")
