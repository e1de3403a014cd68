"""The half car on the command line (issue 10): ``suspopt modes`` prints the half car's
heave, pitch, wheel-hop and seat modes for ``--model half-car`` or a vehicle file with
half-car data; the quarter-car output stays byte-identical; the other commands refuse
the half car for now (one line, exit 2)."""

import json

import pytest

import suspopt as so
from suspopt.cli import COMMANDS, HALF_CAR_COMMANDS, main
from suspopt.models.half_car import Seat
from suspopt.models.half_car_modes import half_car_modes

#: `suspopt modes` of the reference car before the half car existed (byte for byte).
QUARTER_TEXT = """\
Natural frequencies (report Eqs. 23-24) and exact modes (eigenvalues of A)
corner   bounce Hz    hop Hz   mode      f_n Hz   f_d Hz    zeta
front       1.1701   11.9514   bounce    1.2603   1.0926   0.498
                               hop      11.0967   7.8658   0.705
rear        1.4145   11.9307   bounce    1.5127   1.3255   0.482
                               hop      11.1561   9.3246   0.549
"""
SEAT = Seat.from_frequency(80.0, 4.0, 0.25, position=0.3, height=0.6)


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def half_car_file(tmp_path):
    path = tmp_path / "seated.toml"
    path.write_text(so.reference_car().replace(pitch_inertia=2300.0, seat=SEAT).to_toml(),
                    encoding="utf-8")
    return path


def test_quarter_car_output_unchanged(capsys):
    for argv in (("modes",), ("modes", "--model", "quarter-car")):
        rc, out, err = cli(capsys, *argv)
        assert rc == 0 and err == "" and out == QUARTER_TEXT
    rc, out, _ = cli(capsys, "modes", "--json")
    doc = json.loads(out)
    assert rc == 0 and set(doc) == {"natural_frequencies", "modes"}
    assert doc["modes"]["front"]["bounce"]["natural_hz"] == pytest.approx(1.2603, abs=1e-4)


def test_vehicle_file_with_seat_gives_the_half_car_modes(capsys, half_car_file):
    rc, out, err = cli(capsys, "modes", "--vehicle", str(half_car_file))
    assert rc == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("Half-car modes")
    assert "2300 kg m^2" in lines[1] and "seat 80 kg at x = 0.3 m, 4 Hz" in lines[1]
    assert [ln.split()[0] for ln in lines[3:]] == ["heave", "pitch", "front_hop", "rear_hop",
                                                  "seat"]
    rc, out, _ = cli(capsys, "modes", "--vehicle", str(half_car_file), "--json")
    doc = json.loads(out)
    car = so.Vehicle.from_toml(half_car_file)
    expected = half_car_modes(car.half_car())
    assert rc == 0 and doc["model"] == "half-car" and doc["pitch_inertia"] == 2300.0
    assert doc["pitch_inertia_given"] is True
    assert doc["seat"]["mass"] == 80.0 and doc["seat"]["natural_hz"] == pytest.approx(4.0)
    assert doc["modes"] == expected
    # the text shows the same numbers
    for ln in lines[3:]:
        name, f_n = ln.split()[:2]
        assert float(f_n) == pytest.approx(expected[name]["natural_hz"], abs=6e-5)
    # --model quarter-car: the file's corners, as before
    rc, out, _ = cli(capsys, "modes", "--vehicle", str(half_car_file), "--model", "quarter-car")
    assert rc == 0 and out == QUARTER_TEXT


def test_model_half_car_on_the_reference_car_is_the_two_corners(capsys):
    """Dynamic index 1, no seat: the body modes are the corners' bounce modes."""
    rc, out, _ = cli(capsys, "modes", "--model", "half-car", "--json")
    doc = json.loads(out)
    assert rc == 0 and doc["seat"] is None and doc["dynamic_index"] == pytest.approx(1.0)
    assert doc["pitch_inertia_given"] is False and set(doc["modes"]) == {
        "heave", "pitch", "front_hop", "rear_hop"}
    quarter = json.loads(cli(capsys, "modes", "--json")[1])["modes"]
    body = sorted(m["natural_hz"] for k, m in doc["modes"].items() if k in ("heave", "pitch"))
    corners = sorted(quarter[a]["bounce"]["natural_hz"] for a in ("front", "rear"))
    assert body == pytest.approx(corners, rel=1e-9)
    hops = sorted([doc["modes"]["front_hop"]["natural_hz"], doc["modes"]["rear_hop"]["natural_hz"]])
    assert hops == pytest.approx(sorted(quarter[a]["hop"]["natural_hz"] for a in ("front", "rear")),
                                 rel=1e-9)
    rc, out, _ = cli(capsys, "modes", "--model", "half-car")
    assert rc == 0 and "dynamic index 1.0000, default), no seat" in out


def test_rigid_seat_text(capsys, tmp_path):
    path = tmp_path / "rigid.toml"
    path.write_text(so.reference_car().replace(seat=Seat(mass=70.0, position=-0.2)).to_toml())
    rc, out, _ = cli(capsys, "modes", "--vehicle", str(path))
    assert rc == 0 and "rigid seat 70 kg at x = -0.2 m" in out and "\nseat " not in out
    doc = json.loads(cli(capsys, "modes", "--vehicle", str(path), "--json")[1])
    assert doc["seat"]["stiffness"] is None and doc["seat"]["natural_hz"] is None


def _required(command, tmp_path):
    return {"sweep": ["--out", str(tmp_path / "s.parquet")], "report": ["--out",
            str(tmp_path / "rep")]}.get(command, [])


REFUSING = [c for c in COMMANDS if c not in HALF_CAR_COMMANDS and c != "measure"]


@pytest.mark.parametrize("command", REFUSING)
def test_other_commands_refuse_model_half_car(capsys, tmp_path, command):
    rc, out, err = cli(capsys, command, "--model", "half-car", *_required(command, tmp_path))
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("suspopt: error: ")
    assert "not yet available for the half car" in err and "--model quarter-car" in err
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize("command", REFUSING)
def test_other_commands_refuse_a_half_car_file(capsys, tmp_path, half_car_file, command):
    rc, out, err = cli(capsys, command, "--vehicle", str(half_car_file),
                       *_required(command, tmp_path))
    assert rc == 2 and out == "" and err.count("\n") == 1
    assert "not yet available for the half car" in err and str(half_car_file) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seated.toml"]


def test_quarter_car_option_keeps_other_commands_working(capsys, half_car_file):
    """A vehicle file with half-car data and --model quarter-car: the corners, as before."""
    rc, out, _ = cli(capsys, "damping", "--vehicle", str(half_car_file), "--model",
                     "quarter-car", "--json")
    ref = json.loads(cli(capsys, "damping", "--json")[1])
    assert rc == 0 and json.loads(out) == ref


def test_bad_model_and_bad_seat_file(capsys, tmp_path):
    rc, _, err = cli(capsys, "modes", "--model", "truck")   # (full-car is a model: issue 18)
    assert rc == 2 and "invalid choice: 'truck'" in err and err.count("\n") == 1
    path = tmp_path / "bad.toml"
    path.write_text(so.reference_car().to_toml() + "\n[vehicle.seat]\nmass = 80.0\nheigth = 1\n")
    rc, _, err = cli(capsys, "modes", "--vehicle", str(path))
    assert rc == 2 and f"{path}: unknown key vehicle.seat.'heigth'" in err
