"""Vehicle and route files: round trips, ISO 8608 roads, and the CLI reading them."""

import json
import subprocess
import sys

import numpy as np
import pytest

import suspopt as so
from suspopt.errors import SuspoptError


def _same_route(a: so.Route, b: so.Route):
    assert a.driving_hours == b.driving_hours
    assert a.names == b.names
    for s, t in zip(a.segments, b.segments, strict=True):
        assert s.length == pytest.approx(t.length, rel=1e-15)
        assert s.speed_limit == pytest.approx(t.speed_limit, rel=1e-15)
        assert float(s.road.severity) == pytest.approx(float(t.road.severity), rel=1e-15)
        assert float(s.road.waviness) == pytest.approx(float(t.road.waviness), rel=1e-15)


def test_vehicle_file_round_trip(tmp_path):
    car = so.reference_car().replace(
        total_sprung_mass=1234.5, tyre_damping=150.0,
        front=so.Axle(spring_stiffness=41234.5, damping=3210.0),
        rear=so.Axle(spring_stiffness=28000.25, damping=0.0))
    p = tmp_path / "car.toml"
    p.write_text(car.to_toml())
    back = so.Vehicle.from_toml(p)
    assert back == car
    assert back.to_toml() == car.to_toml()
    assert so.Vehicle.from_toml(p).corner("rear") == car.corner("rear")


def test_packaged_reference_files_round_trip(tmp_path):
    car, route = so.reference_car(), so.reference_route()
    (tmp_path / "car.toml").write_text(car.to_toml())
    (tmp_path / "route.toml").write_text(route.to_toml())
    assert so.Vehicle.from_toml(tmp_path / "car.toml") == car
    _same_route(so.Route.from_toml(tmp_path / "route.toml"), route)


ROUTE = """\
[route]
driving_hours = 7.5

[[route.segment]]
name = "motorway"
length_km = 90.0
speed_limit_kmh = 120.0
road = { iso8608 = "A" }

[[route.segment]]
name = "country"
length_km = 35.5
speed_limit_kmh = 80.0
road = { iso8608 = "C" }

[[route.segment]]
name = "track"
length_km = 4.0
speed_limit_kmh = 30.0
road = { severity = 2e-4, waviness = 2.0 }
"""


def test_route_file_with_iso8608_roads_and_round_trip(tmp_path):
    p = tmp_path / "route.toml"
    p.write_text(ROUTE)
    route = so.Route.from_toml(p)
    assert route.names == ("motorway", "country", "track")
    assert route.driving_hours == 7.5
    assert route.segment("country").length == pytest.approx(35500.0)
    assert route.segment("motorway").speed_limit == pytest.approx(120 / 3.6, rel=1e-15)
    for name, cls in (("motorway", "A"), ("country", "C")):
        road, iso = route.segment(name).road, so.iso8608_road(cls)
        assert float(road.severity) == float(iso.severity)
        assert float(road.waviness) == float(iso.waviness) == 2.0
    # class C is 16 times class A (ISO 8608: a factor 4 per class in G_d(n0))
    assert float(route.segment("country").road.severity) == pytest.approx(
        16 * float(route.segment("motorway").road.severity), rel=1e-12)
    q = tmp_path / "again.toml"
    q.write_text(route.to_toml())
    _same_route(so.Route.from_toml(q), route)


@pytest.mark.parametrize("edit,needle", [
    (('iso8608 = "C"', 'iso8608 = "Z"'), "iso8608"),
    (('iso8608 = "C"', 'iso8608 = "C", waviness = 2.0'), "segment[1].road"),
    (("length_km = 4.0", "length_km = -4.0"), "length_km"),
    (("speed_limit_kmh = 30.0", "speed_limit_kmh = 0"), "speed_limit_kmh"),
    (("driving_hours = 7.5", "driving_hours = 25.0"), "driving_hours"),
    (('name = "track"', 'name = "country"'), "country"),
    (("length_km = 4.0", "lenght_km = 4.0"), "lenght_km"),
    (("[[route.segment]]\nname = \"track\"", "[[route.segment]]\nname = \"track\"\nx = 1"),
     "'x'"),
    (("driving_hours = 7.5", "driving_hours = 7.5\nhours = 7.5"), "hours"),
])
def test_bad_route_files_name_the_field(tmp_path, edit, needle):
    p = tmp_path / "route.toml"
    p.write_text(ROUTE.replace(*edit, 1))
    with pytest.raises(SuspoptError) as err:
        so.Route.from_toml(p)
    msg = str(err.value)
    assert needle in msg and "\n" not in msg, msg
    assert str(p) in msg  # which file


def test_malformed_toml_names_its_line(tmp_path):
    p = tmp_path / "route.toml"
    text = ROUTE.replace("length_km = 35.5", "length_km = 35.5.5")
    line = text.splitlines().index("length_km = 35.5.5") + 1
    p.write_text(text)
    with pytest.raises(SuspoptError, match=rf"line {line}\b"):
        so.Route.from_toml(p)
    p.write_text(so.reference_car().to_toml().replace("wheelbase = ", "wheelbase == "))
    with pytest.raises(SuspoptError, match=r"malformed TOML.*line 4"):
        so.Vehicle.from_toml(p)


def test_cli_reads_both_files(tmp_path):
    """``--vehicle`` and ``--route`` through a real process: the plan is that car's on that
    route."""
    car = so.reference_car().replace(front=so.Axle(spring_stiffness=25000.0, damping=2500.0))
    (tmp_path / "car.toml").write_text(car.to_toml())
    (tmp_path / "route.toml").write_text(ROUTE)
    r = subprocess.run([sys.executable, "-m", "suspopt.cli", "trips", "--vehicle",
                        str(tmp_path / "car.toml"), "--route", str(tmp_path / "route.toml"),
                        "--speeds-kmh", "120,70,25", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    plan = so.evaluate_speeds(car.corner("front"), so.Route.from_toml(tmp_path / "route.toml"),
                              [120, 70, 25])
    text = json.dumps(doc)
    for name in ("motorway", "country", "track"):
        assert name in text
    assert repr(plan.exposure)[:12] in text
    assert repr(plan.trips_per_day)[:12] in text


def test_route_with_a_measured_road_round_trips_and_plans(tmp_path, front):
    measured = so.TabulatedRoad.sample(so.PowerLawRoad(1e-5, 2.5), np.geomspace(0.01, 10, 7))
    route = so.Route((so.Segment("smooth", 50e3, so.PowerLawRoad(1e-6, 3.0), 110 / 3.6),
                      so.Segment("measured", 20e3, measured, 80 / 3.6)), driving_hours=8.0)
    p = tmp_path / "route.toml"
    p.write_text(route.to_toml())
    back = so.Route.from_toml(p)
    road = back.segment("measured").road
    assert isinstance(road, so.TabulatedRoad) and road.name == "measured"
    np.testing.assert_array_equal(road.spatial_frequency, measured.spatial_frequency)
    np.testing.assert_array_equal(road.psd_values, measured.psd_values)
    speeds = {"smooth": 100.0, "measured": 60.0}
    assert so.evaluate_speeds(front, back, speeds).exposure == pytest.approx(
        so.evaluate_speeds(front, route, speeds).exposure, rel=1e-14)
    bad = p.read_text().replace("psd_values = [", "psd_values = [-1.0, ", 1)
    p.write_text(bad)
    with pytest.raises(so.SuspoptError, match=r"segment\[1\]\.road"):
        so.Route.from_toml(p)
