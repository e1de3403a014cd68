"""Units that survive a file (issue 19, section 2): write_table / read_table.

Oracles: the table written (values compared exactly, units compared as dicts), what
pyarrow's own schema reader (what duckdb and polars read) and plain pandas see in the
files, and the bytes on disk.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.io.tables import CSV_UNITS_PREFIX, table_refusal


@pytest.fixture
def table():
    df = pd.DataFrame({
        "damping": [1000.0, 2000.0, 3000.0],
        "road": pd.Categorical(["smooth", "rough", "rough"], categories=["smooth", "rough"]),
        "speed": [10.0, 20.0, 1.0 / 3.0],
        "tyre_force_rms": [152.38359116121168, np.inf, 0.1 + 0.2],
    })
    df.attrs["units"] = {"damping": "Ns/m", "road": "-", "speed": "m/s", "tyre_force_rms": "N"}
    return df


@pytest.mark.parametrize("suffix", [".parquet", ".csv", ".json"])
def test_round_trip_restores_values_and_units(table, tmp_path, suffix):
    path = so.write_table(table, tmp_path / f"t{suffix}")
    back = so.read_table(path)
    assert back.attrs["units"] == table.attrs["units"]
    assert list(back.columns) == list(table.columns)
    for col in ("damping", "speed"):
        np.testing.assert_array_equal(back[col].to_numpy(float), table[col].to_numpy())
    f = back["tyre_force_rms"].to_numpy(float)
    assert f[0] == 152.38359116121168 and f[2] == 0.1 + 0.2  # exact, not 1 ulp off
    assert np.isinf(f[1]) if suffix != ".json" else np.isnan(f[1])  # JSON: null
    assert list(back["road"].astype(str)) == ["smooth", "rough", "rough"]
    assert [p.name for p in tmp_path.iterdir()] == [f"t{suffix}"]  # nothing else left


def test_parquet_units_are_in_the_schema_duckdb_and_polars_read(table, tmp_path):
    path = so.write_table(table, tmp_path / "t.parquet")
    schema = pq.read_schema(path)
    assert {f.name: f.metadata[b"unit"].decode() for f in schema} == table.attrs["units"]
    assert schema.metadata[b"written_by"] == b"suspopt"
    assert json.loads(schema.metadata[b"units"]) == table.attrs["units"]
    assert pd.read_parquet(path).attrs == {}  # why read_table exists


def test_streamed_chunks_keep_field_units(table, tmp_path):
    chunks = [table.iloc[:2], table.iloc[2:]]
    path = so.write_table(iter(chunks), tmp_path / "t.parquet")
    back = so.read_table(path)
    assert len(back) == 3 and back.attrs["units"] == table.attrs["units"]


def test_csv_has_a_unit_row_pandas_can_skip(table, tmp_path):
    path = so.write_table(table, tmp_path / "t.csv")
    first, header = path.read_text().splitlines()[:2]
    assert first == CSV_UNITS_PREFIX + "Ns/m,-,m/s,N"
    assert header.replace('"', "") == "damping,road,speed,tyre_force_rms"
    plain = pd.read_csv(path, skiprows=1)
    assert list(plain.columns) == list(table.columns) and len(plain) == 3
    assert list(pd.read_csv(path, comment="#").columns) == list(table.columns)


def test_json_has_a_units_object(table, tmp_path):
    doc = json.loads(so.write_table(table, tmp_path / "t.json").read_text())
    assert doc["written_by"] == "suspopt" and doc["units"] == table.attrs["units"]
    assert doc["rows"][1]["tyre_force_rms"] is None and doc["rows"][0]["road"] == "smooth"


def test_files_without_units_read_with_empty_units(tmp_path):
    pd.DataFrame({"a": [1.0]}).to_csv(tmp_path / "p.csv", index=False)
    pq.write_table(pa.table({"a": [1.0]}), tmp_path / "p.parquet")
    for name in ("p.csv", "p.parquet"):
        back = so.read_table(tmp_path / name)
        assert back.attrs["units"] == {} and back["a"].tolist() == [1.0]


@pytest.mark.parametrize("suffix", [".parquet", ".csv", ".json"])
def test_a_file_the_package_did_not_write_is_never_replaced(table, tmp_path, suffix):
    foreign = tmp_path / f"thesis{suffix}"
    foreign.write_text("my own work\n")
    assert table_refusal(foreign) is not None
    with pytest.raises(SuspoptError, match="suspopt did not write it"):
        so.write_table(table, foreign)
    assert foreign.read_text() == "my own work\n"
    ours = so.write_table(table, tmp_path / f"ours{suffix}")
    so.write_table(table.iloc[:1], ours)  # its own table: replaced
    assert len(so.read_table(ours)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([foreign.name, ours.name])


def test_bad_paths_are_one_error(table, tmp_path):
    with pytest.raises(SuspoptError, match=r"\.parquet or \.csv or \.json"):
        so.write_table(table, tmp_path / "t.xlsx")
    with pytest.raises(SuspoptError, match="does not exist"):
        so.read_table(tmp_path / "missing.parquet")
    (tmp_path / "broken.parquet").write_bytes(b"not parquet")
    with pytest.raises(SuspoptError, match="not a readable parquet table"):
        so.read_table(tmp_path / "broken.parquet")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(SuspoptError, match="not a suspopt JSON table"):
        so.read_table(tmp_path / "list.json")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(SuspoptError, match="not a plain file"):
        so.write_table(table, tmp_path / "d.csv")
