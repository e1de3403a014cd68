"""A plan on its GeoJSON route's map (issue 19, section 4): so.write_plan / trips --out .geojson.

Oracles: the route file's own positions (copied unchanged), the plan's table
(``plan.to_frame()``, whose rows the properties must equal), ISO 2631-1's A(8) =
sqrt(sum a_w^2 T / 8 h) recomputed from the Features' properties, and the file system
(one file, no temporary; a foreign file untouched).
"""

from __future__ import annotations

import json
import math

import pytest

import suspopt as so
from suspopt.cli import main

ROWS = [("smooth", 112.0, 1e-6, 3.0), ("rough", 28.0, 10e-6, 2.5),
        ("very_rough", 20.0, 100e-6, 2.0)]
SPEEDS = "110,90,30"


def _route_doc():
    feats = []
    for i, (name, km, sev, w) in enumerate(ROWS):
        coords = [[11.0 + 0.1 * i, 48.0], [11.05 + 0.1 * i, 48.02], [11.1 + 0.1 * i, 48.0]]
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
                      "properties": {"name": name, "length_km": km, "speed_limit_kmh": 110.0,
                                     "severity": sev, "waviness": w, "highway": "primary"}})
    return {"type": "FeatureCollection", "features": feats}


@pytest.fixture()
def geo(tmp_path):
    p = tmp_path / "route.geojson"
    p.write_text(json.dumps(_route_doc()))
    return p


def _cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_geojson_carries_the_table_on_the_route_geometry(geo, tmp_path):
    route = so.Route.from_table(geo)
    plan = so.evaluate_speeds(so.reference_car().corner("front"), route,
                              {"smooth": 110.0, "rough": 90.0, "very_rough": 30.0})
    out = so.write_plan(plan, tmp_path / "plan.geojson", route=route)
    doc = json.loads(out.read_text())
    assert doc["type"] == "FeatureCollection" and doc["written_by"] == "suspopt"
    src = _route_doc()["features"]
    assert [f["geometry"] for f in doc["features"]] == [f["geometry"] for f in src]
    df = plan.to_frame()
    for f, rec in zip(doc["features"], df.to_dict(orient="records"), strict=True):
        props = f["properties"]
        assert props["name"] == rec["segment"]
        for col in ("speed_kmh", "hours", "weighted_rms_z", "dose_share",
                    "tyre_force_ratio", "travel_rms"):
            assert props[col] == pytest.approx(rec[col], rel=1e-15)
        assert props["speed_limit_kmh"] == pytest.approx(110.0, rel=1e-15)
    assert doc["units"]["speed_kmh"] == "km/h" and doc["units"]["hours"] == "h"
    assert doc["units"]["weighted_rms_z"] == "m/s^2" and doc["units"]["travel_rms"] == "m"
    a8 = math.sqrt(sum(f["properties"]["weighted_rms_z"] ** 2 * f["properties"]["hours"]
                       for f in doc["features"]) / 8.0)
    assert a8 == pytest.approx(doc["plan"]["exposure_a8"], rel=1e-12)
    assert doc["plan"]["exposure_a8"] == pytest.approx(plan.exposure, rel=1e-15)
    with pytest.raises(so.SuspoptError, match="GeoJSON out needs a route read from a .geojson"):
        so.write_plan(plan, tmp_path / "x.geojson", route=so.reference_route())
    assert not (tmp_path / "x.geojson").exists()


def test_trips_out_geojson_then_replaced_and_foreign_files_refused(geo, tmp_path, capsys):
    out = tmp_path / "plan.geojson"
    code, text, err = _cli(capsys, "trips", "--route", geo, "--speeds-kmh", SPEEDS,
                           "--out", out, "--json")
    assert code == 0, err
    assert json.loads(text)["path"] == str(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.geojson", "route.geojson"]
    doc = json.loads(out.read_text())
    assert [f["properties"]["speed_kmh"] for f in doc["features"]] == \
        pytest.approx([110.0, 90.0, 30.0], rel=1e-15)
    code, _, err = _cli(capsys, "trips", "--route", geo, "--speeds-kmh", SPEEDS, "--out", out)
    assert code == 0, err  # its own file: replaced
    code, _, err = _cli(capsys, "trips", "--route", geo, "--speeds-kmh", SPEEDS, "--out", geo)
    assert code == 2 and err.count("\n") == 1 and "suspopt did not write it" in err, err
    assert json.loads(geo.read_text()) == _route_doc()  # the input is untouched


@pytest.mark.parametrize("extra, message", [
    ((), "GeoJSON out needs a route read from a .geojson file"),
    (("--cases", "cases.csv"), "with --cases the file name must end in")])
def test_geojson_out_without_geometry_is_one_error(tmp_path, capsys, extra, message):
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = _cli(capsys, "trips", "--speeds-kmh", SPEEDS, *extra, "--out",
                        tmp_path / "plan.geojson")
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
