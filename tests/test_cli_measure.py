"""``suspopt measure`` on good and bad records (in process, fd-level capture: conftest.run_cli)."""

import json
import math

import numpy as np
import pytest
from conftest import run_cli

FS = 500.0


class _Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def run(*args):
    """``suspopt measure ARGS`` (conftest.run_cli: the CLI's main, fd 1 and 2 captured)."""
    return run_cli("measure", *args)


def run_here(*args):
    """The same entry point in-process (no interpreter start-up: keeps the suite fast)."""
    import contextlib
    import io

    from suspopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["measure", *map(str, args)])
    return _Result(code, out.getvalue(), err.getvalue())


def one_line_error(r, *words):
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), r.stderr
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """20 s at 500 Hz: a 4 Hz sine plus noise, with time and a second column."""
    rng = np.random.default_rng(0)
    t = np.arange(int(20 * FS)) / FS
    a = 0.8 * np.sin(2 * np.pi * 4.0 * t) + 0.05 * rng.standard_normal(t.size)
    path = tmp_path_factory.mktemp("rec") / "record.csv"
    with open(path, "w") as fh:
        fh.write("time,accel,other\n")
        for ti, ai in zip(t, a, strict=True):
            fh.write(f"{ti:.6f},{ai:.9f},0\n")
    return path, a


def test_good_record_json_matches_library(record):
    from suspopt.metrics.iso2631 import assess_record

    path, a = record
    r = run(path, "--column", "accel", "--hours", "4", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    ref = assess_record(np.round(a, 9), FS, "Wk", hours=4.0)
    assert data["fs"] == pytest.approx(FS)
    for key in ("a_w", "vdv", "mtvv", "crest_factor", "a8", "vdv_day"):
        assert data[key] == pytest.approx(getattr(ref, key), rel=1e-9), key
    assert data["a8"] == pytest.approx(data["a_w"] * math.sqrt(4 / 8))
    assert data["vdv_day"] == pytest.approx(data["vdv"] * (4 * 3600 / 20.0) ** 0.25)
    assert data["vdv_required"] is False
    assert data["vdv_action_value"] == 9.1 and data["exposure_limit_value"] == 1.15
    assert data["a8_verdict"] in ("below action value", "action value reached or exceeded",
                                  "limit value exceeded")


def test_good_record_text_index_and_fs(record, tmp_path):
    path, a = record
    r = run(path, "--column", "1", "--time-column", "0")
    assert r.returncode == 0, r.stderr
    for word in ("weighted rms", "VDV", "MTVV", "crest factor", "A(8)", "m/s^1.75",
                 "action 0.5, limit 1.15", "action 9.1, limit 21", "Verdict"):
        assert word in r.stdout, word
    # a file with no time column, rate by --fs, scaled from g
    only = tmp_path / "g.csv"
    only.write_text("acc_g\n" + "\n".join(f"{v / 9.81:.12f}" for v in a) + "\n")
    r1 = run_here(only, "--fs", FS, "--scale", 9.81, "--json")
    r2 = run_here(path, "--column", "accel", "--json")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    assert json.loads(r1.stdout)["a_w"] == pytest.approx(json.loads(r2.stdout)["a_w"], rel=1e-6)


def test_wk_against_a_shock_raises_the_flag(tmp_path):
    t = np.arange(int(30 * FS)) / FS
    a = 0.2 * np.sin(2 * np.pi * 5.0 * t)
    a[int(15 * FS):int(15 * FS) + 25] += 30.0
    p = tmp_path / "shock.csv"
    np.savetxt(p, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="")
    r = run_here(p, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["crest_factor"] > 9 and d["vdv_required"] is True


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_bad_records(tmp_path, record):
    path, _ = record
    good_rows = "".join(f"{i / FS:.6f},{math.sin(i / 10):.6f}\n" for i in range(1000))
    # non-uniform time step: names the row
    rows = good_rows.splitlines()
    rows[400] = f"{400 / FS + 0.001:.6f},0.1"
    p = _write(tmp_path, "jitter.csv", "time,accel\n" + "\n".join(rows) + "\n")
    one_line_error(run(p), "data row 401", "time step")
    # NaN / text in the acceleration column: names row and column
    rows = good_rows.splitlines()
    rows[9] = f"{9 / FS:.6f},nan"
    one_line_error(run(_write(tmp_path, "nan.csv", "time,accel\n" + "\n".join(rows))),
                   "'accel'", "data row 10")
    rows[9] = f"{9 / FS:.6f},abc"
    one_line_error(run_here(_write(tmp_path, "txt.csv", "time,accel\n" + "\n".join(rows))),
                   "'abc'", "data row 10")
    # too short (< 1 s)
    one_line_error(run_here(_write(tmp_path, "short.csv", "time,accel\n0,1\n0.002,2\n0.004,1\n")),
                   "too short")
    # malformed CSV (ragged row), empty file, missing file, binary file
    one_line_error(run(_write(tmp_path, "ragged.csv", "time,accel\n0,1\n0.002,2,3\n")),
                   "well-formed", "line 3")
    one_line_error(run_here(_write(tmp_path, "empty.csv", "")), "empty")
    one_line_error(run_here(tmp_path / "missing.csv"), "does not exist")
    bin_path = tmp_path / "bin.csv"
    bin_path.write_bytes(b"\xff\xfe\x00\x81\x82" * 50)
    one_line_error(run_here(bin_path))
    # column choices
    one_line_error(run_here(path, "--column", "nope"), "'nope'", "columns")
    one_line_error(run_here(path, "--column", "7"), "'7'")
    one_line_error(run_here(path), "--column")  # two columns besides time: ambiguous
    one_line_error(run_here(path, "--column", "time"), "time column")
    one_line_error(run_here(_write(tmp_path, "notime.csv", "accel\n1\n2\n")), "--fs")
    # options
    one_line_error(run_here(path, "--column", "accel", "--weighting", "Wx"), "--weighting")
    one_line_error(run_here(path, "--column", "accel", "--hours", "-1"), "--hours")
    one_line_error(run_here(path, "--column", "accel", "--fs", "100", "--time-column", "time"))
    one_line_error(run_here(_write(tmp_path, "a.csv", "accel\n1\n2\n"), "--fs", "0"), "--fs")
    # decreasing time
    rows = "".join(f"{-i / FS:.6f},0.1\n" for i in range(1000))
    one_line_error(run_here(_write(tmp_path, "back.csv", "time,accel\n" + rows)), "increase")
