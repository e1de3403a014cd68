"""Plans as tables (issue 19, section 4): plan.to_frame(), trips --out, batches in long form.

Oracles: the plan's own totals (trips x trip hours = the driving day, A(8) from the
plan), the route's segment lengths, ISO 2631-1's A(8) = sqrt(sum a_w^2 T / 8 h)
recomputed from the rows, and the per-case form of the batch.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.trips.batch import cases_of

SPEEDS = {"smooth": 110.0, "rough": 90.0, "very_rough": 30.0}


@pytest.fixture(scope="module")
def route():
    return so.reference_route()


@pytest.fixture(scope="module")
def plans(route):
    car = so.reference_car()
    return {"quarter": so.evaluate_speeds(car.corner("front"), route, SPEEDS),
            "half": so.evaluate_speeds(car.half_car(), route, SPEEDS)}


@pytest.mark.parametrize("kind", ["quarter", "half"])
def test_rows_sum_to_the_plans_totals(plans, route, kind):
    plan = plans[kind]
    df = plan.to_frame()
    assert list(df["segment"]) == list(route.names)
    np.testing.assert_array_equal(df["speed_kmh"], [SPEEDS[n] for n in route.names])
    assert df["hours"].sum() == pytest.approx(plan.trips_per_day * plan.trip_hours, rel=1e-12)
    assert df["hours"].sum() == pytest.approx(route.driving_hours, rel=1e-12)
    np.testing.assert_allclose(df["length_km"], [s.length / 1000 for s in route.segments],
                               rtol=1e-12)
    assert df["trip_time_share"].sum() == pytest.approx(1.0, rel=1e-12)
    assert df["dose_share"].sum() == pytest.approx(1.0, rel=1e-12)
    # A(8) of ISO 2631-1 Annex B from the rows alone
    a8 = math.sqrt(float(np.sum(df["weighted_rms_z"] ** 2 * df["hours"])) / 8.0)
    assert math.sqrt(df["dose_z"].sum()) == pytest.approx(a8, rel=1e-12)
    assert a8 == pytest.approx(plan.exposure, rel=1e-12)
    assert df.attrs["plan"]["exposure_a8"] == plan.exposure
    for col in df.columns:
        assert col in df.attrs["units"], col
    assert df.attrs["units"]["hours"] == "h" and df.attrs["units"]["dose_z"] == "m^2/s^4"
    np.testing.assert_array_equal(df["tyre_force_ratio"],
                                  [plan.segment_tyre_force_ratio[n] for n in route.names])


def test_the_half_car_table_has_its_axes_and_axles(plans):
    df = plans["half"].to_frame()
    for col in ("weighted_rms_x", "dose_x", "front_tyre_force_ratio", "rear_travel_rms"):
        assert col in df.columns
    np.testing.assert_array_equal(df["tyre_force_ratio"], np.maximum(
        df["front_tyre_force_ratio"], df["rear_tyre_force_ratio"]))
    assert "weighted_rms_x" not in plans["quarter"].to_frame().columns


def _cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".json"])
def test_trips_out_writes_one_table_atomically(plans, capsys, tmp_path, suffix):
    out = tmp_path / f"plan{suffix}"
    code, text, err = _cli(capsys, "trips", "--speeds-kmh", "110,90,30", "--out", out, "--json")
    assert code == 0, err
    assert json.loads(text)["path"] == str(out)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # one file, no temporary left
    back = so.read_table(out)
    ref = plans["quarter"].to_frame()
    assert back.attrs["units"] == ref.attrs["units"]
    np.testing.assert_allclose(back["dose_share"], ref["dose_share"], rtol=1e-15)
    assert list(back["segment"]) == list(ref["segment"])
    code, _, err = _cli(capsys, "trips", "--speeds-kmh", "110,90,30", "--out", out)
    assert code == 0, err  # its own file: replaced


@pytest.mark.parametrize("target, message", [
    ("mine.csv", "suspopt did not write it"), ("plan.txt", "must end in"),
    ("folder.csv", "is a folder")])
def test_trips_out_bad_target_is_one_error_and_nothing_written(capsys, tmp_path, target,
                                                               message):
    (tmp_path / "mine.csv").write_text("my,own\n1,2\n")
    (tmp_path / "folder.csv").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = _cli(capsys, "trips", "--speeds-kmh", "110,90,30", "--out",
                        tmp_path / target)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "mine.csv").read_text() == "my,own\n1,2\n"


def test_a_batch_in_long_form_is_one_row_per_case_and_segment(route, tmp_path, capsys):
    cases = [{"case": "base"}, {"case": "bad", "exposure_limit": -1.0}]
    long = so.optimise_speeds_batch(cases, progress=False, form="segments")
    assert list(long["case"]) == ["base"] * 3 + ["bad"]
    base = long[long["case"] == "base"]
    assert list(base["segment"]) == list(route.names) and base["success"].all()
    assert base["hours"].sum() == pytest.approx(route.driving_hours, rel=1e-12)
    assert math.sqrt(base["dose_z"].sum()) == pytest.approx(base["exposure_a8"].iloc[0],
                                                           rel=1e-9)
    bad = long[long["case"] == "bad"].iloc[0]
    assert bad["status"] == "bad input" and bad["segment"] is None
    assert {"segments", "speeds_kmh"}.isdisjoint(long.columns)  # no JSON cells
    assert long.attrs["units"]["speed_kmh"] == "km/h"
    wide = cases_of(long)
    assert json.loads(wide.loc[0, "speeds_kmh"]) == list(base["speed_kmh"])
    assert json.loads(wide.loc[0, "segments"]) == list(route.names)
    with pytest.raises(so.SuspoptError, match="form = 'wide' must be one of cases, segments"):
        so.optimise_speeds_batch(cases, progress=False, form="wide")
    path = tmp_path / "cases.csv"
    path.write_text("case,exposure_limit\nbase,\n")
    out = tmp_path / "plans.parquet"
    code, _, err = _cli(capsys, "trips", "--cases", path, "--out", out)
    assert code == 0, err
    back = so.read_table(out)
    assert list(back["segment"]) == list(route.names)
    np.testing.assert_array_equal(back["speed_kmh"], base["speed_kmh"])
    assert back.attrs["units"]["dose_share"] == "-"


# ------------------------------------------------------------------ progress and dask
def _run_as_main(monkeypatch, tmp_path, source: str):
    """Run ``source`` as a script's top level (``__main__``, its own file)."""
    import sys
    import types

    path = tmp_path / "script.py"
    path.write_text(source)
    main_module = types.ModuleType("__main__")
    main_module.__file__ = str(path)
    monkeypatch.setitem(sys.modules, "__main__", main_module)
    exec(compile(source, str(path), "exec"), vars(main_module))


def test_local_cluster_from_an_unguarded_script_is_one_error(monkeypatch, tmp_path):
    pytest.importorskip("distributed")
    call = "from suspopt.sweeps.distributed import check_main_guard\n"
    with pytest.raises(so.SuspoptError, match=r"script.py again; line 3 runs the sweep .*"
                                              r"if __name__ == \"__main__\":"):
        _run_as_main(monkeypatch, tmp_path, call + "x = 1\ncheck_main_guard('local:2')\n")
    _run_as_main(monkeypatch, tmp_path, call + "def main():\n    check_main_guard('local:2')\n"
                 "if __name__ == '__main__':\n    main()\n")  # guarded: no error
    _run_as_main(monkeypatch, tmp_path, call + "if '__main__' == __name__:\n"
                 "    check_main_guard('local:2')\n")


def test_progress_values():
    from suspopt._progress import check_progress, progress_bar

    for ok in (True, False, "auto"):
        assert check_progress(ok) is ok
    with pytest.raises(so.SuspoptError, match="progress = 'yes' must be True, False or 'auto'"):
        check_progress("yes")
    with progress_bar("auto", "x", total=3) as bar:  # stderr is not a terminal here
        assert bar.disable
    with progress_bar(False, "x", total=3) as bar:
        assert bar.disable
