"""Conventions every ``suspopt`` subcommand keeps (parametrised over every command).

Through subprocess (the real entry point): ``--help``/``--version``, exit 3 for an
infeasible limit, ``--debug`` tracebacks.  In process with stdout and stderr captured
at the file-descriptor level (conftest.run_cli): every subcommand's ``--help``, one
JSON document on stdout with ``--json`` and nothing else, one ``suspopt: error:``
line and no traceback for bad input (exit 2).  In process (the same ``main``): options
carry units, speeds are km/h, ``--vehicle`` / ``--route`` files replace the embedded
data, number options take ``a,b,c`` and ``A:B:N`` alike, and the wider matrix of bad
inputs.
"""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import run_cli

import suspopt as so
from suspopt.cli import app as cli

CLI = [sys.executable, "-m", "suspopt.cli"]
#: every command: a missing command module fails the suite (build_parser imports each one)
COMMANDS = list(cli.COMMANDS)

# options whose value is a name, a path, a syntax of its own or a count, not a quantity
NON_QUANTITY = {"out", "vehicle", "route", "record", "column", "time_column", "objectives",
                "road", "output", "weighting", "axle", "grid", "quadrature", "help"}


def run(*args, timeout=300):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def main(capsys, *args):
    """Run the CLI in process; return (exit code, stdout, stderr)."""
    code = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def one_error_line(code, err, expect_code=2, *needles):
    assert code == expect_code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("suspopt: error:"), err
    assert "Traceback" not in err
    for n in needles:
        assert n.lower() in lines[0].lower(), (n, lines[0])


def subparsers():
    parser = cli.build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A measured-acceleration CSV for ``suspopt measure``: 60 s at 200 Hz."""
    t = np.arange(0, 60, 0.005)
    a = 0.8 * np.sin(2 * np.pi * 4.0 * t) + 0.3 * np.sin(2 * np.pi * 1.3 * t)
    p = tmp_path_factory.mktemp("rec") / "record.csv"
    rows = (f"{ti:.3f},{ai:.6f}" for ti, ai in zip(t, a, strict=True))
    p.write_text("time,accel\n" + "\n".join(rows))
    return p


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A vehicle and a route differing from the embedded ones."""
    d = tmp_path_factory.mktemp("files")
    car = so.reference_car()
    other = car.replace(front=so.Axle(spring_stiffness=40000.0, damping=3000.0),
                        rear=so.Axle(spring_stiffness=35000.0, damping=2500.0),
                        total_sprung_mass=1500.0)
    (d / "car.toml").write_text(other.to_toml())
    route = so.reference_route()
    segs = tuple(so.Segment(s.name, s.length * 0.8, s.road, s.speed_limit * 0.9)
                 for s in route.segments)
    (d / "route.toml").write_text(so.Route(segs, driving_hours=6.0).to_toml())
    return {"dir": d, "vehicle": d / "car.toml", "route": d / "route.toml"}


def minimal_args(command, tmp_path, record):
    """The least a command needs to run quickly (None: covered elsewhere)."""
    return {
        "report": None,  # tests/test_report.py runs it (once: it is the slow one)
        "sweep": ["--spring-stiffness", "20000,30800", "--damping", "1000:3000:3",
                  "--speed-kmh", "60,80", "--out", tmp_path / "sweep.csv"],
        "pareto": ["--n-points", "5"],
        "codesign": ["--scan-points", "5"],
        "measure": [record],
    }.get(command, [])


# --------------------------------------------------------------------------- subprocess
def test_top_level_help_and_version():
    r = run("--help")
    assert r.returncode == 0 and r.stderr == ""
    for c in COMMANDS:
        assert c in r.stdout, c
    # --version and no command in-process: the same main, its output on fd 1 (the process
    # entry point: --help above)
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"suspopt {so.__version__}"
    r = run_cli()
    assert r.returncode == 0 and "usage" in r.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_subcommand_help(command):
    r = run_cli(command, "--help")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"usage: suspopt {command}")
    assert r.stderr == ""


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "report"])  # report: slow,
def test_json_prints_one_document_and_nothing_else(command, tmp_path, record):  # own tests
    args = minimal_args(command, tmp_path, record)
    r = run_cli(command, *args, "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)  # raises on anything before or after the one document
    assert isinstance(doc, dict) and doc
    assert r.stdout.strip().startswith("{") and r.stdout.strip().endswith("}")

    def finite(x):
        if isinstance(x, dict):
            return all(finite(v) for v in x.values())
        if isinstance(x, list):
            return all(finite(v) for v in x)
        return not isinstance(x, float) or math.isfinite(x)
    assert finite(doc)


@pytest.mark.parametrize("args,needle", [
    (["modes", "--vehicle", "missing.toml"], "does not exist"),
    (["modes", "--no-such-option"], "no-such-option"),
    (["no-such-command"], "no-such-command"),
    (["damping", "--spring-stiffness", "1:2"], "A:B:N"),
    (["trips", "--exposure-limit", "0"], "exposure_limit"),
])
def test_bad_input_exit_2_one_line_no_traceback(args, needle):
    r = run_cli(*args)
    one_error_line(r.returncode, r.stderr, 2, needle)
    assert r.stdout == ""


def test_debug_shows_the_traceback():
    r = run("modes", "--vehicle", "missing.toml", "--debug")
    assert r.returncode != 0
    assert "Traceback" in r.stderr and "SuspoptError" in r.stderr


def test_infeasible_limit_exit_3_with_the_best_value():
    r = run("trips", "--exposure-limit", "0.01", "--whole-trips")
    one_error_line(r.returncode, r.stderr, 3)
    assert re.search(r"\d\.\d+", r.stderr), "the best achievable value is stated"
    assert r.stdout == ""


# --------------------------------------------------------------------------- in process
@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_states_its_unit(command):
    p = subparsers()[command]
    missing = []
    for a in p._actions:
        if not a.option_strings or a.nargs == 0 or a.choices is not None:
            continue
        if a.dest in NON_QUANTITY or a.metavar in ("N",):
            continue
        text = a.help or ""
        if not re.search(r"\[[^\]]+\]", text):
            missing.append(f"{a.option_strings[-1]}: {text!r}")
    assert not missing, f"options of suspopt {command} without a [unit]: {missing}"


@pytest.mark.parametrize("command", COMMANDS)
def test_speeds_a_person_types_are_kmh(command):
    p = subparsers()[command]
    for a in p._actions:
        for opt in a.option_strings:
            if "speed" in opt:
                assert opt.endswith("-kmh"), opt
                assert "km/h" in (a.help or ""), opt


@pytest.mark.parametrize("command", COMMANDS)
def test_common_options_present(command):
    opts = {o for a in subparsers()[command]._actions for o in a.option_strings}
    assert {"--json", "--debug", "--help"} <= opts
    if command != "measure":  # measure judges a recorded signal: no car, no route
        assert "--vehicle" in opts


def _vehicle_and_route_commands(option):
    out = []
    for c in COMMANDS:
        if c == "report":
            continue  # covered by its own tests (slow)
        if option in {o for a in subparsers()[c]._actions for o in a.option_strings}:
            out.append(c)
    return out


@pytest.mark.parametrize("command", _vehicle_and_route_commands("--vehicle"))
def test_vehicle_file_replaces_the_embedded_car(command, capsys, files, tmp_path, record):
    args = minimal_args(command, tmp_path, record)
    sweep_out = args[args.index("--out") + 1] if "--out" in args else None
    code, default, err = main(capsys, command, *args, "--json")
    assert code == 0, err
    if sweep_out is not None:  # the numbers are in the file
        default = sweep_out.read_text()
    code, other, err = main(capsys, command, *args, "--json", "--vehicle", files["vehicle"])
    assert code == 0, err
    if sweep_out is not None:
        assert default != sweep_out.read_text()
    else:
        assert json.loads(default) != json.loads(other)
    code, _, err = main(capsys, command, *args, "--vehicle", files["dir"] / "missing.toml")
    one_error_line(code, err, 2, "missing.toml")


def test_modes_from_a_vehicle_file_are_that_cars(capsys, files):
    code, out, err = main(capsys, "modes", "--json", "--vehicle", files["vehicle"])
    assert code == 0, err
    car = so.Vehicle.from_toml(files["vehicle"])
    nf = json.loads(out)["natural_frequencies"]
    for corner in ("front", "rear"):
        assert nf[corner] == pytest.approx(so.natural_frequencies(car.corner(corner)),
                                           rel=1e-12)


@pytest.mark.parametrize("command", _vehicle_and_route_commands("--route"))
def test_route_file_replaces_the_embedded_route(command, capsys, files, tmp_path, record):
    args = minimal_args(command, tmp_path, record)
    code, default, err = main(capsys, command, *args, "--json")
    assert code == 0, err
    code, other, err = main(capsys, command, *args, "--json", "--route", files["route"])
    assert code == 0, err
    if command != "sweep":
        assert json.loads(default) != json.loads(other)
    code, _, err = main(capsys, command, *args, "--route", files["dir"] / "missing.toml")
    one_error_line(code, err, 2, "missing.toml")


def test_trips_on_a_route_file_is_that_route(capsys, files):
    code, out, err = main(capsys, "trips", "--json", "--route", files["route"],
                          "--speeds-kmh", "90,80,20")
    assert code == 0, err
    doc = json.loads(out)
    route = so.Route.from_toml(files["route"])
    plan = so.evaluate_speeds(so.reference_car().corner("front"), route, [90, 80, 20])
    text = json.dumps(doc)
    assert f"{plan.trips_per_day!r}"[:10] in text
    assert f"{plan.exposure!r}"[:10] in text


@pytest.mark.parametrize("command,option,as_list,as_range", [
    ("damping", "--spring-stiffness", "15400,23100,30800", "15400:30800:3"),
    ("trips", "--speeds-kmh", "100,100,100", "100:100:3"),
    ("sweep", "--damping", "1000,2000,3000", "1000:3000:3"),
])
def test_number_options_take_lists_and_ranges_alike(command, option, as_list, as_range,
                                                    capsys, tmp_path):
    extra = []
    if command == "sweep":
        extra = ["--out", tmp_path / "s.csv"]
    code, a, err = main(capsys, command, option, as_list, "--json", *extra)
    assert code == 0, err
    code, b, err = main(capsys, command, option, as_range, "--json", *extra)
    assert code == 0, err
    assert json.loads(a) == json.loads(b)


def _bad_inputs(tmp):
    (tmp / "malformed.toml").write_text("[vehicle]\ntotal_sprung_mass = 1675.0\nwheelbase = = 2\n")
    car = so.reference_car().to_toml()
    (tmp / "unknown.toml").write_text(car.replace("wheelbase", "wheel_base"))
    (tmp / "negative.toml").write_text(car.replace("damping = 4500.0", "damping = -5.0"))
    (tmp / "binary.toml").write_bytes(b"\xff\xfe\x00garbage")
    route = so.reference_route().to_toml()
    (tmp / "route_unknown.toml").write_text(route.replace("length_km", "lenght_km", 1))
    (tmp / "route_zero.toml").write_text(route.replace("speed_limit_kmh = 110.0",
                                                       "speed_limit_kmh = 0.0", 1))
    (tmp / "route_iso.toml").write_text(route.replace("{ severity = 1e-06, waviness = 3.0 }",
                                                      '{ iso8608 = "Z" }', 1))
    return [
        # unreadable or malformed TOML (with its line), unknown key, non-physical value
        (["modes", "--vehicle", tmp / "malformed.toml"], ["malformed", "line 3"]),
        (["modes", "--vehicle", tmp / "binary.toml"], ["cannot be read"]),
        (["modes", "--vehicle", tmp], ["cannot be read"]),
        (["modes", "--vehicle", tmp / "unknown.toml"], ["wheel_base"]),
        (["modes", "--vehicle", tmp / "negative.toml"], ["front.damping", "-5"]),
        (["trips", "--route", tmp / "route_unknown.toml"], ["lenght_km"]),
        (["trips", "--route", tmp / "route_zero.toml"], ["speed_limit_kmh"]),
        (["trips", "--route", tmp / "route_iso.toml"], ["iso8608"]),
        # missing file
        (["trips", "--route", tmp / "nope.toml"], ["does not exist"]),
        (["measure", tmp / "nope.csv"], ["nope.csv"]),
        # unknown output name
        (["sweep", "--output", "sprung_jerk", "--out", tmp / "s.csv"], ["sprung_jerk"]),
        (["pareto", "--objectives", "sprung_accel,comfort"], ["comfort"]),
        # bad range syntax
        (["damping", "--spring-stiffness", "1:2:x"], ["A:B:N"]),
        (["sweep", "--damping", "1000:9000", "--out", tmp / "s.csv"], ["A:B:N"]),
        (["trips", "--speeds-kmh", "a,b,c"], ["--speeds-kmh"]),
        # non-positive speed or limit
        (["damping", "--speed-kmh", "0"], ["speed"]),
        (["sweep", "--speed-kmh", "-80", "--out", tmp / "s.csv"], ["speed"]),
        (["trips", "--speeds-kmh", "110,0,10"], ["speed"]),
        (["trips", "--exposure-limit", "-1"], ["exposure_limit"]),
        (["trips", "--segment-rms-limit", "0"], ["segment_rms_limit"]),
        (["codesign", "--exposure-limit", "0"], ["exposure_limit"]),
        (["report", "--vehicle", tmp / "negative.toml"], ["front.damping"]),
        (["report", "--route", tmp / "route_zero.toml"], ["speed_limit_kmh"]),
    ]


def test_bad_inputs_each_give_one_line_and_exit_2(capsys, tmp_path):
    failures = []
    for args, needles in _bad_inputs(tmp_path):
        code, out, err = main(capsys, *args)
        lines = err.strip().splitlines()
        ok = (code == 2 and len(lines) == 1 and lines[0].startswith("suspopt: error:")
              and all(n.lower() in lines[0].lower() for n in needles) and out == "")
        if not ok:
            failures.append((" ".join(map(str, args)), code, err.strip()))
    assert not failures, "\n".join(map(str, failures))
