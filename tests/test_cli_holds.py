"""What the command line holds to (issue 16 §3.4, §5.1, §5.7), on real files and processes.

* §5.1: a folder output (the report, a ``--scheduler`` sweep's dataset) replaces only a
  folder the package wrote (its ``.suspopt`` marker lists everything in it) or an empty
  one; a user's folder, a plain file or a link is refused, exit 2, before any work.
* §5.7: SIGHUP cleans up like SIGTERM (exit 129); ``--json`` failures print one JSON
  document on stdout; a plan's ``limits`` lists only the limits that are set.
* §3.4: the package's own warnings (SuspoptWarning) are one line each on stderr.
"""

import json
import signal
import subprocess
import sys
import time

import pytest
from conftest import cold_env, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.io import atomic as _io
from suspopt.report import make_report

CLI = [sys.executable, "-m", "suspopt.cli"]
SWEEP = ["sweep", "--damping", "1000:9000:4", "--speed-kmh", "60,80"]


def listing(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def one_error_line(r, code=2, *needles):
    assert r.returncode == code, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def user_folder(tmp_path):
    """``mydata/thesis.tex`` and ``mydata/data/x``: a folder of the user's."""
    mine = tmp_path / "mydata"
    (mine / "data").mkdir(parents=True)
    (mine / "thesis.tex").write_text("x\n")
    (mine / "data" / "x").write_text("keep\n")
    return mine


# ------------------------------------------------------------------ §5.1 data loss
@pytest.mark.parametrize("extra", [["--scheduler", "local:1"], []])
def test_sweep_never_replaces_a_users_folder(tmp_path, extra):
    """``sweep --out mydata`` (a dataset folder with --scheduler, a file without): refused
    before the cluster starts, thesis.tex and data/ kept."""
    mine = user_folder(tmp_path)
    before = listing(tmp_path)
    t0 = time.monotonic()
    r = run_cli(*SWEEP, *extra, "--out", mine)
    line = one_error_line(r, 2, "--out")
    assert time.monotonic() - t0 < 5, "refused only after the work"
    assert listing(tmp_path) == before and (mine / "thesis.tex").read_text() == "x\n"
    if extra:
        assert "suspopt did not write" in line and "mydata" in line


def test_sweep_never_replaces_a_plain_file_by_a_folder(tmp_path):
    plain = tmp_path / "mydata"
    plain.write_text("mine\n")
    r = run_cli(*SWEEP, "--scheduler", "local:1", "--out", plain)
    one_error_line(r, 2, "is a file")
    assert plain.read_text() == "mine\n" and listing(tmp_path) == ["mydata"]


def test_api_sweep_on_a_cluster_refuses_a_users_folder_first(tmp_path, front):
    mine = user_folder(tmp_path)
    plain = tmp_path / "plain"
    plain.write_text("mine\n")
    before = listing(tmp_path)
    for target in (mine, plain):
        t0 = time.monotonic()
        with pytest.raises(so.SuspoptError, match="out .*(did not write|is a file)"):
            so.sweep(front, road=so.PowerLawRoad(10e-6, 2.5), speed=20.0,
                     damping=[1000.0, 2000.0], scheduler="local:1", out=target)
        assert time.monotonic() - t0 < 5, "refused after a cluster was started"
    assert listing(tmp_path) == before


@pytest.fixture(scope="module")
def address():
    """The address of a real LocalCluster (one worker), for ``--scheduler tcp://...``."""
    from suspopt.sweeps.distributed import connect

    with connect("local:1") as client:
        client.wait_for_workers(1, timeout=60)
        yield client.scheduler.address


def test_sweep_dataset_replaces_only_what_the_package_wrote(tmp_path, address):
    """A dataset the package wrote is replaced whole; once a user's file is in it, or its
    marker is not the package's, it is refused; an empty folder is used."""
    import pandas as pd

    ds = tmp_path / "ds"
    ds.mkdir()  # an empty folder may be used
    r = run_cli(*SWEEP, "--scheduler", address, "--out", ds, "--json")
    assert r.returncode == 0, r.stderr
    marker = json.loads((ds / ".suspopt").read_text())
    assert marker["written_by"] == "suspopt" and marker["kind"] == "sweep-dataset"
    assert marker["files"] == ["part-000000.parquet"] == listing(ds)[1:]
    assert len(pd.read_parquet(ds)) == 8  # the marker is hidden from Parquet readers
    r = run_cli("sweep", "--damping", "1500:8500:4", "--speed-kmh", "60,80", "--scheduler",
                address, "--out", ds)  # the same shapes: compiled once on the worker
    assert r.returncode == 0, r.stderr  # replaced whole: the new dataset only
    again = pd.read_parquet(ds)
    assert len(again) == 8 and again["damping"].min() == 1500.0
    assert listing(tmp_path) == ["ds", "ds/.suspopt", "ds/part-000000.parquet"]
    (ds / "thesis.tex").write_text("x\n")
    r = run_cli(*SWEEP, "--scheduler", address, "--out", ds)
    one_error_line(r, 2, "thesis.tex", "suspopt did not write that file")
    assert (ds / "thesis.tex").read_text() == "x\n"
    assert pd.read_parquet(ds / "part-000000.parquet")["damping"].min() == 1500.0
    (ds / "thesis.tex").unlink()
    (ds / ".suspopt").write_text('{"written_by": "someone else", "files": []}')
    r = run_cli(*SWEEP, "--scheduler", address, "--out", ds)
    one_error_line(r, 2, "not a marker suspopt wrote")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]  # no temporary folder


def test_report_refuses_a_folder_with_a_users_summary_json_at_once(tmp_path):
    """The reported case: project/summary.json of the user's, thesis.tex and data/ kept;
    refused before the study (in seconds, not after ~50 s), CLI and API."""
    project = tmp_path / "project"
    (project / "data").mkdir(parents=True)
    (project / "summary.json").write_text('{"my":"own"}')
    (project / "thesis.tex").write_text("x\n")
    before = listing(tmp_path)
    t0 = time.monotonic()
    r = run_cli("report", "--out", project, "--quiet")
    one_error_line(r, 2, "the report folder", "suspopt did not write")
    t0, cli_s = time.monotonic(), time.monotonic() - t0
    with pytest.raises(so.SuspoptError, match="suspopt did not write"):
        make_report(project)
    api_s = time.monotonic() - t0
    assert cli_s < 5 and api_s < 5, (cli_s, api_s)
    assert listing(tmp_path) == before


def test_folder_writer_replaces_only_its_own_folders(tmp_path):
    """suspopt.io.atomic.atomic_directory, the one folder writer (report and datasets)."""
    out = tmp_path / "R"
    with _io.atomic_directory(out, kind="report") as tmp:
        (tmp / "a.csv").write_text("1\n")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.png").write_bytes(b"b")
    assert json.loads((out / ".suspopt").read_text())["files"] == ["sub", "a.csv",
                                                                   "sub/b.png"]
    assert _io.folder_refusal(out) is None
    with _io.atomic_directory(out, kind="report") as tmp:  # replaced whole
        (tmp / "c.csv").write_text("2\n")
    assert listing(out) == [".suspopt", "c.csv"]
    (out / "sub").mkdir()  # a user's folder (even empty) inside: not the package's
    with pytest.raises(so.SuspoptError, match="'sub'"):
        with _io.atomic_directory(out):
            pass
    (out / "sub").rmdir()
    # something of the user's appears while the folder is written: refused at the
    # replacement, the user's file and the old folder kept, no temporary folder left
    with pytest.raises(so.SuspoptError, match="late.txt"):
        with _io.atomic_directory(out) as tmp:
            (tmp / "new.csv").write_text("3\n")
            (out / "late.txt").write_text("mine\n")
    assert listing(tmp_path) == ["R", "R/.suspopt", "R/c.csv", "R/late.txt"]
    (out / ".suspopt").write_text("not json")
    (out / "late.txt").unlink()
    assert "not a marker suspopt wrote" in _io.folder_refusal(out)
    link = tmp_path / "link"
    link.symlink_to(out, target_is_directory=True)
    assert "symbolic link" in _io.folder_refusal(link)
    with pytest.raises(so.SuspoptError, match="current folder"):
        _io.check_target(".", folder=True)


_NAMES = st.lists(st.sampled_from(["a.csv", "b.png", "summary.json", "sub/c.csv",
                                    "sub/d/e.txt", ".hidden", "part-000000.parquet"]),
                  max_size=4, unique=True)


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ours=_NAMES, theirs=_NAMES, marker=st.sampled_from(["ours", "none", "forged"]))
def test_fuzz_a_folder_is_replaced_only_when_all_of_it_is_ours(tmp_path_factory, ours,
                                                                theirs, marker):
    """The family: any mix of the package's files, a user's files and markers. Replaced
    exactly when every entry is listed in the package's own marker (or there are none);
    otherwise refused with every file kept as it was."""
    out = tmp_path_factory.mktemp("fuzz") / "R"
    with _io.atomic_directory(out) as tmp:
        for name in ours:
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_text("ours")
    if marker == "none":
        (out / ".suspopt").unlink()
    elif marker == "forged":
        (out / ".suspopt").write_text(json.dumps({"written_by": "me", "files": ours}))
    added = [n for n in theirs if not (out / n).exists()]
    for name in added:
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("theirs")
    before = {q: q.read_text() for q in out.rglob("*") if q.is_file()}
    entries = listing(out)
    own = marker == "ours" and not added
    allowed = own or not entries  # a forged marker alone is not the package's
    if allowed:
        with _io.atomic_directory(out) as tmp:
            (tmp / "new.csv").write_text("new")
        assert listing(out) == [".suspopt", "new.csv"]
    else:
        with pytest.raises(so.SuspoptError, match="did not write|no suspopt marker|not a marker"):
            with _io.atomic_directory(out) as tmp:
                (tmp / "new.csv").write_text("new")
        assert {q: q.read_text() for q in out.rglob("*") if q.is_file()} == before
    assert sorted(q.name for q in out.parent.iterdir()) == ["R"]  # nothing temporary left


# ------------------------------------------------------------------ §5.7 signals, JSON
def _catches(pid, sig) -> bool:
    """True once the process catches ``sig`` (suspopt.cli.main installed its handlers)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt"))
    except (OSError, StopIteration):
        return False
    return bool(caught & (1 << (sig - 1)))


@pytest.mark.parametrize("delay", [0.0, 1.0])
def test_sighup_cleans_up_like_sigterm(tmp_path, delay):
    """SIGHUP (terminal closed) during ``sweep --out big.csv``: exit 129, one line, no
    ``.big.csv.*.part`` left; with --json one error document on stdout."""
    p = subprocess.Popen([*CLI, "sweep", "--damping", "1000:9000:300", "--spring-stiffness",
                          "15000:60000:300", "--out", "new/big.csv", "--json"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=cold_env())
    try:
        deadline = time.monotonic() + 60
        while not _catches(p.pid, signal.SIGHUP):
            assert p.poll() is None, p.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.005)
        time.sleep(delay)
        p.send_signal(signal.SIGHUP)
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    line = one_error_line(subprocess.CompletedProcess([], p.returncode, out, err), 129,
                          "SIGHUP")
    assert listing(tmp_path) == []
    assert json.loads(out) == {"error": line.removeprefix("suspopt: error: "),
                               "exit_code": 129}


@pytest.mark.parametrize("args,code", [
    (["trips", "--exposure-limit", "-1"], 2),
    (["trips", "--no-such-option"], 2),
    (["sweep", "--damping", "1000", "--out", "x.txt"], 2),
    (["trips", "--whole-trips", "--exposure-limit", "0.5"], 3),
])
def test_json_failure_is_one_document_on_stdout(args, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_cli(*args, "--json")
    line = one_error_line(r, code)
    doc = json.loads(r.stdout)  # exactly one document
    assert doc["error"] == line.removeprefix("suspopt: error: ")
    assert doc["exit_code"] == code
    if code == 3:  # the lowest A(8) a whole-trip plan reaches, as the message says
        assert 0.5 < doc["best"] and f"{doc['best']:.4g}"[:4] in doc["error"]
    assert list(tmp_path.iterdir()) == []


def test_plan_json_lists_only_the_limits_set():
    r = run_cli("trips", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["limits"] == {"exposure_limit": 1.15}
    r = run_cli("trips", "--json", "--vdv-limit", "40", "--travel-rms-limit", "0.05")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["limits"] == {"exposure_limit": 1.15, "travel_rms_limit": 0.05,
                                              "vdv_limit": 40.0}


# ------------------------------------------------------------------ §3.4 warnings
def test_suspopt_warning_is_one_line_on_stderr(tmp_path):
    """``sweep --damping 0,1000``: inf rows for the undamped design, said once, one line;
    stdout with --json stays one document."""
    for extra in ([], ["--json"]):
        r = run_cli("sweep", "--damping", "0,1000", "--speed-kmh", "60,80", "--out",
                    tmp_path / "s.csv", *extra)
        assert r.returncode == 0, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1, r.stderr
        assert lines[0].startswith("suspopt: warning: infinite mean square"), lines
        assert "damping = 0" in lines[0] and "Traceback" not in r.stderr
        if extra:
            assert json.loads(r.stdout)["rows"] == 4
    # the package's own warning class: a RuntimeWarning, so filters on that still catch it
    assert issubclass(so.SuspoptWarning, RuntimeWarning)


def test_a_workers_suspopt_warning_reaches_the_cli_as_one_line(tmp_path, address):
    """The undamped design's warning raised in a dask worker is re-issued on the client:
    one ``suspopt: warning:`` line, as in a local sweep (it used to stay in the worker)."""
    r = run_cli("sweep", "--damping", "0,1000", "--speed-kmh", "60,80", "--scheduler",
                address, "--out", tmp_path / "ds")
    assert r.returncode == 0, r.stderr
    lines = [x for x in r.stderr.strip().splitlines() if x.startswith("suspopt:")]
    assert len(lines) == 1 and lines[0].startswith("suspopt: warning: infinite mean square"), \
        r.stderr
    assert "dask dashboard: http" in r.stderr   # where to watch it (issue 19 §4), not a warning
    assert "Traceback" not in r.stderr
