"""Route tables: DataFrame / CSV / Parquet / GeoJSON -> Route, as a TOML route is read.

Oracles: the packaged reference route (TOML) for the round trip; the great-circle
distance by the spherical law of cosines in atan2 form (Vincenty's formula on a sphere)
for the GeoJSON lengths; the CLI's own output for the TOML route.
"""

import json
import math
import re

import pandas as pd
import pytest
from conftest import run_cli

import suspopt as so
from suspopt.io.route_tables import EARTH_RADIUS_KM, haversine_length_km
from suspopt.roads.iri import road_from_iri

REFERENCE_ROWS = [
    {"name": "smooth", "length_km": 112.0, "speed_limit_kmh": 110.0, "severity": 1e-6,
     "waviness": 3.0},
    {"name": "rough", "length_km": 28.0, "speed_limit_kmh": 110.0, "severity": 10e-6,
     "waviness": 2.5},
    {"name": "very_rough", "length_km": 20.0, "speed_limit_kmh": 110.0, "severity": 100e-6,
     "waviness": 2.0},
]


def _same_route(a, b):
    assert a.names == b.names and a.driving_hours == b.driving_hours
    for s, t in zip(a.segments, b.segments, strict=True):
        assert s.length == pytest.approx(t.length, rel=1e-15)
        assert s.speed_limit == pytest.approx(t.speed_limit, rel=1e-15)
        assert type(s.road) is type(t.road)
        assert float(s.road.severity) == pytest.approx(float(t.road.severity), rel=1e-15)
        assert float(s.road.waviness) == float(t.road.waviness)


def _vincenty_km(lon1, lat1, lon2, lat2):
    p1, p2, dl = math.radians(lat1), math.radians(lat2), math.radians(lon2 - lon1)
    num = math.hypot(math.cos(p2) * math.sin(dl),
                     math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl))
    den = math.sin(p1) * math.sin(p2) + math.cos(p1) * math.cos(p2) * math.cos(dl)
    return EARTH_RADIUS_KM * math.atan2(num, den)


def test_dataframe_csv_parquet_round_trip(tmp_path):
    ref = so.reference_route()
    df = pd.DataFrame(REFERENCE_ROWS)
    _same_route(so.Route.from_table(df), ref)
    _same_route(so.Route.from_table(REFERENCE_ROWS), ref)
    df.to_csv(tmp_path / "segments.csv", index=False)
    df.to_parquet(tmp_path / "segments.parquet")
    for name in ("segments.csv", "segments.parquet"):
        route = so.Route.from_table(tmp_path / name)
        _same_route(route, ref)
        assert route.to_toml() == ref.to_toml()


def test_mixed_road_forms(tmp_path):
    (tmp_path / "mixed.csv").write_text(
        "name,length_km,speed_limit_kmh,iso8608,severity,waviness,iri\n"
        "town,3.5,50,B,,,\n"
        "motorway,40,130,,2e-6,2.8,\n"
        "county,12,80,,,,3.2\n"
        "gravel,5,60,,,2.5,9.0\n")
    route = so.Route.from_table(tmp_path / "mixed.csv", driving_hours=6.0)
    assert route.names == ("town", "motorway", "county", "gravel")
    assert route.driving_hours == 6.0
    _same_route(so.Route((so.Segment("town", 3500.0, so.iso8608_road("B"), 50 / 3.6),), 6.0),
                so.Route(route.segments[:1], 6.0))
    assert float(route.segment("motorway").road.severity) == 2e-6
    assert float(route.segment("county").road.severity) == pytest.approx(
        float(road_from_iri(3.2).severity), rel=1e-15)
    assert float(route.segment("gravel").road.waviness) == 2.5


def _feature(name, coords, **props):
    return {"type": "Feature", "properties": {"name": name, **props},
            "geometry": {"type": "LineString", "coordinates": coords}}


def test_geojson_lengths_from_geometry(tmp_path):
    coords = [[11.0, 48.0], [11.2, 48.1], [11.5, 48.05]]
    doc = {"type": "FeatureCollection", "features": [
        _feature("a", coords, speed_limit_kmh=100, iso8608="C", highway="primary"),
        _feature("b", [[0.0, 0.0], [1.0, 0.0]], speed_limit_kmh=80, iri=2.5, length_km=110.0),
    ]}
    p = tmp_path / "route.geojson"
    p.write_text(json.dumps(doc))
    route = so.Route.from_table(p)
    want = sum(_vincenty_km(*coords[i], *coords[i + 1]) for i in range(2))
    assert route.segment("a").length == pytest.approx(want * 1000, rel=1e-12)
    assert route.segment("b").length == 110_000.0  # a given length_km wins
    assert haversine_length_km([[0, 0], [1, 0]]) == pytest.approx(
        EARTH_RADIUS_KM * math.pi / 180, rel=1e-14)  # one degree of the equator: 111.195 km


@pytest.mark.parametrize("rows, match", [
    ([{**REFERENCE_ROWS[0], "length_km": "12,5"}], r"row 1 \('smooth'\), column 'length_km'"),
    ([REFERENCE_ROWS[0], {**REFERENCE_ROWS[1], "speed_limit_kmh": -5}],
     r"row 2 \('rough'\), column 'speed_limit_kmh'.*> 0"),
    ([REFERENCE_ROWS[0], {**REFERENCE_ROWS[1], "speed_limit_kmh": 900}],
     r"row 2 \('rough'\), column 'speed_limit_kmh'.*300"),
    ([{**REFERENCE_ROWS[0], "waviness": None}], r"row 1 .*column 'waviness': empty"),
    ([{**REFERENCE_ROWS[0], "iri": 3.0}], r"row 1 .*the road is given twice"),
    ([{**REFERENCE_ROWS[0], "waviness": 9.0}], r"row 1 .*column 'severity/waviness'"),
    ([{"name": "x", "length_km": 1, "speed_limit_kmh": 50}], r"row 1 .*no column"),
    ([{"name": "x", "length_km": 1, "speed_limit_kmh": 50, "iso8608": "Z"}],
     r"column 'iso8608'.*'Z'"),
    ([{"name": "x", "length_km": 1, "speed_limit_kmh": 50, "iri": 150}], r"column 'iri'.*in/mi"),
    ([{"name": "", "length_km": 1, "speed_limit_kmh": 50, "iri": 1}], r"row 1, column 'name'"),
    ([{"name": "x", "length_km": 1, "speed_limit": 50, "iri": 1}], r"column 'speed_limit_kmh'"),
    ([{**REFERENCE_ROWS[0], "speed_kmh": 3}], r"unknown column 'speed_kmh'"),
    ([REFERENCE_ROWS[0], REFERENCE_ROWS[0]], "appears twice"),
    ([], "no row"),
])
def test_bad_rows_and_columns(rows, match):
    with pytest.raises(so.SuspoptError, match=match):
        so.Route.from_table(rows)


def test_bad_files(tmp_path):
    with pytest.raises(so.SuspoptError, match="does not exist"):
        so.Route.from_table(tmp_path / "missing.csv")
    (tmp_path / "r.geojson").write_text('{"type": "Feature"}')
    with pytest.raises(so.SuspoptError, match="FeatureCollection"):
        so.Route.from_table(tmp_path / "r.geojson")
    (tmp_path / "p.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "a", "speed_limit_kmh": 50, "iri": 2},
         "geometry": {"type": "Point", "coordinates": [0, 0]}}]}))
    with pytest.raises(so.SuspoptError, match="feature 1: geometry 'Point'"):
        so.Route.from_table(tmp_path / "p.geojson")
    (tmp_path / "bad.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(so.SuspoptError, match="cannot be read"):
        so.Route.from_table(tmp_path / "bad.parquet")
    with pytest.raises(so.SuspoptError, match="give a DataFrame"):
        so.Route.from_table({"name": "a"})


def test_cli_route_tables(tmp_path):
    pd.DataFrame(REFERENCE_ROWS).to_csv(tmp_path / "segments.csv", index=False)
    pd.DataFrame(REFERENCE_ROWS).to_parquet(tmp_path / "segments.parquet")
    (tmp_path / "route.toml").write_text(so.reference_route().to_toml())
    doc = {"type": "FeatureCollection", "features": [
        _feature(r["name"], [[0, 0], [0.1, 0]], **{k: v for k, v in r.items() if k != "name"})
        for r in REFERENCE_ROWS]}
    (tmp_path / "segments.geojson").write_text(json.dumps(doc))
    base = run_cli("trips", "--route", str(tmp_path / "route.toml"), "--json")
    assert base.returncode == 0, base.stderr
    for name in ("segments.csv", "segments.parquet", "segments.geojson"):
        r = run_cli("trips", "--route", str(tmp_path / name), "--json")
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout) == json.loads(base.stdout)


@pytest.mark.parametrize("content, match", [
    (b"garbage", "cannot be read"),
    (b"name,length_km,speed_limit_kmh,iso8608\nsmooth,1,50,Q\n", r"row 1 \('smooth'\)"),
])
def test_cli_unreadable_route_table(tmp_path, content, match):
    p = tmp_path / ("r.parquet" if content == b"garbage" else "r.csv")
    p.write_bytes(content)
    r = run_cli("trips", "--route", str(p))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), r.stderr
    assert re.search(match, lines[0])
    assert r.stdout == ""
