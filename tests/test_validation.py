"""Bad input raises the package's error (a ValueError) naming the field."""

import math

import numpy as np
import pytest

import suspopt as so

GOOD = dict(total_sprung_mass=1675.0, total_unsprung_mass=185.0, wheelbase=2.675,
            cog_to_front_axle=1.07, tyre_stiffness=230000.0, tyre_damping=0.0)


def vehicle_toml(tmp_path, text):
    p = tmp_path / "car.toml"
    p.write_text(text)
    return p


def test_error_is_value_error():
    assert issubclass(so.SuspoptError, ValueError)
    assert issubclass(so.InfeasibleError, so.SuspoptError)


@pytest.mark.parametrize("field,value,match", [
    ("sprung_mass", 0.0, "sprung_mass"), ("unsprung_mass", -1.0, "unsprung_mass"),
    ("spring_stiffness", math.nan, "spring_stiffness"), ("damping", -5.0, "damping"),
    ("tyre_stiffness", math.inf, "tyre_stiffness"), ("tyre_damping", -1.0, "tyre_damping"),
])
def test_quarter_car_rules(front, field, value, match):
    with pytest.raises(so.SuspoptError, match=match):
        front.replace(**{field: value})


def test_quarter_car_array_rule_and_unknown_field(front):
    with pytest.raises(so.SuspoptError, match="damping"):
        front.replace(damping=np.array([100.0, -1.0]))
    with pytest.raises(so.SuspoptError, match="dampnig"):
        front.replace(dampnig=1.0)
    with pytest.raises(so.SuspoptError, match="broadcast"):
        front.replace(damping=np.ones(3), spring_stiffness=np.ones(4) * 3e4)


@pytest.mark.parametrize("field,value", [
    ("total_sprung_mass", 0.0), ("total_unsprung_mass", -2.0), ("wheelbase", 0.0),
    ("tyre_stiffness", -1.0), ("tyre_damping", -1.0), ("cog_to_front_axle", 0.0),
])
def test_vehicle_rules(car, field, value):
    with pytest.raises(so.SuspoptError, match=field):
        car.replace(**{field: value})


def test_cog_inside_wheelbase(car):
    with pytest.raises(so.SuspoptError, match="cog_to_front_axle.*wheelbase"):
        car.replace(cog_to_front_axle=3.0)


def test_axle_rules(car):
    with pytest.raises(so.SuspoptError, match="front.spring_stiffness"):
        car.replace(front=so.Axle(spring_stiffness=-1.0, damping=1.0))
    with pytest.raises(so.SuspoptError, match="rear.damping"):
        car.replace(rear=so.Axle(spring_stiffness=1.0, damping=-1.0))


def test_toml_round_trip(car, tmp_path):
    p = vehicle_toml(tmp_path, car.to_toml())
    assert so.Vehicle.from_toml(p) == car


def test_toml_unknown_and_misspelt_keys(car, tmp_path):
    text = car.to_toml().replace("wheelbase", "wheel_base")
    with pytest.raises(so.SuspoptError, match="wheel_base"):
        so.Vehicle.from_toml(vehicle_toml(tmp_path, text))
    text = car.to_toml().replace("[vehicle.rear]\nspring_stiffness",
                                 "[vehicle.rear]\nspring_stifness")
    with pytest.raises(so.SuspoptError, match="spring_stifness"):
        so.Vehicle.from_toml(vehicle_toml(tmp_path, text))


def test_toml_bad_value_names_field(car, tmp_path):
    text = car.to_toml().replace("total_sprung_mass = 1675.0", "total_sprung_mass = -3.0")
    with pytest.raises(so.SuspoptError, match="total_sprung_mass.*-3.0.*> 0"):
        so.Vehicle.from_toml(vehicle_toml(tmp_path, text))
    text = car.to_toml().replace("damping = 4500.0", 'damping = "soft"')
    with pytest.raises(so.SuspoptError, match="front.damping"):
        so.Vehicle.from_toml(vehicle_toml(tmp_path, text))


def test_toml_malformed_and_missing(tmp_path):
    with pytest.raises(so.SuspoptError, match="line"):
        so.Vehicle.from_toml(vehicle_toml(tmp_path, "[vehicle]\nwheelbase = = 2\n"))
    with pytest.raises(so.SuspoptError, match="does not exist"):
        so.Vehicle.from_toml(tmp_path / "none.toml")


def test_other_inputs(front, task2_road):
    with pytest.raises(so.SuspoptError, match="speed"):
        so.rms(front, task2_road, -1.0)
    with pytest.raises(so.SuspoptError, match="output"):
        so.rms(front, task2_road, 10.0, "body_roll")
    with pytest.raises(so.SuspoptError, match="weighting"):
        so.rms(front, task2_road, 10.0, weighting="Wz")
    with pytest.raises(so.SuspoptError, match="severity"):
        so.PowerLawRoad(severity=0.0, waviness=2.0)
    with pytest.raises(so.SuspoptError, match="road class"):
        so.iso8608_road("Z")
    with pytest.raises(so.SuspoptError, match="axle"):
        so.reference_car().corner("middle")


def test_route_round_trip_and_rules(route, tmp_path):
    p = tmp_path / "route.toml"
    p.write_text(route.to_toml())
    again = so.Route.from_toml(p)
    assert again.names == route.names
    assert again.driving_hours == route.driving_hours
    for a, b in zip(again.segments, route.segments, strict=True):
        assert a.length == pytest.approx(b.length) and a.speed_limit == pytest.approx(
            b.speed_limit)
        assert float(a.road.severity) == float(b.road.severity)
    p.write_text(route.to_toml().replace("length_km = 28.0", "length_km = -28.0"))
    with pytest.raises(so.SuspoptError, match="length_km"):
        so.Route.from_toml(p)
    p.write_text(route.to_toml().replace("speed_limit_kmh", "speedlimit_kmh", 1))
    with pytest.raises(so.SuspoptError, match="speedlimit_kmh"):
        so.Route.from_toml(p)
    p.write_text(route.to_toml().replace("road = { severity = 1e-06, waviness = 3.0 }",
                                         'road = { iso8608 = "B" }'))
    assert so.Route.from_toml(p).segments[0].road.waviness == 2.0


def test_speed_plan_rules(front, route):
    with pytest.raises(so.SuspoptError, match="exceeds its speed limit"):
        so.evaluate_speeds(front, route, {"smooth": 120, "rough": 100, "very_rough": 10})
    with pytest.raises(so.SuspoptError, match="very_rough"):
        so.evaluate_speeds(front, route, {"smooth": 100, "rough": 100})
    with pytest.raises(so.SuspoptError, match="gravel"):
        so.evaluate_speeds(front, route, {"smooth": 1, "rough": 1, "very_rough": 1, "gravel": 3})
    with pytest.raises(so.SuspoptError, match="rough"):
        so.evaluate_speeds(front, route, {"smooth": 100, "rough": 0, "very_rough": 10})
