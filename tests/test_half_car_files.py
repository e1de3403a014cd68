"""Half-car data in vehicle files (issue 10): an optional ``pitch_inertia`` and a
``[vehicle.seat]`` table, carried on the Vehicle and used by ``Vehicle.half_car()``."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car import HalfCar, Seat, half_car
from suspopt.models.vehicle import DYNAMIC_INDEX_RANGE, HALF_CAR_DATA_RANGES

SEAT = Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)


def write(tmp_path, text, name="car.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_with_pitch_inertia_and_seat(tmp_path):
    car = so.reference_car().replace(pitch_inertia=1800.0, seat=SEAT)
    text = car.to_toml()
    assert "pitch_inertia = 1800.0" in text and "[vehicle.seat]" in text
    back = so.Vehicle.from_toml(write(tmp_path, text))
    assert back == car and back.to_toml() == text
    assert back.pitch_inertia == 1800.0 and back.seat == SEAT
    hc = back.half_car()
    assert isinstance(hc, HalfCar) and hc.seat_kind == "compliant"
    assert float(hc.pitch_inertia) == 1800.0 and float(hc.seat_position) == 0.3
    assert float(hc.seat_stiffness) == SEAT.stiffness


def test_rigid_seat_round_trip_leaves_stiffness_out(tmp_path):
    car = so.reference_car().replace(seat=Seat(mass=70.0, position=-0.2))
    text = car.to_toml()
    assert "stiffness" not in text.split("[vehicle.seat]")[1]
    back = so.Vehicle.from_toml(write(tmp_path, text))
    assert back == car and back.seat.rigid and back.half_car().seat_kind == "rigid"


def test_minimal_seat_table_defaults(tmp_path):
    text = so.reference_car().to_toml() + "\n[vehicle.seat]\nmass = 75\n"
    car = so.Vehicle.from_toml(write(tmp_path, text))
    assert car.seat == Seat(mass=75.0) and car.pitch_inertia is None


def test_reference_car_has_no_half_car_data():
    car = so.reference_car()
    assert car.pitch_inertia is None and car.seat is None and not car.has_half_car_data
    text = car.to_toml()
    assert "pitch_inertia" not in text and "seat" not in text
    assert set(car.to_dict()["vehicle"]) == {"total_sprung_mass", "total_unsprung_mass",
                                             "wheelbase", "cog_to_front_axle", "tyre_stiffness",
                                             "tyre_damping", "front", "rear"}
    # the quarter-car corners do not depend on the half-car data
    with_data = car.replace(pitch_inertia=2500.0, seat=SEAT)
    for axle in ("front", "rear"):
        assert with_data.corner(axle) == car.corner(axle)
    # dynamic index 1 by default: the method and the function agree
    a, b = car.cog_to_front_axle, car.cog_to_rear_axle
    assert float(car.half_car().pitch_inertia) == pytest.approx(car.total_sprung_mass * a * b)
    assert car.half_car().as_dict().keys() == half_car(car).as_dict().keys()
    for k, v in half_car(car).as_dict().items():
        assert np.array_equal(v, car.half_car().as_dict()[k]), k


def test_method_arguments_override_the_vehicle_data():
    car = so.reference_car().replace(pitch_inertia=1800.0, seat=SEAT)
    other = Seat(mass=60.0)
    hc = car.half_car(pitch_inertia=2000.0, seat=other)
    assert float(hc.pitch_inertia) == 2000.0 and hc.seat_kind == "rigid"
    assert car.replace(seat=None).half_car().seat_kind == "none"


@pytest.mark.parametrize("edit, words", [
    (("pitch_inertia = 1800.0", "pitch_inertia = -5.0"), ["vehicle.pitch_inertia", "> 0"]),
    (("pitch_inertia = 1800.0", "pitch_inertia = 1e12"), ["vehicle.pitch_inertia", "range"]),
    (("pitch_inertia = 1800.0", 'pitch_inertia = "big"'), ["vehicle.pitch_inertia", "number"]),
    (("pitch_inertia = 1800.0", "pitch_inertia = nan"), ["vehicle.pitch_inertia", "finite"]),
    (("height = 0.6", "heigth = 0.6"), ["vehicle.seat.'heigth'", "allowed keys"]),
    (("position = 0.3", "position = 2.5"), ["vehicle.seat.position", "between the axles"]),
    (("position = 0.3", "position = -1.7"), ["vehicle.seat.position", "between the axles"]),
    (("mass = 80.0", "mass = 0.0"), ["vehicle.seat.mass", "> 0"]),
    (("mass = 80.0", "mass = 1e6"), ["vehicle.seat.mass", "range"]),
    (("mass = 80.0\n", ""), ["missing key vehicle.seat.mass"]),
    (("damping = 1000.0", "damping = -1.0"), ["vehicle.seat.damping", ">= 0"]),
    (("height = 0.6", "height = inf"), ["vehicle.seat.height", "finite"]),
    (("height = 0.6", "height = true"), ["vehicle.seat.height", "number"]),
])
def test_bad_half_car_data_names_the_key_and_file(tmp_path, edit, words):
    text = so.reference_car().replace(pitch_inertia=1800.0, seat=SEAT).to_toml()
    old, new = edit
    assert old in text, old
    path = write(tmp_path, text.replace(old, new, 1), "bad_car.toml")
    with pytest.raises(SuspoptError) as info:
        so.Vehicle.from_toml(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    for w in words:
        assert w in msg, (w, msg)
    assert "\n" not in msg and "np.float64" not in msg


def test_seat_not_a_table(tmp_path):
    text = so.reference_car().to_toml().replace("tyre_damping = 0.0",
                                                "tyre_damping = 0.0\nseat = 3")
    with pytest.raises(SuspoptError, match=r"car.toml: vehicle.seat must be a table"):
        so.Vehicle.from_toml(write(tmp_path, text))


def test_rigid_seat_with_damping_is_refused(tmp_path):
    text = so.reference_car().to_toml() + "\n[vehicle.seat]\nmass = 75.0\ndamping = 300.0\n"
    with pytest.raises(SuspoptError, match=r"car.toml: vehicle.seat.damping .* needs "
                                           r"seat.stiffness"):
        so.Vehicle.from_toml(write(tmp_path, text))


def test_direct_construction_is_checked():
    car = so.reference_car()
    with pytest.raises(SuspoptError, match="pitch_inertia = -1.0"):
        car.replace(pitch_inertia=-1.0)
    with pytest.raises(SuspoptError, match="seat must be a Seat"):
        car.replace(seat={"mass": 80.0})
    with pytest.raises(SuspoptError, match="seat.position = 1.5 m is not between the axles"):
        car.replace(seat=Seat(mass=80.0, position=1.5))


def test_ranges_agree_with_the_half_car():
    """Every vehicle the file accepts at the edges of HALF_CAR_DATA_RANGES and of the dynamic
    index (issue 16, section 5.4) builds a HalfCar."""
    car = so.reference_car()
    a, b = car.cog_to_front_axle, car.cog_to_rear_axle
    for index in DYNAMIC_INDEX_RANGE:
        car.replace(pitch_inertia=index * car.total_sprung_mass * a * b).half_car()
    for key in ("mass", "stiffness", "damping", "height"):
        for edge in HALF_CAR_DATA_RANGES[f"seat.{key}"]:
            fields = {"mass": 80.0, "stiffness": 5e4, "damping": 500.0, "position": a,
                      "height": 0.5} | {key: edge}
            car.replace(seat=Seat(**fields)).half_car()
            car.replace(seat=Seat(**fields | {"position": -b})).half_car()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(["mass", "stiffness", "damping", "position", "height",
                                        "bogus"]),
                       st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                                 st.text(max_size=3), st.booleans(),
                                 st.integers(-10**30, 10**30)), max_size=5),
       st.one_of(st.none(), st.floats(allow_nan=True), st.text(max_size=3)))
def test_fuzz_seat_tables(tmp_path_factory, table, inertia):
    """Any seat table and pitch inertia: a Vehicle whose half car builds, or one error line."""
    import json

    lines = [f"{k} = {json.dumps(v) if isinstance(v, str) else _toml(v)}" for k, v in
             table.items()]
    extra = "" if inertia is None else (f"pitch_inertia = {json.dumps(inertia)}"
                                        if isinstance(inertia, str) else
                                        f"pitch_inertia = {_toml(inertia)}")
    text = so.reference_car().to_toml().replace("tyre_damping = 0.0",
                                                "tyre_damping = 0.0\n" + extra)
    text += "\n[vehicle.seat]\n" + "\n".join(lines) + "\n"
    path = write(tmp_path_factory.mktemp("fuzz"), text)
    try:
        car = so.Vehicle.from_toml(path)
    except SuspoptError as exc:
        msg = str(exc)
        assert msg.startswith(f"{path}: ") and "\n" not in msg and "np." not in msg
        return
    car.half_car()  # accepted data always make a valid half car


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    return str(v)
