"""The full car's bad input (issue 18's list) and its geometry in batches.

Each bad input of the issue (a negative roll inertia, a track wider than 3 m or narrower
than 0.5 m, a seat outside the body's footprint, a coherence outside [0, 1], seat_accel_y
asked of a car without a seat) is one SuspoptError naming the field in the API and one
line on stderr with exit code 2 on the command line, nothing on stdout and no file.

The car's geometry (axle positions, track widths) sets the wheels' road delays and the
tracks' coherence: a sweep takes it as an axis (its kernel computes both per design;
tests/test_geometry_sweep.py), an optimiser's field over it is refused naming the field,
in the API and on the command line alike; a car built per geometry (or so.codesign, which
builds each design) follows it -- checked against so.rms of FullCars built from scratch.
"""

from __future__ import annotations

import numpy as np
import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.errors import SuspoptError

SPEED = 80.0 / 3.6
ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
               lateral_position=0.35)
DATA = ("--model", "full-car", "--roll-inertia", "550", "--front-track", "1.55",
        "--rear-track", "1.45")


@pytest.fixture(scope="module")
def full(car):
    return car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45, seat=SEAT)


def one_line_error(capsys, argv, *names, out_file=None):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 2 and out == "", (rc, out, err)
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    for name in names:
        assert name in err, (name, err)
    if out_file is not None:
        assert not out_file.exists()
    return err


# ------------------------------------------------------------------ the API
@pytest.mark.parametrize("kwargs, field", [
    ({"roll_inertia": -550.0}, "roll_inertia"),
    ({"front_track": 3.2}, "front_track"),
    ({"rear_track": 0.45}, "rear_track"),
    ({"seat": so.Seat(mass=80.0, stiffness=5e4, damping=1e3, position=0.3, height=0.6,
                      lateral_position=0.9)}, "seat_lateral_position"),
    ({"seat": so.Seat(mass=80.0, stiffness=5e4, damping=1e3, position=2.5, height=0.6)},
     "seat_position"),
])
def test_full_car_refuses_bad_data_naming_the_field(car, kwargs, field):
    data = {"roll_inertia": 550.0, "front_track": 1.55, "rear_track": 1.45, **kwargs}
    with pytest.raises(SuspoptError, match=field):
        car.full_car(**data)


def test_tracks_at_their_limits_are_allowed(car):
    for t in (0.5, 3.0):
        fc = car.full_car(roll_inertia=550.0, front_track=t, rear_track=t)
        assert float(fc.track_separation()) == t


@pytest.mark.parametrize("bad", [-0.01, 1.01])
def test_coherence_outside_the_unit_interval_is_refused(bad):
    with pytest.raises(SuspoptError, match="coherence"):
        so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=bad)
    with pytest.raises(SuspoptError, match="coherence"):
        so.TabulatedRoad(np.geomspace(0.01, 10.0, 5), np.ones(5) * 1e-6, coherence=bad)


def test_seat_accel_y_of_a_car_without_a_seat_is_refused(car):
    bare = car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45)
    for call in (lambda: so.rms(bare, ROAD, SPEED, "seat_accel_y", weighting="Wd"),
                 lambda: so.sweep(bare, road=ROAD, speed=SPEED, output=("seat_accel_y",),
                                  front_damping=[2e3, 3e3], progress=False),
                 lambda: so.optimal_damping(bare, ROAD, SPEED, field="front_damping",
                                            objective="seat_accel_y")):
        with pytest.raises(SuspoptError, match="seat_accel_y.*seat"):
            call()


# ------------------------------------------------------------------ the command line
@pytest.mark.parametrize("option, value, name", [
    ("--roll-inertia", "-550", "roll_inertia"),
    ("--front-track", "3.5", "front_track"),
    ("--rear-track", "0.4", "rear_track"),
])
def test_cli_refuses_bad_full_car_data_in_one_line(capsys, tmp_path, option, value, name):
    argv = list(DATA)
    argv[argv.index(option) + 1] = value
    one_line_error(capsys, ["modes", *argv], name)
    out = tmp_path / "s.csv"
    one_line_error(capsys, ["sweep", *argv, "--front-damping", "2000,3000", "--out",
                            str(out)], name, out_file=out)


def _vehicle_file(tmp_path, car, old, new):
    """A full car's vehicle file with a seat, its text ``old`` replaced by ``new``."""
    data = car.to_dict()
    data["vehicle"].update(roll_inertia=550.0, front_track=1.55, rear_track=1.45)
    data["vehicle"]["seat"] = {"mass": 80.0, "stiffness": 5e4, "damping": 1e3,
                               "position": 0.3, "height": 0.6, "lateral_position": 0.35}
    text = so.Vehicle.from_dict(data).to_toml()
    assert text.count(old) == 1
    path = tmp_path / "car.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


@pytest.mark.parametrize("old, new, name", [
    ("lateral_position = 0.35", "lateral_position = 1.0", "seat_lateral_position = 1.0"),
    ("\nposition = 0.3", "\nposition = -2.5", "seat.position = -2.5"),
])
def test_cli_refuses_a_seat_outside_the_footprint(capsys, tmp_path, car, old, new, name):
    path = _vehicle_file(tmp_path, car, old, new)
    one_line_error(capsys, ["modes", "--vehicle", str(path)], name, "footprint"
                   if "lateral" in name else "between the axles")


def test_cli_refuses_a_coherence_outside_the_unit_interval(capsys, tmp_path):
    route = tmp_path / "route.toml"
    route.write_text('[route]\ndriving_hours = 8.0\n\n[[route.segment]]\nname = "rough"\n'
                     'length_km = 28.0\nspeed_limit_kmh = 110.0\n'
                     'road = { severity = 10e-6, waviness = 2.5, coherence = 1.5 }\n',
                     encoding="utf-8")
    out = tmp_path / "s.csv"
    one_line_error(capsys, ["sweep", *DATA, "--route", str(route), "--front-damping",
                            "2000,3000", "--out", str(out)], "coherence", out_file=out)


def test_cli_refuses_seat_accel_y_without_a_seat(capsys, tmp_path):
    out = tmp_path / "s.csv"
    one_line_error(capsys, ["sweep", *DATA, "--front-damping", "2000,3000", "--output",
                            "seat_accel_y", "--out", str(out)], "seat_accel_y", out_file=out)


# ------------------------------------------------------------------ geometry in batches
GEOMETRY = {"cog_to_front_axle": (1.0, 1.2), "cog_to_rear_axle": (1.5, 1.7),
            "front_track": (1.45, 1.65), "rear_track": (1.4, 1.6)}


@pytest.mark.parametrize("field", list(GEOMETRY))
def test_geometry_is_refused_as_an_optimiser_field(full, field):
    lo, hi = GEOMETRY[field]
    with pytest.raises(SuspoptError, match=f"^{field} is the FullCar's geometry"):
        so.optimal_damping(full, ROAD, SPEED, field=field, bounds=(lo, hi),
                           objective="seat_accel_y", weighting="Wd")
    with pytest.raises(SuspoptError, match=f"^{field} is the FullCar's geometry"):
        so.pareto_front(full, ROAD, SPEED, objectives=("seat_accel_z", "front_left_tyre_force"),
                        bounds={"front_damping": (1e3, 6e3), field: (lo, hi)}, n_points=3)


def test_a_one_value_geometry_axis_is_that_car(full):
    """A geometry axis with one value is a car built at it (the sweep's base design)."""
    df = so.sweep(full, road=ROAD, speed=SPEED, output=("roll_accel", "seat_accel_y"),
                  front_track=[1.65], front_damping=[2e3, 4e3], progress=False)
    for row in df.itertuples():
        want = so.rms(full.replace(front_track=1.65, front_damping=row.front_damping), ROAD,
                      SPEED, ("roll_accel", "seat_accel_y"))
        assert row.roll_accel_rms == pytest.approx(float(want["roll_accel"]), rel=1e-9)
        assert row.seat_accel_y_rms == pytest.approx(float(want["seat_accel_y"]), rel=1e-9)


def test_a_batch_of_tracks_in_so_rms_follows_the_separation(car, full):
    """so.rms of a batch of track widths (built by the constructor) takes each design's
    coherence: each value equals the rms of a FullCar built at that width."""
    tracks = np.array([1.3, 1.55, 1.9])
    got = np.asarray(so.rms(full.replace(front_track=tracks), ROAD, SPEED, "seat_accel_y"))
    for t, g in zip(tracks, got, strict=True):
        one = car.full_car(roll_inertia=550.0, front_track=float(t), rear_track=1.45,
                           seat=SEAT)
        assert g == pytest.approx(float(so.rms(one, ROAD, SPEED, "seat_accel_y")), rel=1e-9)
    assert got[0] != pytest.approx(got[2], rel=1e-3)       # the width matters


def test_a_sweep_over_the_geometry_is_the_cars_built_at_it(full):
    """A geometry axis (formerly refused) gives each row the car built at its value."""
    grid = so.FrequencyGrid.default(0.1, 50.0)
    df = so.sweep(full, road=ROAD, speed=SPEED, output=("seat_accel_y",), grid=grid,
                  rear_track=[1.4, 1.6], progress=False)
    for row in df.itertuples():
        want = so.rms(full.replace(rear_track=row.rear_track), ROAD, np.array([SPEED]),
                      ("seat_accel_y",), grid=grid)["seat_accel_y"]   # the sweep's shapes
        assert row.seat_accel_y_rms == pytest.approx(float(want[0]), rel=1e-12)
    assert df.seat_accel_y_rms[0] != pytest.approx(df.seat_accel_y_rms[1], rel=1e-3)


def test_cli_refuses_geometry_boxes_in_one_line(capsys, tmp_path):
    one_line_error(capsys, ["pareto", *DATA, "--bounds", "front_damping=1000:6000",
                            "--bounds", "front_track=1.4:1.6", "--n-points", "3"],
                   "front_track is the FullCar's geometry")
