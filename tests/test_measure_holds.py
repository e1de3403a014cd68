"""``suspopt measure`` on what real inputs look like (issue 16, 5.2 and 5.8): records from a
pipe lose no sample, a device is read against the memory budget, and a data logger's
time stamps (jitter, a clock a hair slow, integer epoch nanoseconds) are accepted within
stated bounds and refused beyond them, naming the worst step."""

import contextlib
import io
import json
import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.cli.commands import measure as M
from suspopt.cli.main import CliError
from suspopt.metrics import iso2631 as iso
from suspopt.metrics.iso2631_time import RATE_TOLERANCE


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


def signal(n, fs):
    rng = np.random.default_rng(7)
    return 0.5 * np.sin(2 * np.pi * 4.0 * np.arange(n) / fs) + 0.1 * rng.normal(size=n)


def csv_text(t, a, header="time,accel", tfmt="{:.6f}", sep=","):
    rows = "\n".join(f"{tfmt.format(ti)}{sep}{ai:.6f}" for ti, ai in zip(t, a, strict=True))
    return (header + "\n" if header else "") + rows + "\n"


@contextlib.contextmanager
def pipe_path(data: bytes):
    """An anonymous pipe that a thread fills with ``data``, named as ``<(cat rec.csv)``
    names one (``/dev/fd/N``: not seekable; opening it again reads on where the last
    reader stopped); yields its path."""
    r, w = os.pipe()

    def feed():
        with contextlib.suppress(BrokenPipeError), open(w, "wb") as fh:
            fh.write(data)

    th = threading.Thread(target=feed, daemon=True)
    th.start()
    try:
        yield f"/dev/fd/{r}"
    finally:
        os.close(r)
        th.join(timeout=30)


# ---- 5.2: a pipe loses no sample, a device is read against the memory budget

def test_a_pipe_on_stdin_loses_no_sample(tmp_path):
    """``cat one_col.csv | suspopt measure --no-header --fs 200 --json /dev/stdin``
    reported 99,137 of 100,000 samples: the separator sniff ate the first 8 KiB."""
    a = signal(100_000, 200.0)
    data = "".join(f"{v:.6f}\n" for v in a).encode()
    env = {**os.environ, "PYTHONPATH": os.path.dirname(os.path.dirname(so.__file__))}
    r = subprocess.run([sys.executable, "-m", "suspopt.cli", "measure", "--no-header", "--fs",
                        "200", "--json", "/dev/stdin"], input=data, capture_output=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr.decode()
    d = json.loads(r.stdout)
    assert d["samples"] == 100_000
    assert d["a_w"] == pytest.approx(float(iso.weighted_rms(a, 200.0)), rel=1e-5)


def test_a_named_pipe_with_a_header_is_read_whole(tmp_path):
    """``measure <(cat rec.csv)`` said the record had no column named 'time'."""
    n, fs = 20_000, 200.0
    a = signal(n, fs)
    text = csv_text(np.arange(n) / fs, a)
    (tmp_path / "rec.csv").write_text(text)
    code, out, err = measure(tmp_path / "rec.csv", "--json")
    assert code == 0, err
    from_file = json.loads(out)
    with pipe_path(text.encode()) as path:
        code, out, err = measure(path, "--json")
    assert code == 0, err
    from_pipe = json.loads(out)
    assert from_pipe["samples"] == n and from_pipe["time_column"] == "time"
    for key in ("a_w", "vdv", "mtvv", "fs", "a8"):
        assert from_pipe[key] == from_file[key], key


def test_a_semicolon_pipe_keeps_its_decimal_commas(tmp_path):
    n, fs = 4000, 500.0
    a = signal(n, fs)
    text = csv_text(np.arange(n) / fs, a, header="time;accel", sep=";").replace(".", ",")
    with pipe_path(text.encode()) as path:
        code, out, err = measure(path, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["samples"] == n
    assert d["a_w"] == pytest.approx(float(iso.weighted_rms(np.round(a, 6), fs)), rel=1e-9)


def test_dev_zero_is_refused_within_the_memory_budget():
    """``measure /dev/zero`` read until the machine killed it (24 GB): a device is read
    with a byte cap of memory budget / 16."""
    so.budget.set_memory_budget("16M")
    try:
        line = one_line_error(measure("/dev/zero"), "'/dev/zero'", "pipe or device",
                              "1 MiB", "memory budget of 16 MiB")
    finally:
        so.budget.set_memory_budget(None)
    assert "SUSPOPT_MEMORY_BUDGET" in line


def test_a_pipe_beyond_the_cap_is_refused_and_one_within_is_read(tmp_path):
    n, fs = 3000, 500.0
    text = csv_text(np.arange(n) / fs, signal(n, fs)).encode()
    so.budget.set_memory_budget(16 * (len(text) - 1))  # the cap: one byte short
    try:
        with pipe_path(text) as path:
            one_line_error(measure(path), "pipe or device")
        so.budget.set_memory_budget(16 * len(text))  # exactly the record
        with pipe_path(text) as path:
            code, out, err = measure(path, "--json")
    finally:
        so.budget.set_memory_budget(None)
    assert code == 0, err
    assert json.loads(out)["samples"] == n


# ---- 5.8: a data logger's time stamps

def test_jittered_200_hz_stamps_are_accepted_and_say_so(tmp_path):
    """+-10 us of jitter on 5 ms steps (0.4 % of a step per stamp) was refused at 0.1 %."""
    n, fs = 20_000, 200.0
    rng = np.random.default_rng(3)
    a = signal(n, fs)
    t = np.arange(n) / fs + rng.uniform(-10e-6, 10e-6, n)
    p = tmp_path / "jitter.csv"
    p.write_text(csv_text(t, a))
    code, out, err = measure(p, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["fs"] == pytest.approx(fs, rel=1e-6)
    assert 0.002 < d["time_step_jitter"] <= M.TIME_STEP_TOLERANCE
    assert d["time_step_tolerance"] == M.TIME_STEP_TOLERANCE == 0.01
    # the same samples at the nominal rate: the same judgement
    (tmp_path / "plain.csv").write_text("accel\n" + "".join(f"{v:.6f}\n" for v in a))
    code, out2, err = measure(tmp_path / "plain.csv", "--fs", "200", "--json")
    assert code == 0, err
    assert json.loads(out2)["a_w"] == pytest.approx(d["a_w"], rel=1e-6)
    code, text, err = measure(p)
    assert code == 0, err
    assert "largest step deviates" in text and "tolerance 1%" in text


def test_a_clock_a_hair_slow_is_not_too_low(tmp_path):
    """A nominal 200 Hz logger whose stamps give 199.99 Hz was refused as '200 Hz, too low
    ... needs at least 200 Hz'; down to 1 % below the minimum is accepted, not beyond."""
    n = 4000
    a = signal(n, 200.0)
    p = tmp_path / "slow.csv"
    p.write_text(csv_text(np.arange(n) * 0.0050005, a, tfmt="{:.7f}"))
    code, out, err = measure(p, "--json")
    assert code == 0, err
    assert json.loads(out)["fs"] == pytest.approx(1 / 0.0050005, rel=1e-9)
    p.write_text(csv_text(np.arange(n) / 197.0, a, tfmt="{:.8f}"))
    one_line_error(measure(p), "197 Hz", "200 Hz (less 1%)")
    with pytest.raises(so.SuspoptError, match="197 Hz is too low"):
        iso.assess_record(a, 197.0)


def test_the_weighting_holds_its_accuracy_at_the_lowest_accepted_rate():
    """Why 1 %: at 0.99 x 200 Hz the digital Wk still matches the analogue |W(f)| within
    1 % up to the band's top (80 Hz), the bound weighted_signal states for 0.4 fs."""
    fs = iso.minimum_rate("Wk") * (1 - RATE_TOLERANCE)
    n = int(fs * 20)
    for f in (20.0, 60.0, 80.0):
        x = np.sin(2 * np.pi * f * np.arange(n) / fs)
        y = iso.weighted_signal(x, fs, "Wk")[n // 2:]  # past the start-up
        gain = np.sqrt(2.0 * np.mean(y * y))
        exact = float(np.sqrt(iso.weighting_magnitude_squared("Wk", f)))
        assert gain == pytest.approx(exact, rel=0.01), f


def test_integer_epoch_nanoseconds_are_recognised_and_read_exactly(tmp_path):
    """Integer ns epoch stamps (1.7e18, beyond float64's 2^53) with a logger's +-2 us
    jitter: recognised as ns without --time-unit, the steps read to the nanosecond."""
    n, t0 = 20_000, 1_712_345_678_901_234_567
    rng = np.random.default_rng(5)
    a = signal(n, 200.0)
    stamps = t0 + 5_000_000 * np.arange(n, dtype=np.int64) + rng.integers(-2000, 2001, n)
    p = tmp_path / "ns.csv"
    p.write_text("time,accel\n" + "".join(f"{s},{v:.6f}\n" for s, v in zip(
        stamps.tolist(), a, strict=True)))
    code, out, err = measure(p, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["time_unit"] == "ns"
    assert d["fs"] == pytest.approx(1e9 * (n - 1) / float(stamps[-1] - stamps[0]), rel=1e-12)
    steps = np.diff(stamps)
    med = float(np.median(steps))
    assert d["time_step_jitter"] == pytest.approx(float(np.max(np.abs(steps - med))) / med,
                                                  rel=1e-12)
    # exact steps stay exact (float64 would make them 5e6 +- 256 ns)
    p.write_text("time,accel\n" + "".join(f"{t0 + 5_000_000 * k},{v:.6f}\n"
                                          for k, v in enumerate(a)))
    code, out, err = measure(p, "--json")
    assert code == 0, err
    assert json.loads(out)["time_step_jitter"] == 0.0 and json.loads(out)["fs"] == 200.0
    code, text, err = measure(p)
    assert "integer epoch nanoseconds, recognised" in text


def test_beyond_the_tolerance_the_worst_step_is_named(tmp_path):
    n, fs = 2000, 500.0
    t = np.arange(n) / fs
    t[300:] += 0.015 / fs   # step 300 (data row 301) 1.5 % long
    t[700:] += 0.04 / fs    # step 700 (data row 701) 4 % long: the worst
    p = tmp_path / "gap.csv"
    p.write_text(csv_text(t, signal(n, fs), tfmt="{:.9f}"))
    line = one_line_error(measure(p), "data row 701", "uniformly sampled", "1%", "--fs HZ")
    assert "data row 301" not in line


@settings(max_examples=25, deadline=None)
@given(n=st.integers(50, 3000), fs=st.sampled_from([200.0, 512.0, 1000.0, 8192.0]),
       jitter=st.floats(0.0, 0.0024), bad=st.floats(0.025, 0.6),
       where=st.floats(0.0, 1.0), seed=st.integers(0, 2**31))
def test_jitter_rule_family(n, fs, jitter, bad, where, seed):
    """Stamps jittered by up to 0.24 % of a step (steps within 0.48 % of the true step,
    so within 0.96 % of their median) are accepted, the rate within the jitter over the
    record; one step more than 1 % off the others is
    refused, naming its data row (2.5 % and more: beyond any jittered step)."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / fs
    t = np.arange(n) * dt + rng.uniform(-jitter, jitter, n) * dt
    rate, j = M.rate_from_time(t - t[0], "t", "r.csv", "s")
    assert j <= 4 * jitter / (1 - 2 * jitter) + 1e-9
    assert rate == pytest.approx(fs, rel=2 * jitter / (n - 1) + 1e-12)
    k = int(where * (n - 2))
    t[k + 1:] += bad * dt  # step k (data row k + 2) off by `bad` of a step
    with pytest.raises(CliError, match=f"data row {k + 2}: time step"):
        M.rate_from_time(t - t[0], "t", "r.csv", "s")
