"""`suspopt trips` and `suspopt codesign` on the command line."""

import json

import pytest
from conftest import run_cli

from suspopt.cli import main


def run(*args):
    return run_cli(*args)


def test_trips_json_keys():
    r = run("trips", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["speeds_kmh"]) == {"smooth", "rough", "very_rough"}
    for key in ("trips_per_day", "exposure_a8", "segment_weighted_rms", "certificate"):
        assert key in d
    assert d["certificate"]["global"] is True
    assert d["trips_per_day"] > 3.02 and d["exposure_a8"] <= 1.15 * (1 + 1e-9)


def test_speeds_kmh_reproduces_table4():
    r = run("trips", "--speeds-kmh", "110,101,8.9", "--json")
    assert r.returncode == 0, r.stderr
    aw = json.loads(r.stdout)["segment_weighted_rms"]
    assert round(aw["smooth"], 3) == 0.394
    assert round(aw["rough"], 3) == 1.149
    assert aw["very_rough"] == pytest.approx(1.146, abs=1e-3)


def test_infeasible_exit_3_one_line():
    r = run("trips", "--whole-trips", "--exposure-limit", "0.5")
    assert r.returncode == 3
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:")
    assert "lowest A(8)" in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize("args", [["trips", "--exposure-limit", "-1"],
                                  ["trips", "--speeds-kmh", "110,101"],
                                  ["trips", "--speeds-kmh", "120,100,10"],
                                  ["trips", "--travel-rms-limit", "0"],
                                  ["codesign", "--bounds", "damping=9000:1000"],
                                  ["codesign", "--bounds", "damping"],
                                  ["codesign", "--bounds", "wheel=1:2"]])
def test_bad_input_exit_2(args, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("suspopt: error:")


def test_codesign_json_keys(capsys):
    # in-process (the subprocess path is covered above): reuses the compiled model
    assert main(["codesign", "--json", "--tyre-force-ratio-limit", "0.3", "--scan-points", "9",
                 "--bounds", "spring_stiffness=15400:61600", "--bounds",
                 "damping=1000:9000"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("spring_stiffness", "damping", "speeds_kmh", "trips_per_day", "exposure_a8",
                "certificate"):
        assert key in d
    assert 15400 <= d["spring_stiffness"] <= 61600 and 1000 <= d["damping"] <= 9000
    assert d["trips_per_day"] > d["nominal_trips_per_day"]


def test_text_output_and_help(capsys):
    assert main(["trips", "--segment-rms-limit", "1.15"]) == 0
    out = capsys.readouterr().out
    assert "very_rough" in out and "certificate: global=True" in out
    with pytest.raises(SystemExit):
        main(["trips", "--help"])
    out = capsys.readouterr().out
    for unit in ("[m/s^2]", "[km/h]", "[m]", "[-]"):
        assert unit in out
