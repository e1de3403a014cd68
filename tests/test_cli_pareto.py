"""``suspopt damping`` and ``suspopt pareto`` (in process, fd-level capture: conftest.run_cli)."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import run_cli


def run(*args):
    return run_cli(*args)


TABLE2 = [[1200, 2400, 1800], [1700, 2600, 2150], [2100, 2700, 2400], [2500, 3000, 2750],
          [3000, 3200, 3100], [3800, 3800, 3800]]


def test_damping_report_grid_reproduces_table2():
    r = run("damping", "--method", "report", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    got = [[row["comfort_damping"], row["grip_damping"], row["mean_damping"]]
           for row in data["rows"]]
    assert got == TABLE2
    assert [row["spring_stiffness"] for row in data["rows"]] == \
        [15400.0, 23100.0, 30800.0, 38500.0, 46200.0, 61600.0]
    assert "Riemann" in data["quadrature"]


def test_damping_continuous_default_and_text(capsys):
    from suspopt.cli import main

    r = run("damping", "--json", "--spring-stiffness", "15400,30800")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["grid"] == "continuous"
    rows = data["rows"]
    assert len(rows) == 2
    assert set(rows[0]) >= {"spring_stiffness", "comfort_damping", "grip_damping",
                            "mean_damping", "sprung_accel_rms_at_comfort",
                            "tyre_force_rms_at_grip", "comfort_at_bound", "grip_at_bound"}
    # continuous optima refine the report's 100 Ns/m grid values
    assert abs(rows[0]["comfort_damping"] - 1200) < 100
    assert rows[0]["comfort_damping"] % 100 != 0
    assert main(["damping", "--axle", "rear"]) == 0
    text = capsys.readouterr().out
    assert "Ns/m" in text
    assert "optimum on a damping bound" in text  # the rear comfort optimum is < 1000


def test_pareto_json_and_csv_out(tmp_path):
    out = tmp_path / "front.csv"
    r = run("pareto", "--json", "--n-points", "9", "--out", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert {"points", "knee", "report_mean_optimal", "bounds", "objectives",
            "model_evaluations", "success"} <= set(data)
    assert len(data["points"]) == 9 and data["success"]
    assert data["bounds"]["spring_stiffness"] == [15400.0, 61600.0]
    df = pd.read_csv(out, skiprows=1)
    assert len(df) == 9 and {"spring_stiffness", "damping", "sprung_accel_rms",
                             "tyre_force_rms", "travel_rms"} <= set(df.columns)
    np.testing.assert_allclose(df["damping"], [p["damping"] for p in data["points"]])
    rep = data["report_mean_optimal"]
    assert [p["damping"] for p in rep] == [row[2] for row in TABLE2]
    assert [p["dominated"] for p in rep] == [False] + [True] * 5
    assert [p.name for p in tmp_path.iterdir()] == ["front.csv"]


def test_pareto_parquet_with_constraint(tmp_path):
    out = tmp_path / "front.parquet"
    r = run("pareto", "--n-points", "5", "--constraint", "travel_rms=0.013", "--bounds",
            "spring_stiffness=15400:61600", "--bounds", "damping=1000:9000", "--out", str(out))
    assert r.returncode == 0, r.stderr
    df = pd.read_parquet(out)
    assert len(df) == 5 and df["travel_rms"].max() <= 0.013 * (1 + 1e-8)
    assert "knee" in r.stdout


def test_pareto_infeasible_exit_3(tmp_path):
    out = tmp_path / "f.csv"
    r = run("pareto", "--constraint", "travel_rms=0.001", "--out", str(out))
    assert r.returncode == 3
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "lowest travel_rms reachable" in lines[0]
    assert list(tmp_path.iterdir()) == []


BAD = [
    ["pareto", "--bounds", "stiffness=1:2"],
    ["pareto", "--bounds", "damping=9000:1000"],
    ["pareto", "--out", "front.txt"],
    ["pareto", "--objectives", "sprung_accel,grip"],
    ["pareto", "--constraint", "travel_rms=abc"],
    ["damping", "--spring-stiffness", "0"],
    ["damping", "--damping-range", "9000:1000"],
    ["damping", "--speed-kmh", "-5"],
    ["damping", "--weighting", "Wz"],
]


@pytest.mark.parametrize("args", BAD)
def test_bad_input_in_process(args, capsys):
    from suspopt.cli import main

    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("suspopt: error:")


@pytest.mark.parametrize("args", [BAD[0], BAD[2], BAD[5]])
def test_bad_input_one_line_exit_2(args):
    r = run(*args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:")
    assert "Traceback" not in r.stderr
