"""Hostile command lines (issue 12): interrupts, output targets, odd options and values.

Every failure is one ``suspopt: error:`` line on stderr, exit 2 (3 for a limit no plan
meets, 128 + signal for an interrupt), no traceback, and nothing left on disk.
"""

import json
import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from conftest import cold_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.cli import app as cli
from suspopt.errors import check_finite, describe
from suspopt.io import atomic as _io

CLI = [sys.executable, "-m", "suspopt.cli"]


def in_process(capsys, *args):
    code = cli.main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def assert_one_error_line(code, err, expect=2, *needles):
    assert code == expect, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
    assert "Traceback" not in err
    for n in needles:
        assert n.lower() in lines[0].lower(), (n, lines[0])


def listing(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ------------------------------------------------------------------ item 2, 7, 9: signals
def _handlers_installed(pid) -> bool:
    """True once the process catches SIGTERM (suspopt.cli.main has installed its handlers)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt"))
    except (OSError, StopIteration):
        return False
    return bool(caught & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("command,sig,delays", [
    (["report", "--out", "new/sub/R", "--quiet"], signal.SIGINT, (0.0, 0.4, 1.5)),
    (["sweep", "--damping", "1000:9000:400", "--spring-stiffness", "15000:60000:400",
      "--out", "new/sub/x.parquet", "--json"], signal.SIGTERM, (0.0, 0.4, 1.5)),
    (["pareto", "--out", "new/sub/front.csv", "--json"], signal.SIGINT, (0.0, 0.6)),
])
def test_an_interrupt_at_any_moment_exits_128_plus_signal_and_leaves_nothing(
        tmp_path, command, sig, delays):
    """Items 2, 7, 9: Ctrl-C (or SIGTERM) early in the run (while JAX is imported, where
    it used to be swallowed) or later: exit 130 / 143, one line, no file, no folder."""
    for delay in delays:
        p = subprocess.Popen([*CLI, *command], cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=cold_env())
        try:
            deadline = time.monotonic() + 60
            while not _handlers_installed(p.pid):
                assert p.poll() is None, p.communicate()
                assert time.monotonic() < deadline
                time.sleep(0.005)
            time.sleep(delay)
            p.send_signal(sig)
            _, err = p.communicate(timeout=120)
        finally:
            if p.poll() is None:
                p.kill()
        assert_one_error_line(p.returncode, err, 128 + sig, "interrupted")
        assert listing(tmp_path) == [], (delay, listing(tmp_path))


def test_failed_writes_remove_the_folders_they_created(tmp_path):
    """Item 9, in the one writer every command uses."""
    with pytest.raises(RuntimeError), _io.atomic_path(tmp_path / "new" / "sub" / "x.csv") as t:
        t.write_text("half")
        raise RuntimeError("failed mid-way")
    with pytest.raises(KeyboardInterrupt), _io.atomic_directory(tmp_path / "a" / "b" / "R"):
        raise KeyboardInterrupt
    (tmp_path / "kept").mkdir()
    with pytest.raises(RuntimeError), _io.atomic_path(tmp_path / "kept" / "new" / "x"):
        raise RuntimeError
    assert listing(tmp_path) == ["kept"]


# ------------------------------------------------------------------ item 3, 8: targets
def _hostile_targets(tmp):
    (tmp / "a_file").write_text("x")
    (tmp / "a_dir").mkdir()
    return ["", " ", ".", "..", "a_dir", "a_dir/", str(tmp / "a_file" / "x.csv"),
            "n" * 300 + ".csv", "/proc/suspopt.csv", "/proc/1/sub/x.csv"]


@pytest.mark.parametrize("command", [
    ["sweep", "--damping", "1000,2000"], ["pareto", "--n-points", "3"], ["report"]])
def test_every_command_refuses_a_bad_output_target_up_front(command, tmp_path, capsys,
                                                          monkeypatch):
    """Items 3 and 8: one line, exit 2, before anything is computed, nothing created."""
    monkeypatch.chdir(tmp_path)
    targets = _hostile_targets(tmp_path)
    before = listing(tmp_path)
    for target in targets:
        if command[0] == "report" and target in ("a_dir", "a_dir/"):
            continue  # an empty folder is a fine report folder
        t0 = time.monotonic()
        code, out, err = in_process(capsys, *command, "--out", target)
        assert_one_error_line(code, err, 2)
        assert len(err) < 400 and out == ""
        assert time.monotonic() - t0 < 5, (target, "refused only after computing")
        assert listing(tmp_path) == before, target


def test_stdout_that_cannot_be_written_is_one_line_exit_2():
    """Item 3: stdout redirected to /dev/full."""
    with open("/dev/full", "w") as full:
        r = subprocess.run([*CLI, "modes", "--json"], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=120)
    assert_one_error_line(r.returncode, r.stderr, 2, "standard output")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    code, _, err = in_process(capsys, "sweep", "--damping", "1000", "--out", ro / "x.csv")
    assert_one_error_line(code, err, 2, "cannot create")


# ------------------------------------------------------------------ items 5, 14, 19, 21
def test_debug_is_global_where_a_user_puts_it(capsys):
    """Item 5: ``suspopt --debug modes`` runs (and --debug shows the traceback)."""
    code, out, err = in_process(capsys, "--debug", "modes", "--json")
    assert code == 0, err
    assert json.loads(out)["natural_frequencies"]
    with pytest.raises(so.SuspoptError):
        cli.main(["--debug", "modes", "--vehicle", "missing.toml"])


def test_unicode_names_on_an_ascii_terminal(tmp_path):
    """Item 5: a segment name that the terminal's encoding lacks is escaped, not a crash."""
    route = so.reference_route()
    segs = tuple(so.Segment(n, s.length, s.road, s.speed_limit)
                 for n, s in zip(["Straße", "öl", "道"], route.segments, strict=True))
    (tmp_path / "r.toml").write_text(so.Route(segs, 8.0).to_toml(), encoding="utf-8")
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    r = subprocess.run([*CLI, "trips", "--route", str(tmp_path / "r.toml"), "--speeds-kmh",
                        "100,80,20"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "Stra\\xdfe" in r.stdout


@pytest.mark.parametrize("option", ["--vehicle", "--route"])
def test_an_empty_file_name_is_refused(option, capsys):
    """Item 14: ``--vehicle ""`` used to mean the reference car."""
    code, _, err = in_process(capsys, "trips", option, "", "--speeds-kmh", "100,100,20")
    assert_one_error_line(code, err, 2, option, "empty")


def test_a_huge_range_is_refused_before_it_is_built(capsys):
    """Item 19: ``--damping 1:2:1000000000`` used to build a list and die of MemoryError."""
    t0 = time.monotonic()
    code, _, err = in_process(capsys, "sweep", "--damping", "1:2:1000000000", "--out", "x.csv")
    assert_one_error_line(code, err, 2, "--damping", "memory budget")
    assert time.monotonic() - t0 < 5
    # a range below the budget keeps its exact values
    assert cli.parse_numbers("1000:9000:81") == [1000 + 8000 * i / 80 for i in range(81)]


@pytest.mark.parametrize("value", ["-5,110,110", "-inf", "-1e3,2,3", "-1:2:3"])
def test_negative_values_are_values_not_options(value, capsys):
    """Item 21: ``--speeds-kmh -5,110,110`` was read as an unknown option."""
    code, _, err = in_process(capsys, "trips", "--speeds-kmh", value)
    assert_one_error_line(code, err, 2, "--speeds-kmh")
    assert "expected one argument" not in err


def test_messages_carry_no_numpy_repr_and_no_huge_echo(capsys):
    """Item 21: np.float64(...) in messages; a 200k-element value echoed into 1 MB."""
    assert describe(np.float64(120.0)) == "120.0"
    assert "np." not in describe(np.array([np.float64(1.0), np.inf]))
    assert cli.one_line("speed np.float64(120.0) over\nnp.int64(3)") == "speed 120.0 over 3"
    with pytest.raises(so.SuspoptError) as info:
        check_finite("values", ["x"] * 200_000)
    assert len(str(info.value)) < 300
    huge = ",".join(["1"] * 200_000) + ",x"
    code, _, err = in_process(capsys, "trips", "--speeds-kmh", huge)
    assert_one_error_line(code, err, 2, "--speeds-kmh")
    assert len(err) <= cli.MAX_MESSAGE + 30


def test_runtime_warnings_are_not_printed_on_success(capsys):
    """Item 21: floating-point RuntimeWarnings of a successful run stay off the terminal."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning that reaches the caller fails this
        code, _, err = in_process(capsys, "modes")
    assert code == 0 and err == ""


# ------------------------------------------------------------------ fuzz (the family)
_NUMBER = st.one_of(
    st.sampled_from(["0", "-0", "-5", "1e300", "-inf", "inf", "nan", "1e-300", "3e6", "x",
                     "", " ", ",", "1:2", "1:2:0", "-1:2:3", "5:5:1", "1:2:2:2", "1_0"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.lists(st.integers(-200, 200).map(str), min_size=1, max_size=4).map(",".join))
_TARGET = st.sampled_from(["", ".", "..", "sub/", "a_file/x.csv", "n" * 260 + ".csv",
                           "/proc/x.csv", "ok.csv", "deep/er/ok.parquet", "ok.txt"])


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_options_and_targets(data, tmp_path_factory, capsys):
    """Many argument vectors through main(): exit 0, 2 or 3; on failure one line, no
    traceback; no file or folder left behind except a complete output."""
    tmp = tmp_path_factory.mktemp("fuzz")
    (tmp / "a_file").write_text("x")
    command = data.draw(st.sampled_from(["modes", "trips", "sweep", "damping"]))
    argv = [command]
    if command == "trips":
        argv += ["--speeds-kmh", data.draw(_NUMBER)]
    elif command == "damping":
        argv += ["--spring-stiffness", data.draw(_NUMBER), "--speed-kmh", data.draw(_NUMBER)]
    elif command == "sweep":
        target = data.draw(_TARGET)
        argv += ["--damping", data.draw(_NUMBER), "--speed-kmh", data.draw(_NUMBER),
                 "--out", target if target.startswith("/") else str(tmp / target)]
    if data.draw(st.booleans()):
        argv.insert(data.draw(st.sampled_from([0, len(argv)])), "--json")
    before = listing(tmp)
    code = cli.main(argv)
    out, err = capsys.readouterr()
    assert code in (0, 2, 3), (argv, err)
    assert "Traceback" not in err
    if code:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), (argv, err)
        assert listing(tmp) == before, argv
        if "--json" in argv:  # issue 16 §5.7: a failure with --json is one document too
            doc = json.loads(out)
            assert doc["exit_code"] == code, (argv, out)
            assert doc["error"] == lines[0].removeprefix("suspopt: error: "), (argv, out)
    else:
        new = set(listing(tmp)) - set(before)
        assert not any(".part" in p or ".old" in p for p in new), new
