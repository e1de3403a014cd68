"""Physical ranges of the model's inputs and the vehicle file's messages (issue 12, items 15
and 21; issue 9, defect 9)."""

import contextlib
import io
import itertools
import math
from importlib import resources

import numpy as np
import pytest

import suspopt as so
from suspopt.models.vehicle import QUARTER_CAR_RANGES, VEHICLE_RANGES


def cli(*args):
    """The CLI in-process: (exit code, stdout, stderr)."""
    from suspopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def one_line_error(code, err, *words):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
    for w in words:
        assert w in lines[0], (w, lines[0])


# ---- item 15: values that make the model's numbers meaningless are errors naming the field

@pytest.mark.parametrize("field", list(QUARTER_CAR_RANGES))
@pytest.mark.parametrize("value", [1e30, 1e150, 1e300])
def test_quarter_car_refuses_huge_values(front, field, value):
    with pytest.raises(so.SuspoptError, match=f"{field} = .*physical range"):
        front.replace(**{field: value})


@pytest.mark.parametrize("field", [f for f, (lo, _) in QUARTER_CAR_RANGES.items() if lo > 0])
def test_quarter_car_refuses_tiny_values(front, field):
    with pytest.raises(so.SuspoptError, match=f"{field} = 1e-30 is outside"):
        front.replace(**{field: 1e-30})


def test_quarter_car_range_in_a_batch_names_the_array(front):
    with pytest.raises(so.SuspoptError, match=r"damping = array of shape \(2,\).*max 1e\+30"):
        front.replace(damping=np.array([1000.0, 1e30]))


def test_the_box_gives_meaningful_modes():
    """At every corner of QUARTER_CAR_RANGES the modes are positive and finite: the ranges
    keep the model inside what float64 resolves (at 1e+-30 they came out NaN or negative)."""
    for values in itertools.product(*QUARTER_CAR_RANGES.values()):
        qc = so.QuarterCar(*values)
        md = so.modes(qc)
        for mode in ("bounce", "hop"):
            assert md[mode]["natural_hz"] > 0 and math.isfinite(md[mode]["natural_hz"])
            assert md[mode]["damped_hz"] >= 0 and math.isfinite(md[mode]["damped_hz"])
            assert md[mode]["damping_ratio"] > -1e-9  # 0 (undamped) to rounding
        nf = so.natural_frequencies(qc)
        assert all(v > 0 and math.isfinite(v) for v in nf.values())


def test_reference_values_inside_the_ranges(car, front):
    """Nothing the reference study, the README or the tests use is refused."""
    from suspopt.optimise.reference_study import TASK2_DAMPING, TASK2_STIFFNESS_FACTORS

    for c in TASK2_STIFFNESS_FACTORS:
        front.replace(spring_stiffness=c * 30800.0, damping=TASK2_DAMPING)
    car.corner("rear")
    front.replace(damping=60000.0)  # an overdamped test case
    for cls in "ABCDEFGH":
        so.iso8608_road(cls)
    so.PowerLawRoad(1e-3, 1.0)
    so.PowerLawRoad(np.array([1e-6, 1e-4]), np.array([3.0, 2.0]))


@pytest.mark.parametrize("severity, waviness, field", [
    (1e300, 2.0, "road severity"), (1e30, 2.5, "road severity"), (1e-30, 2.0, "road severity"),
    (1e-5, 30.0, "road waviness"), (1e-5, 1e300, "road waviness"),
])
def test_road_ranges(severity, waviness, field):
    with pytest.raises(so.SuspoptError, match=f"{field} = .*physical range"):
        so.PowerLawRoad(severity, waviness)


def test_damping_with_severity_1e300_is_an_error_not_an_inf_table():
    code, out, err = cli("damping", "--severity", "1e300")
    one_line_error(code, err, "severity")
    assert out == ""


@pytest.mark.parametrize("value", ["1e30", "1e-30", "1e150"])
def test_modes_refuses_a_meaningless_vehicle(car, tmp_path, value):
    p = tmp_path / "car.toml"
    p.write_text(car.to_toml().replace("tyre_stiffness = 230000.0", f"tyre_stiffness = {value}"))
    code, out, err = cli("modes", "--vehicle", p)
    one_line_error(code, err, str(p), "vehicle.tyre_stiffness", "physical range")
    assert "nan" not in out


@pytest.mark.parametrize("field", ["total_sprung_mass", "wheelbase", "tyre_damping"])
def test_vehicle_ranges(car, field):
    lo, hi = VEHICLE_RANGES[field]
    with pytest.raises(so.SuspoptError, match=f"{field} = .*physical range"):
        car.replace(**{field: hi * 10})


def test_corner_out_of_range_names_the_axle(car):
    # centre of gravity 1 mm behind the front axle: the rear corner would carry 0.3 kg;
    # such a vehicle is refused when it is built (a file: naming the file), not later
    with pytest.raises(so.SuspoptError, match="cog_to_front_axle = 0.001 m .* rear corner's "
                                              "sprung_mass"):
        car.replace(cog_to_front_axle=0.001)


# ---- item 21: the vehicle file's messages

def test_toml_value_error_names_the_file(car, tmp_path):
    p = tmp_path / "mycar.toml"
    p.write_text(car.to_toml().replace("wheelbase = 2.675", 'wheelbase = "long"'))
    with pytest.raises(so.SuspoptError, match=r"^.*mycar\.toml: vehicle\.wheelbase = 'long'"):
        so.Vehicle.from_toml(p)
    p.write_text(car.to_toml().replace("damping = 4500.0", "damping = 1e30"))
    with pytest.raises(so.SuspoptError, match=r"mycar\.toml: vehicle\.front\.damping"):
        so.Vehicle.from_toml(p)
    p.write_text(car.to_toml().replace("damping = 4500.0", "damping = [" + "1.0, " * 50000
                                       + "1.0]"))
    with pytest.raises(so.SuspoptError) as info:
        so.Vehicle.from_toml(p)
    assert str(p) in str(info.value) and len(str(info.value)) < 400  # no 50k-element echo


def test_utf8_bom_is_accepted(car, tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + car.to_toml().encode())
    assert so.Vehicle.from_toml(p) == car


def test_route_file_as_vehicle_says_so(tmp_path):
    p = tmp_path / "route.toml"
    p.write_text(resources.files("suspopt.data").joinpath("reference_route.toml").read_text())
    with pytest.raises(so.SuspoptError, match=r"route\.toml: this looks like a route file"):
        so.Vehicle.from_toml(p)
    code, _, err = cli("modes", "--vehicle", p)
    one_line_error(code, err, "looks like a route file")


def test_toml_reader_names_file_and_line(tmp_path):
    from suspopt.io.toml import read_toml

    p = tmp_path / "bad.toml"
    p.write_text("[vehicle]\nwheelbase = 2\nwheelbase = = 3\n")
    with pytest.raises(so.SuspoptError, match=r"bad\.toml: malformed TOML.*line 3"):
        read_toml(p)
    p.write_bytes(b"[vehicle]\nname = '\xff'\n")
    with pytest.raises(so.SuspoptError, match=r"bad\.toml.*not UTF-8.*line 2"):
        read_toml(p)
    with pytest.raises(so.SuspoptError, match="empty"):
        read_toml("")


# ---- issue 9, defect 9: the packaged data cites the report, not a file outside the package

@pytest.mark.parametrize("name", ["reference_car.toml", "reference_route.toml"])
def test_packaged_data_cites_the_report(name):
    text = resources.files("suspopt.data").joinpath(name).read_text()
    assert "shared/" not in text and ".md" not in text
    assert "Design Task 3" in text
