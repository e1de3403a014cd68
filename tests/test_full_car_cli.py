"""The full car on the command line (issue 18): ``--model full-car`` or a vehicle file with
roll_inertia / track widths for modes, trips, sweep, pareto, codesign and damping
(tests/test_full_car_optimise.py); the reference car states neither, so the CLI asks for
them (one line naming the keys, exit 2); the other commands refuse it."""

import json

import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.cli.app import FULL_CAR_COMMANDS

DATA = ("--roll-inertia", "550", "--front-track", "1.5", "--rear-track", "1.5")


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_missing_full_car_data_is_one_line_naming_the_keys(capsys):
    rc, out, err = cli(capsys, "modes", "--model", "full-car", "--front-track", "1.5")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    for key in ("roll_inertia", "--roll-inertia", "rear_track", "--rear-track"):
        assert key in err
    assert "front_track [m]" not in err


def test_modes_of_the_full_car_are_named_and_equal_so_modes(capsys):
    rc, out, err = cli(capsys, "modes", "--model", "full-car", *DATA, "--json")
    assert rc == 0 and err == ""
    doc = json.loads(out)
    fc = so.reference_car().full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5)
    want = so.modes(fc)
    assert list(doc["modes"]) == list(want) and "roll" in want and "front_tramp" in want
    for k, m in want.items():
        assert doc["modes"][k]["natural_hz"] == pytest.approx(m["natural_hz"], rel=1e-12)
    assert doc["pitch_inertia_given"] is False
    rc, out, _ = cli(capsys, "modes", "--model", "full-car", *DATA)
    lines = out.splitlines()
    assert rc == 0 and lines[0].startswith("Full-car modes") and "dynamic index 1" in lines[1]
    assert [ln.split()[0] for ln in lines[3:]] == list(want)


def test_vehicle_file_with_full_car_keys_is_a_full_car(capsys, tmp_path):
    data = so.reference_car().to_dict()
    data["vehicle"].update(roll_inertia=520.0, front_track=1.52, rear_track=1.49)
    path = tmp_path / "full.toml"
    path.write_text(so.Vehicle.from_dict(data).to_toml(), encoding="utf-8")
    rc, out, err = cli(capsys, "modes", "--vehicle", str(path))
    assert rc == 0 and out.startswith("Full-car modes") and "520 kg m^2" in out
    rc, out, err = cli(capsys, "report", "--vehicle", str(path))
    assert rc == 2 and "full car" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("command", ["report"])
def test_other_commands_refuse_the_full_car(capsys, command):
    assert command not in FULL_CAR_COMMANDS
    rc, out, err = cli(capsys, command, "--model", "full-car", *DATA)
    assert rc == 2 and out == "" and "not yet available for the full car" in err


def test_sweep_of_the_full_car_equals_so_rms(capsys, tmp_path):
    import pandas as pd

    out = tmp_path / "sweep.csv"
    rc, _out, err = cli(capsys, "sweep", "--model", "full-car", *DATA, "--front-damping",
                        "2000,4000", "--speed-kmh", "60", "--output", "roll_accel", "--out",
                        str(out))
    assert rc == 0, err
    df = pd.read_csv(out, comment="#")
    route = so.reference_route()
    road = {s.name: s.road for s in route.segments}
    fc = so.reference_car().full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5)
    for row in df.itertuples():
        want = so.rms(fc.replace(front_damping=row.front_damping), road[row.road], row.speed,
                      "roll_accel")
        assert row.roll_accel_rms == pytest.approx(want, rel=1e-9)


def test_sweep_over_the_anti_roll_bars_equals_so_sweep(capsys, tmp_path):
    """--front-anti-roll-stiffness / --rear-anti-roll-stiffness are sweep axes of the full
    car: the file's rows are so.sweep's over the same axes (the CLI's default road, rough,
    isotropic, and the engine's default rule); a quarter car refuses them in one line."""
    import numpy as np
    import pandas as pd

    out = tmp_path / "arb.csv"
    rc, _out, err = cli(capsys, "sweep", "--model", "full-car", *DATA,
                        "--front-anti-roll-stiffness", "0,20000",
                        "--rear-anti-roll-stiffness", "0:10000:3", "--speed-kmh", "80",
                        "--output", "roll_accel,front_left_tyre_force", "--json",
                        "--out", str(out))
    assert rc == 0, err
    got = pd.read_csv(out, comment="#")
    fc = so.reference_car().full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5)
    road = {s.name: s.road for s in so.reference_route().segments}["rough"]
    want = so.sweep(fc, road={"rough": road}, speed=np.array([80.0]) / 3.6,
                    output=("roll_accel", "front_left_tyre_force"),
                    front_anti_roll_stiffness=np.array([0.0, 2e4]),
                    rear_anti_roll_stiffness=np.array([0.0, 5e3, 1e4]), progress=False)
    assert len(got) == 6 and len(want) == 6
    for col in ("front_anti_roll_stiffness", "rear_anti_roll_stiffness", "roll_accel_rms",
                "front_left_tyre_force_rms"):
        np.testing.assert_allclose(got[col].to_numpy(), want[col].to_numpy(), rtol=1e-12)
    assert got["roll_accel_rms"].nunique() == 6          # the bars change the roll
    rc, out2, err = cli(capsys, "sweep", "--front-anti-roll-stiffness", "0,20000", "--out",
                        str(tmp_path / "q.csv"))
    assert rc == 2 and out2 == "" and len(err.strip().splitlines()) == 1
    assert "--front-anti-roll-stiffness is a full-car axis" in err
