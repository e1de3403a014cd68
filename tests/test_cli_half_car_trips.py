"""``suspopt trips`` / ``codesign`` for the half car: a vehicle file with a seat, or --model."""

import json

import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.models.seat import Seat

ROUTE = """[route]
driving_hours = 8.0

[[route.segment]]
name = "rough"
length_km = 10.0
speed_limit_kmh = 110.0
road = { severity = 1e-5, waviness = 2.5 }

[[route.segment]]
name = "very_rough"
length_km = 5.0
speed_limit_kmh = 110.0
road = { severity = 1e-4, waviness = 2.0 }
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("hc")
    car = so.reference_car().replace(seat=Seat(mass=80.0, stiffness=50000.0, damping=1000.0,
                                               position=0.3, height=0.6))
    (d / "car.toml").write_text(car.to_toml(), encoding="utf-8")
    (d / "route.toml").write_text(ROUTE, encoding="utf-8")
    return str(d / "car.toml"), str(d / "route.toml")


def test_trips_with_a_seat_file_is_the_half_car(files, capsys):
    car, route = files
    assert main(["trips", "--json", "--vehicle", car, "--route", route,
                 "--exposure-limit", "0.5"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["model"] == "half-car" and d["binding_axis"] == "z"
    assert set(d["exposure_axes"]) == {"z", "x"} and d["success"]
    assert d["certificate"]["global"] and d["certificate"]["relative_gap"] < 1e-6
    assert d["exposure_a8"] == pytest.approx(0.5, rel=1e-6)
    assert main(["trips", "--vehicle", car, "--route", route, "--speeds-kmh", "60,50"]) == 0
    text = capsys.readouterr().out
    # an evaluated plan optimised nothing: the larger axis, no "binding" (issue 19 s5)
    assert "the larger axis z" in text and "exposure at the seat" in text
    assert "binding" not in text


def test_codesign_half_car_text_names_the_binding_axis(files, capsys):
    car, route = files
    assert main(["codesign", "--vehicle", car, "--route", route, "--exposure-limit", "0.5",
                 "--bounds", "front_damping=1000:9000", "--scan-points", "2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Codesign (half car): front_damping = ")
    assert "binding axis" in out


def test_half_car_cases_model_is_a_default(capsys):
    """Issue 16 5.3: --model is the default of the rows' model column (no longer refused
    with --cases); a missing cases file is still one line."""
    assert main(["trips", "--model", "half-car", "--cases", "x.csv"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("suspopt: error:") and "'x.csv' does not exist" in err
