"""dask.distributed engine: a real LocalCluster with 2 worker processes (no mocks)."""

import json
import os

import numpy as np
import pandas as pd
import pytest
from distributed import get_task_stream

import suspopt as so
from suspopt.sweeps.distributed import connect, worker_environment
from suspopt.trips.batch import PLAN_COLUMNS, optimise_speeds_batch, read_cases


@pytest.fixture(scope="module")
def client():
    with connect("local:2") as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def _cases(tmp_path):
    bad_route = tmp_path / "bad_route.toml"
    bad_route.write_text("[route]\ndriving_hours = 30.0\n")
    return pd.DataFrame([
        {"case": "reference"},
        {"case": "vdv", "vdv_limit": 21.0},
        {"case": "negative limit", "exposure_limit": -1.0},
        {"case": "missing file", "route": str(tmp_path / "nowhere.toml")},
        {"case": "bad route", "route": str(bad_route)},
        {"case": "impossible", "exposure_limit": 0.01, "whole_trips": True},
        {"case": "soft damper", "damping": 2000.0, "whole_trips": "true"},
    ])


def test_batch_locally_matches_optimise_speeds(tmp_path):
    df = optimise_speeds_batch(_cases(tmp_path), progress=False)
    assert list(df.columns) == list(PLAN_COLUMNS)
    assert list(df["case"]) == ["reference", "vdv", "negative limit", "missing file",
                                "bad route", "impossible", "soft damper"]
    qc, route = so.reference_car().corner("front"), so.reference_route()
    ref = so.optimise_speeds(qc, route, exposure_limit=1.15)
    row = df.iloc[0]
    assert row["success"] and row["status"] == "global" and row["certified_global"]
    assert row["trips_per_day"] == ref.trips_per_day
    assert row["exposure_a8"] == ref.exposure
    assert row["message"] == ref.message
    vdv = so.optimise_speeds(qc, route, exposure_limit=1.15, vdv_limit=21.0)
    assert df.iloc[1]["trips_per_day"] == vdv.trips_per_day
    whole = so.optimise_speeds(qc.replace(damping=2000.0), route, whole_trips=True)
    assert df.iloc[6]["trips_per_day"] == whole.trips_per_day
    bad = df.iloc[2:6]
    assert not bad["success"].any()
    assert list(bad["status"]) == ["bad input", "bad input", "bad input", "infeasible"]
    assert "exposure_limit" in bad.iloc[0]["message"]
    assert "nowhere.toml" in bad.iloc[1]["message"]
    assert bad["trips_per_day"].isna().all()
    assert df.attrs["units"]["trips_per_day"] == "1/day"


def test_batch_on_cluster_equals_local_and_uses_both_workers(client, tmp_path):
    cases = _cases(tmp_path)
    local = optimise_speeds_batch(cases, progress=False)
    with get_task_stream(client) as stream:
        remote = optimise_speeds_batch(cases, scheduler=client, progress=False)
    pd.testing.assert_frame_equal(local, remote)
    assert len({task["worker"] for task in stream.data}) == 2  # both workers took cases


def test_batch_from_files_and_bad_tables(tmp_path):
    path = tmp_path / "cases.csv"
    pd.DataFrame({"exposure_limit": [1.15, 0.8], "whole_trips": [False, True]}).to_csv(
        path, index=False)
    df = optimise_speeds_batch(path, progress=False)
    assert list(df["case"]) == ["0", "1"] and df["success"].all()
    with pytest.raises(so.SuspoptError, match="unknown column.*'speed'"):
        read_cases(pd.DataFrame({"speed": [1.0]}))
    with pytest.raises(so.SuspoptError, match="no rows"):
        read_cases(pd.DataFrame({"exposure_limit": []}))
    with pytest.raises(so.SuspoptError, match="does not exist"):
        read_cases(tmp_path / "none.csv")
    with pytest.raises(so.SuspoptError, match="format"):
        read_cases(tmp_path / "cases.xlsx")


def test_scheduler_values_refused():
    for bad in ("local:0", "local:x", "", 3, "local:2.5"):
        with pytest.raises(so.SuspoptError, match="scheduler"):
            with connect(bad):
                pass


def test_worker_environment_sizes_xla_threads():
    env = worker_environment(1)
    assert "intra_op_parallelism_threads=1" in env["XLA_FLAGS"]
    assert "--xla_cpu_multi_thread_eigen=false" in env["XLA_FLAGS"]
    assert env["OMP_NUM_THREADS"] == "1" and env["PJRT_NPROC"] == "1"
    two = worker_environment(2)
    assert "intra_op_parallelism_threads" not in two.get("XLA_FLAGS", "")
    assert two["PJRT_NPROC"] == "2"  # XLA's pool sized to the worker's threads, not the cores


def test_workers_are_spawned_with_their_thread_budget(client):
    info = client.run(lambda: (__import__("os").environ.get("XLA_FLAGS", ""),
                               __import__("multiprocessing").get_start_method(allow_none=True)))
    assert len(info) == 2
    for flags, _method in info.values():
        assert "intra_op_parallelism_threads=1" in flags
    cores = len(os.sched_getaffinity(0))
    threads = client.nthreads()
    assert set(threads.values()) == {max(1, cores // 2)}  # 2 workers never oversubscribe


# --------------------------------------------------------------------------- sweeps
def _sweep_kwargs():
    roads = {s.name: s.road for s in so.reference_route().segments}
    return dict(road=roads, speed=np.array([60.0, 80.0, 100.0]) / 3.6,
                spring_stiffness=np.linspace(15400, 61600, 30),
                damping=np.linspace(1000, 9000, 40), chunk_size=64)


def _read_dataset(folder):
    import pyarrow.dataset as ds

    df = ds.dataset(folder, format="parquet").to_table().to_pandas()
    df["road"] = df["road"].astype(str)
    return df


def _local_frame():
    qc = so.reference_car().corner("front")
    df = so.sweep(qc, progress=False, **_sweep_kwargs())
    df["road"] = df["road"].astype(str)
    return df


def test_sweep_dataset_on_cluster_is_the_local_sweep(client, tmp_path):
    qc = so.reference_car().corner("front")
    out = tmp_path / "grid"
    with get_task_stream(client) as stream:
        summary = so.sweep(qc, scheduler=client, out=out, progress=False, **_sweep_kwargs())
    assert summary.path == out and summary.rows == 30 * 40 * 9
    names = sorted(p.name for p in out.iterdir())
    # the block files and the package's marker (issue 16 §5.1), which lists them
    assert names == [".suspopt"] + [f"part-{i:06d}.parquet" for i in range(summary.chunks)]
    marker = json.loads((out / ".suspopt").read_text())
    assert marker["kind"] == "sweep-dataset" and marker["files"] == names[1:]
    local = _local_frame()
    remote = _read_dataset(out)
    pd.testing.assert_frame_equal(remote[local.columns], local, check_exact=True)
    assert len({t["worker"] for t in stream.data if "write_block" in t["key"]}) == 2
    best = local["sprung_accel_rms"].idxmin()
    assert summary.minimum["sprung_accel_rms"]["value"] == local["sprung_accel_rms"][best]


def test_half_car_sweep_on_cluster_is_the_local_sweep(client, tmp_path):
    """The half car's plan (its registered kernel, spectra/delay_moments.py) pickles to the
    workers: the dataset and the lazy frame equal the local sweep, bit for bit."""
    hc = so.reference_car().half_car()
    kw = dict(road={"smooth": so.PowerLawRoad(1e-6, 2.5), "rough": so.PowerLawRoad(4e-6, 2.0)},
              speed=[10.0, 25.0], front_damping=np.linspace(1000, 5000, 12),
              rear_damping=[1500.0, 3000.0], chunk_size=8, progress=False)
    local = so.sweep(hc, **kw)
    local["road"] = local["road"].astype(str)
    out = tmp_path / "hc"
    summary = so.sweep(hc, scheduler=client, out=out, **kw)
    assert summary.rows == len(local) and summary.chunks == 3
    remote = _read_dataset(out)
    pd.testing.assert_frame_equal(remote[local.columns], local, check_exact=True)
    got = so.sweep(hc, scheduler=client, **kw).compute()
    got["road"] = got["road"].astype(str)
    pd.testing.assert_frame_equal(got.reset_index(drop=True), local, check_exact=True)


def test_lazy_dataframe_on_cluster(client):
    qc = so.reference_car().corner("front")
    ddf = so.sweep(qc, scheduler=client, progress=False, **_sweep_kwargs())
    import dask.dataframe as dd

    assert isinstance(ddf, dd.DataFrame) and ddf.npartitions > 1
    got = ddf.compute()
    got["road"] = got["road"].astype(str)
    local = _local_frame()
    pd.testing.assert_frame_equal(got.reset_index(drop=True), local, check_exact=True)
    with pytest.raises(so.SuspoptError, match="outlives"):
        so.sweep(qc, scheduler="local:2", progress=False, **_sweep_kwargs())


def test_sweep_survives_a_lost_worker(client, tmp_path):
    """A worker killed mid-run: its blocks are recomputed, no row missing or duplicated."""
    import threading
    import time

    qc = so.reference_car().corner("front")
    out = tmp_path / "grid"
    kwargs = dict(_sweep_kwargs(), chunk_size=64)
    kwargs["damping"] = np.linspace(1000, 9000, 120)
    killed = []

    def kill_one():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            parts = list(tmp_path.glob(".grid.*.part/part-*.parquet"))
            if len(parts) >= 3:
                victim = sorted(client.scheduler_info()["workers"])[0]
                try:
                    client.run(os._exit, 1, workers=[victim], wait=False)
                except Exception:  # noqa: BLE001 - the worker is gone, as intended
                    pass
                killed.append(victim)
                return
            time.sleep(0.02)

    thread = threading.Thread(target=kill_one)
    thread.start()
    summary = so.sweep(qc, scheduler=client, out=out, progress=False, **kwargs)
    thread.join()
    assert killed, "the run ended before a worker could be killed"
    df = _read_dataset(out)
    assert len(df) == summary.rows == 30 * 120 * 9
    keys = ["spring_stiffness", "damping", "road", "speed"]
    assert not df.duplicated(keys).any()
    local = so.sweep(qc, progress=False, **kwargs)
    local["road"] = local["road"].astype(str)
    pd.testing.assert_frame_equal(df[local.columns], local, check_exact=True)
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the worker


# --------------------------------------------------------------------------- command line
def _cli(args, capsys):
    from suspopt.cli import main

    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_sweep_on_local_workers_writes_the_dataset(client, tmp_path, capsys):
    """--scheduler given the running cluster's address (its two worker processes write the
    blocks; the CLI starting its own local:N workers is tests/test_cli_holds.py's, with
    local:1: a second cluster of two here cost two more JAX processes)."""
    out = tmp_path / "grid"
    code, text, err = _cli(["sweep", "--spring-stiffness", "15400:61600:6", "--damping",
                            "1000:9000:9", "--speed-kmh", "60,80", "--chunk-size", "16",
                            "--scheduler", client.scheduler.address, "--out", str(out),
                            "--json"], capsys)
    assert code == 0, err
    import json

    data = json.loads(text)
    assert data["rows"] == 6 * 9 * 2 and data["path"] == str(out)
    df = _read_dataset(out)
    assert len(df) == 108 and list(df["speed_kmh"].unique()) == [60.0, 80.0]
    code, _, err = _cli(["sweep", "--damping", "1000:9000:3", "--scheduler", "local:0",
                         "--out", str(tmp_path / "g2")], capsys)
    assert code == 2 and "local:0" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "g2").exists()


def test_cli_trips_cases_on_a_running_cluster(client, tmp_path, capsys):
    """--scheduler given a running scheduler's address."""
    cases = tmp_path / "cases.csv"
    cases.write_text("case,exposure_limit,vdv_limit\nbase,1.15,\nvdv,1.15,21\nbad,-3,\n")
    out = tmp_path / "plans.parquet"
    code, text, err = _cli(["trips", "--cases", str(cases), "--out", str(out),
                            "--scheduler", client.scheduler.address], capsys)
    assert code == 0, err
    assert "3 cases: 2 solved, 1 not" in text
    plans = so.read_table(out)  # the long form: one row per case x segment
    local = optimise_speeds_batch(cases, progress=False, form="segments")
    assert plans.attrs["units"] == {k: v for k, v in local.attrs["units"].items()}
    pd.testing.assert_frame_equal(plans, local, check_exact=True, check_dtype=False)
    code, _, err = _cli(["trips", "--scheduler", "local:2"], capsys)
    assert code == 2 and "--cases" in err
