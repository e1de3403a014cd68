"""Cases tables that used to change the answer silently (issue 16, 5.3 and 3.6): ragged CSV
rows, ``nan`` limits, numeric-looking ids, a half-car vehicle file, flags beside
``--cases``, duplicate ``--road`` names, and a ``status`` that says what was proven."""

import csv
import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest
from conftest import ISSUE_16_HALF_CAR_TOML as HALF_CAR_TOML
from conftest import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.trips.batch import STATUSES, optimise_speeds_batch, plan_status, read_cases, solve_case

#: One smooth segment: every plan here drives it at its speed limit (solved quickly).
ONE_SEGMENT_TOML = """[route]
driving_hours = 8.0
[[route.segment]]
name = "smooth"
length_km = 20.0
speed_limit_kmh = 110.0
road = { severity = 1e-06, waviness = 3.0 }
"""


def one_line_error(r, *words):
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cases")
    (d / "hc.toml").write_text(HALF_CAR_TOML)
    (d / "one.toml").write_text(ONE_SEGMENT_TOML)
    return d


# ---- ragged rows, nan, ids

def test_a_ragged_row_is_refused_naming_its_line(tmp_path):
    """``case,exposure_limit`` / ``a,1.15,3`` solved case '1.15' under a limit of 3."""
    p = tmp_path / "cases.csv"
    p.write_text("case,exposure_limit\nok,1.0\na,1.15,3\n")
    with pytest.raises(so.SuspoptError, match=r"line 3: 3 fields where the header has 2 "
                                              r"\(case, exposure_limit\)"):
        read_cases(p)
    one_line_error(run_cli("trips", "--cases", p), "cases.csv", "line 3", "3 fields")
    p.write_text("case,exposure_limit\na\n")  # too few: refused as well, never padded
    with pytest.raises(so.SuspoptError, match="line 2: 1 field where the header has 2"):
        read_cases(p)
    p.write_text("case,case\na,b\n")
    with pytest.raises(so.SuspoptError, match="column 'case' is given twice"):
        read_cases(p)


def test_nan_is_refused_and_only_an_empty_cell_is_unset(tmp_path):
    """A ``nan`` limit meant 1.15 (the default), success true."""
    p = tmp_path / "cases.csv"
    p.write_text("case,exposure_limit,damping\nnan,nan,\ninf,,inf\nempty,,\n")
    df = optimise_speeds_batch(p, progress=False)
    rows = df.set_index("case")
    for case, col in (("nan", "exposure_limit"), ("inf", "damping")):
        assert not rows.loc[case, "success"] and rows.loc[case, "status"] == "bad input"
        assert f"{col} = '{case}' is not a finite number" in rows.loc[case, "message"]
    ref = so.optimise_speeds(so.reference_car().corner("front"), so.reference_route())
    assert rows.loc["empty", "trips_per_day"] == ref.trips_per_day


def test_unset_in_parquet_lists_and_dataframes(tmp_path):
    """Parquet null and a list's None / missing key are unset; a float NaN is refused; in
    a DataFrame NaN is pandas' missing value (unset)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = tmp_path / "cases.parquet"
    pq.write_table(pa.table({"case": ["null", "nan"],
                             "exposure_limit": pa.array([None, math.nan], pa.float64())}), p)
    assert pq.read_table(p).column("exposure_limit").null_count == 1
    table = read_cases(p)
    assert table.loc[0, "exposure_limit"] is None and math.isnan(table.loc[1,
                                                                           "exposure_limit"])
    row = solve_case(table.iloc[1].to_dict())
    assert row["status"] == "bad input" and "'nan' is not a finite number" in row["message"]
    listed = read_cases([{"case": "x"}, {"case": "y", "vdv_limit": None},
                         {"case": "z", "vdv_limit": math.nan}])
    assert list(listed["vdv_limit"][:2]) == [None, None]
    assert math.isnan(listed.loc[2, "vdv_limit"])
    frame = read_cases(pd.DataFrame({"vdv_limit": [21.0, np.nan]}))
    assert frame.loc[1, "vdv_limit"] is None and list(frame["case"]) == ["0", "1"]


def test_case_ids_are_text_and_duplicates_are_refused(tmp_path):
    """``1``, ``1.0`` and ``01`` all came back as ``"1.0"``."""
    p = tmp_path / "cases.csv"
    p.write_text("case,exposure_limit\n1,\n1.0,\n01,\n, \n")
    assert list(read_cases(p)["case"]) == ["1", "1.0", "01", "3"]  # unset: the row number
    p.write_text("case\n a \na\n")
    with pytest.raises(so.SuspoptError, match=r"case id 'a' is given twice \(data rows 1 "
                                              r"and 2\)"):
        read_cases(p)
    with pytest.raises(so.SuspoptError, match="case id '1' is given twice"):
        read_cases([{"case": "1"}, {}, {"case": 1}])  # the second defaults to '1'
    one_line_error(run_cli("trips", "--cases", p), "'a' is given twice")


# ---- the half car

def test_a_half_car_vehicle_file_is_planned_as_the_half_car(files):
    """A half-car vehicle file in a ``vehicle`` column was solved as its front corner."""
    hc_path, route_path = str(files / "hc.toml"), str(files / "one.toml")
    df = optimise_speeds_batch([
        {"case": "hc", "vehicle": hc_path, "route": route_path},
        {"case": "qc", "vehicle": hc_path, "route": route_path, "model": "quarter-car"},
        {"case": "corner", "vehicle": hc_path, "route": route_path, "corner": "rear"},
        {"case": "bad model", "model": "full-car"}], progress=False).set_index("case")
    car, route = so.Vehicle.from_toml(hc_path), so.Route.from_toml(route_path)
    assert df.loc["hc", "model"] == "half-car" and df.loc["hc", "success"]
    speeds = json.loads(df.loc["hc", "speeds_kmh"])
    at_seat = so.evaluate_speeds(car.half_car(), route, speeds)
    assert df.loc["hc", "exposure_a8"] == pytest.approx(at_seat.exposure, rel=1e-9)
    corner = so.evaluate_speeds(car.corner("front"), route, speeds)
    assert abs(corner.exposure / at_seat.exposure - 1) > 0.05  # not the corner's answer
    assert df.loc["qc", "model"] == "quarter-car"
    assert df.loc["qc", "exposure_a8"] == pytest.approx(corner.exposure, rel=1e-9)
    assert df.loc["corner", "status"] == "bad input"
    assert "corner: a quarter-car corner's column" in df.loc["corner", "message"]
    assert "model = 'full-car' is not allowed" in df.loc["bad model", "message"]


# ---- flags beside --cases: the defaults of the rows' empty fields

def test_flags_given_with_cases_are_the_defaults_of_empty_fields(tmp_path):
    """``trips --cases ... --exposure-limit 0.3`` ignored the flag (also --axle)."""
    p = tmp_path / "cases.csv"
    p.write_text("case,exposure_limit,corner\nflags,,\nown,1.15,front\n")
    r = run_cli("trips", "--cases", p, "--exposure-limit", "0.8", "--axle", "rear", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["defaults"] == {"exposure_limit": 0.8, "corner": "rear"}
    rows = {row["case"]: row for row in doc["plans"]}
    car, route = so.reference_car(), so.reference_route()
    flags = so.optimise_speeds(car.corner("rear"), route, exposure_limit=0.8)
    own = so.optimise_speeds(car.corner("front"), route, exposure_limit=1.15)
    assert rows["flags"]["trips_per_day"] == flags.trips_per_day
    assert rows["flags"]["exposure_a8"] == pytest.approx(0.8, rel=1e-6)
    assert rows["own"]["trips_per_day"] == own.trips_per_day  # the row's own value wins
    one_line_error(run_cli("trips", "--cases", p, "--vdv-limit", "-1"), "vdv_limit")
    one_line_error(run_cli("trips", "--cases", p, "--speeds-kmh", "100,100,10"),
                   "--speeds-kmh", "--cases")


def test_model_and_vehicle_flags_reach_the_rows(files, tmp_path):
    p = tmp_path / "cases.csv"
    p.write_text("case,model\nfile,\nforced,quarter-car\n")
    r = run_cli("trips", "--cases", p, "--vehicle", files / "hc.toml", "--route",
                files / "one.toml", "--json")
    assert r.returncode == 0, r.stderr
    rows = {row["case"]: row for row in json.loads(r.stdout)["plans"]}
    assert rows["file"]["model"] == "half-car" and rows["forced"]["model"] == "quarter-car"
    assert rows["file"]["success"] and rows["forced"]["success"]


# ---- duplicate --road names

def test_duplicate_road_names_are_refused(tmp_path):
    out = tmp_path / "grid.csv"
    for roads, twice in (("rough,rough", "'rough'"), ("A,a", "'a'"), ("task2,B,task2", "task2")):
        one_line_error(run_cli("sweep", "--road", roads, "--damping", "1000,2000", "--out",
                               out), "twice", twice)
    assert not out.exists()


# ---- 3.6: status words from the certificate

def test_status_says_what_was_proven(tmp_path):
    """A row was labelled ``optimal`` with ``certified_global`` False and a gap 1e-4."""
    qc, route = so.reference_car().corner("front"), so.reference_route()
    plan = so.optimise_speeds(qc, route)
    assert plan.certificate["global"] and plan_status(plan) == "global"
    weaker = dataclasses.replace(plan, certificate={**plan.certificate, "global": False,
                                                    "relative_gap": 1e-4})
    assert plan_status(weaker) == "feasible"
    over = dataclasses.replace(plan, success=False)
    assert plan_status(over) == "limits not met"
    bad = tmp_path / "bad.toml"
    bad.write_text(ONE_SEGMENT_TOML.replace(
        "road = { severity = 1e-06, waviness = 3.0 }",
        "road = { spatial_frequency = [0.01, 0.1, 1.0, 10.0], "
        "psd_values = [1e300, 1e300, 1e300, 1e300] }"))
    df = optimise_speeds_batch([{"case": "reference"}, {"case": "extreme", "route": str(bad)},
                                {"case": "impossible", "exposure_limit": 0.01,
                                 "whole_trips": True}], progress=False)
    assert set(df["status"]) <= set(STATUSES)
    assert df.loc[0, "status"] == "global" and df.loc[0, "certified_global"]
    assert not df.loc[1, "success"] and df.loc[1, "status"] != "global"  # a row, no crash
    assert df.loc[2, "status"] == "infeasible"
    assert (df["status"] == "global").eq(df["certified_global"] & df["success"]).all()


# ---- the family: any table of text cells reads back as written, or names its line

_CELL = st.one_of(st.just(""), st.sampled_from(["1", "1.0", "01", "nan", "a b", "0.5"]),
                  st.text(alphabet="abcxyz019.,;\" -", max_size=6))


@settings(max_examples=30, deadline=None)
@given(header=st.lists(st.sampled_from(["case", "vehicle", "route", "exposure_limit",
                                        "vdv_limit", "damping"]), min_size=1, max_size=4,
                       unique=True),
       data=st.data())
def test_csv_tables_read_back_cell_for_cell(tmp_path_factory, header, data):
    n = data.draw(st.integers(1, 5))
    rows = [[data.draw(_CELL) for _ in header] for _ in range(n)]
    ragged = data.draw(st.sampled_from([None, *range(n)]))
    if ragged is not None:
        rows[ragged] = rows[ragged] + data.draw(st.lists(_CELL, min_size=1, max_size=2))
    p = tmp_path_factory.mktemp("fam") / "cases.csv"
    with open(p, "w", newline="", encoding="utf-8") as fh:
        csv.writer(fh).writerows([header, *rows])
    if ragged is not None:
        with pytest.raises(so.SuspoptError, match=f"line {ragged + 2}: "):
            read_cases(p)
        return
    if len(header) == 1:  # a one-column row with a blank cell is a blank line: skipped
        rows = [r for r in rows if r[0].strip()]
        if not rows:
            with pytest.raises(so.SuspoptError, match="no rows"):
                read_cases(p)
            return
    ids = [(r[header.index("case")].strip() if "case" in header else "") or str(k)
           for k, r in enumerate(rows)]
    if len(set(ids)) < len(ids):
        with pytest.raises(so.SuspoptError, match="is given twice"):
            read_cases(p)
        return
    df = read_cases(p)
    assert list(df["case"]) == ids
    for j, name in enumerate(header):
        if name != "case":
            assert list(df[name]) == [r[j].strip() or None for r in rows]
