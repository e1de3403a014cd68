"""``suspopt sweep`` and ``suspopt pareto`` on the half car (issue 10): ``--model half-car``
or a vehicle file with half-car data switches them; half-car axes, outputs and weightings;
bad input is one line, exit 2, nothing written.  In-process through ``suspopt.cli.main``."""

import json
import re

import numpy as np
import pandas as pd
import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.models.half_car import Seat

CAR = so.reference_car()
ROAD = so.PowerLawRoad(10e-6, 2.5)  # the route's "rough" segment and the Task 2 road
V = 80 / 3.6
SEAT = Seat.from_frequency(80.0, 4.0, 0.25, position=0.3, height=0.6)


def cli(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def seated_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("car") / "seated.toml"
    path.write_text(CAR.replace(pitch_inertia=2300.0, seat=SEAT).to_toml(), encoding="utf-8")
    return path


def test_sweep_half_car_axes_rows_are_the_half_cars_rms(capsys, tmp_path):
    out = tmp_path / "hc.csv"
    rc, stdout, err = cli(capsys, "sweep", "--model", "half-car", "--front-damping",
                          "1000:3000:3", "--rear-spring-stiffness", "20000,30000", "--out", out,
                          "--json")
    assert rc == 0 and err == "", err
    doc = json.loads(stdout)
    assert doc["model"] == "half-car" and doc["axle"] is None and doc["rows"] == 6
    assert doc["axes"]["front_damping"] == {"count": 3, "min": 1000.0, "max": 3000.0}
    df = pd.read_csv(out, skiprows=1)
    outputs = ("front_body_accel", "rear_body_accel", "front_tyre_force", "rear_tyre_force",
               "front_travel", "rear_travel")
    assert list(df.columns) == ["front_damping", "rear_spring_stiffness", "road", "speed",
                                "speed_kmh", *(f"{o}_rms" for o in outputs)]
    hc = CAR.half_car().replace(front_damping=df["front_damping"].to_numpy(),
                                rear_spring_stiffness=df["rear_spring_stiffness"].to_numpy())
    expected = so.rms(hc, ROAD, V, outputs)
    for o in outputs:
        np.testing.assert_allclose(df[f"{o}_rms"], expected[o], rtol=1e-9)
    best = doc["minimum"]["front_travel_rms"]
    assert best["value"] == pytest.approx(df["front_travel_rms"].min(), rel=1e-12)


def test_sweep_of_a_seated_vehicle_file_weights_the_seat(capsys, tmp_path, seated_file):
    out = tmp_path / "seat.parquet"
    rc, stdout, err = cli(capsys, "sweep", "--vehicle", seated_file, "--seat-stiffness",
                          "30000,60000", "--output", "seat_accel_z,seat_accel_x,pitch_accel",
                          "--weighting", "seat_accel_z=Wk,seat_accel_x=Wd", "--out", out)
    assert rc == 0 and err == "", err
    assert "wrote 2 rows" in stdout
    df = pd.read_parquet(out)
    assert list(df.columns)[-5:] == ["seat_accel_z_rms", "seat_accel_x_rms", "pitch_accel_rms",
                                     "seat_accel_z_wk_rms", "seat_accel_x_wd_rms"]
    hc = so.Vehicle.from_toml(seated_file).half_car().replace(
        seat_stiffness=np.array([30000.0, 60000.0]))
    z = so.rms(hc, ROAD, V, "seat_accel_z", weighting="Wk")
    np.testing.assert_allclose(df["seat_accel_z_wk_rms"], z, rtol=1e-9)
    # --model quarter-car: the file's front corner, as before
    rc, stdout, _ = cli(capsys, "sweep", "--vehicle", seated_file, "--model", "quarter-car",
                        "--damping", "2000", "--out", tmp_path / "q.csv", "--json")
    assert rc == 0 and json.loads(stdout)["model"] == "quarter-car"


def test_pareto_half_car_json_is_the_library_front(capsys, tmp_path):
    out = tmp_path / "front.csv"
    rc, stdout, err = cli(capsys, "pareto", "--model", "half-car", "--n-points", "5", "--json",
                          "--out", out)
    assert rc == 0 and err == "", err
    doc = json.loads(stdout)
    front = so.pareto_front(CAR.half_car(), ROAD, V, n_points=5)
    assert doc["model"] == "half-car" and doc["success"] is True
    assert doc["objectives"] == ["front_body_accel", "front_tyre_force"]
    assert doc["bounds"] == {"front_spring_stiffness": [15400.0, 61600.0],
                             "front_damping": [1000.0, 9000.0]}
    assert doc["report_mean_optimal"] is None
    got = pd.DataFrame(doc["points"])
    for c in ("front_damping", "front_body_accel_rms", "front_tyre_force_rms", "rear_travel_rms"):
        np.testing.assert_allclose(got[c], front[c], rtol=1e-12)
    assert doc["units"]["front_tyre_force_rms"] == "N"
    np.testing.assert_allclose(pd.read_csv(out, skiprows=1)["front_damping"],
                               front["front_damping"], rtol=1e-12)
    rc, text, _ = cli(capsys, "pareto", "--model", "half-car", "--n-points", "5")
    assert rc == 0 and "half car, road Phi=1e-05" in text and "<- knee" in text
    assert "front_travel_rms" in text.splitlines()[2]


@pytest.mark.parametrize("argv, match", [
    (("sweep", "--model", "half-car", "--damping", "1000:3000:3"),
     "--damping is a quarter-car axis.*--front-damping / --rear-damping"),
    (("sweep", "--front-damping", "1000:3000:3"), "--front-damping is a half-car axis"),
    (("sweep", "--model", "half-car", "--output", "seat_accel_z"), "needs a seat"),
    (("sweep", "--model", "half-car", "--output", "sprung_accel"), "not known"),
    (("sweep", "--model", "half-car", "--seat-damping", "100"), "seat_damping.*seat"),
    (("sweep", "--model", "half-car", "--pitch-inertia", "-5"), "pitch_inertia"),
    (("sweep", "--model", "half-car", "--weighting", "front_tyre_force=Wk"),
     "accelerations only"),
    (("sweep", "--weighting", "sprung_accel=Wk"), "OUTPUT=NAME is for the half car"),
    (("sweep", "--model", "half-car", "--weighting", "seat_accel_z="), "--weighting"),
    (("pareto", "--model", "half-car", "--objectives", "seat_accel_z,front_tyre_force"),
     "objective.*'seat_accel_z'.*needs a seat"),
    (("pareto", "--model", "half-car", "--objectives", "sprung_accel,tyre_force"),
     "unknown objective"),
    (("pareto", "--model", "half-car", "--bounds", "damping=1000:2000"),
     "unknown field.*'damping'"),
    (("pareto", "--model", "half-car", "--bounds", "seat_damping=100:2000"), "does not have"),
    (("pareto", "--model", "half-car", "--constraint", "seat_accel_x_rms=1"), "needs a seat"),
    (("pareto", "--weighting", "sprung_accel=Wk"), "OUTPUT=NAME is for the half car"),
])
def test_hostile_half_car_input_is_one_line_exit_2(capsys, tmp_path, argv, match):
    target = tmp_path / "x.csv"
    rc, stdout, err = cli(capsys, *argv, "--out", target)
    assert rc == 2 and stdout == "" and err.count("\n") == 1, err
    assert err.startswith("suspopt: error: ") and "Traceback" not in err
    assert re.search(match, err), err
    assert not target.exists() and list(tmp_path.iterdir()) == []
